"""Bad input to hierstl.stl.parse.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.errors import ParseError
from hierstl.stl import parse


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("G[0,2 y1 <= 3", 7, "close the interval"),
        ("y1 <= ", 7, "end of input"),
        ("G[3,2] y1 <= 3", 2, "right end must be >= left end"),
        ("G[-1,2] y1 <= 3", 2, "left end must be finite and >= 0"),
        ("O", 1, "unknown predicate name 'O'"),
        ("y0 <= 1", 1, "numbered from 1"),
        ("y1*y2 <= 1", 3, "nonlinear term"),
        ("y1/0 <= 1", 3, "division by zero"),
        ("y1 ≤ 1", 4, "unexpected character"),
        ("y1 <= 1 )", 9, "found ')'"),
        ("y1 <= 1 U y2 <= 1 U y1 >= 0", 19, "ambiguous"),
        ("F[0, 1e400] y1 <= 1", 6, "too large"),
        ("y1 <= 1e400", 7, "too large"),
    ],
)
def test_parse_error_names_the_column(text, column, fragment):
    with expect(ParseError, fragment, f"column {column}") as info:
        parse(text)
    assert info.value.column == column
    assert info.value.text == text


def test_parse_bad_arguments():
    with expect(TypeError, "parse", "text must be a str"):
        parse(3)
    with expect(TypeError, "predicates['O']"):
        parse("O", predicates={"O": 3})
    with expect(ValueError, "predicates['O']", "b must have shape (2,)"):
        parse("O", predicates={"O": (np.eye(2), np.ones(3))})
    with expect(ValueError, "predicates['O']", "non-finite"):
        parse("O", predicates={"O": (np.eye(2), np.array([1.0, np.nan]))})
    with expect(ValueError, "predicates", "reserved"):
        parse("G", predicates={"G": (np.eye(2), np.ones(2))})
