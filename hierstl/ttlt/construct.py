"""tTLT construction for every PNF formula (Lemma 2.1; Algorithm 1, tTLT-Construction of [27]).

:func:`construct` builds the tree of a formula of grammar (2) (converted to PNF, then rewritten
exactly by :func:`hierstl.stl.rewrite.simplify`) by backward reachability on a
:class:`BackwardModel`. Two constructions, both reconstructions (the text of [27] is not
available; see ``docs/ttlt.md``):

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

import inspect
import warnings
from dataclasses import replace
from typing import Any

from hierstl.errors import (
    ArgumentError,
    ArgumentTypeError,
    NoGuaranteeWarning,
    TreeTooLargeError,
    UnsupportedFormulaError,
)
from hierstl.sets import Approximation, Polytope, combine
from hierstl.stl import (
    Formula,
    format_formula,
    to_pnf,
)
from hierstl.stl.rewrite import simplify

from ._set_engine import SetBuilder
from .analysis import workspace_domain
from .branches import disjunction_tree, disjunctive_branches
from .conjunction import construct_conjunction, planar_applicable
from .general import construct_general
from .model import BackwardModel
from .options import MAX_BRANCHES, MAX_TUBES, ConstructionOptions
from .plan import DisjunctionPlan
from .size import MAX_HORIZON, building, check_horizon, mode_estimate, tube_budget
from .tree import TTLT

__all__ = ["construct", "construct_abstract", "construct_concrete"]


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
    max_horizon: int = MAX_HORIZON,
) -> TTLT:
    """Build the tTLT of ``formula`` for ``model`` (see the module docstring).

    Parameters
    ----------
    model
        Backward-reachability data (:meth:`BackwardModel.from_abstract` / ``from_concrete``).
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
        ``"sets"``: every operation through :mod:`hierstl.sets`; ``"planar"``: the fast engine
        for deterministic 2-D models with invertible A and polytopic U (tested against
        ``"sets"``); ``"auto"`` (default): planar when applicable.
    max_branches
        Most branches of the sequenced construction (disjuncts of a top-level ∨ times
        completion orders of overlapping tasks).
    max_tubes
        Most tubes (step sets) of the whole tree, all branches together, counted while they
        are built (:mod:`hierstl.ttlt.size`): the construction stops at the cap.
    max_horizon
        Most steps the construction looks ahead (default :data:`~hierstl.ttlt.size.MAX_HORIZON`),
        checked first: a longer window is refused at once instead of built step by step.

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
        More than ``max_horizon`` steps (refused before building) or ``max_tubes`` tubes
        (stopped while building; names the subformula — for overlapping tasks, the tasks — and
        the count).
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
    options = ConstructionOptions(domain, ball_facets, overlap, invariant_max_iter, engine,
                                  max_branches, max_tubes, max_horizon)
    tree = _construct(model, formula, options)
    if not tree.guaranteed:
        warnings.warn(_no_guarantee(tree), NoGuaranteeWarning, stacklevel=2)
    return tree


def _no_guarantee(tree: TTLT) -> str:
    return (f"construct: the tree of {tree.root.label!r} is flagged {tree.approximation.name}: "
            "its root set may contain states from which the formula is not satisfiable, so it "
            "guarantees nothing (tree.guaranteed is False)")


def _construct(model: BackwardModel, formula: Formula, options: ConstructionOptions) -> TTLT:
    if not isinstance(formula, Formula):
        raise ArgumentTypeError(
            f"construct: formula must be an STL Formula, got {type(formula).__name__}"
        )
    options = options.checked(model.n_y, model.n_u)
    f = simplify(formula if formula.is_pnf else to_pnf(formula), model.sampling_period)
    steps = check_horizon(f, model.sampling_period, options.max_horizon)
    dom_flag = Approximation.EXACT
    dom_notes: tuple[str, ...] = ()
    if options.domain is None:
        domain, exact_dom, note = workspace_domain(f, model.n_y, options.ball_facets,
                                                   model.sampling_period)
        options = replace(options, domain=domain)
        if not exact_dom:
            dom_flag = Approximation.INNER
        if note:
            dom_notes = (note,)
    if options.overlap == "subsets":
        return _general(model, f, options, steps, dom_flag, dom_notes)
    seq = options if options.overlap != "auto" else replace(options, overlap="orders")
    try:
        tree = _sequenced(model, f, seq)
    except UnsupportedFormulaError as exc:
        if options.overlap != "auto" or isinstance(exc, TreeTooLargeError):
            raise
        why = f"sequenced construction does not apply ({exc}); general construction used"
        return _general(model, f, options, steps, dom_flag, (*dom_notes, why))
    if options.overlap == "auto" and not model.robust \
            and tree.approximation is not Approximation.EXACT and _has_inexact_orders(tree):
        why = ("completion orders of overlapping tasks with an F G task are only INNER; the "
               "general construction (completion subsets) is exact")
        return _general(model, f, options, steps, dom_flag, (*dom_notes, why))
    if dom_flag is not Approximation.EXACT or dom_notes:
        tree = _with_flag(tree, dom_flag, dom_notes)
    return tree


