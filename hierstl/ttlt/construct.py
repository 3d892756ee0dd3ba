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

from typing import Any

import numpy as np

from hierstl.sets import (
    Polytope,
)
from hierstl.stl import (
    Formula,
    to_pnf,
)

from .analysis import default_domain
from .atoms import UnsupportedFormulaError
from .branches import MAX_BRANCHES, _disjunction_tree, _disjunctive_branches
from .conjunction import _construct_conjunction
from .errors import OverlapError
from .explain import explain_unsatisfiable
from .model import BackwardModel
from .plan import DisjunctionPlan, Plan, TaskPlan
from .tree import TTLT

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



def construct_abstract(abstract: Any, formula_eps: Formula, **kw: Any) -> TTLT:
    """(a) Hierarchical approach: the tTLT of φ^ε on the deterministic abstract system Σ′."""
    return construct(BackwardModel.from_abstract(abstract), formula_eps, **kw)


def construct_concrete(concrete: Any, formula: Formula, **kw: Any) -> TTLT:
    """(b) Direct approach: the robust tTLT of φ on the concrete system Σ (p(x) as disturbance)."""
    return construct(BackwardModel.from_concrete(concrete), formula, **kw)

