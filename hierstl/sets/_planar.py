"""The one 2-D geometry implementation of :mod:`hierstl`: closed-form kernels for convex polygons.

Internal to the set layer, and shared with the planar engine of the tTLT construction
(:mod:`hierstl.ttlt._planar_engine`, through :mod:`hierstl.sets.planar_batch`): both build
polygons from half-planes with the same clipping kernel (:func:`clip_rows`) and the same
tolerance policy (:mod:`hierstl.sets.tolerance`, which also says which way each tolerance
pushes).

Vertex arrays are ``(k, 2)`` float arrays in counter-clockwise (CCW) order without repeated or
collinear points: ``k = 0`` empty, ``1`` a point, ``2`` a segment, ``k ≥ 3`` a polygon with
nonempty interior. Rows ``A`` are unit normals. Nothing here solves an optimization problem.
The loops over rows and points are compiled with Numba (``cache=True``: the first process on a
machine compiles, the others load the machine code).

Soundness of each operation (tolerances: :mod:`hierstl.sets.tolerance`):

* :func:`clip_rows`, :func:`polygons_from_rows`, :func:`vertices_from_hrep` — EXACT (line
  intersections), up to dropping edges shorter than ``slack(scale)`` and accepting a
  lower-dimensional set infeasible by at most ``slack(scale)`` (OUTER by that much at most).
* :func:`hull`, :func:`cleanup`, :func:`minkowski` — EXACT up to merging points within the
  slack (a dropped point lies within the slack of the result: INNER by that much at most).
* :func:`hrep_from_ccw`, :func:`area`, :func:`perimeter`, :func:`closest_point` — EXACT.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hierstl.errors import SetPrecisionError, SetTooLargeError

from . import _lp
from .tolerance import (
    ANGLE_TOL,
    ATOL,
    DUPLICATE_RTOL,
    PARALLEL,
    RTOL,
    lp_margin,
    slack,
    slack_scalar,
)

#: Rows up to which :func:`vertices_from_hrep` clips all rows at once (the kernel compares every
#: pair of rows: O(m²)); above it the rows that can be edges are found first in O(m log m).
DIRECT_ROWS = 64
#: Candidate edges up to which the O(k²) kernel runs on them (a few tens of milliseconds); more
#: candidates are all edges (vertices of the dual hull), their vertices consecutive line
#: intersections in O(k log k).
KERNEL_ROWS = 2048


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

    Points closer than ``slack(scale)`` are merged; if all points lie within that distance of a
    line the hull is a segment (2 rows) or a point (1 row). Otherwise Andrew's monotone chain runs
    in principal-axis coordinates (so near-vertical point sets sort robustly), dropping a point
    only when it lies within the tolerance of the segment joining its neighbours (compiled,
    :func:`_hull_indices`).
    """
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        return np.empty((0, 2))
    tol = float(slack(_scale(pts)))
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
    joining its neighbours: distance ≤ ``slack(b) = ATOL + RTOL·|b|``, b the offset of the chord's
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
        bad = cr <= ATOL * length + RTOL * offset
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
    """Nonempty ``{x : A x ≤ b}`` in 2-D is bounded iff consecutive normal angles differ by < π.

    A largest gap within ``ANGLE_TOL`` of π is decided by the cross product of the two normals
    that bound it, the quantity the clipping kernel compares with ``ANGLE_TOL`` too: bounded
    when it exceeds ``ANGLE_TOL`` (a wedge of angle 1e-13: the kernel finds its apex),
    unbounded when it is zero (exactly opposite rows: a strip) or below ``−ANGLE_TOL``; in
    between the kernel cannot place the apex where the two rows meet, and the set is refused
    (before, a wedge of angle 1e-14 read as unbounded).

    Raises
    ------
    SetPrecisionError
        Two rows bounding the largest gap are opposite to within rounding but not exactly.
    """
    if A.shape[0] < 3:
        return False
    ang = np.arctan2(A[:, 1], A[:, 0])
    order = np.argsort(ang)
    ang = ang[order]
    gaps = np.diff(np.concatenate((ang, [ang[0] + 2 * np.pi])))
    k = int(np.argmax(gaps))
    if gaps[k] < np.pi - ANGLE_TOL:
        return True
    if gaps[k] > np.pi + ANGLE_TOL:
        return False
    ni, nj = A[order[k]], A[order[(k + 1) % len(order)]]
    cross = float(ni[0] * nj[1] - ni[1] * nj[0])
    if cross > ANGLE_TOL:
        return True
    if cross == 0.0 or cross < -ANGLE_TOL:
        return False
    raise SetPrecisionError(
        f"boundedness of a 2-D set: rows {int(order[k])} and {int(order[(k + 1) % len(order)])} "
        f"are opposite to within ANGLE_TOL = {ANGLE_TOL:g} (hierstl.sets.tolerance) but not "
        f"exactly (cross product {cross:.2g}): where they meet is not determined; make them "
        "exactly opposite or turn one by more than ANGLE_TOL")


