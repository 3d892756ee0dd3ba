"""Metric queries of :class:`hierstl.sets.Polytope` (internal): Euclidean projection, uniform
sampling, Chebyshev ball, volume.

Pure functions of the set's public API and of the cached data the class passes in (the class
owns its cache); this module imports :mod:`hierstl.sets.polytope` for typing only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from hierstl._validation import integer_at_least
from hierstl.errors import SetPrecisionError

from . import _lp, _planar
from . import _polytope_queries as polytope_queries
from . import _representation as rep
from .tolerance import MIN_ACCEPTANCE, QP_TOL, slack

if TYPE_CHECKING:
    from .polytope import Polytope


def projection_qp(P: Polytope) -> tuple[Any, Any, Any]:
    """The parametrized cvxpy problem ``min ‖x − y‖² s.t. A x ≤ b`` of ``P``: ``(problem, x,
    y)`` (built once per polytope; the class caches it)."""
    import cvxpy as cp

    x = cp.Variable(P.dim)
    prm = cp.Parameter(P.dim)
    cons = [P.A @ x <= P.b] if P.n_constraints else []
    return cp.Problem(cp.Minimize(cp.sum_squares(x - prm)), cons), x, prm


def closest_qp(P: Polytope, points: np.ndarray, qp: tuple[Any, Any, Any]) -> np.ndarray:
    """Euclidean projections of ``points`` (k, n) on ``P`` by the QP ``qp`` (Clarabel),
    polished on the active rows."""
    prob, x, prm = qp
    out = np.empty_like(points)
    tol = slack(P.b)
    for k, q in enumerate(points):
        if np.all(P.A @ q <= P.b + tol):
            out[k] = q
            continue
        prm.value = q
        prob.solve(solver="CLARABEL", tol_gap_abs=QP_TOL, tol_gap_rel=QP_TOL, tol_feas=QP_TOL)
        if prob.status not in ("optimal", "optimal_inaccurate"):
            raise RuntimeError(f"closest_point: QP status {prob.status}")
        out[k] = rep.polish_projection(P.A, P.b, q, np.asarray(x.value))
    return out


def clip_interval(P: Polytope, points: np.ndarray) -> np.ndarray:
    """Projection on a 1-D set (clipping to its interval)."""
    lo, hi = rep.interval(P.A, P.b)
    return np.clip(points, lo, hi)


def sample(P: Polytope, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """The body of :meth:`Polytope.sample` (see its docstring)."""
    n = integer_at_least(n, "sample: n", 0)
    rng = np.random.default_rng(rng)
    if P.is_empty():
        raise ValueError("sample: the polytope is empty")
    polytope_queries.require_bounded(P, "sample")
    if not polytope_queries.has_interior(P):
        raise ValueError("sample: the polytope is lower-dimensional (no uniform measure)")
    lo, hi = P.bounds()
    ratio = P.volume() / float(np.prod(hi - lo))
    return rejection_sample(lambda X: np.all(X @ P.A.T <= P.b, axis=1), lo, hi, ratio, n, rng)


def rejection_sample(inside: Any, lo: np.ndarray, hi: np.ndarray, ratio: float, n: int,
                     rng: np.random.Generator) -> np.ndarray:
    """``n`` uniform samples of a set inside the finite box ``[lo, hi]``, by rejection.

    ``inside(X)`` says which rows of ``X`` (box points) lie in the set; ``ratio`` is the set's
    volume over the box's: it sizes the batches, and a ratio below ``MIN_ACCEPTANCE``
    (:mod:`.tolerance`) is refused with a ``ValueError`` (the loop would not end in time).
    """
    if ratio < MIN_ACCEPTANCE:
        raise ValueError(f"sample: rejection acceptance rate too small ({ratio:.2e})")
    out: list[np.ndarray] = []
    got = 0
    while got < n:
        k = int(1.2 * (n - got) / ratio) + 16
        X = rng.uniform(lo, hi, size=(k, len(lo)))
        X = X[inside(X)]
        out.append(X)
        got += len(X)
    return np.vstack(out)[:n] if out else np.empty((0, len(lo)))


def chebyshev_center(P: Polytope) -> tuple[np.ndarray, float]:
    """Center and radius of the largest inscribed ball (the body of
    :meth:`Polytope.chebyshev_ball`)."""
    if P.is_empty():
        raise ValueError("chebyshev_ball: the polytope is empty")
    x, r = _lp.deepest_point(P.A, P.b)
    if not np.isfinite(r):
        raise ValueError("chebyshev_ball: unbounded polyhedron, the radius is infinite")
    return x, max(r, 0.0)


def volume(P: Polytope) -> float:
    """Lebesgue volume of ``P`` (the body of :meth:`Polytope.volume`; the class caches it)."""
    if P.is_empty():
        return 0.0
    if not P.is_bounded():
        return np.inf
    V = P.vertices()
    if P.dim == 1:
        return float(V.max() - V.min())
    if P.dim == 2:
        return _planar.area(V)
    if P.affine_hull() is not None:
        return 0.0
    try:  # about the centroid: qhull's precision is relative to the coordinates
        return float(ConvexHull(V - V.mean(axis=0)).volume)
    except QhullError as exc:
        first = next((ln for ln in str(exc).splitlines() if ln.strip()), "")
        raise SetPrecisionError(
            f"volume: qhull failed on a {P.dim}-D polytope with {len(V)} vertices "
            f"(numerically degenerate at this scale; no inexact volume is returned): {first}"
        ) from None
