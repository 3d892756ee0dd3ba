"""stlpy's eight example scripts through :class:`HierarchicalSolver`, at the scripts' own horizons.

Each problem is built from the facts of stlpy's ``examples/*.py`` (scenario, T, x0, bounds,
costs) and solved with the call sequence of stlpy's MICP solvers (constructor with
``robustness_cost=True``, ``AddControlBounds``, ``AddStateBounds``, ``AddQuadraticCost``,
``Solve``), only the class changed. The oracle is stlpy's own ``spec.robustness``.

The default suite runs a quick variant of each (the same-dimension abstraction asked for, the
nominal ``Solve`` only); ``-m slow`` with ``HIERSTL_SLOW=1`` runs the full ones (``"auto"``,
then ``run_closed_loop(n_runs=100, w_bar=0.01)``).
"""

from __future__ import annotations

import contextlib
import io
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

with contextlib.redirect_stdout(io.StringIO()):  # stlpy prints that Drake/Gurobi are missing
    from stlpy import benchmarks as bm
    from stlpy.STL import LinearPredicate
    from stlpy.systems import LinearSystem

from hierstl.errors import NotStabilizableError, StlpySolverError
from hierstl.interop._stlpy_same_dim import DesignChoice
from hierstl.interop.stlpy import HierarchicalSolver


@dataclass(frozen=True)
class Example:
    """One example script's facts: its problem, x0, T, bounds and quadratic cost."""

    spec: Any
    sys: Any
    x0: np.ndarray
    T: int
    u_min: np.ndarray
    u_max: np.ndarray
    x_min: np.ndarray
    x_max: np.ndarray
    cost: tuple[np.ndarray, np.ndarray] | None


_U = (np.array([-0.5, -0.5]), np.array([0.5, 0.5]))
_X = (np.array([0.0, 0.0, -1.0, -1.0]), np.array([10.0, 10.0, 1.0, 1.0]))
_Q = 0.1 * np.diag([0.0, 0.0, 1.0, 1.0])


def _planar(scenario: Any, x0: tuple, T: int, x_bounds: tuple = _X, q: float = 1.0,
            r: float = 0.1, simplify: bool = True) -> Example:
    spec = scenario.GetSpecification()
    if simplify:
        spec.simplify()
    return Example(spec, scenario.GetSystem(), np.array(x0), T, _U[0], _U[1], x_bounds[0],
                   x_bounds[1], (q * _Q, q * r * np.eye(2)))


def _hanoi(N: int = 2, T: int = 30) -> Example:
    """Towers of Hanoi with N rings: x = (p_x, p_y) per ring, u their velocities (A = B = I),
    y = (x, u); the predicates read positions and velocities (inputs)."""
    n = 2 * N
    sys = LinearSystem(np.eye(n), np.eye(n), np.vstack([np.eye(n), np.zeros((n, n))]),
                       np.vstack([np.zeros((n, n)), np.eye(n)]))
    rh, gap = 0.1, 0.1

    def unit(i: int, axis: int, velocity: bool) -> np.ndarray:
        e = np.zeros(2 * n)
        e[(n if velocity else 0) + 2 * i + axis] = 1.0
        return e

    def equal(a: np.ndarray, b: float) -> Any:  # a·y = b
        return LinearPredicate(a, b) & LinearPredicate(-a, -b)

    still_x = [equal(unit(i, 0, True), 0.0) for i in range(N)]
    still_y = [equal(unit(i, 1, True), 0.0) for i in range(N)]
    still = [still_x[i] & still_y[i] for i in range(N)]
    moving = [LinearPredicate(unit(i, ax, True), gap) | LinearPredicate(-unit(i, ax, True), gap)
              for i in range(N) for ax in (0, 1)]
    on_pole = [[equal(unit(i, 0, False), float(p)) for p in range(3)] for i in range(N)]
    high = [LinearPredicate(unit(i, 1, False), 1.2) for i in range(N)]
    grounded = [LinearPredicate(-unit(i, 1, False), -N * rh + rh / 2) for i in range(N)]
    goal = on_pole[0][2] & still[0]
    for i in range(1, N):
        goal = goal & on_pole[i][2] & still[i]
    spec = goal.eventually(T, T)
    for i in range(N):
        spec = spec & (still_x[i] | high[i]).always(0, T)
        spec = spec & (on_pole[i][0] | on_pole[i][1] | on_pole[i][2] | high[i]).always(0, T)
        spec = spec & (still_x[i] | still_y[i]).always(0, T)
        spec = spec & (moving[2 * i] | moving[2 * i + 1] | grounded[i]).always(0, T)
    for i, j in itertools.combinations(range(N), 2):
        spec = spec & (still[i] | still[j]).always(0, T)
        apart = (LinearPredicate(unit(i, 0, False) - unit(j, 0, False), gap)
                 | LinearPredicate(unit(j, 0, False) - unit(i, 0, False), gap)
                 | high[i] | high[j])
        spec = spec & (apart | LinearPredicate(unit(j, 1, False) - unit(i, 1, False), rh)
                       ).always(0, T)
    spec.simplify()
    x0 = np.array([0.0 if k % 2 == 0 else rh / 2 + (k - 1) / 2 * rh for k in range(n)])
    return Example(spec, sys, x0, T, -np.ones(n), np.ones(n), np.tile([0.0, rh / 2], N),
                   np.tile([2.5, 2.0], N), None)


