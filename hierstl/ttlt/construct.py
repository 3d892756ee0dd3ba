"""tTLT construction by backward reachability (Algorithm 1; tTLT-Construction of [27]).

What is implemented (a reconstruction: the text of [27] is not available)
---------------------------------------------------------------------------
Discrete time, windows converted to steps with the sampling period (Ω(τ_k + a, τ_k + b)), and
Pre(Ω) = {x : ∃u ∈ U ∀w ∈ W : A x + B u + E w + c + p(x) ∈ Ω} from :mod:`hierstl.sets`
(W = {0}, p = 0 for the abstract system Σ′; the bounded nonlinearity of Σ is an extra
disturbance). Node recursions, as in ``/work/shared/notes/ttlt.md``:

* state formula ψ (∧/∨ of atoms): its set, every step (:mod:`hierstl.ttlt.atoms`);
* F_[a,b] ψ:  Z_b = Y,  Z_t = Y ∪ Pre(Z_{t+1}) (a ≤ t < b),  Z_t = Pre(Z_{t+1}) (t < a);
* G_[a,b] ψ:  Z_b = Y,  Z_t = Y ∩ Pre(Z_{t+1}) (a ≤ t < b),  Z_t = Pre(Z_{t+1}) (t < a);
* ψ₁ U_[a,b] ψ₂: Z_b = Y₁∩Y₂, Z_t = (Y₁∩Y₂) ∪ (Y₁ ∩ Pre(Z_{t+1})) (a ≤ t < b),
  Z_t = Y₁ ∩ Pre(Z_{t+1}) (t < a)  — ψ₁ is required on the *closed* interval [0, k′]
  (Definition 2.1), hence Y₁ ∩ Y₂ at the satisfying step;
* F_[a,b] G_[c,d] ψ: the inner G tube W^{(k_a)} is built for every activation step
  k_a ∈ [a, b] and its initial set W^{(k_a)}_0 plays the role of Y in the F recursion;
* G_[a,∞) ψ: the maximal (robust) controlled invariant subset C of the ψ-set.

Conjunctions (the part that is ours). The naive tree intersects tubes built separately; that
set can contain states from which each conjunct is satisfiable but not all together (a *leak*).
We avoid it for the fragment

    φ = ψ₀ ∧ ⋀_j G_{I_j} ψ_j ∧ T_1 ∧ … ∧ T_m,

ψ state formulas, T_i reach tasks (F_I ψ, F_I G_J ψ, ψ U_I ψ′) whose *spans* (the steps at which
they constrain the state: [a, b] for F, [a + c, b + d] for F G, [0, b] for U) are pairwise
disjoint, by two rules:

1. every state constraint (ψ₀ at k = 0, ψ_j on I_j, and C on [a, ∞)) restricts *every* backward
   recursion at the absolute step it applies to (the recursions run in absolute time);
2. the tasks are ordered by span and built from the last to the first; the end condition of
   task i at the step t it is completed is the tube of task i+1 at t (for the last task the
   safety tube E_t = Safe_t ∩ Pre(E_{t+1}), E = C after the horizon).

For this fragment the root set is exact for the deterministic abstract system (W = {0}: Pre of a
union is the union of the Pre, Pre is exact) up to the atoms' own flags (norm balls are inner
polygons), and an inner approximation for the robust concrete system (Pre of a union under
disturbance taken piece by piece, ⋃ Pre(P_i) — the same rule the online synthesis uses, so that
U(x, k) is nonempty wherever the tube says so —, the nonlinearity treated as disturbance, and the
controller committing to the activation step of a task).

Engines: deterministic 2-D models with invertible A and polytopic U use a private planar engine
(:mod:`hierstl.ttlt._planar_engine`, compiled kernels over a piece store; tested against the
set-layer path step by step), all others the set layer. Both perform the same backward steps
(``step``: X ∩ Pre(Z), ∪ accept, fixed-point test). The planar engine keeps lower-dimensional
intersections like the set layer, but drops lower-dimensional pieces of the predicate sets
(measure zero) and then flags the tree INNER.

Overlapping spans (``overlap="orders"``, the default). Reach tasks whose spans overlap have no
natural order, so every order in which they can be completed becomes a branch: the sequenced
construction above with that order (the end condition of a task past the window of the next one
is empty), the root set the union over the orders, the online synthesis committed to one order at
k = 0 (as for a disjunction, below). For F tasks this is exact — any satisfying run completes
them in some order, and completion at the same step is allowed. With an F G task it is an inner
approximation (sound): completing another task *during* the G window is an interleaving no order
covers. A U task cannot be ordered after another (its left operand must hold from step 0), so
that overlap, like more than ``max_branches`` orders, raises :class:`OverlapError` naming the
tasks. ``overlap="refuse"`` refuses every overlap; ``overlap="intersect"`` builds the tubes
separately and intersects them (naive tree): the root flag becomes UNKNOWN — no guarantee.

Disjunctions. A ∨ of temporal formulas at the top level (possibly under the top-level ∧) is
expanded into branches by distributing ∧ over it (at most ``max_branches``); each branch is a
conjunction of the fragment above and gets its own tree, the root set is the union of the branch
roots (exact for the deterministic Σ′; an inner approximation for the robust Σ, where a feedback
policy could postpone the choice), and the online synthesis commits at k = 0 to the branch whose
root z₀ lies deepest in (:class:`DisjunctionPlan`).

Anything else (F/G/U of temporal formulas other than F G, ∨ under a temporal operator, Release,
unbounded F/U) is refused with :class:`~hierstl.ttlt.atoms.UnsupportedFormulaError` naming the
subformula.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hierstl.sets import (
    Approximation,
    Ball,
    Polytope,
    PolytopeUnion,
    Predecessor,
    combine,
)
from hierstl.stl import (
    Always,
    And,
    Atom,
    Eventually,
    Formula,
    Or,
    Release,
    TrueFormula,
    Until,
    format_formula,
    to_pnf,
)
from hierstl.systems import AffineDynamics

from .atoms import LeafSet, UnsupportedFormulaError, is_state_formula, lift, state_formula_set
from .tree import EMPTY, TTLT, Operator, OperatorKind, Tube

__all__ = [
    "MAX_BRANCHES",
    "BackwardModel",
    "DisjunctionPlan",
    "OverlapError",
    "Plan",
    "TaskPlan",
    "UnsupportedFormulaError",
    "construct",
    "construct_abstract",
    "construct_concrete",
    "default_domain",
    "explain_unsatisfiable",
]

SetLike = PolytopeUnion


#: Default of ``construct(max_branches=...)``: most branches (disjuncts × completion orders).
MAX_BRANCHES = 24


class OverlapError(UnsupportedFormulaError):
    """Two reach tasks of a conjunction constrain the state at overlapping steps."""


# ---------------------------------------------------------------------------------------------
# the model the construction needs
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BackwardModel:
    """The data of backward reachability: x⁺ = A x + B u + E w + c + p(x), y = C x.

    Parameters
    ----------
    A, B, C, E, c
        Matrices (E, c optional; C default identity).
    U
        Input set (Polytope or Ball).
    W
        Disturbance set or ``None`` (deterministic).
    nonlinearity_bound
        Polytope containing p(x) for every x, or ``None``.
    sampling_period
        τ_{k+1} − τ_k (windows are converted to steps with it).
    kind
        ``"abstract"`` or ``"concrete"`` (for display and the guarantee text).
    """

    A: Any
    B: Any
    U: Polytope | Ball
    W: Polytope | Ball | None = None
    E: Any = None
    c: Any = None
    C: Any = None
    nonlinearity_bound: Polytope | None = None
    sampling_period: float = 1.0
    kind: str = "abstract"

    def __post_init__(self) -> None:
        try:
            dyn = AffineDynamics(self.A, self.B, self.E, self.c, self.C)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"BackwardModel: {exc}") from None
        A, B, C, c = dyn.A, dyn.B, dyn.C, dyn.c  # validated once, in hierstl.systems
        E = None if self.E is None else np.array(dyn.E)
        period = float(self.sampling_period)
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"BackwardModel: sampling_period must be > 0, got {period}")
        if self.kind not in ("abstract", "concrete"):
            raise ValueError("BackwardModel: kind must be 'abstract' or 'concrete'")
        if self.U.dim != B.shape[1]:
            raise ValueError(f"BackwardModel: U has dimension {self.U.dim}, B has {B.shape[1]} "
                             "columns")
        for name, val in (("A", A), ("B", B), ("C", C), ("c", c), ("E", E)):
            if val is not None:
                val.setflags(write=False)
            object.__setattr__(self, name, val)
        object.__setattr__(self, "sampling_period", period)

    @property
    def n_x(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def n_u(self) -> int:
        """Input dimension."""
        return self.B.shape[1]

    @property
    def n_y(self) -> int:
        """Output dimension."""
        return self.C.shape[0]

    @property
    def robust(self) -> bool:
        """Whether a disturbance or nonlinearity enters the predecessor."""
        return self.W is not None or self.nonlinearity_bound is not None

    @classmethod
    def from_abstract(cls, abstract: Any) -> BackwardModel:
        """From :class:`hierstl.systems.AbstractSystem` (needs its ``affine`` dynamics)."""
        dyn = getattr(abstract, "affine", None)
        if dyn is None:
            raise TypeError(
                "construct: the abstract system has no affine dynamics (AbstractSystem."
                "from_affine); the set-based construction needs z⁺ = A z + B v + c"
            )
        if dyn.nonlinearity is not None:
            raise TypeError("construct: an abstract system must be deterministic and affine")
        period = _uniform_period(abstract.sampling_period)
        return cls(dyn.A, dyn.B, abstract.V, None, None, dyn.c, dyn.C, None, period, "abstract")

    @classmethod
    def from_concrete(cls, concrete: Any) -> BackwardModel:
        """From :class:`hierstl.systems.ConcreteSystem` (affine part; p(x) as disturbance)."""
        dyn = getattr(concrete, "affine", None)
        if dyn is None:
            raise TypeError(
                "construct: the concrete system has no affine dynamics (ConcreteSystem."
                "from_affine); the set-based construction needs x⁺ = A x + B u + E w + c + p(x)"
            )
        bound = dyn.nonlinearity_bound
        if bound is not None and not isinstance(bound, Polytope):
            raise TypeError("construct: the nonlinearity bound must be a Polytope")
        period = _uniform_period(concrete.sampling_period)
        return cls(dyn.A, dyn.B, concrete.U, concrete.W, dyn.E, dyn.c, dyn.C, bound, period,
                   "concrete")


def _uniform_period(sampling: Any) -> float:
    if np.ndim(sampling) == 0:
        return float(sampling)
    t = np.asarray(sampling, float)
    d = np.diff(t)
    if d.size == 0 or np.max(np.abs(d - d[0])) > 1e-9 * abs(d[0]):
        raise ValueError("construct: the tTLT construction needs uniform sampling (τ_k = τ·k)")
    return float(d[0])


# ---------------------------------------------------------------------------------------------
# plan: what the online synthesis reads
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class TaskPlan:
    """One reach task of the sequenced conjunction (see module docstring).

    ``tube.at(t)`` (absolute t ≤ ``window[1]``): states at t from which this task and all later
    ones (with every state constraint) are satisfiable, the task not yet satisfied.
    ``accept[t − a]``: states at t ∈ [a, b] at which the task may be satisfied (F, U) or its
    inner G activated (F G) so that the rest stays satisfiable. ``inner``: the activated G tube
    (relative steps, one sequence per activation step).
    """

    kind: str
    label: str
    window: tuple[int, int]
    inner_window: tuple[int, int] | None
    tube: Tube
    accept: tuple[Any, ...]
    inner: Tube | None
    leaf: Any
    leaf_output: Any
    formula: Formula = field(repr=False)

    @property
    def span(self) -> tuple[int, int]:
        """Steps at which the task constrains the state."""
        return _span(self.kind, self.window, self.inner_window)

    @property
    def completion_bound(self) -> int:
        """Last step at which the task can be completed."""
        return self.span[1]


@dataclass(frozen=True, eq=False)
class Plan:
    """Compiled tTLT data for :mod:`hierstl.ttlt.online`.

    ``tasks`` in execution order; ``safety``: the safety tube E (absolute steps 0…T) and
    ``tail`` (the set for every step after T: C, or ``None`` for the whole space).
    """

    tasks: tuple[TaskPlan, ...]
    safety: Tube
    tail: Any
    model: BackwardModel
    domain: Polytope | None
    naive: bool = False

    def safety_at(self, t: int) -> Any:
        """E_t (the tail after the stored range)."""
        if t > self.safety.steps[-1]:
            return self.tail
        return self.safety.at(t)


def _span(kind: str, window: tuple[int, int], inner: tuple[int, int] | None) -> tuple[int, int]:
    a, b = window
    if kind == "F":
        return a, b
    if kind == "FG":
        assert inner is not None
        return a + inner[0], b + inner[1]
    return 0, b  # U


# ---------------------------------------------------------------------------------------------
# the builder
# ---------------------------------------------------------------------------------------------


def _text(f: Formula) -> str:
    return format_formula(f)


class _Builder:
    """Set operations with memoization by object identity (no rebuild of equal inputs)."""

    def __init__(self, model: BackwardModel, ball_facets: int) -> None:
        self.model = model
        self.n = model.n_x
        self.pre_op = Predecessor(
            model.A, model.B, model.U, model.W, model.E, model.c, model.nonlinearity_bound,
            ball_facets,
        )
        self.empty = PolytopeUnion((), self.n)
        self._pre: dict[int, tuple[Any, Any]] = {}
        self._int: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self.flags: list[Approximation] = [self.pre_op.approximation]
        if model.robust:
            # Pre of a nonconvex union under disturbance is taken piecewise/inner
            self.flags.append(Approximation.INNER)
        self.n_pre = 0
        self.n_equal_checks = 0

    @staticmethod
    def wrap(s: Any) -> Any:
        """Input conversion (identity: this builder works on set-layer objects)."""
        return s

    @staticmethod
    def out(s: Any) -> Any:
        """Output conversion (identity)."""
        return s

    @staticmethod
    def prune(u: PolytopeUnion) -> PolytopeUnion:
        """Drop empty pieces and pieces contained in another piece (same point set)."""
        ps = [p for p in u.pieces if not p.is_empty()]
        if len(ps) <= 1:
            return u if len(ps) == len(u.pieces) else PolytopeUnion(tuple(ps), u.dim,
                                                                      u.approximation)
        kept: list[Polytope] = []
        for i, p in enumerate(ps):
            if any(p.is_subset(q) for q in kept):
                continue
            if any(p.is_subset(q) for q in ps[i + 1:]):
                continue
            kept.append(p)
        return PolytopeUnion(tuple(kept), u.dim, u.approximation)

    @staticmethod
    def as_union(s: Any, n: int) -> PolytopeUnion:
        if isinstance(s, Polytope):
            return PolytopeUnion((s,) if not s.is_empty() else (), n, s.approximation)
        return s

    def pre(self, Z: Any) -> Any:
        if Z is None:
            return None  # every state has an input keeping it in ℝⁿ
        hit = self._pre.get(id(Z))
        if hit is not None and hit[0] is Z:
            return hit[1]
        if Z.is_empty():
            R = self.empty
        else:
            self.n_pre += 1
            # piecewise for unions under disturbance: ⋃ Pre(P_i) (inner), the same rule the
            # online synthesis uses, so that U(x, k) is nonempty wherever the tube says so
            R = self.as_union(self.pre_op(Z, union_method="pieces"), self.n)
            if len(R.pieces) > 1:
                R = R.simplify()
        self._pre[id(Z)] = (Z, R)
        return R

    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z) (``None``: the whole space)."""
        return self.inter(X, self.pre(Z))

    def step(self, X: Any, Z: Any, acc: Any = None, union: bool = False) -> tuple[Any, bool]:
        """One backward step of every recursion: cand = X ∩ Pre(Z), ∪ acc if ``union``;
        (Z, True) if cand equals Z (fixed point: the earlier object is reused), else
        (cand, False)."""
        cand = self.pre_inter(X, Z)
        if union:
            cand = self.union(acc, cand)
        if Z is not None and self.same(cand, Z):
            return Z, True
        return cand, False

    def inter(self, a: Any, b: Any) -> Any:
        if a is None:
            return b
        if b is None or a is b:
            return a
        key = (id(a), id(b))
        hit = self._int.get(key)
        if hit is not None and hit[0] is a and hit[1] is b:
            return hit[2]
        if a.is_empty() or b.is_empty():
            r = self.empty
        else:
            r = self.as_union(a.intersect(b), self.n)
            if len(r.pieces) > 1:
                r = r.simplify()
        self._int[key] = (a, b, r)
        return r

    def union(self, a: Any, b: Any) -> Any:
        if a is None or b is None:
            return None
        if a.is_empty():
            return b
        if b.is_empty():
            return a
        return PolytopeUnion.of((a, b), self.n).simplify()

    def same(self, a: Any, b: Any) -> bool:
        if a is b:
            return True
        if a is None or b is None:
            return False
        self.n_equal_checks += 1
        ea, eb = a.is_empty(), b.is_empty()
        if ea or eb:
            return ea and eb
        return self.covers(a, b) and self.covers(b, a)

    @staticmethod
    def covers(a: PolytopeUnion, b: PolytopeUnion) -> bool:
        """Sufficient test for b ⊆ a: every piece of b lies in one piece of a.

        Used only to detect fixed points (then the earlier object is reused): a False answer
        for equal sets costs time, never correctness.
        """
        return all(any(p.is_subset(q) for q in a.pieces) for p in b.pieces)


