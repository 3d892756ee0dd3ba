"""Parser: structure, round trips, predicates mapping, and error positions."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.errors import ParseError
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
    Or,
    RegionFunction,
    TrueFormula,
    Until,
    parse,
)

from .strategies import REGIONS, affine_atoms, ball_atoms, box, formulas, region_atoms, signals

BOXES = {
    "X": box([-1, -1], [11, 11]),
    "O": box([4, 3], [6, 7]),
    "S1": box([1, 7], [3, 9]),
    "S2": box([8, 1], [10, 3]),
}
SECTION_V = "G[0,inf)(X & !O) & F[0,35] G[0,5] S1 & F[50,75] S2"


def test_section_v_formula_structure():
    polys = {k: SimpleNamespace(A=np.array(v.A), b=np.array(v.b)) for k, v in BOXES.items()}
    f = parse(SECTION_V, polys)
    assert isinstance(f, And) and len(f.children) == 3
    safe, reach1, reach2 = f.children
    assert safe == Always(And((Atom(BOXES["X"]), Atom(BOXES["O"], True, 0.0, strict=True))))
    assert safe.interval == Interval(0, math.inf)
    assert reach1 == Eventually(Always(Atom(BOXES["S1"]), Interval(0, 5)), Interval(0, 35))
    assert reach2 == Eventually(Atom(BOXES["S2"]), Interval(50, 75))
    assert f.horizon == math.inf
    assert str(f) == "G[0,inf) (X & !O) & F[0,35] G[0,5] S1 & F[50,75] S2"


def test_predicates_mapping_forms():
    A = [[1.0, 0.0], [-1.0, 0.0]]
    b = [1.0, 1.0]
    expected = Atom(RegionFunction(A, b))
    assert parse("P", {"P": (A, b)}) == expected
    assert parse("P", {"P": SimpleNamespace(A=A, b=b)}) == expected
    assert parse("P", {"P": RegionFunction(A, b)}) == expected
    sub = parse("y1 >= 0 & y2 <= 1")
    assert parse("F[0,1] P", {"P": sub}) == Eventually(sub, Interval(0, 1))
    fn = CallableFunction(lambda y: y[..., 0], name="c")
    assert parse("!c", {"c": fn}) == Atom(fn).negation()
    assert parse("P >= 0.5", {"P": (A, b)}) == Atom(RegionFunction(A, b), margin=0.5)
    assert parse("0.5 > P", {"P": (A, b)}) == Atom(RegionFunction(A, b), True, -0.5, strict=True)


@pytest.mark.parametrize(
    ("predicates", "exc", "match"),
    [
        ({"G": ([[1.0]], [1.0])}, ValueError, "name 'G' is reserved"),
        ({"y2": ([[1.0]], [1.0])}, ValueError, "name 'y2' is reserved"),
        ({"a b": ([[1.0]], [1.0])}, ValueError, "not an identifier"),
        ({"P": 3}, TypeError, r"predicates\['P'\]: expected an H-polytope"),
        ({"P": ([[0.0, 0.0]], [1.0])}, ValueError, r"predicates\['P'\]: region 'P': row 0"),
        ([("P", 1)], TypeError, "must be a mapping"),
    ],
)
def test_bad_predicates(predicates, exc, match):
    with pytest.raises(exc, match=match):
        parse("true", predicates)


def test_comparisons_are_robustness_as_written():
    y = np.array([[1.0, 5.0], [2.0, -1.0]])
    np.testing.assert_allclose(parse("2*y1 - y2 <= 3").robustness(y), 3 - (2 * y[:, 0] - y[:, 1]))
    np.testing.assert_allclose(parse("2*y1 - y2 >= 3").robustness(y), (2 * y[:, 0] - y[:, 1]) - 3)
    np.testing.assert_allclose(
        parse("y1/2 + 1 < -y2*3").robustness(y), -3 * y[:, 1] - y[:, 0] / 2 - 1
    )
    np.testing.assert_allclose(parse("norm(y) <= 10").robustness(y), 10 - np.linalg.norm(y, axis=1))
    np.testing.assert_allclose(
        parse("norm(y - [1, -2]) >= 2").robustness(y), np.linalg.norm(y - [1, -2], axis=1) - 2
    )
    np.testing.assert_allclose(
        parse("3 >= norm(y + [1, 1])").robustness(y), 3 - np.linalg.norm(y + 1, axis=1)
    )
    assert parse("y1 < 1").satisfied(np.array([[1.0]])).tolist() == [False]
    assert parse("y1 <= 1").satisfied(np.array([[1.0]])).tolist() == [True]


def test_operators_and_precedence():
    a, b, c = parse("y1 >= 0"), parse("y2 >= 0"), parse("y1 + y2 >= 1")
    assert parse("y1 >= 0 & y2 >= 0 | y1 + y2 >= 1") == Or((And((a, b)), c))
    assert parse("y1 >= 0 -> y2 >= 0") == Or((a.negation(), b))
    assert parse("y1 >= 0 -> y2 >= 0 -> y1 + y2 >= 1") == Or((a.negation(), b.negation(), c))
    assert parse("y1 >= 0 U[0,2] y2 >= 0 & y1+y2>=1") == And((Until(a, b, Interval(0, 2)), c))
    assert parse("y1 >= 0 U y2 >= 0") == Until(a, b)
    assert parse("G F y1 >= 0") == Always(Eventually(a))
    assert parse("!G[1,2) y1 >= 0") == Eventually(a.negation(), Interval(1, 2, False))
    assert parse("true & !false") == And((TrueFormula(), TrueFormula()))
    assert parse("!true") == FalseFormula()
    assert parse("y1 >= 0 && (y2 >= 0 || ~(y1 >= 0))") == And((a, Or((b, a.negation()))))
    assert parse("G[0, inf] (y1 >= 1e-3)") == Always(parse("y1 >= 0.001"))


def _round_trip(f, predicates=None):
    text = str(f)
    g = parse(text, predicates)
    assert g == f, text
    assert str(g) == text


@given(formulas(st.one_of(affine_atoms(), ball_atoms(), region_atoms()), true=True))
def test_round_trip_pnf_formulas(f):
    _round_trip(f, REGIONS)


@given(formulas(st.one_of(affine_atoms(), ball_atoms(), region_atoms())), st.floats(0, 3))
def test_round_trip_tightened_formulas(f, eps):
    _round_trip(f.tighten(eps), REGIONS)


@given(formulas(negation=True), signals())
def test_parse_of_printed_general_formula_has_same_robustness(f, y):
    np.testing.assert_array_equal(parse(str(f)).robustness(y), f.robustness(y))


def test_round_trip_awkward_numbers():
    for text in [
        "y1 <= 1e-05",
        "-0.1*y1 + 3.5e+20*y2 >= -7",
        "norm(y - [0.1, -2.5]) < 0.3",
        "F[0.1,0.30000000000000004) (y2 > 2)",
        "0 <= 3",
    ]:
        f = parse(text)
        assert parse(str(f)) == f
    assert parse("0 <= 3") == Atom(AffineFunction((), 3.0))
    assert parse("norm(y) <= 1") == Atom(NormBallFunction(None, 1.0))


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("", 1, "expected a formula, found end of input"),
        ("G[0,5] (y1 <= 3", 16, "expected ')' to close the '(' at column 8"),
        ("G[0,5 y1 <= 3", 7, "expected ']' or ')' to close the interval"),
        ("G[5,1] y1 <= 3", 2, "invalid interval: interval right end must be >= left end"),
        ("G[-1,2] y1 <= 3", 2, "invalid interval: interval left end must be finite and >= 0"),
        ("F[0,2) Q", 8, "unknown predicate name 'Q' (known: O, S1, S2, X)"),
        ("X & !O | Sx", 10, "unknown predicate name 'Sx'"),
        ("y1 <= 3 y2", 9, "expected '&', '|', '->', 'U', 'R' or end of input"),
        ("y1 == 3", 4, "comparison '==' is not supported"),
        ("y1 * y2 <= 3", 4, "nonlinear term"),
        ("y1 / 0 <= 3", 4, "division by zero"),
        ("y0 <= 3", 1, "numbered from 1"),
        ("y1 U y2 >= 0", 4, "expected a comparison operator"),
        ("X U O U S1", 7, "chained 'U' and 'U'"),
        ("X & $", 5, "unexpected character '$'"),
        ("norm(y - [1, 2) <= 1", 15, "expected ',' or ']' in the centre vector"),
        ("norm(x) <= 1", 6, "expected 'y' (the output vector) inside norm(...)"),
        ("norm(y) <= y1", 12, "found an expression in y"),
        ("X >= y1", 6, "found an expression in y"),
        ("y1 >= X", 1, "only a number can be compared with norm(...) or a predicate name"),
        ("U", 1, "'U' is a reserved word here"),
        ("G[0,inf) (X >= 0", 17, "expected ')' to close the '(' at column 10"),
        # parentheses in arithmetic: the error of the reading that got further
        ("(y1 + ) <= 3", 7, "expected a number or an output component"),
        ("(y1 * y2) <= 3", 5, "nonlinear term"),
        ("2*(y1 <= 3)", 7, "expected ')' to close the '(' at column 3"),
        ("(y1 + 1 <= 3", 13, "expected ')' to close the '(' at column 1"),
        ("(y1)/(y2 - y2 + 0) <= 1", 5, "division by zero"),
    ],
)
def test_error_positions(text, column, fragment):
    with pytest.raises(ParseError) as info:
        parse(text, BOXES)
    err = info.value
    assert isinstance(err, ValueError)
    assert fragment in str(err)
    assert err.column == column, str(err)
    lines = str(err).splitlines()
    assert lines[-2] == "  " + text
    assert lines[-1] == "  " + " " * (column - 1) + "^"


def test_formula_compared_with_number_is_refused():
    with pytest.raises(ParseError, match="'P' is a formula, not a predicate"):
        parse("P >= 1", {"P": parse("y1 >= 0 & y2 >= 0")})


def test_multiline_error_reports_line_and_column():
    with pytest.raises(ParseError) as info:
        parse("X &\n  F[0,1] Q", BOXES)
    assert (info.value.line, info.value.column) == (2, 10)
    assert "line 2, column 10" in str(info.value)


def test_parse_type_errors():
    with pytest.raises(TypeError, match="text must be a str"):
        parse(3)


# -- arithmetic with parentheses ------------------------------------------------------------------
_SMALL = st.integers(-4, 4).filter(bool).map(float)


@st.composite
def affine_texts(draw, depth: int = 3):
    """(text, f) for random affine expressions in y1, y2 with parentheses; f evaluates them."""
    if depth == 0 or draw(st.booleans()):
        leaf = draw(st.sampled_from(["y1", "y2", "num"]))
        if leaf == "num":
            c = draw(_SMALL)
            return f"{c:g}", lambda y, c=c: c
        i = int(leaf[1]) - 1
        return leaf, lambda y, i=i: y[i]
    op = draw(st.sampled_from(["+", "-", "*c", "/c", "c*", "neg"]))
    text, f = draw(affine_texts(depth - 1))
    if op in ("+", "-"):
        t2, f2 = draw(affine_texts(depth - 1))
        sign = 1.0 if op == "+" else -1.0
        return f"({text} {op} {t2})", lambda y: f(y) + sign * f2(y)
    c = draw(_SMALL)
    if op == "*c":
        return f"({text})*{c:g}", lambda y: f(y) * c
    if op == "/c":
        return f"({text})/{c:g}", lambda y: f(y) / c
    if op == "c*":
        return f"{c:g}*({text})", lambda y: c * f(y)
    return f"-({text})", lambda y: -f(y)


@given(affine_texts(), affine_texts(),
       st.lists(st.floats(-5, 5), min_size=2, max_size=2))
def test_parenthesized_arithmetic_is_affine_and_exact(lhs, rhs, y):
    """``lhs <= rhs`` with parentheses parses to the affine atom rhs − lhs (evaluated directly)."""
    (tl, fl), (tr, fr) = lhs, rhs
    f = parse(f"{tl} <= {tr}")
    y = np.array(y)
    expected = fr(y) - fl(y)
    rho = float(f.robustness(y[None, :])[0])
    assert rho == pytest.approx(expected, abs=1e-9 * (1 + abs(expected)))
    # the same comparison as a formula group, and inside temporal operators
    g = parse(f"G[0,1] (({tl}) <= {tr} & y1 <= 100)")
    assert float(g.robustness(np.tile(y, (3, 1)))[0]) == pytest.approx(
        min(expected, 100 - y[0]), abs=1e-9 * (1 + abs(expected)))
