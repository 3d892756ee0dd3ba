"""Private fast engine for the tTLT construction: unions of convex polygons, deterministic 2-D.

Used by :func:`hierstl.ttlt.construct.construct` when the state is 2-D, the model is
deterministic (W = {0}, no nonlinearity), A is invertible and U is a polytope — the abstract
system of Section V. It performs the same set operations as the set-layer builder (and is tested
against it): Pre(P) = A⁻¹(P ⊕ (−B U) − c) per piece (exact: Pre of a union is the union of the
Pre for a deterministic system), intersections, unions with containment pruning, and the
sufficient equality test used for fixed-point detection. Every operation is exact up to the
floating-point tolerance ``TOL`` (relative to the offsets); none approximates.

Layout (why it is fast). A set is one *batch* of pieces in padded NumPy arrays, so that every
operation is a fixed, small number of array operations whatever the number of pieces:

* ``V`` (p, K + 1, 2): the CCW vertices of piece i in ``V[i, :cnt[i]]``, the remaining columns
  repeat ``V[i, 0]`` (the polygon is *closed*: ``V[:, 1:] − V[:, :-1]`` are its edges followed
  by zero edges);
* ``N`` (p, K, 2), ``h`` (p, K): unit outward normals and offsets of those edges, the padding
  columns repeating row 0 (duplicate constraints change nothing);
* ``ht`` = h + TOL (1 + |h|) (the tolerant offsets of containment tests), ``lo``/``hi``
  (bounding boxes), ``ids`` (a token per piece: a piece that passes unchanged into another set
  keeps its token, and :meth:`PlanarEngine.out` converts each token once).

Batched primitives: Minkowski sum of every piece with the fixed polygon −B U by merging edges
sorted by angle (one sort for the batch), intersection of every candidate pair of pieces as the
convex hull of (vertices of one inside the other) ∪ (edge–edge crossings), the containment matrix
of all piece pairs by one matrix product, and cleaning (duplicate/collinear vertices, zero-area
pieces) by masked compaction. Results are converted to :class:`hierstl.sets.PolytopeUnion` once,
at the end, keeping object identity (equal tube entries stay the same object).

Pieces without interior (area ≤ ``AREA_TOL``·scale²) are dropped; the builder records it and the
construction then flags the tree INNER (the dropped points form a set of measure zero).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl.sets import Approximation, Polytope, PolytopeUnion

TOL = 1e-9
AREA_TOL = 1e-10
_DUP = 1e-9  # relative distance below which two vertices are the same
_COLLINEAR = 1e-12  # relative cross product below which a vertex is dropped as collinear
_PARALLEL = 1e-12  # |sin| of the angle below which two edges are treated as parallel
_TWO_PI = 2.0 * np.pi


class _Set2:
    """A union of convex polygons in the padded batch layout of the module docstring."""

    __slots__ = ("V", "N", "h", "ht", "cnt", "lo", "hi", "ids")

    def __init__(self, V: np.ndarray, N: np.ndarray, h: np.ndarray, cnt: np.ndarray,
                 ids: np.ndarray) -> None:
        self.V, self.N, self.h, self.cnt, self.ids = V, N, h, cnt, ids
        self.ht = h + TOL * (1.0 + np.abs(h))
        self.lo = V.min(axis=1)
        self.hi = V.max(axis=1)

    @property
    def n_pieces(self) -> int:
        return self.V.shape[0]

    @property
    def pieces(self) -> list[np.ndarray]:
        """CCW vertex arrays of the pieces."""
        return [self.V[i, :c] for i, c in enumerate(self.cnt.tolist())]

    def is_empty(self) -> bool:
        return self.V.shape[0] == 0

    def take(self, rows: np.ndarray) -> _Set2:
        """The sub-union of the given pieces (shares nothing mutable; tokens kept)."""
        out = object.__new__(_Set2)
        for name in _Set2.__slots__:
            setattr(out, name, getattr(self, name)[rows])
        return out


# ---------------------------------------------------------------------------------------------
# batched primitives on padded arrays
# ---------------------------------------------------------------------------------------------


def _close(P: np.ndarray, cnt: np.ndarray) -> np.ndarray:
    """(n, R, 2) points valid in ``[:cnt]`` → closed layout (n, max cnt + 1, 2)."""
    K = int(cnt.max())
    r = np.arange(K + 1)
    idx = np.where(r[None, :] < cnt[:, None], r[None, :], 0)
    return np.take_along_axis(P, idx[:, :, None], axis=1)


def _compact(P: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep the masked points of each row in order; closed layout and counts."""
    cnt = keep.sum(axis=1)
    order = np.argsort(~keep, axis=1, kind="stable")
    P = np.take_along_axis(P, order[:, :, None], axis=1)
    return _close(P, np.maximum(cnt, 1)), cnt


