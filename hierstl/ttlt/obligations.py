"""The general tTLT construction for every PNF formula (Lemma 2.1; Algorithm 1 of [27],
reconstruction): backward reachability over *obligation modes*.

Why a second construction
-------------------------
The sequenced conjunction (:mod:`hierstl.ttlt.conjunction`) is exact and fast for its fragment
(state constraints plus reach tasks with disjoint spans, Section V). Every other PNF formula of
grammar (2) — F over ∨ or ∧ with temporal operands, G over temporal formulas, Release,
overlapping tasks and untils, nested to any depth — is built here.

Obligations and modes (ours, a formula progression in the spirit of the TLT of Gao et al.)
------------------------------------------------------------------------------------------
An *obligation* is a subformula node activated at an absolute step t_a (its window Ω(τ_{t_a} + a,
τ_{t_a} + b) of Definition 2.1 in steps). A *mode* is the set of obligations still pending when
step t begins. At step t every pending obligation offers alternatives (what it asks of z_t, which
subformulas it activates at t, whether it stays pending):

* state formula ψ: z_t ∈ Y_ψ (its leaf set), done;
* φ₁ ∧ φ₂: activate both at t;  φ₁ ∨ φ₂ (temporal): activate one of them at t;
* F_[a,b] φ: before the window wait; inside it activate φ at t, or wait (not at t_a + b);
* G_[a,b] φ: inside the window activate φ at t; pending until t_a + b;
* φ₁ U_[a,b] φ₂: activate φ₁ at t (closed range of Definition 2.1), and inside the window also
  φ₂ (done) or stay pending (not at t_a + b);
* φ₁ R_[a,b] φ₂ = ¬(¬φ₁ U ¬φ₂), i.e. ∀k′ ∈ [a, b]: φ₂(k′) ∨ ∃k″ ∈ [t_a, k′]: φ₁(k″): activate φ₁
  (done), or activate φ₂ inside the window and stay pending (done at t_a + b);
* G_[a,∞) ψ (ψ a state formula): ψ from t_a + a on; after the horizon T the maximal controlled
  invariant subset of the intersection of these ψ is the tail set.

With Z(T + 1, q) the tail set when q holds only G_[a,∞) obligations (else ∅), the tubes are

    Z(t, q) = ⋃_{alternatives (Y, q′) of q at t} Y ∩ Pre(Z(t + 1, q′)),

Y the intersection of the leaf sets asked for. For the deterministic Σ′ (Pre exact, Pre of a
union the union of the Pre) this is the exact set of states from which the obligations q are
satisfiable at t: every satisfying run makes one alternative per step. For the robust Σ the Pre
of a union is taken piece by piece, an inner approximation (flag INNER).

Keeping it small (exact reductions)
-----------------------------------
* Alternatives are dominated — and dropped — when another asks for a subset of the leaf sets and
  leaves a subset of the obligations pending (Z is antitone in both). This makes an F or U over a
  state formula discharge as soon as it can (greedy), which is exact.
* Two pending F (or U) instances of the same node over state formulas, both inside their window:
  the one with the earlier deadline implies the other (the same visit satisfies both), so only it
  is kept.
* Alternatives whose leaf sets do not intersect are dropped (their Y is empty).
* Completion *subsets* instead of orders: the mode of n overlapping F tasks is the subset still
  pending, 2ⁿ modes at most instead of n! orders.

More than ``max_tubes`` tubes (pairs (t, q)) are refused with :class:`TreeTooLargeError` naming
the subformula with the most pending instances and the number of tubes needed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hierstl._memo import IdentityMemo
from hierstl.errors import (
    ConvergenceError,
    TreeTooLargeError,
    UnsupportedFormulaError,
    WorkBudgetError,
)
from hierstl.sets import Approximation, combine
from hierstl.stl import Always, And, Eventually, Formula, Or, Release, Until, format_formula

from .atoms import LeafSet, is_state_formula, lift, state_formula_set
from .engine import ConstructionEngine
from .model import BackwardModel
from .options import MAX_TUBES
from .size import ModeEstimate, remaining_tubes

__all__ = ["MAX_TUBES", "FormulaNodes", "ModeTubes", "Node", "build_modes"]

#: Work (alternatives generated and compared) allowed to the symbolic enumeration of the modes,
#: per tube allowed by ``max_tubes``, when the estimate exceeds ``max_tubes`` (at the default
#: cap, 10⁶: a few seconds at most).
WORK_PER_TUBE = 50
#: The least work budget, whatever ``max_tubes`` (a few tenths of a second).
MIN_WORK = 60_000


Obligation = tuple[int, int]  # (node index, activation step)
Mode = frozenset  # of Obligation


@dataclass(frozen=True)
class Node:
    """A compiled subformula.

    Attributes
    ----------
    kind : str
        ``"state"``, ``"and"``, ``"or"``, ``"F"``, ``"G"``, ``"U"`` or ``"R"``.
    formula : Formula
        The subformula.
    label : str
        Its text.
    children : tuple of int
        Indices of the child nodes (U, R: left, right).
    window : tuple or None
        The window ``(lo, hi)`` in steps (``hi`` is ``None`` for an unbounded window).
    leaf : int or None
        The index of its leaf set (state formulas).
    """

    kind: str
    formula: Formula
    label: str
    children: tuple[int, ...] = ()
    window: tuple[int, int | None] | None = None
    leaf: int | None = None

    def steps(self) -> tuple[int, int | None]:
        """The window of a temporal node in steps (``ValueError`` for state, and, or)."""
        if self.window is None:
            raise ValueError(f"node {self.label!r} ({self.kind}) has no window")
        return self.window

    def leaf_index(self) -> int:
        """The index of the leaf set of a state node (``ValueError`` for the others)."""
        if self.leaf is None:
            raise ValueError(f"node {self.label!r} ({self.kind}) is not a state formula")
        return self.leaf


class FormulaNodes:
    """The nodes of a PNF formula (state subformulas become leaves) and its horizon in steps.

    Parameters
    ----------
    formula : Formula
        The formula (PNF).
    period : float
        The sampling period (windows to steps).
    leaf_of : callable
        ``state formula -> index`` of its leaf set.

    Raises
    ------
    UnsupportedFormulaError
        If a window selects no sample, naming the subformula.
    """

    def __init__(self, formula: Formula, period: float,
                 leaf_of: Callable[[Formula], int]) -> None:
        self.nodes: list[Node] = []
        self._ids: IdentityMemo[Formula, int] = IdentityMemo()
        self.period = period
        self.leaf_of = leaf_of
        self.root = self._node(formula)

    def _window(self, f: Any) -> tuple[int, int | None]:
        lo, hi = f.interval.steps(self.period)
        if hi < lo:
            raise UnsupportedFormulaError(
                f"subformula {format_formula(f)}: the window {f.interval} selects no sample at "
                f"sampling "
                f"period {self.period:g}")
        return int(lo), (None if not math.isfinite(hi) else int(hi))

    def _node(self, f: Formula) -> int:
        """The index of the node of ``f`` (built once per subformula object)."""
        return self._ids.get(f, self._new_node)

    def _new_node(self, f: Formula) -> int:
        if is_state_formula(f):
            node = Node("state", f, format_formula(f), leaf=self.leaf_of(f))
        elif isinstance(f, And | Or):
            kids = tuple(self._node(c) for c in f.children)
            node = Node("and" if isinstance(f, And) else "or", f, format_formula(f), kids)
        elif isinstance(f, Eventually | Always):
            kind = "F" if isinstance(f, Eventually) else "G"
            win = self._window(f)
            kid = self._node(f.child)
            if win[1] is None and kind == "F" and self.nodes[kid].kind != "state":
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: an unbounded F (F_[a,∞)) over a temporal "
                    f"formula "
                    "is outside what the construction can build (F_[a,∞) over a state formula "
                    "is settled by a backward-reachability fixpoint)")
            if win[1] is None and self.nodes[kid].kind != "state":
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: G_[a,∞) over a temporal formula is "
                    f"outside what the "
                    "construction can build (G_[a,∞) over state formulas is an invariant set)")
            node = Node(kind, f, format_formula(f), (kid,), win)
        elif isinstance(f, Until | Release):
            kind = "U" if isinstance(f, Until) else "R"
            win = self._window(f)
            kids = (self._node(f.left), self._node(f.right))
            if win[1] is None and (kind == "R" or any(self.nodes[c].kind != "state"
                                                      for c in kids)):
                raise UnsupportedFormulaError(
                    f"subformula {format_formula(f)}: an unbounded "
                    f"{'until over temporal operands' if kind == 'U' else 'release'} is outside "
                    "what the construction can build (U_[a,∞) over state formulas is settled by "
                    "a backward-reachability fixpoint)")
            node = Node(kind, f, format_formula(f), kids, win)
        else:
            raise UnsupportedFormulaError(
                f"subformula {format_formula(f)} ({type(f).__name__}) is not a PNF formula of "
                f"grammar (2)")
        self.nodes.append(node)
        return len(self.nodes) - 1

    def horizon(self, i: int | None = None) -> int:
        """Last step (relative to activation) at which node i constrains the state (F, G, U over
        [a,∞): a, after which the steady state of :func:`build_modes` takes over).

        Parameters
        ----------
        i : int, optional
            The node (default: the root).

        Returns
        -------
        int
        """
        n = self.nodes[self.root if i is None else i]
        if n.kind == "state":
            return 0
        sub = max(self.horizon(c) for c in n.children)
        if n.kind in ("and", "or"):
            return sub
        lo, hi = n.steps()
        return lo if hi is None else hi + sub


@dataclass(frozen=True)
class _Alt:
    leaves: frozenset  # leaf indices asked for at t
    residual: Mode  # obligations pending at t + 1


def _prune(alts: list[_Alt]) -> list[_Alt]:
    """Drop duplicates and dominated alternatives (another asks for ⊆ leaves and leaves ⊆
    obligations pending: its set contains this one's)."""
    uniq = list(dict.fromkeys(alts))
    uniq.sort(key=lambda a: (len(a.leaves), len(a.residual)))
    kept: list[_Alt] = []
    for a in uniq:
        if any(k.leaves <= a.leaves and k.residual <= a.residual for k in kept):
            continue
        kept.append(a)
    return kept


@dataclass
class ModeTubes:
    """Result of :func:`build_modes` (engine sets; converted by the caller).

    Attributes
    ----------
    nodes : FormulaNodes
        The compiled formula.
    horizon : int
        The last step of the tubes.
    root_mode : Mode
        The pending obligations at k = 0.
    modes : list of list of Mode
        The reachable modes at each step.
    alternatives : dict
        ``(t, q) -> [(Y_t, q′)]``: the state sets and next modes of each mode.
    tubes : dict
        ``(t, q) -> Z(t, q)``.
    tails : dict
        ``q -> `` the set after the horizon.
    leaf_sets : list of LeafSet
        The leaf sets by index.
    notes : list of str
        Notes for the tree.
    flag : Approximation
        The flag of the tubes.
    steady_alternatives : dict
        The alternatives after the horizon (normalized modes).
    layers : dict
        The fixpoint layers of modes with unbounded reach obligations.
    """

    nodes: FormulaNodes
    horizon: int
    root_mode: Mode
    modes: list[list[Mode]]  # modes[t]
    alternatives: dict[tuple[int, Mode], list[tuple[Any, Mode]]]  # (Y_t, q′) engine sets
    tubes: dict[tuple[int, Mode], Any]
    tails: dict[Mode, Any]
    leaf_sets: list[LeafSet]
    notes: list[str]
    flag: Approximation
    steady_alternatives: dict[Mode, list[tuple[Any, Mode]]]  # after the horizon (normalized)
    layers: dict[Mode, list[Any]]  # fixpoint layers of modes with unbounded reach obligations


class _Progression:
    """Alternatives of a mode at a step (symbolic: no set operation except emptiness of leaf
    intersections)."""

    def __init__(self, fn: FormulaNodes, leaf_meet: Callable[[frozenset], bool]) -> None:
        self.fn = fn
        self.nodes = fn.nodes
        self.leaf_meet = leaf_meet
        self._memo: dict[tuple[int, Mode], list[_Alt]] = {}
        self._proc: dict[tuple[Obligation, int], list[_Alt]] = {}
        self._canon: dict[tuple[Mode, int], Mode] = {}
        self.budget = math.inf  # work allowed (alternatives generated and compared)
        self.work = 0

    def activate(self, i: int, t: int) -> list[_Alt]:
        """Alternatives of node i activated at t, processed at t."""
        n = self.nodes[i]
        if n.kind == "state":
            return [_Alt(frozenset((n.leaf,)), frozenset())]
        if n.kind == "and":
            return self._product([self.activate(c, t) for c in n.children])
        if n.kind == "or":
            return _prune([a for c in n.children for a in self.activate(c, t)])
        return self.process((i, t), t)

    def process(self, ob: Obligation, t: int) -> list[_Alt]:
        """Alternatives of a pending temporal obligation at step t (memoized)."""
        key = (ob, t)
        hit = self._proc.get(key)
        if hit is None:
            hit = self._proc[key] = self._process(ob, t)
        return hit

    def _process(self, ob: Obligation, t: int) -> list[_Alt]:
        i, ta = ob
        n = self.nodes[i]
        lo, hi = n.steps()
        a, b = ta + lo, (None if hi is None else ta + hi)
        stay = [_Alt(frozenset(), frozenset((ob,)))]
        inside = a <= t and (b is None or t <= b)
        last = b is not None and t >= b
        if n.kind == "F":
            if not inside:
                return stay
            out = self.activate(n.children[0], t)
            return out if last else _prune(out + stay)
        if n.kind == "G":
            if not inside:
                return stay
            out = self.activate(n.children[0], t)
            return out if last else self._product([out, stay])
        left, right = n.children
        if n.kind == "U":
            keep = self.activate(left, t)
            if not inside:
                return self._product([keep, stay])
            done = self._product([keep, self.activate(right, t)])
            return done if last else _prune(done + self._product([keep, stay]))
        # Release
        done = self.activate(left, t)
        if not inside:
            return _prune(done + stay)
        rest = self.activate(right, t)
        return _prune(done + (rest if last else self._product([rest, stay])))

    def _product(self, parts: list[list[_Alt]]) -> list[_Alt]:
        acc = [_Alt(frozenset(), frozenset())]
        for p in parts:
            nxt = []
            self.work += len(acc) * len(p)
            for x in acc:
                for y in p:
                    leaves = x.leaves | y.leaves
                    if len(leaves) > 1 and not self.leaf_meet(leaves):
                        continue
                    nxt.append(_Alt(leaves, x.residual | y.residual))
            self.work += len(nxt) ** 2 // 8  # pruning
            if self.work > self.budget:
                raise WorkBudgetError
            acc = _prune(nxt)
        return acc

    def process_all(self, q: Mode, t: int) -> list[_Alt]:
        """Alternatives of the obligations q at t (no canonical form applied)."""
        return self._product([self.process(ob, t) for ob in sorted(q)])

    def alternatives(self, t: int, q: Mode) -> list[_Alt]:
        """Alternatives of mode q at step t (residuals canonical)."""
        key = (t, q)
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        out = self._product([self.process(ob, t) for ob in sorted(q)])
        out = _prune([_Alt(x.leaves, self.canonical(x.residual, t + 1)) for x in out])
        self._memo[key] = out
        return out

    def canonical(self, q: Mode, t: int) -> Mode:
        """Drop F/U instances implied by an instance of the same node with an earlier deadline
        (both over state formulas and inside their window at t); memoized."""
        key = (q, t)
        hit = self._canon.get(key)
        if hit is None:
            hit = self._canon[key] = self._canonical(q, t)
        return hit

    def _canonical(self, q: Mode, t: int) -> Mode:
        groups: dict[int, list[int]] = {}
        for i, ta in q:
            n = self.nodes[i]
            if n.kind in ("F", "U") and all(self.nodes[c].kind == "state" for c in n.children):
                if ta + n.steps()[0] <= t:
                    groups.setdefault(i, []).append(ta)
        if not any(len(v) > 1 for v in groups.values()):
            return q
        drop = {(i, ta) for i, tas in groups.items() for ta in tas if ta != min(tas)}
        return frozenset(o for o in q if o not in drop)


class _Leaves:
    """The leaf sets of the formula's state subformulas (engine sets, lifted to the state
    space) and their intersections, memoized by the set of leaf indices."""

    def __init__(self, model: BackwardModel, domain: Any, ball_facets: int, bd: ConstructionEngine,
                 notes: list[str]) -> None:
        self.model, self.domain, self.ball_facets, self.bd = model, domain, ball_facets, bd
        self.notes = notes
        self.sets: list[LeafSet] = []
        self._engine: list[Any] = []
        self._idx: IdentityMemo[Formula, int] = IdentityMemo()
        self._meet: dict[frozenset, Any] = {}

    def leaf_of(self, f: Formula) -> int:
        """Index of the leaf set of the state formula ``f`` (computed once per object)."""
        return self._idx.get(f, self._new_leaf)

    def _new_leaf(self, f: Formula) -> int:
        ls = state_formula_set(f, self.model.n_y, self.domain, self.ball_facets)
        self.notes.extend(x for x in ls.notes if x not in self.notes)
        self.sets.append(ls)
        self._engine.append(self.bd.wrap(lift(ls.set, self.model.C)))
        return len(self.sets) - 1

    def meet(self, leaves: frozenset) -> Any:
        """The intersection of the leaf sets ``leaves`` (``None``: no constraint)."""
        if leaves in self._meet:
            return self._meet[leaves]
        s: Any = None
        for j in sorted(leaves):
            s = self.bd.inter(s, self._engine[j])
        self._meet[leaves] = s
        return s

    def nonempty(self, leaves: frozenset) -> bool:
        """Whether the leaf sets ``leaves`` intersect."""
        s = self.meet(leaves)
        return s is None or not s.is_empty()


def build_modes(formula: Formula, model: BackwardModel, bd: ConstructionEngine, options: Any,
                estimate: ModeEstimate | None = None) -> ModeTubes:
    """The tubes Z(t, q) of ``formula`` (PNF) for every reachable (step, mode) (module docstring).

    Above ``max_tubes`` (by ``estimate``), the symbolic enumeration of the modes runs under a work
    budget and a formula it cannot settle within it is refused with the estimate.

    Parameters
    ----------
    formula : Formula
        The formula (PNF).
    model : BackwardModel
        The model.
    bd : ConstructionEngine
        The engine the tubes are computed with.
    options : ConstructionOptions
        Domain, ball_facets, max_tubes, invariant_max_iter.
    estimate : ModeEstimate, optional
        The upper bound of :func:`~hierstl.ttlt.size.mode_estimate`.

    Returns
    -------
    ModeTubes

    Raises
    ------
    UnsupportedFormulaError
        An operator the construction cannot settle (names the subformula).
    TreeTooLargeError
        More than ``max_tubes`` tubes needed (names the subformula and the count).
    ConvergenceError
        The invariant set of the G_[a,∞) conjuncts did not converge in ``invariant_max_iter``.
    """
    notes: list[str] = []
    leaves = _Leaves(model, options.domain, options.ball_facets, bd, notes)
    fn = FormulaNodes(formula, model.sampling_period, leaves.leaf_of)
    prog = _Progression(fn, leaves.nonempty)
    T = fn.horizon()
    cap = remaining_tubes(options.max_tubes)
    if estimate is not None and estimate.count > cap:
        prog.budget = max(MIN_WORK, WORK_PER_TUBE * options.max_tubes)
    try:
        modes, alts, count = _forward_modes(prog, T, cap)
    except WorkBudgetError:
        assert estimate is not None
        raise TreeTooLargeError(
            f"{estimate.describe()}: the general construction needs up to "
            f"{_number(estimate.count)} tubes (step, pending-obligation mode; an upper bound "
            f"estimated from the formula, {_number(estimate.count_at_worst)} modes at step "
            f"{estimate.worst_step}) over {T + 1} steps, more than max_tubes = {cap}, and "
            "counting them exactly exceeds the work budget; raise max_tubes or split the "
            "specification") from None
    # steady state after T: only unbounded obligations (windows open) are pending; their
    # activation steps no longer matter, so modes are normalized and time-invariant
    steady, steady_alts = _steady_modes(prog, modes[T + 1], T + 1)
    layers: dict[Mode, list[Any]] = {}
    tails = _steady_tubes(fn, bd, steady, steady_alts, leaves.meet, notes,
                          options.invariant_max_iter, layers)
    for q in modes[T + 1]:
        tails.setdefault(q, tails[_normal(fn, q)])
    tubes, alt_sets = _backward_tubes(bd, leaves.meet, modes, alts, tails, T)
    flag = combine([ls.approximation for ls in leaves.sets] + list(bd.flags))
    if bd.dropped_degenerate:
        flag = combine(flag, Approximation.INNER)
        notes.append(f"planar engine: {bd.dropped_degenerate} "
                     f"piece{'' if bd.dropped_degenerate == 1 else 's'} without interior "
                     "dropped (measure zero; flag INNER)")
    notes.append(f"general construction: {count} tubes over {len(fn.nodes)} subformula nodes, "
                 f"horizon {T} steps; {bd.n_pre} predecessor computations")
    steady_sets = {q: [(leaves.meet(x.leaves), x.residual) for x in a]
                   for q, a in steady_alts.items()}
    return ModeTubes(fn, T, modes[0][0], modes, alt_sets, tubes, tails, leaves.sets, notes,
                     flag, steady_sets, layers)


def _forward_modes(prog: _Progression, T: int, cap: int
                   ) -> tuple[list[list[Mode]], dict[tuple[int, Mode], list[_Alt]], int]:
    """The modes reachable at each step 0 … T + 1 and the alternatives of each (symbolic);
    :class:`TreeTooLargeError` with the exact count above ``cap``."""
    fn = prog.fn
    root_mode: Mode = frozenset(((fn.root, 0),))
    modes: list[list[Mode]] = [[root_mode]]
    alts: dict[tuple[int, Mode], list[_Alt]] = {}
    count = 1
    for t in range(T + 1):
        nxt: dict[Mode, None] = {}
        for q in modes[t]:
            if t == 0:  # the root, activated at 0 (also when it is a ∧/∨/state formula)
                a_list = _prune([_Alt(x.leaves, prog.canonical(x.residual, 1))
                                 for x in prog.activate(fn.root, 0)])
            else:
                a_list = prog.alternatives(t, q)
            alts[(t, q)] = a_list
            for x in a_list:
                nxt.setdefault(x.residual, None)
        modes.append(list(nxt))
        count += len(nxt)
        if count > cap:
            _too_large(prog, modes, cap, count, T, t)
    return modes, alts, count


def _backward_tubes(bd: ConstructionEngine, meet: Callable[[frozenset], Any],
                    modes: list[list[Mode]],
                    alts: dict[tuple[int, Mode], list[_Alt]], tails: dict[Mode, Any], T: int
                    ) -> tuple[dict[tuple[int, Mode], Any],
                               dict[tuple[int, Mode], list[tuple[Any, Mode]]]]:
    """Z(t, q) = ⋃ Y ∩ Pre(Z(t + 1, q′)) from t = T down to 0, and the (Y, q′) pairs."""
    tubes: dict[tuple[int, Mode], Any] = {(T + 1, q): tails[q] for q in modes[T + 1]}
    alt_sets: dict[tuple[int, Mode], list[tuple[Any, Mode]]] = {}
    for t in range(T, -1, -1):
        for q in modes[t]:
            Zq: Any = bd.empty
            pairs = []
            for x in alts[(t, q)]:
                Y = meet(x.leaves)
                nxt_set = tubes[(t + 1, x.residual)]
                pairs.append((Y, x.residual))
                Zq = bd.step(Y, nxt_set, Zq, union=True)[0]
                if Zq is None:
                    break
            tubes[(t, q)] = Zq
            alt_sets[(t, q)] = pairs
    return tubes, alt_sets


def _too_large(prog: _Progression, modes: list[list[Mode]], cap: int, count: int, T: int,
               t: int) -> None:
    """Count the tubes the construction would need (symbolically, no set operation, up to 10×
    the cap) and refuse, naming the subformula with the most pending instances."""
    fn = prog.fn
    modes = [list(m) for m in modes]
    limit = 10 * cap
    while t < T and count <= limit:
        t += 1
        nxt: dict[Mode, None] = {}
        for q in modes[t]:
            for x in prog.alternatives(t, q):
                nxt.setdefault(x.residual, None)
        modes.append(list(nxt))
        count += len(nxt)
    per: dict[int, int] = {}
    n_modes = 0
    for ms in modes:
        for q in ms:
            n_modes += 1
            for i, _ in q:
                per[i] = per.get(i, 0) + 1
    # a node pending in every mode (a G_[0,∞) conjunct) multiplies nothing: name another
    varying = {i: c for i, c in per.items() if c < n_modes} or per
    worst = max(varying, key=lambda i: varying[i]) if varying else fn.root
    need = f"{count}" if count <= limit else f"more than {limit}"
    raise TreeTooLargeError(
        f"subformula {fn.nodes[worst].label}: the general construction needs {need} tubes "
        f"(step, pending-obligation mode) over {T + 1} steps, more than max_tubes = {cap}; "
        "raise max_tubes or split the specification")


def _number(x: float) -> str:
    return str(int(x)) if x < 1e15 else f"{x:.3g}"


def _normal(fn: FormulaNodes, q: Mode) -> Mode:
    """Activation steps of unbounded obligations set to 0 (after the horizon every window is
    open, so they no longer matter); duplicates merge."""
    return frozenset((i, 0) if fn.nodes[i].window[1] is None else (i, ta) for i, ta in q)


def _steady_modes(prog: _Progression, entry: list[Mode],
                  t: int) -> tuple[list[Mode], dict[Mode, list[_Alt]]]:
    fn = prog.fn
    todo = [_normal(fn, q) for q in entry]
    seen: dict[Mode, list[_Alt]] = {}
    while todo:
        q = todo.pop()
        if q in seen:
            continue
        if any(fn.nodes[i].window[1] is not None for i, _ in q):  # pragma: no cover
            raise AssertionError("bounded obligation pending after the horizon")
        a_list = _prune([_Alt(x.leaves, _normal(fn, x.residual))
                         for x in prog.process_all(q, t)])
        seen[q] = a_list
        todo.extend(x.residual for x in a_list if x.residual not in seen)
    return list(seen), seen


def _steady_tubes(fn: FormulaNodes, bd: ConstructionEngine, steady: list[Mode], alts: dict[Mode,
                  list[_Alt]],
                  leaf_set: Callable[[frozenset], Any], notes: list[str],
                  max_iter: int, layers: dict[Mode, list[Any]] | None = None) -> dict[Mode, Any]:
    """Tubes after the horizon: the maximal controlled invariant set of the G_[a,∞) operands
    for modes without a reach obligation (greatest fixpoint), and for modes with pending
    F/U_[a,∞) the least fixpoint Z(q) = ⋃ Y ∩ Pre(Z(q′)) from Z = ∅ (backward reachability).
    ``layers[q]`` receives Z¹(q) ⊆ Z²(q) ⊆ …: from Zʳ the online synthesis must reach Zʳ⁻¹ (or
    discharge), which makes the reach obligation happen in finite time."""
    out: dict[Mode, Any] = {}
    live = [q for q in steady if any(fn.nodes[i].kind in ("F", "U") for i, _ in q)]
    inv_memo: dict[frozenset, Any] = {}
    for q in steady:
        if q in live:
            continue
        leaves = frozenset(fn.nodes[fn.nodes[i].children[0]].leaf for i, _ in q)
        if not leaves:
            out[q] = None
            continue
        if leaves not in inv_memo:
            S = leaf_set(leaves)
            Z, it, done = S, 0, S is None
            while not done and it < max_iter:
                it += 1
                Z, done = bd.step(S, Z)
            names = " ∧ ".join(fn.nodes[i].label for i, _ in sorted(q))
            if not done:
                raise ConvergenceError(
                    f"the maximal controlled invariant set of {names} did not converge in "
                    f"{max_iter} iterations (raise invariant_max_iter, or the set shrinks "
                    "forever)")
            inv_memo[leaves] = Z
            notes.append(f"G_[a,∞) over {names}: maximal controlled invariant set after {it} "
                         f"iteration{'' if it == 1 else 's'}")
        out[q] = inv_memo[leaves]
    if not live:
        return out
    for q in live:
        out[q] = bd.empty
        if layers is not None:
            layers[q] = []
    for it in range(1, max_iter + 1):
        changed = False
        new: dict[Mode, Any] = {}
        for q in live:
            Zq: Any = bd.empty
            for x in alts[q]:
                Zq = bd.step(leaf_set(x.leaves), out[x.residual], Zq, union=True)[0]
            new[q] = Zq
            if not bd.same(Zq, out[q]):
                changed = True
        out.update(new)
        if layers is not None and changed:
            for q in live:
                layers[q].append(new[q])
        if not changed:
            names = ", ".join(sorted({fn.nodes[i].label for q in live for i, _ in q
                                      if fn.nodes[i].kind in ("F", "U")}))
            notes.append(f"unbounded {names}: backward-reachability fixpoint after {it} "
                         f"iteration{'' if it == 1 else 's'}")
            return out
    names = ", ".join(sorted({fn.nodes[i].label for q in live for i, _ in q
                              if fn.nodes[i].kind in ("F", "U")}))
    raise ConvergenceError(
        f"subformula {names}: the backward-reachability fixpoint of the unbounded reach "
        f"obligation did not converge in {max_iter} iterations (the reachable set keeps "
        "growing; bound the window, add a bounded workspace G_[0,∞) X, or raise "
        "invariant_max_iter)")
