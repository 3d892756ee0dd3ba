"""tTLT construction for every PNF formula (Lemma 2.1; Algorithm 1, tTLT-Construction of [27]).

:func:`construct` builds the tree of a formula of grammar (2) (converted to PNF, then rewritten
exactly by :func:`hierstl.stl.rewrite.simplify`) by backward reachability on a
:class:`BackwardModel`. Two constructions, both reconstructions (the text of [27] is not
available; see ``/work/shared/notes/ttlt.md``):

* the **sequenced conjunction** (:mod:`hierstl.ttlt.conjunction`, with disjunctions and
  completion orders as branches, :mod:`hierstl.ttlt.branches`): state constraints plus reach
  tasks F ψ, F G ψ, ψ U ψ′ — fast (Section V in a few ms) and exact for its fragment;
* the **general construction** (:mod:`hierstl.ttlt.obligations`, :mod:`hierstl.ttlt.general`):
  every other formula with bounded windows, every operator nested to any depth (Release
  included), G_[a,∞) over state formulas as an invariant set; overlapping tasks as completion
  subsets (2ⁿ modes, not n! orders). Exact for the deterministic Σ′ up to the leaves' flags.

``overlap="auto"`` (default) uses the sequenced construction when it applies exactly and the
general one otherwise; ``"subsets"`` always the general one; ``"orders"``, ``"refuse"`` and
``"intersect"`` only the sequenced one (as before: orders of overlapping tasks, refusal, or the
naive intersection flagged UNKNOWN). Every tube carries its flag; the tree's ``guarantee`` says
what the root set means (EXACT: the satisfiable set; INNER: every root state can satisfy φ;
anything else: no guarantee, with a warning at construction).

Workspace. Complements (¬O) need a bounded domain: ``domain=``, else the G_[0,∞) conjuncts' regions,
else those of the bounded G_[0,b] conjuncts (:func:`~hierstl.ttlt.analysis.workspace_domain`).
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import Any

import numpy as np

from hierstl.sets import Approximation, Polytope, combine
from hierstl.stl import (
    Formula,
    to_pnf,
)
from hierstl.stl.rewrite import simplify

from ._set_engine import _Builder
from .analysis import default_domain, workspace_domain
from .atoms import UnsupportedFormulaError
from .branches import MAX_BRANCHES, _disjunction_tree, _disjunctive_branches
from .conjunction import _construct_conjunction, planar_applicable
from .errors import (
    ConvergenceError,
    NoGuaranteeWarning,
    NotSatisfiableError,
    OverlapError,
    TreeTooLargeError,
)
from .explain import explain_unsatisfiable
from .general import construct_general
from .model import BackwardModel
from .obligations import MAX_TUBES
from .plan import DisjunctionPlan, ModePlan, Plan, TaskPlan
from .tree import TTLT

__all__ = [
    "MAX_BRANCHES",
    "MAX_TUBES",
    "ConvergenceError",
    "ModePlan",
    "NoGuaranteeWarning",
    "NotSatisfiableError",
    "TreeTooLargeError",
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


def construct(
    model: BackwardModel,
    formula: Formula,
    *,
    domain: Polytope | None = None,
    ball_facets: int = 64,
    overlap: str = "auto",
    invariant_max_iter: int = 500,
    engine: str = "auto",
    max_branches: int = MAX_BRANCHES,
    max_tubes: int = MAX_TUBES,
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
        Bounded output-space polytope for complements (default:
        :func:`~hierstl.ttlt.analysis.workspace_domain`).
    ball_facets
        Facets of the polygons replacing norm balls (inputs, disturbances, predicates).
    overlap
        ``"auto"`` (default): the sequenced construction where it applies exactly, the general
        construction otherwise. ``"subsets"``: the general construction. ``"orders"``: one branch
        per completion order of overlapping reach tasks (exact for F tasks, INNER with an F G
        task; U tasks and more than ``max_branches`` orders raise :class:`OverlapError`).
        ``"refuse"``: raise :class:`OverlapError` on any overlap. ``"intersect"``: build the
        tasks separately and intersect (no guarantee; flagged UNKNOWN).
    invariant_max_iter
        Iteration cap of the maximal controlled invariant set of G_[a,∞) conjuncts.
    engine
        ``"sets"``: every operation through :mod:`hierstl.sets`. ``"planar"``: the private fast
        engine for deterministic 2-D models with invertible A and polytopic U
        (:mod:`hierstl.ttlt._planar_engine`; same operations on raw arrays, tested against
        ``"sets"``). ``"auto"`` (default): planar when applicable.
    max_branches
        Most branches of the sequenced construction (disjuncts of a top-level ∨ times
        completion orders of overlapping tasks).
    max_tubes
        Most (step, mode) tubes of the general construction.

    Returns
    -------
    TTLT
        The tree, its guarantee and the plan for online synthesis.

    Raises
    ------
    UnsupportedFormulaError
        A formula neither construction settles (unbounded F/U nested under another operator,
        callable predicates), naming the subformula.
    TreeTooLargeError
        More than ``max_tubes`` tubes (names the subformula and the count).
    ConvergenceError
        An invariant-set iteration did not converge within ``invariant_max_iter``.
    OverlapError
        Only with ``overlap="orders"``/``"refuse"`` (see above).

    Warns
    -----
    NoGuaranteeWarning
        When the tree is neither EXACT nor INNER (``overlap="intersect"``, OUTER leaves):
        ``tree.guaranteed`` is then False and the online synthesis claims nothing.
    """
    tree = _construct(model, formula, domain, ball_facets, overlap, invariant_max_iter, engine,
                      max_branches, max_tubes)
    if not tree.guaranteed:
        warnings.warn(
            f"construct: the tree of {tree.root.label!r} is flagged {tree.approximation.name}: "
            "its root set may contain states from which the formula is not satisfiable, so it "
            "guarantees nothing (tree.guaranteed is False)", NoGuaranteeWarning, stacklevel=2)
    return tree


