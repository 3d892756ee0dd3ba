"""Compiled kernels of the planar engine (:mod:`hierstl.ttlt._planar_engine`), with Numba.

The construction of Section V performs a few hundred operations on unions of a handful of small
polygons (at most a few dozen half-planes each): NumPy spends its time dispatching calls on tiny
arrays, not computing. These kernels do each batched operation in one compiled call, with plain
loops and early exits. They are pure functions of arrays (results are written to arrays the
caller passes or returned); the engine keeps the bookkeeping (tokens, memos, store growth).

Numba compiles each kernel on its first call and caches the machine code next to this file
(``cache=True``), so only the first process on a machine pays the compile time.

Tolerances are the engine's (see its module docstring): ``TOL`` relative containment slack,
``AREA_TOL`` the area below which a polygon has no interior, ``PARALLEL``/``EDGE``/``TIE`` the
parallel-row, edge-length and duplicate-row thresholds.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TOL = 1e-9
AREA_TOL = 1e-10
PARALLEL = 1e-12  # |n_i × n_j| below which two unit normals are parallel
EDGE = 1e-9  # relative length below which an edge is dropped (its endpoints coincide)
TIE = 1e-12  # relative offset difference below which parallel rows are duplicates


@njit(cache=True)
def _polygon_of_rows(Nr, hr, m, kx, r, V, Ns, hs, src, lo, hi, cnt, flags):  # pragma: no cover
    """The convex polygon {x : Nr[i] x ≤ hr[i], i < m} (unit rows, bounded) into row r.

    Row i is an edge iff its line meets every other half-plane in a segment of length
    > EDGE·scale; its vertex is the segment's start (CCW, t_i = (−n_iy, n_ix)). Parallel rows of
    the same direction: the smaller offset wins (the earlier row within TIE: duplicates and
    padding); a parallel row of the opposite direction that excludes the line (beyond TOL)
    empties it. Writes the edges sorted by the angle of their normal: vertices V[r, :c + 1]
    (closed), rows Ns[r, :c], hs[r, :c] and their input rows src[r, :c], padding columns
    repeating the first edge; lo/hi[r, :m] the interval of each input row's line; cnt[r] = c;
    flags[r] = (ok: interior, nonempty, every edge from rows < kx, every edge from rows ≥ kx).
    """
    scale = 1.0
    for i in range(m):
        a = abs(hr[i])
        if a > scale:
            scale = a
    ne = 0
    area2 = 0.0
    ang = np.empty(m)
    for i in range(m):
        nix, niy = Nr[i, 0], Nr[i, 1]
        hi_i = math.inf
        lo_i = -math.inf
        for j in range(m):
            if j == i:
                continue
            njx, njy = Nr[j, 0], Nr[j, 1]
            g = nix * njx + niy * njy
            ta = nix * njy - niy * njx  # t_i · n_j
            b = hr[j] - hr[i] * g  # slack of row j on the foot point of line i
            if abs(ta) <= PARALLEL:
                if g > 0.0:
                    thr = (TIE if j < i else -TIE) * scale
                else:
                    thr = -TOL * (1.0 + abs(hr[j]))
                if b < thr:
                    hi_i = -math.inf
            elif ta > PARALLEL:
                q = b / ta
                if q < hi_i:
                    hi_i = q
            else:
                q = b / ta
                if q > lo_i:
                    lo_i = q
        lo[r, i] = lo_i
        hi[r, i] = hi_i
        length = hi_i - lo_i
        if length > EDGE * scale:
            src[r, ne] = i
            ang[ne] = math.atan2(niy, nix)
            ne += 1
            area2 += hr[i] * length
    # insertion sort of the edges by angle (a few dozen at most)
    for a in range(1, ne):
        key, s = ang[a], src[r, a]
        b = a - 1
        while b >= 0 and ang[b] > key:
            ang[b + 1] = ang[b]
            src[r, b + 1] = src[r, b]
            b -= 1
        ang[b + 1] = key
        src[r, b + 1] = s
    cnt[r] = ne
    width = src.shape[1]
    first = src[r, 0] if ne > 0 else 0
    for a in range(ne, width):
        src[r, a] = first
    allx = True
    allz = True
    for a in range(width):
        s = src[r, a]
        nx, ny = Nr[s, 0], Nr[s, 1]
        Ns[r, a, 0] = nx
        Ns[r, a, 1] = ny
        hs[r, a] = hr[s]
        V[r, a, 0] = nx * hr[s] - lo[r, s] * ny
        V[r, a, 1] = ny * hr[s] + lo[r, s] * nx
        if a < ne:
            if s >= kx:
                allx = False
            else:
                allz = False
    V[r, width, 0] = V[r, 0, 0]
    V[r, width, 1] = V[r, 0, 1]
    ok = ne >= 3 and area2 > 2.0 * AREA_TOL * scale * scale
    nonempty = ok
    if not ok:
        for i in range(m):
            if hi[r, i] - lo[r, i] >= -TOL * scale:
                nonempty = True
                break
    flags[r, 0] = ok
    flags[r, 1] = nonempty
    flags[r, 2] = allx
    flags[r, 3] = allz


@njit(cache=True)
def _outputs(n, m):  # pragma: no cover
    """Output arrays of :func:`_polygon_of_rows` for n systems of at most m rows."""
    return (np.empty((n, m + 1, 2)), np.empty((n, m, 2)), np.empty((n, m)),
            np.empty((n, m), np.intp), np.empty((n, m)), np.empty((n, m)),
            np.empty(n, np.intp), np.empty((n, 4), np.bool_))


@njit(cache=True)
def polygons_from_rows(N, h):  # pragma: no cover
    """Polygons of a batch of half-plane systems N (n, m, 2), h (n, m) (unit rows, bounded).

    Returns (V (n, m + 1, 2), Ns (n, m, 2), hs (n, m), src (n, m), lo (n, m), hi (n, m),
    cnt (n,), flags (n, 4)) as written by :func:`_polygon_of_rows` (kx = m: "every edge from x"
    is meaningless here).
    """
    n, m = h.shape
    V, Ns, hs, src, lo, hi, cnt, flags = _outputs(n, m)
    for r in range(n):
        _polygon_of_rows(N[r], h[r], m, m, r, V, Ns, hs, src, lo, hi, cnt, flags)
    return V, Ns, hs, src, lo, hi, cnt, flags


@njit(cache=True)
def polygons_of_pairs(sN, sh, nrow, PN, Ph, nq, xa, za):  # pragma: no cover
    """x ∩ Pre(z) for token pairs of the store (x = −1: Pre(z) alone).

    The rows of piece x (``sN[x, :nrow[x]]``) come first, then the Pre rows of z
    (``PN[z, :nq + nrow[z]]``); the outputs are those of :func:`polygons_from_rows` with
    kx = the number of x rows of each pair (flags[:, 2]: x ⊆ Pre(z); flags[:, 3]: Pre(z) ⊆ x).
    """
    n = xa.shape[0]
    m = 0
    for r in range(n):
        k = nq + nrow[za[r]] + (nrow[xa[r]] if xa[r] >= 0 else 0)
        if k > m:
            m = k
    V, Ns, hs, src, lo, hi, cnt, flags = _outputs(n, m)
    Nr = np.empty((m, 2))
    hr = np.empty(m)
    for r in range(n):
        x, z = xa[r], za[r]
        kx = nrow[x] if x >= 0 else 0
        for i in range(kx):
            Nr[i, 0] = sN[x, i, 0]
            Nr[i, 1] = sN[x, i, 1]
            hr[i] = sh[x, i]
        kz = nq + nrow[z]
        for i in range(kz):
            Nr[kx + i, 0] = PN[z, i, 0]
            Nr[kx + i, 1] = PN[z, i, 1]
            hr[kx + i] = Ph[z, i]
        k = kx + kz
        _polygon_of_rows(Nr, hr, k, kx, r, V, Ns, hs, src, lo, hi, cnt, flags)
    return V, Ns, hs, src, lo, hi, cnt, flags


@njit(cache=True)
def _inside(V, cnt, N, ht, nrow, a, b):  # pragma: no cover
    """Piece a ⊆ piece b: every vertex of a satisfies the tolerant rows ``ht`` of b."""
    for v in range(cnt[a]):
        vx, vy = V[a, v, 0], V[a, v, 1]
        for k in range(nrow[b]):
            if vx * N[b, k, 0] + vy * N[b, k, 1] > ht[b, k]:
                return False
    return True


@njit(cache=True)
def contains_tokens(V, cnt, N, ht, nrow, ia, ib):  # pragma: no cover
    """[i, j] = piece ia[i] ⊆ piece ib[j] (store layout)."""
    out = np.zeros((ia.shape[0], ib.shape[0]), np.bool_)
    for i in range(ia.shape[0]):
        for j in range(ib.shape[0]):
            out[i, j] = _inside(V, cnt, N, ht, nrow, ia[i], ib[j])
    return out


@njit(cache=True)
def covered_piecewise(V, cnt, N, ht, nrow, ia, ib):  # pragma: no cover
    """Every piece of ia lies inside some piece of ib (the sufficient covering test)."""
    for i in range(ia.shape[0]):
        found = False
        for j in range(ib.shape[0]):
            if _inside(V, cnt, N, ht, nrow, ia[i], ib[j]):
                found = True
                break
        if not found:
            return False
    return True


@njit(cache=True)
def prune_tokens(V, cnt, N, ht, nrow, toks):  # pragma: no cover
    """Tokens kept by containment pruning: a piece inside a later one, or inside an earlier kept
    one, is dropped (equal pieces: the last stays)."""
    k = toks.shape[0]
    inside = contains_tokens(V, cnt, N, ht, nrow, toks, toks)
    dropped = np.zeros(k, np.bool_)
    for i in range(k):
        for j in range(k):
            if j != i and inside[i, j] and (j > i or not dropped[j]):
                dropped[i] = True
                break
    n_keep = k - int(dropped.sum())
    out = np.empty(n_keep, toks.dtype)
    c = 0
    for i in range(k):
        if not dropped[i]:
            out[c] = toks[i]
            c += 1
    return out


@njit(cache=True)
def pre_rows(toks, V, cnt, N, nrow, QV, qdirs, qsupp, qpre_N, qpre_c, qpre_nrm, box_off, A, c,
             PN, Ph, Plo, Phi):  # pragma: no cover
    """Rows and bounding box of Pre(z) = A⁻¹(z ⊕ Q − c) for the pieces ``toks`` (Q = −B U).

    The normals of z ⊕ Q are those of Q (constant, preimage rows ``qpre_N``) and of z; the
    support of z ⊕ Q in a direction is h_z + h_Q (maxima over vertices); the preimage of
    {y : n·y ≤ s} under x ↦ A x + c is {(Aᵀn)·x ≤ s − n·c}, normalized. The bounding box
    comes from the support in the directions ``qdirs[nq:]`` = A⁻ᵀ(±e_i). Only the first
    ``nq + nrow[z]`` rows of ``PN[z]``/``Ph[z]`` are written (those :func:`polygons_of_pairs`
    reads).
    """
    nq = qpre_N.shape[0]
    nd = qdirs.shape[0]
    nQ = QV.shape[0]
    for t in range(toks.shape[0]):
        p = toks[t]
        nv = max(cnt[p], 1)
        # constant Q directions and the four box directions: support of z plus that of Q
        for d in range(nd):
            dx, dy = qdirs[d, 0], qdirs[d, 1]
            s = -math.inf
            for v in range(nv):
                w = V[p, v, 0] * dx + V[p, v, 1] * dy
                if w > s:
                    s = w
            s += qsupp[d]
            if d < nq:
                PN[p, d, 0] = qpre_N[d, 0]
                PN[p, d, 1] = qpre_N[d, 1]
                Ph[p, d] = (s - qpre_c[d]) / qpre_nrm[d]
            else:
                e = d - nq  # max x, max y, max −x, max −y of Pre(z)
                val = s - box_off[e]
                if e < 2:
                    Phi[p, e] = val
                else:
                    Plo[p, e - 2] = -val
        for k in range(nrow[p]):
            nx, ny = N[p, k, 0], N[p, k, 1]
            sz = -math.inf
            for v in range(nv):
                w = V[p, v, 0] * nx + V[p, v, 1] * ny
                if w > sz:
                    sz = w
            sq = -math.inf
            for v in range(nQ):
                w = QV[v, 0] * nx + QV[v, 1] * ny
                if w > sq:
                    sq = w
            px = nx * A[0, 0] + ny * A[1, 0]
            py = nx * A[0, 1] + ny * A[1, 1]
            nrm = math.sqrt(px * px + py * py)
            PN[p, nq + k, 0] = px / nrm
            PN[p, nq + k, 1] = py / nrm
            Ph[p, nq + k] = (sz + sq - (nx * c[0] + ny * c[1])) / nrm


@njit(cache=True)
def store_put(SV, SN, Sh, Sht, Scnt, Snrow, Slo, Shi, a, V, N, h, cnt, nrow, rows):
    # pragma: no cover
    """Copy pieces ``rows`` of (V, N, h, cnt, nrow) into store slots a, a + 1, … in the store
    layout: vertex columns after the closing one and row columns after ``nrow`` repeat the
    first; tolerant offsets ``Sht = h + TOL (1 + |h|)``; bounding boxes of the vertices."""
    K = SN.shape[1]
    for i in range(rows.shape[0]):
        r = rows[i]
        s = a + i
        c = cnt[r]
        for v in range(K + 1):
            w = v if v <= c else 0
            SV[s, v, 0] = V[r, w, 0]
            SV[s, v, 1] = V[r, w, 1]
        nr = nrow[r]
        for k in range(K):
            w = k if k < nr else 0
            SN[s, k, 0] = N[r, w, 0]
            SN[s, k, 1] = N[r, w, 1]
            Sh[s, k] = h[r, w]
            Sht[s, k] = h[r, w] + TOL * (1.0 + abs(h[r, w]))
        Scnt[s] = c
        Snrow[s] = nr
        x0, y0 = V[r, 0, 0], V[r, 0, 1]
        lx, ly, hx, hy = x0, y0, x0, y0
        for v in range(1, max(c, 1)):
            x, y = V[r, v, 0], V[r, v, 1]
            lx, ly, hx, hy = min(lx, x), min(ly, y), max(hx, x), max(hy, y)
        Slo[s, 0], Slo[s, 1], Shi[s, 0], Shi[s, 1] = lx, ly, hx, hy
