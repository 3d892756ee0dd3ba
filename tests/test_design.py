"""Tests of hierstl.design: SDP interface design, fixed-gain bounds, paper reports.

Every design is handed to the exact checker of hierstl.relation, and compared with closed-form
optima where they exist (Example 4.1: optimal gain 2 + 0.2/ε, largest radius 5 − 2ε).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.design import (
    DesignProblem,
    design_interface,
    design_min_epsilon,
    max_input_set,
    min_epsilon_for_interface,
)
from hierstl.examples import example41_systems, section5_systems
from hierstl.examples.paper_claims import example41_report, section5_report
from hierstl.interface import simulate_closed_loop
from hierstl.relation import (
    Verdict,
    check_relation,
    check_theorem31,
)
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem, ConcreteSystem

SQ2 = math.sqrt(2)


def _with_input_set(ab, U_prime):
    return AbstractSystem.from_affine(ab.affine, U_prime, ab.sampling_period)


def test_fixed_gain_numbers_match_closed_forms():
    con, ab, itf = example41_systems()
    exact, tri = min_epsilon_for_interface(con, ab, itf)
    assert exact.value == pytest.approx(0.4, abs=1e-9) and tri.value == pytest.approx(0.4)
    assert max_input_set(con, ab, itf, 0.5, kind="ball").value == pytest.approx(3.95, abs=1e-7)
    con, ab, itf = section5_systems()
    exact, tri = min_epsilon_for_interface(con, ab, itf)
    assert tri.value == pytest.approx(0.3 * SQ2 / 0.995, rel=1e-9)
    assert exact.value <= tri.value + 1e-9
    s = max_input_set(con, ab, itf, 0.6, kind="box").value
    assert s == pytest.approx(3.5 - 0.6 * math.hypot(2, 0.01), abs=1e-12)
    # the bound is tight: slightly larger U′ is refuted, the bound itself certified
    for h, verdict in ((s - 1e-6, Verdict.CERTIFIED), (s + 1e-6, Verdict.FALSIFIED)):
        ab2 = _with_input_set(ab, Polytope.box([-h, -h], [h, h]))
        assert check_relation(con, ab2, itf, 0.6).part("admissibility").verdict is verdict


def test_example41_design_is_optimal_and_certified():
    con, ab, _ = example41_systems()
    d = design_interface(con, ab, 0.5, kind="ball")
    assert d.size == pytest.approx(4.0, abs=1e-5)  # 5 − 2ε; the paper's K = 2.5 gives 3.95
    np.testing.assert_allclose(d.K, 2.4 * np.eye(2), atol=1e-4)
    ab_d = _with_input_set(ab, d.U_prime)
    assert check_relation(con, ab_d, d.interface, 0.5).verdict is Verdict.CERTIFIED
    thm = check_theorem31(con, ab_d, d.interface, d.V, 1.0, 1.0, 1.0, d.gamma, 0.5)
    assert thm.verdict is Verdict.CERTIFIED
    m = design_min_epsilon(con, ab, kind="ball")
    assert m.eps == pytest.approx(0.2, abs=1e-6)  # deadbeat K = 3I: e⁺ = w
    np.testing.assert_allclose(m.K, 3 * np.eye(2), atol=1e-3)
    assert "design" in str(d)


@settings(max_examples=15)
@given(eps=st.floats(0.25, 2.4))
def test_example41_tradeoff_curve(eps):
    """One compiled problem, re-solved: largest radius 5 − 2ε (closed form), certified."""
    con, ab, _ = example41_systems()
    prob = _PROBLEM41
    d = prob.solve(eps)
    assert d.size == pytest.approx(5 - 2 * eps, abs=1e-4)
    ab_d = _with_input_set(ab, d.U_prime)
    assert check_relation(con, ab_d, d.interface, eps).verdict is Verdict.CERTIFIED


_PROBLEM41 = DesignProblem(*example41_systems()[:2], kind="ball")


def test_section5_design_beats_paper_and_is_certified():
    con, ab, itf = section5_systems()
    d = design_interface(con, ab, 0.6, kind="box")
    paper_best = max_input_set(con, ab, itf, 0.6, kind="box").value
    assert d.size >= paper_best - 1e-6 and d.size > 2.2
    ab_d = _with_input_set(ab, d.U_prime)
    assert check_relation(con, ab_d, d.interface, 0.6).verdict is Verdict.CERTIFIED
    m = design_min_epsilon(con, ab)
    assert m.eps == pytest.approx(0.3 * SQ2, abs=1e-5)
    # closed loop under the designed interface: extreme v and w, error ≤ ε, u ∈ U
    rng = np.random.default_rng(1)
    v = rng.choice([-d.size, d.size], size=(40, 25, 2))
    cl = simulate_closed_loop(con, ab_d, d.interface, np.full((40, 2), 0.4), np.zeros((40, 2)),
                              v, "extreme", seed=1)
    assert cl.max_output_error <= 0.6 and np.all(np.abs(cl.concrete.u) <= 3.5 + 1e-9)


def test_lower_dimensional_abstraction():
    """Σ in R² with output y = x₁; x₂ is stable and does not reach y. Σ′ in R: z⁺ = z + v."""
    P = np.array([[1.0], [0.0]])
    con = ConcreteSystem.from_affine(
        AffineDynamics(A=np.diag([1.0, 0.5]), B=np.eye(2), C=[[1.0, 0.0]]),
        Polytope.box([-2, -2], [2, 2]), Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    ab = AbstractSystem.from_affine(AffineDynamics(A=np.eye(1), B=np.eye(1)),
                                    Polytope.box([-1], [1]))
    d = design_interface(con, ab, 0.5, P=P)
    np.testing.assert_allclose(d.K[:, 1], 0.0, atol=1e-8)  # u_v ignores the free direction
    ab_d = _with_input_set(ab, d.U_prime)
    rel = check_relation(con, ab_d, d.interface, 0.5)
    assert rel.verdict is Verdict.CERTIFIED
    assert any("unconstrained" in n for n in rel.part("admissibility").notes)
    # |w₁| ≤ w̄ = 0.1√2 (ball reading): k ≥ 1 − (0.5 − 0.1√2)/0.5, s = 2 − 0.5 k = 2 − 0.1√2
    assert d.size == pytest.approx(2 - 0.1 * SQ2, abs=1e-5)
    # a double-integrator-like coupling (x₂ drives y⁺) cannot be related in one step
    coupled = ConcreteSystem.from_affine(
        AffineDynamics(A=[[1.0, 1.0], [0.0, 1.0]], B=np.eye(2), C=[[1.0, 0.0]]), con.U, con.W)
    with pytest.raises(ValueError, match="C A does not vanish on ker C"):
        design_interface(coupled, ab, 0.5, P=P)


def test_design_bad_input():
    con, ab, _ = example41_systems()
    with pytest.raises(ValueError, match="ε = 0.1 < d̄ = 0.2"):
        design_interface(con, ab, 0.1)
    with pytest.raises(ValueError, match="argument kind"):
        design_interface(con, ab, 0.5, kind="ellipse")
    with pytest.raises(ValueError, match="argument eps:"):
        design_interface(con, ab, -1.0)
    other = AbstractSystem.from_affine(AffineDynamics(A=2 * np.eye(2), B=np.eye(2)), ab.V)
    with pytest.raises(ValueError, match="matching condition A P = P F"):
        design_interface(con, other, 0.5)
    flat = ConcreteSystem.from_affine(AffineDynamics(A=np.eye(2), B=np.eye(2), C=[[1.0, 0.0]]),
                                      con.U, con.W)
    ab1 = AbstractSystem.from_affine(AffineDynamics(A=np.eye(1), B=np.eye(1), C=[[2.0]]),
                                     Polytope.box([-1], [1]))
    with pytest.raises(ValueError, match="matching condition C P = H"):
        design_interface(flat, ab1, 0.5, P=[[1.0], [0.0]])
    with pytest.raises(ValueError, match="argument P: required"):
        design_interface(flat, ab1, 0.5)
    callables = ConcreteSystem(lambda x, u, w: x, lambda x: x, con.U, con.W, 2, 2, 2, 2)
    with pytest.raises(ValueError, match="from_affine"):
        design_interface(callables, ab, 0.5)
    with pytest.raises(ValueError, match="no interface achieves"):
        design_interface(con, ab, 2.6)  # needs k ≥ 2 + 0.2/ε and kε ≤ 5.2: ε ≤ 2.5


def test_paper_reports():
    r41 = example41_report()
    assert [c.verdict for c in r41.claims] == [Verdict.CERTIFIED] * 4 + [Verdict.FALSIFIED]
    assert r41.number("worst-case ‖u‖") == pytest.approx(5.2, abs=1e-9)
    assert r41.number("worst-case next error") == pytest.approx(0.45, abs=1e-9)
    assert r41.number("designed: largest U′ radius at ε = 0.5") == pytest.approx(4.0, abs=1e-5)
    r5 = section5_report()
    verdicts = [c.verdict for c in r5.claims]
    assert verdicts == [Verdict.CERTIFIED, Verdict.CERTIFIED, Verdict.FALSIFIED,
                        Verdict.CERTIFIED, Verdict.CERTIFIED]
    assert r5.number("w̄ (Euclidean radius of W = 0.2√2)") == pytest.approx(0.2 * SQ2)
    assert r5.number("Monte Carlo: max ‖y_k − q_k‖, k ≥ 1 (100 runs × 40 steps)") <= 0.6
    assert "Section V" in str(r5) and "FALSIFIED" in str(r5)


def test_paper_report_prose_follows_the_numbers():
    """The claims' text is generated from the computed numbers (none typed): every number of
    the prose is one of the report's numbers, and the HTML table carries the same text."""
    r41 = example41_report()
    ours = [c.ours for c in r41.claims]
    assert f"{r41.number('worst-case ‖u‖'):.9g}" in ours[2]
    assert f"{r41.number('worst-case next error'):.9g}" in ours[3]
    html = r41._repr_html_()
    for c in r41.claims:
        assert c.claim.replace("&", "&amp;") in html and str(c.verdict) in html


def test_designs_and_closed_loops_render_as_html_tables():
    con, ab, itf = example41_systems()
    d = _PROBLEM41.solve(0.5)
    markup = d._repr_html_()
    assert markup.count("<table") == 1 and f"{d.size:.6g}" in markup and f"{d.gamma:.6g}" in markup
    cl = simulate_closed_loop(con, ab, itf, np.zeros(2), np.zeros(2), np.zeros((3, 2)), "zero")
    markup = cl._repr_html_()
    assert f"{cl.max_output_error:.6g}" in markup and "1/1" in markup
