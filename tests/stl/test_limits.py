"""Issue 18 items 4–5: inputs that used to take the whole machine (memory sized by a window or
an output index) or the interpreter (recursion) get a result or a ParseError naming the place."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.errors import ParseError
from hierstl.stl import Always, Eventually, Interval, parse, robustness, satisfied
from hierstl.stl.parse import MAX_NESTING, MAX_OUTPUT_INDEX

from ._limits import memory_cap

P = parse("y1 <= 1")
Y = np.array([[0.0], [2.0], [0.5]])


@pytest.mark.parametrize(("text", "short"), [
    ("F[0,1e9] y1 <= 1", "F[0,10] y1 <= 1"),
    ("G[0,1e9] y1 <= 1", "G[0,10] y1 <= 1"),
    ("F[1e8,1e9] y1 <= 1", "F[10,20] y1 <= 1"),
    ("G[0,1e300] y1 <= 1", "G[0,10] y1 <= 1"),
    ("(y1 <= 1) U[0,1e300] (y1 <= 2)", "(y1 <= 1) U[0,10] (y1 <= 2)"),
    ("(y1 <= 1) R[1,1e9] (y1 <= 2)", "(y1 <= 1) R[1,10] (y1 <= 2)"),
])
def test_windows_longer_than_the_trace_cost_what_the_trace_costs(text, short):
    """F[0,1e9] over three samples asked for 14.9 GiB; G[0,1e300] hit numpy's dimension cap.
    The result equals that of a window cut to (beyond) the trace."""
    f, g = parse(text), parse(short)
    times = [0.0, 1.0, 2.5]
    with memory_cap(0.5):
        got = robustness(f, Y), satisfied(f, Y), robustness(f, Y, times=times)
    want = robustness(g, Y), satisfied(g, Y), robustness(g, Y, times=times)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


@given(st.integers(0, 6), st.integers(0, 40), st.integers(1, 8),
       st.sampled_from([Eventually, Always]))
def test_a_window_is_clipped_to_the_trace(a, extra, T, op):
    """Any window reaching past the trace equals the unbounded one (and costs no more)."""
    y = np.linspace(-1.0, 2.0, T)[:, None] ** 2
    b = max(T, a) + extra
    np.testing.assert_array_equal(robustness(op(P, Interval(a, b)), y),
                                  robustness(op(P, Interval(a, float("inf"))), y))


def test_a_huge_output_index_is_refused_without_allocating():
    """parse('y100000000 <= 1') took 10.7 s and 3.6 GB, then MemoryError."""
    with memory_cap(0.5), pytest.raises(ParseError) as err:
        parse("y1 + y100000000 <= 1")
    assert err.value.position == 5
    assert f"output component y100000000 is beyond MAX_OUTPUT_INDEX = {MAX_OUTPUT_INDEX}" \
        in str(err.value)
    with pytest.raises(ParseError, match=r"y1" + "9" * 18 + "…"):
        parse("y1" + "9" * 5000 + " <= 1")  # no int() of 5000 digits either
    with pytest.raises(ParseError, match="y3 is beyond the output dimension n_y = 2") as err:
        parse("G (y1 + y3 <= 1)", n_y=2)
    assert err.value.position == 8
    assert str(parse("y2 <= 1", n_y=2)) == "y2 <= 1"
    with pytest.raises(ValueError, match="n_y must be a positive integer"):
        parse("y1 <= 1", n_y=0)


@pytest.mark.parametrize(("text", "position"), [
    ("(" * 150 + "y1 <= 1" + ")" * 150, MAX_NESTING),
    ("!" * 990 + "y1 <= 1", MAX_NESTING),
    ("F " * 1000 + "y1 <= 1", 2 * MAX_NESTING),
    ("-" * 2000 + "y1 <= 1", MAX_NESTING),
    ("(" * 300 + "y1 + 1" + ")" * 300 + " <= 2", MAX_NESTING),
    ("y1 <= 1 -> " * 981 + "y1 <= 1", 11 * MAX_NESTING + 8),  # the 101st arrow
    ("(y1 <= 1 -> " * 60 + "y1 <= 1" + ")" * 60, 50 * 12),  # the 51st '(' after 50 arrows
])
def test_deep_nesting_is_a_parse_error_not_a_recursion_error(text, position):
    with pytest.raises(ParseError, match=f"nested more than MAX_NESTING = {MAX_NESTING}") as e:
        parse(text)
    assert e.value.position == position


def test_nesting_up_to_the_limit_parses():
    n = MAX_NESTING
    assert str(parse("(" * n + "y1 <= 1" + ")" * n)) == "y1 <= 1"
    assert parse("!" * n + "y1 <= 1") == parse("y1 <= 1")
    f = parse("F " * n + "y1 <= 1")
    assert robustness(f, Y).shape == (3,)


@pytest.mark.parametrize(("text", "position", "op"), [
    ("y3 <= 1e308*2", 11, "*"),
    ("1e308 + 1e308 <= y1", 6, "+"),
    ("y1*1e308*10 <= 1", 8, "*"),
    ("y1 <= 1/1e-310", 7, "/"),
    ("y1 <= 1e308 - -1e308", 12, "-"),
    ("y1 - 1e308 <= 1e308", 11, "<="),
    ("F[0, 1e308*10] y1 <= 1", 10, "*"),
])
def test_arithmetic_overflow_is_a_parse_error_at_its_operator(text, position, op):
    with pytest.raises(ParseError, match=re.escape(f"arithmetic overflow at {op!r}")) as err:
        parse(text)
    assert err.value.position == position
