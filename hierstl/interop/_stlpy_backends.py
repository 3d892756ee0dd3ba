"""Building one scenario's problem (Σ, Σ′, interface, ε, φ_syn) and the four backends; see
:mod:`hierstl.interop.stlpy`."""

from __future__ import annotations

import contextlib
import io
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from stlpy.systems import LinearSystem
from stlpy.systems import Unicycle as StlpyUnicycle

from hierstl.errors import (
    InfeasibleStepError,
    MilpError,
    MilpInfeasibleError,
    NoDesignError,
    NotSatisfiableError,
    StlpySolverError,
    UnsupportedFormulaError,
)
from hierstl.examples.double_integrator import single_integrator
from hierstl.examples.unicycle import certify_unicycle, unicycle_interface
from hierstl.hierarchy import HierarchicalController, closed_loop, initialize
from hierstl.isolation import check_timeout, run_in_child
from hierstl.milp import MilpHierarchicalController, milp_initialize
from hierstl.sets import Polytope
from hierstl.sets.queries import set_contains
from hierstl.simulation import sample_disturbances
from hierstl.stl import Always, And, Atom, Eventually, Formula, Interval, Or, RegionFunction, Until
from hierstl.ttlt import construct_concrete
from hierstl.ttlt.online import OnlineSynthesizer

from ._stlpy_checks import every_run_satisfies
from ._stlpy_formula import from_stlpy
from ._stlpy_micp import HighsMICPSolver
from ._stlpy_scenarios import SETUPS, ScenarioResult, ScenarioSetup, stlpy_robustness
from ._stlpy_setup import design_stlpy_tracking, system_from_stlpy


def _workspace_formula(lo: np.ndarray, hi: np.ndarray) -> Formula:
    """p ∈ [lo, hi] (the example's position bounds) as one region atom."""
    d = lo.size
    A = np.vstack([np.eye(d), -np.eye(d)])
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
    """One scenario, built: stlpy's spec and system (the oracle's), Σ, Σ′, the interface and its
    certificate, ε, φ (exact robustness, over the positions) and φ_syn (what is planned)."""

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


def problem(setup: ScenarioSetup, w: float, options: dict) -> _Problem:
    """The problem of ``setup`` at w̄ = ``w``.

    Raises
    ------
    NoDesignError
        No certified interface exists at the requested speed (with the seconds it took).
    """
    T = int(options.get("T") or setup.T)
    spec, sys = setup.instance(T, options.get("scenario_seed"))
    return build_problem(setup, spec, sys, T, w, options)


def double_integrator_dimension(sys: Any) -> int | None:
    """d if ``sys`` is stlpy's ``DoubleIntegrator(d)`` dynamics (A = [[I, I], [0, I]],
    B = [[0], [I]]), else None."""
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    n, m = B.shape
    if n != 2 * m:
        return None
    I, Z = np.eye(m), np.zeros((m, m))
    ok = A.shape == (n, n) and np.allclose(A, np.block([[I, I], [Z, I]])) and np.allclose(
        B, np.vstack([Z, I]))
    return m if ok else None


def position_rows(sys: Any, d: int) -> tuple[int, ...] | None:
    """The rows of stlpy's y = C x + D u that read the positions x_0 … x_{d−1} (D = 0), or
    None when some position is not an output."""
    C, D = np.asarray(sys.C, float), np.asarray(sys.D, float)
    rows = []
    for i in range(d):
        e = np.zeros(C.shape[1])
        e[i] = 1.0
        hit = [r for r in range(C.shape[0]) if np.array_equal(C[r], e) and not np.any(D[r])]
        if not hit:
            return None
        rows.append(hit[0])
    return tuple(rows)


