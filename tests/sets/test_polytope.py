"""Polytope: construction, 2-D closed forms against scipy/cvxpy oracles, n-D algorithms."""

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, HalfspaceIntersection

from hierstl.sets import Approximation, Ball, Polytope, PolytopeUnion

from .strategies import polygons, polytopes, rng_of, seeds


def same_points(P: np.ndarray, Q: np.ndarray, tol: float = 1e-6) -> bool:
    if P.shape != Q.shape:
        return False
    D = np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2)
    return bool(np.all(D.min(axis=1) < tol) and np.all(D.min(axis=0) < tol))


def same_hull(P: Polytope, points: np.ndarray, tol: float = 1e-6) -> bool:
    """``P`` is the convex hull of ``points``: its vertices are among the points (up to ``tol``)
    and every point satisfies its rows (up to ``tol``). Robust to collinear oracle output."""
    V = np.asarray(P.vertices())
    near = np.linalg.norm(V[:, None, :] - points[None, :, :], axis=2).min(axis=1) < tol
    inside = np.all(points @ P.A.T <= P.b + tol)
    return bool(np.all(near) and inside)


def hull_vertices(points: np.ndarray) -> np.ndarray:
    h = ConvexHull(points)
    return points[h.vertices]


# ---------------------------------------------------------------------------------------------
# construction and validation
# ---------------------------------------------------------------------------------------------


def test_rows_are_normalized_and_readonly():
    P = Polytope([[2.0, 0.0], [0.0, -3.0]], [4.0, 3.0])
    assert np.allclose(np.linalg.norm(P.A, axis=1), 1.0)
    assert np.allclose(P.b, [2.0, 1.0])
    with pytest.raises(ValueError):
        P.A[0, 0] = 5.0
    with pytest.raises(AttributeError):
        P.b = np.zeros(2)


@pytest.mark.parametrize(
    ("A", "b", "match"),
    [
        ([[1.0, np.nan]], [1.0], "row 0"),
        ([[1.0, 0.0]], [np.nan], "index 0"),
        ([[1.0, 0.0]], [1.0, 2.0], r"shape \(1,\)"),
        ([1.0, 0.0], [1.0], r"shape \(m, n\)"),
    ],
)
def test_bad_input_is_named(A, b, match):
    with pytest.raises(ValueError, match=match):
        Polytope(A, b)


def test_non_numeric_input_is_a_type_error():
    """One exception type per kind of mistake (``hierstl._validation``): not numbers → TypeError."""
    with pytest.raises(TypeError, match="Polytope: A: expected a numeric array"):
        Polytope([["a", 0.0]], [1.0])


def test_box_errors_and_infinite_bounds():
    with pytest.raises(ValueError, match=r"lo\[1\]"):
        Polytope.box([0, 3], [1, 2])
    H = Polytope.box([0, -np.inf], [1, np.inf])
    assert H.n_constraints == 2 and not H.is_bounded() and not H.is_empty()
    with pytest.raises(ValueError, match="unbounded"):
        H.vertices()


def test_zero_rows_and_infinite_offsets():
    P = Polytope([[0.0, 0.0], [1.0, 0.0]], [1.0, np.inf])
    assert P.n_constraints == 0 and not P.is_empty()
    E = Polytope([[0.0, 0.0], [1.0, 0.0]], [-1.0, 0.0])
    assert E.is_empty()
    assert Polytope([[1.0, 0.0]], [-np.inf]).is_empty()


def test_from_vertices_degenerate():
    seg = Polytope.from_vertices([[0, 0], [1, 1], [2, 2], [0.5, 0.5]])
    assert same_points(np.asarray(seg.vertices()), np.array([[0, 0], [2, 2.0]]))
    assert seg.volume() == 0.0 and not seg.is_full_dimensional() and not seg.is_empty()
    assert seg.contains([1.0, 1.0]) and not seg.contains([1.0, 1.1])
    pt = Polytope.point([1.0, 2.0, 3.0])
    assert same_points(np.asarray(pt.vertices()), np.array([[1.0, 2.0, 3.0]]))
    with pytest.raises(ValueError, match="shape"):
        Polytope.from_vertices(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="point 1"):
        Polytope.from_vertices([[0, 0], [np.inf, 0]])


