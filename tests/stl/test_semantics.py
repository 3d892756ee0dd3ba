"""Robust and Boolean semantics: direct transcriptions of Definitions 2.1/2.2 as oracles,
sampling-time properties, shapes and error messages."""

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
    Not,
    Or,
    Release,
    TrueFormula,
    Until,
    parse,
    robustness,
    satisfied,
    window_indices,
)

from .strategies import (
    affine_atoms,
    ball_atoms,
    dyadic_intervals,
    dyadic_times,
    formulas,
    region_atoms,
    signals,
)

MIXED_ATOMS = st.one_of(affine_atoms(), ball_atoms(), region_atoms())


# -- direct (slow) transcriptions of the definitions --------------------------------------------
def omega(times, k, interval):
    """Ω(τ_k + a, τ_k + b) by exact comparisons (times and bounds are dyadic in the tests)."""
    lo, hi = times[k] + interval.a, times[k] + interval.b
    return [
        j
        for j in range(len(times))
        if lo <= times[j] and (times[j] <= hi if interval.right_closed else times[j] < hi)
    ]


def rho(f, y, times, k):
    """Definition 2.2, one sample at a time (F = ⊤ U, G = ¬F¬, R = ¬(¬ U ¬))."""
    if isinstance(f, TrueFormula):
        return math.inf
    if isinstance(f, FalseFormula):
        return -math.inf
    if isinstance(f, Atom):
        return float(f.value(y[k]))
    if isinstance(f, Not):
        return -rho(f.child, y, times, k)
    if isinstance(f, And):
        return min(rho(c, y, times, k) for c in f.children)
    if isinstance(f, Or):
        return max(rho(c, y, times, k) for c in f.children)
    if isinstance(f, Eventually):
        return rho(Until(TrueFormula(), f.child, f.interval), y, times, k)
    if isinstance(f, Always):
        return -rho(Eventually(Not(f.child), f.interval), y, times, k)
    if isinstance(f, Release):
        return -rho(Until(Not(f.left), Not(f.right), f.interval), y, times, k)
    if isinstance(f, Until):
        best = -math.inf
        for kp in omega(times, k, f.interval):
            closed = omega(times, k, Interval(0.0, times[kp] - times[k], True))
            left = min((rho(f.left, y, times, j) for j in closed), default=math.inf)
            best = max(best, min(rho(f.right, y, times, kp), left))
        return best
    raise TypeError(type(f).__name__)


def sat(f, y, times, k):
    """Definition 2.1, one sample at a time, with Boolean operations only."""
    if isinstance(f, TrueFormula):
        return True
    if isinstance(f, FalseFormula):
        return False
    if isinstance(f, Atom):
        v = float(f.value(y[k]))
        return v > 0 if f.strict else v >= 0
    if isinstance(f, Not):
        return not sat(f.child, y, times, k)
    if isinstance(f, And):
        return all(sat(c, y, times, k) for c in f.children)
    if isinstance(f, Or):
        return any(sat(c, y, times, k) for c in f.children)
    if isinstance(f, Eventually):
        return any(sat(f.child, y, times, j) for j in omega(times, k, f.interval))
    if isinstance(f, Always):
        return all(sat(f.child, y, times, j) for j in omega(times, k, f.interval))
    if isinstance(f, Release):
        return not sat(Until(Not(f.left), Not(f.right), f.interval), y, times, k)
    if isinstance(f, Until):
        return any(
            sat(f.right, y, times, kp)
            and all(
                sat(f.left, y, times, j)
                for j in omega(times, k, Interval(0.0, times[kp] - times[k], True))
            )
            for kp in omega(times, k, f.interval)
        )
    raise TypeError(type(f).__name__)


@st.composite
def timed_case(draw):
    f = draw(formulas(MIXED_ATOMS, negation=True, true=True, interval_strategy=dyadic_intervals()))
    y = draw(signals(max_T=12))
    times = draw(dyadic_times(y.shape[0]))
    return f, y, times


