"""The seven stlpy benchmark scenarios (parameters of stlpy's example scripts), the result type
and stlpy's robustness oracle; see :mod:`hierstl.interop.stlpy`."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from stlpy.benchmarks import (
    DoorPuzzle,
    EitherOr,
    NarrowPassage,
    NonlinearReachAvoid,
    RandomMultitarget,
    ReachAvoid,
    SteppingStones,
)
from stlpy.systems import LinearSystem
from stlpy.systems import Unicycle as StlpyUnicycle

from hierstl.errors import StlpySolverError

from ._stlpy_checks import check_bounds, check_horizon_and_x0

__all__ = ["BACKENDS", "SCENARIOS", "SETUPS", "STRETCHED_T", "ScenarioResult", "ScenarioSetup",
           "custom_setup", "stlpy_robustness"]

SCENARIOS = ("reach_avoid", "either_or", "narrow_passage", "random_multitarget", "door_puzzle",
             "stepping_stones", "nonlinear_reach_avoid")
BACKENDS = ("ttlt", "milp", "micp", "micp_mpc", "gradient", "gradient_stlpy", "direct")


@dataclass(frozen=True)
class ScenarioSetup:
    """One stlpy problem: a benchmark with the parameters of its example script, or a user's
    own (spec, sys) with bounds (:func:`custom_setup`).

    Attributes
    ----------
    name : str
    T : int
        Horizon of the example script (or of the user's spec).
    x0 : tuple
        Initial state of the example script.
    u_min, u_max, x_min, x_max : tuple
        Input and state bounds of the example script.
    speed : float
        Our default half-width s of U′ = [−s, s]² (chosen, documented in the book).
    example : str
        Which stlpy example script the numbers come from, and what we changed.
    make : callable, optional
        A named scenario: ``make(T, seed=None)`` → the stlpy benchmark object
        (``GetSpecification``, ``GetSystem``, ``add_to_plot``); ``seed`` is the scenario seed
        of the randomly generated benchmarks (RandomMultitarget, SteppingStones; None: the
        example's), refused by the others.
    spec, sys : stlpy objects, optional
        A user's own problem (``make`` is then None): its fixed spec and system.
    defaults : tuple of (name, value)
        Options of :func:`~hierstl.interop.stlpy.run_scenario` this scenario runs with unless
        given.
    workspace : (lo, hi), optional
        The position box the hierarchy plans in (default: the position part of x_min, x_max).
    cost : (Q diagonal, r), optional
        The example script's ``AddQuadraticCost(Q, R)`` with Q = diag(Q diagonal), R = r·I
        (used by the MICP and by the gradient solver in stlpy's setting).
    """

    name: str
    T: int
    x0: tuple[float, ...]
    u_min: tuple[float, ...]
    u_max: tuple[float, ...]
    x_min: tuple[float, ...]
    x_max: tuple[float, ...]
    speed: float
    example: str
    make: Callable[..., Any] | None = None
    spec: Any = None
    sys: Any = None
    defaults: tuple[tuple[str, Any], ...] = ()
    workspace: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    cost: tuple[tuple[float, ...], float] | None = None

    def instance(self, T: int, seed: Any = None) -> tuple[Any, Any]:
        """stlpy's (spec, sys) of this problem at horizon ``T``.

        Parameters
        ----------
        T : int
            The horizon (a user's own problem: its own T only).
        seed : int, optional
            The scenario seed (named random benchmarks only).

        Returns
        -------
        (spec, sys)

        Raises
        ------
        StlpySolverError
            A user's own problem at another T (its spec has a fixed horizon).
        ValueError
            A scenario seed for a benchmark that is not random.
        """
        if self.make is not None:
            bench = self.make(T, seed)
            return bench.GetSpecification(), bench.GetSystem()
        _no_seed(self.name, seed)
        if int(T) != self.T:
            raise StlpySolverError(f"{self.name}: T = {T} differs from your problem's T = "
                                   f"{self.T} (a given spec has a fixed horizon: build it again "
                                   "for another T)")
        return self.spec, self.sys


def _no_seed(name: str, seed: Any) -> None:
    if seed is not None:
        raise ValueError(f"scenario_seed: {name} is not randomly generated (only "
                         "random_multitarget and stepping_stones take a scenario seed)")


def _seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"scenario_seed must be an int >= 0, got {seed!r}")
    return int(seed)


def _make_reach_avoid(T: int, seed: Any = None) -> Any:
    _no_seed("reach_avoid", seed)
    return ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)


def _make_either_or(T: int, seed: Any = None) -> Any:
    _no_seed("either_or", seed)
    return EitherOr((7, 8, 8, 9), (1, 2, 6, 7), (7, 8, 4.5, 5.5), (3, 5, 4, 6), T, 5)


def _make_narrow_passage(T: int, seed: Any = None) -> Any:
    _no_seed("narrow_passage", seed)
    return NarrowPassage(T)


def _make_random_multitarget(T: int, seed: Any = None) -> Any:
    state = np.random.get_state()  # noqa: NPY002 - stlpy seeds numpy's global generator
    try:
        return RandomMultitarget(1, 5, 2, T, seed=0 if seed is None else _seed(seed))
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _make_door_puzzle(T: int, seed: Any = None) -> Any:
    _no_seed("door_puzzle", seed)
    return DoorPuzzle(T, 2)


def _make_stepping_stones(T: int, seed: Any = None) -> Any:
    state = np.random.get_state()  # noqa: NPY002 - stlpy seeds the legacy global
    try:
        return SteppingStones(15, T, seed=1 if seed is None else _seed(seed))
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _make_nonlinear_reach_avoid(T: int, seed: Any = None) -> Any:
    _no_seed("nonlinear_reach_avoid", seed)
    return NonlinearReachAvoid((7.5, 8.5), 0.75, (3.5, 5), 1.5, T)


_U5 = ((-0.5, -0.5), (0.5, 0.5))
_X10 = ((0.0, 0.0, -1.0, -1.0), (10.0, 10.0, 1.0, 1.0))

#: The seven scenarios with the parameters of stlpy's example scripts.
SETUPS: dict[str, ScenarioSetup] = {
    "reach_avoid": ScenarioSetup(
        name="reach_avoid", make=_make_reach_avoid, T=10, x0=(1.0, 2.0, 0.0, 0.0), u_min=_U5[0],
        u_max=_U5[1], x_min=_X10[0], x_max=_X10[1], speed=0.2,
        example="examples/reach_avoid.py (it defines u and x bounds but does not add them; we "
                "use them)", cost=((0.0, 0.0, 0.1, 0.1), 0.1)),
    "either_or": ScenarioSetup(
        name="either_or", make=_make_either_or, T=20, x0=(2.0, 2.0, 0.0, 0.0), u_min=_U5[0],
        u_max=_U5[1], x_min=_X10[0], x_max=_X10[1], speed=0.2,
        example="examples/either_or.py (T = 20, dwell 5)", cost=((0.0, 0.0, 0.1, 0.1), 1.0)),
    "narrow_passage": ScenarioSetup(
        name="narrow_passage", make=_make_narrow_passage, T=25, x0=(3.0, 3.6, 0.0, 0.0),
        u_min=_U5[0], u_max=_U5[1], x_min=_X10[0], x_max=_X10[1], speed=0.1,
        example="examples/narrow_passage.py", cost=((0.0, 0.0, 0.1, 0.1), 0.1)),
    "random_multitarget": ScenarioSetup(
        name="random_multitarget", make=_make_random_multitarget, T=25,
        x0=(5.0, 2.0, 0.0, 0.0), u_min=_U5[0], u_max=_U5[1], x_min=_X10[0], x_max=_X10[1],
        speed=0.2, example="examples/multitarget.py (1 obstacle, 5 groups of 2 targets, seed 0)",
        defaults=(("overlap", "subsets"),),
        cost=((0.0, 0.0, 0.001, 0.001), 0.001)),
    "door_puzzle": ScenarioSetup(
        name="door_puzzle", make=_make_door_puzzle, T=25, x0=(6.0, 1.0, 0.0, 0.0), u_min=_U5[0],
        u_max=_U5[1], x_min=(0.0, 0.0, -2.0, -2.0), x_max=(15.0, 10.0, 2.0, 2.0), speed=0.2,
        example="examples/door_puzzle.py (N = 2 key-door pairs)",
        cost=((0.0, 0.0, 0.001, 0.001), 0.001)),
    "stepping_stones": ScenarioSetup(
        name="stepping_stones", make=_make_stepping_stones, T=15, x0=(2.0, 1.3, 0.0, 0.0),
        u_min=_U5[0], u_max=_U5[1], x_min=_X10[0], x_max=_X10[1], speed=0.1,
        example="examples/stepping_stones.py (15 stones, seed 1)",
        cost=((0.0, 0.0, 0.1, 0.1), 0.1)),
    "nonlinear_reach_avoid": ScenarioSetup(
        name="nonlinear_reach_avoid", make=_make_nonlinear_reach_avoid, T=15,
        x0=(1.0, 2.0, 0.0), u_min=(-10.0, -5.0), u_max=(10.0, 5.0),
        x_min=(-10.0, -10.0, -2 * math.pi), x_max=(10.0, 10.0, 2 * math.pi), speed=1.0,
        example="examples/nonlinear_reach_avoid.py (Unicycle dt = 0.1; we allow reverse speed, "
                "u_min = (-10, -5) instead of (0, -5): the look-ahead interface needs it; we "
                "plan in [0, 10]², inside the example's position bounds)",
        workspace=((0.0, 0.0), (10.0, 10.0)), cost=((0.0, 0.0, 0.0), 0.001)),
}

#: Longer horizons at which the hierarchy can meet the default speeds (ours; see the book).
STRETCHED_T: dict[str, int] = {
    "reach_avoid": 60, "either_or": 80, "narrow_passage": 100, "random_multitarget": 80,
    "door_puzzle": 130, "stepping_stones": 60, "nonlinear_reach_avoid": 90,
}


# ----------------------------------------------------------------------------------------------
# result
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ScenarioResult:
    """One scenario × backend × seed × w̄: the runs, stlpy's verdict and the times.

    Attributes
    ----------
    scenario, backend : str
    seed : int
    w_bar : float
    eps : float
        Certified precision ε (hierarchical backends; NaN otherwise).
    T : int
        Horizon (steps) of the stlpy specification.
    x : (B, T+1, n_x) array
        States in stlpy's convention (empty (0, T+1, n_x) when nothing ran).
    u : (B, T, n_u) array
        Inputs.
    robustness : (B,) array
        stlpy's ``spec.robustness(y, 0)`` per run, y the stlpy output of (x, u) with the last
        input repeated (y_T = g(x_T, u_{T−1})).
    inputs_in_U : (B,) bool array
    construct_seconds, online_seconds : float
        Algorithm 1 (tree or MILP model; gradient: its solve), and the closed loop (all runs).
        The interface design (cached) is in ``design_seconds``, not in these.
    design_seconds : float
    status, message : str
    speed : float
        Half-width of U′ (hierarchical backends).
    extra : dict
        Hierarchical backends: ``q`` (the abstract output trajectory, (T+1, 2)) and
        ``max_error`` (max over runs and steps of ‖y_k − q_k‖, y the interface's output).
    """

    scenario: str
    backend: str
    seed: int
    w_bar: float
    eps: float
    T: int
    x: np.ndarray
    u: np.ndarray
    robustness: np.ndarray
    inputs_in_U: np.ndarray
    construct_seconds: float
    online_seconds: float
    status: str
    message: str
    design_seconds: float = 0.0
    speed: float = math.nan
    extra: dict = field(default_factory=dict)

    @property
    def n_runs(self) -> int:
        return int(self.robustness.shape[0])

    @property
    def success(self) -> bool:
        """Some run exists and every run has stlpy robustness ≥ 0 with u_k ∈ U."""
        return bool(self.n_runs > 0 and np.all(self.robustness >= 0) and np.all(self.inputs_in_U))

    @property
    def success_rate(self) -> float:
        """Fraction of runs with robustness ≥ 0 and inputs in U (0 when nothing ran)."""
        if self.n_runs == 0:
            return 0.0
        return float(np.mean((self.robustness >= 0) & self.inputs_in_U))

    @property
    def worst_robustness(self) -> float:
        return float(np.min(self.robustness)) if self.n_runs else math.nan

    @property
    def total_seconds(self) -> float:
        return float(self.construct_seconds + self.online_seconds)

    @property
    def robustness_rate(self) -> float:
        """Fraction of runs with stlpy robustness ≥ 0, inputs ignored (0 when nothing ran)."""
        return float(np.mean(self.robustness >= 0)) if self.n_runs else 0.0

    @property
    def seconds_per_step(self) -> float:
        """Online seconds per closed-loop step and run (NaN when nothing ran); runs computed
        once and repeated (``extra["online_steps"]``) count once."""
        steps = self.extra.get("online_steps", self.n_runs * self.T)
        return float(self.online_seconds / steps) if self.n_runs and steps else math.nan

    def row(self) -> dict[str, Any]:
        """Plain scalars for a tidy table (the campaign's row)."""
        return {
            "scenario": self.scenario, "backend": self.backend, "seed": int(self.seed),
            "w_bar": float(self.w_bar), "eps": float(self.eps), "n_runs": self.n_runs,
            "success": self.success, "success_rate": self.success_rate,
            "worst_robustness": self.worst_robustness,
            "construct_seconds": float(self.construct_seconds),
            "online_seconds": float(self.online_seconds), "total_seconds": self.total_seconds,
            "robustness_rate": self.robustness_rate, "seconds_per_step": self.seconds_per_step,
            "status": self.status, "message": self.message,
        }


# ----------------------------------------------------------------------------------------------
# stlpy's oracle
# ----------------------------------------------------------------------------------------------
def stlpy_robustness(spec: Any, sys: Any, x: Any, u: Any) -> np.ndarray:
    """stlpy's ``spec.robustness(y, 0)`` for each run of x (B, T+1, n_x), u (B, T, n_u).

    y_t = stlpy's ``sys.g(x_t, u_t)`` (vectorized for linear systems: C x + D u), u_T := u_{T−1}.
    """
    x = np.asarray(x, float)
    u = np.asarray(u, float)
    if x.ndim != 3 or u.ndim != 3 or u.shape[:2] != (x.shape[0], x.shape[1] - 1):
        raise ValueError(f"stlpy_robustness: x must be (B, T+1, n_x) and u (B, T, n_u), got "
                         f"{x.shape} and {u.shape}")
    up = np.concatenate([u, u[:, -1:]], axis=1)
    if isinstance(sys, LinearSystem):
        y = x @ np.asarray(sys.C, float).T + up @ np.asarray(sys.D, float).T
    else:
        y = np.stack([np.stack([np.asarray(sys.g(x[b, t], up[b, t]), float)
                                for t in range(x.shape[1])]) for b in range(x.shape[0])])
    return np.array([float(np.asarray(spec.robustness(y[b].T, 0)).reshape(-1)[0])
                     for b in range(x.shape[0])])




# ----------------------------------------------------------------------------------------------
# a user's own problem
# ----------------------------------------------------------------------------------------------
def custom_setup(spec: Any, sys: Any, x0: Any, T: Any, bounds: dict, name: str = "custom",
                 who: str = "run_scenario") -> ScenarioSetup:
    """A :class:`ScenarioSetup` for a user's own stlpy (spec, sys, x0, T) and bounds
    ``{"u_min", "u_max", "x_min", "x_max"}`` (each required; names the missing one).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        The specification.
    sys : stlpy system
        The system.
    x0 : array
        Initial state.
    T : int
        Horizon.
    bounds : dict
        ``u_min``, ``u_max``, ``x_min``, ``x_max``.
    name : str
        Name shown in results.
    who : str
        Caller's name for messages.

    Returns
    -------
    ScenarioSetup
        With ``spec`` and ``sys`` set and no ``make`` (:meth:`ScenarioSetup.instance` returns
        them at this T).
    """
    n, m = int(sys.n), int(sys.m)
    T, x0 = check_horizon_and_x0(T, x0, n, who)
    missing = [k for k in ("u_min", "u_max", "x_min", "x_max") if bounds.get(k) is None]
    if missing:
        raise StlpySolverError(
            f"{who}: {', '.join(missing)} required for a problem of your own (stlpy systems carry "
            "no bounds); stlpy's example scripts use u_min=(-0.5, -0.5), u_max=(0.5, 0.5), "
            "x_min=(0, 0, -1, -1), x_max=(10, 10, 1, 1)")
    u_lo, u_hi = check_bounds(bounds["u_min"], bounds["u_max"], m, "u", who)
    x_lo, x_hi = check_bounds(bounds["x_min"], bounds["x_max"], n, "x", who, x0=x0)
    return ScenarioSetup(name=name, T=T, x0=tuple(x0), u_min=tuple(u_lo), u_max=tuple(u_hi),
                         x_min=tuple(x_lo), x_max=tuple(x_hi),
                         speed=1.0 if isinstance(sys, StlpyUnicycle) else 0.2,
                         example="given by the user", spec=spec, sys=sys)
