"""The single tolerance policy of :mod:`hierstl.sets`.

Every polytope is stored with **unit-norm rows** (``‖A_i‖₂ = 1``, normalized on construction), so
an offset ``b_i`` and a slack ``b_i − A_i x`` are Euclidean distances. All tolerances below are
therefore distances, comparable across rows and sets.

* ``ATOL`` — absolute tolerance on normalized offsets: a point ``x`` satisfies row ``i`` when
  ``A_i x ≤ b_i + ATOL + RTOL·max(1, |b_i|)`` (see :func:`slack`). The same slack decides
  containment ``P ⊆ Q`` (support of ``P`` against the offsets of ``Q``), equality of vertices,
  emptiness in closed-form 2-D code, and whether a Chebyshev radius counts as zero (flat set).
* ``RTOL`` — relative part, scaled by ``max(1, |b_i|)`` so that large workspaces do not break
  comparisons made at unit scale.
* ``ZERO_ROW`` — a row whose norm is below this before normalization is treated as the constraint
  ``0 ≤ b_i`` (dropped when it holds to ``ATOL``, the set is empty otherwise).
* ``LP_TOL`` — results that come out of a linear program (HiGHS primal feasibility ``1e-9`` with
  our settings) are compared with this looser tolerance.
* ``VOLUME_RTOL`` — relative tolerance used when two volumes are compared (union merging).

Tolerances make closed tests *slightly generous*: ``contains`` accepts points within
``slack`` outside a facet. Sets themselves are never inflated; a result flagged
:attr:`~hierstl.sets.Approximation.EXACT` is exact up to floating point.
"""

from __future__ import annotations

import numpy as np

ATOL: float = 1e-9
RTOL: float = 1e-9
ZERO_ROW: float = 1e-12
LP_TOL: float = 1e-7
VOLUME_RTOL: float = 1e-9


def slack(b: np.ndarray | float) -> np.ndarray | float:
    """Allowed violation of normalized constraints with offsets ``b`` (``ATOL + RTOL·max(1,|b|)``).

    Parameters
    ----------
    b
        Normalized offsets (distances), any shape.

    Returns
    -------
    numpy.ndarray or float
        The tolerance, same shape as ``b``.
    """
    return ATOL + RTOL * np.maximum(1.0, np.abs(b))