# ---------------------------------------------------------------------------------------------
# polygons from half-planes: the clipping kernel
# ---------------------------------------------------------------------------------------------


@njit(cache=True)
def _line_interval(Nr, hr, m, i, scale):  # pragma: no cover
    """``(lo, hi)``: the interval of line i (``n_i·x = h_i``, parameter along t_i = (−n_iy,
    n_ix) from the foot point ``h_i n_i``) allowed by the other rows (compiled).

    Same-direction parallel rows (``|n_i × n_j| ≤ PARALLEL``): the smaller offset wins, the
    earlier row within ``DUPLICATE_RTOL·scale``; an opposite-direction row
    (``|n_i × n_j| ≤ ANGLE_TOL``) that excludes the line beyond its slack empties it.
    """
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
        if abs(ta) <= (PARALLEL if g > 0.0 else ANGLE_TOL):
            if g > 0.0:
                thr = (DUPLICATE_RTOL if j < i else -DUPLICATE_RTOL) * scale
            else:
                thr = -slack_scalar(hr[j])
            if b < thr:
                hi_i = -math.inf
        elif ta > 0.0:
            q = b / ta
            if q < hi_i:
                hi_i = q
        else:
            q = b / ta
            if q > lo_i:
                lo_i = q
    return lo_i, hi_i


@njit(cache=True)
def _sort_by_angle(ang, src, r, ne):  # pragma: no cover
    """Insertion sort of ``src[r, :ne]`` by ``ang[:ne]`` (a few dozen edges at most)."""
    for a in range(1, ne):
        key, s = ang[a], src[r, a]
        b = a - 1
        while b >= 0 and ang[b] > key:
            ang[b + 1] = ang[b]
            src[r, b + 1] = src[r, b]
            b -= 1
        ang[b + 1] = key
        src[r, b + 1] = s


@njit(cache=True)
def _write_edges(Nr, hr, kx, r, ne, V, Ns, hs, src, lo):  # pragma: no cover
    """Vertices, rows and offsets of the ``ne`` sorted edges of row r (padding columns repeat
    the first edge; the cycle is closed); returns (every edge from rows < kx, every edge from
    rows ≥ kx)."""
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
    return allx, allz


@njit(cache=True)
def clip_rows(Nr, hr, m, kx, r, V, Ns, hs, src, lo, hi, cnt, flags):  # pragma: no cover
    """The convex polygon {x : Nr[i] x ≤ hr[i], i < m} (unit rows, bounded) into row r.

    Row i is an edge iff its line meets every other half-plane in a segment longer than
    ``slack(scale)`` (:func:`_line_interval`); its vertex is the segment's start (CCW). Writes
    the edges sorted by the angle of their normal: vertices V[r, :c + 1] (closed), rows
    Ns[r, :c], hs[r, :c] and their input rows src[r, :c], padding columns repeating the first
    edge; lo/hi[r, :m] the interval of each input row's line; cnt[r] = c; flags[r] = (ok:
    interior — width 2·area/perimeter above the slack —, nonempty, every edge from rows < kx,
    every edge from rows ≥ kx). Compiled; EXACT up to the tolerances.

    Parameters
    ----------
    Nr, hr : numpy.ndarray
        Unit rows ``(≥ m, 2)`` and offsets ``(≥ m,)``; the first ``m`` are read.
    m : int
        Number of rows.
    kx : int
        Rows ``< kx`` form the first block (for the flags).
    r : int
        Row of the output arrays to write.
    V, Ns, hs, src, lo, hi, cnt, flags : numpy.ndarray
        Output arrays, as allocated by :func:`clip_outputs`.
    """
    scale = 1.0
    for i in range(m):
        scale = max(scale, abs(hr[i]))
    tol = slack_scalar(scale)
    ne = 0
    area2 = 0.0
    perimeter = 0.0
    ang = np.empty(m)
    for i in range(m):
        lo_i, hi_i = _line_interval(Nr, hr, m, i, scale)
        lo[r, i] = lo_i
        hi[r, i] = hi_i
        length = hi_i - lo_i
        if length > tol:
            src[r, ne] = i
            ang[ne] = math.atan2(Nr[i, 1], Nr[i, 0])
            ne += 1
            area2 += hr[i] * length
            perimeter += length
    _sort_by_angle(ang, src, r, ne)
    cnt[r] = ne
    allx, allz = _write_edges(Nr, hr, kx, r, ne, V, Ns, hs, src, lo)
    ok = ne >= 3 and area2 > tol * perimeter
    nonempty = ok
    if not ok:
        for i in range(m):
            if hi[r, i] - lo[r, i] >= -tol:
                nonempty = True
                break
    flags[r, 0] = ok
    flags[r, 1] = nonempty
    flags[r, 2] = allx
    flags[r, 3] = allz


