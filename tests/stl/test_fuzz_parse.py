"""Fuzzing :func:`hierstl.stl.parse`: whatever the text, it parses or raises a ParseError.

Three generators: formulas drawn from the grammar (with extreme numbers: ``1e308``, ``5e-324``,
long digit strings, deep ``->`` chains), the same texts with one token dropped, duplicated or
swapped (near misses), and token soup (the grammar's tokens in random order). Any other
exception — a plain ``ValueError`` from an overflow, a ``RecursionError``, an ``IndexError`` —
fails the test. Bounded (``max_examples``, no deadline) to stay within a few seconds.
"""

from __future__ import annotations

from hypothesis import example, given, settings
from hypothesis import strategies as st

from hierstl.errors import ParseError
from hierstl.stl import parse

FUZZ = settings(max_examples=400, deadline=None, derandomize=True)

NUMBERS = st.one_of(
    st.integers(0, 50).map(str),
    st.sampled_from(["1e308", "1.7e308", "2e308", "5e-324", "1e-310", "0.0", "9" * 400,
                     "1e400", ".5", "3.", "0e0"]),
    st.floats(allow_nan=False, allow_infinity=False, min_value=0).map(repr),
)
VAR = st.sampled_from(["y1", "y2", "y3", "y0", "y10001", "y" + "9" * 30])
NAMES = st.sampled_from(["A", "B", "O", "unknown", "G1"])
PREDICATES = {"A": ([[1.0, 0.0]], [1.0]), "B": ([[0.0, 1.0], [1.0, 1.0]], [2.0, 3.0]),
              "O": ([[1.0, 1.0]], [1e308])}


def _linear(children):
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", "*", "/"]), children).map(" ".join),
        children.map(lambda e: f"({e})"),
        children.map(lambda e: f"-{e}"),
    )


LINEAR = st.recursive(st.one_of(NUMBERS, VAR), _linear, max_leaves=6)
CMP = st.sampled_from(["<=", "<", ">=", ">", "==", "="])
INTERVAL = st.one_of(
    st.just(""),
    st.tuples(NUMBERS, st.one_of(NUMBERS, st.just("inf")), st.sampled_from(["]", ")"])).map(
        lambda t: f"[{t[0]},{t[1]}{t[2]}"),
)
ATOM = st.one_of(
    st.tuples(LINEAR, CMP, LINEAR).map(" ".join),
    st.tuples(NAMES, CMP, NUMBERS).map(" ".join),
    NAMES,
    st.tuples(NUMBERS, CMP).map(lambda t: f"norm(y - [{t[0]}, 1]) {t[1]} 2"),
    st.sampled_from(["true", "false"]),
)


def _formula(children):
    return st.one_of(
        st.tuples(st.sampled_from(["G", "F"]), INTERVAL, children).map(
            lambda t: f"{t[0]}{t[1]} {t[2]}"),
        children.map(lambda f: f"!{f}"),
        children.map(lambda f: f"({f})"),
        st.tuples(children, st.sampled_from(["&", "|", "->", "&&", "||"]), children).map(
            " ".join),
        st.tuples(children, st.sampled_from(["U", "R"]), INTERVAL, children).map(
            lambda t: f"({t[0]}) {t[1]}{t[2]} ({t[3]})"),
    )


FORMULAS = st.recursive(ATOM, _formula, max_leaves=12)
TOKENS = st.sampled_from(["G", "F", "U", "R", "!", "~", "&", "|", "->", "(", ")", "[", "]", ",",
                          "<=", "<", ">=", ">", "+", "-", "*", "/", "y1", "y2", "1", "0", "1e308",
                          "inf", "true", "false", "norm", "y", "A", "O", "[0,5]", "@", "\n"])


def _parses_or_refuses(text: str) -> None:
    try:
        parse(text, PREDICATES)
    except ParseError as exc:
        assert 0 <= exc.position <= len(text)


@FUZZ
@given(FORMULAS)
def test_grammar_formulas_parse_or_raise_a_parse_error(text):
    _parses_or_refuses(text)


@FUZZ
@given(FORMULAS, st.integers(0, 10**6), st.sampled_from(["drop", "double", "swap"]))
def test_near_misses_parse_or_raise_a_parse_error(text, where, how):
    words = text.split(" ")
    i = where % len(words)
    if how == "drop":
        words.pop(i)
    elif how == "double":
        words.insert(i, words[i])
    else:
        j = (i + 1) % len(words)
        words[i], words[j] = words[j], words[i]
    _parses_or_refuses(" ".join(words))


@FUZZ
@given(st.lists(TOKENS, max_size=40).map(" ".join))
def test_token_soup_parses_or_raises_a_parse_error(text):
    _parses_or_refuses(text)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.text(max_size=60))
def test_any_text_parses_or_raises_a_parse_error(text):
    _parses_or_refuses(text)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.integers(1, 1200), st.sampled_from(["->", "&", "|"]))
@example(981, "->")
def test_long_chains_never_recurse_too_deep(n, op):
    _parses_or_refuses(f" {op} ".join(["y1 <= 1"] * (n + 1)))
