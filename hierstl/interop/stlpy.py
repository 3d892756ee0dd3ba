"""stlpy 0.3.0's benchmark scenarios through the hierarchy, side by side with stlpy's solver.

Public API (the contract of issue 13)::

    from hierstl.interop.stlpy import (from_stlpy, system_from_stlpy, run_scenario, SCENARIOS,
                                       ScenarioResult)
    res = run_scenario("reach_avoid", n_runs=100, seed=0, backend="ttlt", w_bar=0.01)
    res.x, res.u            # (B, T+1, n_x), (B, T, n_u): stlpy's state and input conventions
    res.robustness          # (B,) stlpy's own spec.robustness(y, 0) per run
    res.success, res.row()  # every run has robustness >= 0 (and u_k in U); a tidy-table row

Each scenario (:data:`SETUPS`) is stlpy's benchmark class with the parameters of stlpy's own
example script (``examples/*.py`` of github.com/vincekurtz/stlpy: regions, T, x₀, u and x bounds).
The concrete Σ is stlpy's system plus W = [−w̄, w̄]^{n_x} (:func:`system_from_stlpy`), Σ′ the
single integrator z⁺ = z + τ v, v ∈ [−s, s]² (τ = stlpy's dt), the interface certified by
:func:`~hierstl.examples.double_integrator.certify_tracking` (double integrator,
:func:`design_stlpy_tracking`) or by the closed form of :mod:`hierstl.examples.unicycle`
(NonlinearReachAvoid), φ^ε = from_stlpy(spec) tightened by the certified ε.

Synthesis formula. The hierarchy plans φ_syn = φ ∧ G_[0,T] (p ∈ workspace), the workspace being
the position bounds of the example script (x_min, x_max): it bounds the tTLT's complements
(``domain=``) and keeps the runs in the example's state bounds; it only strengthens φ, so a run
satisfying φ_syn satisfies φ. Circles (NonlinearReachAvoid) are planned with the sign-equivalent
norm-ball atoms (``from_stlpy(exact_robustness=False)``); the unicycle's spec is on the axle
position p while the certificate bounds the look-ahead point, so ε_p = ε_look-ahead + ℓ.

Backends (``backend=``)
-----------------------
* ``"ttlt"`` — Algorithm 1 (tTLT of φ_syn^ε on Σ′) + Algorithm 2 in closed loop;
* ``"milp"`` — the same with :mod:`hierstl.milp` (HiGHS) in place of the tTLT;
* ``"gradient"`` — stlpy's ``ScipyGradientSolver`` on the *deterministic* Σ (no input bounds:
  it supports none), its open-loop inputs then applied to the disturbed Σ; a run whose inputs
  leave U counts as a failure (the example scripts bound u);
* ``"direct"`` — the robust tTLT of φ_syn on the 4-D Σ (no abstraction), with the online
  synthesis on Σ itself, in a child process killed after ``direct_cap`` seconds.

A result is never a silent failure: ``status`` is ``"ok"``, ``"violated"`` (some run has stlpy
robustness < 0), ``"infeasible"`` (the tree's root excludes z₀: ``message`` names the tube that
empties, from :func:`~hierstl.ttlt.explain_unsatisfiable`; or the MILP certifies it),
``"no design"`` (no admissible interface at this speed), ``"inputs outside U"``, ``"solver
failed"``, ``"timeout"`` or ``"not supported"`` (the construction refuses the formula, named).

Horizon. stlpy's horizons are short for a certified abstraction: reaching D output units in T
steps needs speed s ≳ D / T, hence ε ≳ √2 D / T, while the 1 × 1 regions need ε < 0.5.
``T=`` builds the same benchmark with another horizon (stlpy's classes take T as a parameter);
:data:`STRETCHED_T` lists the horizons the book and the benchmark use next to stlpy's.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hierstl.sets import Polytope
from hierstl.stl import Always, And, Atom, Eventually, Formula, Interval, Or, RegionFunction, Until

from ._stlpy_formula import StlpyConversionError, from_stlpy
from ._stlpy_setup import StlpyTrackingDesign, design_stlpy_tracking, system_from_stlpy

__all__ = [
    "BACKENDS",
    "SCENARIOS",
    "SETUPS",
    "STRETCHED_T",
    "ScenarioResult",
    "ScenarioSetup",
    "StlpyConversionError",
    "StlpyTrackingDesign",
    "design_stlpy_tracking",
    "from_stlpy",
    "run_scenario",
    "stlpy_robustness",
    "system_from_stlpy",
]

SCENARIOS = ("reach_avoid", "either_or", "narrow_passage", "random_multitarget", "door_puzzle",
             "stepping_stones", "nonlinear_reach_avoid")
BACKENDS = ("ttlt", "milp", "gradient", "direct")


@dataclass(frozen=True)
class ScenarioSetup:
    """One stlpy benchmark with the parameters of its example script.

    Attributes
    ----------
    name : str
    make : callable
        ``make(T)`` → the stlpy benchmark object (``GetSpecification``, ``GetSystem``).
    T : int
        Horizon of the example script.
    x0 : tuple
        Initial state of the example script.
    u_min, u_max, x_min, x_max : tuple
        Input and state bounds of the example script.
    speed : float
        Our default half-width s of U′ = [−s, s]² (chosen, documented in the book).
    example : str
        Which stlpy example script the numbers come from, and what we changed.
    """

    name: str
    make: Callable[[int], Any]
    T: int
    x0: tuple[float, ...]
    u_min: tuple[float, ...]
    u_max: tuple[float, ...]
    x_min: tuple[float, ...]
    x_max: tuple[float, ...]
    speed: float
    example: str
    defaults: tuple[tuple[str, Any], ...] = ()


def _make_reach_avoid(T: int) -> Any:
    from stlpy.benchmarks import ReachAvoid
    return ReachAvoid((7, 8, 8, 9), (3, 5, 4, 6), T)


def _make_either_or(T: int) -> Any:
    from stlpy.benchmarks import EitherOr
    return EitherOr((7, 8, 8, 9), (1, 2, 6, 7), (7, 8, 4.5, 5.5), (3, 5, 4, 6), T, 5)


def _make_narrow_passage(T: int) -> Any:
    from stlpy.benchmarks import NarrowPassage
    return NarrowPassage(T)


def _make_random_multitarget(T: int) -> Any:
    from stlpy.benchmarks import RandomMultitarget
    state = np.random.get_state()  # noqa: NPY002 - stlpy seeds numpy's global generator
    try:
        return RandomMultitarget(1, 5, 2, T, seed=0)
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _make_door_puzzle(T: int) -> Any:
    from stlpy.benchmarks import DoorPuzzle
    return DoorPuzzle(T, 2)


def _make_stepping_stones(T: int) -> Any:
    from stlpy.benchmarks import SteppingStones
    state = np.random.get_state()  # noqa: NPY002 - stlpy seeds the legacy global
    try:
        return SteppingStones(15, T, seed=1)
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _make_nonlinear_reach_avoid(T: int) -> Any:
    from stlpy.benchmarks import NonlinearReachAvoid
    return NonlinearReachAvoid((7.5, 8.5), 0.75, (3.5, 5), 1.5, T)


_U5 = ((-0.5, -0.5), (0.5, 0.5))
_X10 = ((0.0, 0.0, -1.0, -1.0), (10.0, 10.0, 1.0, 1.0))

#: The seven scenarios with the parameters of stlpy's example scripts.
SETUPS: dict[str, ScenarioSetup] = {
    "reach_avoid": ScenarioSetup(
        "reach_avoid", _make_reach_avoid, 10, (1.0, 2.0, 0.0, 0.0), *_U5, *_X10, 0.2,
        "examples/reach_avoid.py (it defines u and x bounds but does not add them; we use them)"),
    "either_or": ScenarioSetup(
        "either_or", _make_either_or, 20, (2.0, 2.0, 0.0, 0.0), *_U5, *_X10, 0.2,
        "examples/either_or.py (T = 20, dwell 5)"),
    "narrow_passage": ScenarioSetup(
        "narrow_passage", _make_narrow_passage, 25, (3.0, 3.6, 0.0, 0.0), *_U5, *_X10, 0.1,
        "examples/narrow_passage.py"),
    "random_multitarget": ScenarioSetup(
        "random_multitarget", _make_random_multitarget, 25, (5.0, 2.0, 0.0, 0.0), *_U5, *_X10,
        0.2, "examples/multitarget.py (1 obstacle, 5 groups of 2 targets, seed 0)",
        (("max_branches", 120), ("overlap", "orders"))),
    "door_puzzle": ScenarioSetup(
        "door_puzzle", _make_door_puzzle, 25, (6.0, 1.0, 0.0, 0.0), *_U5,
        (0.0, 0.0, -2.0, -2.0), (15.0, 10.0, 2.0, 2.0), 0.2,
        "examples/door_puzzle.py (N = 2 key-door pairs)"),
    "stepping_stones": ScenarioSetup(
        "stepping_stones", _make_stepping_stones, 15, (2.0, 1.3, 0.0, 0.0), *_U5, *_X10, 0.1,
        "examples/stepping_stones.py (15 stones, seed 1)"),
    "nonlinear_reach_avoid": ScenarioSetup(
        "nonlinear_reach_avoid", _make_nonlinear_reach_avoid, 15, (1.0, 2.0, 0.0),
        (-10.0, -5.0), (10.0, 5.0), (-10.0, -10.0, -2 * math.pi), (10.0, 10.0, 2 * math.pi),
        1.0, "examples/nonlinear_reach_avoid.py (Unicycle dt = 0.1; we allow reverse speed, "
        "u_min = (-10, -5) instead of (0, -5): the look-ahead interface needs it)"),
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

    def row(self) -> dict[str, Any]:
        """Plain scalars for a tidy table (the campaign's row)."""
        return {
            "scenario": self.scenario, "backend": self.backend, "seed": int(self.seed),
            "w_bar": float(self.w_bar), "eps": float(self.eps), "n_runs": self.n_runs,
            "success": self.success, "success_rate": self.success_rate,
            "worst_robustness": self.worst_robustness,
            "construct_seconds": float(self.construct_seconds),
            "online_seconds": float(self.online_seconds), "total_seconds": self.total_seconds,
            "status": self.status, "message": self.message,
        }


# ----------------------------------------------------------------------------------------------
# stlpy's oracle
# ----------------------------------------------------------------------------------------------
def stlpy_robustness(spec: Any, sys: Any, x: Any, u: Any) -> np.ndarray:
    """stlpy's ``spec.robustness(y, 0)`` for each run of x (B, T+1, n_x), u (B, T, n_u).

    y_t = stlpy's ``sys.g(x_t, u_t)`` (vectorized for linear systems: C x + D u), u_T := u_{T−1}.
    """
    from stlpy.systems import LinearSystem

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
# run_scenario
# ----------------------------------------------------------------------------------------------
_OPTIONS = {"T", "speed", "max_branches", "ball_facets", "overlap", "rule", "gain", "max_step",
            "lookahead", "milp_time_limit", "direct_cap", "disturbances"}


def _check_args(scenario: Any, backend: Any, n_runs: Any, w_bar: Any, options: dict) -> float:
    if scenario not in SCENARIOS:
        raise ValueError(f"run_scenario: unknown scenario {scenario!r}; known: "
                         f"{', '.join(SCENARIOS)}")
    if backend not in BACKENDS:
        raise ValueError(f"run_scenario: unknown backend {backend!r}; known: "
                         f"{', '.join(BACKENDS)}")
    if isinstance(n_runs, bool) or not isinstance(n_runs, int | np.integer) or n_runs < 1:
        raise ValueError(f"run_scenario: n_runs must be an int >= 1, got {n_runs!r}")
    unknown = sorted(set(options) - _OPTIONS)
    if unknown:
        raise TypeError(f"run_scenario: unknown option(s) {unknown}; known: {sorted(_OPTIONS)}")
    try:
        w = float(w_bar)
    except (TypeError, ValueError):
        raise ValueError(f"run_scenario: w_bar must be a number >= 0, got {w_bar!r}") from None
    if not (math.isfinite(w) and w >= 0):
        raise ValueError(f"run_scenario: w_bar must be finite and >= 0, got {w_bar!r}")
    T = options.get("T")
    if T is not None and (isinstance(T, bool) or not isinstance(T, int | np.integer) or T < 1):
        raise ValueError(f"run_scenario: T must be an int >= 1, got {T!r}")
    return w


def _workspace_formula(lo: np.ndarray, hi: np.ndarray) -> Formula:
    """p ∈ [lo, hi] (the example's position bounds) as one region atom."""
    A = np.vstack([np.eye(2), -np.eye(2)])
    b = np.concatenate([hi, -lo])
    return Atom(RegionFunction(tuple(map(tuple, A)), tuple(b), name="workspace"),
                name="workspace")


def _split_eventually_or(f: Formula) -> Formula:
    """F_I (φ₁ ∨ … ∨ φ_m) → F_I φ₁ ∨ … ∨ F_I φ_m for top-level conjuncts whose disjuncts are
    temporal (EitherOr's F (G T₁ ∨ G T₂)); exact (a max of maxima), and a shape the tTLT
    builds (a top-level disjunction: one branch per disjunct)."""
    def split(c: Formula) -> Formula:
        if (isinstance(c, Eventually) and isinstance(c.child, Or)
                and all(_is_temporal(d) for d in c.child.children)):
            return Or(tuple(Eventually(d, c.interval) for d in c.child.children))
        return c

    if isinstance(f, And):
        return And(tuple(split(c) for c in f.children))
    return split(f)


def _is_temporal(f: Formula) -> bool:
    if isinstance(f, Always | Eventually | Until):
        return True
    return any(_is_temporal(c) for c in getattr(f, "children", ()))


@dataclass
class _Problem:
    setup: ScenarioSetup
    T: int
    spec: Any
    sys: Any
    concrete: Any
    abstract: Any
    interface: Any
    eps: float
    phi: Formula
    phi_syn: Formula
    workspace: Polytope
    z0: np.ndarray
    x0: np.ndarray
    design_seconds: float
    rule_kw: dict
    certificate: Any
    ball_facets: int = 64


def _problem(name: str, w: float, options: dict) -> _Problem | tuple[str, str, float]:
    from hierstl.examples.double_integrator import single_integrator

    setup = SETUPS[name]
    T = int(options.get("T") or setup.T)
    bench = setup.make(T)
    spec, sys = bench.GetSpecification(), bench.GetSystem()
    speed = float(options.get("speed", setup.speed))
    U = Polytope.box(np.array(setup.u_min), np.array(setup.u_max))
    lo, hi = np.array(setup.x_min[:2]), np.array(setup.x_max[:2])
    workspace = Polytope.box(lo, hi)
    t0 = time.perf_counter()
    rule_kw = {"rule": options.get("rule", "goal"), "gain": options.get("gain", 1.0),
               "max_step": options.get("max_step")}
    if name == "nonlinear_reach_avoid":
        from hierstl.examples.unicycle import certify_unicycle, unicycle_interface

        ell = float(options.get("lookahead", 0.35))
        concrete = system_from_stlpy(sys, U, w, lookahead=ell)
        dt = float(sys.dt)
        abstract = single_integrator(2, dt, speed)
        gain = 1.0
        probe = certify_unicycle(concrete, abstract, 1.0, gain)
        eps_h = max(probe.min_eps, 1e-6)
        cert = certify_unicycle(concrete, abstract, eps_h, gain)
        eps = eps_h + ell
        interface = unicycle_interface(concrete, gain)
        if not cert.certified:
            return ("no design", f"unicycle certificate fails at speed {speed:g}, l = {ell:g}: "
                    f"{cert}", time.perf_counter() - t0)
        phi = from_stlpy(spec, outputs=(0, 1), exact_robustness=False)
        th0 = float(setup.x0[2])
        z0 = np.array(setup.x0[:2]) + ell * np.array([math.cos(th0), math.sin(th0)])
        x0 = np.array(setup.x0, float)
        workspace = Polytope.box(np.zeros(2), 10.0 * np.ones(2))  # ours: plan in [0, 10]²
        lo, hi = np.zeros(2), 10.0 * np.ones(2)
        facets = 16
    else:
        facets = 64
        concrete = system_from_stlpy(sys, U, w, outputs=(0, 1))
        abstract = single_integrator(2, 1.0, speed)
        try:
            design = design_stlpy_tracking(concrete, abstract)
        except ValueError as exc:
            return ("no design", str(exc), time.perf_counter() - t0)
        cert = design.certificate
        eps = math.ceil(cert.eps * 1e4) / 1e4
        interface = design.interface
        phi = from_stlpy(spec, outputs=(0, 1))
        z0 = np.array(setup.x0[:2], float)
        x0 = np.array(setup.x0, float)
    ws = _workspace_formula(lo, hi)
    phi_syn = And((_split_eventually_or(phi), Always(ws, Interval(0, T))))
    return _Problem(setup, T, spec, sys, concrete, abstract, interface, float(eps), phi,
                    phi_syn, workspace, z0, x0, time.perf_counter() - t0, rule_kw, cert, facets)


def run_scenario(scenario: str, n_runs: int = 100, seed: int = 0, backend: str = "ttlt",
                 w_bar: float = 0.01, **options: Any) -> ScenarioResult:
    """Run one stlpy scenario with one backend (module docstring).

    Parameters
    ----------
    scenario : str
        One of :data:`SCENARIOS`.
    n_runs : int
        Disturbance realizations (closed-loop runs).
    seed : int
        Seed of the disturbance realizations.
    backend : str
        One of :data:`BACKENDS`.
    w_bar : float
        W = [−w̄, w̄]^{n_x}; 0 reproduces stlpy's deterministic setting.
    **options
        ``T`` (horizon; default the example's), ``speed`` (half-width of U′; default
        :attr:`ScenarioSetup.speed`), ``rule``/``gain``/``max_step`` (online choice rule),
        ``lookahead`` (unicycle ℓ, default 0.5), ``milp_time_limit`` (s, default 60),
        ``direct_cap`` (s, default 60), ``disturbances`` ("uniform" default, "extreme").

    Returns
    -------
    ScenarioResult

    Raises
    ------
    ValueError, TypeError
        Unknown scenario/backend/option names (the known ones are listed), bad numbers.
    """
    w = _check_args(scenario, backend, n_runs, w_bar, options)
    options = {**dict(SETUPS[scenario].defaults), **options}
    n_runs, seed = int(n_runs), int(seed)
    disturbances = options.get("disturbances", "uniform")
    if backend == "gradient":
        return _run_gradient(scenario, n_runs, seed, w, options, disturbances)
    prob = _problem(scenario, w, options)
    T = int(options.get("T") or SETUPS[scenario].T)
    speed = float(options.get("speed", SETUPS[scenario].speed))
    if isinstance(prob, tuple):
        status, msg, dsec = prob
        return _empty(scenario, backend, seed, w, math.nan, T, status, msg, dsec, speed)
    if backend == "direct":
        return _run_direct(prob, scenario, n_runs, seed, w, options, disturbances)
    return _run_hierarchical(prob, scenario, backend, n_runs, seed, w, options, disturbances)


def _empty(scenario: str, backend: str, seed: int, w: float, eps: float, T: int, status: str,
           message: str, design_seconds: float = 0.0, speed: float = math.nan,
           construct_seconds: float = 0.0, n_x: int = 4, n_u: int = 2) -> ScenarioResult:
    return ScenarioResult(scenario, backend, seed, w, eps, T, np.zeros((0, T + 1, n_x)),
                          np.zeros((0, T, n_u)), np.zeros(0), np.zeros(0, bool),
                          construct_seconds, 0.0, status, message, design_seconds, speed)


def _verdict(rho: np.ndarray, u_ok: np.ndarray) -> tuple[str, str]:
    bad = int(np.sum(rho < 0))
    if not np.all(u_ok):
        return "inputs outside U", f"{int(np.sum(~u_ok))} of {u_ok.size} runs leave U"
    if bad:
        return "violated", f"{bad} of {rho.size} runs have stlpy robustness < 0"
    return "ok", f"all {rho.size} runs satisfy the spec (stlpy robustness >= {rho.min():.4g})"


def _run_hierarchical(prob: _Problem, scenario: str, backend: str, n_runs: int, seed: int,
                      w: float, options: dict, disturbances: str) -> ScenarioResult:
    from hierstl.hierarchy import closed_loop
    from hierstl.milp import (
        MilpError,
        MilpHierarchicalController,
        MilpInfeasibleError,
        milp_initialize,
    )
    from hierstl.ttlt import UnsupportedFormulaError
    from hierstl.ttlt.online import InfeasibleStepError, NotSatisfiableError

    note = ""
    common = dict(design_seconds=prob.design_seconds, speed=float(prob.abstract.V.bounds()[1][0]),
                  n_x=prob.concrete.n_x, n_u=prob.concrete.n_u)
    t0 = time.perf_counter()
    try:
        if backend == "ttlt":
            ctrl, note = _ttlt_controller(prob, options)
        else:
            program = milp_initialize(prob.abstract, prob.phi_syn, prob.eps,
                                      time_limit=float(options.get("milp_time_limit", 60.0)),
                                      objective="feasibility", input_weight=0.0)
            ctrl = MilpHierarchicalController(program, prob.concrete, prob.abstract,
                                              prob.interface)
    except (UnsupportedFormulaError, MilpError) as exc:
        return _empty(scenario, backend, seed, w, prob.eps, prob.T, "not supported", str(exc),
                      construct_seconds=time.perf_counter() - t0, **common)
    t1 = time.perf_counter()
    try:
        res = closed_loop(ctrl, prob.z0, prob.T, x0=prob.x0, n_runs=n_runs,
                          disturbances=disturbances, seed=seed, eps=prob.eps, formula=prob.phi)
    except (NotSatisfiableError, MilpInfeasibleError) as exc:
        return _empty(scenario, backend, seed, w, prob.eps, prob.T, "infeasible", _one_line(exc),
                      construct_seconds=time.perf_counter() - t0, **common)
    except InfeasibleStepError as exc:
        return _empty(scenario, backend, seed, w, prob.eps, prob.T, "infeasible step",
                      _one_line(exc), construct_seconds=t1 - t0, **common)
    t2 = time.perf_counter()
    c = res.concrete
    # MILP solves at k = 0 inside the closed loop: count that solve as its construction
    if backend == "milp":
        construct, online = t2 - t0, 0.0
    else:
        construct, online = t1 - t0, t2 - t1
    rho = stlpy_robustness(prob.spec, prob.sys, c.x, c.u)
    status, msg = _verdict(rho, c.u_in_U)
    msg += (f"; eps = {prob.eps:g}, max ||y - q|| = {c.max_error.max():.4g}, rho^(phi^eps)(q) = "
            f"{res.abstract.rho_eps:.4g}{note}")
    return ScenarioResult(scenario, backend, seed, w, prob.eps, prob.T, c.x, c.u, rho,
                          np.asarray(c.u_in_U, bool), construct, online, status, msg,
                          prob.design_seconds, common["speed"],
                          {"q": res.abstract.q, "max_error": float(c.max_error.max())})


def _ttlt_controller(prob: _Problem, options: dict) -> tuple[Any, str]:
    """Algorithm 1 + the controller. ``overlap="auto"`` lets the construction pick the general
    (exact) construction for overlapping tasks; where the online synthesis cannot run on that
    tree yet (no sequenced plan), the completion orders (sound, INNER) are built instead and
    the message says so."""
    from hierstl.hierarchy import HierarchicalController, initialize

    kw: dict[str, Any] = {k: int(options[k]) for k in ("max_branches", "ball_facets")
                          if k in options}
    kw.setdefault("ball_facets", prob.ball_facets)
    overlap = options.get("overlap", "auto")
    tree = initialize(prob.abstract, prob.phi_syn, prob.eps, domain=prob.workspace,
                      overlap=overlap, **kw)
    try:
        return HierarchicalController(tree, prob.concrete, prob.abstract, prob.interface,
                                      **prob.rule_kw), ""
    except TypeError as exc:
        if overlap != "auto" or "plan" not in str(exc):
            raise
    tree = initialize(prob.abstract, prob.phi_syn, prob.eps, domain=prob.workspace,
                      overlap="orders", **kw)
    return (HierarchicalController(tree, prob.concrete, prob.abstract, prob.interface,
                                   **prob.rule_kw),
            "; built with overlap='orders' (the online synthesis does not run on the general "
            "construction's tree yet)")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _run_gradient(scenario: str, n_runs: int, seed: int, w: float, options: dict,
                  disturbances: str) -> ScenarioResult:
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):  # stlpy prints warnings about Drake/Gurobi
        from stlpy.solvers import ScipyGradientSolver

    setup = SETUPS[scenario]
    T = int(options.get("T") or setup.T)
    bench = setup.make(T)
    spec, sys = bench.GetSpecification(), bench.GetSystem()
    x0 = np.array(setup.x0, float)
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        solver = ScipyGradientSolver(spec, sys, x0, T + 1, verbose=False)
        _, u, _, _ = solver.Solve()
    t1 = time.perf_counter()
    n_x, n_u = len(setup.x0), len(setup.u_min)
    if u is None:
        return _empty(scenario, "gradient", seed, w, math.nan, T, "solver failed",
                      "scipy.optimize.minimize (SLSQP) did not converge", construct_seconds=t1 - t0,
                      n_x=n_x, n_u=n_u)
    U = Polytope.box(np.array(setup.u_min), np.array(setup.u_max))
    W = Polytope.box(-w * np.ones(n_x), w * np.ones(n_x))
    from hierstl.systems import sample_disturbances, set_contains

    useq = np.asarray(u, float).T[:T]  # (T, n_u)
    wseq = sample_disturbances(W, n_runs, T, disturbances, seed)
    x = np.empty((n_runs, T + 1, n_x))
    x[:, 0] = x0
    for k in range(T):
        x[:, k + 1] = np.array([np.asarray(sys.f(x[b, k], useq[k]), float)
                                for b in range(n_runs)]) + wseq[:, k]
    uu = np.broadcast_to(useq, (n_runs, T, n_u)).copy()
    t2 = time.perf_counter()
    u_ok = np.all(set_contains(U, uu, 1e-9), axis=1)
    rho = stlpy_robustness(spec, sys, x, uu)
    status, msg = _verdict(rho, u_ok)
    msg += f"; worst stlpy robustness {rho.min():.4g} (ignoring U)"
    if not np.all(u_ok):
        msg += f" (max |u| = {np.abs(useq).max():.3g}; ScipyGradientSolver supports no bounds)"
    return ScenarioResult(scenario, "gradient", seed, w, math.nan, T, x, uu, rho, u_ok,
                          t1 - t0, t2 - t1, status, msg)


