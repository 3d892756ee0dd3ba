"""Formula nodes, intervals, PNF conversion and the tightening φ^ε."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    CallableFunction,
    Eventually,
    FalseFormula,
    Interval,
    NormBallFunction,
    Not,
    Or,
    Release,
    TrueFormula,
    Until,
    parse,
    to_pnf,
)

from .strategies import REGIONS, affine_atoms, ball_atoms, formulas, region_atoms, signals

MIXED_ATOMS = st.one_of(affine_atoms(), ball_atoms(), region_atoms())
LIPSCHITZ_ONE = st.one_of(ball_atoms(), region_atoms())


# -- intervals -------------------------------------------------------------------------------
def test_interval_normalisation_and_text():
    assert Interval() == Interval(0, math.inf, False)
    assert Interval(0, math.inf, True).right_closed is False
    assert str(Interval(0, 35)) == "[0,35]"
    assert str(Interval(0, 5, False)) == "[0,5)"
    assert str(Interval(1.5, math.inf)) == "[1.5,inf)"


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((-1, 2), "finite and >= 0"),
        ((math.inf, math.inf), "finite and >= 0"),
        ((3, 2), "right end must be >= left end"),
        ((2, 2, False), r"\[2,2\) is empty"),
        ((0, math.nan), "NaN"),
    ],
)
def test_bad_intervals(args, match):
    with pytest.raises(ValueError, match=match):
        Interval(*args)


def test_interval_type_errors():
    with pytest.raises(TypeError, match="real number"):
        Interval("0", 1)
    with pytest.raises(TypeError, match="Eventually: interval must be an Interval"):
        Eventually(TrueFormula(), "[0,1]")


def test_interval_steps():
    assert Interval(0, 35).steps(0.5) == (0, 70)
    assert Interval(0, 5, False).steps(0.5) == (0, 9)
    assert Interval(50, 75).steps(0.5 * np.arange(10)) == (100, 150)
    assert Interval(0.2, 0.3).steps(1.0) == (1, 0)  # no sample inside
    assert Interval(0.3, 0.5).steps(0.1) == (3, 5)  # 0.3/0.1 = 2.9999999999999996
    assert Interval(1, math.inf).steps(0.5) == (2, math.inf)
    with pytest.raises(ValueError, match="not uniformly spaced"):
        Interval(0, 1).steps([0.0, 1.0, 3.0])
    with pytest.raises(ValueError, match="sampling period must be finite and > 0"):
        Interval(0, 1).steps(0.0)


# -- nodes -----------------------------------------------------------------------------------
def test_and_or_flatten_and_validate():
    a, b, c = (Atom(AffineFunction((1.0,), float(i))) for i in range(3))
    assert And((a, And((b, c)))) == And((a, b, c))
    assert (a & b) & c == And((a, b, c))
    assert (a | b).children == (a, b)
    assert ~a == Not(a)
    with pytest.raises(ValueError, match="at least two children"):
        And((a,))
    with pytest.raises(TypeError, match="And: child 1 must be a Formula"):
        And((a, "b"))
    with pytest.raises(TypeError, match="Until: right must be a Formula"):
        Until(a, 3)


@pytest.mark.parametrize("pair", [(And, Or), (Eventually, Always), (Until, Release)])
def test_dual_operators_share_a_body_but_stay_distinct(pair):
    """Each pair is built on one shared dataclass; the two are still different formulas."""
    a, b = (Atom(AffineFunction((1.0,), float(i))) for i in range(2))
    args = {And: ((a, b),), Eventually: (a, (0, 2)), Until: (a, b, (0, 2))}[pair[0]]
    first, second = (cls(*args) for cls in pair)
    assert first != second and first == pair[0](*args)
    assert hash(first) == hash(pair[0](*args))
    assert repr(first).startswith(f"{pair[0].__name__}(")
    assert {first, second} == {second, first} and len({first, second}) == 2
    assert not isinstance(first, pair[1]) and not isinstance(second, pair[0])
    if pair[0] is And:  # flattening joins nested nodes of the same class only
        assert And((a, Or((a, b)))).children == (a, Or((a, b)))
    else:
        with pytest.raises(TypeError, match=f"{pair[1].__name__}: .* must be a Formula"):
            pair[1](*(3 for _ in args[:-1]), args[-1])


def test_atom_equality_is_semantic():
    assert parse("y1 <= 3") == parse("!(y1 > 3)") == parse("-y1 >= -3") == parse("3 >= y1")
    assert parse("2*y1 - y2 <= 3") == Atom(AffineFunction((-2.0, 1.0), 3.0))
    assert parse("y1 + 0*y2 <= 1") == parse("y1 <= 1")
    assert parse("y1 < 3") != parse("y1 <= 3")  # strictness matters for the Boolean semantics
    assert len({parse("y1 <= 3"), parse("3 >= y1")}) == 1
    assert Atom(REGIONS["Ra"], name="A") == Atom(REGIONS["Ra"], name="B")


def test_atom_errors():
    with pytest.raises(TypeError, match="predicate function"):
        Atom(3)
    with pytest.raises(ValueError, match="margin must be finite"):
        Atom(AffineFunction((1.0,), 0.0), margin=math.inf)
    assert isinstance(Atom(lambda y: y[..., 0]).function, CallableFunction)


def test_atoms_lists_distinct_atoms_in_order():
    f = parse("G[0,1] (y1 >= 0 & y2 >= 0) | F[0,2] (y1 >= 0)")
    assert f.atoms() == (parse("y1 >= 0"), parse("y2 >= 0"))


# -- PNF -------------------------------------------------------------------------------------
@given(formulas(MIXED_ATOMS, negation=True, true=True), signals())
def test_pnf_preserves_robustness_and_boolean_semantics_exactly(f, y):
    g = to_pnf(f)
    assert g.is_pnf
    np.testing.assert_array_equal(g.robustness(y), f.robustness(y))
    np.testing.assert_array_equal(g.satisfied(y), f.satisfied(y))
    neg = to_pnf(f, negate=True)
    np.testing.assert_array_equal(neg.robustness(y), -f.robustness(y))
    np.testing.assert_array_equal(neg.satisfied(y), ~f.satisfied(y))


def test_pnf_rules():
    a = Atom(AffineFunction((1.0,), 0.0))
    b = Atom(NormBallFunction(None, 1.0))
    iv = Interval(1, 2)
    assert to_pnf(Not(Until(a, b, iv))) == Release(a.negation(), b.negation(), iv)
    assert to_pnf(Not(Release(a, b, iv))) == Until(a.negation(), b.negation(), iv)
    assert to_pnf(Not(Eventually(a, iv))) == Always(a.negation(), iv)
    assert to_pnf(Not(And((a, Not(b))))) == Or((a.negation(), b))
    assert to_pnf(Not(TrueFormula())) == FalseFormula()
    assert to_pnf(Not(Not(a))) == a
    neg = a.negation()
    assert (neg.negated, neg.margin, neg.strict) == (True, -0.0, True)
    assert neg.negation() == a


# -- tightening ------------------------------------------------------------------------------
@st.composite
def perturbed(draw, batch=4):
    q = draw(signals(batch=batch))
    eps = draw(st.sampled_from([0.0, 0.1, 0.5, 1.0, 2.5]))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    d = rng.normal(size=q.shape)
    d /= np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-300)
    radius = rng.choice([0.0, 1.0, 1.0, rng.uniform()], size=q.shape[:-1])  # often exactly ε
    return q, q + eps * radius[..., None] * d, eps


@given(formulas(MIXED_ATOMS, negation=True), perturbed())
def test_tightening_is_sound(f, case):
    """‖y_k − q_k‖ ≤ ε ∀k ⇒ ρ^φ(y, k) ≥ ρ^{φ^ε}(q, k), hence ρ^{φ^ε}(q) ≥ 0 ⇒ ρ^φ(y) ≥ 0."""
    q, y, eps = case
    tight = f.tighten(eps).robustness(q)
    loose = f.robustness(y)
    infinite = np.isinf(tight)  # empty windows: the same for both signals
    np.testing.assert_array_equal(infinite, np.isinf(loose))
    np.testing.assert_array_equal(tight[infinite], loose[infinite])
    assert np.all(loose[~infinite] >= tight[~infinite] - 1e-9)
    assert np.all(loose[tight >= 1e-9] >= 0)


@given(formulas(LIPSCHITZ_ONE, negation=True), signals(), st.sampled_from([0.0, 0.25, 1.0]))
def test_tightening_1_lipschitz_atoms_shifts_robustness_by_eps(f, y, eps):
    """With L = 1 for every atom, φ^ε is the paper's μ^ε and ρ^{φ^ε} = ρ^φ − ε exactly
    (min and max commute with a constant shift)."""
    np.testing.assert_allclose(f.tighten(eps).robustness(y), f.robustness(y) - eps, atol=1e-12)


def test_tightening_uses_lipschitz_constant_and_negation():
    f = parse("2*y1 - y2 <= 3").tighten(0.5)
    assert f.margin == pytest.approx(0.5 * math.sqrt(5))
    g = parse("!(norm(y) <= 2)").tighten(0.5)  # ‖y‖ − 2 ≥ 0.5
    np.testing.assert_allclose(g.robustness(np.array([[3.0, 0.0]])), [0.5])
    assert parse("y1 >= 0").tighten(0.0) == parse("y1 >= 0")
    # tightening sees through general negation: ¬(y1 <= 0) = y1 > 0, tightened to y1 > 1
    h = Not(parse("y1 <= 0")).tighten(1.0)
    np.testing.assert_allclose(h.robustness(np.array([[1.5]])), [0.5])


def test_tightening_refusals():
    f = Atom(CallableFunction(lambda y: y[..., 0], name="c"))
    with pytest.raises(ValueError, match="atom c has a predicate function with unknown Lipschitz"):
        f.tighten(0.1)
    g = parse("y1 >= 0")
    for bad in (-0.1, math.inf, math.nan):
        with pytest.raises(ValueError, match="eps"):
            g.tighten(bad)
    with pytest.raises(TypeError, match="eps: expected a number"):
        g.tighten("0.1")
    ok = Atom(CallableFunction(lambda y: y[..., 0], lipschitz=2.0)).tighten(0.5)
    assert ok.margin == 1.0
