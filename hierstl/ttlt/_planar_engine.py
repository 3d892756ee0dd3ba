"""Private fast engine for the tTLT construction: unions of convex polygons, deterministic 2-D.

Used by :func:`hierstl.ttlt.construct.construct` when the state is 2-D, the model is
deterministic (W = {0}, no nonlinearity), A is invertible and U is a polytope — the abstract
system of Section V. It performs the same set operations as the set-layer builder (and is tested
against it): Pre(P) = A⁻¹(P ⊕ (−B U) − c) per piece (exact: Pre of a union is the union of the
Pre for a deterministic system), intersections, unions with containment pruning, and the
sufficient equality test used for fixed-point detection. Every operation is exact up to the
floating-point tolerance ``TOL`` (relative to the offsets); none approximates.

How it is fast
--------------
The construction performs a few hundred operations on unions of a handful of small polygons, so
the cost is the number of NumPy calls, not arithmetic. Hence:

* **One batched primitive.** :func:`_polygons_from_rows` turns a batch of half-plane systems
  (unit rows, padded by repeating a row) into polygons: for every row, the interval of its line
  allowed by the other rows; the rows with an interval of positive length are the edges, their
  interval starts (sorted by the angle of the normal) the CCW vertices. The H-representation
  comes out irredundant, no vertex enumeration or hull is needed, and emptiness and
  lower-dimensional results (a point, a segment) are recognised on the way.
* **Pre by support functions.** The facet normals of P ⊕ Q are those of P and Q, with offsets
  h_P(n) + h_Q(n) (maxima over vertices). Their preimage under x ↦ A x + c gives the rows of
  Pre(P) directly, and the bounding box of Pre(P) by four more support values.
* **Fused X ∩ Pre(Z)** (:meth:`PlanarEngine.pre_inter`, the only way the recursions use Pre):
  the rows of every candidate pair x_i, Pre(z_j) (bounding boxes overlap) are stacked and solved
  in one call. A pair whose irredundant rows all come from x_i (x_i ⊆ Pre(z_j)) gives back the
  piece x_i itself.
* **A piece store with tokens.** All pieces live in one padded array store; a set is an array of
  tokens. Results are memoized per set (by identity, as in the set-layer builder) *and per
  piece pair*, a piece passed on unchanged keeps its token (so it is converted to a
  :class:`hierstl.sets.Polytope` once, and sets with the same tokens are equal without a test),
  and containment between all pieces of two sets is one matrix product.

Store layout: ``V`` (p, K + 1, 2) CCW vertices of piece i in ``V[i, :cnt[i]]``, the remaining
columns repeating ``V[i, 0]``; ``N`` (p, K, 2), ``h`` (p, K) the edge rows (edge k from vertex k
to k + 1), padding columns repeating row 0; ``ht`` = h + TOL (1 + |h|) the tolerant offsets of
containment tests; ``lo``/``hi`` bounding boxes.

Pieces without interior (area ≤ ``AREA_TOL``·scale²) are dropped; the builder records it and the
construction then flags the tree INNER (the dropped points form a set of measure zero).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl.sets import Approximation, Polytope, PolytopeUnion

TOL = 1e-9
AREA_TOL = 1e-10
_PARALLEL = 1e-12  # |n_i × n_j| below which two unit normals are parallel
_EDGE = 1e-9  # relative length below which an edge is dropped (its endpoints coincide)
_TIE = 1e-12  # relative offset difference below which parallel rows are duplicates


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
    """Result of :func:`_polygons_from_rows` for a batch of n systems."""

    __slots__ = ("V", "N", "h", "cnt", "ok", "nonempty", "src", "seg")

    def __init__(self, V: np.ndarray, N: np.ndarray, h: np.ndarray, cnt: np.ndarray,
                 ok: np.ndarray, nonempty: np.ndarray, src: np.ndarray,
                 seg: dict[int, np.ndarray]) -> None:
        self.V, self.N, self.h, self.cnt = V, N, h, cnt
        self.ok, self.nonempty, self.src, self.seg = ok, nonempty, src, seg  # seg: row → points

    def degenerate_points(self, r: int) -> np.ndarray:
        """Points spanning the point/segment of a nonempty system without interior."""
        return self.seg[r]


_ROT = np.array([-1.0, 1.0])
_SIGN: dict[int, np.ndarray] = {}


def _tie_sign(m: int) -> np.ndarray:
    """[i, j] = +1 if j < i, else −1 (the diagonal too: a row never removes itself)."""
    e = _SIGN.get(m)
    if e is None:
        idx = np.arange(m)
        e = _SIGN[m] = np.where(idx[None, :] < idx[:, None], 1.0, -1.0)
    return e


def _polygons_from_rows(N: np.ndarray, h: np.ndarray) -> _Polys:
    """Convex polygons {x : N[r] x ≤ h[r]} for a batch of bounded systems (unit rows).

    Row i is an edge iff its line meets every other half-plane in a segment of length
    > ``_EDGE``·scale; its vertex is the segment's start (CCW). Parallel rows of the same
    direction: the smaller offset wins (the earlier row within ``_TIE``: duplicates and padding);
    a parallel row of the opposite direction that excludes the line (beyond ``TOL``) empties it.
    Returns closed CCW vertices, the edge rows in the store layout, counts, ``ok`` (a polygon with
    interior), ``nonempty`` and ``src`` (for each edge, the index of its row in the input).
    """
    n, m = h.shape
    T = N[..., ::-1] * _ROT  # CCW edge directions t = (−n_y, n_x)
    Nt = N.transpose(0, 2, 1)
    G = N @ Nt  # n_i · n_j
    Ta = T @ Nt  # t_i · n_j  (= n_i × n_j, exactly antisymmetric)
    B = h[:, None, :] - h[:, :, None] * G  # h_j − n_j · (h_i n_i): slack of row j on line i
    ah = np.abs(h)
    scale = ah.max(axis=1, initial=1.0)[:, None]
    par = np.abs(Ta) <= _PARALLEL
    # parallel row j removes row i iff key < 0: same direction and a smaller offset (B ≈
    # h_j − h_i; ties within _TIE: the earlier row), or the opposite direction excluding line i
    key = B + np.where(G > 0, (-_TIE * scale)[..., None] * _tie_sign(m),
                       TOL * (1.0 + ah)[:, None, :])
    R = B / np.where(par, 1.0, Ta)
    hi = np.where(Ta > _PARALLEL, R, np.where(par & (key < 0), -np.inf, np.inf)).min(axis=2)
    lo = np.where(Ta < -_PARALLEL, R, -np.inf).max(axis=2)
    length = hi - lo
    feasible = length >= -TOL * scale
    edge = length > _EDGE * scale
    cnt = edge.sum(axis=1)
    order = np.argsort(np.where(edge, np.arctan2(N[..., 1], N[..., 0]), np.inf), axis=1)
    k = max(int(cnt.max()), 1)
    r = np.arange(k + 1)
    rows = np.arange(n)[:, None]
    src = order[rows, np.where(r < cnt[:, None], r, 0)]  # (n, k + 1) row of each edge (closed)
    Ns, hs = N[rows, src], h[rows, src]
    Vc = Ns * hs[..., None] + lo[rows, src][..., None] * T[rows, src]
    x, y = Vc[..., 0], Vc[..., 1]
    area2 = np.sum(x[:, :-1] * y[:, 1:] - y[:, :-1] * x[:, 1:], axis=1)
    ok = (cnt >= 3) & (area2 > (2.0 * AREA_TOL) * scale[:, 0] ** 2)
    nonempty = feasible.any(axis=1)
    segs: dict[int, np.ndarray] = {}
    bad = nonempty & ~ok
    if bad.any():  # rare: keep the point/segment
        for i in np.flatnonzero(bad).tolist():
            f = feasible[i]
            x0 = N[i, f] * h[i, f][:, None]
            segs[i] = np.concatenate((x0 + lo[i, f][:, None] * T[i, f],
                                      x0 + hi[i, f][:, None] * T[i, f]))
    return _Polys(Vc, Ns[:, :-1], hs[:, :-1], cnt, ok, nonempty, src[:, :-1], segs)


def _segment_covered(D: np.ndarray, s: _Set2) -> bool:
    """Whether the point or segment spanned by the points D lies in the union of s's pieces."""
    d = D - D[0]
    far = int(np.argmax(np.einsum("ij,ij->i", d, d)))
    p0, p1 = D[0], D[far]
    seg = p1 - p0
    intervals = []
    st = s.store
    for i in s.ids.tolist():
        H, h = st.N[i, :st.cnt[i]], st.h[i, :st.cnt[i]]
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


