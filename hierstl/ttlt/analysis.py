"""Formula analysis: the conjuncts of a PNF formula (grammar (2)) classified into state
constraints and reach tasks, their windows in steps (Ω(τ_k + a, τ_k + b) of Definition 2.1) and
leaf sets, and the default workspace (domain) for complements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from hierstl._memo import IdentityMemo
from hierstl.errors import UnsupportedFormulaError
from hierstl.sets import (
    Approximation,
    Polytope,
)
from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    BinaryTemporal,
    Eventually,
    Formula,
    Or,
    Release,
    TrueFormula,
    UnaryTemporal,
    Until,
    format_formula,
    to_pnf,
)

from .atoms import LeafSet, is_state_formula, lift, state_formula_set
from .model import BackwardModel

__all__ = ["Analysis", "Task", "check_bounded_leaves", "default_domain", "workspace_domain"]


@dataclass(frozen=True)
class _StateConstraint:
    formula: Formula
    window: tuple[int, float]  # steps, hi may be inf
    leaf: LeafSet
    state_set: Any  # lifted


@dataclass(frozen=True)
class Task:
    """A reach task of the formula: ``F_I ψ``, ``F_I G_J ψ`` or ``φ U_I ψ`` at the top level.

    Attributes
    ----------
    kind : str
        ``"F"``, ``"FG"`` or ``"U"``.
    formula : Eventually or Until
        The task's conjunct (F and F G tasks: Eventually; U tasks: Until).
    window : tuple of int
        Its window in steps.
    inner_window : tuple of int or None
        The window of the inner G (``"FG"`` only).
    leaf : LeafSet
        The set of ψ.
    left : LeafSet or None
        The set of the U task's left operand φ.
    leaf_formula : Formula
        ψ.
    left_formula : Formula or None
        φ of a U task.
    """
    kind: str
    formula: Eventually | Until  # F and F G tasks: Eventually; U tasks: Until
    window: tuple[int, int]
    inner_window: tuple[int, int] | None
    leaf: LeafSet
    left: LeafSet | None
    leaf_formula: Formula
    left_formula: Formula | None


def _steps(interval: Any, period: float, who: Formula) -> tuple[int, float]:
    lo, hi = interval.steps(period)
    if hi < lo:
        raise UnsupportedFormulaError(
            f"subformula {format_formula(who)}: the window {interval} selects no sample at "
            f"sampling "
            f"period {period:g}"
        )
    return int(lo), hi


def _conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, And):
        out: list[Formula] = []
        for c in f.children:
            out.extend(_conjuncts(c))
        return out
    return [f]


def _domain_of(conjuncts: list[Formula], n_y: int, ball_facets: int,
               unbounded: bool) -> tuple[Polytope | None, list[Atom]]:
    dom: Polytope | None = None
    used: list[Atom] = []
    for c in conjuncts:
        if not (isinstance(c, Always) and c.interval.a == 0
                and c.interval.bounded is not unbounded):
            continue
        for atom in _conjuncts(c.child):
            if isinstance(atom, Atom) and not atom.negated:
                try:
                    ls = state_formula_set(atom, n_y, None, ball_facets)
                except UnsupportedFormulaError:
                    continue
                if ls.set is None or ls.approximation is not Approximation.EXACT:
                    continue
                if len(ls.set.pieces) != 1:
                    continue
                p = ls.set.pieces[0]
                dom = p if dom is None else dom.intersect(p)
                used.append(atom)
    if dom is None or dom.is_empty() or not dom.is_bounded():
        return None, []
    return dom, used


def _complemented(f: Formula) -> bool:
    """Whether a state formula holds a negated non-affine atom (its set is a complement)."""
    if isinstance(f, Atom):
        return f.negated and not isinstance(f.function, AffineFunction)
    return any(_complemented(c) for c in getattr(f, "children", ()))


def _complements_within(f: Formula, period: float, last: int, lo: int = 0,
                        hi: int = 0) -> bool:
    """Whether every complemented atom of ``f`` is only evaluated at steps ≤ ``last`` (where the
    workspace conjunct G_[0,last] holds, so cutting the complement to it changes nothing);
    [lo, hi] are the absolute steps at which ``f`` itself may be evaluated."""
    if is_state_formula(f):
        return not _complemented(f) or hi <= last
    if isinstance(f, And | Or):
        return all(_complements_within(c, period, last, lo, hi) for c in f.children)
    if not isinstance(f, UnaryTemporal | BinaryTemporal):
        raise UnsupportedFormulaError(f"subformula {format_formula(f)} ({type(f).__name__}) is "
                                      "outside the implemented fragment")
    a, b = f.interval.steps(period)
    if not math.isfinite(b):
        return not _complemented_any(f)
    a, b = int(a), int(b)
    if isinstance(f, UnaryTemporal):
        return _complements_within(f.child, period, last, lo + a, hi + b)
    return (_complements_within(f.left, period, last, lo, hi + b)
            and _complements_within(f.right, period, last, lo + a, hi + b))


def _complemented_any(f: Formula) -> bool:
    if is_state_formula(f):
        return _complemented(f)
    return any(_complemented_any(c) for c in f.children)


def workspace_domain(formula: Formula, n_y: int, ball_facets: int = 64,
                     period: float = 1.0) -> tuple[Polytope | None, bool, str | None]:
    """The default domain (bounded output-space polytope for complements), whether cutting the
    complements to it is exact, and a note saying where it came from.

    From the top-level conjuncts G_[0,∞) ψ (exact: the formula implies y ∈ domain forever);
    without one, from the bounded G_[0,b] ψ conjuncts (the workspace of a reach-avoid task, as
    in stlpy's benchmarks): exact when every complemented atom is evaluated only at steps
    inside those windows (``period`` converts them to steps), else an inner approximation
    (states outside the workspace are not used there).

    Parameters
    ----------
    formula : Formula
        The formula.
    n_y : int
        The output dimension.
    ball_facets : int, default 64
        Facets of the polygons replacing balls.
    period : float, default 1.0
        The sampling period (windows to steps).

    Returns
    -------
    (Polytope or None, bool, str or None)
        The domain, whether cutting the complements to it is exact, and the note.
    """
    f = formula if formula.is_pnf else to_pnf(formula)
    conj = _conjuncts(f)
    dom, _ = _domain_of(conj, n_y, ball_facets, True)
    if dom is not None:
        return dom, True, None
    dom, atoms = _domain_of(conj, n_y, ball_facets, False)
    if dom is None:
        return None, True, None
    last = min(int(c.interval.steps(period)[1]) for c in conj
               if isinstance(c, Always) and c.interval.a == 0 and c.interval.bounded
               and any(a in atoms for a in _conjuncts(c.child)))
    exact = _complements_within(f, period, last)
    names = ", ".join(format_formula(a) for a in atoms)
    note = (f"domain: the workspace {names}, from the bounded G conjuncts, bounds the complements "
            + (f"(exact: every complement is evaluated within steps 0…{last}, where it holds)"
               if exact else f"(INNER: a complement evaluated after step {last} is cut to it)"))
    return dom, exact, note


def default_domain(formula: Formula, n_y: int, ball_facets: int = 64) -> Polytope | None:
    """Bounded output-space polytope implied by the formula, for complements of regions.

    The intersection of the bounded *non-negated* region/affine atoms of the top-level
    conjuncts G_[0,∞) ψ (ψ a conjunction of atoms) — e.g. X^ε in Section V —, or without one of
    the bounded G_[0,b] ψ conjuncts (:func:`workspace_domain`). ``None`` if there is none or it
    is unbounded.

    Parameters
    ----------
    formula : Formula
        The specification.
    n_y : int
        Output dimension.
    ball_facets : int, default 64
        Number of facets of the polygons replacing norm balls.

    Returns
    -------
    Polytope or None
    """
    return workspace_domain(formula, n_y, ball_facets)[0]


class Analysis:
    """The conjuncts of a formula classified: state constraints, reach tasks, their leaf sets.

    Parameters
    ----------
    formula : Formula
        The formula (PNF, a conjunction at the top level).
    model : BackwardModel
        The model (its output map lifts the leaf sets, its period converts the windows).
    domain : Polytope or None
        The output-space domain that bounds complements of regions.
    ball_facets : int
        Facets of the polygons replacing balls.

    Raises
    ------
    UnsupportedFormulaError
        For a conjunct outside the fragment, naming it.
    """
    def __init__(self, formula: Formula, model: BackwardModel, domain: Polytope | None,
                 ball_facets: int) -> None:
        self.model = model
        self.period = model.sampling_period
        self.domain = domain
        self.ball_facets = ball_facets
        self.state_constraints: list[_StateConstraint] = []
        self.tasks: list[Task] = []
        self.notes: list[str] = []
        self.flags: list[Approximation] = []
        self._leaf_sets: IdentityMemo[Formula, LeafSet] = IdentityMemo()
        for c in _conjuncts(formula):
            self._classify(c)

    def leaf_set(self, f: Formula) -> LeafSet:
        """:func:`state_formula_set` of ``f``, computed once per subformula object.

        Parameters
        ----------
        f : Formula
            A state formula.

        Returns
        -------
        LeafSet
        """
        return self._leaf_sets.get(f, self._state_formula_set)

    def _state_formula_set(self, f: Formula) -> LeafSet:
        return state_formula_set(f, self.model.n_y, self.domain, self.ball_facets)

    def leaf(self, f: Formula) -> LeafSet:
        """The leaf set of ``f``, its notes and flag recorded for the tree.

        Parameters
        ----------
        f : Formula
            A state formula.

        Returns
        -------
        LeafSet
        """
        ls = self.leaf_set(f)
        self.notes.extend(n for n in ls.notes if n not in self.notes)
        self.flags.append(ls.approximation)
        return ls

    def lifted(self, ls: LeafSet) -> Any:
        """The leaf set in the state space (preimage through the output map ``C``).

        Parameters
        ----------
        ls : LeafSet
            A leaf set in the output space.

        Returns
        -------
        PolytopeUnion, Polytope or None
            ``{x : C x ∈ ls.set}`` (``None``: the whole space).
        """
        return lift(ls.set, self.model.C)

    def _classify(self, f: Formula) -> None:
        if isinstance(f, TrueFormula):
            return
        if is_state_formula(f):
            ls = self.leaf(f)
            self.state_constraints.append(_StateConstraint(f, (0, 0), ls, self.lifted(ls)))
            return
        if isinstance(f, Release):
            raise UnsupportedFormulaError(
                f"subformula {format_formula(f)}: Release (from negated until) is outside the "
                "implemented fragment"
            )
        if isinstance(f, Or):  # guard: construct distributes top-level ∨ into branches first
            raise UnsupportedFormulaError(
                f"subformula {format_formula(f)}: a disjunction of temporal formulas inside a "
                f"branch is "
                "outside the implemented fragment"
            )
        if isinstance(f, Always):
            if not is_state_formula(f.child):
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: G over a temporal formula is outside the "
                    "implemented fragment (G over state formulas only)"
                )
            lo, hi = _steps(f.interval, self.period, f)
            ls = self.leaf(f.child)
            self.state_constraints.append(_StateConstraint(f, (lo, hi), ls, self.lifted(ls)))
            return
        if isinstance(f, Eventually):
            lo, hi = _steps(f.interval, self.period, f)
            if not math.isfinite(hi):
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: unbounded F is outside the implemented "
                    f"fragment"
                )
            ch = f.child
            if is_state_formula(ch):
                self.tasks.append(Task("F", f, (lo, int(hi)), None, self.leaf(ch), None, ch,
                                        None))
                return
            if isinstance(ch, Always) and is_state_formula(ch.child):
                c, d = _steps(ch.interval, self.period, ch)
                if not math.isfinite(d):
                    raise UnsupportedFormulaError(
                        f"subformula {format_formula(f)}: F of an unbounded G is outside the "
                        "implemented fragment"
                    )
                self.tasks.append(Task("FG", f, (lo, int(hi)), (c, int(d)),
                                        self.leaf(ch.child), None, ch.child, None))
                return
            raise UnsupportedFormulaError(
                f"subformula {format_formula(f)}: F over {type(ch).__name__} is outside the "
                f"implemented "
                "fragment (F over a state formula or over G of a state formula)"
            )
        if isinstance(f, Until):
            if not (is_state_formula(f.left) and is_state_formula(f.right)):
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: U with temporal operands is outside the "
                    "implemented fragment"
                )
            lo, hi = _steps(f.interval, self.period, f)
            if not math.isfinite(hi):
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: unbounded U is outside the implemented "
                    f"fragment"
                )
            self.tasks.append(Task("U", f, (lo, int(hi)), None, self.leaf(f.right),
                                    self.leaf(f.left), f.right, f.left))
            return
        raise UnsupportedFormulaError(
            f"subformula {format_formula(f)} ({type(f).__name__}) is outside the implemented "
            f"fragment"
        )


# ---------------------------------------------------------------------------------------------
# construction
# ---------------------------------------------------------------------------------------------


def _atoms(f: Formula) -> list[Atom]:
    if isinstance(f, Atom):
        return [f]
    return [a for c in getattr(f, "children", ()) for a in _atoms(c)]


def check_bounded_leaves(an: Analysis, domain: Polytope | None) -> None:
    """The planar engine needs bounded leaf sets: name the atom whose set is unbounded.

    Parameters
    ----------
    an : Analysis
        The analysed formula.
    domain : Polytope or None
        The domain the complements were cut to (named in the message when missing).

    Raises
    ------
    ValueError
        If a leaf set is unbounded.
    """
    leaves = [(sc.formula.child if isinstance(sc.formula, Always) else sc.formula, sc.state_set)
              for sc in an.state_constraints]
    for t in an.tasks:
        leaves.append((t.leaf_formula, an.lifted(t.leaf)))
        if t.left is not None and t.left_formula is not None:
            leaves.append((t.left_formula, an.lifted(t.left)))
    for leaf_formula, s in leaves:
        if s is None or all(p.is_empty() or p.is_bounded() for p in s.pieces):
            continue
        culprits: list[Formula] = [a for a in _atoms(leaf_formula)
                    if not _bounded(an.leaf_set(a).set)] or [leaf_formula]
        where = "" if domain is None else " even within the given domain"
        raise ValueError(
            f"construct: the set of {', '.join(f'atom {format_formula(a)}' for a in culprits)} (in "
            f"{format_formula(leaf_formula)}) is unbounded{where}; pass a bounded output-space "
            f"polytope "
            "as the domain argument (construct(..., domain=...)), or engine='sets'"
        )


def _bounded(s: Any) -> bool:
    return s is not None and all(p.is_empty() or p.is_bounded() for p in s.pieces)

