"""STL formulas: the positive normal form (PNF) grammar (2) of the paper, plus input-only nodes.

Grammar (paper, eq. (2)), as immutable node classes::

    φ ::= ⊤ | μ | ¬μ | φ₁ ∧ φ₂ | φ₁ ∨ φ₂ | φ₁ U_I φ₂ | F_I φ | G_I φ        (PNF)

``TrueFormula`` (⊤), ``Atom`` (μ, and ¬μ with ``negated=True``), ``And``, ``Or``, ``Until``,
``Eventually``, ``Always``. ``I`` is an :class:`Interval` ``[a, b]`` or ``[a, b)`` in *time
units* with 0 ≤ a ≤ b ≤ ∞ (b = ∞ is always right-open).

Input-only / duality nodes
--------------------------
``Not`` is general negation, accepted on input (the robustness of ¬φ is −ρ^φ, Definition 2.2).
:func:`to_pnf` pushes negations down to the atoms, preserving robustness *exactly* (negation,
min and max are exact in floating point):

* ¬⊤ = ⊥ (``FalseFormula``, robustness −∞), ¬⊥ = ⊤;
* ¬(φ₁ ∧ φ₂) = ¬φ₁ ∨ ¬φ₂ and dually;
* ¬F_I φ = G_I ¬φ, ¬G_I φ = F_I ¬φ (also on finite traces: F over an empty window is −∞ and
  G over it is +∞);
* ¬(φ₁ U_I φ₂) = (¬φ₁) R_I (¬φ₂): we **introduce a Release operator** rather than rejecting
  negated until. Its robustness is the exact dual of the paper's until,
  ρ^{φ₁ R_I φ₂}(k) = min_{k′∈Ω(τ_k+a, τ_k+b)} max{ρ^{φ₂}(k′), max_{k″∈Ω(τ_k, τ_k′)} ρ^{φ₁}(k″)},
  i.e. φ₂ must hold at every k′ of the window unless φ₁ held somewhere on the closed range
  [τ_k, τ_k′] before (or at) it. Layers that only handle grammar (2) (the tTLT) must refuse
  ``Release`` and ``FalseFormula`` explicitly.
* an atom's negation flips ``negated``, negates ``margin`` and flips ``strict`` (so that the
  Boolean semantics is negated exactly too: ¬(v ≥ 0) ⇔ −v > 0).

Atoms
-----
``Atom(function, negated=False, margin=0.0, name=None, strict=False)`` has robustness
``v(y) = (−g(y) if negated else g(y)) − margin`` and holds iff v ≥ 0 (v > 0 if ``strict``;
the parser sets ``strict`` for ``<`` / ``>`` and for ``!O``). Two atoms are equal when they
define the same v and strictness (e.g. ``y1 <= 3`` equals ``!(y1 > 3)``); names are ignored.

Tightening φ^ε (Section IV)
---------------------------
``formula.tighten(eps)`` first converts to PNF, then replaces every atom's condition v ≥ 0 by
v ≥ L·ε (``margin += L·ε``), L the Euclidean Lipschitz constant of its predicate function. For
L = 1 (norm balls, polytope regions) this is exactly the paper's μ^ε (g ≥ ε). Soundness: since
|v(y) − v(q)| ≤ L‖y − q‖ and PNF robustness is monotone in the atoms,
‖y_k − q_k‖ ≤ ε ∀k ⇒ ρ^φ(y, k) ≥ ρ^{φ^ε}(q, k) ∀k; in particular ρ^{φ^ε}(q) ≥ 0 ⇒ ρ^φ(y) ≥ 0.
Atoms with unknown L are refused, as are ε < 0 and non-finite ε
(:func:`hierstl._validation.number_at_least`: a tightening by ε = 0 is allowed).

Of the rest of :mod:`hierstl` this module imports only the bottom helpers
:mod:`hierstl._validation` (the check of ε) and :mod:`hierstl._docstrings`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hierstl._docstrings import docstring_entries
from hierstl._validation import number_at_least
from hierstl.errors import ArgumentError, ArgumentTypeError

from .predicates import CallableFunction, PredicateFunction, format_number

__all__ = [
    "Always",
    "And",
    "Atom",
    "BinaryTemporal",
    "Eventually",
    "FalseFormula",
    "Formula",
    "Interval",
    "Junction",
    "Not",
    "Or",
    "Release",
    "TrueFormula",
    "UnaryTemporal",
    "Until",
    "to_pnf",
]

#: Relative tolerance (in units of the sampling period) used when matching interval endpoints
#: to sample times; see :func:`hierstl.stl.semantics.time_tolerance`.
STEP_TOLERANCE = 1e-9


def _real(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ArgumentTypeError(f"{what} must be a real number, got {value!r}")
    x = float(value)
    if math.isnan(x):
        raise ArgumentError(f"{what} is NaN")
    return x


@dataclass(frozen=True)
class Interval:
    """Time interval ``[a, b]`` (``right_closed``) or ``[a, b)`` in time units.

    Parameters
    ----------
    a : float
        Left end, finite and ≥ 0 (always included).
    b : float
        Right end, ≥ a, possibly ``inf`` (then the interval is ``[a, inf)``).
    right_closed : bool
        Whether b is included; forced to ``False`` when b = ∞. ``[a, a)`` is refused (empty).
    """

    a: float = 0.0
    b: float = math.inf
    right_closed: bool = True

    def __post_init__(self) -> None:
        a = _real(self.a, "interval left end a")
        b = _real(self.b, "interval right end b")
        if not math.isfinite(a) or a < 0:
            raise ArgumentError(f"interval left end must be finite and >= 0, got a = {a}")
        if b < a:
            raise ArgumentError(f"interval right end must be >= left end, got [{a}, {b}]")
        closed = bool(self.right_closed) and math.isfinite(b)
        if a == b and not closed:
            raise ArgumentError(f"interval [{format_number(a)},{format_number(b)}) is empty")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "right_closed", closed)

    @property
    def bounded(self) -> bool:
        """Whether b < ∞."""
        return math.isfinite(self.b)

    def __str__(self) -> str:
        close = "]" if self.right_closed else ")"
        return f"[{format_number(self.a)},{format_number(self.b)}{close}"

    def steps(self, times_or_period: npt.ArrayLike) -> tuple[int, int | float]:
        """Step offsets (lo, hi), inclusive, selected from a sample k under uniform sampling.

        Parameters
        ----------
        times_or_period : float or array_like
            The sampling period Δ > 0, or uniformly spaced sample times (Δ taken from them).

        Returns
        -------
        (lo, hi) : tuple
            Ω(τ_k + a, τ_k + b) = {k + lo, …, k + hi} (before truncation at the trace end);
            ``hi`` is ``math.inf`` for unbounded intervals, and ``hi < lo`` when no sample
            falls inside. Endpoints within ``STEP_TOLERANCE·Δ`` of a sample count as hitting it.
        """
        if np.ndim(times_or_period) == 0:
            period = _real(times_or_period, "sampling period")
            if not (math.isfinite(period) and period > 0):
                raise ArgumentError(f"sampling period must be finite and > 0, got {period}")
        else:
            times = np.asarray(times_or_period, dtype=float)
            if times.ndim != 1 or times.size < 2:
                raise ArgumentError("times must be a 1-D array with at least two samples")
            diffs = np.diff(times)
            period = float((times[-1] - times[0]) / (times.size - 1))
            if not (period > 0) or np.max(np.abs(diffs - period)) > 1e-9 * period:
                raise ArgumentError(
                    "times are not uniformly spaced; Interval.steps needs a sampling period"
                )
        lo = math.ceil(self.a / period - STEP_TOLERANCE)
        if not self.bounded:
            return lo, math.inf
        if self.right_closed:
            return lo, math.floor(self.b / period + STEP_TOLERANCE)
        return lo, math.ceil(self.b / period - STEP_TOLERANCE) - 1


#: The numpydoc entries of a sampled trace, written once for the semantics' functions
#: (:func:`hierstl.stl.robustness`, :func:`hierstl.stl.satisfied`) and the ``Formula`` methods
#: that call them; a docstring says ``{trace}`` where they go (:func:`trace_documented`).
TRACE_PARAMETERS = """signal : array_like
    Shape ``(T, n_y)``, ``(B, T, n_y)`` for a batch, or ``(T,)`` when n_y = 1; finite values.