def _example(name: str) -> Example:
    if name == "reach_avoid":
        return _planar(bm.ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), 10), (1.0, 2.0, 0, 0), 10,
                       simplify=False)
    if name == "either_or":
        return _planar(bm.EitherOr((7, 8, 8, 9), (1, 2, 6, 7), (7, 8, 4.5, 5.5), (3, 5, 4, 6),
                                   20, 5), (2.0, 2.0, 0, 0), 20, r=1.0)
    if name == "narrow_passage":
        return _planar(bm.NarrowPassage(25), (3.0, 3.6, 0, 0), 25)
    if name == "random_multitarget":
        with _kept_global_seed():
            sc = bm.RandomMultitarget(1, 5, 2, 25, seed=0)
        return _planar(sc, (5.0, 2.0, 0, 0), 25, q=0.01, simplify=False)
    if name == "door_puzzle":
        return _planar(bm.DoorPuzzle(25, 2), (6.0, 1.0, 0, 0), 25,
                       (np.array([0.0, 0, -2, -2]), np.array([15.0, 10, 2, 2])), q=0.01)
    if name == "stepping_stones":
        with _kept_global_seed():
            sc = bm.SteppingStones(15, 15, seed=1)
        return _planar(sc, (2.0, 1.3, 0, 0), 15)
    if name == "nonlinear_reach_avoid":
        sc = bm.NonlinearReachAvoid((7.5, 8.5), 0.75, (3.5, 5), 1.5, 15)
        return Example(sc.GetSpecification(), sc.GetSystem(), np.array([1.0, 2.0, 0.0]), 15,
                       np.array([0.0, -5.0]), np.array([10.0, 5.0]),
                       np.array([-10.0, -10.0, -2 * np.pi]), np.array([10.0, 10.0, 2 * np.pi]),
                       (np.zeros((3, 3)), 1e-3 * np.eye(2)))
    assert name == "towers_of_hanoi"
    return _hanoi()


@contextlib.contextmanager
def _kept_global_seed() -> Any:
    state = np.random.get_state()  # noqa: NPY002 - stlpy seeds numpy's global generator
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


LINEAR = ("reach_avoid", "either_or", "narrow_passage", "random_multitarget", "door_puzzle",
          "stepping_stones", "towers_of_hanoi")
ALL = (*LINEAR, "nonlinear_reach_avoid")


def _solve(ex: Example, **kw: Any) -> tuple[HierarchicalSolver, tuple]:
    """The MICP scripts' call sequence, the class changed."""
    solver = HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, robustness_cost=True, **kw)
    solver.AddControlBounds(ex.u_min, ex.u_max)
    solver.AddStateBounds(ex.x_min, ex.x_max)
    if ex.cost is not None:
        solver.AddQuadraticCost(*ex.cost)
    return solver, solver.Solve()


def _design(solver: HierarchicalSolver) -> DesignChoice:
    assert solver.design is not None, "no design recorded"
    return solver.design


def _check_trajectory(ex: Example, x: np.ndarray, u: np.ndarray, rho: float) -> None:
    assert x is not None and u is not None
    assert x.shape == (ex.sys.n, ex.T + 1) and u.shape == (ex.sys.m, ex.T + 1)
    y = np.stack([np.asarray(ex.sys.g(x[:, t], u[:, t]), float).reshape(-1)
                  for t in range(ex.T + 1)], axis=1)
    assert float(ex.spec.robustness(y, 0)[0]) >= 0
    assert rho == pytest.approx(float(ex.spec.robustness(y, 0)[0]))
    tol = 1e-9
    assert np.all(u >= ex.u_min[:, None] - tol) and np.all(u <= ex.u_max[:, None] + tol)
    assert np.all(x >= ex.x_min[:, None] - tol) and np.all(x <= ex.x_max[:, None] + tol)