def test_contains_shapes():
    P = Polytope.box([0, 0], [1, 1])
    assert P.contains(np.zeros((3, 4, 2))).shape == (3, 4)
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        P.contains([1.0, 2.0, 3.0])


def test_empty_and_full():
    E = Polytope.empty(3)
    assert E.is_empty() and E.vertices().shape == (0, 3) and E.volume() == 0.0
    F = Polytope.full(2)
    assert not F.is_bounded() and F.contains([1e9, -1e9])
    assert Polytope.box([0, 0], [1, 1]).is_subset(F)


# ---------------------------------------------------------------------------------------------
# 2-D closed forms against independent oracles
# ---------------------------------------------------------------------------------------------


@given(polygons(), seeds())
def test_vertex_enumeration_matches_qhull(P, seed):
    # add redundant rows and shuffle to make the H-representation messy
    rng = rng_of(seed)
    A = np.vstack((P.A, P.A[:2]))
    b = np.concatenate((P.b, P.b[:2] + rng.uniform(0.1, 1.0, 2)))
    perm = rng.permutation(len(b))
    Q = Polytope(A[perm] * rng.uniform(0.5, 2.0, (len(b), 1)), b[perm] * 1.0)
    Q = Polytope(A[perm], b[perm])
    c = np.asarray(P.vertices()).mean(axis=0)
    hs = HalfspaceIntersection(np.column_stack((Q.A, -Q.b)), c)
    assert same_hull(Q, hs.intersections)
    # counter-clockwise
    V = np.asarray(Q.vertices())
    E = np.roll(V, -1, axis=0) - V
    cross = E[:, 0] * np.roll(E, -1, axis=0)[:, 1] - E[:, 1] * np.roll(E, -1, axis=0)[:, 0]
    assert np.all(cross > 0)


@given(polygons(), polygons())
def test_minkowski_sum_matches_hull_of_sums(P, Q):
    S = P.minkowski_sum(Q)
    sums = (np.asarray(P.vertices())[:, None] + np.asarray(Q.vertices())[None]).reshape(-1, 2)
    assert same_hull(S, sums)


@given(polygons(), polygons(), st.lists(st.floats(-np.pi, np.pi), min_size=1, max_size=8))
def test_support_of_sum_adds(P, Q, angles):
    D = np.column_stack((np.cos(angles), np.sin(angles)))
    S = P.minkowski_sum(Q)
    assert np.allclose(S.support(D), P.support(D) + Q.support(D), atol=1e-9)


@given(polygons(), polygons(scale=1.0, min_area=0.01), seeds())
def test_pontryagin_identities(P, Q, seed):
    # (P ⊕ Q) ⊖ Q = P for convex polytopes
    assert P.minkowski_sum(Q).pontryagin_difference(Q).equals(P)
    # (P ⊖ Q) ⊕ Q ⊆ P, and every point of P ⊖ Q shifted by Q's vertices stays in P
    D = P.pontryagin_difference(Q)
    if not D.is_empty():
        assert D.minkowski_sum(Q).is_subset(P)
        if D.is_full_dimensional():
            X = D.sample(20, rng_of(seed))
            Y = (X[:, None, :] + np.asarray(Q.vertices())[None]).reshape(-1, 2)
            assert np.all(P.contains(Y))


