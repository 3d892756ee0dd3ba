"""system_from_stlpy and run_scenario: stlpy's dynamics, stlpy's robustness as the verdict."""

import math

import numpy as np
import pytest
from stlpy.systems import DoubleIntegrator, LinearSystem
from stlpy.systems import Unicycle as StlpyUnicycle

from hierstl.interop.stlpy import (
    BACKENDS,
    SCENARIOS,
    SETUPS,
    STRETCHED_T,
    ScenarioResult,
    run_scenario,
    stlpy_robustness,
    system_from_stlpy,
)
from hierstl.sets import Polytope

U5 = Polytope.box([-0.5, -0.5], [0.5, 0.5])


def test_double_integrator_matches_stlpy():
    sys = DoubleIntegrator(2)
    con = system_from_stlpy(sys, U5, 0.0, outputs=(0, 1))
    rng = np.random.default_rng(0)
    x, u = rng.normal(size=(20, 4)), rng.normal(size=(20, 2))
    expect = np.array([sys.f(xi, ui) for xi, ui in zip(x, u, strict=True)])
    np.testing.assert_allclose(con.f(x, u, np.zeros((20, 4))), expect, atol=1e-14)
    np.testing.assert_array_equal(con.h(x), x[:, :2])
    assert system_from_stlpy(sys, U5, 0.01).n_y == 4  # default: every row with D = 0
    assert con.w_bar == 0.0


def test_system_errors():
    sys = DoubleIntegrator(2)
    with pytest.raises(ValueError, match=r"read the input \(D ≠ 0\)"):
        system_from_stlpy(sys, U5, 0.0, outputs=(0, 4))
    with pytest.raises(ValueError, match="U is required"):
        system_from_stlpy(sys)
    with pytest.raises(ValueError, match="finite and >= 0"):
        system_from_stlpy(sys, U5, -1.0)
    with pytest.raises(ValueError, match="unsupported stlpy system"):
        system_from_stlpy(object(), U5)
    lin = LinearSystem(np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    assert system_from_stlpy(lin, U5, 0.1).n_x == 2


def test_unicycle_matches_stlpy():
    sys = StlpyUnicycle(0.1)
    U = Polytope.box([-10, -5], [10, 5])
    con = system_from_stlpy(sys, U, 0.0, lookahead=0.35)
    rng = np.random.default_rng(1)
    x, u = rng.normal(size=(10, 3)), rng.normal(size=(10, 2))
    expect = np.array([sys.f(xi, ui) for xi, ui in zip(x, u, strict=True)])
    np.testing.assert_allclose(con.f(x, u, np.zeros((10, 3))), expect, atol=1e-14)
    np.testing.assert_allclose(con.h(x), x[:, :2] + 0.35 * np.c_[np.cos(x[:, 2]),
                                                                np.sin(x[:, 2])])


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="unknown scenario 'nope'; known: reach_avoid"):
        run_scenario("nope")
    with pytest.raises(ValueError, match="unknown backend 'gurobi'; known: ttlt, milp"):
        run_scenario("reach_avoid", backend="gurobi")
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['horizon'\]"):
        run_scenario("reach_avoid", horizon=3)
    with pytest.raises(ValueError, match="w_bar must be finite and >= 0"):
        run_scenario("reach_avoid", w_bar=-0.1)
    with pytest.raises(ValueError, match="n_runs must be an int >= 1"):
        run_scenario("reach_avoid", n_runs=0)


def _check_result(res: ScenarioResult, spec_T: int):
    B = res.n_runs
    assert res.x.shape[:2] == (B, spec_T + 1) and res.u.shape[:2] == (B, spec_T)
    row = res.row()
    assert set(row) == {"scenario", "backend", "seed", "w_bar", "eps", "n_runs", "success",
                        "success_rate", "worst_robustness", "construct_seconds",
                        "online_seconds", "total_seconds", "robustness_rate",
                        "seconds_per_step", "status", "message"}
    assert all(isinstance(v, str | int | float | bool) for v in row.values())


def _oracle(name, res):
    setup = SETUPS[name]
    bench = setup.make(res.T)
    return stlpy_robustness(bench.GetSpecification(), bench.GetSystem(), res.x, res.u)


def test_reach_avoid_hierarchy_satisfies_by_stlpy_robustness():
    res = run_scenario("reach_avoid", n_runs=20, seed=3, T=STRETCHED_T["reach_avoid"],
                       disturbances="extreme")
    _check_result(res, STRETCHED_T["reach_avoid"])
    assert res.status == "ok" and res.success and res.success_rate == 1.0
    np.testing.assert_array_equal(res.robustness, _oracle("reach_avoid", res))
    assert np.all(res.robustness >= 0) and 0 < res.eps < 0.5
    # stlpy's own velocity bound |v| <= 1 of the example script is kept too
    assert np.max(np.abs(res.x[..., 2:])) <= 1.0


def test_reach_avoid_at_stlpys_horizon_names_the_tube():
    res = run_scenario("reach_avoid", n_runs=5)
    assert res.T == 10 and res.status == "infeasible" and not res.success
    assert "F[0,10]" in res.message and res.n_runs == 0 and math.isnan(res.worst_robustness)


def test_deterministic_setting_w_bar_zero():
    res = run_scenario("reach_avoid", n_runs=3, w_bar=0.0, T=STRETCHED_T["reach_avoid"])
    assert res.success and res.w_bar == 0.0
    assert np.allclose(res.x[0], res.x[1])  # W = {0}: every run is the same