def _direct_job(prob: _Problem, n_runs: int, seed: int, disturbances: str) -> dict:
    from hierstl.systems import sample_disturbances, set_contains
    from hierstl.ttlt import construct_concrete
    from hierstl.ttlt.online import OnlineSynthesizer

    t0 = time.perf_counter()
    tree = construct_concrete(prob.concrete, prob.phi_syn, domain=prob.workspace)
    syn = OnlineSynthesizer(tree, rule="goal", gain=1.0)
    t1 = time.perf_counter()
    con = prob.concrete
    w = sample_disturbances(con.W, n_runs, prob.T, disturbances, seed)
    x = np.empty((n_runs, prob.T + 1, con.n_x))
    u = np.empty((n_runs, prob.T, con.n_u))
    for b in range(n_runs):
        x[b, 0] = prob.x0
        progress = syn.initial_progress(prob.x0)
        for k in range(prob.T):
            u[b, k], progress, _ = syn.step(x[b, k], k, progress)
            x[b, k + 1] = con.f(x[b, k], u[b, k], w[b, k])
    t2 = time.perf_counter()
    return {"x": x, "u": u, "u_ok": np.all(set_contains(con.U, u, 1e-9), axis=1),
            "construct": t1 - t0, "online": t2 - t1}


def _direct_child(conn: Any, prob: _Problem, n_runs: int, seed: int, disturbances: str) -> None:
    try:
        conn.send(("ok", _direct_job(prob, n_runs, seed, disturbances)))
    except Exception as exc:
        conn.send(("error", f"{type(exc).__name__}: {_one_line(exc)}"))
    finally:
        conn.close()


