"""Closed-form kernels for convex polygons (dimension 2); private to :mod:`hierstl.sets`.

Vertex arrays are ``(k, 2)`` float arrays in counter-clockwise (CCW) order without repeated or
collinear points: ``k = 0`` empty, ``1`` a point, ``2`` a segment, ``k ≥ 3`` a polygon with
nonempty interior. Rows ``A`` are unit normals. Nothing here solves an optimization problem.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .tolerance import ATOL, RTOL

_DET_TOL = 1e-12


def _next(V: np.ndarray) -> np.ndarray:
    """``V[k+1]`` (cyclic), cheaper than ``np.roll``."""
    return np.concatenate((V[1:], V[:1]))


def _prev(V: np.ndarray) -> np.ndarray:
    return np.concatenate((V[-1:], V[:-1]))


def _scale(points: np.ndarray) -> float:
    if points.size == 0:
        return 1.0
    return max(1.0, float(np.max(np.abs(points))))


@njit(cache=True)
def _hull_indices(pts, tol):  # pragma: no cover
    """Indices of the hull vertices of ``pts`` (p ≥ 3 rows), CCW, in the order of :func:`hull`
    before :func:`start_lowest` (compiled with Numba)."""
    p = pts.shape[0]
    cx, cy = 0.0, 0.0
    for k in range(p):
        cx += pts[k, 0]
        cy += pts[k, 1]
    cx /= p
    cy /= p
    sxx, syy, sxy = 0.0, 0.0, 0.0
    for k in range(p):
        dx, dy = pts[k, 0] - cx, pts[k, 1] - cy
        sxx += dx * dx
        syy += dy * dy
        sxy += dx * dy
    ang = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    ca, sa = math.cos(ang), math.sin(ang)
    Q = np.empty((p, 2))
    flat = True
    for k in range(p):
        dx, dy = pts[k, 0] - cx, pts[k, 1] - cy
        Q[k, 0] = dx * ca + dy * sa
        Q[k, 1] = dy * ca - dx * sa
        if abs(Q[k, 1]) > tol:
            flat = False
    if flat:
        i = np.argmin(Q[:, 0])
        j = np.argmax(Q[:, 0])
        if Q[j, 0] - Q[i, 0] <= tol:
            return np.array([i])
        return np.array([i, j])
    o1 = np.argsort(Q[:, 1], kind="mergesort")
    order = o1[np.argsort(Q[o1, 0], kind="mergesort")]  # by Q0, ties by Q1 (lexsort)
    q = Q[order]
    out = np.empty(2 * p, np.int64)
    n_out = 0
    for sweep in range(2):
        start = n_out
        for kk in range(p):
            k = kk if sweep == 0 else p - 1 - kk
            px, py = q[k, 0], q[k, 1]
            while n_out - start >= 2:
                ox, oy = q[out[n_out - 2], 0], q[out[n_out - 2], 1]
                ax, ay = q[out[n_out - 1], 0], q[out[n_out - 1], 1]
                cr = (ax - ox) * (py - oy) - (ay - oy) * (px - ox)
                if cr <= tol * math.sqrt((px - ox) ** 2 + (py - oy) ** 2):
                    n_out -= 1
                else:
                    break
            out[n_out] = k
            n_out += 1
        n_out -= 1  # each chain's last point starts the other chain
    return order[out[:n_out]]


def hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (CCW, lowest-then-leftmost vertex first) of a ``(p, 2)`` point array.

    Points closer than ``ATOL·scale`` are merged; if all points lie within that distance of a
    line the hull is a segment (2 rows) or a point (1 row). Otherwise Andrew's monotone chain runs
    in principal-axis coordinates (so near-vertical point sets sort robustly), dropping a point
    only when it lies within the tolerance of the segment joining its neighbours (compiled,
    :func:`_hull_indices`).
    """
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        return np.empty((0, 2))
    tol = ATOL * _scale(pts)
    if len(pts) == 2:
        if np.max(np.abs(pts[0] - pts[1])) <= tol:
            return pts[:1].copy()
        return start_lowest(pts.copy())
    return start_lowest(pts[_hull_indices(pts, tol)])


