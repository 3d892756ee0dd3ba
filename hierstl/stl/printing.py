"""Printing of formulas as parseable text (the inverse of :func:`hierstl.stl.parse`).

Operators are written with the precedence of the grammar (``|`` < ``&`` < ``U``/``R`` < unary
< comparison < primary), parentheses only where needed, so that
``parse(format_formula(φ), predicates) == φ`` for PNF φ whose region and callable atoms are
named in ``predicates``.
"""

from __future__ import annotations

from hierstl.errors import ArgumentTypeError

from . import syntax

__all__ = ["format_formula"]

_OR, _AND, _UNTIL, _UNARY, _COMPARISON, _PRIMARY = 1, 2, 3, 4, 5, 6


def format_formula(f: syntax.Formula) -> str:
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


def _fmt(f: syntax.Formula, need: int) -> str:
    text, prec = _fmt_raw(f)
    return f"({text})" if prec < need else text


#: The prefix operators ``!φ``, ``F_I φ``, ``G_I φ``: a prefix operand needs no parentheses.
_PREFIX = (syntax.Not, syntax.Eventually, syntax.Always)


def _fmt_raw(f: syntax.Formula) -> tuple[str, int]:
    if isinstance(f, syntax.TrueFormula):
        return "true", _PRIMARY
    if isinstance(f, syntax.FalseFormula):
        return "false", _PRIMARY
    if isinstance(f, syntax.Atom):
        text = f.function.format_atom(f.negated, f.margin, f.strict, f.name)
        simple = text.lstrip("!").isidentifier()
        return text, _PRIMARY if simple else _COMPARISON
    if isinstance(f, syntax.Or):
        return " | ".join(_fmt(c, _AND) for c in f.children), _OR
    if isinstance(f, syntax.And):
        return " & ".join(_fmt(c, _UNTIL) for c in f.children), _AND
    if isinstance(f, (syntax.Until, syntax.Release)):
        op = "U" if isinstance(f, syntax.Until) else "R"
        return f"{_fmt(f.left, _PRIMARY)} {op}{f.interval} {_fmt(f.right, _PRIMARY)}", _UNTIL
    if isinstance(f, _PREFIX):
        inner = _fmt(f.child, _UNARY if isinstance(f.child, _PREFIX) else _PRIMARY)
        if isinstance(f, syntax.Not):
            return f"!{inner}", _UNARY
        op = "F" if isinstance(f, syntax.Eventually) else "G"
        return f"{op}{f.interval} {inner}", _UNARY
    raise ArgumentTypeError(f"unknown formula node {type(f).__name__}")
