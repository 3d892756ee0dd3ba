"""Metric queries of :class:`hierstl.sets.Polytope` (internal): Euclidean projection, uniform
sampling, Chebyshev ball, volume.

The bodies of the corresponding methods (documented on :class:`~hierstl.sets.Polytope`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull

from . import _lp, _planar
from . import _polytope_queries as queries
from . import _representation as rep
from ._checks import check_count, points_arg
from .tolerance import slack

if TYPE_CHECKING:
    from .ball import Ball


def closest_point(P, points: Any) -> np.ndarray:
    """The body of :meth:`Polytope.closest_point` (see its docstring)."""
    p = points_arg(points, "closest_point: points")
    if p.ndim not in (1, 2) or p.shape[-1] != P.dim:
        raise ValueError(
            f"closest_point: points must have shape ({P.dim},) or (k, {P.dim}), "
            f"got {p.shape}"
        )
    if not np.isfinite(p).all():
        raise ValueError("closest_point: points must be finite")
    edges = P._cache.get("edges")
    if edges is not None:  # hot path (2-D, bounded, nonempty; edges cached)
        At, b_tol = queries.rows_transposed(P), queries.tolerant_offsets(P)
        if p.ndim == 1:
            return _planar.closest_point_single(edges, At, b_tol, p)
        return _planar.closest_point(edges, At, b_tol, p)
    if P.is_empty():
        raise ValueError("closest_point: the polytope is empty")
    pts = p.reshape(-1, P.dim)
    if P.dim == 2 and P.is_bounded():
        edges = P._cache["edges"] = _planar.edge_data(P.vertices())
        At, b_tol = queries.rows_transposed(P), queries.tolerant_offsets(P)
        out = _planar.closest_point(edges, At, b_tol, pts)
    elif P.dim == 1:
        lo, hi = rep.interval(P.A, P.b)
        out = np.clip(pts, lo, hi)
    else:
        out = closest_qp(P, pts)
    return out[0] if p.ndim == 1 else out



def closest_qp(P, points: np.ndarray) -> np.ndarray:
    """Euclidean projections of ``points`` (k, n) on ``P`` by a QP (Clarabel through a cvxpy
    problem cached on ``P``, built once), polished on the active rows."""
    import cvxpy as cp

    if "qp" not in P._cache:
        x = cp.Variable(P.dim)
        prm = cp.Parameter(P.dim)
        cons = [P.A @ x <= P.b] if P.n_constraints else []
        prob = cp.Problem(cp.Minimize(cp.sum_squares(x - prm)), cons)
        P._cache["qp"] = (prob, x, prm)
    prob, x, prm = P._cache["qp"]
    out = np.empty_like(points)
    tol = slack(P.b)
    for k, q in enumerate(points):
        if np.all(P.A @ q <= P.b + tol):
            out[k] = q
            continue
        prm.value = q
        prob.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
        if prob.status not in ("optimal", "optimal_inaccurate"):
            raise RuntimeError(f"closest_point: QP status {prob.status}")
        out[k] = rep.polish_projection(P.A, P.b, q, np.asarray(x.value))
    return out

def sample(P, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """The body of :meth:`Polytope.sample` (see its docstring)."""
    n = check_count(n, "sample: n")
    rng = np.random.default_rng(rng)
    if P.is_empty():
        raise ValueError("sample: the polytope is empty")
    queries.require_bounded(P, "sample")
    if not queries.has_interior(P):
        raise ValueError("sample: the polytope is lower-dimensional (no uniform measure)")
    lo, hi = P.bounds()
    ratio = P.volume() / float(np.prod(hi - lo))
    if ratio < 1e-6:
        raise ValueError(f"sample: rejection acceptance rate too small ({ratio:.2e})")
    out: list[np.ndarray] = []
    got = 0
    while got < n:
        k = int(1.2 * (n - got) / ratio) + 16
        X = rng.uniform(lo, hi, size=(k, P.dim))
        X = X[np.all(X @ P.A.T <= P.b, axis=1)]
        out.append(X)
        got += len(X)
    return np.vstack(out)[:n] if out else np.empty((0, P.dim))


def chebyshev_ball(P) -> Ball:
    """The body of :meth:`Polytope.chebyshev_ball` (see its docstring)."""
    from .ball import Ball

    if P.is_empty():
        raise ValueError("chebyshev_ball: the polytope is empty")
    x, r = _lp.deepest_point(P.A, P.b)
    if not np.isfinite(r):
        raise ValueError("chebyshev_ball: unbounded polyhedron, the radius is infinite")
    return Ball(x, max(r, 0.0), P.approximation)


def volume(P) -> float:
    """Lebesgue volume of ``P``, cached on it (the body of :meth:`Polytope.volume`)."""
    c = P._cache
    if "volume" not in c:
        c["volume"] = _volume(P)
    return c["volume"]


def _volume(P) -> float:
    if P.is_empty():
        return 0.0
    if not P.is_bounded():
        return np.inf
    V = P.vertices()
    if P.dim == 1:
        return float(V.max() - V.min())
    if P.dim == 2:
        return _planar.area(V)
    if queries.affine_hull(P) is not None:
        return 0.0
    return float(ConvexHull(V).volume)
