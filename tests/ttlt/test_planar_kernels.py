"""The compiled kernels of the planar engine against independent oracles (scipy's qhull, plain
point-in-polygon tests)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from hierstl.sets._planar import polygons_from_rows
from hierstl.sets.planar_batch import contains_tokens, covered_piecewise, prune_tokens
from hierstl.sets.tolerance import slack

BOX = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])


@st.composite
def systems(draw, max_extra: int = 8):
    """Half-plane systems: a random box plus random unit rows (bounded; possibly empty)."""
    m = draw(st.integers(0, max_extra))
    ang = np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=m, max_size=m)))
    off = np.array(draw(st.lists(st.floats(-1.5, 3.0), min_size=m, max_size=m)))
    half = np.array(draw(st.lists(st.floats(0.5, 4.0), min_size=4, max_size=4)))
    N = np.vstack((BOX, np.column_stack((np.cos(ang), np.sin(ang)))))
    h = np.concatenate((half, off))
    return N, h


def _chebyshev(N, h):
    """Centre and radius of the largest inscribed ball (LP)."""
    res = linprog(np.r_[0.0, 0.0, -1.0], A_ub=np.column_stack((N, np.ones(len(h)))), b_ub=h,
                  bounds=[(None, None), (None, None), (0, None)], method="highs")
    return (res.x[:2], res.x[2]) if res.status == 0 else (None, -1.0)


@given(systems())
def test_polygon_vertices_are_qhulls(sys_):
    """The kernel's CCW vertices and irredundant rows equal qhull's polygon, emptiness included."""
    N, h = sys_
    V, Ns, hs, _src, _lo, _hi, cnt, flags = polygons_from_rows(N[None], h[None])
    c, r = _chebyshev(N, h)
    if r <= 1e-6:  # empty or thin: the kernel must not claim a polygon with real interior
        _assert_no_real_interior(V, cnt, flags)
    else:
        _assert_same_polygon_as_qhull(N, h, c, V, Ns, hs, cnt, flags)


def _assert_no_real_interior(V, cnt, flags):
    if flags[0, 0]:
        P = V[0, :cnt[0]]
        area = 0.5 * abs(np.dot(P[:, 0], np.roll(P[:, 1], -1))
                         - np.dot(P[:, 1], np.roll(P[:, 0], -1)))
        assert area <= 1e-4


def _assert_same_polygon_as_qhull(N, h, c, V, Ns, hs, cnt, flags):
    assert flags[0, 0] and flags[0, 1]
    hs_ref = HalfspaceIntersection(np.column_stack((N, -h)), c)
    ref = ConvexHull(hs_ref.intersections)
    k = int(cnt[0])
    P = V[0, :k]
    # the same polygon up to the kernel's tolerances (near-parallel rows within PARALLEL merge,
    # so vertex counts may differ where two vertices are 1e-12 apart): every vertex of each lies
    # in the other, and the areas agree
    Q = hs_ref.intersections[ref.vertices]
    assert (Q @ Ns[0, :k].T <= hs[0, :k] + 1e-7).all()
    assert (P @ N.T <= h + 1e-9).all()
    area = 0.5 * (np.dot(P[:, 0], np.roll(P[:, 1], -1)) - np.dot(P[:, 1], np.roll(P[:, 0], -1)))
    assert abs(area - ref.volume) <= 1e-7 * max(1.0, ref.volume)
    E1, E2 = np.roll(P, -1, axis=0) - P, np.roll(P, -2, axis=0) - P
    cross = E1[:, 0] * E2[:, 1] - E1[:, 1] * E2[:, 0]
    assert (cross > 0).all()  # strictly convex, counter-clockwise
    # every edge row touches two consecutive vertices; every vertex satisfies every input row
    assert np.allclose(np.einsum("kd,kd->k", Ns[0, :k], P), hs[0, :k], atol=1e-9)
    assert np.allclose(np.einsum("kd,kd->k", Ns[0, :k], np.roll(P, -1, axis=0)), hs[0, :k],
                       atol=1e-9)
    assert np.allclose(V[0, k], V[0, 0])  # closed


def test_segment_is_nonempty_without_interior():
    """A strip of zero width inside a box: a segment, nonempty but not a polygon."""
    N = np.vstack((BOX, [[0.0, 1.0], [0.0, -1.0]]))
    h = np.array([1.0, 1.0, 1.0, 1.0, 0.5, -0.5])
    flags = polygons_from_rows(N[None], h[None])[-1]
    assert not flags[0, 0] and flags[0, 1]
    h_empty = h.copy()
    h_empty[5] = -0.6  # y ≤ 0.5 and y ≥ 0.6
    assert not polygons_from_rows(N[None], h_empty[None])[-1][0, 1]


def _store(polys):
    """A minimal store (layout of the engine) holding the given CCW polygons."""
    K = max(len(P) for P in polys)
    p = len(polys)
    V = np.zeros((p, K + 1, 2))
    N = np.zeros((p, K, 2))
    ht = np.zeros((p, K))
    cnt = np.zeros(p, np.intp)
    for i, P in enumerate(polys):
        k = len(P)
        E = np.roll(P, -1, axis=0) - P
        n = np.column_stack((E[:, 1], -E[:, 0]))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        hh = np.einsum("kd,kd->k", n, P)
        V[i, :k], V[i, k:] = P, P[0]
        N[i, :k], N[i, k:] = n, n[0]
        ht[i, :k] = hh + slack(hh)
        ht[i, k:] = ht[i, 0]
        cnt[i] = k
    return V, cnt, N, ht, cnt.copy()


@st.composite
def polygon_lists(draw):
    n = draw(st.integers(1, 6))
    out = []
    for _ in range(n):
        pts = np.array(draw(st.lists(st.tuples(st.integers(0, 8), st.integers(0, 8)),
                                     min_size=3, max_size=7)), float)
        try:
            hull = ConvexHull(pts)
        except QhullError:  # fewer than three distinct or collinear points: a unit triangle
            pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]) + pts[0]
            hull = ConvexHull(pts)
        out.append(pts[hull.vertices])  # CCW
    return out


def _inside_ref(P, Q):
    """P ⊆ Q for convex polygons: every vertex of P in Q (plain cross products)."""
    E = np.roll(Q, -1, axis=0) - Q
    for v in P:
        cr = E[:, 0] * (v[1] - Q[:, 1]) - E[:, 1] * (v[0] - Q[:, 0])
        if (cr < -1e-7).any():
            return False
    return True


@given(polygon_lists())
def test_containment_pruning_and_covering(polys):
    store = _store(polys)
    ids = np.arange(len(polys))
    M = contains_tokens(*store, ids, ids)
    ref = np.array([[_inside_ref(P, Q) for Q in polys] for P in polys])
    assert (M == ref).all()
    kept = prune_tokens(*store, ids)
    # the kept pieces cover every piece, and none of them lies in another kept one
    assert all(any(ref[i, j] for j in kept) for i in ids)
    assert not any(ref[i, j] for i in kept for j in kept if i != j)
    assert covered_piecewise(*store, ids, kept) and covered_piecewise(*store, kept, ids)
