"""stlpy's benchmark scenarios: the hierarchy against its peers, measured in the same run.

Two entry points.

``run()`` (``make bench``), every ratio measured in this run (stlpy's robustness evaluation
excluded from every time, the interface design cached and excluded):

* ``Solve() hierarchy vs MICP <scenario>`` — each example at stlpy's own T with the example
  script's bounds and quadratic cost, called as the script calls its solver: ours =
  ``HierarchicalSolver.Solve()``, peer = ``HighsMICPSolver.Solve()`` (``time_limit`` =
  :data:`SOLVE_LIMIT` s each); ``ratio`` = peer / ours (> 1: the hierarchy is faster). The
  constructors' seconds are in ``ours_build_s``/``peer_build_s``; a peer at its time limit makes
  the ratio a lower bound (``peer_status`` says so);
* ``big-M per predicate vs M = 1000 <scenario>`` — ``HighsMICPSolver.Solve()`` with the big-M
  from the bounds (the default) against stlpy's single M = 1000, same problem, same limit;
  ``ratio`` = M = 1000 seconds / per-predicate seconds, with both statuses and MIP gaps;
* ``ttlt vs milp <scenario>`` and ``construction+100 runs <scenario>`` — the hierarchy with the
  tTLT against the hierarchy with the MILP (HiGHS), and against the 1 s target, at the
  stretched horizons of :data:`~hierstl.interop.stlpy.STRETCHED_T`, 100 closed-loop runs,
  W = [−0.01, 0.01]^n;
* ``random_multitarget subsets vs orders`` — RandomMultitarget's construction with the default
  ``overlap="subsets"`` (the general construction, exact) against ``"orders"`` (120 completion
  orders, exact for F tasks), and against the 1 s target.

``python benchmarks/bench_stlpy.py --table`` computes the side-by-side table in ONE run with one
set of limits (:data:`LIMITS`, printed and stored) and writes
``benchmarks/results/stlpy_table.json`` with its provenance (command, start and end date,
``uname -a``, ``nproc``, the library's git commit; printed at the start): every scenario at
stlpy's T with every column of :data:`COLUMNS` (``hierarchy`` is ``HierarchicalSolver`` as a
user calls it, its abstraction chosen automatically, then ``run_closed_loop``), and at the
stretched T the hierarchical columns of :data:`STRETCHED_COLUMNS`; w̄ = 0 and 0.01, 100 runs.
A cell past its limit is reported as ``timeout``. The file is rewritten after every cell
(``complete: false`` until the end), so an interrupted run leaves what finished — and says so.
``--speed`` writes :func:`run`'s rows with the same provenance to
``benchmarks/results/stlpy_speed.json``.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hierstl.interop.stlpy import (
    SCENARIOS,
    SETUPS,
    STRETCHED_T,
    HierarchicalSolver,
    HighsMICPSolver,
    ScenarioResult,
    run_scenario,
)

N_RUNS = 100
W_BAR = 0.01
HERE = Path(__file__).resolve().parent
TABLE = HERE / "results" / "stlpy_table.json"
SPEED = HERE / "results" / "stlpy_speed.json"
#: Columns of the table at stlpy's T, in order.
COLUMNS = ("hierarchy", "ttlt", "milp", "micp", "micp_mpc", "gradient_stlpy", "gradient",
           "direct")
#: Columns at the stretched T.
STRETCHED_COLUMNS = ("hierarchy", "ttlt", "milp")
#: Time limits per cell (seconds), one set for the whole table.
LIMITS = {"milp_time_limit": 10.0, "micp_time_limit": 10.0, "micp_step_limit": 0.5,
          "mpc_cap": 30.0, "gradient_cap": 20.0, "direct_cap": 10.0,
          "hierarchy_time_limit": 10.0}
#: HighsMICPSolver's and HierarchicalSolver's time_limit in :func:`run` (seconds).
SOLVE_LIMIT = 30.0


def _solver(cls: type, name: str, **kw) -> tuple[object, float]:
    """``cls`` on scenario ``name`` at stlpy's T, set up as the example script does it."""
    setup = SETUPS[name]
    spec, sys_ = setup.instance(setup.T)
    t0 = time.perf_counter()
    solver = cls(spec, sys_, np.array(setup.x0, float), setup.T, verbose=False, **kw)
    solver.AddControlBounds(np.array(setup.u_min), np.array(setup.u_max))
    solver.AddStateBounds(np.array(setup.x_min), np.array(setup.x_max))
    if setup.cost is not None:
        solver.AddQuadraticCost(np.diag(setup.cost[0]), setup.cost[1] * np.eye(len(setup.u_min)))
    return solver, time.perf_counter() - t0


def _solve(solver: object) -> tuple[float, str, float]:
    t0 = time.perf_counter()
    _, _, rho, _ = solver.Solve()
    return time.perf_counter() - t0, str(solver.status), float(rho)