def check_supported_system(sys: Any, who: str) -> int:
    """d of stlpy's ``DoubleIntegrator(d)`` whose outputs contain the positions (a Unicycle: 2);
    otherwise :class:`~hierstl.errors.StlpySolverError` saying what is needed."""
    if isinstance(sys, StlpyUnicycle):
        return 2
    need = ("the hierarchy has a certified interface for stlpy's DoubleIntegrator(d) (A = [[I, "
            "I], [0, I]], B = [[0], [I]]) whose outputs contain the positions, and for stlpy's "
            "Unicycle; for another system design an interface with hierstl.design and run "
            "hierstl.hierarchy directly, or use HighsMICPSolver (any LinearSystem)")
    if not isinstance(sys, LinearSystem):
        raise StlpySolverError(f"{who}: argument sys is a {type(sys).__name__}; {need}")
    d = double_integrator_dimension(sys)
    if d is None:
        raise StlpySolverError(f"{who}: argument sys is a LinearSystem but not a double "
                               f"integrator; {need}")
    if position_rows(sys, d) is None:
        raise StlpySolverError(
            f"{who}: argument sys: its output y = C x + D u does not contain every position "
            f"x_0 … x_{d - 1} (a row of C equal to e_i with D = 0); the interface tracks the "
            "positions, so they must be outputs (stlpy's DoubleIntegrator(d) has y = [x; u])")
    return d


def build_problem(setup: ScenarioSetup, spec: Any, sys: Any, T: int, w: float, options: dict
                  ) -> _Problem:
    """Σ, Σ′, the interface, ε and φ_syn for stlpy's (spec, sys) with the bounds of ``setup``
    (stlpy's Unicycle or DoubleIntegrator(d) whose outputs contain the positions).

    Raises
    ------
    NoDesignError
        No certified interface at the requested speed.
    """
    speed = float(options.get("speed", setup.speed))
    U = Polytope.box(np.array(setup.u_min), np.array(setup.u_max))
    t0 = time.perf_counter()
    rule_kw = {"rule": options.get("rule", "goal"), "gain": options.get("gain", 1.0),
               "max_step": options.get("max_step")}
    x0 = np.array(setup.x0, float)
    cert: Any  # a UnicycleCertificate or a TrackingCertificate
    interface: Any  # the look-ahead ControlInterface or an AffineInterface
    if isinstance(sys, StlpyUnicycle):
        d, ell = 2, float(options.get("lookahead", 0.35))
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
            raise NoDesignError(f"unicycle certificate fails at speed {speed:g}, l = {ell:g}: "
                                f"{cert}", time.perf_counter() - t0)
        phi = from_stlpy(spec, outputs=(0, 1), exact_robustness=False, sampling_period=dt)
        z0 = x0[:2] + ell * np.array([math.cos(x0[2]), math.sin(x0[2])])
        facets = 16
    else:
        d = check_supported_system(sys, "HierarchicalSolver")
        rows = position_rows(sys, d)
        facets = 64
        concrete = system_from_stlpy(sys, U, w, outputs=rows)
        abstract = single_integrator(d, 1.0, speed)
        try:
            design = design_stlpy_tracking(concrete, abstract)
        except ValueError as exc:
            raise NoDesignError(str(exc), time.perf_counter() - t0) from None
        cert = design.certificate
        eps = math.ceil(cert.eps * 1e4) / 1e4
        interface = design.interface
        phi = from_stlpy(spec, outputs=rows)
        z0 = x0[:d].copy()
    lo, hi = (np.array(b[:d], float) for b in (setup.workspace or (setup.x_min, setup.x_max)))
    workspace = Polytope.box(lo, hi)
    ws = _workspace_formula(lo, hi)
    phi_syn = And((_split_eventually_or(phi),
                   Always(ws, Interval(0, T * float(concrete.sampling_period)))))
    return _Problem(setup=setup, T=T, spec=spec, sys=sys, concrete=concrete, abstract=abstract,
                    interface=interface, eps=float(eps), phi=phi, phi_syn=phi_syn,
                    workspace=workspace, z0=z0, x0=x0, design_seconds=time.perf_counter() - t0,
                    rule_kw=rule_kw, certificate=cert, ball_facets=facets)


