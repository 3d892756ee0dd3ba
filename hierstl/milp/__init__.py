"""Mixed-integer synthesis of STL plans for a linear deterministic abstract system.

The second synthesis backend for Σ′ (Remark 4.1 of the paper: "a mixed integer program
formulation in [22] when φ is bounded can be used"). Given a linear abstract system
``z⁺ = A z + B v + c``, ``q = C z``, ``v ∈ U′`` (a polytope) and a PNF formula (usually φ^ε of
Section IV), :class:`StlMilp` builds **once** a mixed-integer linear program over the horizon of
the formula and solves it with HiGHS for any initial state z₀.

Encoding (Sadraddini & Belta [22]; Raman et al.)
------------------------------------------------
Every (subformula, time step) pair that the robust semantics (Definition 2.2) reads gets a
continuous variable r that is a **lower bound** of its robustness:

* affine atom ``±(a·q + b) − m``: ``r ≤ ±(a·C z_k + b) − m`` (exact value at the optimum);
* region atom (polytope membership, ``g = min_i (b̂_i − Â_i q)``): ``r ≤ b̂_i − Â_i C z_k − m``
  for every facet; a negated region (``max_i``) is a disjunction over its facets;
* ∧ (and G_I, the closed-range part of U_I, R_I's outer min): ``r ≤ r_j`` for every operand;
* ∨ (and F_I, U_I's outer max, R_I's inner max): binaries ``b_j`` with ``Σ b_j ≥ 1`` and
  ``r ≤ r_j + M_j (1 − b_j)``, where ``M_j = ub(r) − lb(r_j)`` comes from interval bounds of
  the reachable states (no global big-M constant);
* windows Ω(τ_k + a, τ_k + b) are turned into step ranges with :meth:`Interval.steps`
  (uniform sampling only), exactly as :mod:`hierstl.stl.semantics` does.

Since PNF robustness is monotone in the atom values, every feasible point has
``r_root ≤ ρ^φ(q, 0)``, and for a fixed trajectory the largest feasible ``r_root`` *equals*
ρ^φ(q, 0) (each chain of ``≤`` can be made tight). Hence:

* ``objective="robustness"`` (default): maximize r_root; the optimum is max over plans of
  ρ^φ(q, 0), and the reported ``milp_robustness`` equals the recomputed ρ of the plan up to the
  MIP gap (``mip_rel_gap``, ``mip_abs_gap``) and the primal feasibility tolerance.
  A dual bound < 0 *certifies* that no plan satisfies φ from z₀ (within the horizon).
* ``objective="feasibility"``: require ``r_root ≥ min_robustness`` and minimize the input
  L1 norm Σ_k ‖v_k‖₁ (``input_weight=0``: any such plan); ``milp_robustness`` is then only a
  lower bound of the plan's ρ. Proving the least norm optimal is slow on Section V-sized
  problems (the plan returned at the time limit is still a valid satisfying plan; ``status``
  says so).

Norm-ball atoms (``r − ‖q − c‖``) are replaced by a **polygonal inner approximation** (for
n_y ≤ 2; refused above): ``‖x‖ ≤ sec(π/n) max_j d_j·x`` (n directions, regular n-gon) gives a
lower bound of ``r − ‖x‖`` whose zero level set is the n-gon inscribed in the ball, and
``‖x‖ ≥ max_j d_j·x`` gives a lower bound of ``‖x‖ − r`` (complement of the circumscribed
n-gon). Satisfaction stays sound; the reported robustness is then a lower bound of the true one
(``approximation = INNER``; the gap is at most ``(sec(π/n) − 1)·‖q − c‖`` resp.
``(1 − cos(π/n))·‖q − c‖``). Callable (non-affine) predicates are refused.

Unbounded formulas
------------------
A formula with an unbounded interval (e.g. the Section V safety conjunct G_[0,∞)) is refused
with :class:`UnboundedFormulaError` naming the subformula, unless ``terminal="hold"``: the plan
then ends at an **equilibrium** of Σ′ (``(A − I) z_N + B v̄ + c = 0`` for some ``v̄ ∈ U′``) which
is held forever (v_k = v̄ for k ≥ N). On such an infinite, eventually constant trajectory the
robustness of every subformula at a step j ≥ N equals its value at N (shift invariance), so
every window — bounded or not — is encoded exactly on the finite set of steps ≤ N. The plan is
then a certificate for the *infinite* trajectory (checked by the oracle on a trace padded with
the constant tail).

Implied constraints
-------------------
A top-level conjunct G_I ψ (or a plain top-level atom, at k = 0) whose ψ is a conjunction of
affine atoms and non-negated region atoms holds Boolean-wise on every satisfying plan, so
``ψ(z_k)`` (a polyhedron) is imposed as a hard constraint for k ∈ I, and its bounding box clips
the interval bounds of the states (much smaller big-M constants; e.g. the workspace X of
Section V). No satisfying plan is lost: the maximal robustness is unchanged when it is ≥ 0,
and "unsatisfiable" certificates stay valid; a *negative* optimum is then the best robustness
among plans that meet those conjuncts. ``implied_constraints=False`` switches this off.

Receding horizon
----------------
The model is built once per (system, formula). :meth:`StlMilp.solve` only changes column and
row bounds: z₀ is fixed through the bounds of its columns; for a re-plan at step k the realized
past states z_0 … z_k are fixed by bounds and the dynamics rows of the past are relaxed. The
interval bounds behind the big-M constants are computed for ``initial_set`` (or the first z₀);
a state outside them triggers a rebuild (counted in :attr:`StlMilp.rebuilds`). For the
deterministic abstract system the open-loop plan computed once at k = 0 is already exact, so
:class:`MilpController` re-solves only if it is fed a state that differs from its plan.

Solver: HiGHS through ``highspy`` directly (not ``scipy.optimize.milp``), because ``highspy``
keeps the model in memory so re-solves change bounds instead of rebuilding, and it exposes the
MIP dual bound used to certify infeasibility.

Modules: :mod:`~hierstl.milp.results` (plans, sizes, errors), :mod:`~hierstl.milp.encoding`
(model builder, robustness encoding, implied constraints, state bounds),
:mod:`~hierstl.milp.program` (:class:`StlMilp`: build once, solve by bounds) and
:mod:`~hierstl.milp.controllers` (online synthesizer and controllers).

Layering: imports :mod:`hierstl.stl` and :mod:`hierstl.sets` only (the abstract system is
duck-typed: an ``AbstractSystem`` with ``affine`` dynamics).
"""

from .controllers import (
    MilpController,
    MilpHierarchicalController,
    MilpProgress,
    MilpStepInfo,
    MilpSynthesizer,
)
from .program import StlMilp, milp_initialize
from .results import MilpPlan, MilpStats

__all__ = [
    "MilpController",
    "MilpHierarchicalController",
    "MilpProgress",
    "MilpStepInfo",
    "MilpSynthesizer",
    "MilpPlan",
    "MilpStats",
    "StlMilp",
    "milp_initialize",
]
