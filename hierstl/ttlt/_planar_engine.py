"""Private fast engine for the tTLT construction: unions of convex polygons, deterministic 2-D.

Used by :func:`hierstl.ttlt.construct.construct` when the state is 2-D, the model is
deterministic (W = {0}, no nonlinearity), A is invertible and U is a polytope — the abstract
system of Section V. It performs the same set operations as the set-layer builder (and is tested
against it): Pre(P) = A⁻¹(P ⊕ (−B U) − c) per piece (exact: Pre of a union is the union of the
Pre for a deterministic system), intersections, unions with containment pruning, and the
sufficient equality test used for fixed-point detection. Every operation is exact up to the
floating-point tolerances of :mod:`hierstl.sets.tolerance`; none approximates.

How it is fast
--------------
The construction performs a few hundred operations on unions of a handful of small polygons (a
few dozen half-planes each), so with NumPy the cost was the number of calls on tiny arrays, not
arithmetic. The heavy operations are therefore compiled kernels of the set layer
(:mod:`hierstl.sets.planar_batch`, Numba, one call per batched
operation), and the engine keeps the bookkeeping:

* **One polygon primitive.** :func:`~hierstl.sets.planar_batch.polygons_from_rows` turns
  half-plane systems (unit rows) into polygons: for every row, the interval of its line allowed
  by the other rows; the rows with an interval of positive length are the edges, their interval
  starts (sorted by the angle of the normal) the CCW vertices. The H-representation comes out
  irredundant, no vertex enumeration or hull is needed, and emptiness and lower-dimensional
  results (a point, a segment) are recognised on the way.
* **Pre by support functions.** The facet normals of P ⊕ Q are those of P and Q, with offsets
  h_P(n) + h_Q(n) (maxima over vertices). Their preimage under x ↦ A x + c gives the rows of
  Pre(P) directly, and the bounding box of Pre(P) by four more support values
  (:func:`~hierstl.sets.planar_batch.pre_rows`).
* **Fused backward step** (:meth:`PlanarEngine.step`: cand = X ∩ Pre(Z) [∪ acc], and whether
  cand equals Z — every recursion of the construction is made of such steps): every candidate
  pair x_i, Pre(z_j) (bounding boxes overlap) not seen before is solved in one kernel call
  (:func:`~hierstl.sets.planar_batch.polygons_of_pairs`, reading the rows from the store). A
  pair whose irredundant rows all come from x_i (x_i ⊆ Pre(z_j)) gives back the piece x_i
  itself, one whose rows all come from Pre(z_j) the piece Pre(z_j); the containment shortcuts
  of the set-layer builder then discard the pairs they make redundant.
* **A piece store with tokens.** All pieces live in one padded array store; a set is an array of
  tokens. Results are memoized per set (by identity, as in the set-layer builder) *and per
  piece pair*, a piece passed on unchanged keeps its token (so it is converted to a
  :class:`hierstl.sets.Polytope` once, and sets with the same tokens are equal without a test).
  Containment, pruning and the equality test read the store directly (early exit on the first
  violated row). Pre rows of a piece are computed once, when it is first used.

Store layout: ``V`` (p, K + 1, 2) CCW vertices of piece i in ``V[i, :cnt[i]]``, the remaining
columns repeating ``V[i, 0]``; ``N`` (p, K, 2), ``h`` (p, K) its ``nrow[i]`` rows (for a polygon
the edge rows, edge k from vertex k to k + 1), padding columns repeating row 0; ``ht`` =
h + slack(h) the tolerant offsets of containment tests; ``lo``/``hi`` bounding boxes;
``PN``/``Ph``/``Plo``/``Phi`` the rows and bounding box of Pre(piece).

Lower-dimensional pieces. An intersection without interior (a segment or a point: width
2·area/perimeter ≤ ``slack(scale)``) is kept as a *flat* piece (two opposite rows and two caps), as
the set layer keeps it: its predecessor is full-dimensional, and dropping it would lose a
full-dimensional part of the next tube entry. Flat pieces of the *input* sets (``wrap``, e.g.
the segment of ¬O left inside X by an obstacle touching the workspace boundary) are dropped;
the builder records it and the construction then flags the tree INNER (sound: the result is a
subset).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl._memo import IdentityMemo
from hierstl.sets import Approximation, Polytope, PolytopeUnion
from hierstl.sets.planar_batch import (
    contains_tokens,
    covered_piecewise,
    polygons_from_rows,
    polygons_of_pairs,
    pre_rows,
    prune_tokens,
    store_put,
)
from hierstl.sets.tolerance import ATOL, slack

from .engine import EngineBase
from .size import charge_tube

__all__ = ["PlanarEngine"]


# ---------------------------------------------------------------------------------------------
# the batched primitive
# ---------------------------------------------------------------------------------------------


def _pad_cols(X: np.ndarray, width: int) -> np.ndarray:
    """Pad axis 1 to ``width`` by repeating column 0."""
    extra = width - X.shape[1]
    if extra <= 0:
        return X
    return np.concatenate((X, np.repeat(X[:, :1], extra, axis=1)), axis=1)


class _Polys:
    """Polygons of a batch of n half-plane systems (the kernels' output, trimmed to the widest
    polygon): closed CCW vertices ``V``, edge rows ``N``/``h`` in the store layout, counts,
    ``ok`` (a polygon with interior), ``nonempty``, ``fx``/``fz`` (every edge from the first
    block of rows / from the second) and ``seg`` (system → points spanning the point or segment
    of a nonempty system without interior)."""

    __slots__ = ("V", "N", "h", "cnt", "ok", "nonempty", "fx", "fz", "seg", "all_ok")

    def __init__(self, out: tuple[np.ndarray, ...], rows_of: Any) -> None:
        V, Ns, hs, _src, lo, hi, cnt, flags = out
        k = max(int(cnt.max()), 1) if cnt.size else 1
        self.V, self.N, self.h, self.cnt = V[:, :k + 1], Ns[:, :k], hs[:, :k], cnt
        # (columns from cnt on repeat the first vertex, so column k closes every polygon)
        self.ok, self.nonempty = flags[:, 0], flags[:, 1]
        self.fx, self.fz = flags[:, 2], flags[:, 3]
        self.all_ok = bool(self.ok.all())
        self.seg: dict[int, np.ndarray] = {}
        if not self.all_ok:
            for i in np.flatnonzero(self.nonempty & ~self.ok).tolist():  # rare
                N, h = rows_of(i)
                m = h.shape[0]
                scale = max(float(np.abs(h).max(initial=0.0)), 1.0)
                f = hi[i, :m] - lo[i, :m] >= -slack(scale)
                x0 = N[f] * h[f][:, None]
                T = np.stack((-N[f, 1], N[f, 0]), axis=1)
                self.seg[i] = np.concatenate((x0 + lo[i, :m][f][:, None] * T,
                                              x0 + hi[i, :m][f][:, None] * T))

    def degenerate_points(self, r: int) -> np.ndarray:
        """Points spanning the point/segment of a nonempty system without interior."""
        return self.seg[r]


def _polygons_from_rows(N: np.ndarray, h: np.ndarray) -> _Polys:
    """Convex polygons {x : N[r] x ≤ h[r]} for a batch of bounded systems (unit rows).

    One compiled call (:func:`hierstl.sets._planar.polygons_from_rows`): row i is an
    edge iff its line meets every other half-plane in a segment of positive length; its vertex
    is the segment's start (CCW). The H-representation comes out irredundant; emptiness and
    lower-dimensional results (a point, a segment) are recognised on the way.
    """
    N = np.ascontiguousarray(N, float)
    h = np.ascontiguousarray(h, float)
    return _Polys(polygons_from_rows(N, h), lambda i: (N[i], h[i]))


def _flat_piece(D: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed vertices, rows and offsets of the segment (or point) spanned by the points D.

    A segment p0p1 is {x : n·x = n·p0, t·p0 ≤ t·x ≤ t·p1} (two opposite rows and two caps), a
    point the degenerate box around it: four unit rows either way.
    """
    p1 = D[int(np.argmax(np.abs(D - D[0]).sum(axis=1)))]
    p0 = D[int(np.argmax(np.abs(D - p1).sum(axis=1)))]
    d = p1 - p0
    length = float(np.hypot(d[0], d[1]))
    if length <= slack(scale):
        N = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
        V = np.array([p0, p0])
        p1 = p0
    else:
        t = d / length
        N = np.array([[-t[1], t[0]], t, [t[1], -t[0]], -t])
        V = np.array([p0, p1, p0])
    h = N @ np.array([p0, p1, p0, p0]).T
    return V, N, np.diag(h).copy()