# ---------------------------------------------------------------------------------------------
# formula analysis
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _StateConstraint:
    formula: Formula
    window: tuple[int, float]  # steps, hi may be inf
    leaf: LeafSet
    state_set: Any  # lifted


@dataclass(frozen=True)
class _Task:
    kind: str
    formula: Formula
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
            f"subformula {_text(who)}: the window {interval} selects no sample at sampling "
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


def default_domain(formula: Formula, n_y: int, ball_facets: int = 64) -> Polytope | None:
    """Bounded output-space polytope implied by the formula, for complements of regions.

    The intersection of the bounded *non-negated* region/affine atoms of the top-level
    conjuncts G_[0,∞) ψ (ψ a conjunction of atoms) — e.g. X^ε in Section V. ``None`` if there
    is none or it is unbounded.
    """
    f = formula if formula.is_pnf else to_pnf(formula)
    dom: Polytope | None = None
    for c in _conjuncts(f):
        if not (isinstance(c, Always) and c.interval.a == 0 and not c.interval.bounded):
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
    if dom is None or dom.is_empty() or not dom.is_bounded():
        return None
    return dom


class _Analysis:
    def __init__(self, formula: Formula, model: BackwardModel, domain: Polytope | None,
                 ball_facets: int) -> None:
        self.model = model
        self.period = model.sampling_period
        self.domain = domain
        self.ball_facets = ball_facets
        self.state_constraints: list[_StateConstraint] = []
        self.tasks: list[_Task] = []
        self.notes: list[str] = []
        self.flags: list[Approximation] = []
        self._leaf_sets: dict[int, tuple[Formula, LeafSet]] = {}
        for c in _conjuncts(formula):
            self._classify(c)

    def leaf_set(self, f: Formula) -> LeafSet:
        """:func:`state_formula_set` of ``f``, computed once per subformula object."""
        hit = self._leaf_sets.get(id(f))
        if hit is not None and hit[0] is f:
            return hit[1]
        ls = state_formula_set(f, self.model.n_y, self.domain, self.ball_facets)
        self._leaf_sets[id(f)] = (f, ls)
        return ls

    def leaf(self, f: Formula) -> LeafSet:
        ls = self.leaf_set(f)
        self.notes.extend(n for n in ls.notes if n not in self.notes)
        self.flags.append(ls.approximation)
        return ls

    def lifted(self, ls: LeafSet) -> Any:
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
                f"subformula {_text(f)}: Release (from negated until) is outside the "
                "implemented fragment"
            )
        if isinstance(f, Or):  # guard: construct distributes top-level ∨ into branches first
            raise UnsupportedFormulaError(
                f"subformula {_text(f)}: a disjunction of temporal formulas inside a branch is "
                "outside the implemented fragment"
            )
        if isinstance(f, Always):
            if not is_state_formula(f.child):
                raise UnsupportedFormulaError(
                    f"subformula {_text(f)}: G over a temporal formula is outside the "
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
                    f"subformula {_text(f)}: unbounded F is outside the implemented fragment"
                )
            ch = f.child
            if is_state_formula(ch):
                self.tasks.append(_Task("F", f, (lo, int(hi)), None, self.leaf(ch), None, ch,
                                        None))
                return
            if isinstance(ch, Always) and is_state_formula(ch.child):
                c, d = _steps(ch.interval, self.period, ch)
                if not math.isfinite(d):
                    raise UnsupportedFormulaError(
                        f"subformula {_text(f)}: F of an unbounded G is outside the "
                        "implemented fragment"
                    )
                self.tasks.append(_Task("FG", f, (lo, int(hi)), (c, int(d)),
                                        self.leaf(ch.child), None, ch.child, None))
                return
            raise UnsupportedFormulaError(
                f"subformula {_text(f)}: F over {type(ch).__name__} is outside the implemented "
                "fragment (F over a state formula or over G of a state formula)"
            )
        if isinstance(f, Until):
            if not (is_state_formula(f.left) and is_state_formula(f.right)):
                raise UnsupportedFormulaError(
                    f"subformula {_text(f)}: U with temporal operands is outside the "
                    "implemented fragment"
                )
            lo, hi = _steps(f.interval, self.period, f)
            if not math.isfinite(hi):
                raise UnsupportedFormulaError(
                    f"subformula {_text(f)}: unbounded U is outside the implemented fragment"
                )
            self.tasks.append(_Task("U", f, (lo, int(hi)), None, self.leaf(f.right),
                                    self.leaf(f.left), f.right, f.left))
            return
        raise UnsupportedFormulaError(
            f"subformula {_text(f)} ({type(f).__name__}) is outside the implemented fragment"
        )