def _construct(model: BackwardModel, formula: Formula, domain: Polytope | None,
               ball_facets: int, overlap: str, invariant_max_iter: int, engine: str,
               max_branches: int, max_tubes: int) -> TTLT:
    if not isinstance(formula, Formula):
        raise TypeError(f"construct: formula must be an STL Formula, got {type(formula).__name__}")
    if overlap not in ("auto", "subsets", "orders", "refuse", "intersect"):
        raise ValueError("construct: overlap must be 'auto', 'subsets', 'orders', 'refuse' or "
                         f"'intersect', got {overlap!r}")
    min_facets = max(3, 2 * model.n_y, 2 * model.n_u)
    if (isinstance(ball_facets, bool) or not isinstance(ball_facets, int | np.integer)
            or ball_facets < min_facets):
        raise ValueError(f"construct: argument ball_facets must be an integer >= {min_facets} "
                         f"(facets of the polygons replacing norm balls), got {ball_facets!r}")
    ball_facets = int(ball_facets)
    if domain is not None and (not isinstance(domain, Polytope) or domain.dim != model.n_y):
        raise ValueError(f"construct: domain must be a Polytope of dimension n_y = {model.n_y}")
    if engine not in ("auto", "sets", "planar"):
        raise ValueError(f"construct: engine must be 'auto', 'sets' or 'planar', got {engine!r}")
    for name, val in (("max_branches", max_branches), ("max_tubes", max_tubes)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or val < 1:
            raise ValueError(f"construct: {name} must be an integer >= 1, got {val!r}")
    limit = int(max_branches)
    f = simplify(formula if formula.is_pnf else to_pnf(formula), model.sampling_period)
    dom_flag, dom_notes = Approximation.EXACT, ()
    if domain is None:
        domain, exact_dom, note = workspace_domain(f, model.n_y, ball_facets,
                                                   model.sampling_period)
        if not exact_dom:
            dom_flag = Approximation.INNER
        if note:
            dom_notes = (note,)
    if overlap == "subsets":
        return _general(model, f, domain, ball_facets, engine, max_tubes, invariant_max_iter,
                        dom_flag, dom_notes)
    seq_overlap = "orders" if overlap == "auto" else overlap
    try:
        tree = _sequenced(model, f, domain, ball_facets, seq_overlap, invariant_max_iter, engine,
                          limit)
    except UnsupportedFormulaError as exc:
        if overlap != "auto" or isinstance(exc, TreeTooLargeError):
            raise
        why = f"sequenced construction does not apply ({exc}); general construction used"
        return _general(model, f, domain, ball_facets, engine, max_tubes, invariant_max_iter,
                        dom_flag, (*dom_notes, why))
    if overlap == "auto" and not model.robust and tree.approximation is not Approximation.EXACT \
            and _has_inexact_orders(tree):
        why = ("completion orders of overlapping tasks with an F G task are only INNER; the "
               "general construction (completion subsets) is exact")
        return _general(model, f, domain, ball_facets, engine, max_tubes, invariant_max_iter,
                        dom_flag, (*dom_notes, why))
    if dom_flag is not Approximation.EXACT or dom_notes:
        tree = _with_flag(tree, dom_flag, dom_notes)
    return tree


def _sequenced(model: BackwardModel, f: Formula, domain: Polytope | None, ball_facets: int,
               overlap: str, invariant_max_iter: int, engine: str, limit: int) -> TTLT:
    branches = _disjunctive_branches(f, limit)
    if len(branches) == 1:
        return _construct_conjunction(model, f, domain, ball_facets, overlap, invariant_max_iter,
                                      engine, limit)
    trees = [_construct_conjunction(model, b, domain, ball_facets, overlap, invariant_max_iter,
                                    engine, limit) for b in branches]
    return _disjunction_tree(model, f, trees, limit=limit)


def _has_inexact_orders(tree: TTLT) -> bool:
    plan = tree.plan
    return isinstance(plan, DisjunctionPlan) and not plan.exact_orders


def _with_flag(tree: TTLT, flag: Approximation, notes: tuple[str, ...]) -> TTLT:
    new_flag = combine(tree.approximation, flag)
    root = replace(tree.root, approximation=new_flag)
    guarantee = tree.guarantee
    if new_flag is not tree.approximation:
        guarantee = (f"{guarantee} — INNER overall: {notes[0]}" if notes else guarantee)
    return replace(tree, root=root, guarantee=guarantee, notes=(*notes, *tree.notes))


def _general(model: BackwardModel, f: Formula, domain: Polytope | None, ball_facets: int,
             engine: str, max_tubes: int, invariant_max_iter: int, flag: Approximation,
             notes: tuple[str, ...]) -> TTLT:
    planar_ok = planar_applicable(model)
    if engine == "planar" and not planar_ok:
        raise ValueError("construct: the planar engine needs a deterministic 2-D model with "
                         "invertible A and a polytopic input set")
    if planar_ok and engine != "sets":
        from ._planar_engine import PlanarEngine

        try:
            return construct_general(model, f, domain, ball_facets, PlanarEngine(model),
                                     int(max_tubes), invariant_max_iter, flag, notes)
        except ValueError as exc:
            if engine == "planar" or "bounded" not in str(exc):
                raise
            notes = (*notes, "an unbounded leaf set: set-layer engine used")
    return construct_general(model, f, domain, ball_facets, _Builder(model, ball_facets),
                             int(max_tubes), invariant_max_iter, flag, notes)


def construct_abstract(abstract: Any, formula_eps: Formula, **kw: Any) -> TTLT:
    """(a) Hierarchical approach: the tTLT of φ^ε on the deterministic abstract system Σ′."""
    return construct(BackwardModel.from_abstract(abstract), formula_eps, **kw)


def construct_concrete(concrete: Any, formula: Formula, **kw: Any) -> TTLT:
    """(b) Direct approach: the robust tTLT of φ on the concrete system Σ (p(x) as disturbance)."""
    return construct(BackwardModel.from_concrete(concrete), formula, **kw)

