"""stlpy's seven benchmark scenarios: the hierarchy against its peers, measured in the same run.

Two entry points.

``run()`` (``make bench``): the speed targets of issue 19, as ratios measured in this run
(100 closed-loop runs, W = [−0.01, 0.01]^n, at the stretched horizons of
:data:`~hierstl.interop.stlpy.STRETCHED_T`; stlpy's robustness evaluation is excluded from
every time, the interface design is cached and excluded):

* ``ttlt vs milp <scenario>`` — ours = hierarchy (tTLT) construction + runs, peer = hierarchy
  (MILP, HiGHS) construction + runs; ``ratio`` = peer / ours (> 1: the tTLT is faster);
* ``construction+100 runs <scenario>`` — ours = tTLT construction + 100 runs, against the 1 s
  target (``ratio`` = ours / 1 s: ≤ 1 meets it);
* ``random_multitarget subsets vs orders`` — the construction with ``overlap="subsets"``
  against ``overlap="orders"`` (120 completion orders, the scenario's default), and against
  the 1 s target.

``python benchmarks/bench_stlpy.py --table`` computes the full table once and writes
``benchmarks/results/stlpy_table.json`` with its provenance (command, date, ``uname -a``,
``nproc``, the library's git commit): every scenario at stlpy's T and the stretched T,
w̄ = 0 and 0.01, 100 runs, the columns hierarchy (tTLT), hierarchy (MILP), full MICP open
loop, full MICP re-planned (shrinking-horizon MPC), stlpy's gradient solver in stlpy's setting
(w̄ = 0 only) and with |u| ≤ 0.5 judged, direct robust tTLT. Each solve has a time limit
(:data:`LIMITS`); a cell past it is reported as ``timeout``. The file is rewritten after every
cell, so an interrupted run leaves what finished (``complete: false``); ``--table --resume``
continues it.
``--speed`` writes the RandomMultitarget ``subsets`` rows (``--speed --full``: all of
:func:`run`'s rows) with the same provenance to ``benchmarks/results/stlpy_speed.json``; the
book reads the other targets from the table's cells.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

from hierstl.interop.stlpy import SCENARIOS, SETUPS, STRETCHED_T, run_scenario

N_RUNS = 100
W_BAR = 0.01
HERE = Path(__file__).resolve().parent
TABLE = HERE / "results" / "stlpy_table.json"
SPEED = HERE / "results" / "stlpy_speed.json"
#: Columns of the table, in order.
COLUMNS = ("ttlt", "milp", "micp", "micp_mpc", "gradient_stlpy", "gradient", "direct")
#: Time limits per cell (seconds).
LIMITS = {"milp_time_limit": 20.0, "micp_time_limit": 20.0, "micp_step_limit": 1.0,
          "mpc_cap": 120.0, "gradient_cap": 30.0, "direct_cap": 20.0}


def _timed(name: str, backend: str, **kw) -> tuple[float, object]:
    t0 = time.perf_counter()
    res = run_scenario(name, n_runs=N_RUNS, seed=0, backend=backend, w_bar=W_BAR, **kw)
    return time.perf_counter() - t0, res


def run() -> list[dict]:
    """The speed targets (module docstring), one row each."""
    run_scenario("reach_avoid", n_runs=2, T=STRETCHED_T["reach_avoid"])  # warm-up (kernels)
    rows = []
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
    """RandomMultitarget at its stretched T: ``overlap="subsets"`` against the completion
    orders, and against the 1 s target."""
    rows = []
    T = STRETCHED_T["random_multitarget"]
    sub = run_scenario("random_multitarget", n_runs=N_RUNS, seed=0, w_bar=W_BAR, T=T,
                       overlap="subsets", max_branches=64)
    orders = run_scenario("random_multitarget", n_runs=N_RUNS, seed=0, w_bar=W_BAR, T=T)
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

    return {"command": command, "date": datetime.datetime.now(datetime.UTC).isoformat(
        timespec="seconds"), "machine": sh("uname", "-a"), "nproc": sh("nproc"),
        "commit": sh("git", "rev-parse", "HEAD"), "python": platform.python_version(),
        "n_runs": N_RUNS, "limits": LIMITS}


def _cell(name: str, T: int, horizon: str, w: float, backend: str) -> dict:
    row = {"scenario": name, "T": T, "horizon": horizon, "w_bar": w, "backend": backend}
    if backend == "gradient_stlpy" and w != 0:
        row.update(status="not applicable", message="stlpy's setting is w_bar = 0")
        return row
    t0 = time.perf_counter()
    res = run_scenario(name, n_runs=N_RUNS, seed=0, backend=backend, w_bar=w, T=T, **LIMITS)
    out = res.row()
    out.pop("scenario")
    out.pop("backend")
    row.update(out, wall_seconds=time.perf_counter() - t0, limits=LIMITS)
    return row


def table(scenarios=SCENARIOS, columns=COLUMNS, w_bars=(0.0, W_BAR), path: Path = TABLE,
          command: str = "", resume: bool = False) -> dict:
    """Compute the table cell by cell, rewriting ``path`` after each (module docstring);
    ``resume`` keeps the cells an interrupted run finished (their provenance is kept under
    ``resumed_from``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"provenance": _provenance(command), "columns": list(columns), "complete": False,
           "rows": []}
    done: set = set()
    if resume and path.exists():  # keep the finished cells, say so in the provenance
        old = json.loads(path.read_text())
        doc["rows"] = old["rows"]
        doc["provenance"]["resumed_from"] = old["provenance"]
        done = {(r["scenario"], r["T"], r["w_bar"], r["backend"]) for r in old["rows"]}
    run_scenario("reach_avoid", n_runs=2, T=STRETCHED_T["reach_avoid"])  # warm-up (kernels)
    for name in scenarios:
        for horizon, T in (("stlpy", SETUPS[name].T), ("stretched", STRETCHED_T[name])):
            for w in w_bars:
                for backend in columns:
                    if (name, T, w, backend) in done:
                        continue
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


def speed(path: Path = SPEED, command: str = "", full: bool = False) -> dict:
    """:func:`subsets_rows` (or, with ``full``, all of :func:`run`'s rows) with provenance,
    written to ``path``. The other targets are read from the table (its w̄ = 0.01 cells at the
    stretched T: tTLT and MILP measured in the same run)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"provenance": _provenance(command), "rows": run() if full else subsets_rows()}
    path.write_text(json.dumps(doc, indent=1, default=float))
    return doc


if __name__ == "__main__":
    cmd = "PYTHONPATH=$PWD PYTHONHASHSEED=0 .venv/bin/python benchmarks/bench_stlpy.py "
    if "--table" in sys.argv:
        os.environ.setdefault("PYTHONHASHSEED", "0")
        resume = "--resume" in sys.argv
        table(command=cmd + "--table" + (" --resume" if resume else ""), resume=resume)
    elif "--speed" in sys.argv:
        full = "--full" in sys.argv
        speed(command=cmd + "--speed" + (" --full" if full else ""), full=full)
    else:
        for r in run():
            print(r)