times : array_like, optional
    Sample times τ_k, shape ``(T,)``, strictly increasing; default τ_k = k."""


#: Decorator filling the ``{trace}`` line of a docstring with :data:`TRACE_PARAMETERS`.
trace_documented = docstring_entries({"trace": TRACE_PARAMETERS})


def _as_interval(value: Any, who: str) -> Interval:
    if isinstance(value, Interval):
        return value
    if value is None:
        return Interval()
    if isinstance(value, (tuple, list)) and len(value) in (2, 3):
        return Interval(*value)
    raise ArgumentTypeError(f"{who}: interval must be an Interval or a pair (a, b), got {value!r}")


def _as_formula(value: Any, who: str) -> Formula:
    if not isinstance(value, Formula):
        raise ArgumentTypeError(f"{who} must be a Formula, got {type(value).__name__}: {value!r}")
    return value


class Formula:
    """Base class of STL formula nodes (immutable; see the module docstring)."""

    __slots__ = ()

    # -- structure (every node class defines ``children``) ------------------------------------
    if TYPE_CHECKING:  # declared for the checker: each node class defines it (field or property)

        @property
        def children(self) -> tuple[Formula, ...]: ...

    def atoms(self) -> tuple[Atom, ...]:
        """Distinct atoms (by equality) in depth-first, left-to-right order."""
        seen: dict[Atom, None] = {}
        stack: list[Formula] = [self]
        while stack:
            node = stack.pop()
            if isinstance(node, Atom):
                seen.setdefault(node, None)
            else:
                stack.extend(reversed(node.children))
        return tuple(seen)

    @property
    def horizon(self) -> float:
        """Bounded horizon in time units (∞ if unbounded).

        ρ^φ(y, k) only reads samples with τ_k ≤ τ_{k'} ≤ τ_k + horizon, so a trace with
        τ_{T−1} ≥ τ_k + horizon gives ρ^φ(y, k) without end-of-trace truncation.
        """
        return _horizon(self)

    @property
    def is_pnf(self) -> bool:
        """Whether the formula is in the PNF grammar (2) (``Release``/``FalseFormula`` allowed)."""
        return all(not isinstance(n, Not) for n in _walk(self))

    def to_pnf(self) -> Formula:
        """Equivalent PNF formula with exactly the same robustness; see :func:`to_pnf`."""
        return to_pnf(self)

    def tighten(self, eps: float) -> Formula:
        """φ^ε of Section IV (see the module docstring): PNF, then ``margin += L·eps``.

        Parameters
        ----------
        eps : float
            The tightening ε ≥ 0.

        Returns
        -------
        Formula
            φ^ε, in PNF.

        Raises
        ------
        ValueError
            If ``eps`` is negative or not finite, or an atom's Lipschitz constant is unknown.
        """
        e = number_at_least(eps, "tighten: eps", 0.0)  # ε = 0 is allowed: φ⁰ is φ in PNF

        def tight(atom: Atom) -> Atom:
            lip = atom.lipschitz
            if lip is None:
                raise ArgumentError(
                    f"tighten: atom {atom} has a predicate function with unknown Lipschitz "
                    "constant; give CallableFunction(..., lipschitz=L)"
                )
            return Atom(atom.function, atom.negated, atom.margin + lip * e, atom.name, atom.strict)

        return _map_atoms(to_pnf(self), tight)

    # -- semantics (implemented in hierstl.stl.semantics) ------------------------------------
    @trace_documented
    def robustness(self, signal: Any, times: Any = None) -> np.ndarray:
        """ρ^φ(y, k) for every k (Definition 2.2): :func:`hierstl.stl.robustness` of this formula.

        Parameters
        ----------
        {trace}
        """
        from .semantics import robustness

        return robustness(self, signal, times)

    @trace_documented
    def satisfied(self, signal: Any, times: Any = None) -> np.ndarray:
        """(y, k) ⊨ φ for every k (Definition 2.1): :func:`hierstl.stl.satisfied` of this formula.

        Parameters
        ----------
        {trace}
        """
        from .semantics import satisfied

        return satisfied(self, signal, times)

    # -- sugar --------------------------------------------------------------------------------
    def __invert__(self) -> Formula:
        return Not(self)

    def __and__(self, other: Formula) -> Formula:
        return And((self, _as_formula(other, "right operand of &")))

    def __or__(self, other: Formula) -> Formula:
        return Or((self, _as_formula(other, "right operand of |")))

    def __str__(self) -> str:
        from .printing import format_formula

        return format_formula(self)


@dataclass(frozen=True)
class TrueFormula(Formula):
    """⊤: robustness +∞ everywhere."""

    @property
    def children(self) -> tuple[Formula, ...]:
        return ()


@dataclass(frozen=True)
class FalseFormula(Formula):
    """⊥ = ¬⊤: robustness −∞ everywhere (appears only through negation or ``false``)."""

    @property
    def children(self) -> tuple[Formula, ...]:
        return ()


@dataclass(frozen=True, eq=False)
class Atom(Formula):
    """Predicate μ (or ¬μ): robustness ``(−g(y) if negated else g(y)) − margin``.

    Parameters
    ----------
    function : PredicateFunction or callable
        g_μ; a plain callable is wrapped in ``CallableFunction`` (Lipschitz constant unknown).
    negated : bool
        ¬μ when true.
    margin : float
        Finite offset subtracted from the robustness (φ^ε sets it to L·ε).
    name : str, optional
        Display name (not part of equality).
    strict : bool
        Boolean semantics uses v > 0 instead of v ≥ 0 (robustness is unaffected).
    """

    function: PredicateFunction
    negated: bool = False
    margin: float = 0.0
    name: str | None = field(default=None)
    strict: bool = False

    def __post_init__(self) -> None:
        fn = self.function
        if not isinstance(fn, PredicateFunction):
            if callable(fn):
                fn = CallableFunction(fn, name=self.name)
            else:
                raise ArgumentTypeError(f"Atom: function must be a predicate function, got {fn!r}")
        margin = _real(self.margin, "Atom margin")
        if not math.isfinite(margin):
            raise ArgumentError(f"Atom margin must be finite, got {margin}")
        object.__setattr__(self, "function", fn)
        object.__setattr__(self, "negated", bool(self.negated))
        object.__setattr__(self, "margin", margin)
        object.__setattr__(self, "strict", bool(self.strict))

    @property
    def children(self) -> tuple[Formula, ...]:
        return ()

    @property
    def lipschitz(self) -> float | None:
        """Euclidean Lipschitz constant of the robustness v (that of g; ``None`` if unknown)."""
        return self.function.lipschitz

    @property
    def key(self) -> tuple:
        """Canonical description of (v, strict) used for equality and hashing."""
        return self.function.atom_key(self.negated, self.margin, self.strict)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Atom):
            return NotImplemented
        return self.key == other.key

    def __hash__(self) -> int:
        return hash(self.key)

    def negation(self) -> Atom:
        """The atom ¬μ with robustness −v and Boolean semantics ¬(v ≥ 0) (resp. ¬(v > 0))."""
        return Atom(self.function, not self.negated, -self.margin, self.name, not self.strict)

    def value(self, y: np.ndarray) -> np.ndarray:
        """v(y) = ±g(y) − margin, vectorized over leading dimensions of ``y``.

        Parameters
        ----------
        y : numpy.ndarray
            Outputs, ``(..., n_y)``.

        Returns
        -------
        numpy.ndarray
            The atom values, shape ``(...)``.
        """
        g = self.function(y)
        v = -g if self.negated else g
        return v - self.margin if self.margin != 0.0 else v


@dataclass(frozen=True)
class Not(Formula):
    """General negation ¬φ (input only; :func:`to_pnf` removes it). Robustness −ρ^φ.

    Parameters
    ----------
    child : Formula
        φ.
    """

    child: Formula

    def __post_init__(self) -> None:
        _as_formula(self.child, "Not: child")

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.child,)


def _flatten(cls: type[Junction], items: Any) -> tuple[Formula, ...]:
    if isinstance(items, Formula):
        raise ArgumentTypeError(f"{cls.__name__}: children must be an iterable of formulas")
    out: list[Formula] = []
    for i, child in enumerate(items):
        _as_formula(child, f"{cls.__name__}: child {i}")
        out.extend(child.children if isinstance(child, cls) else (child,))
    if len(out) < 2:
        raise ArgumentError(f"{cls.__name__} needs at least two children, got {len(out)}")
    return tuple(out)


# The three shapes of operator node; each operator class below is one of them and differs from
# its dual only in its semantics (and its docstring). ``isinstance(f, UnaryTemporal)`` asks for
# the shape, ``isinstance(f, Eventually)`` for the operator.
@dataclass(frozen=True, init=False)
class Junction(Formula):
    """The shape of an n-ary Boolean operator (:class:`And`, :class:`Or`).

    Nested nodes of the same class are flattened; build :class:`And` or :class:`Or`, not this.

    Parameters
    ----------
    children : iterable of Formula
        The operands (at least two, after flattening; stored as a tuple).
    """

    children: tuple[Formula, ...]

    def __init__(self, children: Iterable[Formula]) -> None:
        object.__setattr__(self, "children", _flatten(type(self), children))


@dataclass(frozen=True)
class UnaryTemporal(Formula):
    """The shape of a temporal operator with one operand φ and a window I (F_I, G_I).

    Build :class:`Eventually` or :class:`Always`, not this.

    Parameters
    ----------
    child : Formula
        The operand φ.
    interval : Interval, optional
        The window I (default ``[0, ∞)``).
    """

    child: Formula
    interval: Interval = field(default_factory=Interval)

    def __post_init__(self) -> None:
        who = type(self).__name__
        _as_formula(self.child, f"{who}: child")
        object.__setattr__(self, "interval", _as_interval(self.interval, who))

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.child,)


@dataclass(frozen=True)
class BinaryTemporal(Formula):
    """The shape of a temporal operator with operands φ₁, φ₂ and a window I (U_I, R_I).

    Build :class:`Until` or :class:`Release`, not this.

    Parameters
    ----------
    left : Formula
        The operand φ₁.
    right : Formula
        The operand φ₂.
    interval : Interval, optional
        The window I (default ``[0, ∞)``).
    """

    left: Formula
    right: Formula
    interval: Interval = field(default_factory=Interval)

    def __post_init__(self) -> None:
        who = type(self).__name__
        _as_formula(self.left, f"{who}: left")
        _as_formula(self.right, f"{who}: right")
        object.__setattr__(self, "interval", _as_interval(self.interval, who))

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


class And(Junction):
    """Conjunction (robustness: minimum). Nested ``And`` children are flattened.

    Parameters
    ----------
    children : iterable of Formula
        The conjuncts (at least two, after flattening).
    """


class Or(Junction):
    """Disjunction (robustness: maximum). Nested ``Or`` children are flattened.

    Parameters
    ----------
    children : iterable of Formula
        The disjuncts (at least two, after flattening).
    """


#: The constructor parameters of F_I and G_I, shared by their docstrings.
_UNARY_TEMPORAL_PARAMETERS = """
    Parameters
    ----------
    child : Formula
        φ.
    interval : Interval
        I = [a, b] (default [0, ∞)).
    """


class Eventually(UnaryTemporal):
    __doc__ = (
        "F_I φ: max of ρ^φ over Ω(τ_k + a, τ_k + b) (−∞ if the window has no sample).\n"
        + _UNARY_TEMPORAL_PARAMETERS
    )


class Always(UnaryTemporal):
    __doc__ = (
        "G_I φ: min of ρ^φ over Ω(τ_k + a, τ_k + b) (+∞ if the window has no sample).\n"
        + _UNARY_TEMPORAL_PARAMETERS
    )


class Until(BinaryTemporal):
    """φ₁ U_I φ₂ (Definitions 2.1/2.2): φ₁ on the *closed* range Ω(τ_k, τ_k′), k′ included.

    Parameters
    ----------
    left : Formula
        φ₁, required on the closed range Ω(τ_k, τ_k′).
    right : Formula
        φ₂, required at the step k′ in the window.
    interval : Interval
        I = [a, b] (default [0, ∞)).
    """


class Release(BinaryTemporal):
    """φ₁ R_I φ₂ = ¬(¬φ₁ U_I ¬φ₂) (introduced by :func:`to_pnf`; see the module docstring).

    Parameters
    ----------
    left : Formula
        φ₁, which releases φ₂ once it holds.
    right : Formula
        φ₂, required at every step of the window until φ₁ has held.
    interval : Interval
        I = [a, b] (default [0, ∞)).
    """


# -- transformations ---------------------------------------------------------------------------
def _walk(node: Formula) -> Iterable[Formula]:
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(n.children)


def to_pnf(formula: Formula, negate: bool = False) -> Formula:
    """Push negations to the atoms (rules in the module docstring); robustness is preserved
    exactly: ``to_pnf(φ).robustness(y) == φ.robustness(y)`` bit for bit, and likewise the
    Boolean semantics. With ``negate=True`` returns PNF of ¬φ.

    Parameters
    ----------
    formula : Formula
        Any formula.
    negate : bool
        Return PNF of ¬φ instead.

    Returns
    -------
    Formula
        A formula without ``Not`` nodes.
    """
    _as_formula(formula, "to_pnf: formula")
    return _pnf(formula, negate)


def _pnf(f: Formula, neg: bool) -> Formula:
    if isinstance(f, Not):
        return _pnf(f.child, not neg)
    if isinstance(f, TrueFormula):
        return FalseFormula() if neg else f
    if isinstance(f, FalseFormula):
        return TrueFormula() if neg else f
    if isinstance(f, Atom):
        return f.negation() if neg else f
    if isinstance(f, And):
        kids = tuple(_pnf(c, neg) for c in f.children)
        return Or(kids) if neg else And(kids)
    if isinstance(f, Or):
        kids = tuple(_pnf(c, neg) for c in f.children)
        return And(kids) if neg else Or(kids)
    if isinstance(f, Eventually):
        return (Always if neg else Eventually)(_pnf(f.child, neg), f.interval)
    if isinstance(f, Always):
        return (Eventually if neg else Always)(_pnf(f.child, neg), f.interval)
    if isinstance(f, Until):
        return (Release if neg else Until)(_pnf(f.left, neg), _pnf(f.right, neg), f.interval)
    if isinstance(f, Release):
        return (Until if neg else Release)(_pnf(f.left, neg), _pnf(f.right, neg), f.interval)
    raise ArgumentTypeError(f"unknown formula node {type(f).__name__}")


def _map_atoms(f: Formula, fn: Callable[[Atom], Formula]) -> Formula:
    if isinstance(f, Atom):
        return fn(f)
    if isinstance(f, (TrueFormula, FalseFormula)):
        return f
    if isinstance(f, Not):
        return Not(_map_atoms(f.child, fn))
    if isinstance(f, Junction):
        return type(f)(tuple(_map_atoms(c, fn) for c in f.children))
    if isinstance(f, UnaryTemporal):
        return type(f)(_map_atoms(f.child, fn), f.interval)
    if isinstance(f, BinaryTemporal):
        return type(f)(_map_atoms(f.left, fn), _map_atoms(f.right, fn), f.interval)
    raise ArgumentTypeError(f"unknown formula node {type(f).__name__}")


def _horizon(f: Formula) -> float:
    if isinstance(f, (Atom, TrueFormula, FalseFormula)):
        return 0.0
    if isinstance(f, (Not, Junction)):
        return max(_horizon(c) for c in f.children)
    if isinstance(f, (UnaryTemporal, BinaryTemporal)):
        return f.interval.b + max(_horizon(c) for c in f.children)
    raise ArgumentTypeError(f"unknown formula node {type(f).__name__}")
