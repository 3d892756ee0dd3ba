"""HierarchicalSolver and HighsMICPSolver: stlpy's solver interface, a user's own instances,
stlpy's robustness as the verdict, bad input refused by name."""

import textwrap

import numpy as np
import pytest
from stlpy.benchmarks import RandomMultitarget, ReachAvoid
from stlpy.STL import LinearPredicate, NonlinearPredicate
from stlpy.systems import DoubleIntegrator, LinearSystem, Unicycle

from hierstl.errors import HierstlError, StlpySolverError
from hierstl.interop import stlpy as interop
from hierstl.interop.stlpy import (
    OPTIONS,
    HierarchicalSolver,
    HighsMICPSolver,
    run_scenario,
    stlpy_robustness,
)

U_MIN, U_MAX = np.array([-0.5, -0.5]), np.array([0.5, 0.5])
X_MIN, X_MAX = np.array([0.0, 0.0, -1.0, -1.0]), np.array([10.0, 10.0, 1.0, 1.0])

# stlpy's examples/multitarget.py with GurobiMICPSolver, on an instance of the user's own
SCRIPT = textwrap.dedent("""
    import numpy as np
    from stlpy.benchmarks import RandomMultitarget
    from stlpy.solvers import *
    {import_line}

    T = {T}
    scenario = RandomMultitarget(1, 2, 2, T, seed={seed})
    spec = scenario.GetSpecification()
    sys = scenario.GetSystem()
    Q = 1e-1*np.diag([0,0,1,1])   # just penalize high velocities
    R = 1e-1*np.eye(2)
    x0 = np.array([5.0,2.0,0,0])
    solver = GurobiMICPSolver(spec, sys, x0, T, robustness_cost=True)
    u_min = np.array([-0.5,-0.5])
    u_max = np.array([0.5, 0.5])
    x_min = np.array([0.0, 0.0, -1.0, -1.0])
    x_max = np.array([10.0, 10.0, 1.0, 1.0])
    solver.AddControlBounds(u_min, u_max)
    solver.AddStateBounds(x_min, x_max)
    solver.AddQuadraticCost(0.01*Q,0.01*R)
    x, u, rho, solve_time = solver.Solve()
""")


def _script(solver_line: str, import_line: str, T: int, seed: int) -> dict:
    src = SCRIPT.format(T=T, seed=seed, import_line=import_line)
    old = "solver = GurobiMICPSolver(spec, sys, x0, T, robustness_cost=True)"
    assert old in src
    ns: dict = {}
    exec(src.replace(old, solver_line), ns)  # the user's script, one line changed
    return ns


def _check_trajectory(ns: dict):
    """stlpy's shapes, stlpy's dynamics, stlpy's robustness, u within the bounds."""
    x, u, rho, sys, spec, T = ns["x"], ns["u"], ns["rho"], ns["sys"], ns["spec"], ns["T"]
    assert x.shape == (4, T + 1) and u.shape == (2, T + 1)
    np.testing.assert_allclose(x[:, 1:], sys.A @ x[:, :-1] + sys.B @ u[:, :-1], atol=1e-7)
    np.testing.assert_allclose(x[:, 0], ns["x0"])
    assert np.all(u >= ns["u_min"][:, None] - 1e-7) and np.all(u <= ns["u_max"][:, None] + 1e-7)
    y = sys.C @ x + sys.D @ u
    assert rho == pytest.approx(float(spec.robustness(y, 0)[0]), abs=1e-9)
    assert rho >= -1e-7


@pytest.mark.parametrize("seed", [1, 3])
def test_gurobi_script_runs_with_the_hierarchy(seed):
    ns = _script("solver = HierarchicalSolver(spec, sys, x0, T, robustness_cost=True)",
                 "from hierstl.interop.stlpy import HierarchicalSolver", 40, seed)
    assert ns["x"] is not None, ns["solver"].status
    _check_trajectory(ns)
    assert "AddQuadraticCost" in ns["solver"].ignored
    runs = ns["solver"].run_closed_loop(n_runs=5, w_bar=0.01, seed=seed)
    assert runs.x.shape == (5, 41, 4) and runs.success, runs.message
    bench = RandomMultitarget(1, 2, 2, 40, seed=seed)
    np.testing.assert_array_equal(runs.robustness, stlpy_robustness(
        bench.GetSpecification(), bench.GetSystem(), runs.x, runs.u))


@pytest.mark.parametrize("seed", [1, 3])
def test_gurobi_script_runs_with_highs(seed):
    ns = _script("solver = HighsMICPSolver(spec, sys, x0, T, robustness_cost=True, "
                 "time_limit=3)", "from hierstl.interop.stlpy import HighsMICPSolver", 25, seed)
    assert ns["x"] is not None, ns["solver"].status
    _check_trajectory(ns)
    assert ns["solver"].second_stage.startswith("QP with the MILP's binaries fixed")