# ---------------------------------------------------------------------------------------------
# store and sets
# ---------------------------------------------------------------------------------------------


class _Store:
    """All pieces built by one engine, in one padded batch (layout: module docstring)."""

    def __init__(self) -> None:
        self.n, self.K = 0, 4
        self._alloc(64)

    def _alloc(self, cap: int) -> None:
        K, n = self.K, self.n
        old = None if n == 0 else (self.V, self.N, self.h, self.ht, self.cnt, self.lo, self.hi)
        self.V = np.zeros((cap, K + 1, 2))
        self.N = np.zeros((cap, K, 2))
        self.h = np.zeros((cap, K))
        self.ht = np.zeros((cap, K))
        self.cnt = np.zeros(cap, int)
        self.lo = np.zeros((cap, 2))
        self.hi = np.zeros((cap, 2))
        if old is not None:
            V, N, h, ht, cnt, lo, hi = old
            self.V[:n] = _pad_cols(V[:n], K + 1)
            self.N[:n] = _pad_cols(N[:n], K)
            self.h[:n] = _pad_cols(h[:n], K)
            self.ht[:n] = _pad_cols(ht[:n], K)
            self.cnt[:n], self.lo[:n], self.hi[:n] = cnt[:n], lo[:n], hi[:n]

    def add(self, p: _Polys, rows: np.ndarray) -> list[int]:
        """Store the given polygons of a :func:`_polygons_from_rows` result; their tokens."""
        m = rows.size
        V, N, h, cnt = p.V[rows], p.N[rows], p.h[rows], p.cnt[rows]
        k = N.shape[1]
        if k > self.K or self.n + m > self.V.shape[0]:
            self.K = max(self.K, k)
            self._alloc(max(2 * self.V.shape[0], self.n + m))
        K, a, b = self.K, self.n, self.n + m
        self.V[a:b] = _pad_cols(V, K + 1)
        self.N[a:b] = _pad_cols(N, K)
        self.h[a:b] = _pad_cols(h, K)
        self.ht[a:b] = self.h[a:b] + TOL * (1.0 + np.abs(self.h[a:b]))
        self.cnt[a:b] = cnt
        self.lo[a:b] = V.min(axis=1)
        self.hi[a:b] = V.max(axis=1)
        self.n = b
        return list(range(a, b))