def empty_result(scenario: str, backend: str, seed: int, w: float, eps: float, T: int,
                 status: str, message: str, design_seconds: float = 0.0,
                 speed: float = math.nan, construct_seconds: float = 0.0, n_x: int = 4,
                 n_u: int = 2) -> ScenarioResult:
    """A result without runs (``status`` says why)."""
    return ScenarioResult(scenario, backend, seed, w, eps, T, np.zeros((0, T + 1, n_x)),
                          np.zeros((0, T, n_u)), np.zeros(0), np.zeros(0, bool),
                          construct_seconds, 0.0, status, message, design_seconds, speed)


def _verdict(rho: np.ndarray, u_ok: np.ndarray) -> tuple[str, str]:
    bad = int(np.sum(rho < 0))
    if not np.all(u_ok):
        return "inputs outside U", f"{int(np.sum(~u_ok))} of {u_ok.size} runs leave U"
    if bad:
        return "violated", f"{bad} of {rho.size} runs have stlpy robustness < 0"
    return "ok", f"{every_run_satisfies(rho.size)} the spec (stlpy robustness >= {rho.min():.4g})"


def run_hierarchical(prob: _Problem, scenario: str, backend: str, n_runs: int, seed: int,
                      w: float, options: dict, disturbances: str) -> ScenarioResult:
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
    except NotSatisfiableError as exc:  # Algorithm 1 itself finds the root set without z0
        return empty_result(scenario, backend, seed, w, prob.eps, prob.T, "infeasible",
                            _one_line(exc), construct_seconds=time.perf_counter() - t0, **common)
    except (UnsupportedFormulaError, MilpError) as exc:
        return empty_result(scenario, backend, seed, w, prob.eps, prob.T, "not supported",
                            _one_line(exc), construct_seconds=time.perf_counter() - t0, **common)
    t1 = time.perf_counter()
    try:
        res = closed_loop(ctrl, prob.z0, prob.T, x0=prob.x0, n_runs=n_runs,
                          disturbances=disturbances, seed=seed, eps=prob.eps, formula=prob.phi)
    except (NotSatisfiableError, MilpInfeasibleError) as exc:
        kind = "timeout" if getattr(exc, "reason", "") == "inconclusive" else "infeasible"
        return empty_result(scenario, backend, seed, w, prob.eps, prob.T, kind,
                            _one_line(exc), construct_seconds=time.perf_counter() - t0, **common)
    except InfeasibleStepError as exc:
        return empty_result(scenario, backend, seed, w, prob.eps, prob.T, "infeasible step",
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
    """Algorithm 1 (the tTLT of φ_syn^ε on Σ′) and the hierarchical controller."""
    kw: dict[str, Any] = {k: int(options[k]) for k in ("max_branches", "ball_facets")
                          if k in options}
    kw.setdefault("ball_facets", prob.ball_facets)
    tree = initialize(prob.abstract, prob.phi_syn, prob.eps, domain=prob.workspace,
                      overlap=options.get("overlap", "auto"), **kw)
    return HierarchicalController(tree, prob.concrete, prob.abstract, prob.interface,
                                  **prob.rule_kw), ""


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _capped(job: Any, args: tuple, cap: float) -> Any:
    """``job(*args)`` in a forked child killed after ``cap`` seconds: the outcome of
    :func:`hierstl.isolation.run_in_child` (``status`` "timeout", ``ok`` and ``value``, or
    ``message`` "Type: message" — also for a child that crashed). In a daemonic process (e.g.
    a Dask worker, which may not fork children) the job runs in-process and the cap is checked
    when it returns (``inline_when_daemonic``)."""
    return run_in_child(job, args, timeout=cap, start_method="fork", inline_when_daemonic=True)


#: Open-loop plans of the named scenarios (they do not depend on w̄): computed once per process,
#: reported with the seconds they took when computed.
_PLANS: dict[tuple, Any] = {}


def _plan_key(setup: ScenarioSetup, *rest: Any) -> tuple | None:
    return (setup.name, *rest) if SETUPS.get(setup.name) is setup else None


def _gradient_job(setup: ScenarioSetup, T: int, scenario_seed: Any, cost: bool
                  ) -> tuple[np.ndarray | None, float]:
    spec, sys = setup.instance(T, scenario_seed)
    with contextlib.redirect_stdout(io.StringIO()):  # stlpy prints warnings about Drake/Gurobi
        from stlpy.solvers import ScipyGradientSolver

        t0 = time.perf_counter()
        solver = ScipyGradientSolver(spec, sys, np.array(setup.x0, float), T, verbose=False)
        if cost and setup.cost is not None:
            solver.AddQuadraticCost(np.diag(setup.cost[0]), setup.cost[1] * np.eye(sys.m))
        _, u, _, _ = solver.Solve()
    return (None if u is None else np.asarray(u, float)), time.perf_counter() - t0


def run_gradient(setup: ScenarioSetup, n_runs: int, seed: int, w: float, options: dict,
                 disturbances: str, stlpy_setting: bool = False) -> ScenarioResult:
    """stlpy's ScipyGradientSolver on the deterministic Σ (in a child, ``gradient_cap`` s),
    its open-loop inputs applied to ``n_runs`` disturbed runs. ``stlpy_setting``: the example
    script's quadratic cost, and the verdict by stlpy's robustness alone (stlpy's setting has
    no input bounds: the message says whether u leaves U)."""
    scenario = setup.name
    backend = "gradient_stlpy" if stlpy_setting else "gradient"
    T = int(options.get("T") or setup.T)
    n_x, n_u = len(setup.x0), len(setup.u_min)
    cap = check_timeout(options.get("gradient_cap", 120.0), "gradient_cap")
    t0 = time.perf_counter()
    scenario_seed = options.get("scenario_seed")
    spec, sys = setup.instance(T, scenario_seed)  # bad scenario seeds raise here
    key = _plan_key(setup, T, scenario_seed, stlpy_setting, cap)
    out = _PLANS.get(key) if key else None
    if out is None:
        out = _capped(_gradient_job, (setup, T, scenario_seed, stlpy_setting), cap)
        if key and out.ok:
            _PLANS[key] = out
    if out.status == "timeout":
        return empty_result(scenario, backend, seed, w, math.nan, T, "timeout",
                            f"ScipyGradientSolver not finished within the cap of {cap:g} s",
                            construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    if not out.ok:
        return empty_result(scenario, backend, seed, w, math.nan, T, "solver failed",
                            out.message, construct_seconds=time.perf_counter() - t0, n_x=n_x,
                            n_u=n_u)
    u, solve_seconds = out.value
    if u is None:
        return empty_result(scenario, backend, seed, w, math.nan, T, "solver failed",
                            "scipy.optimize.minimize (SLSQP) did not converge",
                            construct_seconds=solve_seconds, n_x=n_x, n_u=n_u)
    res = open_loop_runs(setup, spec, sys, u.T[:T], n_runs, seed, w, disturbances, T)
    x, uu, rho, u_ok, online = res
    if stlpy_setting:
        status = "ok" if np.all(rho >= 0) else "violated"
        msg = (f"{int(np.sum(rho >= 0))} of {rho.size} runs have stlpy robustness >= 0 "
               f"(stlpy's setting: no input bounds; max |u| = {np.abs(uu).max():.3g}, u in U "
               f"in {int(np.sum(u_ok))} of {u_ok.size} runs)")
    else:
        status, msg = _verdict(rho, u_ok)
        msg += f"; worst stlpy robustness {rho.min():.4g} (ignoring U)"
        if not np.all(u_ok):
            msg += f" (max |u| = {np.abs(uu).max():.3g}; ScipyGradientSolver supports no bounds)"
    return ScenarioResult(scenario, backend, seed, w, math.nan, T, x, uu, rho, u_ok,
                          solve_seconds, online, status, msg)


def open_loop_runs(setup: ScenarioSetup, spec: Any, sys: Any, useq: np.ndarray, n_runs: int,
                   seed: int, w: float, disturbances: str, T: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Inputs ``useq`` (T, n_u) applied open loop to ``n_runs`` disturbed runs of stlpy's
    system: (x, u, stlpy robustness, u ∈ U per run, seconds of the simulation)."""

    n_x, n_u = len(setup.x0), len(setup.u_min)
    U = Polytope.box(np.array(setup.u_min), np.array(setup.u_max))
    W = Polytope.box(-w * np.ones(n_x), w * np.ones(n_x))
    t1 = time.perf_counter()
    wseq = sample_disturbances(W, n_runs, T, disturbances, seed)
    x = np.empty((n_runs, T + 1, n_x))
    x[:, 0] = np.array(setup.x0, float)
    linear = hasattr(sys, "A")
    for k in range(T):
        if linear:
            nxt = x[:, k] @ np.asarray(sys.A, float).T + useq[k] @ np.asarray(sys.B, float).T
        else:
            nxt = np.array([np.asarray(sys.f(x[b, k], useq[k]), float) for b in range(n_runs)])
        x[:, k + 1] = nxt + wseq[:, k]
    uu = np.broadcast_to(useq, (n_runs, T, n_u)).copy()
    online = time.perf_counter() - t1
    u_ok = np.all(set_contains(U, uu, 1e-9), axis=1)
    rho = stlpy_robustness(spec, sys, x, uu)
    return x, uu, rho, u_ok, online


def _direct_job(prob: _Problem, n_runs: int, seed: int, disturbances: str) -> dict:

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


def run_direct(prob: _Problem, scenario: str, n_runs: int, seed: int, w: float,
               options: dict, disturbances: str) -> ScenarioResult:
    """The robust tTLT of φ_syn on Σ itself and its online synthesis (``direct_cap`` s)."""
    cap = check_timeout(options.get("direct_cap", 60.0), "direct_cap")
    n_x, n_u = prob.concrete.n_x, prob.concrete.n_u
    t0 = time.perf_counter()
    out = _capped(_direct_job, (prob, n_runs, seed, disturbances), cap)
    if out.status == "timeout":
        return empty_result(scenario, "direct", seed, w, 0.0, prob.T, "timeout",
                            f"robust tTLT on the {n_x}-D system not finished within the cap of "
                            f"{cap:g} s", construct_seconds=time.perf_counter() - t0, n_x=n_x,
                            n_u=n_u)
    if not out.ok:
        kind = "infeasible" if "NotSatisfiable" in out.message else "not supported"
        return empty_result(scenario, "direct", seed, w, 0.0, prob.T, kind, out.message,
                            construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    job = out.value
    rho = stlpy_robustness(prob.spec, prob.sys, job["x"], job["u"])
    status, msg = _verdict(rho, job["u_ok"])
    return ScenarioResult(scenario, "direct", seed, w, 0.0, prob.T, job["x"], job["u"], rho,
                          job["u_ok"], job["construct"], job["online"], status, msg)


def _micp_solver(setup: ScenarioSetup, spec: Any, sys: Any, T: int, limit: float) -> Any:
    solver = HighsMICPSolver(spec, sys, np.array(setup.x0, float), T, time_limit=limit,
                             verbose=False)
    solver.AddControlBounds(np.array(setup.u_min), np.array(setup.u_max))
    solver.AddStateBounds(np.array(setup.x_min), np.array(setup.x_max))
    return solver


def run_micp(setup: ScenarioSetup, n_runs: int, seed: int, w: float, options: dict,
             disturbances: str, replan: bool) -> ScenarioResult:
    """stlpy's MICP on the full system (:class:`HighsMICPSolver`, robustness cost, the
    example's u and x bounds) planned once, then applied open loop (``replan=False``) or
    re-planned at every step over the remaining horizon (shrinking-horizon MPC)."""
    scenario = setup.name
    backend = "micp_mpc" if replan else "micp"
    T = int(options.get("T") or setup.T)
    n_x, n_u = len(setup.x0), len(setup.u_min)
    limit = float(options.get("micp_time_limit", 60.0))
    spec, sys = setup.instance(T, options.get("scenario_seed"))
    t0 = time.perf_counter()
    try:
        solver = _micp_solver(setup, spec, sys, T, limit)
    except StlpySolverError as exc:
        return empty_result(scenario, backend, seed, w, math.nan, T, "not supported",
                            _one_line(exc), n_x=n_x, n_u=n_u)
    key = None if replan else _plan_key(setup, T, options.get("scenario_seed"), limit, "micp")
    if key in _PLANS:
        x, u, solver.status, solver.micp_rho, plan_seconds = _PLANS[key]
    else:
        x, u, _, _ = solver.Solve()
        plan_seconds = time.perf_counter() - t0
        if key:
            _PLANS[key] = (x, u, solver.status, solver.micp_rho, plan_seconds)
    if x is None:
        kind = "infeasible" if solver.status == "Infeasible" else "timeout"
        return empty_result(scenario, backend, seed, w, math.nan, T, kind,
                            f"HiGHS: {solver.status} (time limit {limit:g} s)",
                            construct_seconds=plan_seconds, n_x=n_x, n_u=n_u)
    note = f"; plan: HiGHS {solver.status}, MICP rho {solver.micp_rho:.4g}"
    if not replan:
        xs, uu, rho, u_ok, online = open_loop_runs(setup, spec, sys, u.T[:T], n_runs, seed, w,
                                                   disturbances, T)
        status, msg = _verdict(rho, u_ok)
        return ScenarioResult(scenario, backend, seed, w, math.nan, T, xs, uu, rho, u_ok,
                              plan_seconds, online, status, msg + note)
    return _mpc_runs(setup, spec, solver, u, n_runs, seed, w, options, disturbances,
                     plan_seconds, note)


def _mpc_runs(setup: ScenarioSetup, spec: Any, solver: Any, u_plan: np.ndarray, n_runs: int,
              seed: int, w: float, options: dict, disturbances: str, plan_seconds: float,
              note: str) -> ScenarioResult:
    """Shrinking-horizon MPC: at step k the realized x_0 … x_k and u_0 … u_{k−1} are fixed and
    the MICP re-solved (warm start: the previous solution); when a re-plan finds nothing the
    previous plan's input is applied (counted). w̄ = 0: all runs are the same realization, so
    one is computed and repeated."""
    T = solver.T - 1
    sys = solver.sys
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    n_x, n_u = A.shape[0], B.shape[1]
    solver.time_limit = float(options.get("micp_step_limit", solver.time_limit))
    cap = float(options.get("mpc_cap", 1800.0))
    W = Polytope.box(-w * np.ones(n_x), w * np.ones(n_x))
    wseq = sample_disturbances(W, n_runs, T, disturbances, seed)
    distinct = 1 if w == 0 else n_runs
    x = np.empty((n_runs, T + 1, n_x))
    u = np.empty((n_runs, T, n_u))
    failures = 0
    t0 = time.perf_counter()
    done = 0
    for b in range(distinct):
        x[b, 0] = np.array(setup.x0, float)
        plan = u_plan
        for k in range(T):
            if time.perf_counter() - t0 > cap:  # an unfinished run is dropped
                break
            if k:
                _, ur, _, _ = solver.replan(x[b, :k + 1].T, u[b, :k].T)
                if ur is None:
                    failures += 1
                else:
                    plan = ur
            u[b, k] = plan[:, k]
            x[b, k + 1] = A @ x[b, k] + B @ u[b, k] + wseq[b, k]
        else:
            done += 1
            continue
        break
    online = time.perf_counter() - t0
    if distinct == 1 and done:
        x[:] = x[0]
        u[:] = u[0]
        done = n_runs
    x, u = x[:done], u[:done]
    U = Polytope.box(np.array(setup.u_min), np.array(setup.u_max))
    u_ok = np.all(set_contains(U, u, 1e-9), axis=1)
    rho = stlpy_robustness(spec, sys, x, u)
    status, msg = _verdict(rho, u_ok) if done else ("timeout", "no run finished")
    if done < n_runs:
        status = "timeout"
        msg = f"{done} of {n_runs} runs within the cap of {cap:g} s; " + msg
    msg += f"{note}; {failures} re-plans found nothing (previous plan kept)"
    if distinct == 1:
        msg += "; w_bar = 0: one realization, repeated"
    return ScenarioResult(setup.name, "micp_mpc", seed, w, math.nan, T, x, u, rho, u_ok,
                          plan_seconds, online, status, msg,
                          extra={"replan_failures": failures, "online_steps": done * T
                                 if distinct > 1 else T})
