"""Numeric H- and V-representation kernels of :class:`hierstl.sets.Polytope` (internal).

Pure functions on arrays (unit rows ``A``, offsets ``b``, point arrays ``V``): normalization and
deduplication of rows and points, emptiness, vertex enumeration (closed form in 1-D and 2-D —
the clipping kernel of :mod:`hierstl.sets._planar` —, qhull in n-D, reduction to the affine
hull for flat sets), convex hulls, implicit equalities, LP redundancy removal, Fourier–Motzkin
elimination and the H-representation of affine images. Tolerances:
:mod:`hierstl.sets.tolerance`; all kernels are EXACT up to them. Large intermediate arrays are
formed in chunks below :data:`hierstl.sets.memory.MAX_DENSE_ENTRIES`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from hierstl.errors import SetPrecisionError

from . import _lp, _planar
from .memory import chunk_rows
from .tolerance import (
    ACTIVE_RTOL,
    FLAT_RADIUS,
    LP_TOL,
    MULTIPLIER_TOL,
    RANK_RTOL,
    ROW_DECIMALS,
    SINGULAR_RTOL,
    VERTEX_RANK,
    ZERO_ROW,
    lp_margin,
    slack,
)


def empty_rows(n: int) -> tuple[np.ndarray, np.ndarray]:
    A = np.zeros((2, n))
    A[0, 0], A[1, 0] = 1.0, -1.0
    return A, np.array([-1.0, -1.0])


def normalize(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Unit-normalize rows; drop trivial rows. Returns ``(A, b, known_empty)``."""
    n = A.shape[1]
    norms = np.linalg.norm(A, axis=1)
    zero = norms < ZERO_ROW
    empty = bool(np.any(zero & (b < -slack(b))) or np.any(np.isneginf(b)))
    if empty:
        A0, b0 = empty_rows(n)
        return A0, b0, True
    keep = ~zero & np.isfinite(b)
    A = A[keep] / norms[keep, None]
    b = b[keep] / norms[keep]
    return A, b, False