def test_an_instance_both_refuse_is_refused_by_both():
    """Seed 2 puts x0 where the spec cannot hold: HiGHS proves it, the tree's root excludes z0."""
    hier = _script("solver = HierarchicalSolver(spec, sys, x0, T)",
                   "from hierstl.interop.stlpy import HierarchicalSolver", 40, 2)
    micp = _script("solver = HighsMICPSolver(spec, sys, x0, T, time_limit=3)",
                   "from hierstl.interop.stlpy import HighsMICPSolver", 40, 2)
    assert hier["x"] is None and hier["rho"] == -np.inf and "infeasible" in hier["solver"].status
    assert micp["x"] is None and micp["solver"].status == "Infeasible"


def _custom_reach_avoid(T=40):
    return ReachAvoid((2, 3, 7, 8), (3, 6, 2, 6), T)  # a geometry of the user's own


def test_custom_reach_avoid_micp_is_optimal():
    """The goal box has half-width 0.5, so the maximal robustness is 0.5 (reached at T = 10)."""
    sc = ReachAvoid((2, 3, 7, 8), (3, 6, 2, 6), 14)
    s = HighsMICPSolver(sc.GetSpecification(), sc.GetSystem(), np.array([1.0, 1, 0, 0]), 14,
                        time_limit=20)
    s.AddControlBounds(U_MIN, U_MAX)
    s.AddStateBounds(X_MIN, X_MAX)
    x, u, rho, t = s.Solve()
    assert s.status == "Optimal" and s.micp_rho == pytest.approx(0.5, abs=2e-6)  # the margin
    assert rho == pytest.approx(0.5, abs=1e-6) and t > 0


def test_custom_reach_avoid_hierarchy_closed_loop():
    sc = _custom_reach_avoid()
    s = HierarchicalSolver(sc.GetSpecification(), sc.GetSystem(), np.array([1.0, 1, 0, 0]), 40,
                           w_bar=0.01)
    s.AddControlBounds(U_MIN, U_MAX)
    s.AddStateBounds(X_MIN, X_MAX)
    x, u, rho, _ = s.Solve()
    assert x is not None and rho > 0, s.status
    runs = s.run_closed_loop(n_runs=8, seed=4, disturbances="extreme")
    assert runs.success and runs.n_runs == 8 and np.all(runs.inputs_in_U)
    # the same through run_scenario with the benchmark object itself
    res = run_scenario(sc, n_runs=8, seed=4, disturbances="extreme", x0=(1.0, 1, 0, 0),
                       u_min=U_MIN, u_max=U_MAX, x_min=X_MIN, x_max=X_MAX)
    np.testing.assert_array_equal(res.x, runs.x)
    assert res.scenario == "ReachAvoid"


def test_replan_changes_only_bounds_and_keeps_the_past():
    sc = ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), 10)
    s = HighsMICPSolver(sc.GetSpecification(), sc.GetSystem(), np.array([1.0, 2, 0, 0]), 10)
    s.AddControlBounds(U_MIN, U_MAX)
    x, u, rho, _ = s.Solve()
    model = s._highs()
    past = x[:, :4] + np.array([[0.0], [0.0], [0.01], [-0.01]])
    past[:, 0] = x[:, 0]
    xr, ur, rr, _ = s.replan(past, u[:, :3])
    assert s._highs() is model  # never rebuilt
    np.testing.assert_allclose(xr[:, :4], past, atol=1e-9)
    np.testing.assert_allclose(ur[:, :3], u[:, :3], atol=1e-9)
    # the future obeys the dynamics from the realized state
    np.testing.assert_allclose(xr[:, 4:], (sc.GetSystem().A @ xr[:, 3:-1]
                                           + sc.GetSystem().B @ ur[:, 3:-1]), atol=1e-7)
    assert rr >= 0
    s.replan(x[:, :1], u[:, :0])  # back to the start: the past fixings are undone
    assert s.status == "Optimal" and s.micp_rho == pytest.approx(0.5, abs=2e-6)  # the margin


@pytest.mark.parametrize("backend", ["micp", "micp_mpc"])
def test_micp_backends_score_by_stlpy(backend):
    res = run_scenario("reach_avoid", n_runs=4, seed=1, backend=backend, w_bar=0.01)
    assert res.x.shape == (4, 11, 4) and res.status in ("ok", "violated"), res.message
    bench = interop.SETUPS["reach_avoid"].make(10)
    np.testing.assert_array_equal(res.robustness, stlpy_robustness(
        bench.GetSpecification(), bench.GetSystem(), res.x, res.u))
    assert (res.status == "ok") == res.success
    if backend == "micp_mpc":
        assert np.isfinite(res.seconds_per_step) and "re-plans" in res.message