def _sequenced(model: BackwardModel, f: Formula, options: ConstructionOptions) -> TTLT:
    branches = disjunctive_branches(f, options.max_branches)
    with tube_budget(options.max_tubes, format_formula(f)):
        if len(branches) == 1:
            return construct_conjunction(model, f, options)
        trees = []
        for b in branches:
            with building(format_formula(b)):
                trees.append(construct_conjunction(model, b, options))
    return disjunction_tree(model, f, trees, limit=options.max_branches)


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


def _general(model: BackwardModel, f: Formula, options: ConstructionOptions, steps: int,
             flag: Approximation, notes: tuple[str, ...]) -> TTLT:
    with tube_budget(options.max_tubes, format_formula(f)):
        return _general_engine(model, f, options, steps, flag, notes)


def _general_engine(model: BackwardModel, f: Formula, options: ConstructionOptions, steps: int,
                    flag: Approximation, notes: tuple[str, ...]) -> TTLT:
    estimate = mode_estimate(f, model.sampling_period, steps)
    planar_ok = planar_applicable(model)
    if options.engine == "planar" and not planar_ok:
        raise ArgumentError("construct: the planar engine needs a deterministic 2-D model with "
                         "invertible A and a polytopic input set")
    if planar_ok and options.engine != "sets":
        from ._planar_engine import PlanarEngine

        try:
            return construct_general(model, f, PlanarEngine(model), options, flag, notes,
                                     estimate)
        except ValueError as exc:
            if options.engine == "planar" or "bounded" not in str(exc):
                raise
            notes = (*notes, "an unbounded leaf set: set-layer engine used")
    return construct_general(model, f, SetBuilder(model, options.ball_facets), options, flag,
                             notes, estimate)


def _known_options(kw: dict[str, Any], who: str) -> None:
    """Refuse a keyword that :func:`construct` does not take, naming it and those it takes."""
    known = [n for n in inspect.signature(construct).parameters if n not in ("model", "formula")]
    unknown = sorted(set(kw) - set(known))
    if unknown:
        raise ArgumentTypeError(f"{who}: unknown option {unknown[0]!r} (the options of "
                                f"construct: {', '.join(known)})")


def construct_abstract(abstract: Any, formula_eps: Formula, **kw: Any) -> TTLT:
    """(a) Hierarchical approach: the tTLT of φ^ε on the deterministic abstract system Σ′.

    Parameters
    ----------
    abstract : AbstractSystem
        The abstract system Σ′ (see :meth:`BackwardModel.from_abstract`).
    formula_eps : Formula
        The tightened formula φ^ε.
    **kw
        Keyword arguments of :func:`construct`.

    Returns
    -------
    TTLT

    Raises
    ------
    TypeError, ValueError
        From :meth:`BackwardModel.from_abstract` for an unsuitable system.
    UnsupportedFormulaError, TreeTooLargeError, ConvergenceError, OverlapError
        As :func:`construct`.
    """
    _known_options(kw, "construct_abstract")
    return construct(BackwardModel.from_abstract(abstract), formula_eps, **kw)


def construct_concrete(concrete: Any, formula: Formula, **kw: Any) -> TTLT:
    """(b) Direct approach: the robust tTLT of φ on the concrete system Σ (p(x) as disturbance).

    Parameters
    ----------
    concrete : ConcreteSystem
        The concrete system Σ (see :meth:`BackwardModel.from_concrete`).
    formula : Formula
        The specification φ.
    **kw
        Keyword arguments of :func:`construct`.

    Returns
    -------
    TTLT

    Raises
    ------
    TypeError, ValueError
        From :meth:`BackwardModel.from_concrete` for an unsuitable system.
    UnsupportedFormulaError, TreeTooLargeError, ConvergenceError, OverlapError
        As :func:`construct`.
    """
    _known_options(kw, "construct_concrete")
    return construct(BackwardModel.from_concrete(concrete), formula, **kw)

