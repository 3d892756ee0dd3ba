"""stlpy's seven benchmark scenarios: the hierarchy against its peers, measured in the same run.

For each scenario (:data:`hierstl.interop.stlpy.SCENARIOS`, parameters of stlpy's example
scripts) and horizon — stlpy's own T and the stretched T of
:data:`~hierstl.interop.stlpy.STRETCHED_T` — ``ours`` is the hierarchical tTLT (Algorithm 1
construction + 100 closed-loop runs with W = [−0.01, 0.01]⁴, Algorithm 2), and each ``peer`` is
run on the same scenario, horizon, seed and disturbance:

* ``milp`` — the hierarchy with the MILP backend (HiGHS) instead of the tTLT (time limit 30 s);
* ``gradient`` — stlpy's ``ScipyGradientSolver`` (stlpy's T only: its finite-difference
  gradients scale badly with T; cap 60 s), its open-loop inputs on the 100 disturbed runs;
* ``direct`` — the robust tTLT on the 4-D Σ itself (stlpy's T only; cap 30 s).

Columns: success (every run has stlpy robustness ≥ 0 and u_k ∈ U), success rate, worst stlpy
robustness over the runs, status, seconds (construction + online; the interface design is
cached and excluded; stlpy's oracle is excluded), ``ratio`` = peer seconds / ours.
A warm-up run compiles the planar kernels first.

Then, per scenario (RandomMultitarget at its stretched T excepted: each probe rebuilds 120
completion orders), the largest w̄ at which the hierarchy still succeeds
(:func:`~hierstl.interop.stlpy.largest_w_bar`, bisection to 0.0025 on [0, 0.1]) at stlpy's T
(``None``: even w̄ = 0 fails) and at the stretched T.
"""

from __future__ import annotations

import time

from hierstl.interop.stlpy import SCENARIOS, SETUPS, STRETCHED_T, largest_w_bar, run_scenario

N_RUNS = 100
W_BAR = 0.01
PEER_OPTIONS = {"milp": {"milp_time_limit": 30.0}, "gradient": {"gradient_cap": 60.0},
                "direct": {"direct_cap": 30.0}}


def _row(name: str, T: int, ours, peer) -> dict:
    row = {
        "name": f"{name} T={T}", "eps": ours.eps, "ours_success": ours.success,
        "ours_worst_rho": ours.worst_robustness, "ours_status": ours.status,
        "ours_s": ours.total_seconds,
    }
    if peer is not None:
        row.update({
            "peer": peer.backend, "peer_success": peer.success,
            "peer_rate": peer.success_rate, "peer_worst_rho": peer.worst_robustness,
            "peer_status": peer.status, "peer_s": peer.total_seconds,
            "ratio": peer.total_seconds / max(ours.total_seconds, 1e-9),
        })
    return row


def run() -> list[dict]:
    run_scenario("reach_avoid", n_runs=2, T=STRETCHED_T["reach_avoid"])  # warm-up (kernels)
    rows = []
    for name in SCENARIOS:
        for T, peers in ((SETUPS[name].T, ("milp", "gradient", "direct")),
                         (STRETCHED_T[name], ("milp",))):
            ours = run_scenario(name, n_runs=N_RUNS, seed=0, w_bar=W_BAR, T=T)
            for be in peers:
                peer = run_scenario(name, n_runs=N_RUNS, seed=0, backend=be, w_bar=W_BAR, T=T,
                                    **PEER_OPTIONS[be])
                rows.append(_row(name, T, ours, peer))
    for name in SCENARIOS:
        for T in (SETUPS[name].T, STRETCHED_T[name]):
            if name == "random_multitarget" and T == STRETCHED_T[name]:
                continue
            t0 = time.perf_counter()
            w, why = largest_w_bar(name, T=T)
            rows.append({"name": f"largest w_bar {name} T={T}", "largest_w_bar": w,
                         "ours_s": time.perf_counter() - t0, "why": why[:160]})
    return rows


if __name__ == "__main__":
    for r in run():
        print(r)