class _Set2:
    """A union of convex polygons: the tokens of its pieces in the engine's store."""

    __slots__ = ("ids", "store", "_g", "_key")

    def __init__(self, ids: np.ndarray, store: _Store) -> None:
        self.ids, self.store, self._g, self._key = ids, store, None, None

    def gather(self) -> tuple[np.ndarray, ...]:
        """(V, N, ht, lo, hi) of the pieces (cached)."""
        if self._g is None:
            st, i = self.store, self.ids
            k = int(st.cnt[i].max()) if i.size else 1  # drop the store's extra padding
            self._g = (st.V[i, :k + 1], st.N[i, :k], st.ht[i, :k], st.lo[i], st.hi[i])
        return self._g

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
    """[i, j] = piece i of a ⊆ piece j of b (every vertex of a_i satisfies b_j, tolerance TOL)."""
    Va = a.gather()[0]
    _, Nb, htb = b.gather()[:3]
    pa, ka = Va.shape[:2]
    pb, kb = Nb.shape[:2]
    vals = Va.reshape(pa * ka, 2) @ Nb.reshape(pb * kb, 2).T
    ok = vals.reshape(pa, ka, pb, kb) <= htb.reshape(1, 1, pb, kb)
    return ok.all(axis=(1, 3))


# ---------------------------------------------------------------------------------------------
# the engine
# ---------------------------------------------------------------------------------------------


