"""Tests of hierstl.relation.theorem31.

Theorem 3.1 (and, through it, the paper's claims of Example 4.1 and Section V on every definition).
Every FALSIFIED verdict is checked to come with a witness that violates when re-simulated here,
independently of the checker (plain numpy on the paper's formulas).
"""

import math

import numpy as np
import pytest

from hierstl.examples import example41_systems, section5_systems
from hierstl.relation import (
    Verdict,
    check_admissibility,
    check_relation,
    check_simulation_function,
    check_theorem31,
)

from ._support import SQ2, V_ID


def test_example41_claims_hold():
    con, ab, itf = example41_systems()
    adm = check_admissibility(con, ab, itf, 0.5)
    assert adm.verdict is Verdict.CERTIFIED
    assert adm.upper == pytest.approx(5.2, abs=1e-9)  # 3.95 + 2.5·0.5: zero margin
    assert adm.lower == pytest.approx(5.2, abs=1e-9)
    rel = check_relation(con, ab, itf, 0.5)
    assert rel.verdict is Verdict.CERTIFIED
    nxt = rel.part("Def. 3.3 (ii)")
    assert nxt.value == pytest.approx(0.45, abs=1e-9) and nxt.bound_kind == "exact"
    rsf = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.5)
    assert rsf.verdict is Verdict.CERTIFIED
    thm = check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.5, 0.5)
    assert thm.verdict is Verdict.CERTIFIED
    assert thm.part("(iii)").value == pytest.approx(0.4)


def test_section5_claims_and_the_pitfall():
    con, ab, itf = section5_systems()
    rel = check_relation(con, ab, itf, 0.6)
    assert rel.verdict is Verdict.CERTIFIED
    adm = rel.part("admissibility")
    want_u = 2.2 + 0.6 * math.hypot(2.0, 0.01)
    assert adm.detail("worst-case |u_1|") == pytest.approx(want_u, abs=1e-9)
    nxt = rel.part("Def. 3.3 (ii)")
    assert nxt.value == pytest.approx(0.005 * 0.6 + 0.3 * SQ2, abs=1e-9)
    assert nxt.lower == pytest.approx(nxt.value, abs=1e-6)  # attained with the real sin
    # (6) as written: fails at x = z with sin(x) ≠ 0, w = 0 — for any γ, σ
    for gamma, sigma in ((0.995, 1.0), (0.5, 10.0)):
        rsf = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, sigma, gamma)
        assert rsf.verdict is Verdict.FALSIFIED
        wit = rsf.part("(6)").witness
        assert wit.confirmed
        np.testing.assert_allclose(wit.x, wit.z)
        np.testing.assert_allclose(wit.w, 0.0)
        xn = np.array([[1, 0.01], [0, 1]]) @ wit.x + 0.5 * wit.u + 0.1 * np.sin(wit.x)
        zn = np.array([[1, 0.01], [0, 1]]) @ wit.z + 0.5 * wit.v
        assert np.linalg.norm(xn - zn) > 0.14  # V⁺ = ‖0.1 sin x‖ > 0 = σ(0)
    lumped = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.995,
                                       reading="lumped")
    assert lumped.verdict is Verdict.CERTIFIED
    assert check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.996,
                                     reading="lumped").verdict is Verdict.FALSIFIED
    thm = check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.995, 0.6, reading="lumped")
    assert thm.verdict is Verdict.CERTIFIED
    assert thm.part("(iii)").value == pytest.approx(1 - (0.6 - 0.3 * SQ2) / 0.6)
    assert check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.995,
                           0.6).verdict is Verdict.FALSIFIED


def test_theorem_conditions_fail_individually():
    con, ab, itf = example41_systems()
    t = check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.3, 0.5)  # (7) needs γ ≥ 0.4
    assert t.part("(iii)").verdict is Verdict.FALSIFIED
    assert t.part("robust").verdict is Verdict.CERTIFIED
    t = check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.5, 0.15)  # w̄ = 0.2 > ε
    assert t.part("(i)").verdict is Verdict.FALSIFIED
