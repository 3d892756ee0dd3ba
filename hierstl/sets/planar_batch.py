"""Batched 2-D kernels over a padded piece store (Numba), for the planar engine of the tTLT.

Public kernels of the set layer for array-level callers; the user is
:mod:`hierstl.ttlt._planar_engine`, whose Section V
construction performs a few hundred operations on unions of a handful of small polygons (at most
a few dozen half-planes each): NumPy would spend its time dispatching calls on tiny arrays, not
computing. These kernels do each batched operation in one compiled call, with plain loops and
early exits, on top of the one polygon primitive of the library,
:func:`hierstl.sets._planar.clip_rows`. They are pure functions of arrays (results are written
to arrays the caller passes or returned); the engine keeps the bookkeeping (tokens, memos,
store growth).

Store layout (see the engine): ``V`` (p, K + 1, 2) closed CCW vertices, ``cnt`` their number,
``N``/``h`` (p, K, …) the rows, ``ht = h + slack(h)`` the tolerant offsets, ``nrow`` the number
of rows. Tolerances: :mod:`hierstl.sets.tolerance`. Soundness: containment, covering and pruning
use the tolerant offsets (generous by the slack, see the policy); :func:`polygons_of_pairs` and
:func:`pre_rows` are EXACT up to the tolerances of :func:`~hierstl.sets._planar.clip_rows`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._planar import clip_outputs, clip_rows, polygons_from_rows
from .tolerance import slack_scalar

__all__ = [
    "contains_tokens",
    "covered_piecewise",
    "piece_inside",
    "polygons_from_rows",
    "polygons_of_pairs",
    "pre_rows",
    "prune_tokens",
    "store_put",
]


@njit(cache=True)
def polygons_of_pairs(sN, sh, nrow, PN, Ph, nq, xa, za):  # pragma: no cover
    """x ∩ Pre(z) for token pairs of the store (x = −1: Pre(z) alone).

    The rows of piece x (``sN[x, :nrow[x]]``) come first, then the Pre rows of z
    (``PN[z, :nq + nrow[z]]``); the outputs are those of
    :func:`polygons_from_rows` with kx = the number of x rows of each
    pair (flags[:, 2]: x ⊆ Pre(z); flags[:, 3]: Pre(z) ⊆ x).
    """
    n = xa.shape[0]
    m = 0
    for r in range(n):
        k = nq + nrow[za[r]] + (nrow[xa[r]] if xa[r] >= 0 else 0)
        if k > m:
            m = k
    V, Ns, hs, src, lo, hi, cnt, flags = clip_outputs(n, m)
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
        clip_rows(Nr, hr, k, kx, r, V, Ns, hs, src, lo, hi, cnt, flags)
    return V, Ns, hs, src, lo, hi, cnt, flags


@njit(cache=True)
def piece_inside(V, cnt, N, ht, nrow, a, b):  # pragma: no cover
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
            out[i, j] = piece_inside(V, cnt, N, ht, nrow, ia[i], ib[j])
    return out


@njit(cache=True)
def covered_piecewise(V, cnt, N, ht, nrow, ia, ib):  # pragma: no cover
    """Every piece of ia lies inside some piece of ib (the sufficient covering test)."""
    for i in range(ia.shape[0]):
        found = False
        for j in range(ib.shape[0]):
            if piece_inside(V, cnt, N, ht, nrow, ia[i], ib[j]):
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
    first; tolerant offsets ``Sht = h + slack(h)``; bounding boxes of the vertices."""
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
            Sht[s, k] = h[r, w] + slack_scalar(h[r, w])
        Scnt[s] = c
        Snrow[s] = nr
        x0, y0 = V[r, 0, 0], V[r, 0, 1]
        lx, ly, hx, hy = x0, y0, x0, y0
        for v in range(1, max(c, 1)):
            x, y = V[r, v, 0], V[r, v, 1]
            lx, ly, hx, hy = min(lx, x), min(ly, y), max(hx, x), max(hy, y)
        Slo[s, 0], Slo[s, 1], Shi[s, 0], Shi[s, 1] = lx, ly, hx, hy
