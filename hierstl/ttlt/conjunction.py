"""The sequenced construction of one conjunction (reconstruction of tTLT-Construction,
Algorithm 1 of [27]) — the fast, exact path of :func:`hierstl.ttlt.construct` for its fragment.

What is implemented (a reconstruction: the text of [27] is not available)
---------------------------------------------------------------------------
Discrete time, windows converted to steps with the sampling period (Ω(τ_k + a, τ_k + b)), and
Pre(Ω) = {x : ∃u ∈ U ∀w ∈ W : A x + B u + E w + c + p(x) ∈ Ω} from :mod:`hierstl.sets`
(W = {0}, p = 0 for the abstract system Σ′; the bounded nonlinearity of Σ is an extra
disturbance). Node recursions, as in ``docs/ttlt.md``:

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

Anything else raises :class:`~hierstl.errors.UnsupportedFormulaError` naming the
subformula; :func:`hierstl.ttlt.construct` then uses the general construction
(:mod:`hierstl.ttlt.obligations`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from hierstl.errors import ConvergenceError, OverlapError
from hierstl.sets import (
    Approximation,
    Polytope,
    combine,
)
from hierstl.stl import (
    Always,
    And,
    Eventually,
    Formula,
    Or,
    Until,
    format_formula,
)

from ._set_engine import SetBuilder
from .analysis import Analysis, Task, check_bounded_leaves, default_domain
from .atoms import lift
from .branches import completion_orders, disjunction_tree
from .engine import ConstructionEngine
from .explain import explain_unsatisfiable, is_empty_set
from .model import BackwardModel
from .options import ConstructionOptions
from .plan import Plan, TaskPlan, task_span
from .tree import TTLT, Operator, OperatorKind, Tube, tube_set

__all__ = ["construct_conjunction", "planar_applicable"]


def planar_applicable(model: BackwardModel) -> bool:
    """Whether the planar engine applies: deterministic 2-D, invertible A, polytopic U.

    Parameters
    ----------
    model : BackwardModel
        The model.

    Returns
    -------
    bool
    """
    return (model.n_x == 2 and not model.robust and isinstance(model.U, Polytope)
            and abs(float(np.linalg.det(model.A))) > 1e-12)


def construct_conjunction(model: BackwardModel, f: Formula, options: ConstructionOptions,
                           order: tuple[int, ...] | None = None,
                           shared: tuple[Any, Any, Any] | None = None) -> TTLT:
    """The tree of one conjunction of the fragment (module docstring); ``f`` in PNF.

    ``order``: indices into the analysed reach tasks fixing the order in which they are
    completed (a branch of ``overlap="orders"``); default: by span, which must be disjoint.
    ``shared``: (domain, analysis, builder) of the caller, reused by the order branches of one
    conjunction (same formula, so the builder's memos serve every branch: the safety tube and
    the invariant set are computed once).

    Parameters
    ----------
    model : BackwardModel
        The model.
    f : Formula
        The conjunction (PNF).
    options : ConstructionOptions
        The construction's options.
    order : tuple of int, optional
        The completion order of the reach tasks (see above).
    shared : tuple, optional
        (domain, analysis, builder) of the caller (see above).

    Returns
    -------
    TTLT
    """
    domain, an, bd = shared if shared is not None else _setup(model, f, options)
    if order is not None:
        tasks, naive = [an.tasks[i] for i in order], False
    else:
        ordered = completion_orders(an.tasks, options.max_branches) \
            if options.overlap == "orders" else None
        if ordered is not None:
            return _orders_tree(model, f, options, ordered, (domain, an, bd))
        tasks = sorted(an.tasks, key=lambda t: task_span(t.kind, t.window, t.inner_window))
        naive = _check_disjoint(tasks, options.overlap)
    T = _horizon(an, tasks)
    tail, inv_note = _invariant_tail(an, bd, options.invariant_max_iter)
    safe, E = _safety_tube(an, bd, tail, T)

    def safe_t(t: int) -> Any:
        return safe[t] if t <= T else tail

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
    root_sets = _root_sets(bd, E, task_plans, task_Z, naive)
    return _assemble(model, f, an, bd, domain, tail, E, task_plans, root_sets, naive, inv_note)


def _setup(model: BackwardModel, f: Formula, options: ConstructionOptions) -> tuple[Any, Any, Any]:
    """(domain, analysis, engine) of a conjunction built on its own."""
    domain = options.domain
    if domain is None:
        domain = default_domain(f, model.n_y, options.ball_facets)
    planar_ok = planar_applicable(model)
    if options.engine == "planar" and not planar_ok:
        raise ValueError("construct: the planar engine needs a deterministic 2-D model with "
                         "invertible A and a polytopic input set")
    an = Analysis(f, model, domain, options.ball_facets)
    bd: ConstructionEngine
    if planar_ok and options.engine != "sets":
        check_bounded_leaves(an, domain)
        from ._planar_engine import PlanarEngine

        bd = PlanarEngine(model)
    else:
        bd = SetBuilder(model, options.ball_facets)
    return domain, an, bd


def _orders_tree(model: BackwardModel, f: Formula, options: ConstructionOptions,
                 ordered: tuple[list[tuple[int, ...]], bool],
                 shared: tuple[Any, Any, Any]) -> TTLT:
    """One branch per completion order of overlapping tasks, as a disjunction tree."""
    orders, exact = ordered
    an = shared[1]
    trees = [construct_conjunction(model, f, options, o, shared) for o in orders]
    labels = [" → ".join(format_formula(an.tasks[i].formula) for i in o) for o in orders]
    return disjunction_tree(model, f, trees, labels, "orders", exact, options.max_branches)


def _check_disjoint(tasks: list[Task], overlap: str) -> bool:
    """Whether the tasks (in span order) overlap and are to be intersected naively; an
    :class:`OverlapError` when they overlap and ``overlap`` is not ``"intersect"``."""
    naive = False
    for t1, t2 in zip(tasks, tasks[1:], strict=False):
        s1 = task_span(t1.kind, t1.window, t1.inner_window)
        s2 = task_span(t2.kind, t2.window, t2.inner_window)
        if s1[1] >= s2[0]:
            if overlap != "intersect":
                raise OverlapError(
                    f"reach tasks {format_formula(t1.formula)} (steps {s1[0]}…{s1[1]}) and "
                    f"{format_formula(t2.formula)} (steps {s2[0]}…{s2[1]}) overlap in "
                    f"time; the "
                    "sequenced (leak-free) construction needs disjoint spans or, with "
                    "overlap='orders' (default), tasks it can order. Pass "
                    "overlap='intersect' for the naive intersection (no guarantee)."
                )
            naive = True
    return naive


def _horizon(an: Analysis, tasks: list[Task]) -> int:
    """Last step of the absolute-time recursions: the end of every task span and of every
    bounded state constraint (the start of an unbounded one)."""
    ends = [0]
    ends.extend(task_span(t.kind, t.window, t.inner_window)[1] for t in tasks)
    for sc in an.state_constraints:
        lo, hi = sc.window
        ends.append(int(hi) if math.isfinite(hi) else lo)
    return max(ends)


def _invariant_tail(an: Analysis, bd: ConstructionEngine, max_iter: int) -> tuple[Any, str | None]:
    """The maximal controlled invariant subset C of the G_[a,∞) conjuncts' sets (``None``
    without one) and the note saying how it was found."""
    inf_constraints = [sc for sc in an.state_constraints if not math.isfinite(sc.window[1])]
    S: Any = None
    for sc in inf_constraints:
        S = bd.inter(S, bd.wrap(sc.state_set))
    if S is None:
        return None, None
    if S.is_empty():
        return bd.empty, None
    # Z ← S ∩ Pre(Z) from Z = S with the same (piecewise) Pre as every other recursion, so
    # that the online synthesis finds inputs wherever C says so
    Z = S
    iters, converged = 0, False
    while iters < max_iter and not converged:
        iters += 1
        Z, converged = bd.step(S, Z)
    if not converged:
        raise ConvergenceError(
            "the maximal controlled invariant set of "
            + " ∧ ".join(format_formula(sc.formula) for sc in inf_constraints)
            + f" did not converge in {max_iter} iterations "
            "(raise invariant_max_iter, or the set shrinks forever)"
        )
    # Z ⊆ S ∩ Pre(Z): controlled invariant; maximal for an exact Pre
    flag_c = combine(bd.flags)
    n = len(Z.pieces)
    return Z, (f"G_[a,∞) conjuncts: maximal controlled invariant set after {iters} "
               f"iteration{'' if iters == 1 else 's'}, {n} piece{'' if n == 1 else 's'}, "
               f"{flag_c.name}")


def _safety_tube(an: Analysis, bd: ConstructionEngine, tail: Any, T: int) -> tuple[list[Any],
                 list[Any]]:
    """Safe_t (the state constraints at step t, C once every G_[a,∞) applies) for t ≤ T, and
    the safety tube E_t = Safe_t ∩ Pre(E_{t+1}), E_{T+1} = tail."""
    inf_constraints = [sc for sc in an.state_constraints if not math.isfinite(sc.window[1])]
    safe_cache: dict[tuple, Any] = {}

    def safe_at(t: int) -> Any:
        key = tuple(j for j, sc in enumerate(an.state_constraints)
                    if sc.window[0] <= t <= sc.window[1])
        inf_all = bool(inf_constraints) and all(t >= sc.window[0] for sc in inf_constraints)
        if (key, inf_all) in safe_cache:
            return safe_cache[(key, inf_all)]
        s: Any = tail if inf_all else None
        for j in key:
            sc = an.state_constraints[j]
            if inf_all and not math.isfinite(sc.window[1]):
                continue  # already in C
            s = bd.inter(s, bd.wrap(sc.state_set))
        safe_cache[(key, inf_all)] = s
        return s

    safe = [safe_at(t) for t in range(T + 1)]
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
    return safe, E


def _root_sets(bd: ConstructionEngine, E: list[Any], task_plans: list[TaskPlan],
               task_Z: list[list[Any]],
               naive: bool) -> tuple[Any, ...]:
    """The root tube: the safety tube without tasks, the first task's tube, or (naive) the
    intersection of every tube up to the first deadline."""
    if not task_plans:
        return tuple(bd.out(e) for e in E)
    if not naive:
        return task_plans[0].tube.sets
    b0 = min(p.window[1] for p in task_plans)
    rs = []
    for t in range(b0 + 1):
        s = E[t]
        for Zi in task_Z:
            s = bd.inter(s, Zi[t])
        rs.append(bd.out(s))
    return tuple(rs)


def _assemble(model: BackwardModel, f: Formula, an: Analysis, bd: ConstructionEngine, domain: Any,
              tail: Any,
              E: list[Any], task_plans: list[TaskPlan], root_sets: tuple[Any, ...],
              naive: bool, inv_note: str | None) -> TTLT:
    """The tree of the conjunction: flags, plan, conjunct tubes, root, guarantee and notes."""
    if bd.dropped_degenerate:
        bd.flags.append(Approximation.INNER)
        note = (f"planar engine: {bd.dropped_degenerate} "
                f"piece{'' if bd.dropped_degenerate == 1 else 's'} without interior dropped "
                "(measure zero; flag INNER)")
        if note not in an.notes:  # (order branches share the analysis)
            an.notes.append(note)
    flag = combine(combine(an.flags), combine(bd.flags))
    if naive:
        flag = Approximation.UNKNOWN
    safety_tube = Tube(
        "safety", tuple(bd.out(e) for e in E), flag,
        meaning="states satisfying every state constraint from k on (E_k = Safe_k ∩ Pre(E_{k+1}))",
        dim=model.n_x,
    )
    plan = Plan(tuple(task_plans), safety_tube, tube_set(bd.out(tail), model.n_x), model, domain,
                naive)
    children = _conjunct_tubes(an, bd, tail, task_plans, flag)
    if len(children) == 1 and not task_plans:
        root_child = children[0].child
    else:
        root_child = Operator(OperatorKind.AND, tuple(children))
    root = Tube(
        format_formula(f), tuple(root_sets), flag, root_child,
        meaning="states at k from which the whole formula (no task satisfied yet) is "
        "satisfiable",
        formula=f, dim=model.n_x,
    )
    notes = list(an.notes)
    if inv_note:
        notes.append(inv_note)
    notes.append(f"{bd.n_pre} predecessor computations, {bd.n_equal_checks} set-equality checks")
    tree = TTLT(root, model.kind, _guarantee(model, flag, naive), model.sampling_period,
                len(root_sets) - 1, plan, tuple(notes), f)
    if is_empty_set(root.at(0)):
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


def _build_task(task: Task, an: Analysis, bd: ConstructionEngine, safe_t: Any,
                end_fn: Any) -> tuple[TaskPlan, list[Any]]:
    a, b = task.window
    Y = bd.wrap(an.lifted(task.leaf))
    label = format_formula(task.formula)
    inner_tube = None
    if task.left is not None:  # U: the left operand holds until the right one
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
        by_act = _activation_tubes(task, bd, Y, safe_t, end_fn, accept)
        inner_g = _inner_always(task.formula)
        inner_label = format_formula(inner_g)
        leaf_tube = Tube(format_formula(task.leaf_formula), (bd.out(Y),), task.leaf.approximation,
                         None,
                         constant=True, meaning="leaf set", formula=task.leaf_formula,
                         dim=an.model.n_x)
        inner_tube = Tube(
            inner_label, by_act[0][1], combine(combine(an.flags), combine(bd.flags)),
            Operator(OperatorKind.ALWAYS, (leaf_tube,), task.inner_window,
                     (inner_g.interval.a, inner_g.interval.b)),
            time_base="relative", by_activation=tuple(by_act),
            meaning="after activation at k_a: states at k_a + s from which the G and all later "
            "tasks are satisfiable", formula=inner_g, dim=an.model.n_x,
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
                formula=task.formula, dim=an.model.n_x)
    leaf_out = task.leaf.set
    plan = TaskPlan(task.kind, label, (a, b), task.inner_window, tube,
                    tuple(bd.out(x) for x in accept), inner_tube, bd.out(Y), leaf_out,
                    task.formula)
    return plan, Z


def _inner_always(f: Eventually | Until) -> Always:
    """The G of an F G task's formula F_[a,b] G_[c,d] ψ."""
    if not (isinstance(f, Eventually) and isinstance(f.child, Always)):
        raise TypeError(f"{format_formula(f)} is not of the form F G")
    return f.child


