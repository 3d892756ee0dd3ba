"""Tests of the MILP synthesis backend (hierstl.milp) against the robust-semantics oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.errors import MilpError, MilpInfeasibleError, UnboundedFormulaError
from hierstl.milp import MilpController, StlMilp, milp_initialize
from hierstl.sets import Approximation, Ball, Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    CallableFunction,
    Eventually,
    Interval,
    NormBallFunction,
    Or,
    RegionFunction,
    Release,
    Until,
)
from hierstl.systems import AbstractSystem

BOX = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])


def region(lo, hi, name):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return RegionFunction(BOX, np.array([hi[0], -lo[0], hi[1], -lo[1]]), name=name)


def single_integrator(period=0.5, vmax=1.0):
    dyn = AffineDynamics(np.eye(2), period * np.eye(2))
    return AbstractSystem.from_affine(dyn, Polytope.box([-vmax, -vmax], [vmax, vmax]), period)


def double_axis_system():
    """A 2-D abstract system with drift and coupling (not a pure integrator)."""
    dyn = AffineDynamics(np.array([[1.0, 0.1], [0.0, 1.0]]), np.array([[0.5, 0.0], [0.1, 0.5]]),
                         c=np.array([0.05, 0.0]))
    U = Polytope.from_vertices([[-1, -1], [1, -1], [1.2, 0.5], [0, 1.3], [-1, 0.8]])
    return AbstractSystem.from_affine(dyn, U, 1.0)


S = region([4, 4], [5, 5], "S")
O = region([1.5, 1.5], [2.5, 2.5], "O")
REACH_AVOID = And((Eventually(Atom(S), Interval(0, 7)), Always(Atom(O, negated=True),
                                                                Interval(0, 7))))


# -- satisfaction and robustness against the oracle --------------------------------------------
@settings(max_examples=12)
@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(3.0, 4.5), st.floats(3.0, 4.5))
def test_plan_satisfies_and_reports_oracle_robustness(x0, y0, sx, sy):
    target = region([sx, sy], [sx + 1, sy + 1], "S")
    f = And((Eventually(Atom(target), Interval(0, 7)), Always(Atom(O, negated=True),
                                                              Interval(0, 7))))
    prog = StlMilp(single_integrator(), f)
    plan = prog.solve([x0, y0], raise_if_unsatisfied=False)
    assert plan.robustness == pytest.approx(float(f.robustness(plan.q, plan.times)[0]), abs=0)
    assert plan.milp_robustness == pytest.approx(plan.robustness, abs=1e-6)
    assert plan.dual_bound >= plan.milp_robustness - 1e-6
    if plan.robustness > 1e-9:
        assert plan.satisfied
    # inputs really in U' and the trajectory really follows the dynamics
    assert np.all(np.abs(plan.v) <= 1.0 + 1e-9)
    np.testing.assert_allclose(plan.z[1:], plan.z[:-1] + 0.5 * plan.v, atol=1e-7)


def test_feasibility_objective_satisfies_with_least_input():
    sys = single_integrator()
    robust = StlMilp(sys, REACH_AVOID).solve([0, 0])
    feas = StlMilp(sys, REACH_AVOID, objective="feasibility").solve([0, 0])
    assert feas.satisfied and feas.robustness >= 1e-6 - 1e-8
    assert feas.milp_robustness <= feas.robustness + 1e-7
    # S ⊆ {x, y ≥ 4} from (0, 0): each axis needs ≥ 4 of displacement = 8 units of v (τ = 0.5)
    assert np.abs(feas.v).sum() == pytest.approx(16.0, abs=1e-4)
    assert np.abs(feas.v).sum() <= np.abs(robust.v).sum() + 1e-6


def test_polytopic_input_set_and_drift():
    sys = double_axis_system()
    f = And((Eventually(Atom(S), Interval(0, 10)),
             Always(Atom(AffineFunction([0.0, 1.0], 1.0)), Interval(0, 10))))  # y2 ≥ −1
    plan = StlMilp(sys, f).solve([0.0, 0.0])
    assert plan.satisfied
    assert plan.milp_robustness == pytest.approx(plan.robustness, abs=1e-6)
    U = sys.V
    assert np.all(U.contains(plan.v) | (np.max(plan.v @ U.A.T - U.b, axis=1) < 1e-7))
    A, B, c = sys.affine.A, sys.affine.B, sys.affine.c
    np.testing.assert_allclose(plan.z[1:], plan.z[:-1] @ A.T + plan.v @ B.T + c, atol=1e-7)


# -- every operator, on fixed trajectories: MILP optimum == robustness ---------------------------
def _atoms():
    return st.builds(
        lambda a1, a2, b, neg: Atom(AffineFunction([a1, a2], b), negated=neg),
        st.floats(-1, 1), st.floats(-1, 1), st.floats(-2, 2), st.booleans(),
    ) | st.builds(
        lambda x, y, neg: Atom(region([x, y], [x + 1.5, y + 1.5], "R"), negated=neg),
        st.floats(-2, 1), st.floats(-2, 1), st.booleans(),
    )


def _intervals():
    return st.tuples(st.integers(0, 2), st.integers(0, 2)).map(lambda t: Interval(t[0],
                                                                                  t[0] + t[1]))


def _formulas():
    return st.recursive(
        _atoms(),
        lambda kids: st.one_of(
            st.lists(kids, min_size=2, max_size=3).map(lambda c: And(tuple(c))),
            st.lists(kids, min_size=2, max_size=3).map(lambda c: Or(tuple(c))),
            st.builds(Eventually, kids, _intervals()),
            st.builds(Always, kids, _intervals()),
            st.builds(Until, kids, kids, _intervals()),
            st.builds(Release, kids, kids, _intervals()),
        ),
        max_leaves=5,
    )


@settings(max_examples=40)
@given(_formulas(), st.integers(0, 10_000))
def test_encoding_of_every_operator_matches_robustness(f, seed):
    """With the whole trajectory fixed, the optimum of r_root is exactly ρ^φ(q, 0)."""
    sys = single_integrator(period=1.0)
    prog = StlMilp(sys, f, initial_set=Polytope.box([-3, -3], [3, 3]), implied_constraints=False)
    rng = np.random.default_rng(seed)
    N = prog.N
    z = np.cumsum(np.vstack([rng.uniform(-2, 2, (1, 2)), rng.uniform(-1, 1, (N, 2))]), axis=0)
    plan = prog.solve(None, history=z, raise_if_unsatisfied=False)
    expected = float(f.robustness(z, np.arange(N + 1.0))[0])
    np.testing.assert_allclose(plan.z, z)
    if math.isinf(expected):
        assert math.isinf(plan.milp_robustness) and plan.milp_robustness == expected
    else:
        assert plan.milp_robustness == pytest.approx(expected, abs=1e-6)
    assert plan.robustness == expected


def test_resolve_changes_bounds_only_and_matches_fresh_build():
    sys = single_integrator()
    prog = StlMilp(sys, REACH_AVOID, initial_set=Polytope.box([-1, -1], [1, 1]))
    model = prog._model
    for z0 in ([0.0, 0.0], [1.0, -1.0], [-0.5, 0.7]):
        reused = prog.solve(z0)
        fresh = StlMilp(sys, REACH_AVOID).solve(z0)
        assert reused.milp_robustness == pytest.approx(fresh.milp_robustness, abs=1e-6)
    assert prog._model is model and prog.rebuilds == 0
    prog.solve([3.0, 0.0], raise_if_unsatisfied=False)  # outside initial_set: rebuild, say so
    assert prog.rebuilds == 1


# -- unbounded formulas and the terminal hold ---------------------------------------------------
def test_unbounded_formula_is_refused_naming_the_subformula():
    safe = Always(Atom(O, negated=True), Interval(0, math.inf))
    f = And((Eventually(Atom(S), Interval(0, 7)), safe))
    with pytest.raises(UnboundedFormulaError, match=r"G\[0,inf\)"):
        StlMilp(single_integrator(), f)


def test_terminal_hold_plans_for_the_infinite_trajectory():
    X = region([-1, -1], [6, 6], "X")
    safe = Always(And((Atom(X), Atom(O, negated=True))), Interval(0, math.inf))
    f = And((safe, Eventually(Always(Atom(S), Interval(0, 1)), Interval(0, 7))))
    prog = StlMilp(single_integrator(), f, terminal="hold")
    plan = prog.solve([0.0, 0.0])
    assert plan.hold_input is not None and np.allclose(plan.hold_input, 0.0, atol=1e-7)
    # independent check on a long simulated run with the plan, then the held input
    sys = single_integrator()
    T = plan.horizon_steps + 60
    v = np.array([plan.input_at(k) for k in range(T)])
    traj = sys.simulate(np.array([0.0, 0.0]), T, v)
    rho_long = float(f.robustness(traj.q[0], traj.times)[0])
    assert rho_long == pytest.approx(plan.robustness, abs=1e-7)
    assert plan.milp_robustness == pytest.approx(plan.robustness, abs=1e-6)
    assert plan.satisfied and plan.robustness > 0


def test_terminal_hold_needs_an_equilibrium():
    # z⁺ = z + v + c with c = (2, 0) and |v| ≤ 1: no equilibrium exists
    dyn = AffineDynamics(np.eye(2), np.eye(2), c=np.array([2.0, 0.0]))
    sys = AbstractSystem.from_affine(dyn, Polytope.box([-1, -1], [1, 1]), 1.0)
    f = Always(Atom(AffineFunction([1.0, 0.0], 100.0)), Interval(0, math.inf))
    with pytest.raises(MilpInfeasibleError, match="infeasible") as err:
        StlMilp(sys, f, terminal="hold").solve([0.0, 0.0])
    assert err.value.reason == "certified"


# -- planted infeasibility ------------------------------------------------------------------------
@settings(max_examples=8)
@given(st.floats(0.1, 3.0), st.sampled_from([1.0, 2.5, 4.0]))
def test_unreachable_target_is_reported_infeasible(extra, window):
    """|v| ≤ 1, τ = 0.5: within [0, w] the state moves at most w per axis; the target starts
    w + extra away on the first axis."""
    far = region([window + extra, -1], [window + extra + 1, 1], "Far")
    f = Eventually(Atom(far), Interval(0, window))
    with pytest.raises(MilpInfeasibleError) as err:
        StlMilp(single_integrator(), f).solve([0.0, 0.0])
    e = err.value
    assert e.reason == "certified" and "F[0," in str(e) and "not satisfiable" in str(e)
    assert e.best_robustness == pytest.approx(-extra, abs=1e-6)
    assert e.dual_bound < 0
    # the same target one step further in time is reachable
    g = Eventually(Atom(far), Interval(0, window + 2 * extra + 0.5))
    assert StlMilp(single_integrator(), g).solve([0.0, 0.0]).satisfied


def test_feasibility_objective_reports_infeasible():
    far = region([10, -1], [11, 1], "Far")
    with pytest.raises(MilpInfeasibleError, match="infeasible") as err:
        StlMilp(single_integrator(), Eventually(Atom(far), Interval(0, 2)),
                objective="feasibility").solve([0.0, 0.0])
    assert err.value.reason == "certified"


# -- norm atoms: polygonal inner approximation --------------------------------------------------
def test_norm_ball_atoms_give_sound_lower_bounds():
    ball = NormBallFunction((4.5, 4.5), 0.8)
    f = And((Eventually(Atom(ball), Interval(0, 7)),
             Always(Atom(NormBallFunction((2.0, 2.0), 0.6), negated=True), Interval(0, 7))))
    prog = StlMilp(single_integrator(), f, norm_sides=16)
    plan = prog.solve([0.0, 0.0])
    assert prog.approximation is Approximation.INNER and plan.approximation is Approximation.INNER
    assert plan.satisfied
    assert plan.milp_robustness <= plan.robustness + 1e-7
    # gap bounded by (sec(π/n) − 1)·‖q − c‖ over the plan (the larger of the two atom kinds)
    dist = np.max(np.linalg.norm(plan.q - np.array([4.5, 4.5]), axis=1))
    assert plan.robustness - plan.milp_robustness <= (1 / math.cos(math.pi / 16) - 1) * max(
        dist, 8.0) + 1e-6


# -- controller ----------------------------------------------------------------------------------
def test_controller_follows_plan_and_replans_after_a_deviation():
    sys = single_integrator()
    prog = StlMilp(sys, REACH_AVOID, initial_set=Polytope.box([-1, -1], [1, 1]))
    ctrl = MilpController(prog)
    z = np.array([0.0, 0.0])
    qs = [z]
    for k in range(prog.N):
        v = ctrl(z, k)
        z = sys.step(z, v)
        if k == 3:
            z = z + np.array([0.3, -0.2])  # a planted deviation
        qs.append(z)
    assert ctrl.replans == 1
    q = np.array(qs)
    assert REACH_AVOID.satisfied(q, 0.5 * np.arange(len(q)))[0]
    with pytest.raises(MilpError, match="expected step"):
        ctrl(z, 2)


def test_milp_initialize_tightens():
    prog = milp_initialize(single_integrator(), REACH_AVOID, 0.2)
    plan = prog.solve([0.0, 0.0])
    assert plan.robustness == pytest.approx(0.5 - 0.2, abs=1e-6)
    assert REACH_AVOID.robustness(plan.q, plan.times)[0] >= 0.2 + plan.robustness - 1e-6


# -- bad input ---------------------------------------------------------------------------------
def test_bad_inputs_have_clear_errors():
    sys = single_integrator()
    with pytest.raises(MilpError, match="Ball.inner_polytope"):
        StlMilp(AbstractSystem.from_affine(AffineDynamics(np.eye(2), np.eye(2)),
                                           Ball([0.0, 0.0], 1.0), 1.0), REACH_AVOID)
    weird = Atom(CallableFunction(lambda y: y[..., 0], lipschitz=1.0, name="weird"))
    with pytest.raises(MilpError, match="neither affine nor polytopic"):
        StlMilp(sys, Eventually(weird, Interval(0, 2)))
    with pytest.raises(MilpError, match="n_y <= 2"):
        dyn = AffineDynamics(np.eye(3), np.eye(3))
        sys3 = AbstractSystem.from_affine(dyn, Polytope.box(-np.ones(3), np.ones(3)), 1.0)
        StlMilp(sys3, Eventually(Atom(NormBallFunction(None, 1.0)), Interval(0, 2)))
    with pytest.raises(MilpError, match="atom 'R3'.*needs exactly 3 output components"):
        StlMilp(sys, Eventually(Atom(RegionFunction(np.eye(3), np.ones(3), name="R3")),
                                Interval(0, 2)))
    with pytest.raises(MilpError, match="not in PNF"):
        StlMilp(sys, ~REACH_AVOID)
    with pytest.raises(MilpError, match="objective"):
        StlMilp(sys, REACH_AVOID, objective="fast")
    with pytest.raises(MilpError, match="linear abstract system"):
        StlMilp(object(), REACH_AVOID)
    prog = StlMilp(sys, REACH_AVOID)
    with pytest.raises(MilpError, match="z0"):
        prog.solve([0.0, 0.0, 0.0])
    with pytest.raises(MilpError, match="non-finite state at step 0"):
        prog.solve([np.nan, 0.0])
    with pytest.raises(MilpError, match="horizon_steps"):
        StlMilp(sys, REACH_AVOID, horizon_steps=3)


def test_infeasibility_names_the_culprit_conjunct_and_its_steps():
    sys = single_integrator()
    near = region([0.5, -0.5], [1.0, 0.5], "Near")
    far = region([10, -1], [11, 1], "Far")
    f = And((Eventually(Atom(near), Interval(0, 2)), Eventually(Atom(far), Interval(0, 3))))
    with pytest.raises(MilpInfeasibleError) as err:
        StlMilp(sys, f).solve([0.0, 0.0])
    msg = str(err.value)
    tail = msg.split("unsatisfiable alone:")[1]
    assert "F[0,3] Far" in tail and "k = 0…6" in tail and "Near" not in tail
    # two targets reachable one at a time but not both in the same window
    left, right = region([-2.2, -1], [-1.8, 1], "L"), region([1.8, -1], [2.2, 1], "R")
    g = And((Eventually(Atom(left), Interval(0, 2)), Eventually(Atom(right), Interval(0, 2))))
    with pytest.raises(MilpInfeasibleError, match="only their conjunction is not"):
        StlMilp(sys, g).solve([0.0, 0.0])


def test_a_system_without_a_sampling_period_is_refused_by_name():
    from types import SimpleNamespace

    from hierstl.stl import parse

    phi = parse("F[0,2] S", predicates={"S": Polytope.box([0.5, 0.5], [1, 1])})
    system = SimpleNamespace(affine=AffineDynamics(np.eye(2), 0.5 * np.eye(2)))
    with pytest.raises(MilpError, match="needs a uniform sampling period"):
        StlMilp(system, phi)
