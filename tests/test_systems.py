"""Tests of hierstl.systems: Σ and Σ′, affine constructors, disturbance models, simulation."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from hierstl.sets import Ball, Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.sets.queries import set_max_norm
from hierstl.simulation import sample_disturbances, validate_disturbances
from hierstl.systems import AbstractSystem, ConcreteSystem

BOX_U = Polytope.box([-3.5, -3.5], [3.5, 3.5])
BOX_W = Polytope.box([-0.2, -0.2], [0.2, 0.2])
A5 = np.array([[1.0, 0.01], [0.0, 1.0]])


def section5_dyn():
    return AffineDynamics(A=A5, B=0.5 * np.eye(2), nonlinearity=lambda x: 0.1 * np.sin(x),
                          nonlinearity_bound=Polytope.box([-0.1, -0.1], [0.1, 0.1]))


def section5_concrete():
    return ConcreteSystem.from_affine(section5_dyn(), BOX_U, BOX_W, 0.5)


# --- construction and bad input ------------------------------------------------------------


def test_affine_defaults_and_dims():
    d = AffineDynamics(A=np.eye(3), B=np.ones((3, 1)))
    assert (d.n_x, d.n_u, d.n_w, d.n_y) == (3, 1, 3, 3)
    np.testing.assert_array_equal(d.E, np.eye(3))
    assert not d.A.flags.writeable


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(A=np.ones((2, 3)), B=np.eye(2)), "argument A"),
        (dict(A=np.eye(2), B=np.ones((3, 1))), "argument B"),
        (dict(A=np.eye(2), B=np.eye(2), C=np.ones((1, 3))), "argument C"),
        (dict(A=np.eye(2), B=np.eye(2), c=[1.0, 2.0, 3.0]), "argument c"),
        (dict(A=[[np.nan, 0], [0, 1]], B=np.eye(2)), "argument A"),
        (dict(A=np.eye(2), B=np.eye(2), nonlinearity=np.sin), "nonlinearity_bound"),
    ],
)
def test_affine_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AffineDynamics(**kwargs)


def test_nonlinearity_outside_bound_is_caught():
    with pytest.raises(ValueError, match="outside the bound"):
        AffineDynamics(A=np.eye(2), B=np.eye(2), nonlinearity=lambda x: np.sin(x),
                       nonlinearity_bound=Polytope.box([-0.5, -0.5], [0.5, 0.5]))


def test_non_compact_sets_are_rejected_by_name():
    dyn = AffineDynamics(A=np.eye(2), B=np.eye(2))
    half = Polytope(np.array([[1.0, 0.0]]), np.array([1.0]))
    with pytest.raises(ValueError, match="argument U: .*unbounded"):
        ConcreteSystem.from_affine(dyn, half, BOX_W)
    with pytest.raises(ValueError, match="argument W: .*unbounded"):
        ConcreteSystem.from_affine(dyn, BOX_U, Polytope.box([-1, -np.inf], [1, 1]))
    with pytest.raises(ValueError, match="argument W: set has dimension 3"):
        ConcreteSystem.from_affine(dyn, BOX_U, Polytope.box(-np.ones(3), np.ones(3)))
    with pytest.raises(ValueError, match="argument V"):
        AbstractSystem.from_affine(dyn, half)


def test_callable_shape_errors_name_the_map():
    with pytest.raises(ValueError, match="f returned an array of shape"):
        ConcreteSystem(lambda x, u, w: x[..., :1], lambda x: x, BOX_U, BOX_W, 2, 2, 2, 2)
    with pytest.raises(ValueError, match="h returned"):
        ConcreteSystem(lambda x, u, w: x, lambda x: x[..., 0], BOX_U, BOX_W, 2, 2, 2, 2)
    with pytest.raises(ValueError, match="argument n_x"):
        ConcreteSystem(lambda x, u, w: x, lambda x: x, BOX_U, BOX_W, 0, 2, 2, 2)


def test_sampling_times():
    con = section5_concrete()
    np.testing.assert_allclose(con.times(4), [0, 0.5, 1.0, 1.5, 2.0])
    dyn = AffineDynamics(A=np.eye(2), B=np.eye(2))
    c2 = ConcreteSystem.from_affine(dyn, BOX_U, BOX_W, [0.0, 0.1, 0.3, 0.7])
    np.testing.assert_allclose(c2.times(3), [0.0, 0.1, 0.3, 0.7])
    with pytest.raises(ValueError, match="4 samples, 5 needed"):
        c2.times(4)
    for bad in (0.0, -1.0, [0.0, 0.0, 1.0], [0.1, 0.2]):
        with pytest.raises(ValueError, match="sampling_period"):
            ConcreteSystem.from_affine(dyn, BOX_U, BOX_W, bad)


def test_w_bar_is_euclidean_radius():
    assert section5_concrete().w_bar == pytest.approx(0.2 * np.sqrt(2))
    assert set_max_norm(Ball(np.zeros(2), 0.2)) == pytest.approx(0.2)


def test_abstract_must_be_deterministic():
    with pytest.raises(ValueError, match="deterministic"):
        AbstractSystem.from_affine(section5_dyn(), BOX_U)


# --- disturbance models -----------------------------------------------------------------------


def test_disturbance_models_land_where_they_should():
    w = sample_disturbances(BOX_W, 50, 20, "uniform", seed=1)
    assert w.shape == (50, 20, 2)
    assert np.all(np.abs(w) <= 0.2)
    # uniform: about a quarter of the samples in the inner half box (1000 samples, 4 sigma)
    frac = np.mean(np.all(np.abs(w) <= 0.1, axis=-1))
    assert abs(frac - 0.25) < 4 * np.sqrt(0.25 * 0.75 / 1000)
    ext = sample_disturbances(BOX_W, 10, 10, "extreme", seed=1)
    np.testing.assert_allclose(np.abs(ext), 0.2)
    ball = Ball(np.zeros(2), 0.2)
    wb = sample_disturbances(ball, 30, 30, "uniform", seed=2)
    r = np.linalg.norm(wb, axis=-1)
    assert np.all(r <= 0.2 + 1e-12)
    assert abs(np.mean(r <= 0.1) - 0.25) < 0.06
    np.testing.assert_allclose(np.linalg.norm(sample_disturbances(ball, 5, 5, "extreme", 3),
                                              axis=-1), 0.2)
    assert np.all(sample_disturbances(ball, 2, 3, "zero") == 0)
    np.testing.assert_array_equal(sample_disturbances(BOX_W, 3, 4, seed=7),
                                  sample_disturbances(BOX_W, 3, 4, seed=7))
    with pytest.raises(ValueError, match="argument kind"):
        sample_disturbances(BOX_W, 3, 4, "gaussian")


def test_non_box_polytope_uniform_sampling():
    tri = Polytope.from_vertices(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    w = sample_disturbances(tri, 20, 50, "uniform", seed=0)
    assert np.all(tri.contains(w.reshape(-1, 2)))
    ext = sample_disturbances(tri, 5, 5, "extreme", seed=0).reshape(-1, 2)
    assert {tuple(p) for p in ext} <= {(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)}


def test_user_sequence_outside_W_names_run_and_step():
    w = np.zeros((3, 5, 2))
    w[2, 4] = [0.3, 0.0]
    with pytest.raises(ValueError, match="run 2, step 4"):
        validate_disturbances(BOX_W, w)
    con = section5_concrete()
    with pytest.raises(ValueError, match="run 2, step 4"):
        con.simulate(np.zeros(2), 5, np.zeros((5, 2)), w)


# --- simulation -------------------------------------------------------------------------------


@given(seed=st.integers(0, 2**31 - 1), runs=st.integers(1, 6), steps=st.integers(1, 8))
def test_batched_simulation_matches_a_scalar_loop(seed, runs, steps):
    con = section5_concrete()
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-5, 5, (runs, 2))
    u = rng.uniform(-3.5, 3.5, (runs, steps, 2))
    tr = con.simulate(x0, steps, u, "uniform", seed=seed)
    for r in range(runs):
        x = x0[r]
        for k in range(steps):
            x = A5 @ x + 0.5 * u[r, k] + 0.1 * np.sin(x) + tr.w[r, k]
            np.testing.assert_allclose(tr.x[r, k + 1], x, atol=1e-12)
    assert tr.y.shape == (runs, steps + 1, 2)
    assert np.all(tr.input_in_U)


def test_closed_loop_law_and_input_violations():
    con = section5_concrete()
    tr = con.simulate(np.ones((4, 2)), 6, lambda k, x: -x, "extreme", seed=0)
    np.testing.assert_allclose(tr.u[:, 0], -np.ones((4, 2)))
    with pytest.raises(ValueError, match="input u at run 0, step 0"):
        con.simulate(np.zeros(2), 3, np.full((3, 2), 4.0))
    rec = con.simulate(np.zeros(2), 3, np.full((3, 2), 4.0), on_input_violation="record")
    assert not rec.input_in_U.any()
    with pytest.raises(ValueError, match="input law returned shape"):
        con.simulate(np.zeros((3, 2)), 2, lambda k, x: np.zeros((2, 2)))


def test_abstract_simulation():
    ab = AbstractSystem.from_affine(AffineDynamics(A=A5, B=0.5 * np.eye(2)),
                                    Polytope.box([-2.2, -2.2], [2.2, 2.2]), 0.5)
    tr = ab.simulate(np.zeros((3, 2)), 4, lambda k, z: np.full((3, 2), 1.0))
    np.testing.assert_allclose(tr.z[0, 1], [0.5, 0.5])
    np.testing.assert_allclose(tr.times, [0, 0.5, 1.0, 1.5, 2.0])
    with pytest.raises(ValueError, match="abstract input v at run 0, step 0"):
        ab.simulate(np.zeros(2), 1, np.full((1, 2), 3.0))


# --- set helpers (through the set layer) against independent oracles ------------------------


@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=3, max_size=8),
       st.integers(0, 2**31 - 1))
def test_set_helpers_match_vertex_oracles(points, seed):
    from scipy.spatial import ConvexHull, QhullError

    from hierstl.sets.queries import as_set, set_contains, set_support, set_support_points

    P = np.array(points)
    try:
        hull = ConvexHull(P)
    except QhullError:  # collinear: no 2-D hull
        hull = None
    assume(hull is not None and hull.volume >= 1e-3)
    S = Polytope.from_vertices(P)
    rng = np.random.default_rng(seed)
    D = rng.standard_normal((16, 2))
    # support function: max over the generating points (an independent oracle)
    np.testing.assert_allclose(set_support(S, D), np.max(D @ P.T, axis=1), atol=1e-9)
    # support points attain it and are generating points
    X = set_support_points(S, D)
    np.testing.assert_allclose(np.sum(X * D, axis=1), np.max(D @ P.T, axis=1), atol=1e-9)
    assert np.all(np.min(np.linalg.norm(X[:, None] - P[None], axis=-1), axis=1) < 1e-9)
    # membership: the hull's own facet equations, and a duck-typed (A, b) object agrees
    Q = rng.uniform(-6, 6, (200, 2))
    oracle = np.all(Q @ hull.equations[:, :2].T + hull.equations[:, 2] <= 1e-9, axis=1)
    far = np.min(np.abs(Q @ hull.equations[:, :2].T + hull.equations[:, 2]), axis=1) > 1e-6
    assert np.array_equal(np.asarray(set_contains(S, Q))[far], oracle[far])
    assert np.array_equal(np.asarray(set_contains(S, Q, tol=0.0))[far], oracle[far])

    class Duck:
        A, b = S.A, S.b

    assert isinstance(as_set(Duck()), Polytope)
    assert np.array_equal(np.asarray(set_contains(Duck(), Q)), np.asarray(set_contains(S, Q)))
    # uniform samples of a non-box polytope stay inside it
    W = sample_disturbances(S, 4, 25, "uniform", seed=seed)
    assert np.all(S.contains(W.reshape(-1, 2)))


def test_systems_store_set_layer_objects():
    class DuckBox:
        A = np.vstack([np.eye(2), -np.eye(2)])
        b = np.array([3.5, 3.5, 3.5, 3.5])

    con = ConcreteSystem.from_affine(section5_dyn(), DuckBox(), BOX_W, 0.5)
    assert isinstance(con.U, Polytope) and con.W is BOX_W
    assert con.simulate(np.zeros(2), 3, np.zeros((3, 2)), "zero").input_in_U.all()


@given(st.integers(1, 10), st.integers(1, 7), st.sampled_from([0.0, 1e-9, 0.1]),
       st.integers(0, 2**31 - 1))
def test_set_contains_columnwise_is_the_matrix_formula(n, m, tol, seed):
    """The columnwise membership (n ≤ 8) and the matrix branch (n > 8) agree with the
    facet test A p ≤ b + tol written as a matrix product, off the rounding boundary."""
    from hierstl.sets import PolytopeUnion
    from hierstl.sets.queries import set_contains

    rng = np.random.default_rng(seed)
    P1 = Polytope.box(-rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n))
    A = rng.normal(size=(m, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    P2 = Polytope(A, rng.uniform(0.2, 2, m))
    B = Ball(rng.uniform(-1, 1, n), 1.0)
    U = PolytopeUnion((P1, P2), n)
    X = rng.uniform(-3, 3, (7, 9, n))
    for S, want_fn in (
        (P2, lambda Q: np.all(Q @ P2.A.T <= P2.b + tol, axis=-1)),
        (U, lambda Q: np.all(Q @ P1.A.T <= P1.b + tol, axis=-1)
         | np.all(Q @ P2.A.T <= P2.b + tol, axis=-1)),
        (B, lambda Q: np.linalg.norm(Q - B.center, axis=-1) <= 1.0 + tol),
    ):
        got = np.asarray(set_contains(S, X, tol))
        assert got.shape == (7, 9)
        near = (np.asarray(set_contains(S, X, tol + 1e-12))
                != np.asarray(set_contains(S, X, max(tol - 1e-12, 0.0))))
        assert np.array_equal(got[~near], want_fn(X)[~near])
