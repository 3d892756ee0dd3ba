"""Printing of formulas as parseable text (the inverse of :func:`hierstl.stl.parse`).

Operators are written with the precedence of the grammar (``|`` < ``&`` < ``U``/``R`` < unary
< comparison < primary), parentheses only where needed, so that
``parse(format_formula(φ), predicates) == φ`` for PNF φ whose region and callable atoms are
named in ``predicates``.
"""

from __future__ import annotations

from .syntax import (
    Always,
    And,
    Atom,
    Eventually,
    FalseFormula,
    Formula,
    Not,
    Or,
    Release,
    TrueFormula,
    Until,
)

__all__ = ["format_formula"]

_OR, _AND, _UNTIL, _UNARY, _COMPARISON, _PRIMARY = 1, 2, 3, 4, 5, 6


def format_formula(f: Formula) -> str:
    """Parseable text of a formula (``parse(format_formula(φ), predicates) == φ`` for PNF φ
    whose region/callable atoms are named in ``predicates``).

    Parameters
    ----------
    f : Formula
        Any formula.

    Returns
    -------
    str
        Its text.
    """
    return _fmt(f, 0)


def _fmt(f: Formula, need: int) -> str:
    text, prec = _fmt_raw(f)
    return f"({text})" if prec < need else text


def _fmt_raw(f: Formula) -> tuple[str, int]:
    if isinstance(f, TrueFormula):
        return "true", _PRIMARY
    if isinstance(f, FalseFormula):
        return "false", _PRIMARY
    if isinstance(f, Atom):
        text = f.function.format_atom(f.negated, f.margin, f.strict, f.name)
        simple = text.lstrip("!").isidentifier()
        return text, _PRIMARY if simple else _COMPARISON
    if isinstance(f, Or):
        return " | ".join(_fmt(c, _AND) for c in f.children), _OR
    if isinstance(f, And):
        return " & ".join(_fmt(c, _UNTIL) for c in f.children), _AND
    if isinstance(f, (Until, Release)):
        op = "U" if isinstance(f, Until) else "R"
        return f"{_fmt(f.left, _PRIMARY)} {op}{f.interval} {_fmt(f.right, _PRIMARY)}", _UNTIL
    if isinstance(f, (Not, Eventually, Always)):
        child = f.child
        inner = _fmt(child, _UNARY if isinstance(child, (Not, Eventually, Always)) else _PRIMARY)
        if isinstance(f, Not):
            return f"!{inner}", _UNARY
        op = "F" if isinstance(f, Eventually) else "G"
        return f"{op}{f.interval} {inner}", _UNARY
    raise TypeError(f"unknown formula node {type(f).__name__}")
