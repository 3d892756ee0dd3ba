"""The single tolerance policy of :mod:`hierstl.sets` and of the 2-D kernels built on it.

Every polytope is stored with **unit-norm rows** (``‖A_i‖₂ = 1``, normalized on construction), so
an offset ``b_i`` and a slack ``b_i − A_i x`` are Euclidean distances. All tolerances below are
therefore distances (or dimensionless ratios), comparable across rows and sets. The same
constants serve the set layer (:class:`~hierstl.sets.Polytope` and friends) and the planar
engine of the tTLT construction (:mod:`hierstl.ttlt._planar_engine`), which reuses the compiled
2-D kernels of :mod:`hierstl.sets._planar` through :mod:`hierstl.sets.planar_batch`.

Scale: the slack is absolute, not relative to the coordinates
--------------------------------------------------------------
:func:`slack` ``(s) = ATOL + RTOL·|s|`` is a *distance*: ``ATOL`` (1e-9) is the resolution of the
set layer, ``RTOL·|s|`` (1e-12 relative) only covers the floating-point rounding of evaluating a
unit row at coordinates of size ``|s|`` (about 4500 units in the last place). A set's features
(edges, widths) are therefore resolved to about ``ATOL`` whatever its position, as long as its
coordinates stay below :data:`MAX_COORDINATE`; beyond it the rounding of double precision
(and HiGHS's and qhull's absolute tolerances) leave no room, and the set is refused with
:class:`~hierstl.errors.SetPrecisionError` rather than answered wrongly.

Constants and their direction
-----------------------------
Each entry says which way the tolerance errs and why that keeps INNER/OUTER results sound.

``ATOL``, ``RTOL`` (:func:`slack`)
    Membership ``A_i x ≤ b_i + slack(b_i)``, containment ``h_P(a_j) ≤ b_j + slack(b_j)``,
    equality of points and vertices, emptiness in closed-form code. *Generous* (a test answered
    ``True`` may hold only to the slack): used only where accepting a point that far outside
    keeps the guarantee — every guarantee of the library is stated with margins far above it.
    In 2-D, membership is Euclidean: a point that passes the relaxed rows but not the exact ones
    is in the set when its distance to the polygon is at most the slack (so a thin polygon, whose
    relaxed rows reach far beyond its vertices, does not accept points far away).
``ZERO_ROW``
    A row of norm below it (before normalization) is the constraint ``0 ≤ b_i``: dropped when
    it holds to the slack, the set is empty otherwise (exact for such rows).
``PARALLEL``
    Two unit normals of the *same* direction with ``|n_i × n_j| ≤ PARALLEL`` are parallel
    (duplicates, 2-D clipping): the smaller offset wins — the set is unchanged up to the angle.
``ANGLE_TOL``
    Two normals of *opposite* direction with ``|n_i × n_j| ≤ ANGLE_TOL`` are antiparallel, and a
    gap ``≥ π − ANGLE_TOL`` between consecutive normal angles makes a 2-D set unbounded. The
    margin sits at the rounding level of unit normals (about 50 ulp of π), so nearly
    antiparallel rows that bound a thin set are intersected, not mistaken for parallel ones.
``DUPLICATE_RTOL``
    Tie-break of parallel rows: offsets within ``DUPLICATE_RTOL·scale`` are the same row, the
    earlier is kept (representation only).
``LP_TOL``, ``HIGHS_FEASIBILITY``
    HiGHS runs with primal/dual feasibility ``HIGHS_FEASIBILITY``; results that come out of a
    linear program are compared with the looser ``LP_TOL`` (generous, as the slack). LP-based
    decisions (emptiness, flatness in n-D) use margins relative to ``max(1, |b|)``
    (:func:`lp_margin`), since HiGHS's absolute tolerances act on the scaled problem.
``FLAT_RADIUS``
    A Chebyshev radius below it triggers the (exact) search for implicit equalities: decides
    only the representation of an n-D set (reduced to its affine hull), not membership.
``UNIT_ROW``
    ``Polytope.from_normalized`` accepts rows whose norm differs from 1 by at most this.
``SINGULAR_RTOL``, ``RANK_RTOL``, ``ORTHOGONAL_RTOL``, ``VERTEX_RANK``
    Relative singular-value thresholds: a map is inverted only when ``σ_min > SINGULAR_RTOL·σ_max``
    (else the exact hull/elimination path runs); ``RANK_RTOL`` counts the rank of an image map;
    a matrix is scaled orthogonal when ``σ_max − σ_min ≤ ORTHOGONAL_RTOL·σ_max`` (closed forms of
    balls; otherwise the general path or a clear refusal); ``VERTEX_RANK`` is the rank test of
    the active rows at a candidate vertex. These choose an algorithm, never the answer's flag.
``ROW_DECIMALS``
    Rows are deduplicated after rounding to this many decimals (representation only).
``BOX_RTOL``
    Bounding-box prefilters (overlap, nesting) are widened by ``BOX_RTOL·scale``: generous, so a
    prefilter never skips a pair the exact test would accept.
``VOLUME_RTOL``, ``VOLUME_ATOL``
    Two pieces merge when ``vol(hull) ≤ vol P + vol Q − vol(P ∩ Q)`` to ``max(VOLUME_RTOL·vol,
    VOLUME_ATOL)``; the merge is then *confirmed* by exact containment of the hull in the pair,
    so the tolerance only decides what is tried.
``ACTIVE_RTOL``, ``MULTIPLIER_TOL``, ``QP_TOL``
    Projection: Clarabel runs at ``QP_TOL``; its answer is polished on the rows active to
    ``ACTIVE_RTOL·max(1, |b|)`` and the polish is kept only if feasible to the slack with
    multipliers ``≥ −MULTIPLIER_TOL`` (otherwise the solver's point stays).
``MIN_ACCEPTANCE``
    Not a tolerance: rejection sampling refuses sets whose volume is below this fraction of
    their bounding box (a clear error instead of a near-endless loop).
``MAX_COORDINATE``
    Largest finite offset or coordinate a set may have (:func:`check_offsets`); refuses rather
    than answers (see above). Checked on construction and on the result of every set-valued
    method of :class:`~hierstl.sets.Polytope` that can move or grow a set (:func:`within_range`:
    ``translate``, ``affine_image``, ``preimage``, ``minkowski_sum``, ``convex_hull``,
    ``project``; ``pontryagin_difference`` and ``intersect`` return subsets of an operand) and on
    a :class:`~hierstl.sets.Ball`'s center and radius.

Soundness of the kernels that use them
--------------------------------------
Sets themselves are never inflated or shrunk on purpose; a result flagged
:attr:`~hierstl.sets.Approximation.EXACT` is exact up to floating point *and* the slack.

* **Vertex enumeration / clipping** (2-D: :func:`hierstl.sets._planar.vertices_from_hrep` and
  the batched kernels, one clipping kernel): each row's line is clipped exactly by the other
  rows; an edge shorter than ``slack(scale)`` is dropped (the polygon changes by at most that
  length); a polygon whose width ``2·area/perimeter`` is at most ``slack(scale)`` has no
  interior and is kept as a point or segment, as is a set whose line intervals are empty by at
  most ``slack(scale)``: ``OUTER`` by at most the slack, never inner.
* **Hull and cleanup** (:func:`~hierstl.sets._planar.hull`, :func:`~hierstl.sets._planar.cleanup`):
  a dropped point lies within the slack of the result (``INNER`` by at most the slack).
* **Differences** (``Polytope.difference``): a row of ``Q`` cuts ``P`` when ``P`` crosses it by
  more than the slack; with ``keep_thin=True`` (the over-cover of the complement used by the
  union ``⊖``) every row that crosses ``P`` at all cuts, so the cover loses nothing to the slack.
* **Emptiness** (closed-form and LP): a set is empty only when it is infeasible by more than the
  slack — an almost-empty set is kept as a flat (lower-dimensional) one, never dropped silently.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

from hierstl.errors import SetPrecisionError

__all__ = [
    "ATOL",
    "RTOL",
    "ZERO_ROW",
    "PARALLEL",
    "ANGLE_TOL",
    "DUPLICATE_RTOL",
    "LP_TOL",
    "HIGHS_FEASIBILITY",
    "FLAT_RADIUS",
    "UNIT_ROW",
    "SINGULAR_RTOL",
    "RANK_RTOL",
    "ORTHOGONAL_RTOL",
    "VERTEX_RANK",
    "ROW_DECIMALS",
    "BOX_RTOL",
    "VOLUME_RTOL",
    "VOLUME_ATOL",
    "ACTIVE_RTOL",
    "MULTIPLIER_TOL",
    "QP_TOL",
    "MIN_ACCEPTANCE",
    "MAX_COORDINATE",
    "slack",
    "rounding",
    "slack_scalar",
    "lp_margin",
    "interior_width",
    "check_offsets",
    "within_range",
]

ATOL: float = 1e-9
RTOL: float = 1e-12
ZERO_ROW: float = 1e-12
PARALLEL: float = 1e-12
ANGLE_TOL: float = 1e-14
DUPLICATE_RTOL: float = 1e-12
LP_TOL: float = 1e-7
HIGHS_FEASIBILITY: float = 1e-9
FLAT_RADIUS: float = 1e-7
UNIT_ROW: float = 1e-9
SINGULAR_RTOL: float = 1e-10
RANK_RTOL: float = 1e-12
ORTHOGONAL_RTOL: float = 1e-12
VERTEX_RANK: float = 1e-9
ROW_DECIMALS: int = 10
BOX_RTOL: float = 1e-7
VOLUME_RTOL: float = 1e-9
VOLUME_ATOL: float = 1e-12
ACTIVE_RTOL: float = 1e-6
MULTIPLIER_TOL: float = 1e-9
QP_TOL: float = 1e-10
MIN_ACCEPTANCE: float = 1e-6
MAX_COORDINATE: float = 1e7


def slack(b: np.ndarray | float) -> np.ndarray | float:
    """Allowed violation of normalized constraints with offsets ``b``: ``ATOL + RTOL·|b|``.

    Also the coincidence distance of points at coordinates of magnitude ``b`` (2-D kernels).

    Parameters
    ----------
    b : numpy.ndarray or float
        Normalized offsets (distances) or a coordinate scale, any shape.

    Returns
    -------
    numpy.ndarray or float
        The tolerance, same shape as ``b``.
    """
    return ATOL + RTOL * np.abs(b)


def rounding(b: np.ndarray | float) -> np.ndarray | float:
    """The rounding part of the slack, ``RTOL·|b|`` (what a cover that must lose nothing to the
    tolerance allows: ``Polytope.difference(keep_thin=True)``).

    Parameters
    ----------
    b : numpy.ndarray or float
        Offsets, any shape.

    Returns
    -------
    numpy.ndarray or float
        ``RTOL·|b|``, same shape.
    """
    return RTOL * np.abs(b)


@njit(cache=True)
def slack_scalar(b: float) -> float:  # pragma: no cover
    """:func:`slack` of one offset, for compiled kernels.

    Parameters
    ----------
    b : float
        The offset.

    Returns
    -------
    float
        ``ATOL + RTOL·|b|``.
    """
    return ATOL + RTOL * abs(b)


def lp_margin(scale: float) -> float:
    """Margin of LP-based decisions (emptiness, interior) for offsets of magnitude ``scale``.

    Parameters
    ----------
    scale : float
        The largest offset magnitude.

    Returns
    -------
    float
        ``ATOL·max(1, scale)`` (HiGHS's tolerances act on the scaled problem).
    """
    return ATOL * max(1.0, scale)


def interior_width(width: float, scale: float) -> float:
    """Width a set must exceed to have interior: ``width·slack(scale)``.

    Parameters
    ----------
    width : float
        Multiple of the slack (``10`` drops slivers, ``1`` for strict tests).
    scale : float
        Coordinate magnitude of the set.

    Returns
    -------
    float
        The threshold.
    """
    return width * float(slack(scale))


def check_offsets(values: Any, what: str) -> None:
    """Refuse finite offsets or coordinates beyond :data:`MAX_COORDINATE`.

    Parameters
    ----------
    values : numpy.ndarray
        Offsets or coordinates (infinite entries are ignored).
    what : str
        The operation, used in the error message.

    Raises
    ------
    SetPrecisionError
        If some finite ``|value| > MAX_COORDINATE``.
    """
    v = np.abs(np.asarray(values, dtype=float)).ravel()
    if v.size == 0:
        return
    big = np.isfinite(v) & (v > MAX_COORDINATE)
    if big.any():
        i = int(np.flatnonzero(big)[0])
        raise SetPrecisionError(
            f"{what}: offset or coordinate {v[i]:.9g} (entry {i}) is beyond MAX_COORDINATE = "
            f"{MAX_COORDINATE:g} (hierstl.sets.tolerance): at that scale double precision "
            f"cannot resolve the set to its tolerance ATOL = {ATOL:g}; rescale the problem "
            "(other units)"
        )


_F = TypeVar("_F", bound=Callable[..., Any])


def within_range(what: str, *, by_offsets: bool = True) -> Callable[[_F], _F]:
    """Decorate a set-valued method so that its result is refused (:func:`check_offsets`) when
    it reaches beyond :data:`MAX_COORDINATE`: ``box.translate([1e12, 0])`` raises
    :class:`~hierstl.errors.SetPrecisionError` naming ``what`` instead of returning a set whose
    membership tests would be answered wrongly.

    Parameters
    ----------
    what : str
        The operation, used in the error message (``"translate"``).
    by_offsets : bool, optional
        ``True`` (default): the result's offsets ``b`` are checked — right for results whose rows
        are images of the operands' facets (a translate, an image, a sum, a hull: a far facet
        is a far point of the set). ``False``: a bounded result of dimension ≤ 2 is checked by
        its coordinate bounds (its vertices) and anything else by its offsets — for preimages,
        whose normalized rows may put a redundant facet far away while the set stays near.

    Returns
    -------
    callable
        The decorator (the method's result must have offsets ``b``, ``dim``, ``is_bounded``
        and ``bounds``).
    """

    def decorate(method: _F) -> _F:
        @wraps(method)
        def checked(*args: Any, **kwargs: Any) -> Any:
            out = method(*args, **kwargs)
            if not by_offsets and out.dim <= 2 and out.is_bounded():
                if not out.is_empty():
                    check_offsets(np.concatenate(out.bounds()), f"{what} (result)")
            else:
                check_offsets(out.b, f"{what} (result)")
            return out

        return cast(_F, checked)

    return decorate
