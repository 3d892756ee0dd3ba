"""Why the root set of a tTLT is empty, or why it excludes z₀ (Algorithm 1: "infeasible").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .plan import DisjunctionPlan, ModePlan, Plan
from .tree import TTLT

__all__ = ["contains_point", "explain_unsatisfiable", "is_empty_set"]


def is_empty_set(s: Any) -> bool:
    """Emptiness of a tube set (a union without pieces is empty; ``None``, the whole space as
    the construction's engines write it before a tube stores it, is not).

    Parameters
    ----------
    s : PolytopeUnion or None
        A tube set (or an engine's ``None``).

    Returns
    -------
    bool
    """
    if s is None:
        return False
    if not getattr(s, "pieces", True):
        return True
    return bool(s.is_empty())


def _set_contains(s: Any, z: np.ndarray) -> bool:
    if s is None:
        return True
    return bool(np.all(s.contains(z)))


def _emptied_at(sets: tuple[Any, ...] | list[Any], first: int = 0) -> int | None:
    """First backward step from which the tube stays empty down to ``first``: the largest t with
    sets[s] empty for every s ≤ t (``None`` if sets[first] is not empty)."""
    t = None
    for s in range(first, len(sets)):
        if not is_empty_set(sets[s]):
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
    if is_empty_set(task.leaf):
        return f"{head}: its target set {task.label} is empty"
    acc_empty = [is_empty_set(x) for x in task.accept]
    if all(acc_empty):
        later = plan.tasks[i + 1].label if i + 1 < len(plan.tasks) else None
        if later is not None:
            nxt = plan.tasks[i + 1].tube
            ends = [nxt.at(t) for t in range(a, b + 1)]
            if all(is_empty_set(s) for s in ends):
                return (_explain_task(plan, i + 1, contains)
                        + f" (so {task.label} is unsatisfiable too)")
            what = ("the initial set of its inner G tube" if task.kind == "FG"
                    else "its target set")
            return (f"{head}: {what} does not meet the tube of the later task {later} at any "
                    f"{_steps_text(a, b)} of its window — once {task.label} is satisfied, "
                    f"{later} can no longer be satisfied (at step {b}, k = {b})")
        ends = [plan.safety_at(t) for t in range(a, b + 1)]
        if all(is_empty_set(s) for s in ends):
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
    if isinstance(plan, ModePlan):
        return _explain_modes(tree, plan, z0, contains)
    if isinstance(plan, DisjunctionPlan):
        what = "order of the overlapping tasks" if plan.kind == "orders" else "branch of the "\
            "disjunction"
        labels = plan.labels or tuple(b.root.label for b in plan.branches)
        return f"no {what} is satisfiable: " + "; ".join(
            f"branch {i + 1} ({lab}): {explain_unsatisfiable(b, z0, contains)}"
            for i, (b, lab) in enumerate(zip(plan.branches, labels, strict=True)))
    tasks = plan.tasks
    if z0 is None or is_empty_set(tree.root.at(0)):
        if not tasks or plan.naive:
            if is_empty_set(plan.safety.at(0)):
                return _explain_safety(plan, None, contains)
            if plan.naive:
                empty = [t.label for t in tasks if is_empty_set(t.tube.at(0))]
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


def _mode_text(plan: ModePlan, q: frozenset) -> str:
    if not q:
        return "nothing pending"
    return ", ".join(f"{plan.labels[i]} (activated at step {ta})" for i, ta in sorted(q))


def _explain_modes(tree: TTLT, plan: ModePlan, z0: Any, contains: Any) -> str:
    """General construction: follow the alternatives from the root mode and name the pending
    subformulas of the latest nonempty tube (nothing after it can be met), and the step."""
    root = plan.root_mode
    if z0 is not None and not is_empty_set(plan.tube_at(0, root)):
        z = np.asarray(z0, float)
        ok = [(Y, q) for Y, q in plan.alternatives_at(0, root) if contains(Y, z)]
        if not ok:
            return (f"z0 satisfies none of the state formulas that {tree.root.label!r} asks for "
                    "at step 0 (k = 0)")
        return ("z0 is outside the root tube at step 0 (k = 0): from z0 no input reaches a "
                "state at step 1 from which " + "; or ".join(
                    _mode_text(plan, q) for _, q in ok[:3]) + " can still be satisfied")
    frontier = {root}
    best: tuple[int, frozenset] | None = None
    for t in range(plan.horizon + 1):
        nxt: set = set()
        for q in frontier:
            if not is_empty_set(plan.tube_at(t, q)):
                best = (t, q)
            for Y, q2 in plan.alternatives_at(t, q):
                if not is_empty_set(Y):
                    nxt.add(q2)
        frontier = nxt
        if not frontier:
            break
    if best is None:
        asked = [Y for Y, _ in plan.alternatives_at(0, root)]
        if all(is_empty_set(Y) for Y in asked):
            return (f"subformula {tree.root.label}: the state formulas it asks for at step 0 "
                    "have an empty intersection (k = 0)")
        return (f"subformula {tree.root.label}: no alternative at step 0 leads to a satisfiable "
                "mode: every later tube is empty (k = 0)")
    t, q = best
    return (f"pending {_mode_text(plan, q)}: the last nonempty tube is at step {t} (k = {t}); "
            f"from there these subformulas cannot all be satisfied, so the root is empty")


def contains_point(s: Any, z: Any) -> bool:
    """Whether a stored tube set contains the point ``z`` (``None``: the whole space).

    Parameters
    ----------
    s : object
        A tube set (a :class:`~hierstl.sets.PolytopeUnion`, or any set with ``contains``), or
        ``None``: the whole space, as a plan's tail writes it.
    z : array_like
        The point.

    Returns
    -------
    bool
    """
    return _set_contains(s, np.asarray(z, float))