def solve_rows() -> list[dict]:
    """``HierarchicalSolver.Solve()`` against ``HighsMICPSolver.Solve()`` and the MICP's big-M
    per predicate against M = 1000, per example at stlpy's T (module docstring)."""
    rows = []
    for name in SCENARIOS:
        hier, hier_build = _solver(HierarchicalSolver, name, time_limit=SOLVE_LIMIT)
        h_s, h_status, h_rho = _solve(hier)
        row = {"name": f"Solve() hierarchy vs MICP {name} T={SETUPS[name].T}", "ours_s": h_s,
               "ours_status": h_status, "ours_rho": h_rho, "ours_build_s": hier_build,
               "peer": "HighsMICPSolver"}
        if name == "nonlinear_reach_avoid":  # stlpy's Unicycle is no LinearSystem
            rows.append({**row, "peer_status": "not supported (Unicycle)"})
            continue
        timed = {}
        for M in (None, 1000.0):
            micp, build = _solver(HighsMICPSolver, name, M=M, time_limit=SOLVE_LIMIT)
            s, status, rho = _solve(micp)
            timed[M] = (s, status, rho, build, float(micp.mip_gap))
        s, status, rho, build, _ = timed[None]
        rows.append({**row, "peer_s": s, "peer_status": status, "peer_rho": rho,
                     "peer_build_s": build, "ratio": s / max(h_s, 1e-9)})
        (s0, st0, r0, _, g0), (s1, st1, r1, _, g1) = timed[None], timed[1000.0]
        rows.append({"name": f"big-M per predicate vs M = 1000 {name} T={SETUPS[name].T}",
                     "ours_s": s0, "ours_status": st0, "ours_rho": r0, "ours_gap": g0,
                     "peer": "M = 1000", "peer_s": s1, "peer_status": st1, "peer_rho": r1,
                     "peer_gap": g1, "ratio": s1 / max(s0, 1e-9)})
    return rows


def run() -> list[dict]:
    """The speed rows (module docstring), one per measurement."""
    run_scenario("reach_avoid", n_runs=2, T=STRETCHED_T["reach_avoid"])  # warm-up (kernels)
    rows = solve_rows()
    for name in SCENARIOS:
        T = STRETCHED_T[name]
        ours = run_scenario(name, n_runs=N_RUNS, seed=0, w_bar=W_BAR, T=T)
        peer = run_scenario(name, n_runs=N_RUNS, seed=0, backend="milp", w_bar=W_BAR, T=T,
                            milp_time_limit=60.0)
        rows.append({"name": f"ttlt vs milp {name} T={T}", "ours_s": ours.total_seconds,
                     "ours_status": ours.status, "peer": "milp", "peer_s": peer.total_seconds,
                     "peer_status": peer.status,
                     "ratio": peer.total_seconds / max(ours.total_seconds, 1e-9)})
        rows.append({"name": f"construction+100 runs {name} T={T}", "ours_s": ours.total_seconds,
                     "ours_status": ours.status, "peer": "target 1 s", "peer_s": 1.0,
                     "ratio": ours.total_seconds / 1.0})
    return rows + subsets_rows()


def subsets_rows() -> list[dict]:
    """RandomMultitarget at its stretched T: the default ``overlap="subsets"`` against the
    completion orders, and against the 1 s target."""
    rows = []
    T = STRETCHED_T["random_multitarget"]
    sub = run_scenario("random_multitarget", n_runs=N_RUNS, seed=0, w_bar=W_BAR, T=T)
    orders = run_scenario("random_multitarget", n_runs=N_RUNS, seed=0, w_bar=W_BAR, T=T,
                          overlap="orders", max_branches=120)
    rows.append({"name": f"random_multitarget subsets vs orders T={T}",
                 "ours_s": sub.construct_seconds, "ours_status": sub.status, "peer": "orders",
                 "peer_s": orders.construct_seconds, "peer_status": orders.status,
                 "ratio": orders.construct_seconds / max(sub.construct_seconds, 1e-9)})
    rows.append({"name": f"random_multitarget subsets construction T={T}",
                 "ours_s": sub.construct_seconds, "ours_status": sub.status,
                 "peer": "target 1 s", "peer_s": 1.0, "ratio": sub.construct_seconds / 1.0})
    return rows


