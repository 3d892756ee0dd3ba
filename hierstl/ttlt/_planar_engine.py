"""Private fast engine for the tTLT construction: unions of convex polygons, deterministic 2-D.

Used by :func:`hierstl.ttlt.construct.construct` when the state is 2-D, the model is
deterministic (W = {0}, no nonlinearity), A is invertible and U is a polytope — the abstract
system of Section V. It performs the same set operations as the set-layer builder (and is tested
against it): Pre(P) = A⁻¹(P ⊕ (−B U) − c) per piece (exact: Pre of a union is the union of the
Pre for a deterministic system), intersections, unions with containment pruning, and the
sufficient equality test used for fixed-point detection. It works on raw vertex/H arrays and
batches the pairwise work in NumPy; results are converted to :class:`hierstl.sets.PolytopeUnion`
once, at the end, keeping object identity (equal tube entries stay the same object).

Pieces without interior (area ≤ ``AREA_TOL``·scale²) are dropped; the builder records it and the
construction then flags the tree INNER (the dropped points form a set of measure zero).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl.sets import Approximation, Polytope, PolytopeUnion

TOL = 1e-9
AREA_TOL = 1e-10


class _Set2:
    """A union of convex polygons: per piece CCW vertices V, unit normals H, offsets h."""

    __slots__ = ("V", "H", "h")

    def __init__(self, V: list[np.ndarray], H: list[np.ndarray], h: list[np.ndarray]) -> None:
        self.V, self.H, self.h = V, H, h

    @property
    def pieces(self) -> list[np.ndarray]:
        return self.V

    def is_empty(self) -> bool:
        return not self.V


def _next(V: np.ndarray) -> np.ndarray:
    return np.concatenate((V[1:], V[:1]))


def _hrep(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals and offsets of a CCW convex polygon (no repeated vertices)."""
    E = _next(V) - V
    N = np.column_stack((E[:, 1], -E[:, 0]))
    N /= np.sqrt(N[:, 0] ** 2 + N[:, 1] ** 2)[:, None]
    return N, N[:, 0] * V[:, 0] + N[:, 1] * V[:, 1]


def _ccw_from_points(P: np.ndarray) -> np.ndarray | None:
    """CCW convex polygon from points that are all on its boundary (duplicates allowed).

    Returns ``None`` for fewer than three distinct non-collinear points or zero area.
    """
    if P.shape[0] < 3:
        return None
    scale = max(1.0, float(np.abs(P).max()))
    c = P.mean(axis=0)
    P = P[np.argsort(np.arctan2(P[:, 1] - c[1], P[:, 0] - c[0]))]
    d = np.abs(_next(P) - P).max(axis=1)
    P = P[d > 1e-9 * scale]
    if P.shape[0] < 3:
        return None
    prv, nxt = np.concatenate((P[-1:], P[:-1])), _next(P)
    cross = (P[:, 0] - prv[:, 0]) * (nxt[:, 1] - prv[:, 1]) - (P[:, 1] - prv[:, 1]) * (
        nxt[:, 0] - prv[:, 0])
    P = P[cross > 1e-12 * scale * scale]
    if P.shape[0] < 3:
        return None
    nx = _next(P)
    area = 0.5 * float(np.sum(P[:, 0] * nx[:, 1] - P[:, 1] * nx[:, 0]))
    if area <= AREA_TOL * scale * scale:
        return None
    return P