# ---------------------------------------------------------------------------------------------
# construction
# ---------------------------------------------------------------------------------------------


def _atoms(f: Formula) -> list[Atom]:
    if isinstance(f, Atom):
        return [f]
    return [a for c in getattr(f, "children", ()) for a in _atoms(c)]


def _check_bounded_leaves(an: _Analysis, domain: Polytope | None) -> None:
    """The planar engine needs bounded leaf sets: name the atom whose set is unbounded."""
    leaves = [(sc.formula if is_state_formula(sc.formula) else sc.formula.child, sc.state_set)
              for sc in an.state_constraints]
    for t in an.tasks:
        leaves.append((t.leaf_formula, an.lifted(t.leaf)))
        if t.left is not None:
            leaves.append((t.left_formula, an.lifted(t.left)))
    for leaf_formula, s in leaves:
        if s is None or all(p.is_empty() or p.is_bounded() for p in s.pieces):
            continue
        culprits = [a for a in _atoms(leaf_formula)
                    if not _bounded(an.leaf_set(a).set)] or [leaf_formula]
        where = "" if domain is None else " even within the given domain"
        raise ValueError(
            f"construct: the set of {', '.join(f'atom {_text(a)}' for a in culprits)} (in "
            f"{_text(leaf_formula)}) is unbounded{where}; pass a bounded output-space polytope "
            "as the domain argument (construct(..., domain=...)), or engine='sets'"
        )