@pytest.mark.parametrize("name", LINEAR)
def test_quick_same_dimension_at_the_scripts_horizon(name: str) -> None:
    ex = _example(name)
    solver, (x, u, rho, seconds) = _solve(ex, abstraction="same_dimension", verbose=False)
    _check_trajectory(ex, x, u, rho)
    assert seconds > 0
    assert _design(solver).abstraction == "same dimension"
    assert _design(solver).certified and _design(solver).eps == 0


def test_quick_nonlinear_reach_avoid_through_the_unicycle(capsys: pytest.CaptureFixture) -> None:
    ex = _example("nonlinear_reach_avoid")  # u in [0, 10] x [-5, 5]: forward only
    solver, (x, u, rho, _) = _solve(ex, verbose=False)
    _check_trajectory(ex, x, u, rho)
    assert _design(solver).abstraction == "same dimension (nonlinear unicycle)"
    runs = solver.run_closed_loop(n_runs=3, w_bar=0.01)  # nothing certified: said, not run
    assert runs.n_runs == 0 and "no certified error bound" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("name", ALL)
def test_example_auto_and_closed_loop(name: str, capsys: pytest.CaptureFixture) -> None:
    ex = _example(name)
    solver, (x, u, rho, _) = _solve(ex)
    _check_trajectory(ex, x, u, rho)
    assert "abstraction:" in capsys.readouterr().out  # verbose by default: the design
    runs = solver.run_closed_loop(n_runs=100, w_bar=0.01)
    if runs.n_runs:
        assert runs.status == "ok" and runs.success, runs.message
        assert np.all(runs.extra.get("states_in_X", True))
    else:  # no certificate: the reason is printed, and it is no success
        assert not runs.success
        assert "no guarantee at w_bar = 0.01" in capsys.readouterr().out


def test_design_is_reported_and_certified_under_disturbance() -> None:
    ex = _example("reach_avoid")
    solver, _ = _solve(ex, abstraction="same_dimension", verbose=False, w_bar=0.01)
    d = _design(solver)
    assert d.certified and d.eps > 0 and d.K.shape == (2, 4)
    # the tightened bounds: X ⊖ E and U ⊖ K E, strictly inside the user's bounds
    assert np.all(d.x_min > ex.x_min) and np.all(d.x_max < ex.x_max)
    assert np.all(d.v_min > ex.u_min) and np.all(d.v_max < ex.u_max)
    assert "eps" in repr(d) and "X'" in str(d)
    runs = solver.run_closed_loop(n_runs=20, w_bar=0.01, disturbances="extreme")
    assert runs.success and runs.status == "ok", runs.message


def test_towers_of_hanoi_has_no_certificate_under_disturbance(
        capsys: pytest.CaptureFixture) -> None:
    ex = _example("towers_of_hanoi")
    solver = HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, verbose=False)
    solver.AddControlBounds(ex.u_min, ex.u_max)
    solver.AddStateBounds(ex.x_min, ex.x_max)
    runs = solver.run_closed_loop(n_runs=5, w_bar=0.01)
    # its predicates are equalities (a ring on a pole, at rest): no margin ε > 0 fits them
    assert runs.n_runs == 0 and not runs.success
    out = capsys.readouterr().out
    assert "no guarantee at w_bar = 0.01" in out
    # precise: the goal conjunct (rings on pole 2, at rest) has robustness at most 0 on Σ′
    assert "'G[30,30] ([2,2]x[2,2]x[0,0]" in out and "at most 0 — no margin at all" in out
    assert "why no margin: φ^ε asks 0.028425 at every atom, more than the robustness" in out


@pytest.mark.slow
def test_stepping_stones_says_why_no_margin_under_disturbance(
        capsys: pytest.CaptureFixture) -> None:
    ex = _example("stepping_stones")
    solver = HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, verbose=False,
                                abstraction="same_dimension")
    solver.AddControlBounds(ex.u_min, ex.u_max)
    solver.AddStateBounds(ex.x_min, ex.x_max)
    runs = solver.run_closed_loop(n_runs=5, w_bar=0.01)
    out = capsys.readouterr().out
    assert runs.n_runs == 0 and "only their conjunction has not" in out
    bound = float(out.split("T = 15 is at most ")[1].split(" ")[0])
    assert bound < runs.eps  # the margin φ allows is below the ε the disturbance needs


