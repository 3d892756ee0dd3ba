"""stlpy's solver semantics shared by the interop solvers (hierstl.interop._stlpy_checks), and
HighsMICPSolver following them: accumulating bounds, stlpy's options, verbose output, stlpy's
infeasible return, finite rho_min, T against the spec's horizon."""

import math

import numpy as np
import pytest
from stlpy.benchmarks import ReachAvoid
from stlpy.STL import LinearPredicate

from hierstl.errors import StlpySolverError
from hierstl.interop._stlpy_checks import (
    STLPY_OPTIONS,
    check_rho_min,
    check_spec_horizon,
    check_stlpy_options,
    intersect_bounds,
    no_solution,
    print_outcome,
    spec_horizon,
)
from hierstl.interop.stlpy import SETUPS, HighsMICPSolver

U_MIN, U_MAX = np.array([-0.5, -0.5]), np.array([0.5, 0.5])
X_MIN, X_MAX = np.array([0.0, 0.0, -1.0, -1.0]), np.array([10.0, 10.0, 1.0, 1.0])
X0 = np.array([1.0, 2.0, 0.0, 0.0])


def _ra(T=10):
    sc = ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)
    return sc.GetSpecification(), sc.GetSystem()


def _micp(T=10, **kw):
    spec, sys = _ra(T)
    kw.setdefault("verbose", False)
    return HighsMICPSolver(spec, sys, X0, T, time_limit=20, **kw)


# ----------------------------------------------------------------------------------------------
# the shared functions
# ----------------------------------------------------------------------------------------------
def test_bounds_intersect_and_name_an_empty_intersection():
    lo, hi = intersect_bounds(None, [-1, -2], [1, 2], 2, "u", "S")
    lo, hi = intersect_bounds((lo, hi), [-3, -1], [0.5, 3], 2, "u", "S")
    np.testing.assert_array_equal(lo, [-1, -1])
    np.testing.assert_array_equal(hi, [0.5, 2])
    with pytest.raises(StlpySolverError, match=r"S.AddControlBounds: bounds accumulate .*u\[1\] "
                                               r"in \[3, 4\] and in the earlier \[-1, 2\]"):
        intersect_bounds((lo, hi), [-1, 3], [1, 4], 2, "u", "S")
    with pytest.raises(StlpySolverError, match=r"the bounds exclude x0: x0\[0\] = 0.2"):
        intersect_bounds((np.zeros(1), np.ones(1)), [0.5], [1.0], 1, "x", "S",
                         x0=np.array([0.2]))


def test_options_of_stlpys_solvers_are_refused_naming_whose_they_are():
    assert {"M", "k", "presolve", "robustness_cost", "solver", "method", "verbose"} == set(
        STLPY_OPTIONS)
    with pytest.raises(StlpySolverError, match=r"S: option k=2.0 is the smoothing parameter of "
                                               r"stlpy's DrakeSmoothSolver; S does not take it: "
                                               r"use this"):
        check_stlpy_options({"k": 2.0}, "S", {"k": "use this"})
    with pytest.raises(StlpySolverError, match="option method='slsqp' .* drop it"):
        check_stlpy_options({"method": "slsqp"}, "S", {})
    with pytest.raises(StlpySolverError, match="unknown option bogus=1; S takes a, b"):
        check_stlpy_options({"bogus": 1}, "S", {}, ("b", "a"))
    check_stlpy_options({}, "S", {})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "0.1", None, True])
def test_rho_min_must_be_finite(bad):
    with pytest.raises(StlpySolverError, match="AddRobustnessConstraint: rho_min must be a "
                                               "finite number"):
        check_rho_min(bad, "S")
    assert check_rho_min(np.float32(0.25), "S") == 0.25


@pytest.mark.parametrize("name", list(SETUPS))
def test_spec_horizon_is_what_stlpys_robustness_reads(name):
    """stlpy's own robustness is the oracle: it evaluates with h + 1 samples, not with h."""
    setup = SETUPS[name]
    bench = setup.make(setup.T)
    spec, sys = bench.GetSpecification(), bench.GetSystem()
    h = spec_horizon(spec)
    y = np.zeros((sys.p, h + 1))
    spec.robustness(y, 0)
    with pytest.raises((AssertionError, IndexError)):
        spec.robustness(y[:, :h], 0)
    check_spec_horizon(spec, h, "S")
    with pytest.raises(StlpySolverError, match=rf"S: argument T = {h - 1} is shorter than the "
                                               rf"spec's horizon of {h} steps"):
        check_spec_horizon(spec, h - 1, "S")