def _bounded(s: Any) -> bool:
    return s is not None and all(p.is_empty() or p.is_bounded() for p in s.pieces)


def construct(
    model: BackwardModel,
    formula: Formula,
    *,
    domain: Polytope | None = None,
    ball_facets: int = 64,
    overlap: str = "orders",
    invariant_max_iter: int = 500,
    engine: str = "auto",
    max_branches: int = MAX_BRANCHES,
) -> TTLT:
    """Build the tTLT of ``formula`` for ``model`` (see the module docstring).

    Parameters
    ----------
    model
        Backward-reachability data (:meth:`BackwardModel.from_abstract` /
        :meth:`BackwardModel.from_concrete`).
    formula
        STL formula (converted to PNF); for the hierarchical approach pass φ^ε.
    domain
        Bounded output-space polytope for complements (default: :func:`default_domain`).
    ball_facets
        Facets of the polygons replacing norm balls (inputs, disturbances, predicates).
    overlap
        What to do with reach tasks whose spans overlap. ``"orders"`` (default): one branch per
        order in which they can be completed (sequenced construction for each order), the root
        the union — exact for F tasks, an inner approximation (sound) when an F G task is among
        them; U tasks and more than ``max_branches`` orders raise :class:`OverlapError`.
        ``"refuse"``: raise :class:`OverlapError`. ``"intersect"``: build them separately and
        intersect (no guarantee; flagged UNKNOWN).
    invariant_max_iter
        Iteration cap of the maximal controlled invariant set of G_[a,∞) conjuncts.
    engine
        ``"sets"``: every operation through :mod:`hierstl.sets`. ``"planar"``: the private fast
        engine for deterministic 2-D models with invertible A and polytopic U
        (:mod:`hierstl.ttlt._planar_engine`; same operations on raw arrays, tested against
        ``"sets"``). ``"auto"`` (default): planar when applicable.
    max_branches
        Most branches the tree may have (disjuncts of a top-level ∨ times completion orders of
        overlapping tasks); each branch is one sequenced construction.

    Returns
    -------
    TTLT
        The tree, its guarantee and the plan for online synthesis.

    Raises
    ------
    UnsupportedFormulaError
        Formulas outside the fragment, naming the subformula.
    OverlapError
        Overlapping reach tasks that cannot be ordered (``overlap="orders"``: a U task among
        them, or too many orders) or any overlap (``overlap="refuse"``).
    """
    if not isinstance(formula, Formula):
        raise TypeError(f"construct: formula must be an STL Formula, got {type(formula).__name__}")
    if overlap not in ("orders", "refuse", "intersect"):
        raise ValueError("construct: overlap must be 'orders', 'refuse' or 'intersect', got "
                         f"{overlap!r}")
    min_facets = max(3, 2 * model.n_y, 2 * model.n_u)
    if (isinstance(ball_facets, bool) or not isinstance(ball_facets, int | np.integer)
            or ball_facets < min_facets):
        raise ValueError(f"construct: argument ball_facets must be an integer >= {min_facets} "
                         f"(facets of the polygons replacing norm balls), got {ball_facets!r}")
    ball_facets = int(ball_facets)
    f = formula if formula.is_pnf else to_pnf(formula)
    if domain is not None and (not isinstance(domain, Polytope) or domain.dim != model.n_y):
        raise ValueError(f"construct: domain must be a Polytope of dimension n_y = {model.n_y}")
    if engine not in ("auto", "sets", "planar"):
        raise ValueError(f"construct: engine must be 'auto', 'sets' or 'planar', got {engine!r}")
    if isinstance(max_branches, bool) or not isinstance(max_branches, int | np.integer) \
            or max_branches < 1:
        raise ValueError(f"construct: max_branches must be an integer >= 1, got {max_branches!r}")
    limit = int(max_branches)
    branches = _disjunctive_branches(f, limit)
    if len(branches) == 1:
        return _construct_conjunction(model, f, domain, ball_facets, overlap, invariant_max_iter,
                                      engine, limit)
    trees = [_construct_conjunction(model, b, domain, ball_facets, overlap, invariant_max_iter,
                                    engine, limit) for b in branches]
    return _disjunction_tree(model, f, trees, limit=limit)