def test_towers_of_hanoi_equality_chain_is_evaluated_exactly() -> None:
    """Its rings stack at 0.05 and 0.15 with gap 0.1: ρ = 0 in exact arithmetic, −2.8e-17 in
    stlpy's floating point on the simulated plan. The returned arrays are the plan moved by
    single ulps: stlpy's ρ of them is ≥ 0, the dynamics hold to 1e-12, and the design says so."""
    ex = _example("towers_of_hanoi")
    solver, (x, u, rho, _) = _solve(ex, abstraction="same_dimension", verbose=False)
    _check_trajectory(ex, x, u, rho)
    assert np.max(np.abs(x[:, 1:] - ex.sys.A @ x[:, :-1] - ex.sys.B @ u[:, :-1])) <= 1e-12
    note = _design(solver).note
    assert "single-ulp moves" in note and "was -2.78e-17" in note


def test_a_system_that_is_not_stabilizable_is_refused() -> None:
    A = np.diag([2.0, 0.5])
    sys = LinearSystem(A, np.array([[0.0], [1.0]]), np.eye(2), np.zeros((2, 1)))
    spec = LinearPredicate(np.array([1.0, 0.0]), 0.0).eventually(0, 3)
    with pytest.raises(NotStabilizableError, match="eigenvalue 2"):
        HierarchicalSolver(spec, sys, np.zeros(2), 3)


def test_options_of_other_stlpy_solvers_are_refused_naming_what_instead() -> None:
    ex = _example("reach_avoid")
    with pytest.raises(StlpySolverError, match="option k=2.0 .*DrakeSmoothSolver.*drop k"):
        HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, k=2.0)


def test_second_bounds_call_intersects() -> None:
    ex = _example("reach_avoid")
    solver = HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, verbose=False,
                                abstraction="same_dimension")
    solver.AddControlBounds(ex.u_min, ex.u_max)
    solver.AddControlBounds(np.array([-0.3, -1.0]), np.array([1.0, 0.3]))
    solver.AddStateBounds(ex.x_min, ex.x_max)
    x, u, rho, _ = solver.Solve()
    assert x is not None and u is not None and rho >= 0
    assert np.all(u[0] >= -0.3 - 1e-9) and np.all(u[1] <= 0.3 + 1e-9)


def test_infeasible_returns_stlpys_answer_and_names_the_subformula(
        capsys: pytest.CaptureFixture) -> None:
    ex = _example("reach_avoid")
    solver = HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, abstraction="same_dimension")
    solver.AddControlBounds(0.05 * ex.u_min, 0.05 * ex.u_max)  # too slow to reach the goal
    solver.AddStateBounds(ex.x_min, ex.x_max)
    x, u, rho, seconds = solver.Solve()
    assert x is None and u is None and rho == -np.inf and seconds > 0
    out = capsys.readouterr().out
    assert "infeasible" in out and "F[0,10]" in out


def test_nan_robustness_constraint_and_short_horizon_are_refused() -> None:
    ex = _example("reach_avoid")
    solver = HierarchicalSolver(ex.spec, ex.sys, ex.x0, ex.T, verbose=False)
    with pytest.raises(StlpySolverError, match="finite"):
        solver.AddRobustnessConstraint(float("nan"))
    with pytest.raises(StlpySolverError, match="T = 5 .*horizon of 10"):
        HierarchicalSolver(ex.spec, ex.sys, ex.x0, 5)


def test_a_run_that_leaves_a_velocity_bound_is_no_success() -> None:
    """The 2-D abstraction plans positions only: a run whose velocity leaves the user's bound
    is not returned as a success (it was "ok" with a note before)."""
    ex = _example("reach_avoid")
    spec = bm.ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), 60).GetSpecification()  # time for 2-D
    solver = HierarchicalSolver(spec, ex.sys, ex.x0, 60, verbose=False,
                                abstraction="single_integrator")
    solver.AddControlBounds(ex.u_min, ex.u_max)
    solver.AddStateBounds(ex.x_min, ex.x_max)
    solver.AddStateBounds(np.array([0.0, 0.0, -0.05, -0.05]), np.array([10.0, 10.0, 0.05, 0.05]))
    x, u, rho, _ = solver.Solve()
    assert x is None and rho == -np.inf
    assert "leaves the state bounds" in solver.status
    auto = HierarchicalSolver(spec, ex.sys, ex.x0, 60, verbose=False)
    auto.AddControlBounds(ex.u_min, ex.u_max)
    auto.AddStateBounds(np.array([0.0, 0.0, -0.3, -0.3]), np.array([10.0, 10.0, 0.3, 0.3]))
    x, u, rho, _ = auto.Solve()  # then the same-dimension abstraction keeps every bound
    assert x is not None and rho >= 0 and np.all(np.abs(x[2:]) <= 0.3 + 1e-9)


