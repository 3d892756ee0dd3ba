"""Combination of branches: completion orders of overlapping reach tasks and the branches of a
disjunction (∧ distributed over ∨), each a tree; the root set is the union of the branch roots.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

from hierstl.errors import OverlapError, UnsupportedFormulaError
from hierstl.sets import (
    Approximation,
    PolytopeUnion,
    combine,
)
from hierstl.stl import (
    And,
    Formula,
    Or,
    format_formula,
)

from .analysis import Task
from .atoms import is_state_formula
from .explain import explain_unsatisfiable, is_empty_set
from .model import BackwardModel
from .options import MAX_BRANCHES
from .plan import DisjunctionPlan, task_span
from .tree import TTLT, Operator, OperatorKind, Tube, is_whole_space, whole_space

__all__ = ["MAX_BRANCHES", "completion_orders", "disjunction_tree", "disjunctive_branches"]


def _overlap_clusters(tasks: list[Task]) -> list[list[int]]:
    """Indices of the tasks grouped into clusters of (transitively) overlapping spans, in span
    order."""
    idx = sorted(range(len(tasks)), key=lambda i: task_span(tasks[i].kind, tasks[i].window,
                                                         tasks[i].inner_window))
    clusters: list[list[int]] = []
    end = -1
    for i in idx:
        a, b = task_span(tasks[i].kind, tasks[i].window, tasks[i].inner_window)
        if clusters and a <= end:
            clusters[-1].append(i)
            end = max(end, b)
        else:
            clusters.append([i])
            end = b
    return clusters


def completion_orders(tasks: list[Task],
                       limit: int) -> tuple[list[tuple[int, ...]], bool] | None:
    """Every order in which overlapping tasks may be completed, and whether the union over the
    orders is exact (only F tasks overlap); ``None`` when the spans are disjoint.

    Tasks of different clusters keep their span order; inside a cluster every permutation is a
    branch. A U task cannot be ordered after another (its left operand must hold from step 0),
    so a cluster with one refuses, as do more than ``limit`` orders.

    Parameters
    ----------
    tasks : list of Task
        The analysed reach tasks.
    limit : int
        Most orders allowed (``max_branches``).

    Returns
    -------
    (list of tuple of int, bool) or None
        The orders (indices into ``tasks``) and whether their union is exact.

    Raises
    ------
    OverlapError
        If a U task overlaps another task or there are more than ``limit`` orders.
    """
    clusters = _overlap_clusters(tasks)
    if all(len(c) == 1 for c in clusters):
        return None
    count = 1
    for c in clusters:
        if len(c) > 1:
            until = [tasks[i] for i in c if tasks[i].kind == "U"]
            if until:
                others = ", ".join(format_formula(tasks[i].formula) for i in c
                                   if tasks[i] is not until[0])
                raise OverlapError(
                    f"reach task {format_formula(until[0].formula)} (an until: its left "
                    f"operand must hold "
                    f"from step 0) overlaps in time with {others}; the tasks cannot be ordered. "
                    "Pass overlap='intersect' for the naive intersection (no guarantee).")
            count *= math.factorial(len(c))
    if count > limit:
        names = "; ".join(", ".join(format_formula(tasks[i].formula) for i in c)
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




def disjunctive_branches(f: Formula, limit: int = MAX_BRANCHES) -> list[Formula]:
    """The conjunctions whose disjunction is ``f`` (PNF): ∧ distributed over every ∨ of
    temporal formulas at the top level (the ∨ of state formulas stays a set union). One item
    when there is no such ∨.

    Parameters
    ----------
    f : Formula
        The formula (PNF).
    limit : int, default MAX_BRANCHES
        Most branches allowed.

    Returns
    -------
    list of Formula

    Raises
    ------
    UnsupportedFormulaError
        With more than ``limit`` branches, naming the subformula.
    """
    if isinstance(f, Or) and not is_state_formula(f):
        out = [b for c in f.children for b in disjunctive_branches(c, limit)]
    elif isinstance(f, And):
        out = [f]
        parts = [disjunctive_branches(c, limit) for c in f.children]
        if any(len(p) > 1 for p in parts):
            combos: list[tuple[Formula, ...]] = [()]
            for p in parts:
                if len(combos) * len(p) > limit:
                    raise UnsupportedFormulaError(
                        f"subformula {format_formula(f)}: distributing ∧ over the ∨ of "
                        f"temporal formulas "
                        f"gives more than max_branches = {limit} branches; raise max_branches "
                        "or split the specification")
                combos = [(*a, b) for a in combos for b in p]
            out = [And(c) if len(c) > 1 else c[0] for c in combos]
    else:
        out = [f]
    if len(out) > limit:
        raise UnsupportedFormulaError(
            f"subformula {format_formula(f)}: a disjunction of more than max_branches = {limit} "
            "temporal formulas; raise max_branches or split the specification")
    return out


def disjunction_tree(model: BackwardModel, f: Formula, trees: list[TTLT],
                     labels: list[str] | None = None, kind: str = "disjunction",
                     exact: bool = True, limit: int = MAX_BRANCHES) -> TTLT:
    """The tree of a disjunction of branch trees: root set = union of the branch roots.

    Exact for the deterministic Σ′ (a state admits an input sequence satisfying φ₁ ∨ φ₂ iff it
    admits one satisfying φ₁ or one satisfying φ₂); for the robust Σ an inner approximation (a
    feedback policy could postpone the choice of branch; committing at k = 0 cannot).
    ``kind="orders"``: the branches are completion orders of overlapping tasks (``exact``:
    whether every interleaving is an order, i.e. only F tasks overlap). Branch trees that are
    themselves disjunctions are spliced in (at most ``limit`` in all).

    Parameters
    ----------
    model : BackwardModel
        The model the branches were built on.
    f : Formula
        The disjunction (or the conjunction whose completion orders are the branches).
    trees : list of TTLT
        The branch trees.
    labels : list of str, optional
        One label per branch (default: each branch root's label).
    kind : str, default "disjunction"
        ``"disjunction"`` or ``"orders"``.
    exact : bool, default True
        Whether the branches cover every way of satisfying ``f`` (see above).
    limit : int, default MAX_BRANCHES
        Most branches allowed after splicing.

    Returns
    -------
    TTLT

    Raises
    ------
    UnsupportedFormulaError
        With more than ``limit`` branches, naming the subformula.
    """
    flag = combine([t.approximation for t in trees])
    if model.robust or not exact:
        flag = combine(flag, Approximation.INNER)
    given = list(labels) if labels is not None else [t.root.label for t in trees]
    branches, names, exact_orders = _spliced(trees, given, exact)
    if len(branches) > limit:
        raise UnsupportedFormulaError(
            f"subformula {format_formula(f)}: {len(branches)} branches (disjuncts × orders of "
            f"overlapping "
            f"tasks), more than max_branches = {limit}; raise max_branches or split the "
            "specification")
    horizon = max(t.horizon for t in branches)
    children = tuple(replace(t.root, label=lab) for t, lab in zip(branches, names, strict=True))
    what_branches = ("completion orders of overlapping reach tasks" if kind == "orders" else
                     "branches (∧ distributed over the ∨ of temporal formulas)")
    root = Tube(format_formula(f), _union_of_roots(branches, horizon, model.n_x, flag), flag,
                Operator(OperatorKind.OR, children),
                meaning=f"states at k from which one of the {what_branches} (none of its tasks "
                "satisfied yet) is satisfiable", formula=f, dim=model.n_x)
    tree = TTLT(root, model.kind, _guarantee(branches, what_branches, flag, exact_orders),
                model.sampling_period, horizon,
                DisjunctionPlan(tuple(branches), model, kind, tuple(names), exact_orders),
                _branch_notes(branches, names), f)
    if is_empty_set(root.at(0)):
        tree = replace(tree, notes=(*tree.notes, "empty satisfiable set: "
                                    + explain_unsatisfiable(tree)))
    return tree


def _spliced(trees: list[TTLT], labels: list[str], exact: bool
             ) -> tuple[list[TTLT], list[str], bool]:
    """The branches with every branch that is itself a disjunction replaced by its branches
    (labelled ``outer: inner``), and whether the orders stay exact."""
    exact_orders = exact
    flat: list[TTLT] = []
    flat_labels: list[str] = []
    for t, lab in zip(trees, labels, strict=True):
        if isinstance(t.plan, DisjunctionPlan):
            exact_orders = exact_orders and t.plan.exact_orders
            flat.extend(t.plan.branches)
            flat_labels.extend(f"{lab}: {x}" for x in t.plan.labels)
        else:
            flat.append(t)
            flat_labels.append(lab)
    return flat, flat_labels, exact_orders


def _union_of_roots(trees: list[TTLT], horizon: int, n: int, flag: Approximation
                    ) -> tuple[PolytopeUnion, ...]:
    """The union of the branch roots at every step ``0 … horizon`` (a branch is empty beyond
    its stored range; one whole-space branch makes the union the whole space)."""
    sets: list[PolytopeUnion] = []
    for k in range(horizon + 1):
        parts = [t.root.at(k) for t in trees]
        if any(is_whole_space(p) for p in parts):
            sets.append(whole_space(n))
            continue
        pieces = [q for p in parts for q in p.pieces]
        k_flag = combine([p.approximation for p in parts]) if parts else Approximation.EXACT
        sets.append(PolytopeUnion(tuple(pieces), n, combine(k_flag, flag)))
    return tuple(sets)


def _guarantee(trees: list[TTLT], what_branches: str, flag: Approximation, exact: bool) -> str:
    """What the disjunction's root set guarantees, and each branch's own guarantee."""
    what = "exact" if flag is Approximation.EXACT else f"inner approximation, flag {flag.name}"
    why = ""
    if not exact:
        why = (" — an F G task overlaps another task, and completing the other one during the "
               "G window is an interleaving no order covers")
    return (f"{len(trees)} {what_branches}: the root set is the union of the branch roots "
            f"({what}{why}); the online synthesis commits at k = 0 to the branch whose root "
            "z0 lies deepest in. Branches: " + " | ".join(t.guarantee for t in trees))


def _branch_notes(trees: list[TTLT], labels: list[str]) -> tuple[str, ...]:
    """One note per branch label, then every branch's own notes."""
    notes = [f"branch {i + 1}: {lab}" for i, lab in enumerate(labels)]
    for i, t in enumerate(trees):
        notes.extend(f"branch {i + 1}: {x}" for x in t.notes)
    return tuple(notes)