def _construct_conjunction(model: BackwardModel, f: Formula, domain: Polytope | None,
                           ball_facets: int, overlap: str, invariant_max_iter: int,
                           engine: str, limit: int = MAX_BRANCHES,
                           order: tuple[int, ...] | None = None,
                           shared: tuple[Any, Any, Any] | None = None) -> TTLT:
    """The tree of one conjunction of the fragment (module docstring); ``f`` in PNF.

    ``order``: indices into the analysed reach tasks fixing the order in which they are
    completed (a branch of ``overlap="orders"``); default: by span, which must be disjoint.
    ``shared``: (domain, analysis, builder) of the caller, reused by the order branches of one
    conjunction (same formula, so the builder's memos serve every branch: the safety tube and
    the invariant set are computed once).
    """
    bd: Any
    if shared is not None:
        domain, an, bd = shared
    else:
        if domain is None:
            domain = default_domain(f, model.n_y, ball_facets)
        planar_ok = (model.n_x == 2 and not model.robust and isinstance(model.U, Polytope)
                     and abs(float(np.linalg.det(model.A))) > 1e-12)
        if engine == "planar" and not planar_ok:
            raise ValueError("construct: the planar engine needs a deterministic 2-D model with "
                             "invertible A and a polytopic input set")
        an = _Analysis(f, model, domain, ball_facets)
        if planar_ok and engine != "sets":
            _check_bounded_leaves(an, domain)
            from ._planar_engine import PlanarEngine

            bd = PlanarEngine(model)
        else:
            bd = _Builder(model, ball_facets)

    # order and check the reach tasks
    naive = False
    if order is not None:
        tasks = [an.tasks[i] for i in order]
    else:
        tasks = sorted(an.tasks, key=lambda t: _span(t.kind, t.window, t.inner_window))
        ordered = _completion_orders(an.tasks, limit) if overlap == "orders" else None
        if ordered is not None:
            orders, exact = ordered
            trees = [_construct_conjunction(model, f, domain, ball_facets, overlap,
                                            invariant_max_iter, engine, limit, o,
                                            (domain, an, bd)) for o in orders]
            labels = [" → ".join(_text(an.tasks[i].formula) for i in o) for o in orders]
            return _disjunction_tree(model, f, trees, labels, "orders", exact, limit)
        for t1, t2 in zip(tasks, tasks[1:], strict=False):
            s1 = _span(t1.kind, t1.window, t1.inner_window)
            s2 = _span(t2.kind, t2.window, t2.inner_window)
            if s1[1] >= s2[0]:
                if overlap != "intersect":
                    raise OverlapError(
                        f"reach tasks {_text(t1.formula)} (steps {s1[0]}…{s1[1]}) and "
                        f"{_text(t2.formula)} (steps {s2[0]}…{s2[1]}) overlap in time; the "
                        "sequenced (leak-free) construction needs disjoint spans or, with "
                        "overlap='orders' (default), tasks it can order. Pass "
                        "overlap='intersect' for the naive intersection (no guarantee)."
                    )
                naive = True

    # ---- state constraints over absolute time ---------------------------------------------
    ends = [0]
    for t in tasks:
        ends.append(_span(t.kind, t.window, t.inner_window)[1])
    inf_constraints = []
    for sc in an.state_constraints:
        lo, hi = sc.window
        if math.isfinite(hi):
            ends.append(int(hi))
        else:
            ends.append(lo)
            inf_constraints.append(sc)
    T = max(ends)

    tail: Any = None
    inv_note = None
    if inf_constraints:
        S: Any = None
        for sc in inf_constraints:
            S = bd.inter(S, bd.wrap(sc.state_set))
        if S is None:
            tail = None
        else:
            if S.is_empty():
                tail = bd.empty
            else:
                # Z ← S ∩ Pre(Z) from Z = S with the same (piecewise) Pre as every other
                # recursion, so that the online synthesis finds inputs wherever C says so
                Z = S
                iters, converged = 0, False
                while iters < invariant_max_iter and not converged:
                    iters += 1
                    Z, converged = bd.step(S, Z)
                if not converged:
                    raise RuntimeError(
                        "the maximal controlled invariant set of "
                        + " ∧ ".join(_text(sc.formula) for sc in inf_constraints)
                        + f" did not converge in {invariant_max_iter} iterations "
                        "(raise invariant_max_iter, or the set shrinks forever)"
                    )
                tail = Z  # Z ⊆ S ∩ Pre(Z): controlled invariant; maximal for an exact Pre
                flag_c = combine(bd.flags)
                inv_note = (f"G_[a,∞) conjuncts: maximal controlled invariant set after {iters} "
                            f"iteration(s), {len(tail.pieces)} piece(s), {flag_c.name}")

    def constraint_key(t: int) -> tuple:
        keys = []
        for j, sc in enumerate(an.state_constraints):
            lo, hi = sc.window
            if lo <= t <= hi:
                keys.append(j)
        return tuple(keys)

    safe_cache: dict[tuple, Any] = {}

    def safe_at(t: int) -> Any:
        key = constraint_key(t)
        inf_all = bool(inf_constraints) and all(
            t >= sc.window[0] for sc in inf_constraints)
        key2 = (key, inf_all)
        if key2 in safe_cache:
            return safe_cache[key2]
        s: Any = tail if inf_all else None
        for j in key:
            sc = an.state_constraints[j]
            if inf_all and not math.isfinite(sc.window[1]):
                continue  # already in C
            s = bd.inter(s, bd.wrap(sc.state_set))
        safe_cache[key2] = s
        return s

    safe = [safe_at(t) for t in range(T + 1)]

    def safe_t(t: int) -> Any:
        return safe[t] if t <= T else tail

    # ---- safety tube E_t = Safe_t ∩ Pre(E_{t+1}), E_{T+1} = tail ------------------------------
    E: list[Any] = [None] * (T + 1)
    nxt = tail
    for t in range(T, -1, -1):
        prev_same = t < T and safe[t] is safe[t + 1] and E[t + 1] is (E[t + 2] if t + 2 <= T
                                                                      else tail)
        if prev_same:
            E[t] = E[t + 1]
        elif safe[t] is tail and nxt is tail and tail is not None:
            E[t] = tail  # C ⊆ Pre(C) (controlled invariant)
        else:
            E[t] = bd.step(safe[t], nxt)[0]
        nxt = E[t]

    def safety_end(t: int) -> Any:
        return E[t] if t <= T else tail

    # ---- reach tasks, last to first ----------------------------------------------------------
    task_plans: list[TaskPlan] = []
    task_Z: list[list[Any]] = []
    end_fn = safety_end
    for task in reversed(tasks):
        if naive:
            end_fn = safety_end
        plan, Zeng = _build_task(task, an, bd, safe_t, end_fn)
        task_plans.append(plan)
        task_Z.append(Zeng)
        # the tube of this task is the end condition of the previous one (empty after its
        # window: in a completion order of overlapping tasks the previous one may end later)
        end_fn = _after_window(Zeng, bd.empty)
    task_plans.reverse()
    task_Z.reverse()

    # ---- root tube ------------------------------------------------------------------------
    if not task_plans:
        root_sets = tuple(bd.out(e) for e in E)
    elif not naive:
        root_sets = task_plans[0].tube.sets
    else:
        b0 = min(p.window[1] for p in task_plans)
        rs = []
        for t in range(b0 + 1):
            s = E[t]
            for Zi in task_Z:
                s = bd.inter(s, Zi[t])
            rs.append(bd.out(s))
        root_sets = tuple(rs)
    if getattr(bd, "dropped_degenerate", 0):
        bd.flags.append(Approximation.INNER)
        note = (f"planar engine: {bd.dropped_degenerate} piece(s) without interior dropped "
                "(measure zero; flag INNER)")
        if note not in an.notes:  # (order branches share the analysis)
            an.notes.append(note)

    flag = combine(combine(an.flags), combine(bd.flags))
    if naive:
        flag = Approximation.UNKNOWN
    safety_tube = Tube(
        "safety", tuple(bd.out(e) for e in E), flag,
        meaning="states satisfying every state constraint from k on (E_k = Safe_k ∩ Pre(E_{k+1}))",
    )
    plan = Plan(tuple(task_plans), safety_tube, bd.out(tail), model, domain, naive)

    children = _conjunct_tubes(an, bd, tail, task_plans, flag)
    if len(children) == 1 and not task_plans:
        root_child = children[0].child
    else:
        root_child = Operator(OperatorKind.AND, tuple(children))
    root = Tube(
        _text(f), tuple(root_sets), flag, root_child,
        meaning="states at k from which the whole formula (no task satisfied yet) is "
        "satisfiable",
        formula=f,
    )
    notes = list(an.notes)
    if inv_note:
        notes.append(inv_note)
    notes.append(f"{bd.n_pre} predecessor computations, {bd.n_equal_checks} set-equality checks")
    tree = TTLT(root, model.kind, _guarantee(model, flag, naive), model.sampling_period,
                len(root_sets) - 1, plan, tuple(notes), f)
    if _set_empty(root.at(0)):
        tree = replace(tree, notes=(*tree.notes, "empty satisfiable set: "
                                    + explain_unsatisfiable(tree)))
    return tree


def _overlap_clusters(tasks: list[_Task]) -> list[list[int]]:
    """Indices of the tasks grouped into clusters of (transitively) overlapping spans, in span
    order."""
    idx = sorted(range(len(tasks)), key=lambda i: _span(tasks[i].kind, tasks[i].window,
                                                         tasks[i].inner_window))
    clusters: list[list[int]] = []
    end = -1
    for i in idx:
        a, b = _span(tasks[i].kind, tasks[i].window, tasks[i].inner_window)
        if clusters and a <= end:
            clusters[-1].append(i)
            end = max(end, b)
        else:
            clusters.append([i])
            end = b
    return clusters


