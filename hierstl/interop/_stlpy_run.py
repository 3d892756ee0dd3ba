"""run_scenario, side_by_side and the U′ vs ε helpers of :mod:`hierstl.interop.stlpy` (module
docstring there)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stlpy.systems import DoubleIntegrator

from hierstl.errors import NoDesignError, StlpySolverError
from hierstl.examples.double_integrator import single_integrator
from hierstl.sets import Polytope

from ._stlpy_backends import (
    empty_result,
    problem,
    run_direct,
    run_gradient,
    run_hierarchical,
    run_micp,
)
from ._stlpy_scenarios import (
    BACKENDS,
    SCENARIOS,
    SETUPS,
    STRETCHED_T,
    ScenarioResult,
    ScenarioSetup,
    custom_setup,
)
from ._stlpy_setup import design_stlpy_tracking, system_from_stlpy

__all__ = ["OPTIONS", "epsilon_for_speed", "largest_w_bar", "run_scenario", "side_by_side",
           "speed_lower_bound"]

# ----------------------------------------------------------------------------------------------
# run_scenario
# ----------------------------------------------------------------------------------------------
#: The names of run_scenario's ``**options``.
OPTIONS = frozenset({"T", "speed", "max_branches", "ball_facets", "overlap", "rule", "gain",
                     "max_step", "lookahead", "milp_time_limit", "direct_cap", "gradient_cap",
                     "disturbances", "scenario_seed", "micp_time_limit", "micp_step_limit",
                     "mpc_cap", "spec", "sys", "x0", "u_min", "u_max", "x_min", "x_max"})
_GIVEN = ("spec", "sys", "x0", "u_min", "u_max", "x_min", "x_max")


def _check_args(scenario: Any, backend: Any, n_runs: Any, seed: Any, w_bar: Any,
                options: dict) -> float:
    if isinstance(scenario, str) and scenario not in SCENARIOS:
        raise ValueError(f"run_scenario: unknown scenario {scenario!r}; known: "
                         f"{', '.join(SCENARIOS)}, or an stlpy benchmark object, or None with "
                         "spec=, sys=, x0=, T=")
    if backend not in BACKENDS:
        raise ValueError(f"run_scenario: unknown backend {backend!r}; known: "
                         f"{', '.join(BACKENDS)}")
    if isinstance(n_runs, bool) or not isinstance(n_runs, int | np.integer) or n_runs < 1:
        raise ValueError(f"run_scenario: n_runs must be an int >= 1, got {n_runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"run_scenario: seed must be an int, got {seed!r}")
    unknown = sorted(set(options) - OPTIONS)
    if unknown:
        raise TypeError(f"run_scenario: unknown option(s) {unknown}; known: {sorted(OPTIONS)}")
    try:
        w = float(w_bar)
    except (TypeError, ValueError):
        raise ValueError(f"run_scenario: w_bar must be a number >= 0, got {w_bar!r}") from None
    if not (math.isfinite(w) and w >= 0):
        raise ValueError(f"run_scenario: w_bar must be finite and >= 0, got {w_bar!r}")
    T = options.get("T")
    if T is not None and (isinstance(T, bool) or not isinstance(T, int | np.integer) or T < 1):
        raise ValueError(f"run_scenario: T must be an int >= 1, got {T!r}")
    if backend == "gradient_stlpy" and w != 0:
        raise ValueError("run_scenario: backend 'gradient_stlpy' is stlpy's own setting, w_bar "
                         f"= 0 (got {w_bar!r}); use backend 'gradient' with a disturbance")
    return w


def _setup_of(scenario: Any, options: dict) -> ScenarioSetup:
    """The :class:`ScenarioSetup` of a name, of an stlpy benchmark object (with ``x0=`` and the
    bounds as options) or of ``spec=``/``sys=`` options (scenario None)."""
    if isinstance(scenario, str):
        given = sorted(k for k in _GIVEN if k in options)
        if given:
            raise ValueError(f"run_scenario: {given} apply to a problem of your own; the named "
                             f"scenario {scenario!r} keeps its example script's values")
        return SETUPS[scenario]
    if scenario is None:
        if options.get("spec") is None or options.get("sys") is None:
            raise StlpySolverError("run_scenario: scenario=None needs spec= and sys= (stlpy "
                                   "objects) plus x0=, T= and the bounds")
        spec, sys, name = options["spec"], options["sys"], "custom"
    elif hasattr(scenario, "GetSpecification") and hasattr(scenario, "GetSystem"):
        spec, sys, name = scenario.GetSpecification(), scenario.GetSystem(), \
            type(scenario).__name__
        for k in ("spec", "sys"):
            if k in options:
                raise ValueError(f"run_scenario: {k}= given together with the benchmark object "
                                 f"{name} (which has its own)")
    else:
        raise StlpySolverError(f"run_scenario: scenario must be a name ({', '.join(SCENARIOS)}),"
                               f" an stlpy benchmark object (GetSpecification, GetSystem) or "
                               f"None with spec=/sys=; got {type(scenario).__name__}")
    T = options.get("T", getattr(scenario, "T", None))
    if T is None:
        raise StlpySolverError("run_scenario: T= is required (the horizon of your spec)")
    if options.get("x0") is None:
        raise StlpySolverError("run_scenario: x0= is required for a problem of your own (stlpy "
                               "benchmarks carry no initial state)")
    return custom_setup(spec, sys, options["x0"], T, options, name)


def run_scenario(scenario: Any, n_runs: int = 100, seed: int = 0, backend: str = "ttlt",
                 w_bar: float = 0.01, **options: Any) -> ScenarioResult:
    """Run one stlpy scenario with one backend (module docstring).

    Parameters
    ----------
    scenario : str, stlpy benchmark object or None
        One of :data:`SCENARIOS` (the example script's parameters), an stlpy benchmark object
        of your own (``GetSpecification``/``GetSystem``; pass ``x0``, the bounds and, unless
        the object has ``T``, ``T`` as options), or None with ``spec=`` and ``sys=``.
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
        ``lookahead`` (unicycle ℓ, default 0.35), ``milp_time_limit`` (s, default 60),
        ``direct_cap`` and ``gradient_cap`` (s, defaults 60 and 120: run in a child process,
        status "timeout" past it), ``max_branches``, ``ball_facets``, ``overlap`` (passed to the
        tTLT construction), ``disturbances`` ("uniform" default, "extreme"),
        ``scenario_seed`` (RandomMultitarget/SteppingStones: the seed stlpy generates the
        regions with; default the example's 0 resp. 1 — ``seed`` is the disturbance seed),
        ``micp_time_limit`` (s per MICP solve, default 60), ``micp_step_limit`` (s per MPC
        re-plan, default ``micp_time_limit``), ``mpc_cap`` (s for all MPC runs, default 1800),
        and for a problem of your own ``spec``, ``sys``, ``x0``, ``u_min``, ``u_max``,
        ``x_min``, ``x_max`` (all of :data:`OPTIONS`).

    Returns
    -------
    ScenarioResult

    Raises
    ------
    ValueError, TypeError
        Unknown scenario/backend/option names (the known ones are listed), bad numbers.
    StlpySolverError
        A problem of your own that lacks x0, T or bounds, or that the backend cannot take.
    """
    w = _check_args(scenario, backend, n_runs, seed, w_bar, options)
    setup = _setup_of(scenario, options)
    options = {**dict(setup.defaults), **{k: v for k, v in options.items() if k not in _GIVEN}}
    n_runs, seed = int(n_runs), int(seed)
    disturbances = options.get("disturbances", "uniform")
    if backend in ("gradient", "gradient_stlpy"):
        return run_gradient(setup, n_runs, seed, w, options, disturbances,
                            stlpy_setting=backend == "gradient_stlpy")
    if backend in ("micp", "micp_mpc"):
        return run_micp(setup, n_runs, seed, w, options, disturbances, backend == "micp_mpc")
    try:
        prob = problem(setup, w, options)
    except NoDesignError as exc:
        return empty_result(setup.name, backend, seed, w, math.nan, int(options.get("T") or
                            setup.T), "no design", str(exc), exc.seconds,
                            float(options.get("speed", setup.speed)))
    if backend == "direct":
        return run_direct(prob, setup.name, n_runs, seed, w, options, disturbances)
    return run_hierarchical(prob, setup.name, backend, n_runs, seed, w, options, disturbances)


# ----------------------------------------------------------------------------------------------
# the U′ vs ε trade-off and the side-by-side table
# ----------------------------------------------------------------------------------------------
def _targets(name: str, bench: Any) -> list[list[tuple[float, float, float, float]]]:
    """Groups of boxes (xmin, xmax, ymin, ymax): some box of every group must be reached."""
    if name == "reach_avoid":
        return [[bench.goal_bounds]]
    if name == "either_or":
        return [[bench.target_one, bench.target_two], [bench.goal]]
    if name == "narrow_passage":
        return [list(bench.goals)]
    if name == "random_multitarget":
        return [list(g) for g in bench.targets]
    if name == "door_puzzle":
        return [[bench.key1_bounds], [bench.key2_bounds], [bench.goal_bounds]]
    if name == "stepping_stones":
        return [[bench.target]]
    (cx, cy), r = bench.goal_center, bench.goal_radius
    return [[(cx - r, cx + r, cy - r, cy + r)]]  # the disk's bounding box (a lower bound)


def speed_lower_bound(scenario: str, T: int | None = None) -> float:
    """A lower bound on the abstract speed (output units per step, per axis) any plan needs:
    max over the must-reach target groups of min over the group of the Chebyshev distance
    from κ(z₀) ≈ p₀ to the target box, divided by the horizon T (steps).

    Every run satisfying the spec reaches one box of each group by step T, and Σ′ moves at
    most ``speed`` per axis and step (U′ = [−s, s]²) — shrinking targets by ε only increases
    the distance, so the bound holds for φ^ε too.
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"speed_lower_bound: unknown scenario {scenario!r}; known: "
                         f"{', '.join(SCENARIOS)}")
    setup = SETUPS[scenario]
    T = int(T or setup.T)
    assert setup.make is not None  # every named scenario has its benchmark class
    bench = setup.make(T)
    p0 = np.array(setup.x0[:2], float)

    def cheb(box: tuple[float, float, float, float]) -> float:
        dx = max(box[0] - p0[0], 0.0, p0[0] - box[1])
        dy = max(box[2] - p0[1], 0.0, p0[1] - box[3])
        return max(dx, dy)

    need = max(min(cheb(b) for b in group) for group in _targets(scenario, bench))
    return need / T


def epsilon_for_speed(speed: float, w_bar: float = 0.01) -> float:
    """The certified ε of our interface for stlpy's DoubleIntegrator(2) tracking the single
    integrator with U′ = [−speed, speed]² under W = [−w̄, w̄]⁴ (inf if no design)."""
    con = system_from_stlpy(_double_integrator(), Polytope.box([-0.5, -0.5], [0.5, 0.5]),
                            float(w_bar), outputs=(0, 1))
    try:
        return float(design_stlpy_tracking(con, single_integrator(2, 1.0, speed)).certificate.eps)
    except ValueError:
        return math.inf


def _double_integrator() -> Any:
    return DoubleIntegrator(2)


def side_by_side(scenarios: Any = SCENARIOS, backends: Any = BACKENDS, *, n_runs: int = 100,
                 seed: int = 0, w_bar: float = 0.01, horizons: Any = ("stlpy", "stretched"),
                 skip: Any = (), **options: Any) -> list[dict]:
    """One :meth:`ScenarioResult.row` per scenario × horizon × backend, measured in this run.

    Parameters
    ----------
    scenarios, backends : sequences of names
    horizons : sequence of "stlpy" (the example's T), "stretched" (:data:`STRETCHED_T`) or ints
    skip : sequence of (scenario, horizon, backend) triples not to run (``"*"`` matches any)
    **options
        Passed to :func:`run_scenario`.

    Each row also carries ``T``, ``horizon`` and ``speed``.
    """
    rows = []
    for name in scenarios:
        for hz in horizons:
            T = SETUPS[name].T if hz == "stlpy" else STRETCHED_T[name] if hz == "stretched" \
                else int(hz)
            for be in backends:
                if any(all(p in ("*", v) for p, v in zip(pat, (name, hz, be), strict=True))
                       for pat in skip):
                    continue
                res = run_scenario(name, n_runs=n_runs, seed=seed, backend=be, w_bar=w_bar,
                                   T=T, **options)
                row = res.row()
                row.update(T=res.T, horizon=str(hz), speed=float(res.speed))
                rows.append(row)
    return rows


def largest_w_bar(scenario: str, backend: str = "ttlt", *, hi: float = 0.1, tol: float = 0.0025,
                  **options: Any) -> tuple[float | None, str]:
    """The largest w̄ in [0, hi] (to ``tol``) at which ``run_scenario`` succeeds, by bisection.

    Success is monotone in w̄ for the hierarchical backends: a larger W gives a larger certified
    ε, a tighter φ^ε and smaller tubes. Each probe runs 3 closed-loop runs (extreme
    disturbances) and stlpy's verdict.

    Returns
    -------
    (w̄, message)
        ``None`` and the reason at w̄ = 0 when even the deterministic setting fails; ``hi`` when
        it succeeds at ``hi``.
    """
    def ok(w: float) -> tuple[bool, str]:
        res = run_scenario(scenario, n_runs=3, seed=0, backend=backend, w_bar=w,
                           disturbances="extreme", **options)
        return res.success, f"{res.status}: {res.message}"

    good, why = ok(0.0)
    if not good:
        return None, why
    if ok(hi)[0]:
        return hi, "succeeds at the upper end of the search"
    lo = 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if ok(mid)[0]:
            lo = mid
        else:
            hi = mid
    return lo, f"fails at w_bar = {hi:.4g}"
