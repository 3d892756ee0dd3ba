"""Set algebra of :class:`hierstl.sets.Polytope` (internal): differences, Minkowski sums and
differences, affine images and preimages, projections, hulls, containment.

The bodies of the corresponding methods (their docstrings, with the soundness of each
operation, are on :class:`~hierstl.sets.Polytope`). Pure functions of the operands' public API
and of the cached vertices the class passes in (``V``: the vertices if known, else ``None``);
results are built through ``type(P)``'s public constructors. Unions enter and leave as
sequences of pieces: the class wraps them. This module imports :mod:`hierstl.sets.polytope`
for typing only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from hierstl._validation import as_matrix, as_vector, same_dimension

from . import _planar
from . import _polytope_construction as construction
from . import _polytope_queries as polytope_queries
from . import _representation as rep
from .approximation import Approximation, combine, flip
from .memory import guard_entries
from .tolerance import LP_TOL, SINGULAR_RTOL, rounding, slack

if TYPE_CHECKING:
    from .polytope import Polytope


def difference_pieces(P: Polytope, other: Polytope, keep_thin: bool, width: float,
                      flag: Approximation) -> list[Polytope]:
    """Pieces of ``cl(P \\ Q)`` for a polytope ``Q`` (the body of :meth:`Polytope.difference`),
    flagged ``flag``."""
    cls = type(P)
    if P.is_empty():
        return []
    me = P.with_approximation(flag)
    if other.is_empty():
        return [me]
    hull = P.affine_hull()
    if hull is not None:
        x0, N = hull
        if N.shape[1] == 0:
            return [] if other.contains(x0) else [me]
        red = construction.from_rows(cls, P.A @ N, P.b - P.A @ x0)
        parts = red.difference(other.preimage(N, x0), keep_thin, _width=width)
        return [p.affine_image(N, x0).with_approximation(flag) for p in parts.pieces]
    # rows of Q that actually cut P: by more than the slack, or (keep_thin: a cover that loses
    # nothing) by more than the rounding
    margin = rounding if keep_thin else slack
    h = np.asarray(P.support(other.A))
    if not np.any(h > other.b + margin(other.b)):
        return []  # P ⊆ Q
    Q = other.remove_redundancy() if other.n_constraints > 2 * other.dim + 4 else other
    h = np.asarray(P.support(Q.A))
    cut = np.flatnonzero(h > Q.b + margin(Q.b))
    inter = P.intersect(Q)
    if inter.is_empty():
        return [me]
    if (not keep_thin and polytope_queries.has_interior(P, width)
            and not polytope_queries.has_interior(inter, width)):
        return [me]  # P and Q only touch (a thin P is cut, its pieces dropped below)
    pieces: list[Polytope] = []
    A_acc, b_acc = P.A, P.b
    for j in cut:
        A = np.vstack((A_acc, -Q.A[j : j + 1]))
        b = np.concatenate((b_acc, -Q.b[j : j + 1]))
        piece = cls.from_normalized(A, b, flag, check=False)
        if not piece.is_empty() and (keep_thin or polytope_queries.has_interior(piece, width)):
            pieces.append(piece.remove_redundancy())
        A_acc = np.vstack((A_acc, Q.A[j : j + 1]))
        b_acc = np.concatenate((b_acc, Q.b[j : j + 1]))
    return pieces


def minkowski_sum(P: Polytope, other: Polytope) -> Polytope:
    """The body of :meth:`Polytope.minkowski_sum` (see its docstring)."""
    cls = type(P)
    if not isinstance(other, cls):
        raise TypeError(
            f"minkowski_sum: expected a Polytope, got {type(other).__name__}; "
            "approximate a Ball with inner_polytope(n)/outer_polytope(n) first"
        )
    same_dimension(other, P.dim, "minkowski_sum")
    flag = combine(P.approximation, other.approximation)
    if P.is_empty() or other.is_empty():
        return cls.empty(P.dim, flag)
    if P.is_bounded() and other.is_bounded():
        if P.dim == 2:
            return construction.from_ccw(cls, _planar.minkowski(P.vertices(), other.vertices()),
                                         flag)
        VP, Q = P.vertices(), other.vertices()
        guard_entries(
            "minkowski_sum (candidate points p + q)", (len(VP), len(Q), P.dim),
            f"operands with {len(VP)} and {len(Q)} vertices and {P.n_constraints} and "
            f"{other.n_constraints} facets in {P.dim}-D",
        )
        S = (VP[:, None, :] + Q[None, :, :]).reshape(-1, P.dim)
        A, b, Vh = rep.hull_hrep(S)
        return cls.from_normalized(A, b, flag, Vh, check=False)
    n = P.dim
    # {(z, x) : A_P x ≤ b_P, A_Q (z − x) ≤ b_Q}, eliminate x
    Al = np.vstack(
        (np.hstack((np.zeros((P.n_constraints, n)), P.A)), np.hstack((other.A, -other.A)))
    )
    bl = np.concatenate((P.b, other.b))
    A, b = rep.fourier_motzkin(Al, bl, n)
    return construction.from_rows(cls, A, b, flag)


def _invertible(M: np.ndarray) -> bool:
    s = np.linalg.svd(M, compute_uv=False)
    return bool(s[-1] > SINGULAR_RTOL * max(1.0, s[0]))


def _mapped_cycle(V: np.ndarray, M: np.ndarray) -> np.ndarray:
    """A mapped 2-D CCW cycle, kept CCW (reversed by an orientation-reversing map)."""
    if len(V) >= 3 and V.shape[1] == 2:
        return _planar.start_lowest(V if np.linalg.det(M) > 0 else V[::-1])
    return V


def affine_image(P: Polytope, M: Any, c: Any, V: np.ndarray | None) -> Polytope:
    """The body of :meth:`Polytope.affine_image` (see its docstring)."""
    cls = type(P)
    M = as_matrix(M, "affine_image: M", cols=P.dim)
    k = M.shape[0]
    c = np.zeros(k) if c is None else as_vector(c, "affine_image: c", k)
    flag = P.approximation
    if P.is_empty():
        return cls.empty(k, flag)
    if k == P.dim and _invertible(M):
        A = P.A @ np.linalg.inv(M)
        b = P.b + A @ c
        nrm = np.linalg.norm(A, axis=1)
        Vm = None if V is None else _mapped_cycle(V @ M.T + c, M)
        return cls.from_normalized(A / nrm[:, None], b / nrm, flag, Vm, check=False)
    if P.is_bounded():
        A, b, Vh = rep.hull_hrep(P.vertices() @ M.T + c)
        return cls.from_normalized(A, b, flag, Vh, check=False)
    A, b = rep.project_rows(P.A, P.b, M, c)
    return construction.from_rows(cls, A, b, flag)


def preimage(P: Polytope, M: Any, c: Any, V: np.ndarray | None, known_empty: bool) -> Polytope:
    """The body of :meth:`Polytope.preimage` (see its docstring)."""
    cls = type(P)
    M = as_matrix(M, "preimage: M", rows=P.dim)
    c = np.zeros(P.dim) if c is None else as_vector(c, "preimage: c", P.dim)
    k = M.shape[1]
    flag = P.approximation
    if known_empty:
        return cls.empty(k, flag)
    A, b = P.A @ M, P.b - P.A @ c
    Vm = None
    if V is not None and k == P.dim and _invertible(M):
        Vm = _mapped_cycle(np.linalg.solve(M, (V - c).T).T, M)
    return construction.from_rows(cls, A, b, flag, Vm)


def pontryagin_difference(P: Polytope, other: Any) -> Polytope:
    """The body of :meth:`Polytope.pontryagin_difference` (see its docstring)."""
    cls = type(P)
    if not hasattr(other, "support") or not hasattr(other, "approximation"):
        raise TypeError(f"pontryagin_difference: unsupported operand {type(other).__name__}")
    same_dimension(other, P.dim, "pontryagin_difference")
    flag = combine(P.approximation, flip(other.approximation))
    if isinstance(other, cls) and other.is_empty():
        return cls.full(P.dim, flag)
    if P.is_empty():
        return cls.empty(P.dim, flag)
    if P.n_constraints == 0:
        return cls.full(P.dim, flag)
    h = np.asarray(other.support(P.A), dtype=float)
    return construction.from_rows(cls, P.A, P.b - h, flag)


def project(P: Polytope, dims: Sequence[int]) -> Polytope:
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
    return P.affine_image(np.eye(P.dim)[dims])


def convex_hull(P: Polytope, *others: Polytope) -> Polytope:
    """The body of :meth:`Polytope.convex_hull` (see its docstring)."""
    sets = (P, *others)
    for s in sets:
        same_dimension(s, P.dim, "convex_hull")
        polytope_queries.require_bounded(s, "convex_hull")
    flag = combine(s.approximation for s in sets)
    pts = [s.vertices() for s in sets if not s.is_empty()]
    if not pts:
        return type(P).empty(P.dim, flag)
    return type(P).from_vertices(np.vstack(pts), flag)


def subset_of_polytope(P: Polytope, Q: Polytope) -> bool:
    """``P ⊆ Q`` for polytopes: ``h_P(a_j) ≤ b_j`` (to the slack) for every row of ``Q``."""
    if P.is_empty():
        return True
    if Q.is_empty():
        return False
    if Q.n_constraints == 0:
        return True
    h = np.asarray(P.support(Q.A))
    return bool(np.all(h <= Q.b + slack(Q.b) + LP_TOL * (P.dim > 2)))


def subset_of_pieces(P: Polytope, pieces: Sequence[Polytope], strict: bool) -> bool:
    """``P ⊆ ⋃ pieces`` (see :meth:`Polytope.is_subset`)."""
    if P.is_empty() or any(P.is_subset(q) for q in pieces):
        return True
    hull = P.affine_hull()
    if hull is not None:
        x0, N = hull
        if N.shape[1] == 0:
            return any(bool(q.contains(x0)) for q in pieces)
        red = construction.from_rows(type(P), P.A @ N, P.b - P.A @ x0)
        reduced = [q.preimage(N, x0) for q in pieces]
        return subset_of_pieces(red, [q for q in reduced if not q.is_empty()], strict)
    rest = [P]
    width = 1.0 if strict else 10.0
    for q in pieces:
        flag = P.approximation
        rest = [r for p in rest for r in difference_pieces(p, q, False, width, flag)]
    return all(r.is_empty() for r in rest)


def translate(P: Polytope, t: Any, V: np.ndarray | None) -> Polytope:
    """The body of :meth:`Polytope.translate` (see its docstring)."""
    t = as_vector(t, "translate: t", P.dim)
    return type(P).from_normalized(
        P.A, P.b + P.A @ t, P.approximation, None if V is None else V + t, check=False
    )