def _completion_orders(tasks: list[_Task],
                       limit: int) -> tuple[list[tuple[int, ...]], bool] | None:
    """Every order in which overlapping tasks may be completed, and whether the union over the
    orders is exact (only F tasks overlap); ``None`` when the spans are disjoint.

    Tasks of different clusters keep their span order; inside a cluster every permutation is a
    branch. A U task cannot be ordered after another (its left operand must hold from step 0),
    so a cluster with one refuses, as do more than ``limit`` orders.
    """
    clusters = _overlap_clusters(tasks)
    if all(len(c) == 1 for c in clusters):
        return None
    count = 1
    for c in clusters:
        if len(c) > 1:
            until = [tasks[i] for i in c if tasks[i].kind == "U"]
            if until:
                others = ", ".join(_text(tasks[i].formula) for i in c if tasks[i] is not until[0])
                raise OverlapError(
                    f"reach task {_text(until[0].formula)} (an until: its left operand must hold "
                    f"from step 0) overlaps in time with {others}; the tasks cannot be ordered. "
                    "Pass overlap='intersect' for the naive intersection (no guarantee).")
            count *= math.factorial(len(c))
    if count > limit:
        names = "; ".join(", ".join(_text(tasks[i].formula) for i in c)
                          for c in clusters if len(c) > 1)
        raise OverlapError(
            f"overlapping reach tasks ({names}) can be completed in {count} orders, more than "
            f"max_branches = {limit}; raise max_branches, split the specification or pass "
            "overlap='intersect'")
    orders: list[tuple[int, ...]] = [()]
    for c in clusters:
        orders = [(*o, *p) for o in orders for p in itertools.permutations(c)]
    exact = all(tasks[i].kind == "F" for c in clusters if len(c) > 1 for i in c)
    return orders, exact




def _disjunctive_branches(f: Formula, limit: int = MAX_BRANCHES) -> list[Formula]:
    """The conjunctions whose disjunction is ``f`` (PNF): ∧ distributed over every ∨ of
    temporal formulas at the top level (the ∨ of state formulas stays a set union). One item
    when there is no such ∨."""
    if isinstance(f, Or) and not is_state_formula(f):
        out = [b for c in f.children for b in _disjunctive_branches(c, limit)]
    elif isinstance(f, And):
        out = [f]
        parts = [_disjunctive_branches(c, limit) for c in f.children]
        if any(len(p) > 1 for p in parts):
            combos: list[tuple[Formula, ...]] = [()]
            for p in parts:
                if len(combos) * len(p) > limit:
                    raise UnsupportedFormulaError(
                        f"subformula {_text(f)}: distributing ∧ over the ∨ of temporal formulas "
                        f"gives more than max_branches = {limit} branches; raise max_branches "
                        "or split the specification")
                combos = [(*a, b) for a in combos for b in p]
            out = [And(c) if len(c) > 1 else c[0] for c in combos]
    else:
        out = [f]
    if len(out) > limit:
        raise UnsupportedFormulaError(
            f"subformula {_text(f)}: a disjunction of more than max_branches = {limit} "
            "temporal formulas; raise max_branches or split the specification")
    return out


@dataclass(frozen=True, eq=False)
class DisjunctionPlan:
    """Compiled data of a disjunction φ₁ ∨ … ∨ φ_m of conjunctions: one tree per branch.

    The online synthesis commits at k = 0 to the branch whose root set z₀ lies deepest in and
    follows that branch's plan (:mod:`hierstl.ttlt.online`).
    """

    branches: tuple[TTLT, ...]
    model: BackwardModel
    kind: str = "disjunction"
    labels: tuple[str, ...] = ()

    @property
    def tasks(self) -> tuple[TaskPlan, ...]:
        """The reach tasks of every branch (for inspection; each branch keeps its own order)."""
        return tuple(t for b in self.branches for t in b.plan.tasks)


def _disjunction_tree(model: BackwardModel, f: Formula, trees: list[TTLT],
                      labels: list[str] | None = None, kind: str = "disjunction",
                      exact: bool = True, limit: int = MAX_BRANCHES) -> TTLT:
    """The tree of a disjunction of branch trees: root set = union of the branch roots.

    Exact for the deterministic Σ′ (a state admits an input sequence satisfying φ₁ ∨ φ₂ iff it
    admits one satisfying φ₁ or one satisfying φ₂); for the robust Σ an inner approximation (a
    feedback policy could postpone the choice of branch; committing at k = 0 cannot).
    ``kind="orders"``: the branches are completion orders of overlapping tasks (``exact``:
    whether every interleaving is an order, i.e. only F tasks overlap). Branch trees that are
    themselves disjunctions are spliced in (at most ``limit`` in all).
    """
    flag = combine([t.approximation for t in trees])
    if model.robust or not exact:
        flag = combine(flag, Approximation.INNER)
    labels = list(labels) if labels is not None else [t.root.label for t in trees]
    flat: list[TTLT] = []
    flat_labels: list[str] = []
    for t, lab in zip(trees, labels, strict=True):
        if isinstance(t.plan, DisjunctionPlan):
            flat.extend(t.plan.branches)
            flat_labels.extend(f"{lab}: {x}" for x in t.plan.labels)
        else:
            flat.append(t)
            flat_labels.append(lab)
    if len(flat) > limit:
        raise UnsupportedFormulaError(
            f"subformula {_text(f)}: {len(flat)} branches (disjuncts × orders of overlapping "
            f"tasks), more than max_branches = {limit}; raise max_branches or split the "
            "specification")
    trees, labels = flat, flat_labels
    horizon = max(t.horizon for t in trees)
    n = model.n_x
    sets: list[Any] = []
    for k in range(horizon + 1):
        parts = [t.root.at(k) for t in trees]
        parts = [p for p in parts if p is not EMPTY]  # beyond a branch's stored range
        if any(p is None for p in parts):
            sets.append(None)
            continue
        pieces = [q for p in parts for q in (p.pieces if isinstance(p, PolytopeUnion) else (p,))]
        k_flag = combine([p.approximation for p in parts]) if parts else Approximation.EXACT
        sets.append(PolytopeUnion(tuple(pieces), n, combine(k_flag, flag)))
    children = tuple(replace(t.root, label=lab) for t, lab in zip(trees, labels, strict=True))
    what_branches = ("completion orders of overlapping reach tasks" if kind == "orders" else
                     "branches (∧ distributed over the ∨ of temporal formulas)")
    root = Tube(_text(f), tuple(sets), flag, Operator(OperatorKind.OR, children),
                meaning=f"states at k from which one of the {what_branches} (none of its tasks "
                "satisfied yet) is satisfiable", formula=f)
    what = "exact" if flag is Approximation.EXACT else f"inner approximation, flag {flag.name}"
    why = ""
    if not exact:
        why = (" — an F G task overlaps another task, and completing the other one during the "
               "G window is an interleaving no order covers")
    guarantee = (f"{len(trees)} {what_branches}: the root set is the union of the branch roots "
                 f"({what}{why}); the online synthesis commits at k = 0 to the branch whose root "
                 "z0 lies deepest in. Branches: " + " | ".join(t.guarantee for t in trees))
    notes = [f"branch {i + 1}: {lab}" for i, lab in enumerate(labels)]
    for i, t in enumerate(trees):
        notes.extend(f"branch {i + 1}: {x}" for x in t.notes)
    tree = TTLT(root, model.kind, guarantee, model.sampling_period, horizon,
                DisjunctionPlan(tuple(trees), model, kind, tuple(labels)), tuple(notes), f)
    if _set_empty(root.at(0)):
        tree = replace(tree, notes=(*tree.notes, "empty satisfiable set: "
                                    + explain_unsatisfiable(tree)))
    return tree


