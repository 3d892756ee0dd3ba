"""Online synthesis: feasible input sets, choice rules against LP/QP oracles, task tracking."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from hierstl.errors import InfeasibleStepError, NotSatisfiableError
from hierstl.sets.affine import AffineDynamics
from hierstl.ttlt.online import OnlineSynthesizer, Progress

from .conftest import A_PAPER, B_PAPER


def _states_in(S, rng, n):
    lo, hi = np.array([0.0, 0.0]), np.array([6.0, 4.0])
    out = []
    while len(out) < n:
        z = lo + (hi - lo) * rng.random(2)
        if S.contains(z):
            out.append(z)
    return out


def test_feasible_input_set_is_exact_per_piece(small_tree):
    syn = OnlineSynthesizer(small_tree)
    rng = np.random.default_rng(0)
    task = small_tree.plan.tasks[1]
    pr = Progress(1, None, (3, None), (1, None))
    for k in (2, 6, 9):
        target = task.tube.at(k + 1)
        for z in _states_in(task.tube.at(k), rng, 5):
            Uz = syn.feasible_inputs(z, k, pr)
            assert not Uz.is_empty()
            V = rng.uniform(-2.2, 2.2, (400, 2))
            inU = np.asarray(Uz.contains(V))
            nxt = V @ B_PAPER.T + A_PAPER @ z
            lands = np.asarray(target.contains(nxt))
            assert np.array_equal(inU, lands)


def _qp_closest(pieces, c):
    best = None
    for P in pieces:
        cons = {"type": "ineq", "fun": lambda v, P=P: np.asarray(P.b) - np.asarray(P.A) @ v}
        x0 = P.chebyshev_ball().center
        r = minimize(lambda v: np.sum((v - c) ** 2), x0, constraints=[cons], method="SLSQP",
                     options={"ftol": 1e-12, "maxiter": 200})
        val = np.sum((r.x - c) ** 2)
        if best is None or val < best[0]:
            best = (val, r.x)
    return best


def test_least_norm_matches_qp_oracle(small_tree):
    syn = OnlineSynthesizer(small_tree, rule="least_norm")
    rng = np.random.default_rng(1)
    task = small_tree.plan.tasks[1]
    pr = Progress(1, None, (3, None), (1, None))
    for k in (4, 8):
        for z in _states_in(task.tube.at(k), rng, 4):
            v, *_ = syn.choose(z, k, pr)
            Uz = syn.feasible_inputs(z, k, pr)
            val, _ = _qp_closest(Uz.pieces, np.zeros(2))
            assert np.sum(v ** 2) == pytest.approx(val, abs=1e-6)
            assert bool(Uz.contains(v))


def test_margin_rule_matches_lp_oracle(small_tree):
    syn = OnlineSynthesizer(small_tree, rule="margin")
    rng = np.random.default_rng(2)
    task = small_tree.plan.tasks[1]
    pr = Progress(1, None, (3, None), (1, None))
    Ub = np.vstack((np.eye(2), -np.eye(2)))
    for k in (4, 8):
        target = task.tube.at(k + 1)
        for z in _states_in(task.tube.at(k), rng, 3):
            v, *_ = syn.choose(z, k, pr)
            best = -np.inf
            for P in target.pieces:
                H, h = np.asarray(P.A), np.asarray(P.b)
                # max r: H(Az + Bv) + r <= h, v in U'
                A_ub = np.vstack((np.hstack((H @ B_PAPER, np.ones((len(h), 1)))),
                                  np.hstack((Ub, np.zeros((4, 1))))))
                b_ub = np.concatenate((h - H @ A_PAPER @ z, 2.2 * np.ones(4)))
                res = linprog([0, 0, -1], A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * 3)
                if res.status == 0:
                    best = max(best, -res.fun)
            nxt = A_PAPER @ z + B_PAPER @ v
            got = max(float(np.min(np.asarray(P.b) - np.asarray(P.A) @ nxt))
                      for P in target.pieces)
            assert got == pytest.approx(best, abs=1e-7)


@pytest.mark.parametrize("rule", ["goal", "least_norm", "margin"])
def test_rules_complete_the_small_task(small_tree, rule):
    syn = OnlineSynthesizer(small_tree, rule=rule, gain=0.5)
    z = np.array([0.5, 3.5])
    pr = syn.initial_progress(z)
    events = []
    for k in range(12):
        v, pr, info = syn.step(z, k, pr)
        assert np.all(np.abs(v) <= 2.2 + 1e-9)
        events += info.events
        z = A_PAPER @ z + B_PAPER @ v
    assert pr.done
    assert pr.activated[0] is not None and pr.satisfied[0] == pr.activated[0] + 2
    assert 7 <= pr.satisfied[1] <= 10
    assert any("activated" in e for e in events)


def test_errors_name_step_and_subformula(small_tree):
    syn = OnlineSynthesizer(small_tree)
    with pytest.raises(NotSatisfiableError, match="outside the satisfiable set"):
        syn.initial_progress([3.0, 1.0])  # inside the obstacle
    pr = Progress(1, None, (3, None), (1, None))
    with pytest.raises(InfeasibleStepError, match=r"step 9.*F\[7,10\] S2") as info:
        syn.choose(np.array([5.8, 3.8]), 9, pr)  # too far from S2 with one step left
    assert info.value.step == 9
    with pytest.raises(InfeasibleStepError, match="can no longer be satisfied"):
        syn.choose(np.array([1.0, 1.0]), 10, pr)  # window of F S2 closed
    with pytest.raises(ValueError, match="unknown rule"):
        OnlineSynthesizer(small_tree, rule="fastest")


def test_direct_robust_online_synthesis_satisfies_phi_for_extreme_disturbances():
    """Direct approach: the robust tree on a disturbed model, online with the true state."""
    from hierstl.sets import Polytope
    from hierstl.stl import parse
    from hierstl.ttlt import BackwardModel, construct

    from .conftest import SMALL_REGIONS, SMALL_TEXT, box

    W = box([-0.1, -0.1], [0.1, 0.1])
    model = BackwardModel(AffineDynamics(A_PAPER, B_PAPER), box([-2.2, -2.2], [2.2, 2.2]), W=W,
                          sampling_period=1.0, kind="concrete")
    phi = parse(SMALL_TEXT, predicates=SMALL_REGIONS)
    tree = construct(model, phi)
    syn = OnlineSynthesizer(tree, rule="margin")
    rng = np.random.default_rng(0)
    V = np.asarray(Polytope.box([-0.1, -0.1], [0.1, 0.1]).vertices())
    for _ in range(5):
        x = np.array([0.5, 3.5])
        pr = syn.initial_progress(x)
        traj = [x]
        for k in range(12):
            u, pr, _ = syn.step(x, k, pr)
            x = A_PAPER @ x + B_PAPER @ u + V[rng.integers(0, 4)]
            traj.append(x)
        assert pr.done
        assert phi.robustness(np.array(traj))[0] >= -1e-9


def test_default_margin_keeps_q_strictly_inside_on_section5():
    """The default margin (1 % of ε) makes ρ^{φ^ε}(q) > 0 strictly on the Section V task
    (margin 0 runs on the tightened boundary, ρ ≈ 0)."""
    from hierstl.examples.section5 import section5
    from hierstl.hierarchy import closed_loop
    from hierstl.ttlt.online import DEFAULT_MARGIN_FRACTION, OnlineSynthesizer

    sc = section5()
    ctrl = sc.controller()
    assert ctrl.synthesizer.margin == pytest.approx(DEFAULT_MARGIN_FRACTION * sc.eps)
    res = closed_loop(ctrl, sc.z0, sc.n_steps, eps=sc.eps, formula=sc.formula, n_runs=4)
    assert res.abstract.rho_eps >= 0.9 * ctrl.synthesizer.margin
    ctrl.synthesizer = OnlineSynthesizer(ctrl.tree, rule=sc.rule, gain=sc.gain,
                                         max_step=sc.max_step, margin=0.0)
    res0 = closed_loop(ctrl, sc.z0, sc.n_steps, eps=sc.eps, formula=sc.formula, n_runs=4)
    assert abs(res0.abstract.rho_eps) < 1e-9
    with pytest.raises(ValueError, match="margin must be >= 0"):
        OnlineSynthesizer(ctrl.tree, margin=-1.0)
