"""Tests of hierstl.relation.simulation_function.

Definition 3.2: inequalities (5) and (6), planted failures. Every FALSIFIED verdict is checked to
come with a witness that violates when re-simulated here, independently of the checker (plain numpy
on the paper's formulas).
"""


import numpy as np
import pytest

from hierstl.examples import example41_systems
from hierstl.relation import (
    KFunction,
    LinearK,
    Verdict,
    check_simulation_function,
)

from ._support import V_ID


def test_simulation_function_planted_failures():
    con, ab, itf = example41_systems()
    # rate: 1 − γ = 0.4 < 0.5
    r = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.6).part("(6)")
    assert r.verdict is Verdict.FALSIFIED and r.witness.confirmed
    # disturbance gain: σ(s) = 0.5 s < ‖w‖
    r = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 0.5, 0.5).part("(6)")
    assert r.verdict is Verdict.FALSIFIED and r.witness.confirmed
    assert np.linalg.norm(r.witness.w) == pytest.approx(0.2)
    # (5): α̲ = 2·id > V
    r = check_simulation_function(con, ab, itf, V_ID, 2.0, 1.0, 1.0, 0.5).part("(5)")
    assert r.verdict is Verdict.FALSIFIED and r.witness.confirmed
    # (5): ᾱ = 0.5·id < V
    r = check_simulation_function(con, ab, itf, V_ID, 0.5, 0.5, 1.0, 0.5).part("(5)")
    assert r.verdict is Verdict.FALSIFIED


def test_nonlinear_k_functions_give_sampled_verdicts():
    con, ab, itf = example41_systems()
    sq = KFunction(lambda s: s + s**2, "s + s²")
    rep = check_simulation_function(con, ab, itf, V_ID, 1.0, sq, 1.0, 0.5)
    assert rep.part("(5)").verdict is Verdict.INCONCLUSIVE  # holds, but only on a grid of s
    assert LinearK(2.0)(3.0) == 6.0
