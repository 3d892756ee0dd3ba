"""tTLT construction, online synthesis and batched closed loop on the Section V scenario.

Printed beside the paper's Matlab figures (Dell i7-6600U, R2018b): 2.4692 s for the tTLT
construction and 0.322 s per online step (average over 100 realizations). The paper's online
figure is per realization and step; ours is one abstract step (the abstract run is shared by all
realizations) — the concrete side costs one interface evaluation per step, batched.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from hierstl.examples import example41, section5
from hierstl.hierarchy import closed_loop, event_times, initialize
from hierstl.report import median_seconds
from hierstl.stl import parse
from hierstl.ttlt import construct_abstract, construct_concrete
from hierstl.ttlt.online import OnlineSynthesizer

PAPER_CONSTRUCTION_S = 2.4692
PAPER_ONLINE_STEP_S = 0.322


def _median(fn, repeat: int) -> float:
    """Seconds per call by the library's one timer, :func:`hierstl.report.median_seconds`."""
    return median_seconds(fn, repeat=repeat)


def _online_per_step(tree, rule: str, z0, n_steps: int, **kw) -> float:
    syn = OnlineSynthesizer(tree, rule=rule, **kw)
    syn.precompile()
    A, B = tree.plan.model.A, tree.plan.model.B

    def run() -> None:
        z = np.asarray(z0, float)
        pr = syn.initial_progress(z)
        for k in range(n_steps):
            v, pr, _ = syn.step(z, k, pr)
            z = A @ z + B @ v

    return _median(run, 5) / n_steps


_COLD = """
import time
t = time.perf_counter()
from hierstl.examples import section5
sc = section5()
t1 = time.perf_counter()
sc.initialize()
print(time.perf_counter() - t1, t1 - t)
"""