@given(timed_case())
def test_robustness_equals_definition_2_2_nonuniform_times(case):
    f, y, times = case
    ours = f.robustness(y, times)
    ref = np.array([rho(f, y, times, k) for k in range(len(times))])
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)


@given(timed_case())
def test_satisfied_equals_definition_2_1_nonuniform_times(case):
    f, y, times = case
    ours = f.satisfied(y, times)
    ref = np.array([sat(f, y, times, k) for k in range(len(times))])
    assert ours.dtype == bool
    np.testing.assert_array_equal(ours, ref)


@given(formulas(MIXED_ATOMS, negation=True, true=True), signals())
def test_robustness_equals_definition_2_2_default_times(f, y):
    times = np.arange(y.shape[0], dtype=float)
    ref = np.array([rho(f, y, times, k) for k in range(len(times))])
    np.testing.assert_allclose(f.robustness(y), ref, rtol=0, atol=1e-12)


@given(formulas(MIXED_ATOMS, negation=True, true=True), signals())
def test_sign_of_robustness_decides_satisfaction(f, y):
    r, s = f.robustness(y), f.satisfied(y)
    assert np.all(s[r > 0])
    assert not np.any(s[r < 0])


@given(
    formulas(MIXED_ATOMS, negation=True),
    signals(),
    st.sampled_from([0.1, 0.3, 1 / 3, 0.5, 0.7, 2.5, 7.3, 1e-3, 1e3]),
)
def test_scaling_time_and_intervals_together_preserves_robustness(f, y, c):
    """τ_k = c·k with every interval scaled by c selects the same samples (rounding of
    c·k + c·a is absorbed by the endpoint tolerance)."""

    def scale(g):
        if isinstance(g, (Eventually, Always)):
            return type(g)(scale(g.child), _scaled(g.interval, c))
        if isinstance(g, (Until, Release)):
            return type(g)(scale(g.left), scale(g.right), _scaled(g.interval, c))
        if isinstance(g, (And, Or)):
            return type(g)(tuple(scale(h) for h in g.children))
        if isinstance(g, Not):
            return Not(scale(g.child))
        return g

    times = c * np.arange(y.shape[0])
    np.testing.assert_array_equal(scale(f).robustness(y, times), f.robustness(y))
    np.testing.assert_array_equal(scale(f).satisfied(y, times), f.satisfied(y))


def _scaled(interval, c):
    return Interval(interval.a * c, interval.b * c, interval.right_closed)


@given(formulas(MIXED_ATOMS, negation=True), signals(batch=3))
def test_batch_equals_loop_over_trajectories(f, y):
    batch = f.robustness(y)
    assert batch.shape == y.shape[:2]
    for b in range(y.shape[0]):
        np.testing.assert_array_equal(batch[b], f.robustness(y[b]))
    np.testing.assert_array_equal(f.satisfied(y), np.stack([f.satisfied(t) for t in y]))


@given(formulas(MIXED_ATOMS, negation=True), signals(min_T=2))
def test_uniform_times_given_explicitly_equal_default(f, y):
    times = np.arange(y.shape[0], dtype=float)
    np.testing.assert_array_equal(f.robustness(y, times), f.robustness(y))


# -- finite-trace conventions ------------------------------------------------------------------
def test_empty_windows_at_the_end_of_the_trace():
    y = np.array([[1.0], [2.0], [3.0]])
    f_ = parse("F[2,3] (y1 >= 0)")
    g_ = parse("G[2,3] (y1 >= 10)")
    np.testing.assert_array_equal(f_.robustness(y), [3.0, -math.inf, -math.inf])
    np.testing.assert_array_equal(g_.robustness(y), [-7.0, math.inf, math.inf])
    np.testing.assert_array_equal(f_.satisfied(y), [True, False, False])
    np.testing.assert_array_equal(g_.satisfied(y), [False, True, True])
    u = parse("y1 >= 0 U[1,5] y1 >= 2.5")
    np.testing.assert_array_equal(u.robustness(y), [0.5, 0.5, -math.inf])