@njit(cache=True)
def clip_outputs(n, m):  # pragma: no cover
    """Output arrays of :func:`clip_rows` for n systems of at most m rows.

    Parameters
    ----------
    n, m : int
        Number of systems and maximal number of rows.

    Returns
    -------
    tuple of numpy.ndarray
        ``(V (n, m + 1, 2), Ns (n, m, 2), hs (n, m), src (n, m), lo (n, m), hi (n, m),
        cnt (n,), flags (n, 4))``, uninitialized.
    """
    return (np.empty((n, m + 1, 2)), np.empty((n, m, 2)), np.empty((n, m)),
            np.empty((n, m), np.intp), np.empty((n, m)), np.empty((n, m)),
            np.empty(n, np.intp), np.empty((n, 4), np.bool_))


@njit(cache=True)
def polygons_from_rows(N, h):  # pragma: no cover
    """Polygons of a batch of half-plane systems (unit rows, bounded), one compiled call.

    Parameters
    ----------
    N : numpy.ndarray
        Unit rows, shape ``(n, m, 2)``.
    h : numpy.ndarray
        Offsets, shape ``(n, m)``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(V, Ns, hs, src, lo, hi, cnt, flags)`` as written by :func:`clip_rows` (kx = m:
        "every edge from the first block" is meaningless here).
    """
    n, m = h.shape
    V, Ns, hs, src, lo, hi, cnt, flags = clip_outputs(n, m)
    for r in range(n):
        clip_rows(N[r], h[r], m, m, r, V, Ns, hs, src, lo, hi, cnt, flags)
    return V, Ns, hs, src, lo, hi, cnt, flags