def _minkowski(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Minkowski sum of two CCW convex polygons by merging edges sorted by angle."""
    i = int(np.lexsort((P[:, 0], P[:, 1]))[0])
    j = int(np.lexsort((Q[:, 0], Q[:, 1]))[0])
    P = np.concatenate((P[i:], P[:i]))
    Q = np.concatenate((Q[j:], Q[:j]))
    E = np.concatenate((_next(P) - P, _next(Q) - Q))
    ang = np.mod(np.arctan2(E[:, 1], E[:, 0]), 2 * np.pi)
    E = E[np.argsort(ang, kind="stable")]
    pts = P[0] + Q[0] + np.concatenate((np.zeros((1, 2)), np.cumsum(E[:-1], axis=0)))
    out = _ccw_from_points(pts)
    assert out is not None
    return out


def _segment_covered(D: np.ndarray, s: _Set2) -> bool:
    """Whether the point or segment spanned by the points D lies in the union of s's pieces."""
    d = D - D[0]
    far = int(np.argmax(np.einsum("ij,ij->i", d, d)))
    p0, p1 = D[0], D[far]
    seg = p1 - p0
    intervals = []
    for H, h in zip(s.H, s.h, strict=True):
        a = H @ seg
        r = h + 1e-7 * (1.0 + np.abs(h)) - H @ p0
        lo, hi = 0.0, 1.0
        if np.any((np.abs(a) <= 1e-15) & (r < 0)):
            continue
        pos, neg = a > 1e-15, a < -1e-15
        if pos.any():
            hi = min(hi, float(np.min(r[pos] / a[pos])))
        if neg.any():
            lo = max(lo, float(np.max(r[neg] / a[neg])))
        if lo <= hi:
            intervals.append((lo, hi))
    reach = 0.0
    for lo, hi in sorted(intervals):
        if lo > reach + 1e-9:
            return False
        reach = max(reach, hi)
    return reach >= 1.0 - 1e-9


class PlanarEngine:
    """Drop-in replacement of the set-layer builder for deterministic 2-D models."""

    def __init__(self, model: Any) -> None:
        A = np.asarray(model.A, float)
        self.Ainv = np.linalg.inv(A)
        self.flip = np.linalg.det(A) < 0
        self.c = np.asarray(model.c, float)
        U = model.U
        negBU = np.asarray(U.vertices(), float) @ (-np.asarray(model.B, float)).T
        self.negBU = _ccw_from_points(negBU)
        if self.negBU is None:  # lower-dimensional −BU: use its hull as a thin polygon
            raise ValueError("planar engine needs a full-dimensional image B U")
        self.n = 2
        self.empty = _Set2([], [], [])
        self.flags: list[Approximation] = [Approximation.EXACT]
        self.dropped_degenerate = 0
        self.n_pre = 0
        self.n_equal_checks = 0
        self._pre: dict[int, tuple[Any, Any]] = {}
        self._int: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self._out: dict[int, tuple[Any, Any]] = {}
        self._in: dict[int, tuple[Any, Any]] = {}

    # -- conversion --------------------------------------------------------------------------
    def wrap(self, s: Any) -> Any:
        """Set-layer union/polytope → engine set (memoized by identity)."""
        if s is None or isinstance(s, _Set2):
            return s
        hit = self._in.get(id(s))
        if hit is not None and hit[0] is s:
            return hit[1]
        pieces = s.pieces if isinstance(s, PolytopeUnion) else (s,)
        V, H, h = [], [], []
        for p in pieces:
            if p.is_empty():
                continue
            if not p.is_bounded():
                raise ValueError("planar engine needs bounded pieces")
            W = _ccw_from_points(np.asarray(p.vertices(), float))
            if W is None:
                self.dropped_degenerate += 1
                continue
            N, o = _hrep(W)
            V.append(W)
            H.append(N)
            h.append(o)
        out = _Set2(V, H, h)
        self._in[id(s)] = (s, out)
        self._out[id(out)] = (out, s if isinstance(s, PolytopeUnion) else None)
        return out

    def out(self, s: Any) -> Any:
        """Engine set → PolytopeUnion (memoized: the same engine object gives the same union)."""
        if s is None or not isinstance(s, _Set2):
            return s
        hit = self._out.get(id(s))
        if hit is not None and hit[0] is s and hit[1] is not None:
            return hit[1]
        pieces = tuple(Polytope(H, h) for H, h in zip(s.H, s.h, strict=True))
        u = PolytopeUnion(pieces, 2)
        self._out[id(s)] = (s, u)
        return u

    # -- operations --------------------------------------------------------------------------
    def _make(self, Vs: list[np.ndarray]) -> _Set2:
        H, h = [], []
        for V in Vs:
            N, o = _hrep(V)
            H.append(N)
            h.append(o)
        return self._prune(_Set2(Vs, H, h))

    def _prune(self, s: _Set2) -> _Set2:
        """Drop pieces contained in another piece (vectorized vertex tests)."""
        k = len(s.V)
        if k <= 1:
            return s
        inside = self._contains_matrix(s, s)  # [i, j]: piece i ⊆ piece j
        np.fill_diagonal(inside, False)
        keep = []
        for i in range(k):
            # drop i if inside some kept-or-later j (for equal pieces keep the last)
            if any(inside[i, j] and (j > i or j in keep) for j in range(k)):
                continue
            keep.append(i)
        if len(keep) == k:
            return s
        return _Set2([s.V[i] for i in keep], [s.H[i] for i in keep], [s.h[i] for i in keep])

    @staticmethod
    def _contains_matrix(a: _Set2, b: _Set2) -> np.ndarray:
        """[i, j] = piece i of a ⊆ piece j of b (every vertex of a_i satisfies b_j)."""
        Vall = np.concatenate(a.V)
        starts = np.cumsum([0] + [len(V) for V in a.V[:-1]])
        out = np.empty((len(a.V), len(b.V)), bool)
        for j, (H, h) in enumerate(zip(b.H, b.h, strict=True)):
            ok = np.all(Vall @ H.T <= h + TOL * (1.0 + np.abs(h)), axis=1)
            out[:, j] = np.logical_and.reduceat(ok, starts)
        return out

    def pre(self, Z: Any) -> Any:
        if Z is None:
            return None
        hit = self._pre.get(id(Z))
        if hit is not None and hit[0] is Z:
            return hit[1]
        if Z.is_empty():
            R = self.empty
        else:
            self.n_pre += 1
            Vs = []
            for V in Z.V:
                M = _minkowski(V, self.negBU)
                W = (M - self.c) @ self.Ainv.T
                if self.flip:
                    W = W[::-1]
                Vs.append(W)
            R = self._make(Vs)
        self._pre[id(Z)] = (Z, R)
        return R

    def inter(self, a: Any, b: Any) -> Any:
        if a is None:
            return b
        if b is None or a is b:
            return a
        key = (id(a), id(b))
        hit = self._int.get(key)
        if hit is not None and hit[0] is a and hit[1] is b:
            return hit[2]
        if a.is_empty() or b.is_empty():
            r = self.empty
        else:
            r = self._intersect(a, b)
        self._int[key] = (a, b, r)
        return r

    def _intersect(self, a: _Set2, b: _Set2) -> _Set2:
        # containment shortcuts: a_i ⊆ b_j gives a_i and makes every other a_i ∩ b_j' redundant
        # (and symmetrically), so no polygon is rebuilt for them
        ab = self._contains_matrix(a, b)
        ba = self._contains_matrix(b, a)
        whole: list[np.ndarray] = []
        skip_a = ab.any(axis=1)
        skip_b = ba.any(axis=1) & ~np.any(ba & skip_a[None, :], axis=1)
        whole = [a.V[i] for i in np.flatnonzero(skip_a)]
        whole += [b.V[j] for j in np.flatnonzero(skip_b)]
        pairs = [(i, j) for i in range(len(a.V)) if not skip_a[i]
                 for j in range(len(b.V)) if not skip_b[j]]
        # bounding-box rejection
        boxes_a = [(V.min(axis=0), V.max(axis=0)) for V in a.V]
        boxes_b = [(V.min(axis=0), V.max(axis=0)) for V in b.V]
        pairs = [(i, j) for i, j in pairs
                 if np.all(boxes_a[i][0] <= boxes_b[j][1] + TOL)
                 and np.all(boxes_b[j][0] <= boxes_a[i][1] + TOL)]
        if not pairs:
            return self._make(whole) if whole else self.empty
        m = max(len(a.h[i]) + len(b.h[j]) for i, j in pairs)
        P = len(pairs)
        Hs = np.zeros((P, m, 2))
        hs = np.ones((P, m))
        valid = np.zeros((P, m), bool)
        for k, (i, j) in enumerate(pairs):
            ra, rb = len(a.h[i]), len(b.h[j])
            Hs[k, :ra], hs[k, :ra] = a.H[i], a.h[i]
            Hs[k, ra:ra + rb], hs[k, ra:ra + rb] = b.H[j], b.h[j]
            valid[k, :ra + rb] = True
        I, J = np.triu_indices(m, 1)
        a1, a2 = Hs[:, I], Hs[:, J]  # (P, S, 2)
        det = a1[..., 0] * a2[..., 1] - a1[..., 1] * a2[..., 0]
        ok = (np.abs(det) > 1e-12) & valid[:, I] & valid[:, J]
        dsafe = np.where(ok, det, 1.0)
        b1, b2 = hs[:, I], hs[:, J]
        x = (b1 * a2[..., 1] - b2 * a1[..., 1]) / dsafe
        y = (a1[..., 0] * b2 - a2[..., 0] * b1) / dsafe
        pts = np.stack((x, y), axis=-1)  # (P, S, 2)
        viol = np.einsum("pmn,psn->psm", Hs, pts) - hs[:, None, :]
        feas = ok & np.all(viol <= TOL * (1.0 + np.abs(hs[:, None, :])), axis=2)
        Vs, degenerate = [], []
        for k in range(P):
            if not feas[k].any():
                continue
            W = _ccw_from_points(pts[k][feas[k]]) if feas[k].sum() >= 3 else None
            if W is None:
                degenerate.append(pts[k][feas[k]])
                continue
            Vs.append(W)
        Vs = whole + Vs
        res = self._make(Vs) if Vs else self.empty
        for D in degenerate:  # a point/segment not covered by the kept pieces is a real loss
            if not _segment_covered(D, res):
                self.dropped_degenerate += 1
        return res

    def union(self, a: Any, b: Any) -> Any:
        if a is None or b is None:
            return None
        if a.is_empty():
            return b
        if b.is_empty():
            return a
        return self._prune(_Set2(a.V + b.V, a.H + b.H, a.h + b.h))

    def same(self, a: Any, b: Any) -> bool:
        if a is b:
            return True
        if a is None or b is None:
            return False
        self.n_equal_checks += 1
        if a.is_empty() or b.is_empty():
            return a.is_empty() and b.is_empty()
        return bool(self._contains_matrix(a, b).any(axis=1).all()
                    and self._contains_matrix(b, a).any(axis=1).all())
