"""rtamt (StlDiscreteTimeSpecification) as an independent oracle for the robust semantics.

Translation: the paper's φ₁ U_[a,b] φ₂ requires φ₁ at k′ too, rtamt's ``until`` does not, so it
is sent as ``φ₁ until[a,b] (φ₂ and φ₁)`` (min distributes, so this is exact). Release is sent
through its definition ¬(¬φ₁ U ¬φ₂); ``[a, b)`` with integer b as ``[a, b-1]``; unbounded
operators (left end 0) as rtamt's untimed ones. rtamt treats windows running past the trace end
exactly as we do (only existing samples; empty F is −∞, empty G is +∞), so the comparison is
made at every sample k. (rtamt 0.4.10 raises UnboundLocalError on single-sample traces, so
traces have T ≥ 2 here; T = 1 is covered by the direct oracle in test_semantics.py.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import rtamt
from hypothesis import given, settings

from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    Eventually,
    Interval,
    Not,
    Or,
    Release,
    Until,
    parse,
)

from .strategies import formulas, signals

VARS = ("ya", "yb")


def _iv(interval: Interval, period: float) -> str:
    if not interval.bounded:
        assert interval.a == 0, "rtamt translation supports [0, inf) only"
        return ""
    a, b = interval.a / period, interval.b / period
    assert a.is_integer() and b.is_integer(), "rtamt needs multiples of the sampling period"
    end = interval.b if interval.right_closed else interval.b - period
    return f"[{interval.a!r},{end!r}]"


def to_rtamt(f, period: float = 1.0) -> str:
    """rtamt text with the same robustness as ``f`` (affine atoms only)."""
    if isinstance(f, Atom):
        assert isinstance(f.function, AffineFunction)
        terms = [f"({c!r})*{v}" for c, v in zip(f.function.a, VARS, strict=False) if c != 0.0]
        expr = " + ".join([*terms, f"({f.function.b!r})"])
        if f.negated:  # -g - m = -(g + m)
            return f"(not (({expr}) >= ({-f.margin!r})))"
        return f"(({expr}) >= ({f.margin!r}))"
    if isinstance(f, Not):
        return f"(not {to_rtamt(f.child, period)})"
    if isinstance(f, (And, Or)):
        op = " and " if isinstance(f, And) else " or "
        text = to_rtamt(f.children[0], period)
        for c in f.children[1:]:
            text = f"({text}{op}{to_rtamt(c, period)})"
        return text
    if isinstance(f, (Eventually, Always)):
        op = "eventually" if isinstance(f, Eventually) else "always"
        interval = f.interval
        return f"({op}{_iv(interval, period)}({to_rtamt(f.child, period)}))"
    if isinstance(f, Until):
        l, r = to_rtamt(f.left, period), to_rtamt(f.right, period)
        return f"(({l}) until{_iv(f.interval, period)} (({r}) and ({l})))"
    if isinstance(f, Release):
        l, r = to_rtamt(Not(f.left), period), to_rtamt(Not(f.right), period)
        return f"(not (({l}) until{_iv(f.interval, period)} (({r}) and ({l}))))"
    raise TypeError(type(f).__name__)


def rtamt_robustness(f, y: np.ndarray, period: float | None = None) -> np.ndarray:
    spec = rtamt.StlDiscreteTimeSpecification()
    for v in VARS:
        spec.declare_var(v, "float")
    if period is not None:
        spec.set_sampling_period(period, "s", 0.1)
    spec.spec = to_rtamt(f, 1.0 if period is None else period)
    spec.parse()
    T = y.shape[0]
    step = 1.0 if period is None else period
    data = {"time": [step * k for k in range(T)]}
    for i, v in enumerate(VARS):
        data[v] = [float(x) for x in y[:, i]]
    return np.array([r for _, r in spec.evaluate(data)], dtype=float)


def assert_same(ours: np.ndarray, peer: np.ndarray) -> None:
    assert ours.shape == peer.shape
    inf = np.isinf(ours) | np.isinf(peer)
    assert np.array_equal(ours[inf], peer[inf]), (ours, peer)
    np.testing.assert_allclose(ours[~inf], peer[~inf], rtol=1e-9, atol=1e-9)


@settings(max_examples=40)
@given(formulas(unbounded_left_zero=True, negation=True), signals(min_T=2, max_T=12))
def test_random_formulas_match_rtamt(f, y):
    assert_same(f.robustness(y), rtamt_robustness(f, y))


@settings(max_examples=20)
@given(formulas(unbounded_left_zero=True), signals(min_T=8, max_T=12))
def test_pnf_parse_of_printed_formula_matches_rtamt(f, y):
    g = parse(str(f))
    assert_same(g.robustness(y), rtamt_robustness(f, y))


def test_until_translation_differs_from_rtamt_strict_until():
    """The paper's until needs φ₁ at k′: at k = 0 below only k′ = 1 satisfies φ₂, where φ₁
    fails; rtamt's own until (φ₁ on [k, k′) only) says true, the paper's says false."""
    f = Until(Atom(AffineFunction((1.0,), 0.0)), Atom(AffineFunction((0.0, 1.0), 0.0)), (1, 1))
    y = np.array([[1.0, -1.0], [-1.0, 2.0], [0.0, 0.0]])
    spec = rtamt.StlDiscreteTimeSpecification()
    for v in VARS:
        spec.declare_var(v, "float")
    spec.spec = "(ya >= 0) until[1,1] (yb >= 0)"
    spec.parse()
    plain = spec.evaluate({"time": [0, 1, 2], "ya": list(y[:, 0]), "yb": list(y[:, 1])})
    assert plain[0][1] == 1.0  # rtamt: min(yb(1), ya(0)) = min(2, 1)
    assert f.robustness(y)[0] == -1.0  # paper: also ya(1) = -1
    assert f.robustness(y)[0] == rtamt_robustness(f, y)[0]


def test_sampling_period_matches_rtamt():
    """τ = 0.5 k with intervals in seconds, as in Section V."""
    rng = np.random.default_rng(3)
    y = rng.normal(size=(40, 2)) * 3
    f = parse("F[0,3.5] G[0,1] (y1 >= 0) & G[1,2] (y1 + y2 <= 2) | (y2 >= -1 U[0.5,2] y1 >= 1)")
    ours = f.robustness(y, 0.5 * np.arange(40))
    assert_same(ours, rtamt_robustness(f, y, period=0.5))


def test_end_of_trace_conventions_match_rtamt():
    y = np.array([[0.5, 1.0], [2.0, -1.0], [-3.0, 0.0]])
    for text in [
        "F[1,5] (y1 >= 0)",
        "G[2,6] (y1 >= 0)",
        "F[4,6] (y1 >= 0)",
        "G[4,6] (y1 >= 0)",
        "y1 >= 0 U[1,4] y2 >= 0",
    ]:
        f = parse(text)
        ours = f.robustness(y)
        assert_same(ours, rtamt_robustness(f, y))
    assert math.isinf(parse("F[4,6] (y1 >= 0)").robustness(y)[0])


@pytest.mark.parametrize("T", [2, 3])  # rtamt 0.4.10 crashes on single-sample traces
def test_very_short_traces_match_rtamt(T):
    f = parse("G[0,3] (y1 >= 0 | F[1,2] (y2 <= 1)) & (y1 <= 2 U[0,2] y2 >= 0)")
    y = np.arange(2 * T, dtype=float).reshape(T, 2) - 2
    assert_same(f.robustness(y), rtamt_robustness(f, y))
