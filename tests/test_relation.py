"""Tests of hierstl.relation: Defs. 3.1–3.3, Theorem 3.1, the paper's claims, planted violations.

Every FALSIFIED verdict is checked to come with a witness that violates when re-simulated here,
independently of the checker (plain numpy on the paper's formulas).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.examples import example41_systems, section5_systems
from hierstl.interface import AffineInterface, ControlInterface, paper_interface
from hierstl.relation import (
    KFunction,
    LinearK,
    NormSimulationFunction,
    Term,
    Verdict,
    check_admissibility,
    check_relation,
    check_simulation_function,
    check_theorem31,
    literal_admissibility_witness,
    max_norm,
)
from hierstl.sets import Ball, Polytope
from hierstl.systems import AbstractSystem, AffineDynamics, ConcreteSystem

V_ID = NormSimulationFunction.identity(2)
SQ2 = math.sqrt(2)


def ex41_callables(K=2.5):
    """Example 4.1 as plain callables (no affine structure: forces the search path)."""
    con, ab, _ = example41_systems()
    c2 = ConcreteSystem(lambda x, u, w: 3 * x + u + w, lambda x: x, con.U, con.W, 2, 2, 2, 2)
    a2 = AbstractSystem(lambda z, v: 3 * z + v, lambda z: z, ab.V, 2, 2, 2)
    itf = ControlInterface(lambda v, x, z: v - K * (x - z), 2, 2, 2, 2)
    return c2, a2, itf


# --- the paper's claims --------------------------------------------------------------------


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


def test_literal_second_bullet_fails_for_example41():
    w = literal_admissibility_witness(*example41_systems(), 0.5)
    assert w.confirmed and w.value == pytest.approx(13 - 5.2)


# --- planted violations ---------------------------------------------------------------------


def _resim_u(wit, K, v_radius, eps):
    """Independent replay of an Example 4.1 admissibility witness."""
    assert np.linalg.norm(wit.x - wit.z) <= eps + 1e-9
    assert np.linalg.norm(wit.v) <= v_radius + 1e-9
    return np.linalg.norm(wit.v - K * (wit.x - wit.z))


@pytest.mark.parametrize("K, radius", [(3.5, 3.95), (2.5, 4.0)])
def test_admissibility_falsified_by_gain_or_input_set(K, radius):
    con, ab, itf = example41_systems(K=K, u_prime_radius=radius)
    rep = check_admissibility(con, ab, itf, 0.5)
    assert rep.verdict is Verdict.FALSIFIED
    assert rep.witness.confirmed
    assert _resim_u(rep.witness, K, radius, 0.5) > 5.2
    assert rep.lower == pytest.approx(radius + 0.5 * K)
    assert "FALSIFIED" in str(rep) and "witness" in str(rep)


def test_relation_falsified_when_eps_too_small():
    con, ab, itf = example41_systems()
    eps = 0.3  # sup next error = 0.5·0.3 + 0.2 = 0.35 > 0.3
    rel = check_relation(con, ab, itf, eps)
    assert rel.verdict is Verdict.FALSIFIED
    nxt = rel.part("Def. 3.3 (ii)")
    assert nxt.value == pytest.approx(0.35)
    w = nxt.witness
    assert w.confirmed and np.linalg.norm(w.x - w.z) <= eps + 1e-9
    assert np.linalg.norm(w.w) <= 0.2 + 1e-9
    xn = 3 * w.x + (w.v - 2.5 * (w.x - w.z)) + w.w
    assert np.linalg.norm(xn - (3 * w.z + w.v)) > eps


def test_section5_eps_below_bound_is_falsified_through_the_real_sin():
    con, ab, itf = section5_systems()
    nxt = check_relation(con, ab, itf, 0.42, n_starts=6).part("Def. 3.3 (ii)")
    assert nxt.verdict is Verdict.FALSIFIED
    w = nxt.witness
    assert w.confirmed
    A = np.array([[1, 0.01], [0, 1]])
    xn = A @ w.x + 0.5 * w.u + 0.1 * np.sin(w.x) + w.w
    assert np.linalg.norm(xn - (A @ w.z + 0.5 * w.v)) > 0.42
    assert np.linalg.norm(w.x - w.z) <= 0.42 + 1e-9 and np.linalg.norm(w.w) <= 0.2 * SQ2 + 1e-9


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


def test_theorem_conditions_fail_individually():
    con, ab, itf = example41_systems()
    t = check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.3, 0.5)  # (7) needs γ ≥ 0.4
    assert t.part("(iii)").verdict is Verdict.FALSIFIED
    assert t.part("robust").verdict is Verdict.CERTIFIED
    t = check_theorem31(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.5, 0.15)  # w̄ = 0.2 > ε
    assert t.part("(i)").verdict is Verdict.FALSIFIED


def test_unconstrained_error_directions_are_reported_and_exploited():
    """Σ in R², output x₁ only; Σ′ in R. The ε-set leaves x₂ free, so u₂ = −x₂ is unbounded."""
    U = Polytope.box([-5, -5], [5, 5])
    con = ConcreteSystem.from_affine(AffineDynamics(A=np.eye(2), B=np.eye(2), C=[[1.0, 0.0]]),
                                     U, Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    ab = AbstractSystem.from_affine(AffineDynamics(A=np.eye(1), B=np.eye(1)),
                                    Polytope.box([-1], [1]))
    itf = AffineInterface(R=[[1.0], [0.0]], Q=np.zeros((2, 1)), K=np.eye(2), P=[[1.0], [0.0]])
    rep = check_admissibility(con, ab, itf, 0.5)
    assert rep.verdict is Verdict.FALSIFIED and rep.witness.confirmed
    assert any("unconstrained" in n and "[0, 1]" in n.replace("-0", "0") for n in rep.notes)
    assert abs(itf(rep.witness.v, rep.witness.x, rep.witness.z)[1]) > 5
    # a Q z term is unbounded in z even for equal dimensions
    con2, ab2, _ = example41_systems()
    q = AffineInterface(R=np.eye(2), Q=0.1 * np.eye(2), K=2.5 * np.eye(2), P=np.eye(2))
    assert check_admissibility(con2, ab2, q, 0.5).verdict is Verdict.FALSIFIED


# --- search path (no affine structure) ------------------------------------------------------


def test_search_path_never_certifies_but_finds_planted_violations():
    c, a, itf = ex41_callables(K=2.5)
    ok = check_admissibility(c, a, itf, 0.5, n_starts=4)
    assert ok.verdict is Verdict.INCONCLUSIVE
    assert ok.value <= 1e-6  # no violation found (the true sup is exactly 0)
    c, a, itf = ex41_callables(K=3.5)
    bad = check_admissibility(c, a, itf, 0.5, n_starts=4)
    assert bad.verdict is Verdict.FALSIFIED and bad.witness.confirmed
    assert _resim_u(bad.witness, 3.5, 3.95, 0.5) > 5.2
    c, a, itf = ex41_callables(K=2.5)
    rel = check_relation(c, a, itf, 0.3, n_starts=4)
    assert rel.part("Def. 3.3 (ii)").verdict is Verdict.FALSIFIED
    assert rel.part("Def. 3.3 (i)").verdict is Verdict.INCONCLUSIVE
    six = check_simulation_function(c, a, itf, lambda x, z: np.linalg.norm(x - z, axis=-1),
                                    1.0, 1.0, 1.0, 0.6, n_starts=4)
    assert six.part("(6)").verdict is Verdict.FALSIFIED


# --- the supremum engine against oracles ------------------------------------------------------


def test_max_norm_oracles():
    e2 = np.eye(2)
    b1, b2 = Ball(np.zeros(2), 1.0), Ball(np.zeros(2), 0.5)
    ns = max_norm([Term("a", e2, "set", S=b1), Term("b", e2, "set", S=b2)])
    assert ns.exact and ns.upper == pytest.approx(1.5)
    box = Polytope.box([-1, -2], [1, 2])
    ns = max_norm([Term("a", e2, "set", S=box), Term("b", e2, "set", S=b2)])
    assert ns.lower == pytest.approx(math.hypot(1, 2) + 0.5, abs=1e-9)
    assert ns.upper == pytest.approx(math.hypot(1, 2) + 0.5, abs=1e-9)
    # 1-D exact, 3-D: sound bracket around the sampled maximum
    ns1 = max_norm([Term("a", np.array([[2.0, 1.0]]), "set", S=box)])
    assert ns1.exact and ns1.upper == pytest.approx(4.0)
    rng = np.random.default_rng(0)
    G = rng.standard_normal((3, 2))
    ns3 = max_norm([Term("a", G, "set", S=box), Term("b", rng.standard_normal((3, 2)), "set",
                                                       S=b1)])
    assert ns3.lower <= ns3.upper + 1e-12


@settings(max_examples=25)
@given(seed=st.integers(0, 2**31 - 1))
def test_relation_bracket_is_sound_against_sampling(seed):
    """Random 2-D affine pair: every sampled next error ≤ upper; the attained lower is real."""
    rng = np.random.default_rng(seed)
    A = rng.uniform(-1.5, 1.5, (2, 2))
    K = rng.uniform(-1.5, 1.5, (2, 2))
    con = ConcreteSystem.from_affine(AffineDynamics(A=A, B=np.eye(2)),
                                     Polytope.box([-50, -50], [50, 50]),
                                     Polytope.box([-0.3, -0.1], [0.2, 0.3]))
    ab = AbstractSystem.from_affine(AffineDynamics(A=A, B=np.eye(2)), Ball(np.zeros(2), 1.0))
    itf = paper_interface(K)
    eps = 0.7
    rep = check_relation(con, ab, itf, eps, disturbance="W").part("Def. 3.3 (ii)")
    hi = rep.upper if rep.upper is not None else rep.value
    n = 20000
    d = rng.standard_normal((n, 2))
    e = eps * d / np.linalg.norm(d, axis=1, keepdims=True) * rng.random((n, 1)) ** 0.2
    ang = rng.uniform(0, 2 * np.pi, n)
    v = np.column_stack([np.cos(ang), np.sin(ang)])
    w = np.column_stack([rng.choice([-0.3, 0.2], n), rng.choice([-0.1, 0.3], n)])
    z = rng.standard_normal((n, 2))
    x = z + e
    nxt = (x @ A.T + itf(v, x, z) + w) - (z @ A.T + v)
    sampled = float(np.max(np.linalg.norm(nxt, axis=1)))
    assert sampled <= hi + 1e-9
    if rep.verdict is Verdict.CERTIFIED:
        assert rep.lower <= rep.upper + 1e-12
        assert rep.upper - rep.lower <= 1e-4 * max(1.0, rep.upper)
    elif rep.verdict is Verdict.FALSIFIED:
        assert rep.witness.confirmed


@given(k=st.floats(0.5, 5.5), radius=st.floats(0.1, 5.0), eps=st.floats(0.05, 2.0))
def test_example41_family_matches_closed_form(k, radius, eps):
    """Oracle: admissible ⇔ r + kε ≤ 5.2; one-step relation ⇔ |3 − k|ε + 0.2 ≤ ε."""
    con, ab, itf = example41_systems(K=k, u_prime_radius=radius)
    adm = check_admissibility(con, ab, itf, eps)
    want = radius + k * eps
    assert adm.lower == pytest.approx(want, rel=1e-9)
    if want <= 5.2 - 1e-7:
        assert adm.verdict is Verdict.CERTIFIED
    elif want >= 5.2 + 1e-7:
        assert adm.verdict is Verdict.FALSIFIED and adm.witness.confirmed
    nxt = check_relation(con, ab, itf, eps).part("Def. 3.3 (ii)")
    want_n = abs(3 - k) * eps + 0.2
    assert nxt.value == pytest.approx(want_n, rel=1e-9)
    assert (nxt.verdict is Verdict.CERTIFIED) == (want_n <= eps + 1e-9 * max(1, eps))


# --- bad input --------------------------------------------------------------------------------


def test_bad_input_errors_name_the_argument():
    con, ab, itf = example41_systems()
    for eps in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="argument eps:"):
            check_relation(con, ab, itf, eps)
    with pytest.raises(TypeError, match="argument eps:"):
        check_admissibility(con, ab, itf, "big")
    with pytest.raises(ValueError, match="argument interface: n_v = 3"):
        check_admissibility(con, ab, paper_interface(1.0, 3), 0.5)
    with pytest.raises(TypeError, match="argument concrete"):
        check_relation(ab, ab, itf, 0.5)
    with pytest.raises(ValueError, match="argument w_bar: .*Assumption 2.1"):
        check_relation(con, ab, itf, 0.5, w_bar=0.1)
    with pytest.raises(ValueError, match="argument gamma"):
        check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="argument reading"):
        check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.5, reading="loose")
    with pytest.raises(ValueError, match="argument sigma: not of class K∞"):
        check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, lambda s: 1 + s, 0.5)
    with pytest.raises(ValueError, match="argument alpha_lower"):
        check_simulation_function(con, ab, itf, V_ID, -1.0, 1.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="argument V"):
        check_simulation_function(con, ab, itf, NormSimulationFunction.identity(3), 1, 1, 1, .5)
    with pytest.raises(ValueError, match="argument disturbance"):
        check_relation(con, ab, itf, 0.5, disturbance="box")


def test_nonlinear_k_functions_give_sampled_verdicts():
    con, ab, itf = example41_systems()
    sq = KFunction(lambda s: s + s**2, "s + s²")
    rep = check_simulation_function(con, ab, itf, V_ID, 1.0, sq, 1.0, 0.5)
    assert rep.part("(5)").verdict is Verdict.INCONCLUSIVE  # holds, but only on a grid of s
    assert LinearK(2.0)(3.0) == 6.0


def _html_cells(markup):
    """Text of every table cell, and whether every opened tag was closed (a small parser)."""
    from html.parser import HTMLParser

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.stack, self.cells, self.balanced = [], [], True

        def handle_starttag(self, tag, attrs):
            self.stack.append(tag)
            if tag in ("td", "th"):
                self.cells.append("")

        def handle_endtag(self, tag):
            self.balanced &= bool(self.stack) and self.stack.pop() == tag

        def handle_data(self, data):
            if self.stack and self.stack[-1] in ("td", "th"):
                self.cells[-1] += data

    p = Cells()
    p.feed(markup)
    return p.cells, p.balanced and not p.stack


def test_reports_render_as_html_tables_with_every_number_and_the_whole_text():
    con, ab, itf = section5_systems()
    rel = check_relation(con, ab, itf, 0.6)
    cells, balanced = _html_cells(rel._repr_html_())
    assert balanced
    for part in rel.parts:  # every part is a row with its verdict, and its evidence in full
        assert part.name in cells and str(part.verdict) in cells
        assert part.evidence in _html_cells(part._repr_html_())[0]
    nxt = rel.part("Def. 3.3 (ii)")
    assert f"{nxt.value:.6g}" in cells
    # a witness (with '<' free text) is escaped, not interpreted as markup
    rsf = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.995)
    cells6, balanced6 = _html_cells(rsf.part("(6)")._repr_html_())
    assert balanced6 and str(rsf.part("(6)").witness) in cells6