def test_windows_without_samples_between_sample_times():
    y = np.array([[1.0], [2.0], [3.0]])
    f = Eventually(Atom(AffineFunction((1.0,), 0.0)), (0.25, 0.75))
    np.testing.assert_array_equal(f.robustness(y), [-math.inf] * 3)
    np.testing.assert_array_equal(f.robustness(y, [0.0, 0.5, 2.0]), [2.0, -math.inf, -math.inf])


def test_open_and_closed_right_ends():
    y = np.array([[0.0], [1.0], [5.0]])
    atom = Atom(AffineFunction((1.0,), 0.0))
    assert Eventually(atom, (0, 2, True)).robustness(y)[0] == 5.0
    assert Eventually(atom, (0, 2, False)).robustness(y)[0] == 1.0


def test_endpoint_tolerance_absorbs_rounding():
    times = 0.1 * np.arange(10)  # 0.1*3 + 0.2 != 0.1*5 in floating point
    y = np.arange(10, dtype=float)[:, None]
    f = Eventually(Atom(AffineFunction((1.0,), 0.0)), (0.2, 0.2))
    np.testing.assert_array_equal(f.robustness(y, times)[:8], np.arange(2, 10))
    lo, hi = window_indices(Interval(0.2, 0.2), times)
    np.testing.assert_array_equal(lo[:8], np.arange(2, 10))
    np.testing.assert_array_equal(hi - lo, [1] * 8 + [0, 0])


def test_horizon():
    f = parse("G[0,10] F[1,2] (y1 >= 0) | (y1 >= 0 U[0,4) G[0,1] (y2 >= 0))")
    assert f.horizon == 12.0
    assert parse("G[0,inf) (y1 >= 0)").horizon == math.inf
    assert parse("y1 >= 0").horizon == 0.0


def test_robustness_on_long_enough_trace_is_independent_of_the_tail():
    rng = np.random.default_rng(0)
    f = parse("F[0,3] G[1,2] (y1 >= 0) & (y2 <= 1 U[0,2] y1 >= 1)")
    y = rng.normal(size=(30, 2))
    base = f.robustness(y)
    k_ok = np.arange(30)[np.arange(30) + f.horizon <= 29]
    longer = np.vstack([y, rng.normal(size=(10, 2))])
    np.testing.assert_array_equal(f.robustness(longer)[k_ok], base[k_ok])


# -- speed-related paths agree -------------------------------------------------------------------
@given(st.integers(1, 60), st.integers(0, 5), st.integers(0, 70), st.booleans(), st.integers(0, 9))
def test_long_windows_and_nonuniform_sparse_table(T, a, width, closed, seed):
    rng = np.random.default_rng(seed)
    y = rng.normal(size=(T, 1))
    interval = Interval(a, a + width + (0 if closed else 1), closed)
    times = np.cumsum(rng.choice([0.5, 1.0, 2.0], size=T))
    for f in (
        Eventually(Atom(AffineFunction((1.0,), 0.0)), interval),
        Always(Atom(AffineFunction((1.0,), 0.0)), interval),
    ):
        for t in (None, times):
            tt = np.arange(T, dtype=float) if t is None else t
            ref = np.array([rho(f, y, tt, k) for k in range(T)])
            np.testing.assert_array_equal(f.robustness(y, t), ref)


@pytest.mark.parametrize("text", ["y1 >= -1 U[2,25] y2 >= 0.5", "y1 >= -1 R[0,30) y2 >= -0.5"])
def test_long_bounded_until_block_path_matches_definition(text):
    rng = np.random.default_rng(7)
    y = rng.normal(size=(80, 2))
    f = parse(text)
    times = np.arange(80, dtype=float)
    np.testing.assert_array_equal(f.robustness(y), [rho(f, y, times, k) for k in range(80)])
    np.testing.assert_array_equal(f.satisfied(y), [sat(f, y, times, k) for k in range(80)])