def _after_window(Z: list[Any], empty: Any) -> Any:
    """t ↦ Z[t], and the empty set for t past the stored steps."""
    return lambda t: Z[t] if t < len(Z) else empty


def _guarantee(model: BackwardModel, flag: Approximation, naive: bool) -> str:
    if naive:
        return ("NONE: overlapping reach tasks were intersected naively (the root may contain "
                "states from which the conjunction is not satisfiable)")
    if model.kind == "abstract" and not model.robust:
        what = "deterministic Σ′"
    else:
        what = "robust (∀w ∈ W) on Σ"
    if flag is Approximation.EXACT:
        return (f"{what}: exact satisfiable set for the implemented fragment (sequenced "
                "conjunction of reach tasks with disjoint spans plus state constraints)")
    return (f"{what}: inner approximation (sound) of the satisfiable set, flag {flag.name}; "
            "every root state admits a satisfying input sequence/policy")


def _build_task(task: _Task, an: _Analysis, bd: Any, safe_t: Any,
                end_fn: Any) -> tuple[TaskPlan, list[Any]]:
    a, b = task.window
    Y = bd.wrap(an.lifted(task.leaf))
    label = _text(task.formula)
    inner_tube = None
    if task.kind == "U":
        Y1 = bd.wrap(an.lifted(task.left))
        goal = bd.inter(Y1, Y)

        def restrict(t: int) -> Any:
            return bd.inter(Y1, safe_t(t))
    else:
        goal = Y

        def restrict(t: int) -> Any:
            return safe_t(t)

    accept: list[Any] = []
    if task.kind in ("F", "U"):
        for t in range(a, b + 1):
            accept.append(bd.inter(goal, end_fn(t)))
    else:  # FG
        c, d = task.inner_window
        memo: dict[tuple, tuple[Any, ...]] = {}
        by_act: list[tuple[int, tuple[Any, ...]]] = []
        for ta in range(a, b + 1):
            key = (id(end_fn(ta + d)),) + tuple(id(safe_t(ta + s)) for s in range(d + 1))
            hit = memo.get(key)
            if hit is None:
                W: list[Any] = [None] * (d + 1)
                W[d] = bd.inter(bd.inter(Y, safe_t(ta + d)), end_fn(ta + d))
                restr = [bd.inter(Y, safe_t(ta + s)) if s >= c else safe_t(ta + s)
                         for s in range(d + 1)]
                for s in range(d - 1, -1, -1):
                    if s + 2 <= d and W[s + 1] is W[s + 2] and restr[s] is restr[s + 1]:
                        W[s] = W[s + 1]  # same inputs as the step before: fixed point
                        continue
                    W[s] = bd.step(restr[s], W[s + 1])[0]
                memo[key] = (tuple(bd.out(w) for w in W), W[0])
            seq, w0 = memo[key]
            by_act.append((ta, seq))
            accept.append(w0)
        inner_label = _text(task.formula.child)
        leaf_tube = Tube(_text(task.leaf_formula), (bd.out(Y),), task.leaf.approximation, None,
                         constant=True, meaning="leaf set", formula=task.leaf_formula)
        inner_tube = Tube(
            inner_label, by_act[0][1], combine(combine(an.flags), combine(bd.flags)),
            Operator(OperatorKind.ALWAYS, (leaf_tube,), task.inner_window,
                     (task.formula.child.interval.a, task.formula.child.interval.b)),
            time_base="relative", by_activation=tuple(by_act),
            meaning="after activation at k_a: states at k_a + s from which the G and all later "
            "tasks are satisfiable", formula=task.formula.child,
        )

    Z: list[Any] = [None] * (b + 1)
    Z[b] = accept[b - a]
    for t in range(b - 1, -1, -1):
        acc = accept[t - a] if t >= a else "none"
        acc_next = accept[t + 1 - a] if t + 1 >= a else "none"
        z_after = Z[t + 2] if t + 2 <= b else "end"
        same_inputs = (
            t + 1 < b and Z[t + 1] is z_after and restrict(t) is restrict(t + 1)
            and acc is acc_next
        )
        if same_inputs:
            Z[t] = Z[t + 1]
            continue
        Z[t] = bd.step(restrict(t), Z[t + 1], acc, union=t >= a)[0]
    flag = combine(combine(an.flags), combine(bd.flags))
    tube = Tube(label, tuple(bd.out(z) for z in Z), flag, None, meaning="states at k from which "
                "this task and the later ones are satisfiable (task not yet satisfied)",
                formula=task.formula)
    leaf_out = task.leaf.set
    plan = TaskPlan(task.kind, label, (a, b), task.inner_window, tube,
                    tuple(bd.out(x) for x in accept), inner_tube, bd.out(Y), leaf_out,
                    task.formula)
    return plan, Z


def _state_tube(f: Formula, an: _Analysis) -> Tube:
    """Constant tube of a state formula, with ∧/∨ operator children down to the atoms."""
    ls = an.leaf_set(f)
    s = lift(ls.set, an.model.C)
    child = None
    if isinstance(f, And | Or) and len(f.children) > 1:
        kind = OperatorKind.AND if isinstance(f, And) else OperatorKind.OR
        child = Operator(kind, tuple(_state_tube(c, an) for c in f.children))
    return Tube(_text(f), (s,), ls.approximation, child, constant=True,
                meaning="states whose output satisfies the state formula", formula=f)


def _conjunct_tubes(an: _Analysis, bd: _Builder, tail: Any, plans: list[TaskPlan],
                    flag: Approximation) -> list[Tube]:
    out: list[Tube] = []
    for sc in an.state_constraints:
        f = sc.formula
        if isinstance(f, Always):
            lo, hi = sc.window
            leaf = _state_tube(f.child, an)
            op = Operator(OperatorKind.ALWAYS, (leaf,), (lo, None if not math.isfinite(hi)
                                                         else int(hi)),
                          (f.interval.a, f.interval.b))
            if not math.isfinite(hi) and lo == 0:
                sets, const = (bd.out(tail),), True
                meaning = "maximal controlled invariant subset of the leaf set"
            else:
                # the G recursion in isolation: Z_hi = Y, Z_t = Y ∩ Pre(Z_{t+1}) on the window
                Y = bd.wrap(sc.state_set)
                top = int(hi) if math.isfinite(hi) else lo
                Zs: list[Any] = [None] * (top + 1)
                Zs[top] = tail if not math.isfinite(hi) else Y
                for t in range(top - 1, -1, -1):
                    r = Y if t >= lo else None
                    Zs[t] = bd.pre_inter(r, Zs[t + 1])
                sets, const = tuple(bd.out(z) for z in Zs), False
                meaning = "states from which this G conjunct alone is satisfiable"
            out.append(Tube(_text(f), sets, flag, op, constant=const, meaning=meaning,
                            formula=f))
        else:
            out.append(_state_tube(f, an))
    for p in plans:
        f = p.formula
        if p.kind == "F":
            child = Operator(OperatorKind.EVENTUALLY, (_state_tube(f.child, an),), p.window,
                             (f.interval.a, f.interval.b))
        elif p.kind == "FG":
            child = Operator(OperatorKind.EVENTUALLY, (p.inner,), p.window,
                             (f.interval.a, f.interval.b))
        else:
            child = Operator(OperatorKind.UNTIL, (_state_tube(f.left, an),
                                                  _state_tube(f.right, an)), p.window,
                             (f.interval.a, f.interval.b))
        out.append(Tube(p.tube.label, p.tube.sets, p.tube.approximation, child,
                        meaning=p.tube.meaning, formula=f))
    return out