def start_lowest(V: np.ndarray) -> np.ndarray:
    """Roll a CCW vertex array so that the lowest (then leftmost) vertex comes first."""
    if len(V) <= 1:
        return V
    i = int(np.lexsort((V[:, 0], V[:, 1]))[0])
    return np.concatenate((V[i:], V[:i])) if i else V


def cleanup(V: np.ndarray) -> np.ndarray:
    """Drop repeated, collinear and (numerically) reflex vertices of a CCW cycle.

    A vertex is dropped when it is reflex or lies within the containment slack of the chord
    joining its neighbours: distance ≤ ``ATOL + RTOL·max(1, |b|)``, b the offset of the chord's
    (unit) row — the tolerance :mod:`hierstl.sets.tolerance` allows that row everywhere else,
    so the cleaned polygon contains every dropped vertex to within the slack ``contains`` and
    ``equals`` use.
    """
    if len(V) <= 2:
        return hull(V)
    while len(V) >= 3:
        prev = _prev(V)
        nxt = _next(V)
        cr = (V[:, 0] - prev[:, 0]) * (nxt[:, 1] - V[:, 1]) - (V[:, 1] - prev[:, 1]) * (
            nxt[:, 0] - V[:, 0]
        )
        dx, dy = nxt[:, 0] - prev[:, 0], nxt[:, 1] - prev[:, 1]
        length = np.hypot(dx, dy)
        offset = np.abs(dx * prev[:, 1] - dy * prev[:, 0])  # |b|·‖next − prev‖ of the chord
        bad = cr <= ATOL * length + RTOL * np.maximum(length, offset)
        if not bad.any():
            return start_lowest(V)
        # drop one bad vertex per sweep among non-adjacent ones: safe and usually one pass
        drop = bad.copy()
        drop[1:] &= ~bad[:-1]
        if drop[0] and bad[-1]:
            drop[0] = False
        if not drop.any():
            drop[np.argmax(bad)] = True
        V = V[~drop]
    return hull(V)


