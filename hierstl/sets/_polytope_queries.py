"""Queries of one :class:`hierstl.sets.Polytope` (internal): membership, support function,
vertices, boundedness, bounds, affine hull, interior, redundancy removal.

Pure functions of the set's public API (``A``, ``b``, ``dim``, ``vertices()``, …) and of the
cached arrays the class passes in; the class owns its cache and stores what these return. This
module imports :mod:`hierstl.sets.polytope` for typing only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from hierstl.errors import ArgumentError

from . import _lp, _planar
from . import _representation as rep
from ._set_interface import directions_argument, points_argument
from .memory import chunk_rows, guard_vertices
from .tolerance import FLAT_RADIUS, interior_width, lp_margin, slack

if TYPE_CHECKING:
    from .polytope import Polytope


def contains(P: Polytope, points: Any, known_empty: bool, At: np.ndarray,
             b_tol: np.ndarray, edges: Any = None) -> np.ndarray | bool:
    """The body of :meth:`Polytope.contains`: points against the rows ``At`` (``Aᵀ``) relaxed
    to the tolerant offsets ``b_tol``; in 2-D (``edges`` of the polygon given) a point that
    passes only the relaxed rows is inside when it lies within the slack of the polygon."""
    p = points_argument(points, "contains: points", P.dim)
    if known_empty:
        out = np.zeros(p.shape[:-1], dtype=bool)
    else:
        m = P.n_constraints
        X = p.reshape(-1, P.dim)
        rows = chunk_rows(
            m, "contains (points × facets)", (X.shape[0], m),
            f"{X.shape[0]} points against {m} facets in {P.dim}-D",
        )
        if X.shape[0] <= rows:
            flat = _inside(P, X, At, b_tol, edges)
        else:
            flat = np.concatenate([_inside(P, X[s : s + rows], At, b_tol, edges)
                                   for s in range(0, X.shape[0], rows)])  # chunked, exact
        out = flat.reshape(p.shape[:-1])
    return bool(out) if p.ndim == 1 else out


def _inside(P: Polytope, X: np.ndarray, At: np.ndarray, b_tol: np.ndarray,
            edges: Any) -> np.ndarray:
    """Membership of the points ``X`` (k, n): relaxed rows, then (2-D) the Euclidean test of the
    points that pass only the relaxed rows."""
    Y = X @ At
    ok = (Y <= b_tol).all(axis=1)
    if edges is not None and ok.any():
        band = np.flatnonzero(ok & (Y > P.b).any(axis=1))
        if band.size:
            reach = float(slack(np.max(np.abs(P.b))))
            ok[band] = _planar.distance(edges, X[band]) <= reach
    return ok


def support(P: Polytope, directions: Any, V: np.ndarray | None) -> np.ndarray | float:
    """The body of :meth:`Polytope.support`; ``V`` the vertices when cheap, else ``None``."""
    d = directions_argument(directions, "support: directions", P.dim)
    single = d.ndim == 1
    D = d.reshape(-1, P.dim)
    if P.is_empty():
        out = np.full(D.shape[0], -np.inf)
    elif V is None:
        out = _lp.support(P.A, P.b, D)
    else:  # chunked over directions below MAX_DENSE_ENTRIES (exact)
        k = len(V)
        rows = chunk_rows(
            k, "support (directions × vertices)", (D.shape[0], k),
            f"{D.shape[0]} directions against {k} vertices and "
            f"{P.n_constraints} facets in {P.dim}-D",
        )
        out = np.concatenate(
            [(D[s : s + rows] @ V.T).max(axis=1) for s in range(0, D.shape[0], rows)]
        )
    return float(out[0]) if single else out


def irredundant_rows(P: Polytope) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Irredundant rows of a nonempty ``P`` and the vertices when they come with them:
    ``(A, b, V or None)`` (the body of :meth:`Polytope.remove_redundancy`)."""
    if P.is_bounded() and (P.dim <= 2):
        return rep.hull_hrep(P.vertices())
    if P.is_bounded():
        c, r = _lp.deepest_point(P.A, P.b)
        if r > FLAT_RADIUS:
            D = P.A / (P.b - P.A @ c)[:, None]
            try:
                idx = np.sort(ConvexHull(D).vertices)
                A, b = rep.unique_rows(P.A[idx], P.b[idx])
                return A, b, None
            except QhullError:
                pass
    A, b = rep.unique_rows(P.A, P.b)
    keep = rep.irredundant_lp(A, b)
    return A[keep], b[keep], None


def affine_hull(P: Polytope) -> tuple[np.ndarray, np.ndarray] | None:
    """The body of :meth:`Polytope.affine_hull` (see its docstring)."""
    if P.dim == 2 and P.is_bounded():
        V = P.vertices()
        if len(V) >= 3:
            return None
        if len(V) == 2:
            d = (V[1] - V[0]) / np.linalg.norm(V[1] - V[0])
            return V[0].copy(), d.reshape(2, 1)
        return V[0].copy(), np.zeros((2, 0))
    _, r = _lp.deepest_point(P.A, P.b, r_max=1.0)
    if r > FLAT_RADIUS:
        return None
    eq = rep.implicit_equalities(P.A, P.b)
    if not eq.any():
        return None
    x0, N, _ = rep.affine_param(P.A[eq], P.b[eq])
    return x0, N


def has_interior(P: Polytope, width: float = 10.0) -> bool:
    """Nonempty interior: a width (2·area/perimeter in 2-D, Chebyshev radius otherwise) above
    ``interior_width(width, scale)`` (:mod:`.tolerance`)."""
    if P.is_empty():
        return False
    if P.dim == 2 and P.is_bounded():
        V = P.vertices()
        if len(V) < 3:
            return False
        scale = float(np.max(np.abs(V)))
        return 2 * _planar.area(V) / _planar.perimeter(V) > interior_width(width, scale)
    _, r = _lp.deepest_point(P.A, P.b, r_max=1.0)
    return r > width * lp_margin(float(np.max(np.abs(P.b))) if P.b.size else 1.0)


def vertices(P: Polytope) -> np.ndarray:
    """The vertices of a bounded (or known empty) ``P`` (the body of :meth:`Polytope.vertices`)."""
    require_bounded(P, "vertices")
    guard_vertices("vertices", P.A.shape[0], P.dim)
    return rep.vertices(P.A, P.b)


def bounds_lp(P: Polytope) -> tuple[np.ndarray, np.ndarray]:
    """Coordinate bounds by one LP per coordinate and sign (unbounded sets: infinite)."""
    E = np.eye(P.dim)
    hi = np.asarray(P.support(E), dtype=float).reshape(P.dim)
    lo = -np.asarray(P.support(-E), dtype=float).reshape(P.dim)
    return lo, hi


def require_bounded(P: Polytope, what: str) -> None:
    """Raise ``ValueError`` naming ``what`` if ``P`` is unbounded."""
    if not P.is_bounded():
        raise ArgumentError(f"{what}: the polyhedron is unbounded ({P!r})")