def unique_rows(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if A.shape[0] <= 1:
        return A, b
    scale = max(1.0, float(np.max(np.abs(b))))
    key = np.round(np.column_stack((A, b / scale)), ROW_DECIMALS)
    _, idx = np.unique(key, axis=0, return_index=True)
    idx = np.sort(idx)
    return A[idx], b[idx]


def dedupe_points(V: np.ndarray) -> np.ndarray:
    if len(V) <= 1:
        return V
    tol = float(slack(float(np.max(np.abs(V)))))
    order = np.lexsort(V.T[::-1])
    V = V[order]
    kept: list[np.ndarray] = []
    for p in V:
        if not any(np.max(np.abs(p - q)) <= tol for q in kept[-64:]):
            kept.append(p)
    out = np.array(kept)
    # second pass against all (lexsort keeps near points close, but not always adjacent);
    # the k × k × n distance array is formed in row chunks below MAX_DENSE_ENTRIES (exact)
    k, n = out.shape
    rows = chunk_rows(k * n, "deduplicating points", (k, k, n), f"{k} points in {n}-D")
    idx = np.arange(k)
    keep = np.ones(k, dtype=bool)
    for s in range(0, k, rows):
        D = np.max(np.abs(out[s : s + rows, None, :] - out[None, :, :]), axis=2)
        for r in range(D.shape[0]):
            i = s + r
            if keep[i]:
                keep[(idx > i) & (D[r] <= tol)] = False
    return out[keep]


def is_empty(A: np.ndarray, b: np.ndarray) -> bool:
    n = A.shape[1]
    if A.shape[0] == 0:
        return False
    if n == 1:
        lo, hi = interval(A, b)
        return lo > hi + slack(max(abs(lo), abs(hi)))
    _, r = _lp.deepest_point(A, b, r_max=1.0)
    return r < -lp_margin(float(np.max(np.abs(b))))


def interval(A: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    a = A[:, 0]
    up = a > 0
    dn = a < 0
    hi = float(np.min(b[up] / a[up])) if up.any() else np.inf
    lo = float(np.max(b[dn] / a[dn])) if dn.any() else -np.inf
    return lo, hi


def recession_trivial(A: np.ndarray) -> bool:
    """``{d : A d ≤ 0} = {0}``: rank ``A = n`` and some ``λ > 0`` has ``Aᵀλ = 0`` (Stiemke)."""
    m, n = A.shape
    if m <= n:
        return False
    if n == 1:
        return bool(np.any(A[:, 0] > 0) and np.any(A[:, 0] < 0))
    if n == 2:
        return _planar.is_bounded(A)
    if np.linalg.matrix_rank(A, tol=SINGULAR_RTOL) < n:
        return False
    status, _, _ = _lp.solve(np.zeros(m), A_eq=A.T, b_eq=np.zeros(n), bounds=[(1.0, None)] * m)
    return status == 0


def implicit_equalities(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Boolean mask of rows that hold with equality on the whole (nonempty) set."""
    m, n = A.shape
    unknown = np.ones(m, dtype=bool)
    tol = 10 * LP_TOL * max(1.0, float(np.max(np.abs(b))))
    while unknown.any():
        iu = np.flatnonzero(unknown)
        k = iu.size
        # variables (x, s_u): maximize sum s_u, 0 <= s <= 1, A_u x + s <= b_u, A_rest x <= b_rest
        Aub = np.zeros((m, n + k))
        Aub[:, :n] = A
        Aub[iu, n + np.arange(k)] = 1.0
        c = np.concatenate((np.zeros(n), -np.ones(k)))
        bounds = [(None, None)] * n + [(0.0, 1.0)] * k
        status, z, _ = _lp.solve(c, Aub, b, bounds=bounds)
        if status != 0:
            raise RuntimeError("affine-hull LP failed on a set reported nonempty")
        strict = z[n:] > tol
        if not strict.any():
            break
        unknown[iu[strict]] = False
    return unknown


def affine_param(AE: np.ndarray, bE: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solutions of ``AE x = bE`` as ``x0 + N t``, and an orthonormal basis ``M`` of the normals."""
    x0 = np.linalg.lstsq(AE, bE, rcond=None)[0]
    _, s, Vt = np.linalg.svd(AE)
    r = int(np.sum(s > SINGULAR_RTOL * max(1.0, s[0] if s.size else 1.0)))
    return x0, Vt[r:].T, Vt[:r]


def vertices(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Vertices of a bounded ``{A x ≤ b}`` (unit rows); ``(0, n)`` when empty."""
    n = A.shape[1]
    if n == 1:
        lo, hi = interval(A, b)
        if lo > hi + slack(max(abs(lo), abs(hi))):
            return np.empty((0, 1))
        if hi - lo <= slack(max(abs(lo), abs(hi))):
            return np.array([[0.5 * (lo + hi)]])
        return np.array([[lo], [hi]])
    if n == 2:
        return _planar.vertices_from_hrep(A, b)
    c, r = _lp.deepest_point(A, b)
    if r < -lp_margin(float(np.max(np.abs(b)))):
        return np.empty((0, n))
    if r > FLAT_RADIUS:
        return qhull_vertices(A, b, c)
    eq = implicit_equalities(A, b)
    if not eq.any():
        return qhull_vertices(A, b, c)
    x0, N, _ = affine_param(A[eq], b[eq])
    if N.shape[1] == 0:
        return x0.reshape(1, n)
    Ar, br, empty = normalize(A[~eq] @ N, b[~eq] - A[~eq] @ x0)
    if empty:
        return x0.reshape(1, n)
    T = vertices(Ar, br) if Ar.shape[0] else np.zeros((1, N.shape[1]))
    return x0 + T @ N.T


def qhull_vertices(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    try:
        hs = HalfspaceIntersection(np.column_stack((A, -b)), c)
    except QhullError as exc:  # no joggling: that would return inexact vertices
        m, n = A.shape
        first = next((ln for ln in str(exc).splitlines() if ln.strip()), "")
        raise SetPrecisionError(
            f"vertex enumeration: qhull failed on a {n}-D polytope with {m} facets "
            f"(numerically degenerate; no inexact vertices are returned): {first}"
        ) from exc
    return dedupe_points(hs.intersections)


def hull_hrep(V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H-representation (unit rows) and hull vertices of the convex hull of points ``V``."""
    p, n = V.shape
    if n == 1:
        lo, hi = float(V.min()), float(V.max())
        Vh = np.array([[lo], [hi]]) if hi - lo > slack(abs(lo)) else np.array([[lo]])
        return np.array([[1.0], [-1.0]]), np.array([hi, -lo]), Vh
    if n == 2:
        Vh = _planar.hull(V)
        A, b = _planar.hrep_from_ccw(Vh)
        return A, b, Vh
    x0 = V.mean(axis=0)
    _, s, Vt = np.linalg.svd(V - x0)
    r = int(np.sum(s > slack(float(np.max(np.abs(V))))))
    if r == n:
        try:  # about the centroid: qhull's precision is relative to the coordinates
            h = ConvexHull(V - x0)
        except QhullError:
            h = ConvexHull(V - x0, qhull_options="QJ")
        A = h.equations[:, :n]
        b = -h.equations[:, n] + A @ x0
        A, b = unique_rows(A, b)
        return A, b, true_vertices(A, b, V[np.unique(h.vertices)])
    N, M = Vt[:r].T, Vt[r:]
    if r == 0:
        At, bt, Th = np.zeros((0, 0)), np.zeros(0), np.zeros((1, 0))
    else:
        At, bt, Th = hull_hrep((V - x0) @ N)
    A = np.vstack((At @ N.T, M, -M))
    b = np.concatenate((bt + At @ N.T @ x0, M @ x0, -(M @ x0)))
    return A, b, x0 + Th @ N.T


def true_vertices(A: np.ndarray, b: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Keep the candidate points at which ``n`` linearly independent rows are active (qhull may
    report input points lying on edges as hull vertices)."""
    m, n = A.shape
    p = V.shape[0]
    tol = float(slack(float(np.max(np.abs(V))))) if p else 0.0
    # the p × m activity array is formed in row chunks below MAX_DENSE_ENTRIES (exact)
    rows = chunk_rows(
        m, "vertex check of a convex hull (true_vertices)", (p, m),
        f"{p} candidate points against the hull's {m} facets in {n}-D",
    )
    keep = np.zeros(p, dtype=bool)
    for s in range(0, p, rows):
        act = np.abs(V[s : s + rows] @ A.T - b) <= tol
        keep[s : s + rows] = [np.linalg.matrix_rank(A[a], tol=VERTEX_RANK) == n for a in act]
    return V[keep]


def irredundant_lp(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mask of rows kept after LP-based redundancy removal (works for unbounded sets)."""
    m = A.shape[0]
    keep = np.ones(m, dtype=bool)
    for i in range(m):
        others = keep.copy()
        others[i] = False
        Aub = np.vstack((A[others], A[i : i + 1]))
        bub = np.concatenate((b[others], [b[i] + 1.0]))
        status, _, fun = _lp.solve(-A[i], Aub, bub)
        if status == 0 and -fun <= b[i] + LP_TOL:
            keep[i] = False
    return keep


def fourier_motzkin(A: np.ndarray, b: np.ndarray, keep: int) -> tuple[np.ndarray, np.ndarray]:
    """Project ``{(y, x) : A (y, x) ≤ b}`` onto the first ``keep`` coordinates (exact)."""
    A, b = A.copy(), b.copy()
    for j in range(A.shape[1] - 1, keep - 1, -1):
        a = A[:, j]
        pos, neg = a > ZERO_ROW, a < -ZERO_ROW
        zer = ~(pos | neg)
        rows = [A[zer]]
        offs = [b[zer]]
        if pos.any() and neg.any():
            P, Q = np.flatnonzero(pos), np.flatnonzero(neg)
            pi, qi = np.repeat(P, Q.size), np.tile(Q, P.size)
            rows.append(A[pi] * (-a[qi])[:, None] + A[qi] * a[pi][:, None])
            offs.append(b[pi] * (-a[qi]) + b[qi] * a[pi])
        A = np.vstack(rows)[:, :j]
        b = np.concatenate(offs)
        A, b, empty = normalize(A, b)
        if empty:
            return empty_rows(keep)
        A, b = unique_rows(A, b)
        if A.shape[0] > 2 * A.shape[1] + 2:
            k = irredundant_lp(A, b)
            A, b = A[k], b[k]
    return A, b


def project_rows(A: np.ndarray, b: np.ndarray, M: np.ndarray, c: np.ndarray):
    """H-representation of the image ``{M x + c : A x ≤ b}`` for a possibly unbounded set."""
    k, n = M.shape
    U, s, Vt = np.linalg.svd(M)
    r = int(np.sum(s > RANK_RTOL * max(1.0, s[0] if s.size else 1.0)))
    # coordinates z = Vt x: the image only depends on z[:r]
    Az = A @ Vt.T
    Ar, br = fourier_motzkin(Az, b, r) if r < n else (Az, b)
    # y = U_r diag(s_r) z_r + c, injective in z_r
    Linv = np.linalg.pinv(U[:, :r] * s[:r])
    rows = [Ar @ Linv]
    offs = [br + Ar @ Linv @ c]
    perp = U[:, r:].T
    if perp.shape[0]:
        rows += [perp, -perp]
        offs += [perp @ c, -(perp @ c)]
    return np.vstack(rows), np.concatenate(offs)


def polish_projection(A: np.ndarray, b: np.ndarray, y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Refine an interior-point projection of ``y``: re-solve on the (near-)active rows exactly
    (``min ‖x − y‖ s.t. A_act x = b_act``) and keep the result if it is feasible."""
    act = b - A @ x <= ACTIVE_RTOL * max(1.0, float(np.max(np.abs(b))))
    if not act.any():
        return x
    Aa, ba = A[act], b[act]
    lam = np.linalg.lstsq(Aa @ Aa.T, Aa @ y - ba, rcond=None)[0]
    z = y - Aa.T @ lam
    if np.all(A @ z <= b + slack(b)) and np.all(lam >= -MULTIPLIER_TOL):
        return z
    return x
