"""Building one scenario's problem (Σ, Σ′, interface, ε, φ_syn) and the four backends; see
:mod:`hierstl.interop.stlpy`."""

from __future__ import annotations

import math
import multiprocessing
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl.sets import Polytope
from hierstl.stl import Always, And, Atom, Eventually, Formula, Interval, Or, RegionFunction, Until

from ._stlpy_formula import from_stlpy
from ._stlpy_scenarios import SETUPS, ScenarioResult, ScenarioSetup, stlpy_robustness
from ._stlpy_setup import design_stlpy_tracking, system_from_stlpy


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


def problem(name: str, w: float, options: dict) -> _Problem | tuple[str, str, float]:
    """The problem of scenario ``name`` at w̄ = ``w``, or ``(status, message, seconds)`` when no
    certified interface exists at the requested speed."""
    from hierstl.examples.double_integrator import single_integrator

    setup = SETUPS[name]
    T = int(options.get("T") or setup.T)
    bench = setup.make(T, options.get("scenario_seed"))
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
        phi = from_stlpy(spec, outputs=(0, 1), exact_robustness=False, sampling_period=dt)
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
    phi_syn = And((_split_eventually_or(phi),
                   Always(ws, Interval(0, T * float(concrete.sampling_period)))))
    return _Problem(setup, T, spec, sys, concrete, abstract, interface, float(eps), phi,
                    phi_syn, workspace, z0, x0, time.perf_counter() - t0, rule_kw, cert, facets)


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
    return "ok", f"all {rho.size} runs satisfy the spec (stlpy robustness >= {rho.min():.4g})"


def run_hierarchical(prob: _Problem, scenario: str, backend: str, n_runs: int, seed: int,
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
    from hierstl.hierarchy import HierarchicalController, initialize

    kw: dict[str, Any] = {k: int(options[k]) for k in ("max_branches", "ball_facets")
                          if k in options}
    kw.setdefault("ball_facets", prob.ball_facets)
    tree = initialize(prob.abstract, prob.phi_syn, prob.eps, domain=prob.workspace,
                      overlap=options.get("overlap", "auto"), **kw)
    return HierarchicalController(tree, prob.concrete, prob.abstract, prob.interface,
                                  **prob.rule_kw), ""


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _capped(job: Any, args: tuple, cap: float) -> tuple[str, Any] | None:
    """``job(*args)`` in a forked child killed after ``cap`` seconds: ("ok", result),
    ("error", "Type: message") or None (timeout). In a daemonic process (e.g. a Dask worker,
    which may not fork children) the job runs in-process, without the cap."""
    if multiprocessing.current_process().daemon:
        try:
            return "ok", job(*args)
        except Exception as exc:
            return "error", f"{type(exc).__name__}: {_one_line(exc)}"
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, job, args))
    proc.start()
    child.close()
    out = parent.recv() if parent.poll(cap) else None
    if proc.is_alive():
        proc.kill()
    proc.join()
    parent.close()
    return out


def _child(conn: Any, job: Any, args: tuple) -> None:
    try:
        conn.send(("ok", job(*args)))
    except Exception as exc:
        conn.send(("error", f"{type(exc).__name__}: {_one_line(exc)}"))
    finally:
        conn.close()


def _gradient_job(scenario: str, T: int, scenario_seed: Any) -> tuple[np.ndarray | None, float]:
    import contextlib
    import io

    setup = SETUPS[scenario]
    bench = setup.make(T, scenario_seed)
    spec, sys = bench.GetSpecification(), bench.GetSystem()
    with contextlib.redirect_stdout(io.StringIO()):  # stlpy prints warnings about Drake/Gurobi
        from stlpy.solvers import ScipyGradientSolver

        t0 = time.perf_counter()
        solver = ScipyGradientSolver(spec, sys, np.array(setup.x0, float), T + 1, verbose=False)
        _, u, _, _ = solver.Solve()
    return (None if u is None else np.asarray(u, float)), time.perf_counter() - t0


def run_gradient(scenario: str, n_runs: int, seed: int, w: float, options: dict,
                 disturbances: str) -> ScenarioResult:
    """stlpy's ScipyGradientSolver on the deterministic Σ (in a child, ``gradient_cap`` s),
    its open-loop inputs applied to ``n_runs`` disturbed runs."""
    from hierstl.systems import sample_disturbances, set_contains

    setup = SETUPS[scenario]
    T = int(options.get("T") or setup.T)
    n_x, n_u = len(setup.x0), len(setup.u_min)
    cap = float(options.get("gradient_cap", 120.0))
    t0 = time.perf_counter()
    scenario_seed = options.get("scenario_seed")
    setup.make(T, scenario_seed)  # bad scenario seeds raise here, not in the child
    out = _capped(_gradient_job, (scenario, T, scenario_seed), cap)
    if out is None:
        return empty_result(scenario, "gradient", seed, w, math.nan, T, "timeout",
                            f"ScipyGradientSolver not finished within the cap of {cap:g} s",
                            construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    if out[0] == "error":
        return empty_result(scenario, "gradient", seed, w, math.nan, T, "solver failed", out[1],
                            construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    u, solve_seconds = out[1]
    if u is None:
        return empty_result(scenario, "gradient", seed, w, math.nan, T, "solver failed",
                            "scipy.optimize.minimize (SLSQP) did not converge",
                            construct_seconds=solve_seconds, n_x=n_x, n_u=n_u)
    bench = setup.make(T, scenario_seed)
    spec, sys = bench.GetSpecification(), bench.GetSystem()
    t1 = time.perf_counter()
    U = Polytope.box(np.array(setup.u_min), np.array(setup.u_max))
    W = Polytope.box(-w * np.ones(n_x), w * np.ones(n_x))
    useq = u.T[:T]  # (T, n_u)
    wseq = sample_disturbances(W, n_runs, T, disturbances, seed)
    x = np.empty((n_runs, T + 1, n_x))
    x[:, 0] = np.array(setup.x0, float)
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
                          solve_seconds, t2 - t1, status, msg)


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


def run_direct(prob: _Problem, scenario: str, n_runs: int, seed: int, w: float,
               options: dict, disturbances: str) -> ScenarioResult:
    """The robust tTLT of φ_syn on Σ itself and its online synthesis (``direct_cap`` s)."""
    cap = float(options.get("direct_cap", 60.0))
    n_x, n_u = prob.concrete.n_x, prob.concrete.n_u
    t0 = time.perf_counter()
    out = _capped(_direct_job, (prob, n_runs, seed, disturbances), cap)
    if out is None:
        return empty_result(scenario, "direct", seed, w, 0.0, prob.T, "timeout",
                            f"robust tTLT on the {n_x}-D system not finished within the cap of "
                            f"{cap:g} s", construct_seconds=time.perf_counter() - t0, n_x=n_x,
                            n_u=n_u)
    if out[0] == "error":
        kind = "infeasible" if "NotSatisfiable" in out[1] else "not supported"
        return empty_result(scenario, "direct", seed, w, 0.0, prob.T, kind, out[1],
                            construct_seconds=time.perf_counter() - t0, n_x=n_x, n_u=n_u)
    job = out[1]
    rho = stlpy_robustness(prob.spec, prob.sys, job["x"], job["u"])
    status, msg = _verdict(rho, job["u_ok"])
    return ScenarioResult(scenario, "direct", seed, w, 0.0, prob.T, job["x"], job["u"], rho,
                          job["u_ok"], job["construct"], job["online"], status, msg)