def _first_call_in_fresh_process(cache_dir: str | None) -> tuple[float, float]:
    """(first construction, import + scenario) seconds in a new interpreter. With
    ``cache_dir`` an empty directory, Numba's compile cache is redirected there, so the
    kernels are compiled anew (the cost a new machine pays once)."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", _COLD], capture_output=True, text=True,
                         env=env, check=True, cwd=Path(__file__).resolve().parent.parent)
    first, setup = (float(v) for v in out.stdout.split())
    return first, setup


def run() -> list[dict]:
    sc = section5()
    rows: list[dict] = []
    sc.initialize()  # warm caches of imports
    t_abs = _median(sc.initialize, 5)
    tree = sc.initialize()
    fe = sc.formula.tighten(sc.eps)
    t_sets = _median(lambda: construct_abstract(sc.abstract, fe, engine="sets"), 3)
    rows.append({"name": "section5 tTLT construction (Σ′, φ^ε), default engine (planar)",
                 "ours_s": t_abs, "peer": "same construction through hierstl.sets (set layer)",
                 "peer_s": t_sets, "ratio": t_sets / t_abs,
                 "paper_s": PAPER_CONSTRUCTION_S, "target_s": 0.010,
                 "pieces_root_k0": len(tree.satisfiable_set().pieces)})
    first, setup = _first_call_in_fresh_process(None)
    rows.append({"name": "section5 tTLT construction, first call in a fresh process "
                 "(compiled kernels loaded from the cache)", "ours_s": first,
                 "import_s": setup})
    tmp = tempfile.mkdtemp(prefix="hierstl-numba-")
    try:
        first, setup = _first_call_in_fresh_process(tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    rows.append({"name": "section5 tTLT construction, first call with an empty compile cache "
                 "(once per machine: Numba compiles the kernels)", "ours_s": first,
                 "import_s": setup})
    for label, text in (
            ("visit S1 and S2 within 40 s in any order (2 completion orders)",
             "G[0,inf)(X & !O) & F[0,40] S1 & F[0,40] S2"),
            ("S1 within 5 s and stay, or S2 in [20, 40] s (2 branches)",
             "G[0,inf)(X & !O) & (F[0,5] G[0,5] S1 | F[20,40] S2)")):
        phi = parse(text, predicates=sc.regions)
        rows.append({"name": f"section5 system, {label}: tTLT construction",
                     "ours_s": _median(lambda phi=phi: initialize(sc.abstract, phi, sc.eps), 5)})
    t_conc = _median(lambda: construct_concrete(sc.concrete, sc.formula), 3)
    rows.append({"name": "section5 tTLT construction (Σ, φ, direct)", "ours_s": t_conc,
                 "paper_s": "", "target_s": ""})
    syn = OnlineSynthesizer(tree, rule=sc.rule, gain=sc.gain, max_step=sc.max_step)
    rows.append({"name": "section5 precompile online data (all tube sets)",
                 "ours_s": _median(lambda: OnlineSynthesizer(
                     tree, rule=sc.rule, gain=sc.gain, max_step=sc.max_step).precompile(), 3),
                 "sets": syn.precompile()})
    for rule in ("goal", "least_norm", "margin"):
        kw = {"gain": sc.gain, "max_step": sc.max_step} if rule == "goal" else {}
        rows.append({"name": f"section5 online step ({rule})",
                     "ours_s": _online_per_step(tree, rule, sc.z0, sc.n_steps, **kw),
                     "paper_s": PAPER_ONLINE_STEP_S, "target_s": 0.0002})
    ctrl = sc.controller(tree)
    ctrl.synthesizer.precompile()
    w = np.random.default_rng(0).uniform(-0.2, 0.2, (100, sc.n_steps, 2))
    t_loop = _median(lambda: closed_loop(ctrl, sc.z0, sc.n_steps, disturbances=w, eps=sc.eps,
                                         formula=sc.formula, regions=sc.target_regions), 5)
    rows.append({"name": "section5 closed loop: abstract run + 100 concrete runs + report",
                 "ours_s": t_loop, "per_run_ms": 1e3 * t_loop / 100})
    w1000 = np.random.default_rng(0).uniform(-0.2, 0.2, (1000, sc.n_steps, 2))
    t_loop1000 = _median(lambda: closed_loop(ctrl, sc.z0, sc.n_steps, disturbances=w1000,
                                             eps=sc.eps, formula=sc.formula,
                                             regions=sc.target_regions), 5)
    rows.append({"name": "section5 closed loop: abstract run + 1000 concrete runs + report",
                 "ours_s": t_loop1000, "per_run_ms": 1e3 * t_loop1000 / 1000})
    res1000 = closed_loop(ctrl, sc.z0, sc.n_steps, disturbances=w1000, eps=sc.eps,
                          formula=sc.formula)
    y1000, times = res1000.concrete.y, res1000.abstract.times
    rows.append({"name": "section5 event_times, 1000 runs × 161 samples, S1 and S2",
                 "ours_s": _median(lambda: event_times(y1000, times, sc.target_regions), 5)})
    x = np.broadcast_to(sc.z0, (100, 2)).copy()
    res = closed_loop(ctrl, sc.z0, sc.n_steps, disturbances=w, eps=sc.eps, formula=sc.formula)
    v, z = res.abstract.v, res.abstract.z
    f = sc.concrete.f

    def concrete_only() -> None:
        xk = x
        for k in range(sc.n_steps):
            xk = f(xk, ctrl.u_v(v[k], xk, z[k]), w[:, k])

    rows.append({"name": "section5 100 concrete runs × 160 steps (simulation only)",
                 "ours_s": _median(concrete_only, 5), "target_s": "a few ms"})
    e41 = example41()
    rows.append({"name": "example41 tTLT construction (Σ′, 64-gon balls)",
                 "ours_s": _median(e41.initialize, 3)})
    rows.append({"name": "example41 tTLT construction (Σ, robust, 64-gon balls)",
                 "ours_s": _median(lambda: construct_concrete(e41.concrete, e41.formula), 3)})
    return rows


if __name__ == "__main__":  # pragma: no cover
    for r in run():
        print(r)