def hrep_from_ccw(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimal H-representation (unit rows) of the hull of a clean CCW vertex array."""
    k = len(V)
    if k >= 3:
        E = _next(V) - V
        N = np.column_stack((E[:, 1], -E[:, 0]))
        N /= np.linalg.norm(N, axis=1, keepdims=True)
        return N, np.einsum("ij,ij->i", N, V)
    if k == 2:
        d = V[1] - V[0]
        d = d / np.linalg.norm(d)
        n = np.array([d[1], -d[0]])
        A = np.array([n, -n, d, -d])
        b = np.array([n @ V[0], -(n @ V[0]), d @ V[1], -(d @ V[0])])
        return A, b
    if k == 1:
        A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        p = V[0]
        return A, np.array([p[0], -p[0], p[1], -p[1]])
    return np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([-1.0, -1.0])


def is_bounded(A: np.ndarray) -> bool:
    """Nonempty ``{x : A x ≤ b}`` in 2-D is bounded iff consecutive normal angles differ by < π."""
    if A.shape[0] < 3:
        return False
    ang = np.sort(np.arctan2(A[:, 1], A[:, 0]))
    gaps = np.diff(np.concatenate((ang, [ang[0] + 2 * np.pi])))
    return bool(gaps.max() < np.pi - 1e-12)


@njit(cache=True)
def _feasible_intersections(A, b, det_tol):  # pragma: no cover
    """Intersection points of pairs of constraint lines that satisfy every row within
    ``slack(b)`` (compiled)."""
    m = A.shape[0]
    sl = np.empty(m)
    for i in range(m):
        sl[i] = b[i] + ATOL + RTOL * max(1.0, abs(b[i]))
    P = np.empty((m * (m - 1) // 2, 2))
    n = 0
    for i in range(m):
        for j in range(i + 1, m):
            det = A[i, 0] * A[j, 1] - A[i, 1] * A[j, 0]
            if abs(det) <= det_tol:
                continue
            x = (b[i] * A[j, 1] - b[j] * A[i, 1]) / det
            y = (A[i, 0] * b[j] - A[j, 0] * b[i]) / det
            ok = True
            for k in range(m):
                if A[k, 0] * x + A[k, 1] * y > sl[k]:
                    ok = False
                    break
            if ok:
                P[n, 0] = x
                P[n, 1] = y
                n += 1
    return P[:n]


def vertices_from_hrep(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Vertices (clean CCW) of a *bounded* ``{x : A x ≤ b}``; ``(0, 2)`` if empty.

    Every feasible intersection point of two constraint lines is a vertex (possibly repeated),
    so the vertices are the hull of the feasible pairwise intersections (compiled).
    """
    P = _feasible_intersections(np.ascontiguousarray(A, float), np.ascontiguousarray(b, float),
                                _DET_TOL)
    if P.shape[0] == 0:
        return np.empty((0, 2))
    return hull(P)


def minkowski(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Minkowski sum of two clean CCW vertex arrays by merging edges sorted by angle."""
    if len(P) == 0 or len(Q) == 0:
        return np.empty((0, 2))
    P = start_lowest(P)
    Q = start_lowest(Q)
    edges = []
    for V in (P, Q):
        if len(V) >= 2:
            edges.append(_next(V) - V)
    if not edges:
        return (P[0] + Q[0]).reshape(1, 2)
    E = np.concatenate(edges)
    ang = np.mod(np.arctan2(E[:, 1], E[:, 0]), 2 * np.pi)
    E = E[np.argsort(ang, kind="stable")]
    pts = P[0] + Q[0] + np.concatenate((np.zeros((1, 2)), np.cumsum(E[:-1], axis=0)))
    return cleanup(pts)


def area(V: np.ndarray) -> float:
    """Area of a CCW polygon (shoelace); 0 for points and segments."""
    if len(V) < 3:
        return 0.0
    x, y = V[:, 0], V[:, 1]
    return 0.5 * float(np.dot(x, _next(y)) - np.dot(y, _next(x)))


def perimeter(V: np.ndarray) -> float:
    """Perimeter of the CCW cycle (twice the length for a segment)."""
    if len(V) < 2:
        return 0.0
    return float(np.linalg.norm(_next(V) - V, axis=1).sum())


def edge_data(V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(V, E, 1/|E|²)`` for a clean CCW cycle (zero-length edges get weight 0)."""
    V = np.ascontiguousarray(V, dtype=float)
    E = _next(V) - V
    L2 = (E * E).sum(axis=1)
    inv = np.divide(1.0, L2, out=np.zeros_like(L2), where=L2 > 0)
    return V, E, inv


def closest_point_single(edges, At: np.ndarray, b_tol: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Projection of one point (``edge_data`` precomputed); exact. Inside points are returned."""
    if (p @ At <= b_tol).all():
        return p.copy()
    V, E, inv = edges
    D = p - V
    t = ((D * E).sum(axis=1) * inv).clip(0.0, 1.0)
    R = D - t[:, None] * E  # p − projection on each edge
    j = int((R * R).sum(axis=1).argmin())
    return V[j] + t[j] * E[j]


def closest_point(edges, At: np.ndarray, b_tol: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Euclidean projection of ``(k, 2)`` points onto the polygon (``edge_data`` precomputed).

    Inside points are returned unchanged; outside points are projected on every edge segment
    (vectorized over points × edges) and the nearest projection is taken. Exact.
    """
    V, E, inv = edges
    D = pts[:, None, :] - V[None, :, :]  # (k, e, 2)
    t = np.clip((D * E[None]).sum(axis=2) * inv, 0.0, 1.0)
    R = D - t[..., None] * E[None]
    j = np.argmin((R * R).sum(axis=2), axis=1)
    k = np.arange(len(pts))
    out = V[j] + t[k, j][:, None] * E[j]
    inside = (pts @ At <= b_tol).all(axis=1)
    out[inside] = pts[inside]
    return out