def test_any_stabilizable_linear_system_with_a_certificate() -> None:
    """An unstable 2-state system (not a double integrator), output y = (x, u): reach a box
    by step 15 and keep |u| <= 1 by predicate as well as by bound."""
    A = np.array([[1.1, 0.2], [0.0, 0.9]])
    B = np.array([[0.0], [1.0]])
    sys = LinearSystem(A, B, np.vstack([np.eye(2), np.zeros((1, 2))]),
                       np.vstack([np.zeros((2, 1)), np.ones((1, 1))]))
    goal = (LinearPredicate(np.array([1.0, 0, 0]), 2.0)
            & LinearPredicate(np.array([-1.0, 0, 0]), -3.0))
    slow = LinearPredicate(np.array([0, 0, -1.0]), -0.8)  # u <= 0.8: a predicate on the input
    spec = goal.eventually(0, 15) & slow.always(0, 15)
    solver = HierarchicalSolver(spec, sys, np.zeros(2), 15, verbose=False)
    solver.AddControlBounds(np.array([-1.0]), np.array([1.0]))
    solver.AddStateBounds(np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    x, u, rho, _ = solver.Solve()
    assert x is not None and rho >= 0
    runs = solver.run_closed_loop(n_runs=50, w_bar=0.01, disturbances="extreme")
    assert runs.success and runs.status == "ok", runs.message
    d = _design(solver)
    assert d.abstraction == "same dimension" and "not stlpy's double integrator" in d.reason
    up = runs.extra["u_full"]
    assert np.all(up <= 0.8 + 1e-9)  # the input predicate, tightened through K, holds
    assert "the MILP (default" in d.planner and "planned by the MILP" in str(d)


def _unstable_reach(**kw: Any) -> HierarchicalSolver:
    A = np.array([[1.1, 0.2], [0.0, 0.9]])
    sys = LinearSystem(A, np.array([[0.0], [1.0]]), np.eye(2), np.zeros((2, 1)))
    goal = LinearPredicate(np.array([1.0, 0]), 2.0) & LinearPredicate(np.array([-1.0, 0]), -3.0)
    solver = HierarchicalSolver(goal.eventually(0, 15), sys, np.zeros(2), 15, verbose=False,
                                **kw)
    solver.AddControlBounds(np.array([-1.0]), np.array([1.0]))
    solver.AddStateBounds(np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    return solver


def test_same_dimension_planner_option_is_checked() -> None:
    with pytest.raises(StlpySolverError, match="same_dimension_planner must be 'milp' or"):
        _unstable_reach(same_dimension_planner="tree")


@pytest.mark.slow
def test_same_dimension_ttlt_plans_where_n_z_is_small() -> None:
    """n_z = 2, every state an output, no predicate on inputs: the tTLT of φ^ε on Σ′ plans,
    and the closed loop under extreme disturbances is certified as with the MILP."""
    solver = _unstable_reach(same_dimension_planner="ttlt", w_bar=0.01)
    x, u, rho, _ = solver.Solve()
    assert x is not None and rho >= 0
    assert "the tTLT (n_z = 2 <= 3" in _design(solver).planner
    runs = solver.run_closed_loop(n_runs=50, w_bar=0.01, disturbances="extreme")
    assert runs.success and runs.status == "ok", runs.message


def test_auto_skips_the_2d_attempt_when_a_cheap_bound_rules_it_out() -> None:
    """reach_avoid at T = 10: the 2-D Σ′ (|v| <= 0.2) reaches x <= 3 < 7, the goal's edge; the
    interval bound says so before any interface design or MILP, and the 2-D solve agrees."""
    ex = _example("reach_avoid")
    solver, (x, u, rho, _) = _solve(ex, verbose=False)
    _check_trajectory(ex, x, u, rho)
    reason = _design(solver).reason
    assert "certainly has no plan" in reason and "at most -4" in reason
    two_d, (x2, _, rho2, _) = _solve(ex, verbose=False, abstraction="single_integrator")
    assert x2 is None and rho2 == -np.inf  # the oracle: the 2-D attempt itself finds no plan


def test_the_2d_bound_decides_nothing_where_the_2d_abstraction_can_reach() -> None:
    from hierstl.interop._stlpy_prescreen import single_integrator_bound

    ex = _example("reach_avoid")
    spec = bm.ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), 60).GetSpecification()
    assert single_integrator_bound(spec, (0, 1), ex.x0, 60, 0.2, ex.x_min, ex.x_max) >= 0
    assert single_integrator_bound(ex.spec, (0, 1), ex.x0, 10, 0.2, ex.x_min, ex.x_max) < 0
