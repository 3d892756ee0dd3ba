"""Controlled predecessors, tubes and invariant sets against LP oracles and closed forms."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog

from hierstl.errors import ConvergenceError
from hierstl.sets import (
    Approximation,
    Ball,
    Polytope,
    PolytopeUnion,
    Predecessor,
    backward_reachable_tube,
    controlled_predecessor,
    maximal_controlled_invariant,
)
from hierstl.sets.affine import AffineDynamics

from .strategies import polygons, rng_of, seeds

A5 = np.array([[1.0, 0.01], [0.0, 1.0]])  # Section V
B5 = 0.5 * np.eye(2)
U5 = Polytope.box([-2.2, -2.2], [2.2, 2.2])
PRE5 = Predecessor(AffineDynamics(A5, B5), U5)


def input_margin(x, S, A, B, U, Wv, E, c):
    """max t s.t. ∃u ∈ U: S.A (A x + B u + E w + c) + t ≤ S.b for every vertex w of W.

    Positive: x is strictly inside Pre(S); negative: x is outside (LP oracle, by convexity)."""
    m = B.shape[1]
    rows, rhs = [], []
    for w in Wv:
        rows.append(np.hstack((S.A @ B, np.ones((S.n_constraints, 1)))))
        rhs.append(S.b - S.A @ (A @ x + E @ w + c))
    rows.append(np.hstack((U.A, np.zeros((U.n_constraints, 1)))))
    rhs.append(U.b)
    cost = np.zeros(m + 1)
    cost[-1] = -1
    res = linprog(
        cost,
        A_ub=np.vstack(rows),
        b_ub=np.concatenate(rhs),
        bounds=[(None, None)] * m + [(None, 1.0)],
        method="highs",
    )
    assert res.status == 0
    return -res.fun


matrices = st.tuples(*[st.floats(-2, 2) for _ in range(4)]).map(
    lambda t: np.array(t).reshape(2, 2) + 1.5 * np.eye(2)
)


@given(polygons(), matrices, st.booleans(), st.booleans(), seeds())
def test_pre_matches_lp_oracle(S, A, one_input, disturbed, seed):
    rng = rng_of(seed)
    B = np.array([[1.0], [0.5]]) if one_input else np.array([[1.0, 0.2], [0.0, 0.7]])
    U = Polytope.box(-np.ones(B.shape[1]), np.ones(B.shape[1]))
    W = Polytope.box([-0.1, -0.05], [0.1, 0.05]) if disturbed else None
    E = np.array([[1.0, 0.0], [0.3, 1.0]])
    c = np.array([0.2, -0.1])
    pre = controlled_predecessor(S, A, B, U, W, E if disturbed else None, c)
    assert pre.approximation is Approximation.EXACT
    Wv = np.asarray(W.vertices()) if disturbed else np.zeros((1, 2))
    Ed = E if disturbed else np.eye(2)
    if pre.is_empty():
        probe = rng.uniform(-10, 10, (20, 2))
    else:
        lo, hi = pre.bounds()  # infinite for a singular A (Pre is a strip): probe a window
        probe = rng.uniform(np.maximum(lo - 1, -20.0), np.minimum(hi + 1, 20.0), (40, 2))
    for x in probe:
        t = input_margin(x, S, A, B, U, Wv, Ed, c)
        if t > 1e-6:
            assert pre.contains(x)
        elif t < -1e-6:
            assert not pre.contains(x)


@given(polygons(), matrices)
def test_lifted_projection_agrees(S, A):
    B = np.array([[1.0, 0.2], [0.0, 0.7]])
    U = Polytope.box([-1, -1], [1, 1])
    a = controlled_predecessor(S, A, B, U)
    b = controlled_predecessor(S, A, B, U, method="lifted")
    # the lifted route goes through 4-D qhull, which merges features below ~1e-7 relative
    # (hypothesis finds polygons with 1e-7-long edges): compare with facets relaxed by 1e-6
    assert a.is_subset(relaxed(b, 1e-6)) and b.is_subset(relaxed(a, 1e-6))


def relaxed(P: Polytope, eps: float) -> Polytope:
    return Polytope(P.A, P.b + eps * max(1.0, float(np.max(np.abs(P.b)))))


def test_integrator_boxes():
    # x⁺ = x + u with a box U: Pre(box) = box ⊕ (−U)
    S = Polytope.box([0, 0], [2, 1])
    U = Polytope.box([-0.5, -0.1], [0.3, 0.2])
    pre = controlled_predecessor(S, np.eye(2), np.eye(2), U)
    assert pre.equals(Polytope.box([-0.3, -0.2], [2.5, 1.1]))
    # and with a box disturbance the target is shrunk first
    pre_w = controlled_predecessor(
        S, np.eye(2), np.eye(2), U, Polytope.box([-0.1, -0.1], [0.1, 0.1])
    )
    assert pre_w.equals(Polytope.box([-0.2, -0.1], [2.4, 1.0]))


def test_singular_dynamics_give_cylinders():
    S = Polytope.box([0, 0], [1, 1])
    A = np.array([[1.0, 0.0], [0.0, 0.0]])  # x₂ is forgotten
    B = np.array([[0.0], [1.0]])
    U = Polytope.box([-2.0], [2.0])
    pre = controlled_predecessor(S, A, B, U)
    assert not pre.is_bounded()
    assert pre.contains([0.5, 1e6]) and not pre.contains([1.5, 0.0])
    # 3-D with a rank-deficient A, cross-checked with the lifted projection
    S3 = Polytope.box([0, 0, 0], [1, 1, 1])
    A3 = np.array([[1, 1, 0], [0, 1, 0], [0, 0, 0.0]])
    B3 = np.array([[0, 0], [1, 0], [0, 1.0]])
    U3 = Polytope.box([-1, -1], [1, 1])
    p3 = controlled_predecessor(S3, A3, B3, U3)
    assert p3.contains([0.5, 0.0, 123.0])
    for x in np.random.default_rng(3).uniform(-3, 3, (40, 3)):
        t = input_margin(x, S3, A3, B3, U3, np.zeros((1, 3)), np.eye(3), np.zeros(3))
        if abs(t) > 1e-6:
            assert p3.contains(x) == (t > 0)


def test_unions_distribute_without_disturbance():
    T = PolytopeUnion((Polytope.box([0, 0], [1, 1]), Polytope.box([3, 0], [4, 1])))
    pre = controlled_predecessor(T, A5, B5, U5)
    assert pre.approximation is Approximation.EXACT
    parts = [controlled_predecessor(p, A5, B5, U5) for p in T.pieces]
    assert pre.equals(PolytopeUnion(tuple(parts)))


def test_unions_with_disturbance():
    W = Polytope.box([-0.2, -0.2], [0.2, 0.2])
    halves = PolytopeUnion((Polytope.box([0, 0], [1, 1]), Polytope.box([1, 0], [2, 1])))
    # a convex union is merged first: exact
    pre = controlled_predecessor(halves, A5, B5, U5, W)
    assert pre.approximation is Approximation.EXACT
    assert pre.equals(controlled_predecessor(Polytope.box([0, 0], [2, 1]), A5, B5, U5, W))
    # a nonconvex union: sound inner approximation, bracketed by the two cheap bounds
    L = PolytopeUnion((Polytope.box([0, 0], [2, 1]), Polytope.box([0, 1], [1, 2])))
    Us = Polytope.box([-0.1, -0.1], [0.1, 0.1])  # small inputs: the ⊖ loss stays visible
    pre_l = controlled_predecessor(L, A5, B5, Us, W)
    assert pre_l.approximation is Approximation.INNER
    lo = controlled_predecessor(L, A5, B5, Us, W, union_method="pieces")
    hi = controlled_predecessor(L.convex_hull(), A5, B5, Us, W)
    assert lo.is_subset(pre_l) and pre_l.is_subset(hi)
    assert pre_l.volume() > lo.volume() + 1e-3


def test_nonlinearity_as_disturbance_is_sound(seed=11):
    # Section V concrete system: x⁺ = A x + B u + 0.1 sin(x) + w, U = [-3.5, 3.5]², W = [-.2,.2]²
    rng = np.random.default_rng(seed)
    S = Polytope.box([4, 4], [6, 6])
    U = Polytope.box([-3.5, -3.5], [3.5, 3.5])
    W = Polytope.box([-0.2, -0.2], [0.2, 0.2])
    P = Polytope.box([-0.1, -0.1], [0.1, 0.1])
    pre = controlled_predecessor(S, A5, B5, U, W, nonlinearity_bound=P)
    assert pre.approximation is Approximation.INNER
    assert pre.equals(
        controlled_predecessor(S, A5, B5, U, W.minkowski_sum(P)).with_approximation(
            Approximation.INNER
        )
    )
    Wv = np.asarray(W.minkowski_sum(P).vertices())
    for x in pre.sample(50, rng):
        # an input that works for all vertices of W ⊕ P, then simulate the true system
        m = 2
        rows = [np.hstack((S.A @ B5, np.ones((4, 1)))) for _ in Wv]
        rhs = [S.b - S.A @ (A5 @ x + w) for w in Wv]
        res = linprog(
            np.r_[np.zeros(m), -1],
            A_ub=np.vstack(rows + [np.hstack((U.A, np.zeros((4, 1))))]),
            b_ub=np.concatenate(rhs + [U.b]),
            bounds=[(None, None)] * m + [(None, 1)],
            method="highs",
        )
        u = res.x[:m]
        assert res.status == 0 and -res.fun >= -1e-9
        w = rng.uniform(-0.2, 0.2, (100, 2))
        x_next = A5 @ x + B5 @ u + 0.1 * np.sin(x) + w
        assert np.all(S.contains(x_next))


def test_tube_recursions_and_fixpoint_detection():
    X = Polytope.box([0, 0], [10, 10])
    C = X.difference(Polytope.box([4, 3], [6, 7]))
    T = Polytope.box([8, 8], [9, 9])
    fast = backward_reachable_tube(T, 40, PRE5, constraint=C, within=True)
    slow = backward_reachable_tube(T, 40, PRE5, constraint=C, within=True, detect_fixpoint=False)
    assert len(fast) == len(slow) == 41
    for a, b in zip(fast, slow, strict=True):
        assert a.equals(b)
    for a, b in zip(fast, fast[1:], strict=False):  # within: increasing
        assert a.is_subset(b)
    # each entry is the constraint ∩ Pre of the previous one (∪ the target)
    nxt = controlled_predecessor(fast[3], A5, B5, U5).intersect(C)
    assert fast[4].equals(PolytopeUnion.of((T, nxt)))
    exact = backward_reachable_tube(T, 5, PRE5)
    assert exact[0].equals(T) and not exact[2].is_subset(exact[1])
    with pytest.raises(ValueError, match="steps"):
        backward_reachable_tube(T, -1, PRE5)


def test_invariant_finite_convergence_is_exact():
    S = Polytope.box([-1, -1], [1, 1])
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.0], [1.0]])
    U = Polytope.box([-0.5], [0.5])
    C, k = maximal_controlled_invariant(S, Predecessor(AffineDynamics(A, B), U),
                                        return_iterations=True)
    assert C.approximation is Approximation.EXACT and k < 50
    # invariance at the vertices (enough by convexity): some u keeps A v + B u in C
    for v in np.asarray(C.vertices()):
        t = input_margin(v, C, A, B, U, np.zeros((1, 2)), np.eye(2), np.zeros(2))
        assert t >= -1e-7
    # a point of S outside C leaves S for every input sequence: one step is already infeasible
    # for points outside Pre(C) (C is the largest invariant subset)
    assert C.is_subset(S) and C.volume() < S.volume()


def test_invariant_asymptotic_convergence_is_outer_unless_verified():
    # x⁺ = 2x + u, |u| ≤ 1: the largest invariant subset of [-10, 10]² is [-1, 1]², reached only
    # asymptotically; stopping at a tolerance leaves a slightly larger, non-invariant set
    S = Polytope.box([-10, -10], [10, 10])
    doubling = Predecessor(AffineDynamics(2 * np.eye(2), np.eye(2)), Polytope.box([-1, -1], [1, 1]))
    C = maximal_controlled_invariant(S, doubling, tol=1e-6)
    assert C.approximation is Approximation.OUTER
    assert Polytope.box([-1, -1], [1, 1]).is_subset(C)
    assert C.is_subset(Polytope.box([-1 - 1e-5] * 2, [1 + 1e-5] * 2))
    with pytest.raises(ConvergenceError, match="5 iterations"):
        maximal_controlled_invariant(S, doubling, max_iter=5)


def test_robust_invariant_with_disturbance():
    S = Polytope.box([-1, -1], [1, 1])
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    W = Polytope.box([-0.05, -0.05], [0.05, 0.05])
    pre = Predecessor(AffineDynamics(A, np.eye(2) * 0.1), Polytope.box([-1, -1], [1, 1]), W)
    C = maximal_controlled_invariant(S, pre)
    assert C.approximation is Approximation.EXACT and not C.is_empty()
    for v in np.asarray(C.vertices()):
        t = input_margin(
            v,
            C,
            A,
            0.1 * np.eye(2),
            Polytope.box([-1, -1], [1, 1]),
            np.asarray(W.vertices()),
            np.eye(2),
            np.zeros(2),
        )
        assert t >= -1e-7


def test_argument_errors_are_named():
    S = Polytope.box([0, 0], [1, 1])
    with pytest.raises(ValueError, match="Pre: argument B"):
        controlled_predecessor(S, A5, np.ones((3, 2)), U5)
    with pytest.raises(ValueError, match="square"):
        controlled_predecessor(S, np.ones((2, 3)), B5, U5)
    with pytest.raises(ValueError, match="give E"):
        controlled_predecessor(S, A5, B5, U5, Polytope.box([0], [1]))
    with pytest.raises(ValueError, match="target has dimension 3"):
        controlled_predecessor(Polytope.box([0, 0, 0], [1, 1, 1]), A5, B5, U5)
    with pytest.raises(TypeError, match="Ball target"):
        controlled_predecessor(Ball([0, 0], 1.0), A5, B5, U5)
    with pytest.raises(ValueError, match="non-finite"):
        controlled_predecessor(S, [[np.nan, 0], [0, 1]], B5, U5)


def test_predecessor_holds_the_affine_record():
    """One record of the dynamics: the operator reads A, B, E, c and the bound of p from the
    AffineDynamics it holds; the same record without p and with the bound given to the operator
    is the same Pre; the bound given twice is refused; the tube takes the operator only."""
    P = Polytope.box([-0.1, -0.1], [0.1, 0.1])
    dyn = AffineDynamics(A=A5, B=B5, c=[0.01, 0.0], nonlinearity=lambda x: 0.1 * np.sin(x),
                         nonlinearity_bound=P)
    W = Polytope.box([-0.2, -0.2], [0.2, 0.2])
    pre = Predecessor(dyn, U5, W)
    assert pre.A is dyn.A and pre.E is dyn.E and pre.nonlinearity_bound is P
    ref = Predecessor(dyn.without_nonlinearity(), U5, W, P)
    T = Polytope.box([-1, -1], [1, 1])
    assert pre(T).equals(ref(T)) and pre(T).approximation is ref(T).approximation
    tube = backward_reachable_tube(T, 3, pre)
    assert all(a.equals(b) for a, b in zip(tube, backward_reachable_tube(T, 3, ref), strict=True))
    with pytest.raises(ValueError, match="nonlinearity_bound given twice"):
        Predecessor(dyn, U5, W, P)
    with pytest.raises(TypeError, match=r"Predecessor\(dynamics, U, W\)"):
        backward_reachable_tube(T, 3, dyn)
    with pytest.raises(TypeError, match="dynamics must be an AffineDynamics"):
        Predecessor(A5, U5)
