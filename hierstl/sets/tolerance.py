"""The single tolerance policy of :mod:`hierstl.sets` and of the 2-D kernels built on it.

Every polytope is stored with **unit-norm rows** (``‖A_i‖₂ = 1``, normalized on construction), so
an offset ``b_i`` and a slack ``b_i − A_i x`` are Euclidean distances. All tolerances below are
therefore distances (or dimensionless ratios of distances), comparable across rows and sets.
The same constants serve the set layer (:class:`~hierstl.sets.Polytope` and friends) and the
planar engine of the tTLT construction (:mod:`hierstl.ttlt._planar_engine`), which reuses the
compiled 2-D kernels of :mod:`hierstl.sets._planar` and :mod:`hierstl.sets.planar_batch`.

Constants
---------
``ATOL``
    Absolute tolerance on normalized offsets: a point ``x`` satisfies row ``i`` when
    ``A_i x ≤ b_i + slack(b_i)``, ``slack(b) = ATOL + RTOL·max(1, |b|)`` (see :func:`slack`).
    The same slack decides containment ``P ⊆ Q`` (support of ``P`` — in 2-D: every vertex —
    against the offsets of ``Q``), equality of vertices, emptiness in closed-form 2-D code, and
    whether a Chebyshev radius counts as zero (flat set). In 2-D closed-form code, two points
    closer than ``ATOL·scale`` coincide (``scale = max(1, max |coordinate or offset|)``): the hull
    merges them, and an edge shorter than that is no edge.
``RTOL``
    Relative part of the slack, scaled by ``max(1, |b_i|)`` so that large workspaces do not break
    comparisons made at unit scale.
``ZERO_ROW``
    A row whose norm is below this before normalization is treated as the constraint ``0 ≤ b_i``
    (dropped when it holds to ``ATOL``, the set is empty otherwise).
``PARALLEL``
    Two unit normals with ``|n_i × n_j| ≤ PARALLEL`` are parallel: their lines are not
    intersected (2-D vertex enumeration and clipping).
``DUPLICATE_RTOL``
    Two parallel rows of the same direction whose offsets differ by at most
    ``DUPLICATE_RTOL·scale`` are duplicates; the earlier one is kept (2-D clipping).
``FLAT_AREA_RTOL``
    A 2-D polygon of area ``≤ FLAT_AREA_RTOL·scale²`` has no interior: the clipping kernel
    reports it as lower-dimensional and its vertices come from the rows' intervals (a segment
    or a point, kept as such).
``LP_TOL``
    Results that come out of a linear program (HiGHS primal feasibility ``1e-9`` with our
    settings) are compared with this looser tolerance.
``VOLUME_RTOL``
    Relative tolerance used when two volumes are compared (union merging).

Soundness: which way the tolerances push
----------------------------------------
Sets themselves are never inflated or shrunk on purpose; a result flagged
:attr:`~hierstl.sets.Approximation.EXACT` is exact up to floating point *and* the slacks below.

* **Membership and containment tests** (``contains``, ``is_subset``, ``equals``, the engine's
  piece containment and pruning): *generous* — they accept points and vertices up to
  ``slack(b)`` outside a facet. A containment answered ``True`` may hold only to the slack; the
  pruning it drives removes a piece that lies inside another up to the slack, so a union can
  lose a sliver of width ``≤ slack``.
* **Vertex enumeration / clipping** (2-D: :func:`hierstl.sets._planar.vertices_from_hrep` and
  the batched kernels, one clipping kernel): each row's line is clipped exactly by the other
  rows; an edge shorter than ``ATOL·scale`` is dropped (the polygon changes by at most that
  length), parallel rows within ``PARALLEL`` are not intersected (a parallel row of the
  opposite direction empties the line only beyond its slack), and a set whose line intervals
  are empty by at most ``ATOL·scale`` is kept as a point or segment: ``OUTER`` by at most
  the tolerance, never inner.
* **Hull and cleanup** (:func:`~hierstl.sets._planar.hull`, :func:`~hierstl.sets._planar.cleanup`):
  a dropped point lies within the slack of the result (``INNER`` by at most the slack).
* **Emptiness** (closed-form and LP): a set is empty only when it is infeasible by more than the
  slack — an almost-empty set is kept as a flat (lower-dimensional) one, never dropped silently.
* **Flatness** (``FLAT_AREA_RTOL``, Chebyshev radius ≤ ``ATOL``): decides only the
  representation (a segment/point instead of a polygon), not membership.

Since the slack is ``1e-9`` relative to the offsets, these directions matter for certificates
only at that scale; every guarantee of the library is stated with margins far above it.
"""

from __future__ import annotations

import numpy as np

ATOL: float = 1e-9
RTOL: float = 1e-9
ZERO_ROW: float = 1e-12
PARALLEL: float = 1e-12
DUPLICATE_RTOL: float = 1e-12
FLAT_AREA_RTOL: float = 1e-10
LP_TOL: float = 1e-7
VOLUME_RTOL: float = 1e-9


def slack(b: np.ndarray | float) -> np.ndarray | float:
    """Allowed violation of normalized constraints with offsets ``b`` (``ATOL + RTOL·max(1,|b|)``).

    Parameters
    ----------
    b : numpy.ndarray or float
        Normalized offsets (distances), any shape.

    Returns
    -------
    numpy.ndarray or float
        The tolerance, same shape as ``b``.
    """
    return ATOL + RTOL * np.maximum(1.0, np.abs(b))
UNIT_ROW: float = 1e-9
FLAT_RADIUS: float = 1e-7
SINGULAR_RTOL: float = 1e-10
QP_TOL: float = 1e-10
MIN_ACCEPTANCE: float = 1e-6
MAX_COORDINATE: float = np.inf


def interior_width(width: float, scale: float) -> float:
    return width * ATOL * max(1.0, scale)


def check_offsets(values, what: str) -> None:
    pass