def test_pontryagin_by_ball_is_exact():
    P = Polytope.box([-1, -1], [1, 1])
    D = P.pontryagin_difference(Ball([0.0, 0.0], 0.25))
    assert D.equals(Polytope.box([-0.75, -0.75], [0.75, 0.75]))
    assert D.approximation is Approximation.EXACT
    # inner polygon of the ball is INNER, so P ⊖ inner is an OUTER approximation of P ⊖ ball
    D2 = P.pontryagin_difference(Ball([0, 0], 0.25).inner_polytope(16))
    assert D2.approximation is Approximation.OUTER and D.is_subset(D2)


@given(polygons(), polygons(), seeds())
def test_containment_consistent_with_points(P, Q, seed):
    sub = P.is_subset(Q)
    inside = Q.contains(np.asarray(P.vertices()))
    assert sub == bool(np.all(inside))  # vertices decide containment of convex sets
    if sub:
        assert np.all(Q.contains(P.sample(50, rng_of(seed))))
    # intersection contains exactly the common points
    X = rng_of(seed).uniform(-6, 6, (200, 2))
    assert np.array_equal(P.intersect(Q).contains(X), P.contains(X) & Q.contains(X))


def _qp_oracle(P: Polytope, y: np.ndarray) -> np.ndarray:
    x = cp.Variable(P.dim)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(x - y)), [P.A @ x <= P.b])
    prob.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    return x.value


def assert_projection(P: Polytope, y: np.ndarray, x: np.ndarray) -> None:
    """``x`` is feasible and no farther from ``y`` than the QP oracle's answer."""
    z = _qp_oracle(P, y)
    assert P.contains(x)
    assert np.linalg.norm(x - y) <= np.linalg.norm(z - y) + 1e-7
    assert np.linalg.norm(x - z) < 1e-4


@given(polygons(), st.lists(st.tuples(st.floats(-9, 9), st.floats(-9, 9)), min_size=1, max_size=6))
def test_closest_point_matches_qp(P, pts):
    Y = np.array(pts, dtype=float)
    X = P.closest_point(Y)
    for x, y in zip(X, Y, strict=True):
        assert_projection(P, y, x)
    assert np.allclose(P.closest_point(Y[0]), X[0])


@given(polygons(), seeds())
def test_closest_point_in_2d_is_the_euclidean_projection(P, seed):
    """The closed-form 2-D projection agrees with the convex program min ‖x − y‖ s.t. x ∈ P
    (cvxpy + Clarabel as the independent oracle); its speed is measured in benchmarks/."""

    y = rng_of(seed).uniform(-8, 8, 2)
    x = cp.Variable(2)
    cp.Problem(cp.Minimize(cp.sum_squares(x - y)), [P.A @ x <= P.b]).solve(solver=cp.CLARABEL)
    ours = P.closest_point(y)
    assert np.linalg.norm(ours - y) == pytest.approx(np.linalg.norm(x.value - y), abs=1e-6)
    assert np.all(P.A @ ours <= P.b + 1e-7)


@given(polygons(), polygons(), seeds())
def test_difference_pieces(P, Q, seed):
    D = P.difference(Q)
    assert isinstance(D, PolytopeUnion)
    X = rng_of(seed).uniform(-6, 6, (400, 2))
    inP, inQ, inD = P.contains(X), Q.contains(X), D.contains(X)
    assert np.all(inD <= inP)  # D ⊆ P
    assert np.all(inD[inP & ~inQ])  # P \ Q ⊆ D
    # interiors disjoint and nothing of Q's interior: volumes add up
    inter = P.intersect(Q)
    v_int = 0.0 if inter.is_empty() else inter.volume()
    # (pieces thinner than the tolerance, 10·ATOL·scale, are dropped: a loss below 1e-6 here)
    assert sum(p.volume() for p in D.pieces) == pytest.approx(P.volume() - v_int, abs=1e-6)