def test_micp_refuses_the_unicycle_by_name():
    res = run_scenario("nonlinear_reach_avoid", n_runs=2, backend="micp")
    assert res.status == "not supported" and "LinearSystem" in res.message


def test_gradient_in_stlpys_setting_needs_w_bar_zero():
    with pytest.raises(ValueError, match="stlpy's own setting, w_bar = 0"):
        run_scenario("reach_avoid", n_runs=2, backend="gradient_stlpy", w_bar=0.01)


def test_options_are_public_and_complete():
    assert isinstance(OPTIONS, frozenset)
    assert {"T", "speed", "micp_time_limit", "mpc_cap", "x0", "spec"} <= OPTIONS
    with pytest.raises(TypeError, match="unknown option"):
        run_scenario("reach_avoid", n_runs=1, nope=1)


# ----------------------------------------------------------------------------------------------
# bad input
# ----------------------------------------------------------------------------------------------
def _ra(T=10):
    sc = ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)
    return sc.GetSpecification(), sc.GetSystem()


@pytest.mark.parametrize("cls", [HierarchicalSolver, HighsMICPSolver])
def test_bad_arguments_are_named(cls):
    spec, sys = _ra()
    x0 = np.array([1.0, 2, 0, 0])
    with pytest.raises(StlpySolverError, match=r"argument T: expected a positive integer, got 0 "
                                               r"\(the number of steps\)"):
        cls(spec, sys, x0, 0)
    with pytest.raises(StlpySolverError, match=r"argument x0 must have shape \(4,\), got shape "
                                               r"\(3,\) \(the system has n = 4 states"):
        cls(spec, sys, np.zeros(3), 10)
    with pytest.raises(StlpySolverError, match=r"argument x0: non-finite value .* at index \(1,\)"):
        cls(spec, sys, np.array([1.0, np.nan, 0, 0]), 10)
    with pytest.raises(TypeError, match="argument x0: expected a numeric array"):
        cls(spec, sys, "origin", 10)
    assert cls(spec, sys, x0[:, None], 10).x0.shape == (4,)  # stlpy's (n, 1) column
    nl = NonlinearPredicate(lambda y: 1.0 - y[0] ** 2, 6, name="parabola").eventually(0, 10)
    with pytest.raises(StlpySolverError, match="non-linear predicate parabola"):
        cls(nl, sys, x0, 10)
    s = cls(spec, sys, x0, 10)
    with pytest.raises(StlpySolverError, match=r"the bounds exclude x0: x0\[0\] = 1"):
        s.AddStateBounds(np.array([2.0, 0, -1, -1]), X_MAX)
    with pytest.raises(StlpySolverError, match=r"u_min\[1\] = 1 > u_max\[1\]"):
        s.AddControlBounds(np.array([0.0, 1.0]), np.array([0.5, 0.5]))
    with pytest.raises(StlpySolverError, match=r"AddQuadraticCost: Q must have 4 rows, got shape "
                                               r"\(3, 3\)"):
        s.AddQuadraticCost(np.eye(3), np.eye(2))
    with pytest.raises(StlpySolverError, match="AddQuadraticCost: R must be symmetric"):
        s.AddQuadraticCost(np.eye(4), np.array([[1.0, 1.0], [0.0, 1.0]]))
    with pytest.raises(StlpySolverError, match="AddQuadraticCost: R must be positive semidef"):
        s.AddQuadraticCost(np.eye(4), -np.eye(2))
    assert issubclass(StlpySolverError, HierstlError) and issubclass(StlpySolverError, ValueError)


def test_hierarchy_says_which_systems_it_takes():
    from hierstl.errors import NotStabilizableError

    spec, _ = _ra()
    x0 = np.array([1.0, 2, 0, 0])
    other = LinearSystem(np.eye(4), np.eye(4)[:, :2], np.eye(6)[:, :4], np.zeros((6, 2)))
    with pytest.raises(NotStabilizableError, match="not stabilizable.*HighsMICPSolver"):
        HierarchicalSolver(spec, other, x0, 10)
    with pytest.raises(StlpySolverError, match="argument sys must be an stlpy LinearSystem"):
        HighsMICPSolver(spec, Unicycle(0.1), np.zeros(3), 10)
    s = HierarchicalSolver(spec, DoubleIntegrator(2), x0, 10, verbose=False)
    with pytest.raises(StlpySolverError, match="rho_min = 0.1 > 0 is not supported"):
        s.AddRobustnessConstraint(0.1)
    x, _, rho, _ = s.Solve()  # no bounds: stlpy's solvers plan without them too
    assert x is not None and rho >= 0 and s.design.abstraction == "same dimension"