def _activation_tubes(task: Task, bd: ConstructionEngine, Y: Any, safe_t: Any, end_fn: Any,
                      accept: list[Any]) -> list[tuple[int, tuple[Any, ...]]]:
    """The G tube of an F G task for every activation step k_a ∈ [a, b] (equal ones shared):
    W_d = Y ∩ Safe ∩ end, W_s = (Y ∩)Safe ∩ Pre(W_{s+1}); W_0 appended to ``accept``."""
    a, b = task.window
    if task.inner_window is None:
        raise ValueError(f"task {format_formula(task.formula)} is not of the form F G")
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
    return by_act


def _state_tube(f: Formula, an: Analysis) -> Tube:
    """Constant tube of a state formula, with ∧/∨ operator children down to the atoms."""
    ls = an.leaf_set(f)
    s = lift(ls.set, an.model.C)
    child = None
    if isinstance(f, And | Or) and len(f.children) > 1:
        kind = OperatorKind.AND if isinstance(f, And) else OperatorKind.OR
        child = Operator(kind, tuple(_state_tube(c, an) for c in f.children))
    return Tube(format_formula(f), (s,), ls.approximation, child, constant=True,
                meaning="states whose output satisfies the state formula", formula=f,
                dim=an.model.n_x)


def _conjunct_tubes(an: Analysis, bd: ConstructionEngine, tail: Any, plans: list[TaskPlan],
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
            out.append(Tube(format_formula(f), sets, flag, op, constant=const, meaning=meaning,
                            formula=f, dim=an.model.n_x))
        else:
            out.append(_state_tube(f, an))
    for p in plans:
        f = p.formula
        window = (f.interval.a, f.interval.b)
        if isinstance(f, Until):
            child = Operator(OperatorKind.UNTIL, (_state_tube(f.left, an),
                                                  _state_tube(f.right, an)), p.window, window)
        elif p.kind == "FG":
            child = Operator(OperatorKind.EVENTUALLY, (p.inner_g()[0],), p.window, window)
        else:
            child = Operator(OperatorKind.EVENTUALLY, (_state_tube(f.child, an),), p.window,
                             window)
        out.append(Tube(p.tube.label, p.tube.sets, p.tube.approximation, child,
                        meaning=p.tube.meaning, formula=f, dim=an.model.n_x))
    return out