def _run_direct(prob: _Problem, scenario: str, n_runs: int, seed: int, w: float,
                options: dict, disturbances: str) -> ScenarioResult:
    cap = float(options.get("direct_cap", 60.0))
    n_x, n_u = prob.concrete.n_x, prob.concrete.n_u
    t0 = time.perf_counter()
    if multiprocessing.current_process().daemon:  # e.g. inside a Dask worker: no children
        try:
            out: Any = ("ok", _direct_job(prob, n_runs, seed, disturbances))
        except Exception as exc:
            out = ("error", f"{type(exc).__name__}: {_one_line(exc)}")
    else:
        ctx = multiprocessing.get_context("fork")
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_direct_child, args=(child, prob, n_runs, seed, disturbances))
        proc.start()
        child.close()
        out = parent.recv() if parent.poll(cap) else None
        if proc.is_alive():
            proc.kill()
        proc.join()
    if out is None:
        return _empty(scenario, "direct", seed, w, 0.0, prob.T, "timeout",
                      f"robust tTLT on the {n_x}-D system not finished within the cap of "
                      f"{cap:g} s", construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    if out[0] == "error":
        kind = "infeasible" if "NotSatisfiable" in out[1] else "not supported"
        return _empty(scenario, "direct", seed, w, 0.0, prob.T, kind, out[1],
                      construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    job = out[1]
    rho = stlpy_robustness(prob.spec, prob.sys, job["x"], job["u"])
    status, msg = _verdict(rho, job["u_ok"])
    return ScenarioResult(scenario, "direct", seed, w, 0.0, prob.T, job["x"], job["u"], rho,
                          job["u_ok"], job["construct"], job["online"], status, msg)