def test_no_design_when_the_abstraction_is_too_fast():
    res = run_scenario("reach_avoid", n_runs=2, speed=5.0)
    assert res.status == "no design" and "reduce the speed" in res.message


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_once_through_the_hierarchy(name):
    res = run_scenario(name, n_runs=3, T=STRETCHED_T[name])
    _check_result(res, STRETCHED_T[name])
    if res.n_runs:
        np.testing.assert_array_equal(res.robustness, _oracle(name, res))
        # never a silent wrong answer: "ok" only when stlpy agrees
        assert (res.status == "ok") == res.success
    else:
        assert res.status in ("infeasible", "not supported", "no design") and res.message
    if name not in ("stepping_stones",):
        assert res.success, res.message
    if name == "stepping_stones":  # the gaps between stones: see the book
        assert res.status == "infeasible"


@pytest.mark.parametrize("name", [n for n in SCENARIOS if n != "random_multitarget"])
def test_at_stlpys_horizon_never_a_violated_guarantee(name):
    """Whatever the hierarchy cannot do, it must say so before running: a run it starts
    satisfies the spec (Theorem 4.2), so "violated" would be a soundness bug."""
    res = run_scenario(name, n_runs=3)
    assert res.T == SETUPS[name].T
    assert res.status in ("ok", "infeasible", "not supported", "no design"), res.message
    assert res.success == (res.status == "ok")


def test_largest_w_bar_says_why_when_even_zero_fails():
    from hierstl.interop.stlpy import largest_w_bar

    w, why = largest_w_bar("reach_avoid")
    assert w is None and why.startswith("infeasible")


def test_milp_backend_on_reach_avoid():
    res = run_scenario("reach_avoid", n_runs=5, backend="milp", T=STRETCHED_T["reach_avoid"])
    assert res.success, res.message
    np.testing.assert_array_equal(res.robustness, _oracle("reach_avoid", res))


def test_gradient_backend_reports_its_input_bounds():
    res = run_scenario("reach_avoid", n_runs=4, backend="gradient")
    _check_result(res, 10)
    np.testing.assert_array_equal(res.robustness, _oracle("reach_avoid", res))
    assert res.success == (res.status == "ok")
    if not np.all(res.inputs_in_U):
        assert res.status == "inputs outside U" and not res.success


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("backend", [b for b in BACKENDS if b != "ttlt"])
def test_every_scenario_every_backend(name, backend):
    kw = {"T": STRETCHED_T[name]} if backend != "gradient" else {}
    res = run_scenario(name, n_runs=3, backend=backend, milp_time_limit=20.0, direct_cap=20.0,
                       **kw)
    if res.n_runs:
        np.testing.assert_array_equal(res.robustness, _oracle(name, res))
        assert (res.status == "ok") == res.success
    else:
        assert res.message


def test_scenario_seed_regenerates_the_random_benchmarks():
    a = SETUPS["random_multitarget"].make(25)
    b = SETUPS["random_multitarget"].make(25, 3)
    assert a.targets != b.targets and a.targets == SETUPS["random_multitarget"].make(25).targets
    state = np.random.get_state()  # noqa: NPY002 - stlpy's generator must be left as found
    SETUPS["stepping_stones"].make(15, 4)
    assert np.array_equal(np.random.get_state()[1], state[1])  # noqa: NPY002
    res = run_scenario("stepping_stones", n_runs=2, scenario_seed=4)
    assert res.status in ("ok", "infeasible"), res.message
    with pytest.raises(ValueError, match="reach_avoid is not randomly generated"):
        run_scenario("reach_avoid", n_runs=2, scenario_seed=1)
    with pytest.raises(ValueError, match="scenario_seed must be an int >= 0"):
        run_scenario("random_multitarget", n_runs=2, backend="gradient", scenario_seed=-1)


# ----------------------------------------------------------------------------------------------
# the interop's own structure
# ----------------------------------------------------------------------------------------------
def test_the_public_namespace_is_all():
    """``from hierstl.interop.stlpy import *`` and ``dir()`` show the same names (no ``np``)."""
    from hierstl.interop import stlpy as mod

    public = {n for n in dir(mod) if not n.startswith("_")}
    assert public == set(mod.__all__)


def test_a_users_problem_carries_its_spec_and_system():
    """No stand-in benchmark object: the setup holds stlpy's own spec and system."""
    from hierstl.errors import StlpySolverError
    from hierstl.interop._stlpy_scenarios import custom_setup

    bench = SETUPS["reach_avoid"].make(12)
    spec, sys = bench.GetSpecification(), bench.GetSystem()
    setup = custom_setup(spec, sys, (1.0, 2, 0, 0), 12, {
        "u_min": (-0.5, -0.5), "u_max": (0.5, 0.5), "x_min": (0, 0, -1, -1),
        "x_max": (10, 10, 1, 1)})
    assert setup.make is None and setup.instance(12) == (spec, sys)
    with pytest.raises(StlpySolverError, match="T = 13 differs from your problem's T = 12"):
        setup.instance(13)
    with pytest.raises(ValueError, match="scenario_seed"):
        setup.instance(12, 3)


def test_no_design_is_raised_not_returned():
    from hierstl.errors import NoDesignError, StlpySolverError
    from hierstl.interop._stlpy_backends import problem

    with pytest.raises(NoDesignError, match="reduce the speed") as info:
        problem(SETUPS["reach_avoid"], 0.01, {"speed": 5.0})
    assert isinstance(info.value, StlpySolverError) and info.value.seconds >= 0
