"""Text syntax for STL formulas and :func:`parse`.

Grammar (loosest binding first)::

    formula     := disjunction ['->' formula]                   (right-associative)
    disjunction := conjunction ('|' conjunction)*
    conjunction := binary ('&' binary)*
    binary      := unary [('U' | 'R') [interval] unary]         (chains need parentheses)
    unary       := '!' unary | ('G' | 'F') [interval] unary | primary
    primary     := '(' formula ')' | 'true' | 'false' | NAME [cmp number] | comparison
    comparison  := linear cmp linear | 'norm' '(' 'y' [('-'|'+') vector] ')' cmp number
    linear      := term (('+' | '-') term)*,  term := factor (('*' | '/') factor)*
    factor      := ('+' | '-') factor | '(' linear ')' | number | 'y<digits>'
    interval    := '[' number ',' (number | 'inf') (']' | ')')   (missing: [0, inf))
    cmp         := '<=' | '<' | '>=' | '>'

* ``linear`` is an affine expression in the output components ``y1, y2, …`` (1-based) with
  ``+ - * /``, numbers and parentheses, e.g. ``2*y1 - y2/2 + 1`` or ``(y1 + y2)/2 <= 3``;
  a product or quotient must keep it affine (a number times an expression, an expression
  divided by a nonzero number). A ``(`` opens arithmetic if what follows parses as a
  comparison, and groups a formula otherwise.
  Robustness is the slack as written (as in rtamt): ``lhs <= rhs`` → rhs − lhs,
  ``lhs >= rhs`` → lhs − rhs; ``<``/``>`` have the same robustness, but a strict Boolean test.
* ``norm(y - [1, 2]) <= 3`` is the ball predicate 3 − ‖y − (1, 2)‖; ``norm(...) >= r`` is its
  negation (robustness ‖y − c‖ − r).
* ``NAME`` refers to ``predicates[NAME]``: an H-polytope (an object with ``.A`` and ``.b``, or a
  pair ``(A, b)``) becomes the region atom g(y) = min_i (b_i − A_i y)/‖A_i‖; a predicate
  function becomes an atom; a :class:`~hierstl.stl.syntax.Formula` (or ``Atom``) is used as
  is. ``O >= 0.5`` compares a named atom's robustness with a number, ``!O`` negates it.
* ``a -> b`` is ¬a ∨ b. The result of :func:`parse` is in PNF (:func:`~hierstl.stl.to_pnf`).
* Reserved words: ``G F U R true false norm inf y`` and ``y<digits>``.

Errors are :class:`ParseError` (a ``ValueError``) naming the column, what was expected and
what was found, and showing the text with a caret.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from hierstl.errors import ArgumentError, ArgumentTypeError, ParseError

from . import syntax
from .predicates import AffineFunction, NormBallFunction, PredicateFunction, RegionFunction

__all__ = ["MAX_NESTING", "MAX_OUTPUT_INDEX", "normalize_predicates", "parse"]

_T = TypeVar("_T")

RESERVED = frozenset({"G", "F", "U", "R", "true", "false", "norm", "inf", "y"})
_VAR = re.compile(r"y(\d+)\Z")
_TOKEN = re.compile(
    r"(?P<ws>\s+)"
    r"|(?P<num>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<id>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op>->|<=|>=|==|!=|&&|\|\||[<>!~&|()\[\],+\-*/=])"
)
_CMP = ("<=", "<", ">=", ">")
#: Deepest nesting :func:`parse` accepts: parentheses, ``!``, ``F``/``G``, unary signs and
#: ``->`` (right-associative: ``a -> b -> c`` is ``a -> (b -> c)``) each open a level (deeper
#: texts are refused with a ParseError, not a RecursionError).
MAX_NESTING = 100
#: Largest output index ``y<i>`` :func:`parse` accepts when no dimension ``n_y`` is given.
MAX_OUTPUT_INDEX = 10_000



@dataclass(frozen=True)
class _Tok:
    kind: str  # 'num', 'id', 'op', 'end'
    text: str
    pos: int


@dataclass(frozen=True)
class _Linear:
    """Affine expression Σ coef[i]·y_{i+1} + const."""

    coef: tuple[tuple[int, float], ...]
    const: float
    pos: int

    @property
    def constant(self) -> bool:
        return all(c == 0.0 for _, c in self.coef)

    def combine(self, other: _Linear, sign: float) -> _Linear:
        coef = dict(self.coef)
        for i, c in other.coef:
            coef[i] = coef.get(i, 0.0) + sign * c
        return _Linear(tuple(sorted(coef.items())), self.const + sign * other.const, self.pos)

    def scale(self, k: float, divide: bool = False) -> _Linear:
        if divide:
            return _Linear(tuple((i, c / k) for i, c in self.coef), self.const / k, self.pos)
        return _Linear(tuple((i, c * k) for i, c in self.coef), self.const * k, self.pos)

    def vector(self) -> tuple[float, ...]:
        n = max((i for i, _ in self.coef), default=-1) + 1
        a = [0.0] * n
        for i, c in self.coef:
            a[i] = c
        return tuple(a)


def _describe(tok: _Tok) -> str:
    return "end of input" if tok.kind == "end" else repr(tok.text)


def _tokenize(text: str) -> list[_Tok]:
    toks: list[_Tok] = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise ParseError(f"unexpected character {text[pos]!r}", text, pos, "a token")
        kind = m.lastgroup
        assert kind is not None
        if kind != "ws":
            toks.append(_Tok(kind, m.group(), pos))
        pos = m.end()
    toks.append(_Tok("end", "", len(text)))
    return toks


def normalize_predicates(predicates: Mapping[str, Any] | None) -> dict[str, syntax.Formula]:
    """Turn a ``predicates`` mapping (see :func:`parse`) into ``{name: Formula}``.

    Parameters
    ----------
    predicates : mapping or None
        Names to polytopes, pairs ``(A, b)``, predicate functions or formulas.

    Returns
    -------
    dict
        ``{name: Formula}`` (atoms for sets and functions, the formula itself otherwise).

    Raises
    ------
    TypeError, ValueError
        Naming the offending key when a name is not an identifier, is reserved, or its value
        is not a polytope / pair (A, b) / predicate function / formula.
    """
    if predicates is None:
        return {}
    if not isinstance(predicates, Mapping):
        raise ArgumentTypeError(
            f"predicates must be a mapping name -> region, got {type(predicates).__name__}"
        )
    out: dict[str, syntax.Formula] = {}
    for name, value in predicates.items():
        if not isinstance(name, str) or not name.isidentifier() or not name.isascii():
            raise ArgumentError(f"predicates: name {name!r} is not an identifier")
        if name in RESERVED or _VAR.match(name):
            raise ArgumentError(f"predicates: name {name!r} is reserved in the formula syntax")
        try:
            out[name] = _resolve(name, value)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"predicates[{name!r}]: {exc}") from exc
    return out


def _resolve(name: str, value: Any) -> syntax.Formula:
    if isinstance(value, syntax.Formula):
        return value
    if isinstance(value, PredicateFunction):
        return syntax.Atom(value, name=name)
    if hasattr(value, "A") and hasattr(value, "b"):
        return syntax.Atom(RegionFunction(value.A, value.b, name=name), name=name)
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return syntax.Atom(RegionFunction(value[0], value[1], name=name), name=name)
    if callable(value):  # the atom wraps it in a CallableFunction of the same name
        return syntax.Atom(value, name=name)
    raise ArgumentTypeError(
        "expected an H-polytope (object with .A and .b), a pair (A, b), a predicate function "
        f"or a Formula, got {type(value).__name__}"
    )


class _Parser:
    def __init__(
        self, text: str, predicates: dict[str, syntax.Formula], n_y: int | None = None
    ) -> None:
        self.text = text
        self.toks = _tokenize(text)
        self.i = 0
        self.predicates = predicates
        self.n_y = n_y
        self.depth = 0

    def nest(self, tok: _Tok) -> None:
        """Open a nesting level at ``tok`` (closed by :meth:`unnest`); refuse beyond
        :data:`MAX_NESTING`."""
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise ParseError(
                f"formula nested more than MAX_NESTING = {MAX_NESTING} levels deep "
                "(parentheses, '!', 'F', 'G', '->' and signs each open one); split it into "
                "named "
                "subformulas", self.text, tok.pos, "a shallower formula")

    def unnest(self) -> None:
        """Close the level opened by :meth:`nest`."""
        self.depth -= 1

    # -- token helpers -------------------------------------------------------------------------
    @property
    def tok(self) -> _Tok:
        return self.toks[self.i]

    def advance(self) -> _Tok:
        tok = self.toks[self.i]
        if tok.kind != "end":
            self.i += 1
        return tok

    def is_op(self, *ops: str) -> bool:
        return self.tok.kind == "op" and self.tok.text in ops

    def is_id(self, *names: str) -> bool:
        return self.tok.kind == "id" and self.tok.text in names

    def fail(self, expected: str, tok: _Tok | None = None, note: str = "") -> ParseError:
        tok = tok or self.tok
        msg = f"expected {expected}, found {_describe(tok)}" + (f" ({note})" if note else "")
        return ParseError(msg, self.text, tok.pos, expected)

    def expect_op(self, op: str, expected: str | None = None) -> _Tok:
        if not self.is_op(op):
            raise self.fail(expected or repr(op))
        return self.advance()

    # -- formulas ------------------------------------------------------------------------------
    def parse(self) -> syntax.Formula:
        f = self.formula()
        if self.tok.kind != "end":
            raise self.fail("'&', '|', '->', 'U', 'R' or end of input")
        return f

    def formula(self) -> syntax.Formula:
        left = self.disjunction()
        if self.is_op("->"):
            self.nest(self.advance())  # right-associative: each arrow nests its right side
            right = self.formula()
            self.unnest()
            return syntax.Or((syntax.Not(left), right))
        return left

    def disjunction(self) -> syntax.Formula:
        return self.junction(syntax.Or, self.conjunction, "|", "||")

    def conjunction(self) -> syntax.Formula:
        return self.junction(syntax.And, self.binary, "&", "&&")

    def junction(
        self,
        node: Callable[[tuple[syntax.Formula, ...]], syntax.Formula],
        operand: Callable[[], syntax.Formula],
        *ops: str,
    ) -> syntax.Formula:
        """``operand (op operand)*`` as one n-ary ``node`` (the operand alone without an op)."""
        items = [operand()]
        while self.is_op(*ops):
            self.advance()
            items.append(operand())
        return items[0] if len(items) == 1 else node(tuple(items))

    def binary(self) -> syntax.Formula:
        left = self.unary()
        if self.is_id("U", "R"):
            op = self.advance()
            interval = self.interval()
            right = self.unary()
            if self.is_id("U", "R"):
                raise ParseError(
                    f"chained {op.text!r} and {self.tok.text!r} are ambiguous: add parentheses",
                    self.text,
                    self.tok.pos,
                    "parentheses",
                )
            return (syntax.Until if op.text == "U" else syntax.Release)(left, right, interval)
        return left

    def unary(self) -> syntax.Formula:
        if self.is_op("!", "~"):
            self.nest(self.advance())
            child = self.unary()
            self.unnest()
            return syntax.Not(child)
        if self.is_id("G", "F"):
            op = self.advance()
            self.nest(op)
            interval = self.interval()
            child = self.unary()
            self.unnest()
            return (syntax.Always if op.text == "G" else syntax.Eventually)(child, interval)
        return self.primary()

    def interval(self) -> syntax.Interval:
        if not self.is_op("["):
            return syntax.Interval()
        start = self.advance()
        a = self.constant("the interval's left end (a number)")
        self.expect_op(",", "',' between the interval ends")
        if self.is_id("inf"):
            self.advance()
            b = math.inf
        else:
            b = self.constant("the interval's right end (a number or inf)")
        if not self.is_op("]", ")"):
            raise self.fail("']' or ')' to close the interval")
        closed = self.advance().text == "]"
        try:
            return syntax.Interval(a, b, closed)
        except (TypeError, ValueError) as exc:
            raise ParseError(
                f"invalid interval: {exc}", self.text, start.pos, "an interval"
            ) from exc

    def primary(self) -> syntax.Formula:
        tok = self.tok
        if self.is_op("("):
            # '(' opens arithmetic, as in (y1 + y2)/2 <= 3, or groups a formula; try the first
            # (it fails fast: arithmetic never contains a comparison), then the second
            # (if both fail, the error that got further is reported)
            save, depth = self.i, self.depth
            try:
                return self.comparison()
            except ParseError as exc:
                arithmetic_error = exc
            self.i, self.depth = save, depth
            try:
                return self.parenthesized(self.formula)
            except ParseError as exc:
                if arithmetic_error.position > exc.position:
                    raise arithmetic_error from None
                raise
        if tok.kind == "id":
            if tok.text == "true":
                self.advance()
                return syntax.TrueFormula()
            if tok.text == "false":
                self.advance()
                return syntax.FalseFormula()
            if tok.text == "norm":
                return self.norm_comparison(None)
            if _VAR.match(tok.text):
                return self.comparison()
            if tok.text in RESERVED:
                raise self.fail("a formula", note=f"{tok.text!r} is a reserved word here")
            return self.named(None)
        if tok.kind == "num" or self.is_op("+", "-"):
            return self.comparison()
        raise self.fail("a formula")

    def parenthesized(self, inside: Callable[[], _T]) -> _T:
        """``'(' inside ')'``, the current token being the opening parenthesis."""
        tok = self.advance()
        self.nest(tok)
        out = inside()
        if not self.is_op(")"):
            raise self.fail(f"')' to close the '(' at column {tok.pos + 1}")
        self.advance()
        self.unnest()
        return out

    # -- predicates ----------------------------------------------------------------------------
    def lookup(self, tok: _Tok) -> syntax.Formula:
        value = self.predicates.get(tok.text)
        if value is None:
            known = ", ".join(sorted(self.predicates)) or "none given"
            raise ParseError(
                f"unknown predicate name {tok.text!r} (known: {known})",
                self.text,
                tok.pos,
                "a predicate name",
            )
        return value

    def cmp(self) -> _Tok:
        if self.is_op("==", "!=", "="):
            raise ParseError(
                f"comparison {self.tok.text!r} is not supported: use <=, <, >= or >",
                self.text,
                self.tok.pos,
                "a comparison operator",
            )
        if not self.is_op(*_CMP):
            raise self.fail("a comparison operator (<=, <, >=, >)")
        return self.advance()

    def named(self, flipped: tuple[float, str] | None) -> syntax.Formula:
        """NAME, NAME cmp c, or (with ``flipped`` = (c, op)) c op NAME."""
        tok = self.advance()
        base = self.lookup(tok)
        if flipped is None:
            if not self.is_op(*_CMP, "==", "!=", "="):
                return base
            op = self.cmp().text
            c = self.constant("a number to compare with")
        else:
            c, op = flipped
            op = {"<=": ">=", "<": ">", ">=": "<=", ">": "<"}[op]
        if not isinstance(base, syntax.Atom):
            raise ParseError(
                f"{tok.text!r} is a formula, not a predicate: it cannot be compared with a number",
                self.text,
                tok.pos,
                "a predicate name",
            )
        strict = op in ("<", ">")
        if op in (">=", ">"):  # v0 - c
            return syntax.Atom(base.function, base.negated, base.margin + c, base.name, strict)
        return syntax.Atom(base.function, not base.negated, -(base.margin + c), base.name, strict)

    def norm_comparison(self, flipped: tuple[float, str] | None) -> syntax.Formula:
        self.advance()  # 'norm'
        self.expect_op("(", "'(' after norm")
        if not self.is_id("y"):
            raise self.fail("'y' (the output vector) inside norm(...)")
        self.advance()
        center: tuple[float, ...] | None = None
        if self.is_op("-", "+"):
            sign = -1.0 if self.advance().text == "+" else 1.0
            self.expect_op("[", "'[' starting the centre vector")
            values = [self.constant("a number in the centre vector")]
            while self.is_op(","):
                self.advance()
                values.append(self.constant("a number in the centre vector"))
            self.expect_op("]", "',' or ']' in the centre vector")
            center = tuple(sign * v for v in values)
        self.expect_op(")", "')' closing norm(")
        if flipped is None:
            op = self.cmp().text
            r = self.constant("a number (the radius) to compare norm(...) with")
        else:
            r, op = flipped
            op = {"<=": ">=", "<": ">", ">=": "<=", ">": "<"}[op]
        strict = op in ("<", ">")
        negated = op in (">=", ">")
        return syntax.Atom(NormBallFunction(center, r), negated=negated, strict=strict)

    def comparison(self) -> syntax.Formula:
        lhs = self.linear()
        op_tok = self.cmp()
        op = op_tok.text
        if self.is_id("norm") or (
            self.tok.kind == "id"
            and self.tok.text not in RESERVED
            and not _VAR.match(self.tok.text)
        ):
            if not lhs.constant:
                raise ParseError(
                    "only a number can be compared with norm(...) or a predicate name",
                    self.text,
                    lhs.pos,
                    "a number",
                )
            if self.is_id("norm"):
                return self.norm_comparison((lhs.const, op))
            return self.named((lhs.const, op))
        rhs = self.linear()
        g = self.finite(rhs.combine(lhs, -1.0) if op in ("<=", "<") else lhs.combine(rhs, -1.0),
                        op_tok)
        return syntax.Atom(AffineFunction(g.vector(), g.const), strict=op in ("<", ">"))

    # -- arithmetic ----------------------------------------------------------------------------
    def constant(self, expected: str) -> float:
        start = self.tok
        if not (start.kind in ("num", "id") or self.is_op("+", "-")):
            raise self.fail(expected)
        if start.kind == "id" and not _VAR.match(start.text):
            raise self.fail(expected)
        expr = self.linear()
        if not expr.constant:
            raise ParseError(
                f"expected {expected}, found an expression in y", self.text, start.pos, expected
            )
        return expr.const

    def linear(self) -> _Linear:
        expr = self.term()
        while self.is_op("+", "-"):
            op = self.advance()
            expr = self.finite(expr.combine(self.term(), 1.0 if op.text == "+" else -1.0), op)
        return expr

    def finite(self, expr: _Linear, op: _Tok) -> _Linear:
        """``expr``, refused at ``op`` when its arithmetic overflowed the float range."""
        if not (math.isfinite(expr.const) and all(math.isfinite(c) for _, c in expr.coef)):
            raise ParseError(
                f"arithmetic overflow at {op.text!r}: the value exceeds the float range "
                f"(about 1.8e308)", self.text, op.pos, "a result of finite size")
        return expr

    def term(self) -> _Linear:
        expr = self.factor()
        while self.is_op("*", "/"):
            op = self.advance()
            rhs = self.factor()
            if op.text == "/":
                if not rhs.constant:
                    raise ParseError(
                        "division by an expression in y", self.text, op.pos, "a number"
                    )
                if rhs.const == 0.0:
                    raise ParseError("division by zero", self.text, op.pos, "a nonzero number")
                expr = expr.scale(rhs.const, divide=True)
            elif rhs.constant:
                expr = expr.scale(rhs.const)
            elif expr.constant:
                expr = _Linear(rhs.scale(expr.const).coef, rhs.const * expr.const, expr.pos)
            else:
                raise ParseError(
                    "nonlinear term: product of two expressions in y", self.text, op.pos, "a number"
                )
            expr = self.finite(expr, op)
        return expr

    def factor(self) -> _Linear:
        tok = self.tok
        if self.is_op("("):
            inner = self.parenthesized(self.linear)
            return _Linear(inner.coef, inner.const, tok.pos)
        if self.is_op("-", "+"):
            self.nest(self.advance())
            inner = self.factor()
            self.unnest()
            f = inner.scale(-1.0) if tok.text == "-" else inner
            return _Linear(f.coef, f.const, tok.pos)
        if tok.kind == "num":
            value = float(tok.text)
            if not math.isfinite(value):
                raise ParseError(
                    f"number {tok.text} is too large for a float", self.text, tok.pos,
                    "a finite number (use 'inf' for an unbounded interval end)",
                )
            self.advance()
            return _Linear((), value, tok.pos)
        if tok.kind == "id":
            m = _VAR.match(tok.text)
            if m:
                index = self.output_index(tok, m.group(1))
                if index < 1:
                    raise ParseError(
                        "output components are numbered from 1 (y1, y2, ...)",
                        self.text,
                        tok.pos,
                        "y1, y2, ...",
                    )
                self.advance()
                return _Linear(((index - 1, 1.0),), 0.0, tok.pos)
        raise self.fail("a number or an output component y1, y2, ...")

    def output_index(self, tok: _Tok, digits: str) -> int:
        """The index i of ``y<i>``, refused beyond the dimension ``n_y`` (when given) or
        :data:`MAX_OUTPUT_INDEX` (an affine atom stores one coefficient per component)."""
        bound = MAX_OUTPUT_INDEX if self.n_y is None else self.n_y
        index = int(digits) if len(digits) <= len(str(bound)) else bound + 1
        if index > bound:
            what = (f"the output dimension n_y = {self.n_y}" if self.n_y is not None else
                    f"MAX_OUTPUT_INDEX = {MAX_OUTPUT_INDEX} (pass n_y= for larger outputs)")
            raise ParseError(f"output component {tok.text[:20]}{'…' if len(tok.text) > 20 else ''}"
                             f" is beyond {what}", self.text, tok.pos, f"y1 … y{bound}")
        return index


def parse(text: str, predicates: Mapping[str, Any] | None = None, *,
          n_y: int | None = None) -> syntax.Formula:
    """Parse an STL formula (syntax in the module docstring) and return it in PNF.

    Parameters
    ----------
    text : str
        E.g. ``"G[0,inf)(X & !O) & F[0,35] G[0,5] S1 & F[50,75] S2"``.
    predicates : mapping, optional
        ``{name: region}`` where a region is an H-polytope (``.A``, ``.b``), a pair ``(A, b)``,
        a predicate function, or a formula used as is.
    n_y : int, optional
        The output dimension: ``y<i>`` with i > n_y is refused (default: i up to
        :data:`MAX_OUTPUT_INDEX`).

    Returns
    -------
    Formula
        The formula in PNF.

    Raises
    ------
    ParseError
        On syntax errors, unknown names, output indices beyond ``n_y`` (or
        :data:`MAX_OUTPUT_INDEX`) and nesting deeper than :data:`MAX_NESTING` (the message names
        the column and what was expected).
    """
    if not isinstance(text, str):
        raise ArgumentTypeError(f"parse: text must be a str, got {type(text).__name__}")
    if n_y is not None and (isinstance(n_y, bool) or not isinstance(n_y, int) or n_y < 1):
        raise ArgumentError(f"parse: n_y must be a positive integer, got {n_y!r}")
    preds = normalize_predicates(predicates)
    parser = _Parser(text, preds, n_y)
    try:
        return syntax.to_pnf(parser.parse())
    except ParseError:
        raise
    except (ArithmeticError, ValueError, TypeError) as exc:  # a node refused what was read
        raise ParseError(f"invalid formula: {exc}", text, parser.tok.pos, "a valid formula") \
            from exc