def construct_abstract(abstract: Any, formula_eps: Formula, **kw: Any) -> TTLT:
    """(a) Hierarchical approach: the tTLT of φ^ε on the deterministic abstract system Σ′."""
    return construct(BackwardModel.from_abstract(abstract), formula_eps, **kw)


def construct_concrete(concrete: Any, formula: Formula, **kw: Any) -> TTLT:
    """(b) Direct approach: the robust tTLT of φ on the concrete system Σ (p(x) as disturbance)."""
    return construct(BackwardModel.from_concrete(concrete), formula, **kw)


# ---------------------------------------------------------------------------------------------
# why is the root set empty (or why does it exclude z0)?
# ---------------------------------------------------------------------------------------------


def _set_empty(s: Any) -> bool:
    """Emptiness of a stored tube set (``None``: whole space; the ``EMPTY`` sentinel)."""
    if s is None:
        return False
    if s is EMPTY or isinstance(s, str):
        return True
    return bool(s.is_empty())


def _set_contains(s: Any, z: np.ndarray) -> bool:
    if s is None:
        return True
    if s is EMPTY or isinstance(s, str):
        return False
    return bool(np.all(s.contains(z)))


def _emptied_at(sets: tuple[Any, ...] | list[Any], first: int = 0) -> int | None:
    """First backward step from which the tube stays empty down to ``first``: the largest t with
    sets[s] empty for every s ≤ t (``None`` if sets[first] is not empty)."""
    t = None
    for s in range(first, len(sets)):
        if not _set_empty(sets[s]):
            break
        t = s
    return t


def _steps_text(a: int, b: int) -> str:
    return f"step {a}" if a == b else f"steps {a}…{b}"


def _explain_safety(plan: Plan, z0: np.ndarray | None, contains: Any) -> str:
    E = plan.safety.sets
    if z0 is None:
        t = _emptied_at(E)
        where = f"step {t}" if t is not None else "step 0"
        return (f"the state constraints (safety tube {plan.safety.label!r}: every G conjunct and "
                f"state conjunct) have no common controlled-invariant path: empty from {where} "
                f"backwards (k = {t if t is not None else 0} … 0)")
    return ("z0 violates the state constraints: z0 is outside the safety tube (every G conjunct "
            "and state conjunct) at step 0 (k = 0)")


def _explain_task(plan: Plan, i: int, contains: Any) -> str:
    """Why task i's tube is empty at step 0 (deepest culprit first)."""
    task = plan.tasks[i]
    a, b = task.window
    t_empty = _emptied_at(task.tube.sets)
    head = (f"subformula {task.label}: its tube (states from which it and the later tasks are "
            f"satisfiable) is empty from step {t_empty if t_empty is not None else 0} backwards")
    if _set_empty(task.leaf):
        return f"{head}: its target set {task.label} is empty"
    acc_empty = [_set_empty(x) for x in task.accept]
    if all(acc_empty):
        later = plan.tasks[i + 1].label if i + 1 < len(plan.tasks) else None
        if later is not None:
            nxt = plan.tasks[i + 1].tube
            ends = [nxt.at(t) for t in range(a, b + 1)]
            if all(_set_empty(s) for s in ends):
                return (_explain_task(plan, i + 1, contains)
                        + f" (so {task.label} is unsatisfiable too)")
            what = ("the initial set of its inner G tube" if task.kind == "FG"
                    else "its target set")
            return (f"{head}: {what} does not meet the tube of the later task {later} at any "
                    f"{_steps_text(a, b)} of its window — once {task.label} is satisfied, "
                    f"{later} can no longer be satisfied (at step {b}, k = {b})")
        ends = [plan.safety_at(t) for t in range(a, b + 1)]
        if all(_set_empty(s) for s in ends):
            return _explain_safety(plan, None, contains) + f" (so {task.label} is unsatisfiable)"
        return (f"{head}: its target set does not meet the safety tube (state constraints) at "
                f"any {_steps_text(a, b)} of its window (at step {b}, k = {b})")
    last = max(j for j, e in enumerate(acc_empty) if not e) + a
    return (f"{head}: it can be satisfied at step {last} but that set is not reachable under the "
            f"state constraints; it becomes empty at step {t_empty} (k = {t_empty})")


def explain_unsatisfiable(tree: TTLT, z0: Any = None, contains: Any = None) -> str:
    """Name the subformula whose tube became empty (or excludes ``z0``) first, and the step.

    Walks the plan of the sequenced conjunction (module docstring) from the root: the root set
    is the tube of the first reach task (or the safety tube E without tasks); a task's tube is
    empty when its accept sets (target ∩ tube of the next task, or ∩ E for the last task) are
    empty on its window — then the culprit is the pair (task, next task), or, when the next
    task's tube is itself empty there, the next task (recursively); or when the accept sets are
    reachable from no state at step 0. Steps are absolute (the sampling period converts them to
    times).

    Parameters
    ----------
    tree
        A tree from :func:`construct`.
    z0
        Initial state outside the root set at k = 0, or ``None`` to explain an empty root set.
    contains
        ``contains(set, z) -> bool`` membership test (default: the set layer's ``contains``).

    Returns
    -------
    str
        One sentence naming the subformula and the step (``"step t"`` / ``"k = t"``).
    """
    plan = tree.plan
    contains = contains or _set_contains
    if plan is None:
        return f"root {tree.root.label!r}: no plan to explain"
    if isinstance(plan, DisjunctionPlan):
        what = "order of the overlapping tasks" if plan.kind == "orders" else "branch of the "\
            "disjunction"
        labels = plan.labels or tuple(b.root.label for b in plan.branches)
        return f"no {what} is satisfiable: " + "; ".join(
            f"branch {i + 1} ({lab}): {explain_unsatisfiable(b, z0, contains)}"
            for i, (b, lab) in enumerate(zip(plan.branches, labels, strict=True)))
    tasks = plan.tasks
    if z0 is None or _set_empty(tree.root.at(0)):
        if not tasks or plan.naive:
            if _set_empty(plan.safety.at(0)):
                return _explain_safety(plan, None, contains)
            if plan.naive:
                empty = [t.label for t in tasks if _set_empty(t.tube.at(0))]
                if empty:
                    j = next(i for i, t in enumerate(tasks) if t.label == empty[0])
                    return _explain_task(plan, j, contains)
                return ("the tubes of the reach tasks " + ", ".join(t.label for t in tasks)
                        + " (built separately, overlap='intersect') do not intersect at step 0 "
                        "(k = 0)")
            return f"root {tree.root.label!r} is empty at step 0 (k = 0)"
        return _explain_task(plan, 0, contains)
    z = np.asarray(z0, float)
    if not contains(plan.safety.at(0), z):
        return _explain_safety(plan, z, contains)
    for i in range(len(tasks) - 1, -1, -1):
        if not contains(tasks[i].tube.at(0), z):
            rest = (f" (z0 is in the tube of the later task {tasks[i + 1].label}, so "
                    f"{tasks[i].label} cannot be satisfied first without losing it)"
                    if i + 1 < len(tasks) else "")
            return (f"subformula {tasks[i].label}: from z0 it cannot be satisfied together with "
                    f"the later tasks and the state constraints (z0 outside its tube at step 0, "
                    f"k = 0){rest}")
    return f"z0 is outside the root tube {tree.root.label!r} at step 0 (k = 0)"