def _clean(P: np.ndarray, keep: np.ndarray,
           scale: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cyclically CCW-ordered boundary points (masked) → convex polygons.

    Drops repeated and collinear vertices; a row with fewer than three vertices left or area
    ≤ ``AREA_TOL``·scale² is marked not ``ok``. Returns closed V, counts, ok.
    """
    V, cnt = _compact(P, keep)
    K = V.shape[1] - 1
    r = np.arange(K)[None, :]
    valid = r < cnt[:, None]
    d = np.abs(V[:, 1:] - V[:, :-1]).max(axis=2)
    keep = valid & (d > _DUP * scale[:, None])
    if not np.array_equal(keep, valid):
        V, cnt = _compact(V[:, :-1], keep)
        K = V.shape[1] - 1
        r = np.arange(K)[None, :]
        valid = r < cnt[:, None]
    prv_idx = np.where(r == 0, np.maximum(cnt - 1, 0)[:, None], r - 1)
    prv = np.take_along_axis(V, prv_idx[:, :, None], axis=1)
    cur, nxt = V[:, :-1], V[:, 1:]
    cross = ((cur[..., 0] - prv[..., 0]) * (nxt[..., 1] - prv[..., 1])
             - (cur[..., 1] - prv[..., 1]) * (nxt[..., 0] - prv[..., 0]))
    keep = valid & (cross > _COLLINEAR * (scale * scale)[:, None])
    if not np.array_equal(keep, valid):
        V, cnt = _compact(V[:, :-1], keep)
    x, y = V[..., 0], V[..., 1]
    area = 0.5 * np.sum(x[:, :-1] * y[:, 1:] - y[:, :-1] * x[:, 1:], axis=1)
    ok = (cnt >= 3) & (area > AREA_TOL * scale * scale)
    return V, cnt, ok


def _scale(P: np.ndarray, keep: np.ndarray) -> np.ndarray:
    return np.maximum(1.0, np.where(keep[:, :, None], np.abs(P), 0.0).max(axis=(1, 2)))


def _hull_of_boundary_points(P: np.ndarray, keep: np.ndarray,
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Convex polygons from points that all lie on their boundary (masked, any order)."""
    n = keep.sum(axis=1)
    c = np.where(keep[:, :, None], P, 0.0).sum(axis=1) / np.maximum(n, 1)[:, None]
    ang = np.arctan2(P[..., 1] - c[:, None, 1], P[..., 0] - c[:, None, 0])
    ang = np.where(keep, ang, np.inf)
    order = np.argsort(ang, axis=1)
    P = np.take_along_axis(P, order[:, :, None], axis=1)
    keep = np.take_along_axis(keep, order, axis=1)
    return _clean(P, keep, _scale(P, keep))


def _hrep(V: np.ndarray, cnt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals and offsets of closed CCW polygons (padding repeats row 0)."""
    E = V[:, 1:] - V[:, :-1]
    N = np.stack((E[..., 1], -E[..., 0]), axis=-1)
    valid = np.arange(E.shape[1])[None, :] < cnt[:, None]
    length = np.sqrt(N[..., 0] ** 2 + N[..., 1] ** 2)
    N = N / np.where(valid, length, 1.0)[..., None]
    N = np.where(valid[..., None], N, N[:, :1])
    h = N[..., 0] * V[:, :-1, 0] + N[..., 1] * V[:, :-1, 1]
    h = np.where(valid, h, h[:, :1])
    return N, h


def _minkowski_fixed(V: np.ndarray, cnt: np.ndarray, Q: np.ndarray, q_start: np.ndarray,
                     q_edges: np.ndarray, q_ang: np.ndarray) -> np.ndarray:
    """Boundary points (CCW, with repeats) of every piece ⊕ Q by merging edges by angle."""
    n = V.shape[0]
    E = V[:, 1:] - V[:, :-1]  # edges, then zero edges (angle 0: they only repeat points)
    y = V[:, :-1, 1]
    lowest = y <= y.min(axis=1, keepdims=True)
    xs = np.where(lowest, V[:, :-1, 0], np.inf)
    start = V[np.arange(n), np.argmin(xs, axis=1)] + q_start
    ang = np.mod(np.arctan2(E[..., 1], E[..., 0]), _TWO_PI)
    allE = np.concatenate((E, np.broadcast_to(q_edges, (n,) + q_edges.shape)), axis=1)
    allang = np.concatenate((ang, np.broadcast_to(q_ang, (n, q_ang.size))), axis=1)
    order = np.argsort(allang, axis=1, kind="stable")
    allE = np.take_along_axis(allE, order[:, :, None], axis=1)
    pts = np.cumsum(allE[:, :-1], axis=1) + start[:, None, :]
    return np.concatenate((start[:, None, :], pts), axis=1)


def _segment_covered(D: np.ndarray, s: _Set2) -> bool:
    """Whether the point or segment spanned by the points D lies in the union of s's pieces."""
    d = D - D[0]
    far = int(np.argmax(np.einsum("ij,ij->i", d, d)))
    p0, p1 = D[0], D[far]
    seg = p1 - p0
    intervals = []
    for H, h in zip(s.N, s.h, strict=True):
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


def _pad_cols(X: np.ndarray, width: int) -> np.ndarray:
    """Pad axis 1 to ``width`` by repeating column 0."""
    extra = width - X.shape[1]
    if extra <= 0:
        return X
    return np.concatenate((X, np.repeat(X[:, :1], extra, axis=1)), axis=1)


def _stack(sets: list[_Set2]) -> _Set2:
    """One batch from several (non-empty) batches."""
    sets = [s for s in sets if s.V.shape[0]]
    if len(sets) == 1:
        return sets[0]
    K = max(s.N.shape[1] for s in sets)
    out = object.__new__(_Set2)
    out.V = np.concatenate([_pad_cols(s.V, K + 1) for s in sets])
    out.N = np.concatenate([_pad_cols(s.N, K) for s in sets])
    out.h = np.concatenate([_pad_cols(s.h, K) for s in sets])
    out.ht = np.concatenate([_pad_cols(s.ht, K) for s in sets])
    for name in ("cnt", "lo", "hi", "ids"):
        setattr(out, name, np.concatenate([getattr(s, name) for s in sets]))
    return out


def _contains_matrix(a: _Set2, b: _Set2) -> np.ndarray:
    """[i, j] = piece i of a ⊆ piece j of b (every vertex of a_i satisfies b_j, tolerance TOL)."""
    pa, ka = a.V.shape[:2]
    pb, kb = b.N.shape[:2]
    vals = a.V.reshape(pa * ka, 2) @ b.N.reshape(pb * kb, 2).T
    ok = vals.reshape(pa, ka, pb, kb) <= b.ht.reshape(1, 1, pb, kb)
    return ok.all(axis=(1, 3))


class PlanarEngine:
    """Drop-in replacement of the set-layer builder for deterministic 2-D models."""

    def __init__(self, model: Any) -> None:
        A = np.asarray(model.A, float)
        self.AinvT = np.linalg.inv(A).T
        self.flip = bool(np.linalg.det(A) < 0)
        self.c = np.asarray(model.c, float)
        negBU = np.asarray(model.U.vertices(), float) @ (-np.asarray(model.B, float)).T
        Q, qc, ok = _hull_of_boundary_points(negBU[None], np.ones((1, len(negBU)), bool))
        if not ok[0]:
            raise ValueError("planar engine needs a full-dimensional image B U")
        Q = Q[0, :qc[0]]
        self.Q = Q
        i = int(np.lexsort((Q[:, 0], Q[:, 1]))[0])
        self.q_start = Q[i]
        self.q_edges = np.roll(Q, -1, axis=0) - Q
        self.q_ang = np.mod(np.arctan2(self.q_edges[:, 1], self.q_edges[:, 0]), _TWO_PI)
        self.n = 2
        self.empty = _Set2(np.zeros((0, 1, 2)), np.zeros((0, 1, 2)), np.zeros((0, 1)),
                           np.zeros(0, int), np.zeros(0, int))
        self.flags: list[Approximation] = [Approximation.EXACT]
        self.dropped_degenerate = 0
        self.n_pre = 0
        self.n_equal_checks = 0
        self._next_id = 0
        self._pre: dict[int, tuple[Any, Any]] = {}
        self._int: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self._out: dict[int, tuple[Any, Any]] = {}
        self._in: dict[int, tuple[Any, Any]] = {}
        self._poly: dict[int, Polytope] = {}

    # -- construction of batches -------------------------------------------------------------
    def _new(self, V: np.ndarray, cnt: np.ndarray) -> _Set2:
        """Batch from closed CCW polygons (fresh tokens)."""
        N, h = _hrep(V, cnt)
        ids = np.arange(self._next_id, self._next_id + V.shape[0])
        self._next_id += V.shape[0]
        return _Set2(V, N, h, cnt, ids)

    # -- conversion --------------------------------------------------------------------------
    def wrap(self, s: Any) -> Any:
        """Set-layer union/polytope → engine set (memoized by identity)."""
        if s is None or isinstance(s, _Set2):
            return s
        hit = self._in.get(id(s))
        if hit is not None and hit[0] is s:
            return hit[1]
        pieces = s.pieces if isinstance(s, PolytopeUnion) else (s,)
        verts = []
        for p in pieces:
            if p.is_empty():
                continue
            if not p.is_bounded():
                raise ValueError("planar engine needs bounded pieces")
            W = np.asarray(p.vertices(), float)
            if len(W) < 3:
                self.dropped_degenerate += 1
                continue
            verts.append(W)
        out = self.empty
        if verts:
            m = max(len(W) for W in verts)
            P = np.stack([np.concatenate((W, np.repeat(W[:1], m - len(W), axis=0)))
                          for W in verts])
            keep = np.arange(m)[None, :] < np.array([len(W) for W in verts])[:, None]
            V, cnt, ok = _hull_of_boundary_points(P, keep)
            self.dropped_degenerate += int(np.count_nonzero(~ok))
            if ok.any():
                out = self._new(V[ok], cnt[ok])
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
        pieces = []
        for i, (tok, c) in enumerate(zip(s.ids.tolist(), s.cnt.tolist(), strict=True)):
            p = self._poly.get(tok)
            if p is None:
                p = self._poly[tok] = Polytope(s.N[i, :c], s.h[i, :c])
            pieces.append(p)
        u = PolytopeUnion(tuple(pieces), 2)
        self._out[id(s)] = (s, u)
        return u

    # -- operations --------------------------------------------------------------------------
    @staticmethod
    def _prune(s: _Set2) -> _Set2:
        """Drop pieces contained in another piece (for equal pieces keep the last)."""
        k = s.V.shape[0]
        if k <= 1:
            return s
        inside = _contains_matrix(s, s)  # [i, j]: piece i ⊆ piece j
        np.fill_diagonal(inside, False)
        cand = np.flatnonzero(inside.any(axis=1))
        if cand.size == 0:
            return s
        rows = inside.tolist()
        dropped: set[int] = set()
        for i in cand.tolist():
            # drop i if inside some later j, or inside an earlier j that was kept
            if any(rows[i][j] and (j > i or j not in dropped) for j in range(k)):
                dropped.add(i)
        if not dropped:
            return s
        return s.take(np.array([i for i in range(k) if i not in dropped], int))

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
            P = _minkowski_fixed(Z.V, Z.cnt, self.Q, self.q_start, self.q_edges, self.q_ang)
            P = (P - self.c) @ self.AinvT
            if self.flip:
                P = P[:, ::-1]
            keep = np.ones(P.shape[:2], bool)
            V, cnt, ok = _clean(P, keep, _scale(P, keep))
            if not ok.all():  # only for a nearly singular A (area scaled by 1/det A)
                self.dropped_degenerate += int(np.count_nonzero(~ok))
                V, cnt = V[ok], cnt[ok]
            R = self._prune(self._new(V, cnt)) if cnt.size else self.empty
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
        ab = _contains_matrix(a, b)
        ba = _contains_matrix(b, a)
        skip_a = ab.any(axis=1)
        skip_b = ba.any(axis=1) & ~np.any(ba & skip_a[None, :], axis=1)
        parts: list[_Set2] = []
        if skip_a.any():
            parts.append(a.take(np.flatnonzero(skip_a)))
        if skip_b.any():
            parts.append(b.take(np.flatnonzero(skip_b)))
        pair = ((~skip_a)[:, None] & (~skip_b)[None, :]
                & np.all(a.lo[:, None, :] <= b.hi[None, :, :] + TOL, axis=2)
                & np.all(b.lo[None, :, :] <= a.hi[:, None, :] + TOL, axis=2))
        I, J = np.nonzero(pair)
        degenerate: list[np.ndarray] = []
        if I.size:
            Va, Vb = a.V[I], b.V[J]  # (P, Ka+1, 2), (P, Kb+1, 2)
            ka, kb = Va.shape[1] - 1, Vb.shape[1] - 1
            ra, rb = np.arange(ka)[None, :], np.arange(kb)[None, :]
            in_b = np.all(np.einsum("pkd,pld->pkl", Va[:, :-1], b.N[J])
                          <= b.ht[J][:, None, :], axis=2) & (ra < a.cnt[I][:, None])
            in_a = np.all(np.einsum("pkd,pld->pkl", Vb[:, :-1], a.N[I])
                          <= a.ht[I][:, None, :], axis=2) & (rb < b.cnt[J][:, None])
            # edge-edge crossings p + t e = q + s f, 0 ≤ t, s ≤ 1
            Ea = (Va[:, 1:] - Va[:, :-1])[:, :, None, :]  # (P, ka, 1, 2)
            Eb = (Vb[:, 1:] - Vb[:, :-1])[:, None, :, :]  # (P, 1, kb, 2)
            D = Vb[:, None, :-1, :] - Va[:, :-1, None, :]  # (P, ka, kb, 2)
            den = Ea[..., 0] * Eb[..., 1] - Ea[..., 1] * Eb[..., 0]
            la = np.sqrt(Ea[..., 0] ** 2 + Ea[..., 1] ** 2)
            lb = np.sqrt(Eb[..., 0] ** 2 + Eb[..., 1] ** 2)
            cross_ok = np.abs(den) > _PARALLEL * la * lb
            dsafe = np.where(cross_ok, den, 1.0)
            t = (D[..., 0] * Eb[..., 1] - D[..., 1] * Eb[..., 0]) / dsafe
            s = (D[..., 0] * Ea[..., 1] - D[..., 1] * Ea[..., 0]) / dsafe
            cross_ok &= (t >= -1e-12) & (t <= 1 + 1e-12) & (s >= -1e-12) & (s <= 1 + 1e-12)
            X = Va[:, :-1, None, :] + t[..., None] * Ea  # (P, ka, kb, 2)
            npair = I.size
            pts = np.concatenate((Va[:, :-1], Vb[:, :-1], X.reshape(npair, ka * kb, 2)), axis=1)
            keep = np.concatenate((in_b, in_a, cross_ok.reshape(npair, ka * kb)), axis=1)
            found = keep.any(axis=1)
            if found.any():
                pts, keep = pts[found], keep[found]
                V, cnt, ok = _hull_of_boundary_points(pts, keep)
                if ok.any():
                    parts.append(self._new(V[ok], cnt[ok]))
                for r in np.flatnonzero(~ok):
                    degenerate.append(pts[r][keep[r]])
        res = self._prune(_stack(parts)) if parts else self.empty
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
        return self._prune(_stack([a, b]))

    def same(self, a: Any, b: Any) -> bool:
        if a is b:
            return True
        if a is None or b is None:
            return False
        self.n_equal_checks += 1
        if a.is_empty() or b.is_empty():
            return a.is_empty() and b.is_empty()
        return bool(_contains_matrix(a, b).any(axis=1).all()
                    and _contains_matrix(b, a).any(axis=1).all())