def interval_points(N: np.ndarray, h: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Endpoints of the nonempty line intervals of one clipped system (``lo``/``hi`` of
    :func:`clip_rows`): points spanning a set without interior (a segment or a point).

    Parameters
    ----------
    N, h : numpy.ndarray
        The ``m`` unit rows ``(m, 2)`` and offsets ``(m,)`` that were clipped.
    lo, hi : numpy.ndarray
        The interval of each row's line, ``(m,)`` each.

    Returns
    -------
    numpy.ndarray
        ``(2 k, 2)`` points, k the number of rows whose interval is nonempty to ``slack(scale)``.
    """
    m = h.shape[0]
    scale = max(float(np.abs(h).max(initial=0.0)), 1.0)
    f = hi[:m] - lo[:m] >= -slack(scale)
    x0 = N[f] * h[f][:, None]
    T = np.stack((-N[f, 1], N[f, 0]), axis=1)
    return np.concatenate((x0 + lo[:m][f][:, None] * T, x0 + hi[:m][f][:, None] * T))


def vertices_from_hrep(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Vertices (clean CCW) of a *bounded* ``{x : A x ≤ b}`` (unit rows); ``(0, 2)`` if empty.

    Up to :data:`DIRECT_ROWS` rows, one call of the clipping kernel (:func:`clip_rows`, the
    primitive the planar engine uses too): a polygon with interior has the interval starts of
    its edges as vertices; a set without interior (a segment or a point) is spanned by the
    endpoints of the nonempty line intervals. Either way the result goes through :func:`hull`
    (lowest vertex first, points within ``slack(scale)`` merged). EXACT up to the tolerances
    (module docstring). More rows: :func:`_edge_candidates` keeps the rows that can be edges in
    O(m log m) (a Chebyshev LP and a 2-D hull), so the work stays O(m log m) and no compiled
    loop runs long (a 100,000-row polygon takes a fraction of a second, and an interrupt is
    delivered between its steps).

    Parameters
    ----------
    A : numpy.ndarray
        Unit rows, ``(m, 2)``.
    b : numpy.ndarray
        Offsets, ``(m,)``.

    Returns
    -------
    numpy.ndarray
        ``(k, 2)`` vertices: ``k = 0`` empty, ``1`` a point, ``2`` a segment, else a polygon.

    Raises
    ------
    SetTooLargeError
        More than ``KERNEL_ROWS`` rows that describe a set without interior (a segment or a
        point cut out by many rows: the O(m²) kernel is the only exact method for it here).
    """
    A = np.ascontiguousarray(A, float)
    b = np.ascontiguousarray(b, float)
    if b.shape[0] == 0:
        return np.empty((0, 2))
    if b.shape[0] > DIRECT_ROWS:
        keep = _edge_candidates(A, b)
        if keep is None:
            return np.empty((0, 2))
        if keep.shape[0] > KERNEL_ROWS:
            return _consecutive_vertices(A[keep], b[keep])
        A, b = A[keep], b[keep]
    V, _N, _h, _src, lo, hi, cnt, flags = polygons_from_rows(A[None], b[None])
    if flags[0, 0]:
        return hull(V[0, :cnt[0]])
    if not flags[0, 1]:
        return np.empty((0, 2))
    if not np.isfinite(lo[0][hi[0] - lo[0] >= 0]).all():  # a line unbounded on one side
        raise SetPrecisionError(
            "vertices: two rows are opposite to within ANGLE_TOL (hierstl.sets.tolerance) and "
            "meet at a point the clipping cannot place; make them exactly opposite or turn one "
            "by more than ANGLE_TOL")
    return hull(interval_points(A, b, lo[0], hi[0]))


def _edge_candidates(A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Indices of the rows of a bounded ``{A x ≤ b}`` that can be edges, in O(m log m);
    ``None`` when the set is empty.

    With ``c`` the Chebyshev center (radius ``r``), row i is an edge iff its dual point
    ``a_i / (b_i − a_i·c)`` is on the boundary of the dual points' hull (qhull, keeping the
    points within its precision of a facet: ``Qc``), so every row the kernel could keep is kept.
    A set without interior (``r`` within the LP's margin) keeps every row: up to
    :data:`KERNEL_ROWS` of them, beyond that it is refused (``SetTooLargeError``).
    """
    from scipy.spatial import ConvexHull, QhullError

    c, r = _lp.deepest_point(A, b)
    margin = lp_margin(float(np.max(np.abs(b))))
    if r < -margin:
        return None
    m = b.shape[0]
    if r > margin:
        D = A / (b - A @ c)[:, None]
        try:
            hull_ = ConvexHull(D, qhull_options="Qc")
        except QhullError:  # degenerate dual: let the kernel decide
            hull_ = None
        if hull_ is not None:
            return np.unique(np.concatenate((hull_.vertices, hull_.coplanar[:, 0])))
    if m > KERNEL_ROWS:
        raise SetTooLargeError(
            f"vertices: a 2-D set without interior (Chebyshev radius {r:.3g}) cut out by {m} "
            f"rows, more than KERNEL_ROWS = {KERNEL_ROWS} (hierstl.sets._planar): its exact "
            "vertex enumeration compares every pair of rows; remove redundant rows first")
    return np.arange(m)


def _consecutive_vertices(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Vertices of a polygon each of whose rows is an edge: the intersections of consecutive
    lines in the order of their normals' angles, through :func:`hull` (O(k log k))."""
    order = np.argsort(np.arctan2(A[:, 1], A[:, 0]), kind="stable")
    A1, b1 = A[order], b[order]
    A2, b2 = np.roll(A1, -1, axis=0), np.roll(b1, -1)
    det = A1[:, 0] * A2[:, 1] - A1[:, 1] * A2[:, 0]
    ok = np.abs(det) > PARALLEL
    x = (b1[ok] * A2[ok, 1] - b2[ok] * A1[ok, 1]) / det[ok]
    y = (A1[ok, 0] * b2[ok] - A2[ok, 0] * b1[ok]) / det[ok]
    return hull(np.column_stack((x, y)))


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
    """Area of a CCW polygon (shoelace about the first vertex, free of the cancellation of
    large coordinates); 0 for points and segments."""
    if len(V) < 3:
        return 0.0
    x, y = V[:, 0] - V[0, 0], V[:, 1] - V[0, 1]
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


def distance(edges, pts: np.ndarray) -> np.ndarray:
    """Euclidean distance of points *outside* a polygon (or on a segment or point) to it: the
    nearest of the edge segments (``edge_data`` precomputed; ``(k, 2)`` → ``(k,)``). Exact."""
    V, E, inv = edges
    D = pts[:, None, :] - V[None, :, :]  # (k, e, 2)
    t = np.clip((D * E[None]).sum(axis=2) * inv, 0.0, 1.0)
    R = D - t[..., None] * E[None]
    return np.sqrt((R * R).sum(axis=2).min(axis=1))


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