def test_no_solution_and_the_printer(capsys):
    assert no_solution(1.5) == (None, None, -math.inf, 1.5)
    print_outcome("S", "Optimal", 0.1234, 0.5)
    print_outcome("S", "Infeasible", 2.0, -math.inf, "the goal is unreachable")
    out = capsys.readouterr().out.splitlines()
    assert out == ["S: Optimal in 0.123 s; robustness 0.5",
                   "S: Infeasible in 2 s; no trajectory: the goal is unreachable"]


# ----------------------------------------------------------------------------------------------
# HighsMICPSolver
# ----------------------------------------------------------------------------------------------
def test_micp_bounds_accumulate():
    s = _micp()
    s.AddControlBounds(U_MIN, U_MAX)
    s.AddControlBounds(np.array([-0.3, -1.0]), np.array([1.0, 0.3]))
    s.AddStateBounds(X_MIN, X_MAX)
    np.testing.assert_array_equal(s.bounds["u"][0], [-0.3, -0.5])
    np.testing.assert_array_equal(s.bounds["u"][1], [0.5, 0.3])
    x, u, rho, _ = s.Solve()
    assert x is not None and rho > 0, s.status
    assert np.all(u[0] >= -0.3 - 1e-7) and np.all(u[1] <= 0.3 + 1e-7)
    with pytest.raises(StlpySolverError, match=r"HighsMICPSolver.AddStateBounds: bounds "
                                               r"accumulate.*x\[2\]"):
        s.AddStateBounds(np.array([0.0, 0, 2, -1]), np.array([10.0, 10, 3, 1]))


def test_micp_refuses_other_solvers_options():
    with pytest.raises(StlpySolverError, match=r"option k=2.0 is the smoothing parameter of "
                                               r"stlpy's DrakeSmoothSolver.*exact MICP"):
        _micp(k=2.0)
    with pytest.raises(StlpySolverError, match="option solver='gurobi' .* always solves with "
                                               "HiGHS"):
        _micp(solver="gurobi")
    with pytest.raises(StlpySolverError, match="unknown option timelimit=3; HighsMICPSolver "
                                               "takes M, .*time_limit"):
        _micp(timelimit=3)


def test_micp_verbose_by_default_prints_status_time_robustness(capfd):
    spec, sys = _ra()
    s = HighsMICPSolver(spec, sys, X0, 10, time_limit=20)
    assert s.verbose is True  # stlpy's default
    s.AddControlBounds(U_MIN, U_MAX)
    s.AddStateBounds(X_MIN, X_MAX)
    _, _, rho, _ = s.Solve()
    out = capfd.readouterr().out
    assert "HighsMICPSolver: Optimal in " in out and f"robustness {rho:.6g}" in out


def test_micp_infeasible_returns_what_stlpy_returns(capfd):
    """x0 inside the obstacle: every trajectory violates G ¬obstacle at step 0."""
    spec, sys = _ra()
    s = HighsMICPSolver(spec, sys, np.array([4.0, 5.0, 0, 0]), 10, time_limit=20)
    s.AddControlBounds(U_MIN, U_MAX)
    x, u, rho, t = s.Solve()
    assert (x, u, rho) == (None, None, -math.inf) and t > 0 and s.status == "Infeasible"
    out = capfd.readouterr().out
    assert "HighsMICPSolver: Infeasible in " in out and "no trajectory: " in out


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_micp_refuses_a_non_finite_rho_min(bad):
    s = _micp()
    with pytest.raises(StlpySolverError, match="rho_min must be a finite number"):
        s.AddRobustnessConstraint(bad)


def test_micp_refuses_T_shorter_than_the_spec():
    spec, sys = _ra(10)
    with pytest.raises(StlpySolverError, match=r"argument T = 6 is shorter than the spec's "
                                               r"horizon of 10 steps"):
        HighsMICPSolver(spec, sys, X0, 6, verbose=False)


def test_a_spec_built_by_hand_has_its_horizon():
    a = np.zeros(6)
    a[0] = 1.0
    p = LinearPredicate(a, 7.0)
    f = p.eventually(2, 5).always(0, 3) & p.eventually(0, 1)
    assert spec_horizon(f) == 8 and spec_horizon(p) == 0