# ---------------------------------------------------------------------------------------------
# store and sets
# ---------------------------------------------------------------------------------------------


class _Store:
    """All pieces built by one engine, in one padded batch (layout: module docstring), with
    the rows and bounding box of Pre(piece) (filled by the engine when a piece is added)."""

    def __init__(self, nq: int) -> None:
        self.n, self.K, self.nq = 0, 12, nq
        self._alloc(256)

    def _alloc(self, cap: int) -> None:
        K, n, w = self.K, self.n, self.K + self.nq
        old = None if n == 0 else {k: getattr(self, k) for k in
                                   ("V", "N", "h", "ht", "cnt", "nrow", "lo", "hi", "PN", "Ph",
                                    "Plo", "Phi")}
        self.V = np.zeros((cap, K + 1, 2))
        self.N = np.zeros((cap, K, 2))
        self.h = np.zeros((cap, K))
        self.ht = np.zeros((cap, K))
        self.cnt = np.zeros(cap, np.intp)  # vertices
        self.nrow = np.zeros(cap, np.intp)  # rows (= cnt for polygons, 4 for flat pieces)
        self.lo = np.zeros((cap, 2))
        self.hi = np.zeros((cap, 2))
        self.PN = np.zeros((cap, w, 2))  # Pre rows: −B U first, then the piece's (padded)
        self.Ph = np.zeros((cap, w))
        self.Plo = np.zeros((cap, 2))
        self.Phi = np.zeros((cap, 2))
        if old is not None:
            for k, arr in old.items():
                new = getattr(self, k)
                new[:n] = _pad_cols(arr[:n], new.shape[1]) if arr.ndim > 1 else arr[:n]

    def add(self, p: _Polys, rows: np.ndarray) -> np.ndarray:
        """Store the given polygons of a :func:`_polygons_from_rows` result; their tokens."""
        return self.put(p.V, p.N, p.h, p.cnt, p.cnt, rows)

    def put(self, V: np.ndarray, N: np.ndarray, h: np.ndarray, cnt: np.ndarray,
            nrow: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Store pieces ``rows`` (default all) of closed vertices (m, kv + 1, 2), rows
        (m, kr, 2), offsets (m, kr) with their vertex and row counts; their tokens."""
        if rows is None:
            rows = np.arange(V.shape[0])
        m = rows.shape[0]
        kv, kr = V.shape[1] - 1, N.shape[1]
        cap = self.V.shape[0]
        if max(kv, kr) > self.K or self.n + m > cap:
            if max(kv, kr) > self.K:  # grow geometrically: tubes can add edges every step
                self.K = max(2 * self.K, kv, kr)
            self._alloc(cap if self.n + m <= cap else max(2 * cap, self.n + m))
        a = self.n
        store_put(self.V, self.N, self.h, self.ht, self.cnt, self.nrow, self.lo, self.hi, a,
                  V, N, h, cnt, nrow, rows)
        self.n = a + m
        return np.arange(a, a + m)


class _Set2:
    """A union of convex polygons: the tokens of its pieces in the engine's store."""

    __slots__ = ("ids", "store", "_key")

    def __init__(self, ids: np.ndarray, store: _Store) -> None:
        self.ids, self.store = ids, store
        self._key: frozenset[int] | None = None

    def key(self) -> frozenset[int]:
        if self._key is None:
            self._key = frozenset(self.ids.tolist())
        return self._key

    @property
    def pieces(self) -> list[np.ndarray]:
        """CCW vertex arrays of the pieces."""
        st = self.store
        return [st.V[i, :st.cnt[i]] for i in self.ids.tolist()]

    def is_empty(self) -> bool:
        return self.ids.size == 0


def _contains_matrix(a: _Set2, b: _Set2) -> np.ndarray:
    """[i, j] = piece i of a ⊆ piece j of b (every vertex of i satisfies the rows of j, with
    tolerance ATOL)."""
    st = a.store
    return contains_tokens(st.V, st.cnt, st.N, st.ht, st.nrow, a.ids, b.ids)


def _equal_piecewise(a: _Set2, b: _Set2) -> bool:
    """Sufficient equality test: every piece of a lies in a piece of b and vice versa."""
    st = a.store
    args = (st.V, st.cnt, st.N, st.ht, st.nrow)
    return bool(covered_piecewise(*args, a.ids, b.ids) and covered_piecewise(*args, b.ids, a.ids))


def _overlapping_boxes(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray,
                       hi_b: np.ndarray) -> np.ndarray:
    """[i, j] = boxes a_i and b_j overlap (with tolerance ATOL)."""
    return ((lo_a[:, None, :] <= hi_b[None, :, :] + ATOL).all(axis=2)
            & (lo_b[None, :, :] <= hi_a[:, None, :] + ATOL).all(axis=2))


# ---------------------------------------------------------------------------------------------
# the engine
# ---------------------------------------------------------------------------------------------


class PlanarEngine(EngineBase):
    """Drop-in replacement of the set-layer builder for deterministic 2-D models."""

    def __init__(self, model: Any) -> None:
        A = np.asarray(model.A, float)
        self.A = A
        self.c = np.asarray(model.c, float)
        Ainv = np.linalg.inv(A)
        negBU = np.asarray(model.U.vertices(), float) @ (-np.asarray(model.B, float)).T
        Q = Polytope.from_vertices(negBU)
        if not Q.is_full_dimensional():
            raise ValueError("planar engine needs a full-dimensional image B U")
        self.QV = np.asarray(Q.vertices(), float)
        self.QN = np.asarray(Q.A, float)
        # support directions giving the bounding box of Pre(P): d·x over x ∈ A⁻¹(M − c)
        # is h_M(A⁻ᵀ d) − d·A⁻¹c for d = +e1, +e2, −e1, −e2
        dirs = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
        self.box_dirs = dirs @ Ainv  # rows (A⁻ᵀ d)ᵀ
        self.box_off = dirs @ (Ainv @ self.c)
        self.n = 2
        self._nq = self.QN.shape[0]
        self._qbox_dirs = np.concatenate((self.QN, self.box_dirs))  # constant directions
        self._qbox_supp = (self._qbox_dirs @ self.QV.T).max(axis=1)  # their support in Q
        qp = self.QN @ A  # Pre rows from the normals of Q (the same for every piece)
        self._qpre_nrm = np.sqrt(qp[:, 0] ** 2 + qp[:, 1] ** 2)
        self._qpre_N = qp / self._qpre_nrm[:, None]
        self._qpre_c = self.QN @ self.c
        self.store = _Store(self._nq)
        self.empty = self._set(np.zeros(0, np.intp))
        self.flags: list[Approximation] = [Approximation.EXACT]
        self.dropped_degenerate = 0
        self.n_pre = 0
        self.n_equal_checks = 0
        self._memo: dict[tuple, tuple] = {}  # by identity of the operands (kept alive)
        self._out: dict[int, tuple[Any, Any]] = {}
        self._in: IdentityMemo[Any, _Set2] = IdentityMemo()
        self._poly: dict[int, Polytope] = {}
        # per piece pair: token of x ∩ Pre(z) (−1 empty); per piece: token of Pre(z) alone
        # (−1 empty, −2 not computed yet)
        self._pm: dict[tuple[int, int], int] = {}
        self._pa = np.full(0, -2, np.intp)
        self._pre_done = np.zeros(0, bool)

    def _set(self, ids: np.ndarray) -> _Set2:
        return _Set2(ids, self.store)

    def _add(self, P: _Polys, rows: np.ndarray) -> np.ndarray:
        """Store polygons (their Pre rows are computed when first needed)."""
        toks = self.store.add(P, rows)
        if self._pa.shape[0] < self.store.V.shape[0]:
            self._grow_memo(self.store.V.shape[0])
        return toks

    def _pre_rows_for(self, toks: np.ndarray) -> None:
        """Rows of Pre(z) = A⁻¹(z ⊕ (−B U) − c) and its bounding box, for pieces z (one
        compiled call, :func:`hierstl.sets.planar_batch.pre_rows`)."""
        st = self.store
        self._pre_done[toks] = True
        pre_rows(toks, st.V, st.cnt, st.N, st.nrow, self.QV, self._qbox_dirs, self._qbox_supp,
                 self._qpre_N, self._qpre_c, self._qpre_nrm, self.box_off, self.A, self.c,
                 st.PN, st.Ph, st.Plo, st.Phi)

    def _add_flat(self, P: _Polys, rows: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Store the segments/points of lower-dimensional results (rare; one at a time)."""
        Vs, Ns, hs = [], [], []
        for r, sc in zip(rows.tolist(), np.maximum(scale, 1.0).tolist(), strict=True):
            V, N, h = _flat_piece(P.degenerate_points(r), sc)
            Vs.append(_pad_cols(V[None], 3)[0])
            Ns.append(N)
            hs.append(h)
        cnt = np.array([2 if not np.array_equal(V[0], V[1]) else 1 for V in Vs], np.intp)
        st = self.store
        toks = st.put(np.stack(Vs), np.stack(Ns), np.stack(hs), cnt, np.full(len(Vs), 4))
        if self._pa.shape[0] < st.V.shape[0]:
            self._grow_memo(st.V.shape[0])
        return toks

    def _grow_memo(self, cap: int) -> None:
        n = self._pa.shape[0]
        pa = np.full(cap, -2, np.intp)
        pa[:n] = self._pa
        done = np.zeros(cap, bool)
        done[:n] = self._pre_done
        self._pa, self._pre_done = pa, done

    # -- conversion --------------------------------------------------------------------------
    def wrap(self, s: Any) -> Any:
        """Set-layer union/polytope → engine set (memoized by identity)."""
        if s is None or isinstance(s, _Set2):
            return s
        return self._in.get(s, self._wrapped)

    def _wrapped(self, s: Any) -> _Set2:
        pieces = s.pieces if isinstance(s, PolytopeUnion) else (s,)
        rows = []
        for p in pieces:
            if p.is_empty():
                continue
            if not p.is_bounded():
                raise ValueError("planar engine needs bounded pieces")
            rows.append((np.asarray(p.A, float), np.asarray(p.b, float)))
        out = self.empty
        if rows:
            m = max(len(b) for _, b in rows)
            N = np.stack([_pad_cols(A[None], m)[0] for A, _ in rows])
            h = np.stack([_pad_cols(b[None], m)[0] for _, b in rows])
            P = _polygons_from_rows(N, h)
            self.dropped_degenerate += int(np.count_nonzero(P.nonempty & ~P.ok))
            if P.ok.any():
                out = self._set(self._add(P, np.flatnonzero(P.ok)))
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
        for tok in s.ids.tolist():
            p = self._poly.get(tok)
            if p is None:
                p = self._poly[tok] = self._polytope(tok)
            pieces.append(p)
        u = PolytopeUnion(tuple(pieces), 2)
        self._out[id(s)] = (s, u)
        return u

    def _polytope(self, tok: int) -> Polytope:
        """The stored piece as a set-layer Polytope (its unit rows and CCW vertices).

        The rows are unit-normalized and irredundant by construction, so the set layer's public
        trusted constructor :meth:`Polytope.from_normalized` takes them as they are (it copies
        them), with the vertices as its cached V-representation (exact: the same polygon).
        Its finiteness/unit-norm checks are skipped (``check=False``): every stored row is a
        normalized input row, a row divided by its norm (Pre) or a unit segment row, and only
        polygons with finite vertices are stored (tested in tests/ttlt/test_planar_engine.py).
        """
        st = self.store
        c, r = int(st.cnt[tok]), int(st.nrow[tok])
        return Polytope.from_normalized(
            st.N[tok, :r], st.h[tok, :r], Approximation.EXACT, st.V[tok, :c], check=False
        )

    # -- memoization by identity -------------------------------------------------------------
    def _hit(self, key: tuple, operands: tuple) -> Any:
        hit = self._memo.get(key)
        if hit is not None and all(a is b for a, b in zip(hit[0], operands, strict=True)):
            return hit
        return None

    # -- the fused backward step -------------------------------------------------------------
    def _candidates(self, X: _Set2 | None, Z: _Set2) -> np.ndarray:
        """Tokens of the pieces x ∩ Pre(z) (X = None: Pre(z)) with the containment shortcuts,
        solving the pairs not seen before in one batch."""
        st = self.store
        todo = Z.ids[~self._pre_done[Z.ids]]
        if todo.size:
            self._pre_rows_for(todo)
        if X is None:
            zt = Z.ids
            res = self._pa[zt]
            unk = res == -2
            if unk.any():
                self._solve(np.full(int(unk.sum()), -1, np.intp), zt[unk])
                res = self._pa[zt]
            return res[res >= 0]
        pair = _overlapping_boxes(st.lo[X.ids], st.hi[X.ids], st.Plo[Z.ids], st.Phi[Z.ids])
        I, J = np.nonzero(pair)
        xt, zt = X.ids[I], Z.ids[J]
        xl, zl = xt.tolist(), zt.tolist()
        keys = list(zip(xl, zl, strict=True))
        memo = self._pm
        unk = [i for i, k in enumerate(keys) if k not in memo]
        if unk:
            self._solve(xt[unk], zt[unk])
        res = [memo[k] for k in keys]
        # containment shortcuts (as in inter): x ⊆ Pre(z) makes every other x ∩ Pre(z')
        # redundant, Pre(z) ⊆ x every other x' ∩ Pre(z)  (a few dozen pairs: plain Python)
        pa = self._pa[zt].tolist()
        whole_x = {x for x, t in zip(xl, res, strict=True) if t == x}
        whole_z = {z for z, t, q in zip(zl, res, pa, strict=True) if t == q >= 0}
        out: dict[int, None] = {}
        for x, z, t, q in zip(xl, zl, res, pa, strict=True):
            if t < 0:
                continue
            if x in whole_x:
                if t == x:
                    out[t] = None
            elif z in whole_z:
                if t == q:
                    out[t] = None
            else:
                out[t] = None
        return np.fromiter(out, np.intp, len(out))

    def _solve(self, xa: np.ndarray, za: np.ndarray) -> None:
        """x ∩ Pre(z) for token pairs (x = −1: Pre(z) alone), one batched call."""
        st = self.store
        xl, zl = xa.tolist(), za.tolist()
        nq = self._nq

        def rows_of(r: int) -> tuple[np.ndarray, np.ndarray]:  # the input rows of pair r
            x, z = xl[r], zl[r]
            kx = int(st.nrow[x]) if x >= 0 else 0
            kz = nq + int(st.nrow[z])
            return (np.concatenate((st.N[x, :kx], st.PN[z, :kz])),
                    np.concatenate((st.h[x, :kx], st.Ph[z, :kz])))

        P = _Polys(polygons_of_pairs(st.N, st.h, st.nrow, st.PN, st.Ph, nq, xa, za), rows_of)
        fx, fz = P.fx.tolist(), P.fz.tolist()  # every edge from x / from Pre(z)
        ok = P.ok.tolist()
        pa = self._pa
        pal = pa[za].tolist()
        result = [-1] * len(xl)
        new_rows = []
        for r, (x, q) in enumerate(zip(xl, pal, strict=True)):
            if not ok[r]:
                continue
            if fx[r] and x >= 0:
                result[r] = x  # x ⊆ Pre(z): the piece itself
            elif fz[r] and q >= 0:
                result[r] = q  # Pre(z) ⊆ x: the Pre piece
            else:
                new_rows.append(r)
        if new_rows:
            toks = self._add(P, np.asarray(new_rows, np.intp)).tolist()
            for r, t in zip(new_rows, toks, strict=True):
                result[r] = t
                if fz[r] and pa[zl[r]] < 0:  # the first new piece equal to Pre(z)
                    pa[zl[r]] = t
        if P.seg:  # lower-dimensional intersections (segments, points) are kept
            flat = np.fromiter(P.seg, np.intp, len(P.seg))
            scale = np.array([np.abs(rows_of(r)[1]).max() for r in flat.tolist()])
            toks = self._add_flat(P, flat, scale).tolist()
            for r, t in zip(flat.tolist(), toks, strict=True):
                result[r] = t
        memo = self._pm
        for x, z, t in zip(xl, zl, result, strict=True):
            if x >= 0:
                memo[(x, z)] = t
            elif pa[z] < 0:
                pa[z] = t

    def _prune_same(self, toks: np.ndarray, Z: _Set2 | None) -> tuple[_Set2, bool]:
        """Prune the pieces ``toks``; whether the result equals Z (the sufficient piecewise
        test of :meth:`same`, with the tokens' identity first)."""
        L = toks.size
        if L > 1:
            st = self.store
            toks = prune_tokens(st.V, st.cnt, st.N, st.ht, st.nrow, toks)
        res = self._set(toks)
        if Z is None:
            return res, False
        self.n_equal_checks += 1
        if Z.is_empty() or L == 0:
            return res, Z.is_empty() and L == 0
        if res.key() == Z.key():
            return res, True
        return res, _equal_piecewise(res, Z)

    def step(self, X: Any, Z: Any, acc: Any = None, union: bool = False) -> tuple[Any, bool]:
        """One backward step: cand = X ∩ Pre(Z) (∪ acc if ``union``); returns (Z, True) if cand
        equals Z (fixed point), else (cand, False). Same results as :meth:`pre_inter`,
        :meth:`union` and :meth:`same` in sequence, with one containment matrix."""
        key = ("step", id(X), id(Z), id(acc), union)
        hit = self._hit(key, (X, Z, acc))
        if hit is not None:
            return hit[1]
        plain = (Z is None or not isinstance(Z, _Set2) or (X is not None and X.is_empty())
                 or (union and (acc is None or acc.is_empty())) or Z.is_empty())
        if plain:
            r = super().step(X, Z, acc, union)
        else:
            self.n_pre += 1
            charge_tube()
            toks = self._candidates(X, Z)
            if union:
                toks = np.concatenate((acc.ids, toks))
            res, same = self._prune_same(toks, Z)
            r = (Z, True) if same else (res, False)
        self._memo[key] = ((X, Z, acc), r)
        return r

    # -- set-layer-compatible operations -----------------------------------------------------
    def pre(self, Z: Any) -> Any:
        """Pre(Z)."""
        return self.pre_inter(None, Z)

    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z) (X = None: the whole space)."""
        if Z is None:
            return X
        key = ("pre", id(X), id(Z))
        hit = self._hit(key, (X, Z))
        if hit is not None:
            return hit[1]
        if Z.is_empty() or (X is not None and X.is_empty()):
            R = self.empty
        else:
            self.n_pre += 1
            charge_tube()
            R = self._prune_same(self._candidates(X, Z), None)[0]
        self._memo[key] = ((X, Z), R)
        return R

    def _meet(self, a: _Set2, b: _Set2) -> _Set2:
        key = ("inter", id(a), id(b))
        hit = self._hit(key, (a, b))
        if hit is not None:
            return hit[1]
        r = self.empty if (a.is_empty() or b.is_empty()) else self._intersect(a, b)
        self._memo[key] = ((a, b), r)
        return r

    def _intersect(self, a: _Set2, b: _Set2) -> _Set2:
        # containment shortcuts: a_i ⊆ b_j gives a_i and makes every other a_i ∩ b_j' redundant
        # (and symmetrically), so no polygon is rebuilt for them
        ab = _contains_matrix(a, b)
        ba = _contains_matrix(b, a)
        skip_a = np.asarray(ab.any(axis=1))
        skip_b = np.asarray(ba.any(axis=1) & ~np.any(ba & skip_a[None, :], axis=1))
        out = [a.ids[skip_a], b.ids[skip_b]]
        st = self.store
        pair = ((~skip_a)[:, None] & (~skip_b)[None, :]
                & _overlapping_boxes(st.lo[a.ids], st.hi[a.ids], st.lo[b.ids], st.hi[b.ids]))
        I, J = np.nonzero(pair)
        if I.size:
            st = self.store
            ia, ib = a.ids[I], b.ids[J]
            h = np.concatenate((st.h[ia], st.h[ib]), axis=1)
            P = _polygons_from_rows(np.concatenate((st.N[ia], st.N[ib]), axis=1), h)
            good = np.flatnonzero(P.ok)
            if good.size:
                out.append(self._add(P, good))
            flat = np.flatnonzero(P.nonempty & ~P.ok)
            if flat.size:  # lower-dimensional intersections are kept
                out.append(self._add_flat(P, flat, np.abs(h[flat]).max(axis=1)))
        toks = np.concatenate(out)
        return self._prune_same(toks, None)[0] if toks.size else self.empty

    def _join(self, a: _Set2, b: _Set2) -> _Set2:
        return self._prune_same(np.concatenate((a.ids, b.ids)), None)[0]

    def _equal(self, a: _Set2, b: _Set2) -> bool:
        return a.key() == b.key() or _equal_piecewise(a, b)