# ----------------------------------------------------------------------------------------------
# the full table (computed once, checked in)
# ----------------------------------------------------------------------------------------------
def _provenance(command: str) -> dict:
    def sh(*cmd: str) -> str:
        try:
            return subprocess.run(cmd, capture_output=True, text=True, check=False,
                                  cwd=HERE.parent).stdout.strip()
        except OSError:
            return ""

    # the code at HEAD, or not (the results files themselves do not count)
    dirty = bool(sh("git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                    ":(exclude)benchmarks/results"))
    return {"command": command, "date": datetime.datetime.now(datetime.UTC).isoformat(
        timespec="seconds"), "machine": sh("uname", "-a"), "nproc": sh("nproc"),
        "commit": sh("git", "rev-parse", "HEAD") + (" (with uncommitted changes)" if dirty
                                                    else ""),
        "python": platform.python_version(), "n_runs": N_RUNS, "limits": LIMITS,
        "columns": {"stlpy": list(COLUMNS), "stretched": list(STRETCHED_COLUMNS)}}


def hierarchy_result(name: str, T: int, w: float) -> ScenarioResult:
    """``HierarchicalSolver`` as a user calls it (the example's bounds and cost, the design
    for W = [−w̄, w̄]^n, ``time_limit`` of :data:`LIMITS`), then ``run_closed_loop``."""
    setup = SETUPS[name]
    spec, sys_ = setup.instance(T)
    t0 = time.perf_counter()
    solver = HierarchicalSolver(spec, sys_, np.array(setup.x0, float), T, w_bar=w,
                                verbose=False, time_limit=LIMITS["hierarchy_time_limit"])
    solver.AddControlBounds(np.array(setup.u_min), np.array(setup.u_max))
    solver.AddStateBounds(np.array(setup.x_min), np.array(setup.x_max))
    x, _, _, _ = solver.Solve()
    solve_s = time.perf_counter() - t0
    res = solver.run_closed_loop(n_runs=N_RUNS, w_bar=w, seed=0)
    note = f"; Solve(): {solver.status} in {solve_s:.3g} s"
    design = getattr(solver, "design", None)
    if design is not None:
        note += f"; abstraction: {getattr(design, 'abstraction', design)}"
    return dataclasses.replace(res, scenario=name, backend="hierarchy", message=res.message + note)


def _cell(name: str, T: int, horizon: str, w: float, backend: str) -> dict:
    row = {"scenario": name, "T": T, "horizon": horizon, "w_bar": w, "backend": backend}
    if backend == "gradient_stlpy" and w != 0:
        row.update(status="not applicable", message="stlpy's setting is w_bar = 0")
        return row
    t0 = time.perf_counter()
    if backend == "hierarchy":
        res = hierarchy_result(name, T, w)
    else:
        limits = {k: v for k, v in LIMITS.items() if k != "hierarchy_time_limit"}
        res = run_scenario(name, n_runs=N_RUNS, seed=0, backend=backend, w_bar=w, T=T, **limits)
    out = res.row()
    out.pop("scenario")
    out.pop("backend")
    row.update(out, wall_seconds=time.perf_counter() - t0)
    return row


def table(scenarios=SCENARIOS, w_bars=(0.0, W_BAR), path: Path = TABLE,
          command: str = "", horizons=("stlpy", "stretched")) -> dict:
    """Compute the table cell by cell in one run, rewriting ``path`` after each (module
    docstring); the provenance is printed first."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"provenance": _provenance(command), "columns": list(COLUMNS), "complete": False,
           "rows": []}
    print(json.dumps(doc["provenance"], indent=1), flush=True)
    run_scenario("reach_avoid", n_runs=2, T=STRETCHED_T["reach_avoid"])  # warm-up (kernels)
    for horizon in horizons:
        columns = COLUMNS if horizon == "stlpy" else STRETCHED_COLUMNS
        for name in scenarios:
            T = SETUPS[name].T if horizon == "stlpy" else STRETCHED_T[name]
            for w in w_bars:
                for backend in columns:
                    row = _cell(name, T, horizon, w, backend)
                    doc["rows"].append(row)
                    print(name, T, w, backend, row.get("status"), row.get("success_rate"),
                          round(row.get("wall_seconds", 0.0), 2), flush=True)
                    path.write_text(json.dumps(doc, indent=1, default=float))
    doc["complete"] = True
    doc["provenance"]["finished"] = datetime.datetime.now(datetime.UTC).isoformat(
        timespec="seconds")
    path.write_text(json.dumps(doc, indent=1, default=float))
    return doc


def speed(path: Path = SPEED, command: str = "") -> dict:
    """:func:`run`'s rows with provenance, written to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"provenance": _provenance(command), "rows": run()}
    path.write_text(json.dumps(doc, indent=1, default=float))
    return doc


if __name__ == "__main__":
    cmd = "PYTHONPATH=$PWD PYTHONHASHSEED=0 .venv/bin/python benchmarks/bench_stlpy.py "
    if "--table" in sys.argv:
        os.environ.setdefault("PYTHONHASHSEED", "0")
        table(command=cmd + "--table")
    elif "--speed" in sys.argv:
        speed(command=cmd + "--speed")
    else:
        for r in run():
            print(r)