@given(polygons())
def test_volume_and_chebyshev(P):
    V = np.asarray(P.vertices())
    assert P.volume() == pytest.approx(ConvexHull(V).volume, rel=1e-9)
    B = P.chebyshev_ball()
    # the ball is inside, and touches at least one facet
    slack = P.b - P.A @ B.center
    assert np.all(slack >= B.radius - 1e-7) and np.min(slack) == pytest.approx(B.radius, abs=1e-7)


@given(polygons(), st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3))
def test_affine_image_and_preimage(P, a, b, c, d):
    M = np.array([[a, b], [c, d]])
    t = np.array([0.5, -1.0])
    img = P.affine_image(M, t)
    mapped = np.asarray(P.vertices()) @ M.T + t
    # image = hull of mapped vertices (also when M is singular)
    assert np.all(img.contains(mapped))
    assert np.all(np.isin(np.round(np.asarray(img.vertices()), 6), np.round(mapped, 6)))
    if abs(np.linalg.det(M)) > 1e-3:
        assert img.preimage(M, t).equals(P)
        assert img.volume() == pytest.approx(abs(np.linalg.det(M)) * P.volume(), rel=1e-6)


def test_singular_affine_image_is_a_segment():
    P = Polytope.box([0, 0], [1, 1])
    img = P.affine_image([[1.0, 1.0], [2.0, 2.0]])
    assert len(img.vertices()) == 2 and img.volume() == 0.0
    assert img.contains([2.0, 4.0]) and not img.contains([2.0, 3.9])
    assert img.affine_image(np.eye(2)).equals(img)
    # rank-0 map: a point
    assert len(P.affine_image(np.zeros((2, 2)), [1.0, 1.0]).vertices()) == 1
    # preimage under a singular map is an unbounded strip
    S = P.preimage([[1.0, 1.0], [0.0, 0.0]])
    assert not S.is_bounded() and S.contains([100.0, -99.5]) and not S.contains([2.0, 0.0])


def test_projection_and_hull():
    P = Polytope.box([0, 1, 2], [1, 3, 5])
    assert P.project([2, 0]).equals(Polytope.box([2, 0], [5, 1]))
    with pytest.raises(ValueError, match="distinct"):
        P.project([0, 0])
    H = Polytope.box([0, 0], [1, 1]).convex_hull(Polytope.point([2.0, 0.0]))
    assert H.volume() == pytest.approx(1.5)


def test_remove_redundancy_keeps_set():
    P = Polytope.box([0, 0], [1, 1])
    A = np.vstack((P.A, [[1.0, 1.0]], P.A))
    Q = Polytope(A, np.concatenate((P.b, [5.0], P.b + 0.1)))
    R = Q.remove_redundancy()
    assert R.n_constraints == 4 and R.equals(P)
    P3 = Polytope.box([0, 0, 0], [1, 1, 1])
    Q3 = Polytope(np.vstack((P3.A, [[1, 1, 1]])), np.concatenate((P3.b, [10.0])))
    assert Q3.remove_redundancy().n_constraints == 6


def test_unbounded_operations():
    H = Polytope([[1.0, 0.0]], [1.0])  # half-plane x <= 1
    assert not H.is_bounded() and H.volume() == np.inf
    assert H.support([1.0, 0.0]) == pytest.approx(1.0) and H.support([0.0, 1.0]) == np.inf
    S = H.minkowski_sum(Polytope.box([-1, -1], [1, 1]))
    assert S.equals(Polytope([[1.0, 0.0]], [2.0]))
    assert H.project([0]).equals(Polytope([[1.0]], [1.0]))
    with pytest.raises(ValueError, match="unbounded"):
        H.sample(3, 0)


def test_flags_propagate():
    P = Polytope.box([0, 0], [2, 2], Approximation.INNER)
    Q = Polytope.box([0, 0], [1, 1], Approximation.OUTER)
    assert P.minkowski_sum(Q).approximation is Approximation.UNKNOWN
    assert P.pontryagin_difference(Q).approximation is Approximation.INNER  # Q flipped
    assert P.difference(Q).approximation is Approximation.INNER
    assert P.intersect(P).approximation is Approximation.INNER
    assert P.affine_image(2 * np.eye(2)).approximation is Approximation.INNER


