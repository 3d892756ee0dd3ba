"""The tTLT of the general construction (Definition 2.3 shape, Lemma 2.1): tubes of
:mod:`hierstl.ttlt.obligations` assembled into a tree with its flags and its :class:`ModePlan`.

Tree: the root tube Z(0, {φ@0}) has the operator of φ as its child; every temporal subformula
node gets a tube holding, at each step t, Z(t, q) for the mode q with the fewest obligations
among those in which one of its instances is pending (what the online synthesis reads are the
mode tubes of the :class:`ModePlan`; these node tubes are for inspection and plots);
state subformulas are constant leaf tubes. Every tube carries the flag of the construction:
EXACT for the deterministic Σ′ up to the leaves' own flags (norm balls: inner polygons), INNER for
the robust Σ (Pre of a union under disturbance taken piece by piece).
"""

from __future__ import annotations

import math
from typing import Any

from hierstl.sets import Approximation, combine
from hierstl.stl import BinaryTemporal, Formula, UnaryTemporal, format_formula

from .engine import ConstructionEngine
from .explain import is_empty_set
from .model import BackwardModel
from .obligations import ModeTubes, build_modes
from .options import ConstructionOptions
from .plan import ModePlan
from .size import ModeEstimate
from .tree import TTLT, Operator, OperatorKind, Tube, empty_set

__all__ = ["construct_general"]

_KIND = {"and": OperatorKind.AND, "or": OperatorKind.OR, "F": OperatorKind.EVENTUALLY,
         "G": OperatorKind.ALWAYS, "U": OperatorKind.UNTIL, "R": OperatorKind.RELEASE}


def construct_general(model: BackwardModel, f: Formula, bd: ConstructionEngine,
                      options: ConstructionOptions,
                      extra_flag: Approximation = Approximation.EXACT,
                      extra_notes: tuple[str, ...] = (),
                      estimate: ModeEstimate | None = None) -> TTLT:
    """Build the tree of ``f`` (PNF) by the general construction (module docstring) with the
    engine ``bd``; ``estimate`` (:func:`~hierstl.ttlt.size.mode_estimate`) bounds the work of
    a refusal.

    Parameters
    ----------
    model : BackwardModel
        The model.
    f : Formula
        The formula (PNF).
    bd : ConstructionEngine
        The engine the tubes are computed with.
    options : ConstructionOptions
        The construction's options.
    extra_flag : Approximation, default EXACT
        A flag the caller's rewrites contribute (combined into the tree's).
    extra_notes : tuple of str, default ()
        Notes of the caller, prepended to the tree's.
    estimate : ModeEstimate, optional
        The upper bound of the number of tubes.

    Returns
    -------
    TTLT
    """
    domain = options.domain
    mt = build_modes(f, model, bd, options, estimate)
    flag = combine(mt.flag, extra_flag)
    if model.robust:
        flag = combine(flag, Approximation.INNER)
    out = bd.out
    tubes = {k: out(v) for k, v in mt.tubes.items()}
    alts = {k: tuple((out(Y), q) for Y, q in v) for k, v in mt.alternatives.items()}
    tails = {q: out(v) for q, v in mt.tails.items()}
    nodes = mt.nodes.nodes
    goals = tuple(_lift(_goal_set(i, mt), model) for i in range(len(nodes)))
    plan = ModePlan(tubes, alts, tails, mt.root_mode, mt.horizon,
                    tuple(n.label for n in nodes), tuple(n.kind for n in nodes), goals,
                    tuple(n.window for n in nodes),
                    tuple(bool(n.children) and all(nodes[c].kind == "state" for c in n.children)
                          for n in nodes), model, domain,
                    {q: tuple((out(Y), q2) for Y, q2 in v)
                     for q, v in mt.steady_alternatives.items()},
                    {q: [out(x) for x in v] for q, v in mt.layers.items()})
    root_set = tubes[(0, mt.root_mode)]
    node_tubes = _node_tubes(mt, tubes, flag, model)
    root_node = node_tubes[mt.nodes.root]
    root_child = root_node.child
    if root_child is None:  # a state formula: the root's child is the G_[0,0] of its leaf
        root_child = Operator(OperatorKind.AND, (root_node,))
    root = Tube(format_formula(f), (root_set,), flag, root_child,
                meaning="states at k = 0 from which the formula is satisfiable", formula=f,
                dim=model.n_x)
    what = ("deterministic Σ′" if model.kind == "abstract" and not model.robust
            else "robust (∀w ∈ W) on Σ")
    if flag is Approximation.EXACT:
        guarantee = (f"{what}: EXACT satisfiable set (general construction over pending-"
                     "obligation modes): z ∈ root ⇔ some input sequence satisfies the formula")
    elif flag is Approximation.INNER:
        guarantee = (f"{what}: INNER approximation (sound) of the satisfiable set (general "
                     "construction); every root state admits a satisfying input sequence/policy")
    else:
        guarantee = (f"{what}: flag {flag.name} — NO guarantee: the root set may contain states "
                     "from which the formula is not satisfiable")
    notes = list(extra_notes) + mt.notes
    tree = TTLT(root, model.kind, guarantee, model.sampling_period, 0, plan, tuple(notes), f)
    if is_empty_set(root_set):
        from .explain import explain_unsatisfiable

        tree = _with_note(tree, "empty satisfiable set: " + explain_unsatisfiable(tree))
    return tree


