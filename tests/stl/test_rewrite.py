"""The exact rewrites of hierstl.stl.rewrite keep the robustness (Definition 2.2) at every
sample: against our semantics on random formulas and signals, and against rtamt."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.stl import Always, And, Eventually, Interval, Or, Release, Until, parse
from hierstl.stl.rewrite import simplify

from .strategies import affine_atoms, formulas, signals
from .test_rtamt import assert_same, rtamt_robustness


def _closed_intervals():
    return st.builds(lambda a, w: Interval(a, a + w), st.integers(0, 3), st.integers(0, 3))


@settings(max_examples=80, deadline=None)
@given(formulas(release=True), signals(min_T=1, max_T=14))
def test_simplify_keeps_robustness_on_random_formulas(f, y):
    assert_same(simplify(f).robustness(y), f.robustness(y))


@settings(max_examples=60, deadline=None)
@given(formulas(release=False, max_leaves=4), formulas(release=False, max_leaves=4),
       _closed_intervals(), _closed_intervals(), st.sampled_from(["FF", "GG", "For", "Gand"]),
       signals(min_T=2, max_T=14))
def test_each_rule_keeps_robustness(f1, f2, i, j, rule, y):
    """The four rules on formulas built to trigger them (inner operands temporal)."""
    inner1, inner2 = Eventually(f1, j), Always(f2, j)
    if rule == "FF":
        f = Eventually(Eventually(f1, j), i)
    elif rule == "GG":
        f = Always(Always(f1, j), i)
    elif rule == "For":
        f = Eventually(Or((inner1, inner2)), i)
    else:
        f = Always(And((inner1, inner2)), i)
    g = simplify(f)
    assert g is not f  # the rule applied
    assert_same(g.robustness(y), f.robustness(y))


@settings(max_examples=30, deadline=None)
@given(st.tuples(affine_atoms(), affine_atoms()), _closed_intervals(), _closed_intervals(),
       signals(min_T=2, max_T=12))
def test_rewrites_match_rtamt(atoms, i, j, y):
    """rtamt evaluates the original formula; ours the rewritten one."""
    a, b = atoms
    for f in (Eventually(Eventually(a, j), i), Always(Always(b, j), i),
              Eventually(Or((Always(a, j), Eventually(b, j))), i),
              Always(And((Eventually(a, j), Until(a, b, j))), i)):
        assert_same(simplify(f).robustness(y), rtamt_robustness(f, y))


def test_nested_windows_add_only_when_aligned():
    a = parse("y1 >= 0")
    f = Eventually(Eventually(a, Interval(0.5, 0.5)), Interval(0.5, 0.5))
    assert simplify(f, period=1.0) is f  # Ω(.5,.5) ⊕ Ω(.5,.5) = {2} ≠ Ω(1,1) = {1}
    g = simplify(f, period=0.5)
    assert isinstance(g, Eventually) and g.interval == Interval(1.0, 1.0)
    y = np.linspace(-1, 1, 10)[:, None] * np.ones((1, 2))
    times = 0.5 * np.arange(10)
    np.testing.assert_allclose(g.robustness(y, times), f.robustness(y, times))
    assert simplify(f, period=None) is f
    h = Always(Always(a, Interval(0, 2)), Interval(1, math.inf))
    assert simplify(h).interval == Interval(1, math.inf)
    with pytest.raises(ValueError, match="period"):
        simplify(f, period=0)


def test_state_operands_are_not_split():
    """F over a ∨ of state formulas stays one reach set (no rewrite)."""
    f = parse("F[0,3] (y1 >= 0 | y2 >= 1)")
    assert simplify(f) is f
    g = parse("G[0,3] (y1 >= 0 & y2 >= 1)")
    assert simplify(g) is g
    r = Release(parse("y1 >= 0"), parse("F[0,1] F[1,2] y2 >= 0"), Interval(0, 2))
    s = simplify(r)
    assert isinstance(s.right, Eventually) and s.right.interval == Interval(1, 3)