# ---------------------------------------------------------------------------------------------
# higher dimensions (qhull / HiGHS)
# ---------------------------------------------------------------------------------------------


@given(polytopes(3), polytopes(3, n_max=6, scale=1.0))
def test_3d_minkowski_and_pontryagin(P, Q):
    S = P.minkowski_sum(Q)
    sums = (np.asarray(P.vertices())[:, None] + np.asarray(Q.vertices())[None]).reshape(-1, 3)
    assert S.volume() == pytest.approx(ConvexHull(sums).volume, rel=1e-7)
    assert S.pontryagin_difference(Q).equals(P)


@given(polytopes(3), seeds())
def test_3d_vertices_and_closest_point(P, seed):
    c = P.chebyshev_ball().center
    hs = HalfspaceIntersection(np.column_stack((P.A, -P.b)), c)
    # set equality up to 1e-7 (vertex positions at nearly parallel facets are ill-conditioned)
    V = np.asarray(P.vertices())
    assert np.all(V @ P.A.T <= P.b + 1e-7)
    H = Polytope.from_vertices(V)
    assert np.all(hs.intersections @ H.A.T <= H.b + 1e-7)
    assert H.volume() == pytest.approx(ConvexHull(hs.intersections).volume, rel=1e-6, abs=1e-9)
    y = rng_of(seed).uniform(-8, 8, 3)
    assert_projection(P, y, P.closest_point(y))


def test_4d_box_operations():
    P = Polytope.box(np.zeros(4), np.ones(4))
    Q = Polytope.box(-0.1 * np.ones(4), 0.1 * np.ones(4))
    assert P.minkowski_sum(Q).equals(Polytope.box(-0.1 * np.ones(4), 1.1 * np.ones(4)))
    assert P.volume() == pytest.approx(1.0)
    assert P.pontryagin_difference(Q).volume() == pytest.approx(0.8**4)
    flat = P.intersect(Polytope([[0, 0, 0, 1.0], [0, 0, 0, -1.0]], [0.5, -0.5]))
    assert len(flat.vertices()) == 8 and flat.volume() == 0.0
    d = P.difference(Polytope.box(0.5 * np.ones(4), 2 * np.ones(4)))
    assert sum(p.volume() for p in d.pieces) == pytest.approx(1 - 0.5**4)


def test_sampling_is_uniform_and_seeded():
    P = Polytope.from_vertices([[0, 0], [2, 0], [0, 2]])
    X = P.sample(4000, 7)
    assert np.array_equal(X, P.sample(4000, 7)) and np.all(P.contains(X))
    # mean of a uniform triangle is its centroid
    assert np.allclose(X.mean(axis=0), [2 / 3, 2 / 3], atol=0.05)
    with pytest.raises(ValueError, match="lower-dimensional"):
        Polytope.from_vertices([[0, 0], [1, 1]]).sample(3, 0)


def test_plot_draws_patches():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    patch = Polytope.box([0, 0], [1, 1]).plot(ax, facecolor="g")
    assert patch is not None and len(ax.patches) == 1
    with pytest.raises(ValueError, match="2-D"):
        Polytope.box([0, 0, 0], [1, 1, 1]).plot(ax)
    plt.close(fig)


# -- trusted constructor ------------------------------------------------------------------------


