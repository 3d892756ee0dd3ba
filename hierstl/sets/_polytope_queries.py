"""Queries of one :class:`hierstl.sets.Polytope` (internal): membership, support function,
vertices, emptiness, boundedness, bounds, affine hull, interior, redundancy removal, equality.

The bodies of the corresponding methods (documented on :class:`~hierstl.sets.Polytope`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from . import _lp, _planar, polytope
from . import _representation as rep
from ._checks import as_float_array, points_arg, readonly
from .memory import chunk_rows
from .tolerance import ATOL, slack

if TYPE_CHECKING:
    from .polytope import Polytope


def contains(P, points: Any) -> np.ndarray | bool:
    """The body of :meth:`Polytope.contains` (see its docstring)."""
    p = points_arg(points, "contains: points")
    if p.ndim == 0 or p.shape[-1] != P.dim:
        raise ValueError(f"contains: points must have shape (..., {P.dim}), got {p.shape}")
    if np.isnan(p).any():
        raise ValueError("contains: points contain NaN")
    if P._cache.get("empty"):
        out = np.zeros(p.shape[:-1], dtype=bool)
    else:
        m = P.n_constraints
        X = p.reshape(-1, P.dim)
        rows = chunk_rows(
            m, "contains (points × facets)", (X.shape[0], m),
            f"{X.shape[0]} points against {m} facets in {P.dim}-D",
        )
        if X.shape[0] <= rows:
            out = (p @ rows_transposed(P) <= tolerant_offsets(P)).all(axis=-1)
        else:  # chunked over points below MAX_DENSE_ENTRIES (exact)
            flat = np.empty(X.shape[0], dtype=bool)
            for s in range(0, X.shape[0], rows):
                block = X[s : s + rows] @ rows_transposed(P)
                flat[s : s + rows] = (block <= tolerant_offsets(P)).all(axis=1)
            out = flat.reshape(p.shape[:-1])
    return bool(out) if p.ndim == 1 else out


def support(P, directions: Any) -> np.ndarray | float:
    """The body of :meth:`Polytope.support` (see its docstring)."""
    d = as_float_array(directions, "support: directions")
    single = d.ndim == 1
    D = d.reshape(-1, d.shape[-1]) if d.ndim else d
    if d.ndim not in (1, 2) or D.shape[1] != P.dim:
        raise ValueError(
            f"support: directions must have shape ({P.dim},) or (k, {P.dim}), "
            f"got {d.shape}"
        )
    if not np.all(np.isfinite(D)):
        raise ValueError("support: directions must be finite")
    if P.is_empty():
        out = np.full(D.shape[0], -np.inf)
    else:
        V = vertices_if_cheap(P)
        if V is None:
            out = _lp.support(P.A, P.b, D)
        else:  # chunked over directions below MAX_DENSE_ENTRIES (exact)
            k = len(V)
            rows = chunk_rows(
                k, "support (directions × vertices)", (D.shape[0], k),
                f"{D.shape[0]} directions against {k} vertices and "
                f"{P.n_constraints} facets in {P.dim}-D",
            )
            if D.shape[0] <= rows:
                out = (D @ V.T).max(axis=1)
            else:
                out = np.concatenate(
                    [(D[s : s + rows] @ V.T).max(axis=1) for s in range(0, D.shape[0], rows)]
                )
    return float(out[0]) if single else out


def remove_redundancy(P) -> Polytope:
    """The body of :meth:`Polytope.remove_redundancy` (see its docstring)."""
    flag = P.approximation
    if P.is_empty():
        return polytope.Polytope.empty(P.dim, flag)
    if P._cache.get("irredundant"):
        return P
    if P.is_bounded() and (P.dim <= 2):
        V = P.vertices()
        A, b, Vh = rep.hull_hrep(V)
        return polytope.Polytope._raw(A, b, flag, Vh, irredundant=True)
    if P.is_bounded():
        c, r = _lp.deepest_point(P.A, P.b)
        if r > rep.FLAT:
            D = P.A / (P.b - P.A @ c)[:, None]
            try:
                idx = np.sort(ConvexHull(D).vertices)
                A, b = rep.unique_rows(P.A[idx], P.b[idx])
                V = P._cache.get("vertices")
                return polytope.Polytope._raw(A, b, flag, V, irredundant=True)
            except QhullError:
                pass
    A, b = rep.unique_rows(P.A, P.b)
    keep = rep.irredundant_lp(A, b)
    V = P._cache.get("vertices")
    return polytope.Polytope._raw(A[keep], b[keep], flag, V, irredundant=True)


def affine_hull(P) -> tuple[np.ndarray, np.ndarray] | None:
    """``None`` if full-dimensional, else ``(x0, N)`` with the set inside ``x0 + span N``."""
    c = P._cache
    if "affine_hull" not in c:
        if P.dim == 2 and P.is_bounded():
            V = P.vertices()
            if len(V) >= 3:
                c["affine_hull"] = None
            elif len(V) == 2:
                d = (V[1] - V[0]) / np.linalg.norm(V[1] - V[0])
                c["affine_hull"] = (V[0].copy(), d.reshape(2, 1))
            else:
                c["affine_hull"] = (V[0].copy(), np.zeros((2, 0)))
        else:
            _, r = _lp.deepest_point(P.A, P.b, r_max=1.0)
            if r > rep.FLAT:
                c["affine_hull"] = None
            else:
                eq = rep.implicit_equalities(P.A, P.b)
                if not eq.any():
                    c["affine_hull"] = None
                else:
                    x0, N, _ = rep.affine_param(P.A[eq], P.b[eq])
                    c["affine_hull"] = (x0, N)
    return c["affine_hull"]


def has_interior(P, width: float = 10.0) -> bool:
    """Nonempty interior: a width (2·area/perimeter in 2-D, Chebyshev radius otherwise) above
    ``width·ATOL·scale``."""
    if P.is_empty():
        return False
    if P.dim == 2 and P.is_bounded():
        V = P.vertices()
        if len(V) < 3:
            return False
        return 2 * _planar.area(V) / _planar.perimeter(V) > width * ATOL * max(
            1.0, float(np.max(np.abs(V)))
        )
    _, r = _lp.deepest_point(P.A, P.b, r_max=1.0)
    return r > width * ATOL * max(1.0, float(np.max(np.abs(P.b))) if P.b.size else 1.0)


def vertices(P) -> np.ndarray:
    """The body of :meth:`Polytope.vertices` (see its docstring)."""
    c = P._cache
    if "vertices" not in c:
        if c.get("empty"):
            c["vertices"] = readonly(np.empty((0, P.dim)))
        else:
            require_bounded(P, "vertices")
            c["vertices"] = readonly(rep.vertices(P.A, P.b))
            c["empty"] = len(c["vertices"]) == 0
    return c["vertices"]


def is_empty(P) -> bool:
    """The body of :meth:`Polytope.is_empty` (see its docstring)."""
    c = P._cache
    if "empty" not in c:
        if P.dim == 2 and rep.recession_trivial(P.A):
            c["bounded"] = True
            c["empty"] = len(P.vertices()) == 0
        else:
            c["empty"] = rep.is_empty(P.A, P.b)
    return c["empty"]


def is_bounded(P) -> bool:
    """The body of :meth:`Polytope.is_bounded` (see its docstring)."""
    c = P._cache
    if "bounded" not in c:
        if rep.recession_trivial(P.A):
            c["bounded"] = True
        else:
            c["bounded"] = P.is_empty()
    return c["bounded"]


def bounds(P) -> tuple[np.ndarray, np.ndarray]:
    """The body of :meth:`Polytope.bounds` (see its docstring)."""
    c = P._cache
    if "bounds" not in c:
        V = vertices_if_cheap(P)
        if V is not None and len(V):
            c["bounds"] = (V.min(axis=0), V.max(axis=0))
        else:
            c["bounds"] = bounds_lp(P)
    return c["bounds"]


def bounds_lp(P) -> tuple[np.ndarray, np.ndarray]:
    """Coordinate bounds by one LP per coordinate and sign (unbounded sets: infinite)."""
    E = np.eye(P.dim)
    hi = np.asarray(P.support(E), dtype=float).reshape(P.dim)
    lo = -np.asarray(P.support(-E), dtype=float).reshape(P.dim)
    return lo, hi


def equals(P, other: Polytope) -> bool:
    """The body of :meth:`Polytope.equals` (see its docstring)."""
    return P.is_subset(other) and other.is_subset(P)


def vertices_if_cheap(P) -> np.ndarray | None:
    """The vertices if cached or cheap to enumerate (bounded, dimension ≤ 6), else ``None``."""
    if "vertices" in P._cache:
        return P._cache["vertices"]
    if P.dim <= 6 and P.is_bounded():
        return P.vertices()
    return None


def rows_transposed(P) -> np.ndarray:
    """``Aᵀ``, contiguous (cached)."""
    c = P._cache
    if "At" not in c:
        c["At"] = np.ascontiguousarray(P.A.T)
    return c["At"]


def tolerant_offsets(P) -> np.ndarray:
    """Offsets relaxed by the layer tolerance, ``b + slack(b)`` (cached)."""
    c = P._cache
    if "b_tol" not in c:
        c["b_tol"] = P.b + slack(P.b)
    return c["b_tol"]


def bounding_box(P) -> Polytope:
    """The body of :meth:`Polytope.bounding_box` (see its docstring)."""
    if P.is_empty():
        return polytope.Polytope.empty(P.dim, P.approximation)
    lo, hi = P.bounds()
    return polytope.Polytope.box(lo, hi, P.approximation)


def require_bounded(P, what: str) -> None:
    """Raise ``ValueError`` naming ``what`` if ``P`` is unbounded."""
    if not P.is_bounded():
        raise ValueError(f"{what}: the polyhedron is unbounded ({P!r})")
