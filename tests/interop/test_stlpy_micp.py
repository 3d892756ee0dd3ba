"""HighsMICPSolver done properly: Add… after Solve, one time limit, stlpy's robustness ≥ 0 for
what it returns, a big-M per predicate from the bounds (same optimum as stlpy's M = 1000), bad
inputs refused by name, and its size counted before building."""

import math

import numpy as np
import pytest
from stlpy.benchmarks import RandomMultitarget, ReachAvoid

from hierstl.errors import StlpySolverError
from hierstl.interop._stlpy_micp import MAX_NONZEROS, SECOND_STAGE_SHARE, micp_size
from hierstl.interop.stlpy import SETUPS, HighsMICPSolver

U_MIN, U_MAX = np.array([-0.5, -0.5]), np.array([0.5, 0.5])
X_MIN, X_MAX = np.array([0.0, 0.0, -1.0, -1.0]), np.array([10.0, 10.0, 1.0, 1.0])
X0 = np.array([1.0, 2.0, 0.0, 0.0])


def _ra(T=10, x0=X0, bounds=True, **kw):
    sc = ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)
    kw.setdefault("verbose", False)
    kw.setdefault("time_limit", 20)
    s = HighsMICPSolver(sc.GetSpecification(), sc.GetSystem(), np.array(x0, float), T, **kw)
    if bounds:
        s.AddControlBounds(U_MIN, U_MAX)
        s.AddStateBounds(X_MIN, X_MAX)
    return s


def test_add_after_solve_changes_the_next_solve():
    s = _ra(robustness_cost=False)
    x, _, _, _ = s.Solve()
    assert x is not None and s.micp_rho < 0.4  # feasibility only: rho at (or near) its floor
    s.AddRobustnessCost()  # today: silently ignored after a solve
    s.Solve()
    assert s.micp_rho == pytest.approx(0.5, abs=1e-4)  # HiGHS: optimal within gap 1e-4
    s.AddRobustnessConstraint(0.05)
    M_before = s.big_m.copy()
    s.AddStateBounds(np.array([0.0, 0, -0.9, -0.9]), np.array([9.0, 10, 0.9, 0.9]))
    x, _, rho, _ = s.Solve()
    assert x is not None and rho >= 0.05 and np.all(np.abs(x[2:]) <= 0.9 + 1e-7), s.status
    assert np.all(s.big_m <= M_before) and np.any(s.big_m < M_before)  # follows the bounds


def test_one_time_limit_for_the_whole_solve():
    """The MILP gets a share of what is left after passing the model, the second stage the
    rest (today each got the whole limit); budgets, not wall-clock times, are compared."""
    sc = RandomMultitarget(1, 2, 2, 25, seed=1)
    s = HighsMICPSolver(sc.GetSpecification(), sc.GetSystem(), np.array([5.0, 2, 0, 0]), 25,
                        time_limit=2.0, verbose=False)
    s.AddControlBounds(U_MIN, U_MAX)
    s.AddStateBounds(X_MIN, X_MAX)
    s.AddQuadraticCost(1e-3 * np.diag([0, 0, 1, 1.0]), 1e-3 * np.eye(2))
    x, _, _, _ = s.Solve()
    assert x is not None, s.status
    limits, spent = s.stage_limits, s.stage_seconds
    assert limits["milp"] <= (1 - SECOND_STAGE_SHARE) * (2.0 - spent["model"]) + 1e-9
    assert limits["second"] <= 2.0 - spent["model"] - spent["milp"] + 1e-9
    assert s.second_stage.startswith("QP with the MILP's binaries fixed"), s.second_stage


@pytest.mark.parametrize(("T", "w", "x0"), [(10, 1.0, (1.0, 2.0, 0, 0)),
                                            (12, 10.0, (2.0, 2.0, 0, 0)),
                                            (15, 1.0, (1.0, 1.0, 0, 0))])
def test_a_returned_plan_satisfies_the_spec_by_stlpys_robustness(T, w, x0):
    """With a quadratic cost the QP pushes ρ to its floor; today stlpy's robustness of these
    optimal plans is −3e-14 … −1e-13 (HiGHS's tolerances). The margin keeps it ≥ 0."""
    s = _ra(T, x0)
    s.AddQuadraticCost(w * np.diag([0, 0, 1, 1.0]), w * np.eye(2))
    x, u, rho, _ = s.Solve()
    assert x is not None and s.status == "Optimal", s.status
    y = s.sys.C @ x + s.sys.D @ u
    assert rho == float(s.spec.robustness(y, 0)[0]) and rho >= 0


