"""Set algebra of :class:`hierstl.sets.Polytope` (internal): intersections, differences,
Minkowski sums and differences, affine images and preimages, projections, hulls, containment.

The bodies of the corresponding methods (their docstrings, with the soundness of each
operation, are on :class:`~hierstl.sets.Polytope`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _planar, polytope
from . import _polytope_queries as queries
from . import _representation as rep
from ._checks import check_matrix, check_vector
from .approximation import combine, flip
from .memory import guard_entries
from .tolerance import LP_TOL, slack

if TYPE_CHECKING:
    from .ball import Ball
    from .polytope import Polytope
    from .union import PolytopeUnion


def intersect(P, other: Polytope | PolytopeUnion) -> Polytope | PolytopeUnion:
    """The body of :meth:`Polytope.intersect` (see its docstring)."""
    from .union import PolytopeUnion

    if isinstance(other, PolytopeUnion):
        return other.intersect(P)
    if not isinstance(other, polytope.Polytope):
        raise TypeError(f"intersect: expected Polytope or PolytopeUnion, got {type(other)}")
    P._check_dim(other, "intersect")
    flag = combine(P.approximation, other.approximation)
    if P._cache.get("empty") or other._cache.get("empty"):
        return polytope.Polytope.empty(P.dim, flag)
    A = np.vstack((P.A, other.A))
    b = np.concatenate((P.b, other.b))
    return polytope.Polytope._raw(A, b, flag)


def difference(P, other: Polytope | PolytopeUnion, keep_thin: bool = False, *, _width: float = 10.0
) -> PolytopeUnion:
    """The body of :meth:`Polytope.difference` (see its docstring)."""
    from .union import PolytopeUnion

    if isinstance(other, PolytopeUnion):
        P._check_dim(other, "difference")
        pieces = [P]
        for q in other.pieces:
            nxt: list[Polytope] = []
            for p in pieces:
                nxt.extend(p.difference(q, keep_thin, _width=_width).pieces)
            pieces = nxt
        flag = combine(P.approximation, flip(other.approximation))
        return PolytopeUnion(tuple(p.with_approximation(flag) for p in pieces), P.dim, flag)
    if not isinstance(other, polytope.Polytope):
        raise TypeError(f"difference: unsupported operand {type(other).__name__}")
    P._check_dim(other, "difference")
    flag = combine(P.approximation, flip(other.approximation))
    if P.is_empty():
        return PolytopeUnion((), P.dim, flag)
    me = P.with_approximation(flag)
    if other.is_empty():
        return PolytopeUnion((me,), P.dim, flag)
    hull = queries.affine_hull(P)
    if hull is not None:
        x0, N = hull
        if N.shape[1] == 0:
            inside = other.contains(x0)
            return PolytopeUnion(() if inside else (me,), P.dim, flag)
        red = polytope.Polytope._from_rows(P.A @ N, P.b - P.A @ x0)
        red_q = other.preimage(N, x0)
        parts = red.difference(red_q, keep_thin, _width=_width)
        pieces = tuple(p.affine_image(N, x0).with_approximation(flag) for p in parts.pieces)
        return PolytopeUnion(pieces, P.dim, flag)
    # rows of Q that actually cut P
    h = np.asarray(P.support(other.A))
    cut = h > other.b + slack(other.b)
    if not cut.any():
        return PolytopeUnion((), P.dim, flag)  # P ⊆ Q
    Q = other.remove_redundancy() if other.n_constraints > 2 * other.dim + 4 else other
    h = np.asarray(P.support(Q.A))
    cut = np.flatnonzero(h > Q.b + slack(Q.b))
    pieces: list[Polytope] = []
    A_acc, b_acc = P.A, P.b
    inter = P.intersect(Q)
    if inter.is_empty() or not (keep_thin or queries.has_interior(inter, _width)):
        return PolytopeUnion((me,), P.dim, flag)
    for j in cut:
        A = np.vstack((A_acc, -Q.A[j : j + 1]))
        b = np.concatenate((b_acc, -Q.b[j : j + 1]))
        piece = polytope.Polytope._raw(A, b, flag)
        if not piece.is_empty() and (keep_thin or queries.has_interior(piece, _width)):
            pieces.append(piece.remove_redundancy())
        A_acc = np.vstack((A_acc, Q.A[j : j + 1]))
        b_acc = np.concatenate((b_acc, Q.b[j : j + 1]))
    return PolytopeUnion(tuple(pieces), P.dim, flag)


def minkowski_sum(P, other: Polytope) -> Polytope:
    """The body of :meth:`Polytope.minkowski_sum` (see its docstring)."""
    if not isinstance(other, polytope.Polytope):
        raise TypeError(
            f"minkowski_sum: expected a Polytope, got {type(other).__name__}; "
            "approximate a Ball with inner_polytope(n)/outer_polytope(n) first"
        )
    P._check_dim(other, "minkowski_sum")
    flag = combine(P.approximation, other.approximation)
    if P.is_empty() or other.is_empty():
        return polytope.Polytope.empty(P.dim, flag)
    if P.is_bounded() and other.is_bounded():
        if P.dim == 2:
            V = _planar.minkowski(P.vertices(), other.vertices())
            return polytope.Polytope._from_ccw(V, flag)
        VP, Q = P.vertices(), other.vertices()
        guard_entries(
            "minkowski_sum (candidate points p + q)", (len(VP), len(Q), P.dim),
            f"operands with {len(VP)} and {len(Q)} vertices and {P.n_constraints} and "
            f"{other.n_constraints} facets in {P.dim}-D",
        )
        S = (VP[:, None, :] + Q[None, :, :]).reshape(-1, P.dim)
        A, b, Vh = rep.hull_hrep(S)
        return polytope.Polytope._raw(A, b, flag, Vh)
    n = P.dim
    # {(z, x) : A_P x ≤ b_P, A_Q (z − x) ≤ b_Q}, eliminate x
    Al = np.vstack(
        (np.hstack((np.zeros((P.n_constraints, n)), P.A)), np.hstack((other.A, -other.A)))
    )
    bl = np.concatenate((P.b, other.b))
    A, b = rep.fourier_motzkin(Al, bl, n)
    return polytope.Polytope._from_rows(A, b, flag)



def affine_image(P, M: Any, c: Any = None) -> Polytope:
    """The body of :meth:`Polytope.affine_image` (see its docstring)."""
    M = check_matrix(M, "affine_image: M", (None, P.dim))
    k = M.shape[0]
    c = np.zeros(k) if c is None else check_vector(c, "affine_image: c", k)
    flag = P.approximation
    if P.is_empty():
        return polytope.Polytope.empty(k, flag)
    if k == P.dim:
        s = np.linalg.svd(M, compute_uv=False)
        if s[-1] > 1e-10 * max(1.0, s[0]):
            Minv = np.linalg.inv(M)
            V = None
            if "vertices" in P._cache:
                V = P._cache["vertices"] @ M.T + c
                if k == 2 and len(V) >= 3:
                    V = _planar.start_lowest(V if np.linalg.det(M) > 0 else V[::-1])
            A = P.A @ Minv
            b = P.b + A @ c
            nrm = np.linalg.norm(A, axis=1)
            return polytope.Polytope._raw(A / nrm[:, None], b / nrm, flag, V)
    if P.is_bounded():
        A, b, Vh = rep.hull_hrep(P.vertices() @ M.T + c)
        return polytope.Polytope._raw(A, b, flag, Vh)
    A, b = rep.project_rows(P.A, P.b, M, c)
    return polytope.Polytope._from_rows(A, b, flag)


def preimage(P, M: Any, c: Any = None) -> Polytope:
    """The body of :meth:`Polytope.preimage` (see its docstring)."""
    M = check_matrix(M, "preimage: M", (P.dim, None))
    c = np.zeros(P.dim) if c is None else check_vector(c, "preimage: c", P.dim)
    k = M.shape[1]
    flag = P.approximation
    if P._cache.get("empty"):
        return polytope.Polytope.empty(k, flag)
    A, b = P.A @ M, P.b - P.A @ c
    V = None
    if "vertices" in P._cache and k == P.dim:
        s = np.linalg.svd(M, compute_uv=False)
        if s[-1] > 1e-10 * max(1.0, s[0]):
            V = np.linalg.solve(M, (P._cache["vertices"] - c).T).T
            if k == 2 and len(V) >= 3:
                V = _planar.start_lowest(V if np.linalg.det(M) > 0 else V[::-1])
    return polytope.Polytope._from_rows(A, b, flag, V)


def pontryagin_difference(P, other: Polytope | Ball) -> Polytope:
    """The body of :meth:`Polytope.pontryagin_difference` (see its docstring)."""
    if not hasattr(other, "support") or not hasattr(other, "approximation"):
        raise TypeError(f"pontryagin_difference: unsupported operand {type(other).__name__}")
    P._check_dim(other, "pontryagin_difference")
    flag = combine(P.approximation, flip(other.approximation))
    if isinstance(other, polytope.Polytope) and other.is_empty():
        return polytope.Polytope.full(P.dim, flag)
    if P.is_empty():
        return polytope.Polytope.empty(P.dim, flag)
    if P.n_constraints == 0:
        return polytope.Polytope.full(P.dim, flag)
    h = np.asarray(other.support(P.A), dtype=float)
    return polytope.Polytope._from_rows(P.A, P.b - h, flag)


def project(P, dims: Sequence[int]) -> Polytope:
    """The body of :meth:`Polytope.project` (see its docstring)."""
    dims = list(dims)
    if (
        not dims
        or any(not (0 <= int(d) < P.dim) for d in dims)
        or len(set(dims)) != len(dims)
    ):
        raise ValueError(
            f"project: dims must be distinct indices in [0, {P.dim}), got {dims}"
        )
    M = np.eye(P.dim)[dims]
    return P.affine_image(M)


def convex_hull(P, *others: Polytope) -> Polytope:
    """The body of :meth:`Polytope.convex_hull` (see its docstring)."""
    sets = (P, *others)
    for s in sets:
        P._check_dim(s, "convex_hull")
        queries.require_bounded(s, "convex_hull")
    flag = combine(s.approximation for s in sets)
    pts = [s.vertices() for s in sets if not s.is_empty()]
    if not pts:
        return polytope.Polytope.empty(P.dim, flag)
    return polytope.Polytope.from_vertices(np.vstack(pts), flag)


def is_subset(P, other: Polytope | PolytopeUnion | Ball, strict: bool = False) -> bool:
    """The body of :meth:`Polytope.is_subset` (see its docstring)."""
    from .ball import Ball
    from .union import PolytopeUnion

    P._check_dim(other, "is_subset")
    if P.is_empty():
        return True
    if isinstance(other, polytope.Polytope):
        if other.is_empty():
            return False
        if other.n_constraints == 0:
            return True
        h = np.asarray(P.support(other.A))
        return bool(np.all(h <= other.b + slack(other.b) + LP_TOL * (P.dim > 2)))
    if isinstance(other, Ball):
        if not P.is_bounded():
            return False
        return bool(np.all(other.contains(P.vertices())))
    if isinstance(other, PolytopeUnion):
        return subset_of_union(P, other, strict)
    raise TypeError(f"is_subset: unsupported operand {type(other).__name__}")


def subset_of_union(P: Polytope, U: PolytopeUnion, strict: bool = False) -> bool:
    from .union import PolytopeUnion

    if any(P.is_subset(q) for q in U.pieces):
        return True
    hull = queries.affine_hull(P)
    if hull is not None:
        x0, N = hull
        if N.shape[1] == 0:
            return bool(U.contains(x0))
        red = polytope.Polytope._from_rows(P.A @ N, P.b - P.A @ x0)
        pieces = tuple(q.preimage(N, x0) for q in U.pieces)
        pieces = tuple(q for q in pieces if not q.is_empty())
        return subset_of_union(red, PolytopeUnion(pieces, N.shape[1]), strict)
    rest = P.difference(U, _width=1.0 if strict else 10.0)
    return rest.is_empty()


def translate(P, t: Any) -> Polytope:
    """The body of :meth:`Polytope.translate` (see its docstring)."""
    t = check_vector(t, "translate: t", P.dim)
    V = P._cache.get("vertices")
    return polytope.Polytope._raw(
        P.A, P.b + P.A @ t, P.approximation, None if V is None else V + t
    )