def test_run_scenario_with_an_object_names_what_is_missing():
    sc = _custom_reach_avoid()
    with pytest.raises(StlpySolverError, match="x0= is required"):
        run_scenario(sc, n_runs=1)
    with pytest.raises(StlpySolverError, match="u_min, u_max, x_min, x_max required"):
        run_scenario(sc, n_runs=1, x0=(1.0, 1, 0, 0))
    with pytest.raises(ValueError, match="keeps its example script's values"):
        run_scenario("reach_avoid", n_runs=1, x0=(1.0, 1, 0, 0))
    with pytest.raises(StlpySolverError, match="scenario=None needs spec= and sys="):
        run_scenario(None, n_runs=1)
    with pytest.raises(StlpySolverError, match="the bounds exclude x0"):
        run_scenario(sc, n_runs=1, x0=(1.0, 1, 0, 0), u_min=U_MIN, u_max=U_MAX,
                     x_min=(2, 0, -1, -1), x_max=X_MAX)


# ----------------------------------------------------------------------------------------------
# the chapter's table
# ----------------------------------------------------------------------------------------------
def _row(backend, **kw):
    base = {"scenario": "reach_avoid", "T": 10, "w_bar": 0.01, "backend": backend, "n_runs": 100,
            "success": True, "success_rate": 1.0, "robustness_rate": 1.0,
            "worst_robustness": 0.25, "construct_seconds": 0.5, "seconds_per_step": 1e-4,
            "status": "ok", "message": ""}
    return {**base, **kw}


def test_table_frames_never_show_nan():
    doc = {"columns": ["hierarchy", "ttlt", "micp", "micp_mpc", "gradient_stlpy"], "rows": [
        _row("hierarchy"),
        _row("ttlt", n_runs=0, success=False, success_rate=0.0, worst_robustness=float("nan"),
             seconds_per_step=float("nan"), status="infeasible"),
        _row("micp"),
        _row("micp_mpc", n_runs=3, status="timeout"),
        _row("gradient_stlpy", status="not applicable", n_runs=None),
    ]}
    frames = interop.table_frames(doc)
    cells = [str(v) for f in frames.values() for v in f.to_numpy().ravel()]
    assert not any("nan" in c.lower() for c in cells)
    s = frames["success"].iloc[0]
    assert s["hierarchy (tTLT)"] == "— (infeasible)" and s["full MICP open loop"] == "1.00"
    assert s["HierarchicalSolver (abstraction chosen)"] == "1.00"
    assert s["full MICP re-planned"] == "1.00 (3 runs‡)"
    assert s["gradient (stlpy's setting)"] == "— (n/a)"
    assert frames["seconds"].iloc[0]["full MICP open loop"] == "0.5 / 0.1"
    summary = interop.table_summary(doc)
    assert summary["cells"] == 1 and summary["solved"]["micp"] == 1
    assert summary["solved"]["ttlt"] == 0 and summary["solved"]["micp_mpc"] == 0


@pytest.mark.parametrize("d", [1, 3])
def test_double_integrators_of_any_dimension(d):
    sys = DoubleIntegrator(d)
    spec = None
    for i in range(d):  # the box [3, 4]^d of the positions, reached within 30 steps
        a = np.zeros(sys.p)
        a[i] = 1.0
        side = LinearPredicate(a, 3.0) & LinearPredicate(-a, -4.0)
        spec = side if spec is None else spec & side
    spec = spec.eventually(0, 30)
    x0 = np.r_[np.ones(d), np.zeros(d)]
    s = HierarchicalSolver(spec, sys, x0, 30, w_bar=0.01)
    s.AddControlBounds(-0.5 * np.ones(d), 0.5 * np.ones(d))
    s.AddStateBounds(np.r_[np.zeros(d), -np.ones(d)], np.r_[10 * np.ones(d), np.ones(d)])
    x, u, rho, _ = s.Solve()
    assert x.shape == (2 * d, 31) and u.shape == (d, 31) and rho > 0, s.status
    runs = s.run_closed_loop(n_runs=5, seed=2, disturbances="extreme")
    assert runs.success, runs.message


def test_unicycle_through_the_hierarchical_solver():
    from stlpy.benchmarks import NonlinearReachAvoid

    sc = NonlinearReachAvoid((7.5, 8.5), 0.75, (3.5, 5), 1.5, 90)
    s = HierarchicalSolver(sc.GetSpecification(), sc.GetSystem(), np.array([1.0, 2, 0]), 90,
                           w_bar=0.01)
    s.AddControlBounds(np.array([-10.0, -5]), np.array([10.0, 5]))
    s.AddStateBounds(np.array([0.0, 0, -2 * np.pi]), np.array([10.0, 10, 2 * np.pi]))
    x, u, rho, _ = s.Solve()
    assert x.shape == (3, 91) and rho > 0, s.status
    y = np.asarray([sc.GetSystem().g(x[:, t], u[:, t]) for t in range(91)]).T
    assert rho == pytest.approx(float(sc.GetSpecification().robustness(y, 0)[0]))
