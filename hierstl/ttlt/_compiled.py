"""Compiled constraint sets of the online synthesis (onlineControlSynthesis, Algorithm 5 of [27];
Algorithm 2 line 1): batched membership tests and the feasible input set
U(z, k) = {v ∈ U′ : A z + B v + c (+ E w + p) ∈ X_{k+1} ∀w ∈ W} of one target set, one polytope
per piece, with the closest-point and maximal-margin choices precomputed (no optimization
problem is built or solved online; see :mod:`hierstl.ttlt.online`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl.sets import Ball, Polytope, PolytopeUnion

from .tree import is_whole_space

TOL = 1e-9
_MAX_MARGIN_SUBSETS = 20000


def set_pieces(s: Any) -> tuple[Polytope, ...]:
    if isinstance(s, PolytopeUnion):
        return tuple(p for p in s.pieces if not p.is_empty())
    if isinstance(s, Polytope):
        return () if s.is_empty() else (s,)
    raise TypeError(f"online: unsupported set {type(s).__name__}")


def membership_depth(s: Any, z: np.ndarray) -> float:
    """How deep z lies in the set s: the largest, over the pieces, of the smallest slack of z in
    the piece's (unit) rows — its distance to the boundary of the deepest piece containing it
    (negative outside every piece; +inf for the whole space, −inf for no set)."""
    if s is None:
        return np.inf
    best = -np.inf
    for p in set_pieces(s):
        if p.is_empty():
            continue
        A, b = np.asarray(p.A, float), np.asarray(p.b, float)
        best = max(best, float(np.min(b - A @ z)) if b.size else np.inf)
    return best


def as_input_polytope(U: Any, ball_facets: int) -> Polytope:
    if isinstance(U, Ball):
        return U.inner_polytope(ball_facets)
    return U


@dataclass(frozen=True, eq=False)
class MembershipTest:
    """Stacked state-space H-representation for batched membership tests."""

    H: np.ndarray  # (p, m, n)
    h: np.ndarray  # (p, m)
    empty: bool
    universe: bool

    @classmethod
    def of(cls, s: Any) -> MembershipTest:
        if s is None or is_whole_space(s):
            return cls(np.zeros((0, 0, 0)), np.zeros((0, 0)), False, True)
        ps = set_pieces(s)
        if not ps:
            return cls(np.zeros((0, 0, 0)), np.zeros((0, 0)), True, False)
        n = ps[0].dim
        m = max(max(p.A.shape[0] for p in ps), 1)
        H = np.zeros((len(ps), m, n))
        h = np.ones((len(ps), m))
        for j, p in enumerate(ps):
            r = p.A.shape[0]
            H[j, :r] = p.A
            h[j, :r] = p.b
        return cls(H, h, False, False)

    def contains(self, z: np.ndarray, tol: float = TOL) -> bool:
        if self.universe:
            return True
        if self.empty:
            return False
        val = self.H @ z - self.h
        return bool(np.any(np.all(val <= tol * (1.0 + np.abs(self.h)), axis=1)))


@dataclass(frozen=True, eq=False)
class InputConstraint:
    """U(z, k) for one target set: per piece j, {v : G_j v ≤ h_j − HA_j z − Hd_j d(z)}.

    Rows ``0…m_t−1`` come from the target piece, the rest are the rows of U′. Padded rows are
    ``0 ≤ 1`` and never used as active constraints.
    """

    G: np.ndarray  # (p, m, nv)
    Gt: np.ndarray  # (p, nv, m)
    HA: np.ndarray  # (p, m, nx)
    H: np.ndarray  # (p, m, nx) target rows in state space (for a state-dependent drift)
    h: np.ndarray  # (p, m)
    weight: np.ndarray  # (p, m): 1 for target rows, 0 for U′ rows and padding
    valid: np.ndarray  # (p, m) bool
    # projection data: subsets of ≤ nv rows (padded to nv by repeating a row with a zero
    # column in Q); the empty subset (v = c) is included as P = I, Q = 0
    proj: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    margin: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    universe: bool = False

    @property
    def n_pieces(self) -> int:
        return self.G.shape[0]

    def rhs(self, z: np.ndarray, drift: np.ndarray | None) -> np.ndarray:
        g = self.h - self.HA @ z
        if drift is not None:
            g = g - self.H @ drift
        return g

    # candidates: (p, K, nv) with a feasibility mask
    def _candidates(self, c: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx, P, Q, ok = self.proj
        gS = g[:, idx]  # (p, S, k)
        V = P @ c + (Q @ gS[..., None])[..., 0]  # (p, S, nv)
        viol = V @ self.Gt - g[:, None, :]  # (p, S, m)
        feas = np.all(viol <= TOL * (1.0 + np.abs(g[:, None, :])), axis=2) & ok
        return V, feas

    def closest(self, c: np.ndarray, g: np.ndarray) -> tuple[np.ndarray | None, int]:
        """Point of the union closest to ``c`` (None if empty) and the number of nonempty pieces."""
        V, feas = self._candidates(c, g)
        if not feas.any():
            return None, 0
        d = np.sum((V - c) ** 2, axis=2)
        d = np.where(feas, d, np.inf)
        flat = int(np.argmin(d))
        j, i = divmod(flat, d.shape[1])
        return V[j, i].copy(), int(np.count_nonzero(feas.any(axis=1)))

    def max_margin(self, g: np.ndarray) -> tuple[np.ndarray | None, float, int]:
        """Maximizer of the margin r over the union (None if empty)."""
        if self.margin is None:
            raise RuntimeError("margin rule unavailable for this set (too many rows; see docs)")
        idx, Minv, ok = self.margin
        gT = g[:, idx]  # (p, T, nv+1)
        sol = (Minv @ gT[..., None])[..., 0]
        v, r = sol[..., :-1], sol[..., -1]
        viol = v @ self.Gt + r[..., None] * self.weight[:, None, :]
        viol = viol - g[:, None, :]
        feas = np.all(viol <= TOL * (1.0 + np.abs(g[:, None, :])), axis=2) & ok & (r >= -TOL)
        if not feas.any():
            return None, -np.inf, 0
        rr = np.where(feas, r, -np.inf)
        flat = int(np.argmax(rr))
        j, i = divmod(flat, rr.shape[1])
        return v[j, i].copy(), float(rr[j, i]), int(np.count_nonzero(feas.any(axis=1)))

    def feasible_union(self, g: np.ndarray) -> PolytopeUnion:
        pieces = []
        nv = self.G.shape[2]
        for j in range(self.G.shape[0]):
            rows = self.valid[j]
            P = Polytope(self.G[j][rows], g[j][rows])
            if not P.is_empty():
                pieces.append(P)
        return PolytopeUnion(tuple(pieces), nv)


def compile_input(
    target: Any, A: np.ndarray, B: np.ndarray, c: np.ndarray, Upoly: Polytope,
    erosion: Callable[[np.ndarray], np.ndarray] | None, want_margin: bool,
) -> InputConstraint:
    """The constraints on v that put A z + B v + c in ``target`` (pieces eroded by
    ``erosion``) with v ∈ ``Upoly``, stacked per piece, with the projections onto every active
    set and (``want_margin``) the Chebyshev systems of the margin rule."""
    nx = A.shape[0]
    universe = target is None or is_whole_space(target)
    if universe:
        ps: tuple[Polytope, ...] = (Polytope.full(nx),)
    else:
        ps = tuple(p.remove_redundancy() for p in set_pieces(target))
    G, HA, H, h, weight, valid = _stack_rows(ps, A, B, c, Upoly, erosion)
    proj = _projections(G, valid)
    margin = _margin_systems(G, weight, valid) if want_margin else None
    Gt = np.ascontiguousarray(np.swapaxes(G, 1, 2))
    return InputConstraint(G, Gt, HA, H, h, weight, valid, proj, margin, universe)


def _stack_rows(ps: tuple[Polytope, ...], A: np.ndarray, B: np.ndarray, c: np.ndarray,
                Upoly: Polytope, erosion: Callable[[np.ndarray], np.ndarray] | None
                ) -> tuple[np.ndarray, ...]:
    """Per piece: the rows G v ≤ h − HA z of the target (eroded) and of U, padded to one row
    count (``valid`` marks the real rows, ``weight`` the target rows)."""
    nv, nx = B.shape[1], A.shape[0]
    Gu, gu = np.asarray(Upoly.A), np.asarray(Upoly.b)
    mt = max((p.A.shape[0] for p in ps), default=0)
    m = mt + Gu.shape[0]
    p_n = len(ps)
    G = np.zeros((p_n, m, nv))
    HA = np.zeros((p_n, m, nx))
    H = np.zeros((p_n, m, nx))
    h = np.ones((p_n, m))
    weight = np.zeros((p_n, m))
    valid = np.zeros((p_n, m), bool)
    for j, P in enumerate(ps):
        r = P.A.shape[0]
        Hj = np.asarray(P.A)
        bj = np.asarray(P.b).copy()
        if erosion is not None and r:
            bj = bj - erosion(Hj)
        G[j, :r] = Hj @ B
        HA[j, :r] = Hj @ A
        H[j, :r] = Hj
        h[j, :r] = bj - Hj @ c
        weight[j, :r] = 1.0
        valid[j, :r] = True
        G[j, mt:] = Gu
        h[j, mt:] = gu
        valid[j, mt:] = True
    return G, HA, H, h, weight, valid


def _projections(G: np.ndarray,
                 valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For every active set of at most nv rows (per piece): the projector onto its null space,
    the pseudo-inverse and whether the rows are independent."""
    p_n, m, nv = G.shape
    # rows of G that vanish (target rows independent of v) cannot be active constraints
    gn = np.linalg.norm(G, axis=2)
    active_ok = valid & (gn > 1e-12)
    idx_all: list[np.ndarray] = [np.zeros((1, nv), int)]
    P_all: list[np.ndarray] = [np.broadcast_to(np.eye(nv), (p_n, 1, nv, nv))]
    Q_all: list[np.ndarray] = [np.zeros((p_n, 1, nv, nv))]
    ok_all: list[np.ndarray] = [np.ones((p_n, 1), bool)]
    for k in range(1, nv + 1):
        subsets = np.array(list(itertools.combinations(range(m), k)), dtype=int).reshape(-1, k)
        if subsets.size == 0:
            continue
        GS = G[:, subsets]  # (p, S, k, nv)
        ok = np.all(active_ok[:, subsets], axis=2)
        M = GS @ np.swapaxes(GS, -1, -2)  # (p, S, k, k)
        det = np.linalg.det(M) if k > 1 else M[..., 0, 0]
        scale = np.prod(np.linalg.norm(GS, axis=3) ** 2, axis=2)
        ok &= np.abs(det) > 1e-10 * np.maximum(scale, 1e-300)
        Msafe = np.where(ok[..., None, None], M, np.eye(k))
        Minv = np.linalg.inv(Msafe)
        Q = np.swapaxes(GS, -1, -2) @ Minv  # (p, S, nv, k)
        P = np.eye(nv) - Q @ GS  # (p, S, nv, nv)
        if k < nv:  # pad to nv columns: repeat the first index, zero columns in Q
            pad = nv - k
            subsets = np.concatenate((subsets, np.repeat(subsets[:, :1], pad, axis=1)), axis=1)
            Q = np.concatenate((Q, np.zeros(Q.shape[:-1] + (pad,))), axis=-1)
        idx_all.append(subsets)
        P_all.append(P)
        Q_all.append(Q)
        ok_all.append(ok)
    return (np.concatenate(idx_all, axis=0), np.concatenate(P_all, axis=1),
            np.concatenate(Q_all, axis=1), np.concatenate(ok_all, axis=1))


def _margin_systems(G: np.ndarray, weight: np.ndarray, valid: np.ndarray) -> Any:
    """The (nv + 1)-row systems whose solutions are the candidate Chebyshev centres of the
    margin rule (``None`` above ``_MAX_MARGIN_SUBSETS`` of them)."""
    _, m, nv = G.shape
    k = nv + 1
    n_sub = 1
    for i in range(k):
        n_sub = n_sub * (m - i) // (i + 1)
    if not (0 < n_sub <= _MAX_MARGIN_SUBSETS and m >= k):
        return None
    subsets = np.array(list(itertools.combinations(range(m), k)), dtype=int)
    Aug = np.concatenate((G, weight[..., None]), axis=2)  # (p, m, nv+1)
    AS = Aug[:, subsets]  # (p, T, k, k)
    okT = np.all(valid[:, subsets], axis=2)
    det = np.linalg.det(AS)
    okT &= np.abs(det) > 1e-10
    Asafe = np.where(okT[..., None, None], AS, np.eye(k))
    return (subsets, np.linalg.inv(Asafe), okT)
