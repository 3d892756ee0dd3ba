"""from_stlpy: robustness equal to stlpy's own ``spec.robustness`` at every step (the oracle)."""

import copy

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from stlpy.benchmarks.common import (
    inside_circle_formula,
    inside_rectangle_formula,
    outside_rectangle_formula,
)
from stlpy.STL import LinearPredicate, NonlinearPredicate

from hierstl.errors import StlpyConversionError
from hierstl.interop.stlpy import SCENARIOS, SETUPS, from_stlpy
from hierstl.stl import Always, Atom, Eventually, RegionFunction, Until

D = 3
coords = st.floats(-3, 3, allow_nan=False, width=32).map(float)


@st.composite
def predicates(draw):
    kind = draw(st.sampled_from(["linear", "axis", "circle", "not_circle", "in_rect", "out_rect",
                                 "nonlinear"]))
    i1, i2 = draw(st.permutations(range(D)))[:2]
    if kind == "linear":
        a = draw(st.lists(coords, min_size=D, max_size=D))
        return LinearPredicate(np.array(a), draw(coords))
    if kind == "axis":
        a = np.zeros(D)
        a[i1] = draw(st.sampled_from([-1.0, 1.0]))
        return LinearPredicate(a, draw(coords))
    if kind in ("circle", "not_circle"):
        p = inside_circle_formula((draw(coords), draw(coords)), draw(st.floats(0.1, 3)), i1, i2,
                                  D)
        return p if kind == "circle" else p.negation()
    if kind in ("in_rect", "out_rect"):
        lo1, lo2 = draw(coords), draw(coords)
        bounds = (lo1, lo1 + draw(st.floats(0.1, 2)), lo2, lo2 + draw(st.floats(0.1, 2)))
        make = inside_rectangle_formula if kind == "in_rect" else outside_rectangle_formula
        return make(bounds, i1, i2, D)
    c = draw(coords)
    return NonlinearPredicate(lambda y, c=c: np.sin(y[0]) - 0.5 * y[1] + c, D)


def _combine(children):
    @st.composite
    def node(draw):
        op = draw(st.sampled_from(["and", "or", "always", "eventually", "until", "shared"]))
        a = draw(children)
        t1 = draw(st.integers(0, 2))
        t2 = t1 + draw(st.integers(0, 3))
        if op == "and":
            return a & draw(children)
        if op == "or":
            return a | draw(children)
        if op == "always":
            return a.always(t1, t2)
        if op == "eventually":
            return a.eventually(t1, t2)
        if op == "until":
            return a.until(draw(children), t1, t2)
        return a & a.eventually(t1, t2)  # one object twice (memoized conversion)
    return node()


formulas = st.recursive(predicates(), _combine, max_leaves=6)


def _compare(spec, y):
    f = from_stlpy(spec)
    H = int(f.horizon)
    T = y.shape[1]
    got = np.asarray(f.robustness(y.T))
    ref = np.array([float(spec.robustness(y, k)[0]) for k in range(T - H)])
    np.testing.assert_allclose(got[: T - H], ref, rtol=0, atol=1e-12)


@given(formulas, arrays(np.float64, (D, 14), elements=st.floats(-4, 4)), st.booleans())
def test_robustness_equals_stlpy_on_random_formulas_and_signals(spec, y, simplify):
    if simplify and hasattr(spec, "simplify"):
        spec = copy.deepcopy(spec)
        spec.simplify()
    _compare(spec, y)


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("simplify", [False, True])
def test_robustness_equals_stlpy_on_every_benchmark(name, simplify):
    spec = SETUPS[name].make(SETUPS[name].T).GetSpecification()
    if simplify:
        spec.simplify()
    rng = np.random.default_rng(1)
    y = rng.uniform(-1, 11, (spec.d, SETUPS[name].T + 8))
    _compare(spec, y)


def test_temporal_operators_are_rebuilt():
    spec = SETUPS["reach_avoid"].make(10).GetSpecification()
    f = from_stlpy(spec, outputs=(0, 1))
    g, ev = f.children
    assert isinstance(g, Always) and (g.interval.a, g.interval.b) == (0, 10)
    assert isinstance(ev, Eventually) and (ev.interval.a, ev.interval.b) == (0, 10)
    assert isinstance(g.child, Atom) and g.child.negated
    assert isinstance(g.child.function, RegionFunction)  # outside the obstacle
    door = from_stlpy(SETUPS["door_puzzle"].make(25).GetSpecification(), outputs=(0, 1))
    assert sum(isinstance(c, Until) for c in door.children) == 2


def test_until_with_delay_is_shifted():
    a = LinearPredicate(np.array([1.0, 0, 0]), 0.0)
    b = LinearPredicate(np.array([0, 1.0, 0]), 0.0)
    f = from_stlpy(a.until(b, 2, 5))
    assert isinstance(f, Always) and (f.interval.a, f.interval.b) == (2, 2)
    assert isinstance(f.child, Until) and f.child.interval.b == 3


def test_outputs_restriction_and_errors():
    spec = SETUPS["reach_avoid"].make(10).GetSpecification()
    f6 = from_stlpy(spec)
    f2 = from_stlpy(spec, outputs=(0, 1))
    y = np.random.default_rng(0).uniform(0, 10, (30, 6))
    np.testing.assert_array_equal(f6.robustness(y)[:20], f2.robustness(y[:, :2])[:20])
    with pytest.raises(StlpyConversionError, match=r"component\(s\) \[1\]"):
        from_stlpy(spec, outputs=(0, 2))
    with pytest.raises(StlpyConversionError, match="distinct indices in 0…5"):
        from_stlpy(spec, outputs=(0, 9))
    with pytest.raises(StlpyConversionError, match="must be an stlpy STLFormula"):
        from_stlpy("G[0,1] y1 > 0")
    nl = NonlinearPredicate(lambda y: y[0], 3)
    with pytest.raises(StlpyConversionError, match="opaque function"):
        from_stlpy(nl, outputs=(0,))


def test_circles_become_norm_balls_for_synthesis():
    spec = SETUPS["nonlinear_reach_avoid"].make(15).GetSpecification()
    exact = from_stlpy(spec, outputs=(0, 1))
    ball = from_stlpy(spec, outputs=(0, 1), exact_robustness=False)
    assert ball.tighten(0.1) is not None  # Lipschitz-1 atoms: φ^ε exists
    with pytest.raises(ValueError):
        exact.tighten(0.1)  # r² − ‖y − c‖² has no global Lipschitz constant
    y = np.random.default_rng(2).uniform(0, 10, (200, 2))
    # same Boolean semantics, sample by sample
    np.testing.assert_array_equal(exact.satisfied(y[:, None, :])[:, 0],
                                  ball.satisfied(y[:, None, :])[:, 0])


def test_sampling_period_scales_the_intervals():
    spec = SETUPS["nonlinear_reach_avoid"].make(15).GetSpecification()
    f = from_stlpy(spec, outputs=(0, 1), sampling_period=0.1)
    assert f.horizon == pytest.approx(1.5)
    y = np.random.default_rng(3).uniform(0, 10, (3, 20))
    times = 0.1 * np.arange(20)
    got = np.asarray(f.robustness(y[:2].T, times))
    ref = np.array([float(spec.robustness(y, k)[0]) for k in range(5)])
    np.testing.assert_allclose(got[:5], ref, rtol=0, atol=1e-12)
    with pytest.raises(StlpyConversionError, match="sampling_period must be a finite number"):
        from_stlpy(spec, sampling_period=0)
