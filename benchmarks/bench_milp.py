"""MILP backend against the tTLT on the same problems, and the direct-vs-hierarchical sweep.

Rows (``run() -> list[dict]``, see ``benchmarks/run.py``), all measured in the same run:

1. For the Section V scenario and the double-integrator scenario (both on their abstract
   system Σ′, formula φ^ε, 161 samples): ``ours`` = the MILP (:mod:`hierstl.milp`, HiGHS,
   ``terminal="hold"`` for G_[0,∞)), build + solve from z₀, median of 3 solves of one model;
   ``peer`` = the tTLT: construction (Algorithm 1) + the online run of 160 steps with the
   scenario's choice rule; ``ratio`` = peer / ours. Two MILP objectives: maximal robustness
   (optimal) and pure feasibility (any plan with ρ ≥ 1e-6). Each row also gives ρ^{φ^ε}(q) of
   both plans.
2. The complexity study (:mod:`hierstl.complexity`, task ``"full"``, d = 1, 2, 3; cap 300 s
   per run): ``ours`` = hierarchical tTLT on Σ′ (n_z = d), ``peer`` = direct robust tTLT on Σ
   (n_x = 2d), with pieces, facets, peak traced memory and initial-set volumes.
"""

from __future__ import annotations

import time

import numpy as np

from hierstl.complexity import complexity_study
from hierstl.examples import section5
from hierstl.examples.double_integrator import double_integrator_scenario
from hierstl.milp import milp_initialize
from hierstl.report import median_seconds
from hierstl.ttlt.online import OnlineSynthesizer

CAP_S = 300.0


def _median(fn, repeats: int) -> tuple[float, object]:
    """(seconds per call by the library's one timer, :func:`hierstl.report.median_seconds`; the
    value of the last call)."""
    last: list = [None]
    seconds = median_seconds(lambda: last.__setitem__(0, fn()), repeat=repeats)
    return seconds, last[0]


def _ttlt(sc) -> tuple[float, float]:
    """tTLT construction + online abstract run; returns (seconds, ρ^{φ^ε}(q))."""

    def once():
        tree = sc.initialize()
        syn = OnlineSynthesizer(tree, rule=sc.rule, gain=sc.gain, max_step=sc.max_step)
        z = np.asarray(sc.z0, float)
        zs = [z]
        pr = syn.initial_progress(z)
        for k in range(sc.n_steps):
            v, pr, _ = syn.step(z, k, pr)
            z = sc.abstract.step(z, v)
            zs.append(z)
        return np.asarray(zs)

    t, zs = _median(once, 3)
    q = sc.abstract.output(zs)
    rho = float(sc.formula.tighten(sc.eps).robustness(q, sc.abstract.times(sc.n_steps))[0])
    return t, rho


def _milp_rows(name: str, sc) -> list[dict]:
    t_peer, rho_peer = _ttlt(sc)
    rows = []
    for objective, kw in (("robustness", {}), ("feasibility", {"input_weight": 0.0})):
        t0 = time.perf_counter()
        prog = milp_initialize(sc.abstract, sc.formula, sc.eps, terminal="hold",
                               objective=objective, initial_set=sc.z0, time_limit=120, **kw)
        plan = prog.solve(sc.z0)
        first = time.perf_counter() - t0
        t_solve, plan = _median(lambda p=prog: p.solve(sc.z0), 3)
        ours = prog.stats.build_time_s + t_solve
        rows.append({
            "name": f"{name}: MILP ({objective}) build+solve vs tTLT construction+online",
            "ours_s": ours, "peer": "tTLT construction + 160 online steps", "peer_s": t_peer,
            "ratio": t_peer / ours, "first_call_s": first,
            "milp_rho_eps": plan.robustness, "ttlt_rho_eps": rho_peer,
            "status": plan.status, "binaries": prog.stats.n_binary, "rows": prog.stats.n_rows,
        })
    return rows


def run() -> list[dict]:
    rows: list[dict] = []
    rows += _milp_rows("section5", section5())
    rows += _milp_rows("double integrator", double_integrator_scenario().scenario)
    study = complexity_study(dims=(1, 2, 3), approaches=("hierarchical", "direct"),
                             task="full", cap_s=CAP_S)
    by = {(r.dims, r.approach): r for r in study}
    for d in (1, 2, 3):
        h, dr = by[(d, "hierarchical")], by[(d, "direct")]
        row = {
            "name": f"complexity d={d}: hierarchical tTLT (n_z={d}) vs direct tTLT (n_x={2 * d})",
            "ours_s": h.time_s, "peer": "direct robust tTLT on Σ",
            "peer_s": dr.time_s if dr.finished else (
                f"> {CAP_S:g} (did not finish)" if dr.note.startswith("did not finish")
                else f"failed after {dr.time_s:.1f} s (see peer_note)"),
            "ratio": (dr.time_s / h.time_s) if dr.finished else "",
            "pieces": h.n_pieces, "peer_pieces": dr.n_pieces,
            "facets": h.n_facets, "peer_facets": dr.n_facets,
            "peak_mib": h.peak_mib, "peer_peak_mib": dr.peak_mib,
            "initial_volume": h.initial_volume, "peer_initial_volume": dr.initial_volume,
            "eps": h.eps, "peer_note": dr.note,
        }
        rows.append(row)
    return rows


if __name__ == "__main__":  # pragma: no cover
    for r in run():
        print(r)