class PlanarEngine:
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
        self.store = _Store()
        self.empty = self._set([])
        self.flags: list[Approximation] = [Approximation.EXACT]
        self.dropped_degenerate = 0
        self.n_pre = 0
        self.n_equal_checks = 0
        self._pre_set: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self._int: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self._out: dict[int, tuple[Any, Any]] = {}
        self._in: dict[int, tuple[Any, Any]] = {}
        self._poly: dict[int, Polytope] = {}
        # Pre(z) rows per token z (rows of −B U first), bounding boxes, computed flags
        self._nq = self.QN.shape[0]
        self._pre_N = np.zeros((0, self._nq + 1, 2))
        self._pre_h = np.zeros((0, self._nq + 1))
        self._pre_lo = np.zeros((0, 2))
        self._pre_hi = np.zeros((0, 2))
        self._pre_done = np.zeros(0, bool)
        self._pair: dict[tuple[int, int], int] = {}  # (x token | −1, z token) → token | −1
        self._degenerate: dict[tuple[int, int], np.ndarray] = {}

    def _set(self, ids: list[int] | np.ndarray) -> _Set2:
        return _Set2(np.asarray(ids, dtype=np.intp), self.store)

    # -- conversion --------------------------------------------------------------------------
    def wrap(self, s: Any) -> Any:
        """Set-layer union/polytope → engine set (memoized by identity)."""
        if s is None or isinstance(s, _Set2):
            return s
        hit = self._in.get(id(s))
        if hit is not None and hit[0] is s:
            return hit[1]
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
                out = self._set(self.store.add(P, np.flatnonzero(P.ok)))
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

        The rows are unit-normalized and irredundant by construction, so the set layer's
        trusted constructor ``Polytope._raw`` takes them as they are, with the vertices as its
        cached V-representation (exact: the same polygon). Without it (a set layer that
        renamed it), the public constructor normalizes the rows again.
        """
        st = self.store
        c = int(st.cnt[tok])
        N, h, V = st.N[tok, :c].copy(), st.h[tok, :c].copy(), st.V[tok, :c].copy()
        raw = getattr(Polytope, "_raw", None)
        if raw is None:  # pragma: no cover - depends on the set layer's internals
            return Polytope(N, h)
        return raw(N, h, Approximation.EXACT, V)

    # -- operations --------------------------------------------------------------------------
    def _pruned(self, ids: list[int]) -> _Set2:
        """The union of the given pieces without pieces contained in another (equal pieces:
        the last is kept)."""
        s = self._set(ids)
        k = len(ids)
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
        return self._set([t for i, t in enumerate(ids) if i not in dropped])

    def _ensure_pre_rows(self, toks: list[int]) -> None:
        """Rows and bounding boxes of Pre(z) for the given tokens (batched, memoized).

        Row layout of Pre(z): the rows from −B U first, then those of z (its padding last).
        """
        st = self.store
        if self._pre_N.shape[0] < st.V.shape[0] or self._pre_N.shape[1] < st.K + self._nq:
            self._grow_pre()
        done = self._pre_done
        todo = [t for t in toks if not done[t]]
        if not todo:
            return
        z = np.asarray(todo, dtype=np.intp)
        Vz, Nz = st.V[z], st.N[z]  # (p, K+1, 2), (p, K, 2)
        p = z.size
        # normals of P ⊕ Q and the box directions; support of P ⊕ Q = h_P + h_Q
        Dirs = np.concatenate((np.broadcast_to(self.QN, (p,) + self.QN.shape), Nz,
                               np.broadcast_to(self.box_dirs, (p, 4, 2))), axis=1)
        supp = (np.einsum("pkd,pmd->pkm", Dirs, Vz).max(axis=2)
                + (Dirs @ self.QV.T).max(axis=2))
        nf = Dirs.shape[1] - 4
        NM, hM = Dirs[:, :nf], supp[:, :nf]
        # preimage of {y : N y ≤ h} under x ↦ A x + c
        NP = NM @ self.A
        nrm = np.sqrt(NP[..., 0] ** 2 + NP[..., 1] ** 2)
        self._pre_N[z, :nf] = NP / nrm[..., None]
        self._pre_h[z, :nf] = (hM - NM @ self.c) / nrm
        self._pre_N[z, nf:] = self._pre_N[z, :1]
        self._pre_h[z, nf:] = self._pre_h[z, :1]
        box = supp[:, nf:] - self.box_off  # max x, max y, max −x, max −y of Pre(z)
        self._pre_lo[z] = -box[:, 2:]
        self._pre_hi[z] = box[:, :2]
        done[z] = True

    def _grow_pre(self) -> None:
        st = self.store
        cap, width = st.V.shape[0], st.K + self._nq
        n_old = self._pre_N.shape[0]
        N = np.zeros((cap, width, 2))
        h = np.zeros((cap, width))
        N[:n_old] = _pad_cols(self._pre_N, width)
        h[:n_old] = _pad_cols(self._pre_h, width)
        self._pre_N, self._pre_h = N, h
        for name in ("_pre_lo", "_pre_hi"):
            old = getattr(self, name)
            new = np.zeros((cap, 2))
            new[:n_old] = old
            setattr(self, name, new)
        done = np.zeros(cap, bool)
        done[:n_old] = self._pre_done
        self._pre_done = done

    def pre(self, Z: Any) -> Any:
        """Pre(Z) (= pre_inter(None, Z))."""
        return self.pre_inter(None, Z)

    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z) (X = None: the whole space)."""
        if Z is None:
            return X
        key = (id(X), id(Z))
        hit = self._pre_set.get(key)
        if hit is not None and hit[0] is X and hit[1] is Z:
            return hit[2]
        if Z.is_empty() or (X is not None and X.is_empty()):
            R = self.empty
        else:
            self.n_pre += 1
            R = self._pre_inter(X, Z)
        self._pre_set[key] = (X, Z, R)
        return R

    def _pre_inter(self, X: _Set2 | None, Z: _Set2) -> _Set2:
        ztoks = Z.ids.tolist()
        self._ensure_pre_rows(ztoks)
        if X is None:
            xt = [-1] * len(ztoks)
            zt = ztoks
        else:
            # candidate pairs: bounding boxes overlap
            lo_x, hi_x = X.gather()[3:]
            zlo, zhi = self._pre_lo[Z.ids], self._pre_hi[Z.ids]
            pair = (np.all(lo_x[:, None, :] <= zhi[None, :, :] + TOL, axis=2)
                    & np.all(zlo[None, :, :] <= hi_x[:, None, :] + TOL, axis=2))
            I, J = np.nonzero(pair)
            xt = X.ids[I].tolist()
            zt = Z.ids[J].tolist()
        memo = self._pair
        keys = list(zip(xt, zt, strict=True))
        todo = [k for k in keys if k not in memo]
        if todo:
            self._solve_pairs(todo)
        # containment shortcuts (as in inter): x ⊆ Pre(z) makes every other x ∩ Pre(z')
        # redundant, Pre(z) ⊆ x every other x' ∩ Pre(z)
        res_of = [memo[k] for k in keys]
        pre_tok = [memo.get((-1, z), -2) for z in zt]
        whole_x = {x for (x, _), t in zip(keys, res_of, strict=True) if t == x}
        whole_z = {z for z, t, p in zip(zt, res_of, pre_tok, strict=True) if t == p}
        out = []
        for (x, z), t, p in zip(keys, res_of, pre_tok, strict=True):
            if t < 0:
                continue
            if x in whole_x:
                if t == x:
                    out.append(t)
            elif z in whole_z:
                if t == p:
                    out.append(t)
            else:
                out.append(t)
        res = self._pruned(list(dict.fromkeys(out)))
        for k in keys:  # a point/segment not covered by the kept pieces is a real loss
            D = self._degenerate.get(k)
            if D is not None and not _segment_covered(D, res):
                self.dropped_degenerate += 1
        return res

    def _solve_pairs(self, keys: list[tuple[int, int]]) -> None:
        """x ∩ Pre(z) for (x token, z token) pairs (x = −1: Pre(z) alone), one batched call."""
        st = self.store
        xa = np.array([k[0] for k in keys], dtype=np.intp)
        za = np.array([k[1] for k in keys], dtype=np.intp)
        alone = xa < 0
        kz = self._nq + int(st.cnt[za].max())
        if alone.all():
            kx = 0
            N, h = self._pre_N[za, :kz], self._pre_h[za, :kz]
        else:
            kx = int(st.cnt[xa[~alone]].max())
            xs = np.where(alone, xa.max(), xa)
            N = np.concatenate((st.N[xs, :kx], self._pre_N[za, :kz]), axis=1)
            h = np.concatenate((st.h[xs, :kx], self._pre_h[za, :kz]), axis=1)
            if alone.any():  # Pre(z) alone: its first row in the x block
                N[alone, :kx] = self._pre_N[za[alone], :1]
                h[alone, :kx] = self._pre_h[za[alone], :1]
        P = _polygons_from_rows(N, h)
        pad = np.arange(P.src.shape[1])[None, :] >= P.cnt[:, None]
        from_x = (np.all((P.src < kx) | pad, axis=1) & ~alone).tolist()
        from_z = (np.all((P.src >= kx) | pad, axis=1) | alone).tolist()
        ok = P.ok.tolist()
        memo = self._pair
        new_rows: list[int] = []
        for r, (x, z) in enumerate(keys):
            if not ok[r]:
                memo[keys[r]] = -1
                if P.nonempty[r]:
                    self._degenerate[keys[r]] = P.degenerate_points(r)
            elif from_x[r]:
                memo[keys[r]] = x  # x ⊆ Pre(z): the piece itself
            elif from_z[r] and (-1, z) in memo:
                memo[keys[r]] = memo[(-1, z)]  # Pre(z) ⊆ x: the Pre piece
            else:
                new_rows.append(r)
        if new_rows:
            toks = self.store.add(P, np.asarray(new_rows, dtype=np.intp))
            for r, t in zip(new_rows, toks, strict=True):
                memo[keys[r]] = t
                z = keys[r][1]
                if from_z[r] and (-1, z) not in memo:
                    memo[(-1, z)] = t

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
        out = a.ids[skip_a].tolist() + b.ids[skip_b].tolist()
        lo_a, hi_a = a.gather()[3:]
        lo_b, hi_b = b.gather()[3:]
        pair = ((~skip_a)[:, None] & (~skip_b)[None, :]
                & np.all(lo_a[:, None, :] <= hi_b[None, :, :] + TOL, axis=2)
                & np.all(lo_b[None, :, :] <= hi_a[:, None, :] + TOL, axis=2))
        I, J = np.nonzero(pair)
        degenerate = []
        if I.size:
            st = self.store
            ia, ib = a.ids[I], b.ids[J]
            P = _polygons_from_rows(np.concatenate((st.N[ia], st.N[ib]), axis=1),
                                    np.concatenate((st.h[ia], st.h[ib]), axis=1))
            good = np.flatnonzero(P.ok)
            if good.size:
                out += self.store.add(P, good)
            degenerate = [P.degenerate_points(r)
                          for r in np.flatnonzero(P.nonempty & ~P.ok).tolist()]
        res = self._pruned(out) if out else self.empty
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
        return self._pruned(a.ids.tolist() + b.ids.tolist())

    def same(self, a: Any, b: Any) -> bool:
        if a is b:
            return True
        if a is None or b is None:
            return False
        self.n_equal_checks += 1
        if a.is_empty() or b.is_empty():
            return a.is_empty() and b.is_empty()
        if a.key() == b.key():
            return True
        return bool(_contains_matrix(a, b).any(axis=1).all()
                    and _contains_matrix(b, a).any(axis=1).all())