@given(polytopes(3), seeds())
def test_from_normalized_is_the_same_set(P, seed):
    """Rows of a normalized polytope taken as they are give the same set (same membership of
    random points, same support), with and without the vertices handed over."""
    A, b = np.array(P.A), np.array(P.b)
    Q = Polytope.from_normalized(A, b, Approximation.INNER)
    R = Polytope.from_normalized(A, b, vertices=P.vertices())
    assert Q.approximation is Approximation.INNER and Q.equals(P) and R.equals(P)
    X = rng_of(seed).uniform(-6, 6, (200, 3))
    np.testing.assert_array_equal(Q.contains(X), P.contains(X))
    np.testing.assert_array_equal(R.contains(X), P.contains(X))
    assert R.vertices() is not P.vertices() and np.array_equal(R.vertices(), P.vertices())
    assert A.flags.writeable and b.flags.writeable  # the caller's arrays are copied, not frozen
    A[0] = 0.0
    assert np.array_equal(Q.A, P.A)


def test_from_normalized_bad_input_is_named():
    A = np.array([[1.0, 0.0], [0.0, 2.0]])
    with pytest.raises(ValueError, match=r"from_normalized: row 1 of A has norm 2, not 1"):
        Polytope.from_normalized(A, np.ones(2))
    Polytope.from_normalized(A, np.ones(2), check=False)  # documented: norms not checked
    with pytest.raises(ValueError, match=r"from_normalized: b must have shape \(2,\)"):
        Polytope.from_normalized(np.eye(2), np.ones(3))
    with pytest.raises(ValueError, match=r"from_normalized: A must have shape \(m, n\)"):
        Polytope.from_normalized(np.ones(2), np.ones(2))
    with pytest.raises(ValueError, match=r"from_normalized: b has a non-finite entry in index 1"):
        Polytope.from_normalized(np.eye(2), np.array([1.0, np.inf]))
    with pytest.raises(ValueError, match=r"from_normalized: vertices must have shape \(k, 2\)"):
        Polytope.from_normalized(np.eye(2), np.ones(2), vertices=np.zeros((3, 3)))
    with pytest.raises(TypeError, match="from_normalized: approximation"):
        Polytope.from_normalized(np.eye(2), np.ones(2), "EXACT")


def test_minkowski_sum_keeps_a_vertex_off_the_chord_by_more_than_atol():
    """Regression (found by hypothesis): Q has a 1.2e-7-long edge, so P ⊕ Q has a vertex
    8.6e-9 off the chord of its neighbours. The 2-D cleanup used to drop it (an area test, not a
    distance test), making P ⊕ Q slightly too small while flagged EXACT; then (P ⊕ Q) ⊖ Q ≠ P."""
    P = Polytope(
        np.array([[0.9701425, -0.24253563], [0.89442719, 0.4472136], [-1.0, -0.0]]),
        np.array([0.9701425, 0.89442719, 0.0]),
    )
    Q = Polytope(
        np.array([[1.0, -5.96046448e-08], [8.58987551e-01, 5.11996472e-01],
                  [-1.00000001e-07, 1.0], [-7.07106781e-01, -7.07106781e-01]]),
        np.array([5.96046448e-08, 5.11996478e-08, 1.00000001e-07, 7.07106781e-01]),
    )
    S = P.minkowski_sum(Q)
    assert len(S.vertices()) == 7  # 3 + 4 edges, no two parallel
    assert S.pontryagin_difference(Q).equals(P)


def test_pontryagin_identity_near_parallel_edges():
    """Found by the random profile: two nearly parallel edges (slopes −1e-8 and 0) meet near the
    origin. The cleanup of P ⊕ Q must not drop the vertex between them by a tolerance larger than
    the slack ``equals`` allows for a facet through the origin."""
    P = Polytope(np.array([[9.7014250014533188e-01, -2.4253562503633297e-01],
                           [9.9999999392252903e-09, 1.0], [-1.0, -0.0]]),
                 np.array([9.701425001453319e-01, 9.999999939225290e-09, 0.0]))
    Q = Polytope(np.array([[0.7071067811865475, -0.7071067811865475], [0.0, 1.0], [-1.0, -0.0]]),
                 np.array([0.7071067811865475, 0.0, 0.0]))
    assert P.minkowski_sum(Q).pontryagin_difference(Q).equals(P)