def _with_note(tree: TTLT, note: str) -> TTLT:
    from dataclasses import replace

    return replace(tree, notes=(*tree.notes, note))


def _goal_set(i: int, mt: ModeTubes) -> Any:
    """Output-space target of node i for the ``goal`` rule: the leaf set it waits for (F: its
    operand's first state formula, U: the right operand, R: the left one)."""
    nodes = mt.nodes.nodes
    n = nodes[i]
    order = {"F": (0,), "G": (0,), "U": (1,), "R": (0,), "and": None, "or": None,
             "state": ()}[n.kind]
    if n.kind == "state":
        return mt.leaf_sets[n.leaf_index()].set
    kids = n.children if order is None else tuple(n.children[j] for j in order)
    for c in kids:
        g = _goal_set(c, mt)
        if g is not None:
            return g
    return None


def _node_tubes(mt: ModeTubes, tubes: dict, flag: Approximation,
                model: BackwardModel) -> list[Tube]:
    nodes = mt.nodes.nodes
    T = mt.horizon
    # per node and step: the tube of the mode with the fewest obligations among those in which
    # the node is pending (the least constrained; a union over all modes would cost more than
    # the construction)
    pending_sets: dict[int, list[Any]] = {}
    best_len: dict[tuple[int, int], int] = {}
    for t in range(T + 2):
        for q in mt.modes[t] if t < len(mt.modes) else ():
            s = tubes.get((t, q))
            for i, _ in q:
                seq = pending_sets.setdefault(i, [empty_set(model.n_x)] * (T + 2))
                if best_len.get((i, t), 1 << 30) > len(q):
                    best_len[(i, t)] = len(q)
                    seq[t] = s
    made: dict[int, Tube] = {}
    for i, n in enumerate(nodes):  # children come before parents (post-order)
        if n.kind == "state":
            ls = mt.leaf_sets[n.leaf_index()]
            made[i] = Tube(n.label, (_lift(ls.set, model),), ls.approximation, None,
                           constant=True, meaning="leaf set", formula=n.formula, dim=model.n_x)
            continue
        kids = tuple(made[c] for c in n.children)
        interval = None
        time_interval = None
        if n.window is not None and isinstance(n.formula, UnaryTemporal | BinaryTemporal):
            interval = n.window
            iv = n.formula.interval
            time_interval = (iv.a, iv.b if math.isfinite(iv.b) else math.inf)
        op = Operator(_KIND[n.kind], kids, interval, time_interval)
        seqs = pending_sets.get(i)
        if seqs is None:
            sets: tuple[Any, ...] = (tubes[(0, mt.root_mode)],)
        else:
            sets = tuple(seqs)
        made[i] = Tube(n.label, sets, flag, op,
                       meaning=("states at k from which the rest is satisfiable while this "
                                "subformula is pending, in the mode with the fewest other "
                                "pending obligations (empty: never pending at k)"),
                       formula=n.formula, dim=model.n_x)
    return [made[i] for i in range(len(nodes))]


def _lift(s: Any, model: BackwardModel) -> Any:
    from .atoms import lift

    return lift(s, model.C)
