"""Exact, robustness-preserving rewrites of STL formulas (Definition 2.2), used before a tTLT is
built.

Every rule keeps ρ^φ(y, k) unchanged for every signal, sample and finite trace (windows past the
trace end see only the existing samples, as in :mod:`hierstl.stl.semantics`):

* F_I(φ₁ ∨ φ₂) = F_I φ₁ ∨ F_I φ₂  (max commutes with max);
* G_I(φ₁ ∧ φ₂) = G_I φ₁ ∧ G_I φ₂  (min commutes with min);
* F_[a,b] F_[c,d] φ = F_[a+c,b+d] φ and G_[a,b] G_[c,d] φ = G_[a+c,b+d] φ  for closed (or
  unbounded) windows whose ends are multiples of the sampling period: then the sample sets add,
  Ω(a, b) ⊕ Ω(c, d) = Ω(a + c, b + d) (for other ends they need not: with period 1,
  Ω(0.5, 0.5) ⊕ Ω(0.5, 0.5) = {2} but Ω(1, 1) = {1}). A sample of the inner window exists only
  if its outer sample does, so finite traces agree too.

The distributions are applied only when an operand is temporal (F over a ∨ of state formulas is
already one reach set); the result is in PNF when the input is.
"""

from __future__ import annotations

import math

from hierstl.errors import ArgumentError

from .syntax import Always, And, Eventually, Formula, Interval, Not, Or, Release, Until

__all__ = ["simplify"]

_ALIGN_TOL = 1e-9


def _temporal(f: Formula) -> bool:
    if isinstance(f, Eventually | Always | Until | Release):
        return True
    return any(_temporal(c) for c in getattr(f, "children", ()))


def _aligned(iv: Interval, period: float) -> bool:
    ends = [iv.a] + ([iv.b] if iv.bounded else [])
    return all(abs(e / period - round(e / period)) <= _ALIGN_TOL * max(1.0, e / period)
               for e in ends) and (iv.right_closed or not iv.bounded)


def _add(i: Interval, j: Interval) -> Interval:
    b = i.b + j.b
    return Interval(i.a + j.a, b, math.isfinite(b))


def simplify(f: Formula, period: float | None = 1.0) -> Formula:
    """Apply the exact rewrites of the module docstring bottom-up.

    Parameters
    ----------
    f
        A formula (any form; PNF in, PNF out).
    period
        Sampling period deciding when nested windows may be added (``None``: never add them).

    Returns
    -------
    Formula
        An equivalent formula (same robustness at every sample); ``f`` itself when no rule
        applies.
    """
    if period is not None and not (isinstance(period, int | float) and period > 0):
        raise ArgumentError(f"simplify: period must be a number > 0 or None, got {period!r}")
    return _simp(f, period)


def _simp(f: Formula, period: float | None) -> Formula:
    if isinstance(f, And | Or):
        kids = tuple(_simp(c, period) for c in f.children)
        if all(a is b for a, b in zip(kids, f.children, strict=True)):
            return f
        return type(f)(kids)
    if isinstance(f, Not):
        c = _simp(f.child, period)
        return f if c is f.child else Not(c)
    if isinstance(f, Until | Release):
        left, right = _simp(f.left, period), _simp(f.right, period)
        if left is f.left and right is f.right:
            return f
        return type(f)(left, right, f.interval)
    if isinstance(f, Eventually | Always):
        child = _simp(f.child, period)
        op = type(f)
        split = Or if op is Eventually else And
        if isinstance(child, split) and _temporal(child):
            return split(tuple(_simp(op(c, f.interval), period) for c in child.children))
        if (isinstance(child, op) and period is not None and _aligned(f.interval, period)
                and _aligned(child.interval, period)):
            return _simp(op(child.child, _add(f.interval, child.interval)), period)
        return f if child is f.child else op(child, f.interval)
    return f