@pytest.mark.parametrize(("goal", "obstacle", "T", "x0"), [
    ((7, 8, 8, 9), (3, 5, 4, 6), 10, (1.0, 2.0, 0, 0)),  # stlpy's reach_avoid.py
    ((2, 3, 7, 8), (3, 6, 2, 6), 14, (1.0, 1.0, 0, 0)),
    ((6, 8, 1, 3), (2, 4, 0, 5), 16, (1.0, 1.0, 0, 0)),
])
def test_big_m_from_the_bounds_has_stlpys_optimum(goal, obstacle, T, x0):
    bench = ReachAvoid(goal, obstacle, T)
    out = {}
    for M in (None, 1000.0):
        s = HighsMICPSolver(bench.GetSpecification(), bench.GetSystem(), np.array(x0), T, M=M,
                            time_limit=60, verbose=False)
        s.AddControlBounds(U_MIN, U_MAX)
        s.AddStateBounds(X_MIN, X_MAX)
        s.Solve()
        assert s.status == "Optimal", s.status
        out[M] = (s.micp_rho, s.big_m.copy(), s.big_m_source)
    assert out[None][0] == pytest.approx(out[1000.0][0], abs=1e-4)  # HiGHS: gap 1e-4
    assert out[None][2].startswith("per predicate") and out[1000.0][2] == "M = 1000 (given)"
    assert np.all(out[None][1] < 1000.0) and np.all(out[1000.0][1] == 1000.0)


def test_big_m_is_valid_and_falls_back_without_bounds():
    s = _ra()
    s.Solve()
    lo, hi = s._predicate_ranges()
    # with z = 0 a row never binds: a·y − b + M ≥ ρ + margin for every y in the box, ρ ≤ ρ̄
    assert np.all(lo + s.big_m >= hi.max() - 1e-12)
    free = _ra(bounds=False)
    free.Solve()
    assert free.big_m_source.startswith("stlpy's M = 1000") and np.all(free.big_m == 1000.0)


@pytest.mark.parametrize("M", [1e300, 1e7, 0.0, -1.0, math.inf, math.nan, True, "big"])
def test_bad_big_m_is_refused_by_name(M):
    """Today M = 1e300 gives status "Empty" and rho = -inf on a problem solved with rho = 0.5."""
    with pytest.raises(StlpySolverError, match="argument M"):
        _ra(M=M, bounds=False)


def test_a_model_too_large_is_refused_before_building():
    """Today T = 10^6 builds for 34 s and then raises MemoryError."""
    sc = ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), 10**6)
    with pytest.raises(StlpySolverError, match=r"the model would have 26,000,030 columns, "
                                               r"28,000,027 rows and 72,000,065 nonzeros"):
        HighsMICPSolver(sc.GetSpecification(), sc.GetSystem(), X0, 10**6, verbose=False)
    assert micp_size(sc.GetSpecification(), sc.GetSystem(), 10**6).nonzeros > MAX_NONZEROS


@pytest.mark.parametrize("name", [n for n in SETUPS if n != "nonlinear_reach_avoid"])
def test_the_size_estimate_is_the_built_model(name):
    setup = SETUPS[name]
    bench = setup.make(setup.T)
    s = HighsMICPSolver(bench.GetSpecification(), bench.GetSystem(), np.array(setup.x0),
                        setup.T, verbose=False)
    s.AddControlBounds(np.array(setup.u_min), np.array(setup.u_max))
    s.AddStateBounds(np.array(setup.x_min), np.array(setup.x_max))
    lp = s._highs().getLp()
    assert (s.size.columns, s.size.rows) == (lp.num_col_, lp.num_row_)
    assert s.size.nonzeros == len(lp.a_matrix_.value_)
    assert s.size.binaries == sum(v == 1 for v in (int(t) for t in lp.integrality_))


def test_infeasible_names_the_conjunct():
    s = _ra(x0=(4.0, 5.0, 0, 0))  # inside the obstacle
    x, u, rho, _ = s.Solve()
    assert (x, u, rho) == (None, None, -math.inf) and s.status == "Infeasible"
    assert "conjunct 0 of the spec (always [0, 10] of a subformula) alone is infeasible" in \
        s.reason, s.reason


def test_repeated_dynamics_and_stl_calls_add_nothing():
    s = _ra()
    before = s.size, s._b.n_rows
    s.AddDynamicsConstraints()
    s.AddSTLConstraints()
    assert (s.size, s._b.n_rows) == before