def test_unbounded_until_long_trace_matches_definition():
    rng = np.random.default_rng(5)
    y = rng.normal(size=(70, 2))
    f = parse("y1 >= -1.5 U[2,inf) y2 >= 1")
    times = np.arange(70, dtype=float)
    np.testing.assert_array_equal(f.robustness(y), [rho(f, y, times, k) for k in range(70)])
    np.testing.assert_array_equal(f.satisfied(y), [sat(f, y, times, k) for k in range(70)])


# -- shapes, inputs, errors ------------------------------------------------------------------
def test_shapes():
    f = parse("G[0,2] (y1 >= 0)")
    assert f.robustness(np.zeros(5)).shape == (5,)
    assert f.robustness(np.zeros((5, 1))).shape == (5,)
    assert f.robustness(np.zeros((3, 5, 1))).shape == (3, 5)
    assert f.robustness(np.zeros((0, 5, 1))).shape == (0, 5)
    assert robustness(f, [[1.0], [2.0]]).tolist() == [1.0, 2.0]
    assert satisfied(f, [1, -1]).tolist() == [False, False]


def test_input_is_not_modified():
    f = parse("G[0,2] (y1 >= 0) & F[0,1] (y2 <= 1 U[0,2] y1 >= 0)")
    y = np.random.default_rng(1).normal(size=(2, 9, 2))
    y.setflags(write=False)
    t = np.arange(9.0)
    t.setflags(write=False)
    copy_y, copy_t = y.copy(), t.copy()
    f.robustness(y, t)
    f.satisfied(y, t)
    np.testing.assert_array_equal(y, copy_y)
    np.testing.assert_array_equal(t, copy_t)


def test_returned_array_does_not_alias_input():
    f = Atom(CallableFunction(lambda y: y[..., 0]))
    y = np.arange(4.0)[:, None]
    r = f.robustness(y)
    r[0] = 99.0
    assert y[0, 0] == 0.0


@pytest.mark.parametrize(
    ("signal", "times", "match"),
    [
        (np.zeros((2, 3, 4, 5)), None, r"shape \(T,\), \(T, n_y\) or \(B, T, n_y\)"),
        (np.zeros((0, 2)), None, "no samples"),
        (np.zeros((4, 0)), None, "no output components"),
        (np.array([[0.0, 1.0], [np.nan, 2.0]]), None, "time step 1, component y1"),
        (np.array([[[0.0], [1.0]], [[0.0], [np.inf]]]), None, "trajectory 1, time step 1"),
        (np.array(["a", "b"]), None, "real numeric"),
        (np.zeros((3, 2)), [0.0, 1.0], r"times must have shape \(3,\)"),
        (np.zeros((3, 2)), [0.0, 2.0, 1.0], r"strictly increasing: times\[1\]"),
        (np.zeros((3, 2)), [0.0, 1.0, 1.0], r"strictly increasing: times\[1\]"),
        (np.zeros((3, 2)), [0.0, np.nan, 1.0], "non-finite value nan at time step 1"),
    ],
)
def test_bad_inputs_are_named(signal, times, match):
    f = parse("G[0,1] (y1 >= 0)")
    with pytest.raises(ValueError, match=match):
        f.robustness(signal, times)
    with pytest.raises(ValueError, match=match):
        f.satisfied(signal, times)


def test_too_few_output_components_names_the_atom():
    f = parse("G[0,1] (y1 + y3 <= 2)")
    with pytest.raises(ValueError, match=r"atom y1 \+ y3 <= 2: .*at least 3 output components"):
        f.robustness(np.zeros((4, 2)))


def test_callable_returning_wrong_shape_is_named():
    f = Atom(CallableFunction(lambda y: y, name="bad"))
    with pytest.raises(ValueError, match="predicate function bad returned shape"):
        f.robustness(np.zeros((4, 2)))


def test_not_a_formula():
    with pytest.raises(TypeError, match="expected a Formula"):
        robustness("G y1", np.zeros(3))
