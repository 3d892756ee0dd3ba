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

Layering: imports :mod:`hierstl.stl` and :mod:`hierstl.sets` only (the abstract system is
duck-typed: an ``AbstractSystem`` with ``affine`` dynamics).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import highspy
import numpy as np
from scipy import sparse

from hierstl.sets import Approximation, Polytope
from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    Eventually,
    FalseFormula,
    Formula,
    NormBallFunction,
    Or,
    RegionFunction,
    Release,
    TrueFormula,
    Until,
    format_formula,
)

__all__ = [
    "MilpController",
    "MilpHierarchicalController",
    "MilpProgress",
    "MilpStepInfo",
    "MilpSynthesizer",
    "MilpError",
    "MilpInfeasibleError",
    "MilpPlan",
    "MilpStats",
    "StlMilp",
    "UnboundedFormulaError",
    "milp_initialize",
]

_INF = math.inf
#: Matrix coefficients with |a| ≤ _TINY are dropped (HiGHS would drop them below 1e-9 anyway;
#: with states of magnitude ≤ 1e3 this changes a row by ≤ 1e-9, below the solver tolerance).
_TINY = 1e-12
#: HiGHS primal and MIP feasibility tolerance (the MIP default 1e-6 would let r_root exceed the
#: robustness it bounds by 1e-6).
_FEAS_TOL = 1e-9


class MilpError(ValueError):
    """Bad input to the MILP backend (the message names the argument or subformula)."""


class UnboundedFormulaError(MilpError):
    """The formula has an unbounded interval and ``terminal="hold"`` was not requested."""


class MilpInfeasibleError(RuntimeError):
    """No plan satisfies the formula from the given initial state (or none was found).

    Attributes
    ----------
    formula : str
        The formula (text form).
    reason : str
        ``"certified"`` (the MIP dual bound, an upper bound on max ρ, is < the required
        robustness, or the constraints of Σ′ alone are infeasible) or ``"inconclusive"``
        (time limit reached without a certificate).
    best_robustness : float
        Best robustness found (−inf if none).
    dual_bound : float
        Upper bound on the achievable robustness (robustness objective), if known.
    """

    def __init__(
        self, message: str, formula: str, reason: str, best_robustness: float, dual_bound: float
    ) -> None:
        super().__init__(message)
        self.formula = formula
        self.reason = reason
        self.best_robustness = best_robustness
        self.dual_bound = dual_bound


@dataclass(frozen=True, eq=False)
class MilpStats:
    """Size of the mixed-integer program and the time it took to build it."""

    n_continuous: int
    n_binary: int
    n_rows: int
    n_nonzeros: int
    horizon_steps: int
    build_time_s: float


@dataclass(frozen=True, eq=False)
class MilpPlan:
    """An open-loop plan of Σ′ (steps 0 … N; with ``hold`` the state z_N is held forever).

    Attributes
    ----------
    times : (N+1,) array
        τ_k = k·Δ.
    z, q : (N+1, n_z), (N+1, n_y) arrays
        Planned states and outputs.
    v : (N, n_v) array
        Planned inputs.
    hold_input : (n_v,) array or None
        The equilibrium input v̄ applied for k ≥ N (``terminal="hold"``).
    milp_robustness : float
        Value of the root robustness variable: a lower bound of ρ^φ(q, 0), equal to it at the
        optimum of ``objective="robustness"`` with exact (affine/region) atoms.
    robustness : float
        ρ^φ(q, 0) recomputed by :meth:`Formula.robustness` (independent oracle) on the plan
        (padded with the constant tail when ``hold``).
    satisfied : bool
        :meth:`Formula.satisfied` (Boolean semantics, Definition 2.1) of the same trace.
    dual_bound : float
        Upper bound on max ρ reported by HiGHS (robustness objective; ``nan`` otherwise).
    status : str
        HiGHS model status.
    solve_time_s : float
        HiGHS run time of this solve.
    approximation : Approximation
        EXACT, or INNER when norm atoms were replaced by polygons (robustness is then a lower
        bound; satisfaction remains sound).
    """

    times: np.ndarray
    z: np.ndarray
    q: np.ndarray
    v: np.ndarray
    hold_input: np.ndarray | None
    milp_robustness: float
    robustness: float
    satisfied: bool
    dual_bound: float
    status: str
    solve_time_s: float
    approximation: Approximation

    @property
    def horizon_steps(self) -> int:
        """N, the number of planned input steps."""
        return int(self.v.shape[0])

    def input_at(self, k: int) -> np.ndarray:
        """v_k of the plan (v̄ for k ≥ N with ``hold``)."""
        if k < 0:
            raise MilpError(f"input_at: step k must be >= 0, got {k}")
        if k < self.v.shape[0]:
            return self.v[k].copy()
        if self.hold_input is not None:
            return self.hold_input.copy()
        raise MilpError(
            f"input_at: step {k} is past the plan horizon N = {self.v.shape[0]} of a bounded "
            "formula (no terminal hold)"
        )


# -- helpers ------------------------------------------------------------------------------------
def _subformula_text(f: Formula) -> str:
    try:
        return format_formula(f)
    except Exception:  # pragma: no cover - printing must never hide the real error
        return repr(f)


def _as_polytope(S: Any, what: str) -> Polytope:
    if isinstance(S, Polytope):
        if S.is_empty():
            raise MilpError(f"{what} is empty")
        if not S.is_bounded():
            raise MilpError(f"{what} is unbounded; the MILP needs a compact polytope")
        return S
    kind = type(S).__name__
    hint = " (use Ball.inner_polytope(n): a sound inner approximation)" if kind == "Ball" else ""
    raise MilpError(f"{what} must be a hierstl.sets.Polytope, got a {kind}{hint}")


def _box_of(S: Any, n: int, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Outer box of a point, a Polytope, a Ball (anything with ``bounds()`` or ``bounding_box``)."""
    if isinstance(S, Polytope):
        if S.is_empty():
            raise MilpError(f"{what} is empty")
        lo, hi = S.bounds()
    elif hasattr(S, "bounding_box"):
        lo, hi = S.bounding_box().bounds()
    else:
        p = np.asarray(S, dtype=float).reshape(-1)
        lo, hi = p, p
    lo = np.asarray(lo, dtype=float).reshape(-1)
    hi = np.asarray(hi, dtype=float).reshape(-1)
    if lo.shape != (n,):
        raise MilpError(f"{what} has dimension {lo.shape[0]}, the abstract state has {n}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise MilpError(f"{what} is unbounded; give a bounded set of initial states")
    return lo, hi


def _directions(n: int) -> np.ndarray:
    ang = 2.0 * np.pi * np.arange(n) / n
    return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def _horizon_steps(f: Formula, period: float, hold: bool) -> int:
    """Largest step offset the robust semantics of ``f`` reads (unbounded b → a under hold)."""
    if isinstance(f, (Atom, TrueFormula, FalseFormula)):
        return 0
    if isinstance(f, (And, Or)):
        return max(_horizon_steps(c, period, hold) for c in f.children)
    if isinstance(f, (Eventually, Always, Until, Release)):
        lo, hi = f.interval.steps(period)
        if not f.interval.bounded:
            if not hold:
                raise UnboundedFormulaError(
                    f"the MILP backend needs a bounded formula: subformula "
                    f"'{_subformula_text(f)}' has the unbounded interval {f.interval}; bound it "
                    "or pass terminal='hold' (plan to an equilibrium of the abstract system and "
                    "hold it)"
                )
            hi = lo
        reach = max(int(hi), int(lo))
        return reach + max(_horizon_steps(c, period, hold) for c in f.children)
    raise MilpError(
        f"the MILP backend accepts PNF formulas only; got node {type(f).__name__} in "
        f"'{_subformula_text(f)}' (call formula.to_pnf())"
    )


class _Builder:
    """Collects columns and rows of the MILP (sparse triplets)."""

    def __init__(self) -> None:
        self.lb: list[float] = []
        self.ub: list[float] = []
        self.cost: list[float] = []
        self.integer: list[bool] = []
        self.rows_i: list[np.ndarray] = []
        self.rows_j: list[np.ndarray] = []
        self.rows_v: list[np.ndarray] = []
        self.row_lo: list[float] = []
        self.row_hi: list[float] = []

    @property
    def n_cols(self) -> int:
        return len(self.lb)

    @property
    def n_rows(self) -> int:
        return len(self.row_lo)

    def cols(self, n: int, lb: Any, ub: Any, integer: bool = False) -> np.ndarray:
        start = self.n_cols
        self.lb.extend(np.broadcast_to(np.asarray(lb, float), (n,)).tolist())
        self.ub.extend(np.broadcast_to(np.asarray(ub, float), (n,)).tolist())
        self.cost.extend([0.0] * n)
        self.integer.extend([integer] * n)
        return np.arange(start, start + n)

    def row(self, cols: Any, vals: Any, lo: float, hi: float) -> int:
        r = self.n_rows
        cols = np.asarray(cols, dtype=np.int64).reshape(-1)
        vals = np.asarray(vals, dtype=float).reshape(-1)
        keep = np.abs(vals) > _TINY
        self.rows_i.append(np.full(int(keep.sum()), r, dtype=np.int64))
        self.rows_j.append(cols[keep])
        self.rows_v.append(vals[keep])
        self.row_lo.append(lo)
        self.row_hi.append(hi)
        return r

    def rows(self, A: np.ndarray, cols: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Rows ``lo ≤ A x[cols] ≤ hi`` (dense A, one row per line)."""
        A = np.asarray(A, dtype=float)
        first = self.n_rows
        m = A.shape[0]
        ii, jj = np.nonzero(np.abs(A) > _TINY)
        self.rows_i.append(first + ii.astype(np.int64))
        self.rows_j.append(np.asarray(cols, dtype=np.int64)[jj])
        self.rows_v.append(A[ii, jj])
        self.row_lo.extend(np.broadcast_to(np.asarray(lo, float), (m,)).tolist())
        self.row_hi.extend(np.broadcast_to(np.asarray(hi, float), (m,)).tolist())
        return np.arange(first, first + m)

    def matrix(self) -> sparse.csc_matrix:
        i = np.concatenate(self.rows_i) if self.rows_i else np.zeros(0, np.int64)
        j = np.concatenate(self.rows_j) if self.rows_j else np.zeros(0, np.int64)
        v = np.concatenate(self.rows_v) if self.rows_v else np.zeros(0)
        return sparse.csc_matrix((v, (i, j)), shape=(self.n_rows, self.n_cols))


# -- the program --------------------------------------------------------------------------------
class StlMilp:
    """Mixed-integer program "find v_0 … v_{N−1} ∈ U′ such that κ(z) ⊨ φ" for linear Σ′.

    Built once; :meth:`solve` changes only bounds. Not a value type: it owns a HiGHS model
    (solving mutates solver state, never the problem definition).

    Parameters
    ----------
    system : AbstractSystem
        A linear abstract system (``AbstractSystem.from_affine``): ``z⁺ = A z + B v + c``,
        ``q = C z``, ``U′`` a bounded :class:`~hierstl.sets.Polytope`, uniform sampling period.
    formula : Formula
        A PNF formula over the outputs q (pass φ^ε, e.g. ``formula.tighten(eps)``, or use
        :func:`milp_initialize`). Atoms: affine, region, norm ball (n_y ≤ 2, polygonal).
    objective : {"robustness", "feasibility"}
        Maximize ρ (default) or require ρ ≥ ``min_robustness`` and minimize Σ‖v_k‖₁.
    terminal : {"none", "hold"}
        ``"hold"`` allows unbounded intervals by ending at a held equilibrium (module docstring).
    horizon_steps : int, optional
        N; default: the formula's horizon in steps (the largest step offset its semantics reads;
        with ``hold`` an unbounded interval counts with its left end).
    initial_set : Polytope, Ball or point, optional
        Every z₀ you will pass lies in it; only used for the interval bounds behind the big-M
        constants (default: the first z₀; a z₀ outside triggers a rebuild).
    input_weight : float, optional
        Weight of the input L1 norm Σ‖v_k‖₁ in the objective: subtracted from ρ for
        ``"robustness"`` (default 0), minimized for ``"feasibility"`` (default 1; 0 gives a
        pure feasibility problem — any plan with ρ ≥ ``min_robustness``, usually much faster).
    min_robustness : float
        Required root robustness in the feasibility objective (default 1e-6 > 0, so the plan
        satisfies φ robustly despite the solver's feasibility tolerance).
    norm_sides : int
        Number of polygon sides for norm-ball atoms (≥ 4).
    time_limit : float
        HiGHS time limit per solve, seconds.
    mip_rel_gap, mip_abs_gap : float
        HiGHS optimality gaps.
    implied_constraints : bool
        Impose the polyhedral safety conjuncts as hard constraints (default; module docstring).
    """

    def __init__(
        self,
        system: Any,
        formula: Formula,
        *,
        objective: str = "robustness",
        terminal: str = "none",
        horizon_steps: int | None = None,
        initial_set: Any = None,
        input_weight: float | None = None,
        min_robustness: float = 1e-6,
        norm_sides: int = 32,
        time_limit: float = 60.0,
        mip_rel_gap: float = 1e-7,
        mip_abs_gap: float = 1e-7,
        implied_constraints: bool = True,
    ) -> None:
        if not isinstance(formula, Formula):
            raise MilpError(f"argument formula: expected a hierstl.stl Formula, got {formula!r}")
        if not formula.is_pnf:
            raise MilpError(
                f"argument formula: '{_subformula_text(formula)}' is not in PNF; call to_pnf()"
            )
        if objective not in ("robustness", "feasibility"):
            raise MilpError(
                f"argument objective: expected 'robustness' or 'feasibility', got {objective!r}"
            )
        if terminal not in ("none", "hold"):
            raise MilpError(f"argument terminal: expected 'none' or 'hold', got {terminal!r}")
        if not (isinstance(norm_sides, int) and norm_sides >= 4):
            raise MilpError(f"argument norm_sides: expected an int >= 4, got {norm_sides!r}")
        if input_weight is None:
            input_weight = 1.0 if objective == "feasibility" else 0.0
        for name, val in (("input_weight", input_weight), ("time_limit", time_limit),
                          ("mip_rel_gap", mip_rel_gap), ("mip_abs_gap", mip_abs_gap)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val >= 0):
                raise MilpError(f"argument {name}: expected a finite number >= 0, got {val!r}")
        if not (isinstance(min_robustness, (int, float)) and math.isfinite(min_robustness)):
            raise MilpError(f"argument min_robustness: expected a finite number, got "
                            f"{min_robustness!r}")
        dyn = getattr(system, "affine", None)
        if dyn is None:
            raise MilpError(
                "argument system: the MILP backend needs a linear abstract system "
                "(AbstractSystem.from_affine(AffineDynamics(A, B, c=..., C=...), U', period))"
            )
        period = getattr(system, "sampling_period", None)
        if np.ndim(period) != 0:
            raise MilpError("argument system: the MILP backend needs a uniform sampling period")
        self.system = system
        self.formula = formula
        self.objective = objective
        self.terminal = terminal
        self.period = float(period)
        self.A = np.asarray(dyn.A, float)
        self.B = np.asarray(dyn.B, float)
        self.c = np.asarray(dyn.c, float)
        self.C = np.asarray(dyn.C, float)
        self.n_z, self.n_v, self.n_y = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        self.U = _as_polytope(system.V, "U' (the abstract input set, system.V)")
        if self.U.dim != self.n_v:
            raise MilpError(f"U' has dimension {self.U.dim}, the abstract input has {self.n_v}")
        self.input_weight = float(input_weight)
        self.min_robustness = float(min_robustness)
        self.norm_sides = norm_sides
        self.time_limit = float(time_limit)
        self.mip_rel_gap = float(mip_rel_gap)
        self.mip_abs_gap = float(mip_abs_gap)
        needed = _horizon_steps(formula, self.period, terminal == "hold")
        if horizon_steps is None:
            N = max(needed, 1)
        else:
            if not (isinstance(horizon_steps, int) and horizon_steps >= 1):
                raise MilpError(f"argument horizon_steps: expected an int >= 1, got "
                                f"{horizon_steps!r}")
            if horizon_steps < needed and terminal != "hold":
                raise MilpError(
                    f"argument horizon_steps: {horizon_steps} < {needed}, the number of steps "
                    f"the semantics of '{_subformula_text(formula)}' reads"
                )
            N = horizon_steps
        self.N = N
        self._check_atoms()
        self._implied_rows = self._implied() if implied_constraints else []
        self.rebuilds = 0
        self._box0 = None if initial_set is None else _box_of(initial_set, self.n_z,
                                                               "argument initial_set")
        self._anchors: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._model: highspy.Highs | None = None
        self.stats: MilpStats | None = None
        if self._box0 is not None:
            self._build()

    # -- validation ------------------------------------------------------------------------
    def _check_atoms(self) -> None:
        for atom in self.formula.atoms():
            fn = atom.function
            text = _subformula_text(atom)
            if not isinstance(fn, (AffineFunction, RegionFunction, NormBallFunction)):
                raise MilpError(
                    f"atom '{text}': predicate {fn.describe()} is neither affine nor polytopic; "
                    "the MILP backend accepts AffineFunction, RegionFunction and NormBallFunction"
                )
            try:
                fn.check_dimension(self.n_y)
            except ValueError as exc:
                raise MilpError(f"atom '{text}': {exc}") from None
            if isinstance(fn, NormBallFunction) and self.n_y > 2:
                raise MilpError(
                    f"atom '{text}': norm-ball atoms are encoded by a polygon for n_y <= 2 only "
                    f"(outputs have n_y = {self.n_y}); use a RegionFunction"
                )

    @property
    def approximation(self) -> Approximation:
        """EXACT, or INNER if some atom is a norm ball (polygonal inner approximation)."""
        if any(isinstance(a.function, NormBallFunction) for a in self.formula.atoms()):
            return Approximation.INNER
        return Approximation.EXACT

    # -- interval bounds -------------------------------------------------------------------
    def _implied(self) -> list[tuple[int, int, np.ndarray, np.ndarray, str]]:
        """Polyhedral state constraints every satisfying plan meets (module docstring).

        Top-level conjuncts G_I ψ (and plain atoms, at k = 0) with ψ a conjunction of affine
        atoms and non-negated region atoms give ``H z_k ≤ h`` for the steps k of I.
        """
        f = self.formula
        conj = list(f.children) if isinstance(f, And) else [f]
        out = []
        for c in conj:
            if isinstance(c, Always):
                lo, hi = c.interval.steps(self.period)
                k0, k1 = int(lo), (self.N if not c.interval.bounded else min(int(hi), self.N))
                body = c.child
            else:
                k0, k1, body = 0, 0, c
            atoms = list(body.children) if isinstance(body, And) else [body]
            rows, rhs = [], []
            for a in atoms:
                if not isinstance(a, Atom):
                    continue
                fn, sgn, m = a.function, (-1.0 if a.negated else 1.0), a.margin
                if isinstance(fn, AffineFunction):
                    vec = np.zeros(self.n_y)
                    vec[: len(fn.a)] = fn.a
                    rows.append(-sgn * (self.C.T @ vec))
                    rhs.append(sgn * fn.b - m)
                elif isinstance(fn, RegionFunction) and not a.negated:
                    An, bn = fn.normalized
                    rows.extend(An @ self.C)
                    rhs.extend(bn - m)
            if rows and k0 <= k1:
                out.append((k0, k1, np.asarray(rows), np.asarray(rhs), _subformula_text(c)))
        return out

    def _state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Boxes containing every reachable z_k, k = 0 … N, that meets the implied constraints
        (interval arithmetic, clipped by the constraints' bounding boxes)."""
        ulo, uhi = self.U.bounds()
        umid, urad = (uhi + ulo) / 2, (uhi - ulo) / 2
        absA, absB = np.abs(self.A), np.abs(self.B)
        clo = np.full((self.N + 1, self.n_z), -np.inf)
        chi = np.full((self.N + 1, self.n_z), np.inf)
        for k0, k1, H, h, _ in self._implied_rows:
            blo, bhi = Polytope(H, h).bounds()
            clo[k0 : k1 + 1] = np.maximum(clo[k0 : k1 + 1], blo)
            chi[k0 : k1 + 1] = np.minimum(chi[k0 : k1 + 1], bhi)
        lo = np.full((self.N + 1, self.n_z), np.inf)
        hi = np.full((self.N + 1, self.n_z), -np.inf)
        anchors = [(0, *self._box0)] + self._anchors
        for k0, alo, ahi in anchors:
            mid, rad = (ahi + alo) / 2, (ahi - alo) / 2
            for k in range(k0, self.N + 1):
                l_k = np.maximum(mid - rad, clo[k]) if k > k0 else mid - rad
                u_k = np.minimum(mid + rad, chi[k]) if k > k0 else mid + rad
                if np.any(l_k > u_k):
                    break  # this anchor cannot meet the implied constraints at step k
                lo[k] = np.minimum(lo[k], l_k)
                hi[k] = np.maximum(hi[k], u_k)
                mid, rad = (u_k + l_k) / 2, (u_k - l_k) / 2
                mid = self.A @ mid + self.B @ umid + self.c
                rad = absA @ rad + absB @ urad
        empty = np.flatnonzero(np.any(lo > hi, axis=1))
        if empty.size:
            text = _subformula_text(self.formula)
            raise MilpInfeasibleError(
                f"'{text}' is unsatisfiable from the initial states considered: no trajectory "
                f"meets the safety conjuncts at step {int(empty[0])}", text, "certified",
                -_INF, -_INF)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise MilpError("state bounds overflowed (unstable abstract dynamics over the horizon)")
        # guard against rounding in the big-M constants
        pad = 1e-9 * (1.0 + np.abs(lo) + np.abs(hi))
        return lo - pad, hi + pad

    # -- building --------------------------------------------------------------------------
    def _build(self) -> None:
        t0 = time.perf_counter()
        N, nz, nv = self.N, self.n_z, self.n_v
        zlo, zhi = self._state_bounds()
        self._zlo, self._zhi = zlo, zhi
        ulo, uhi = self.U.bounds()
        bld = _Builder()
        self._b = bld
        self.z_cols = bld.cols((N + 1) * nz, zlo.reshape(-1), zhi.reshape(-1)).reshape(N + 1, nz)
        self.v_cols = bld.cols(N * nv, np.tile(ulo, N), np.tile(uhi, N)).reshape(N, nv)
        # dynamics: z_{k+1} − A z_k − B v_k = c
        Dk = np.hstack([np.eye(nz), -self.A, -self.B])
        self.dyn_rows = np.empty((N, nz), dtype=np.int64)
        for k in range(N):
            cols = np.concatenate([self.z_cols[k + 1], self.z_cols[k], self.v_cols[k]])
            self.dyn_rows[k] = bld.rows(Dk, cols, self.c, self.c)
        # inputs in U′
        HU, hU = np.asarray(self.U.A), np.asarray(self.U.b)
        box_rows = _is_box(HU)
        if not box_rows:
            for k in range(N):
                bld.rows(HU, self.v_cols[k], -np.inf, hU)
        for k0, k1, H, h, _ in self._implied_rows:
            for k in range(k0, k1 + 1):
                bld.rows(H, self.z_cols[k], -np.inf, h)
        self.hold_cols = None
        if self.terminal == "hold":
            self.hold_cols = bld.cols(nv, ulo, uhi)
            if not box_rows:
                bld.rows(HU, self.hold_cols, -np.inf, hU)
            M = np.hstack([self.A - np.eye(nz), self.B])
            bld.rows(M, np.concatenate([self.z_cols[N], self.hold_cols]), -self.c, -self.c)
        # input L1 norm
        if self.input_weight > 0:
            s = bld.cols(N * nv, 0.0, np.tile(np.maximum(np.abs(ulo), np.abs(uhi)), N))
            vflat = self.v_cols.reshape(-1)
            for i in range(N * nv):
                bld.row([s[i], vflat[i]], [1.0, -1.0], 0.0, np.inf)
                bld.row([s[i], vflat[i]], [1.0, 1.0], 0.0, np.inf)
            w = self.input_weight
            for i in s:
                bld.cost[i] = w
        # robustness
        self._cache: dict[tuple[int, int], Any] = {}
        self._atom_cache: dict[tuple[Any, int], Any] = {}
        self._keep = [self.formula]  # keep ids alive
        root = self._enc(self.formula, 0)
        text = _subformula_text(self.formula)
        if root == -_INF:
            raise MilpInfeasibleError(
                f"the formula '{text}' is unsatisfiable on any trajectory (a window selects no "
                "sample)", text, "certified", -_INF, -_INF)
        self.root_col = None
        self.root_row = None
        if root != _INF:
            self.root_col = int(root)
            if self.objective == "robustness":
                bld.cost[self.root_col] -= 1.0
            else:
                self.root_row = bld.row([self.root_col], [1.0], self.min_robustness, np.inf)
        self._push_model()
        self.stats = MilpStats(
            n_continuous=int(bld.n_cols - sum(bld.integer)),
            n_binary=int(sum(bld.integer)),
            n_rows=bld.n_rows,
            n_nonzeros=int(sum(len(v) for v in bld.rows_v)),
            horizon_steps=N,
            build_time_s=time.perf_counter() - t0,
        )

    def _push_model(self) -> None:
        bld = self._b
        A = bld.matrix()
        lp = highspy.HighsLp()
        lp.num_col_ = bld.n_cols
        lp.num_row_ = bld.n_rows
        lp.col_cost_ = np.asarray(bld.cost)
        self._col_lb = np.asarray(bld.lb)
        self._col_ub = np.asarray(bld.ub)
        self._row_lb = np.asarray(bld.row_lo)
        self._row_ub = np.asarray(bld.row_hi)
        inf = highspy.kHighsInf
        lp.col_lower_ = np.where(np.isinf(self._col_lb), -inf, self._col_lb)
        lp.col_upper_ = np.where(np.isinf(self._col_ub), inf, self._col_ub)
        lp.row_lower_ = np.where(np.isinf(self._row_lb), -inf, self._row_lb)
        lp.row_upper_ = np.where(np.isinf(self._row_ub), inf, self._row_ub)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr.astype(np.int32)
        lp.a_matrix_.index_ = A.indices.astype(np.int32)
        lp.a_matrix_.value_ = A.data
        lp.a_matrix_.num_col_ = bld.n_cols
        lp.a_matrix_.num_row_ = bld.n_rows
        lp.integrality_ = [
            highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
            for i in bld.integer
        ]
        h = _new_highs()
        h.setOptionValue("time_limit", self.time_limit)
        h.setOptionValue("mip_rel_gap", self.mip_rel_gap)
        h.setOptionValue("mip_abs_gap", self.mip_abs_gap)
        h.setOptionValue("mip_feasibility_tolerance", _FEAS_TOL)
        h.setOptionValue("primal_feasibility_tolerance", _FEAS_TOL)
        h.setOptionValue("random_seed", 0)
        h.setOptionValue("threads", 1)
        status = h.passModel(lp)
        if status == highspy.HighsStatus.kError:
            raise RuntimeError(f"HiGHS refused the model (status {status})")
        self._model = h
        self._fixed_until = -1  # z_0 … z_{fixed_until} fixed by bounds

    # -- robustness encoding ---------------------------------------------------------------
    def _t(self, k: int) -> int:
        """Clamp a step to N under the terminal hold (constant tail)."""
        if k > self.N:
            if self.terminal == "hold":
                return self.N
            raise AssertionError("step past the horizon in a bounded encoding")  # pragma: no cover
        return k

    def _enc(self, f: Formula, k: int) -> Any:
        k = self._t(k)
        key = (id(f), k)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        out = self._enc_raw(f, k)
        self._cache[key] = out
        return out

    def _window(self, f: Any, k: int) -> list[int]:
        lo, hi = f.interval.steps(self.period)
        if not f.interval.bounded:
            top = max(k + lo, self.N)
        else:
            top = k + int(hi)
        if top < k + lo:
            return []
        return sorted({self._t(j) for j in range(k + lo, top + 1)})

    def _enc_raw(self, f: Formula, k: int) -> Any:
        if isinstance(f, TrueFormula):
            return _INF
        if isinstance(f, FalseFormula):
            return -_INF
        if isinstance(f, Atom):
            return self._atom(f, k)
        if isinstance(f, And):
            return self._and([self._enc(c, k) for c in f.children])
        if isinstance(f, Or):
            return self._or([self._enc(c, k) for c in f.children])
        if isinstance(f, Eventually):
            return self._or([self._enc(f.child, j) for j in self._window(f, k)])
        if isinstance(f, Always):
            return self._and([self._enc(f.child, j) for j in self._window(f, k)])
        if isinstance(f, (Until, Release)):
            win = self._window(f, k)
            terms = []
            for j in win:
                left = [self._enc(f.left, i) for i in sorted({self._t(i) for i in range(k, j + 1)})]
                right = self._enc(f.right, j)
                if isinstance(f, Until):
                    terms.append(self._and([right, *left]))
                else:
                    terms.append(self._or([right, *left]))
            return self._or(terms) if isinstance(f, Until) else self._and(terms)
        raise MilpError(f"unsupported node {type(f).__name__} in '{_subformula_text(f)}'")

    def _bounds_of(self, col: int) -> tuple[float, float]:
        return self._b.lb[col], self._b.ub[col]

    def _and(self, vals: list[Any]) -> Any:
        if any(v == -_INF for v in vals if isinstance(v, float)):
            return -_INF
        cols = sorted({int(v) for v in vals if not isinstance(v, float)})
        if not cols:
            return _INF
        if len(cols) == 1:
            return cols[0]
        lbs = [self._b.lb[c] for c in cols]
        ubs = [self._b.ub[c] for c in cols]
        r = int(self._b.cols(1, min(lbs), min(ubs))[0])
        for c in cols:
            self._b.row([r, c], [1.0, -1.0], -np.inf, 0.0)
        return r

    def _or(self, vals: list[Any]) -> Any:
        if any(v == _INF for v in vals if isinstance(v, float)):
            return _INF
        cols = sorted({int(v) for v in vals if not isinstance(v, float)})
        if not cols:
            return -_INF
        if len(cols) == 1:
            return cols[0]
        lbs = [self._b.lb[c] for c in cols]
        ubs = [self._b.ub[c] for c in cols]
        lb_r, ub_r = max(lbs), max(ubs)
        r = int(self._b.cols(1, lb_r, ub_r)[0])
        bins = self._b.cols(len(cols), 0.0, 1.0, integer=True)
        for c, b, lbc in zip(cols, bins, lbs, strict=True):
            M = max(ub_r - lbc, 0.0)
            # r − x_c + M b ≤ M
            self._b.row([r, c, int(b)], [1.0, -1.0, M], -np.inf, M)
        self._b.row(bins, np.ones(len(cols)), 1.0, np.inf)
        return r

    def _affine_var(self, coef_z: np.ndarray, const: float, k: int) -> int:
        """A column r with r ≤ coef_z·z_k + const, bounds from the state box."""
        mid = (self._zhi[k] + self._zlo[k]) / 2
        rad = (self._zhi[k] - self._zlo[k]) / 2
        centre = float(coef_z @ mid + const)
        spread = float(np.abs(coef_z) @ rad)
        lb, ub = centre - spread, centre + spread
        pad = 1e-9 * (1.0 + abs(lb) + abs(ub))
        r = int(self._b.cols(1, lb - pad, ub + pad)[0])
        cols = np.concatenate([[r], self.z_cols[k]])
        self._b.row(cols, np.concatenate([[1.0], -coef_z]), -np.inf, const)
        return r

    def _atom(self, atom: Atom, k: int) -> Any:
        key = (atom.key, k)
        hit = self._atom_cache.get(key)
        if hit is not None:
            return hit
        fn, s, m = atom.function, (-1.0 if atom.negated else 1.0), atom.margin
        C = self.C
        if isinstance(fn, AffineFunction):
            a = np.zeros(self.n_y)
            a[: len(fn.a)] = fn.a
            out = self._affine_var(s * (C.T @ a), s * fn.b - m, k)
        elif isinstance(fn, RegionFunction):
            An, bn = fn.normalized
            # value_i = b̂_i − Â_i q (min over i); negated: Â_i q − b̂_i (max over i)
            facets = [self._affine_var(-s * (C.T @ An[i]), s * bn[i] - m, k)
                      for i in range(len(bn))]
            if atom.negated:
                out = self._or(facets)
            else:
                out = self._and(facets)
                # max_q min_i (b̂_i − Â_i q) is the Chebyshev radius of the region: a valid
                # upper bound of the atom much smaller than the facet-wise bounds
                cap = self._chebyshev(fn) - m
                if isinstance(out, int) and cap < self._b.ub[out]:
                    self._b.ub[out] = max(cap, self._b.lb[out])
        else:  # NormBallFunction, n_y ≤ 2
            c = np.zeros(self.n_y) if fn.center is None else np.asarray(fn.center, float)
            D = np.array([[1.0], [-1.0]]) if self.n_y == 1 else _directions(self.norm_sides)
            sec = 1.0 if self.n_y == 1 else 1.0 / math.cos(math.pi / self.norm_sides)
            if not atom.negated:
                # R − ‖q − c‖ − m ≥ R − m − sec·d_j·(q − c)
                facets = [self._affine_var(-sec * (C.T @ d), fn.radius - m + sec * float(d @ c),
                                           k) for d in D]
                out = self._and(facets)
            else:
                # ‖q − c‖ − R − m ≥ d_j·(q − c) − R − m
                facets = [self._affine_var(C.T @ d, -float(d @ c) - fn.radius - m, k)
                          for d in D]
                out = self._or(facets)
        self._atom_cache[key] = out
        return out

    def _chebyshev(self, fn: RegionFunction) -> float:
        """Chebyshev radius of the region {q : A q ≤ b} (−inf if empty, inf if unbounded)."""
        key = id(fn)
        cache = self.__dict__.setdefault("_cheb_cache", {})
        if key not in cache:
            An, bn = fn.normalized
            P = Polytope(An, bn)
            if P.is_empty():
                cache[key] = -_INF
            elif not P.is_bounded():
                cache[key] = _INF
            else:
                cache[key] = float(P.chebyshev_ball().radius)
            self._keep.append(fn)
        return cache[key]

    # -- solving ---------------------------------------------------------------------------
    def _inside_bounds(self, k: int, z: np.ndarray) -> bool:
        return bool(np.all(z >= self._zlo[k]) and np.all(z <= self._zhi[k]))

    def solve(
        self, z0: Any, *, history: Any = None, raise_if_unsatisfied: bool = True
    ) -> MilpPlan:
        """Plan from z₀ (or re-plan with the realized past ``history`` = z_0 … z_k fixed).

        Parameters
        ----------
        z0 : (n_z,) array
            Initial abstract state (ignored if ``history`` is given: then ``history[0]``).
        history : (k+1, n_z) array, optional
            Realized states z_0 … z_k; the plan keeps them (bounds) and re-optimizes v_k …
        raise_if_unsatisfied : bool
            Raise :class:`MilpInfeasibleError` when no plan satisfies φ (default). With False
            the best plan is returned (its ``robustness`` < 0), if any exists.

        Raises
        ------
        MilpInfeasibleError
            The formula is not satisfiable from z₀ (``reason="certified"``: the dual bound is
            below the requirement or Σ′'s own constraints are infeasible) or no plan was found
            in the time limit (``"inconclusive"``).
        """
        if history is None:
            z = np.asarray(z0, dtype=float).reshape(-1)
            if z.shape != (self.n_z,):
                raise MilpError(f"argument z0: expected shape ({self.n_z},), got "
                                f"{np.shape(z0)}")
            hist = z[None, :]
        else:
            hist = np.asarray(history, dtype=float)
            if hist.ndim != 2 or hist.shape[1] != self.n_z or hist.shape[0] < 1:
                raise MilpError(f"argument history: expected shape (k+1, {self.n_z}), got "
                                f"{hist.shape}")
            if hist.shape[0] > self.N + 1:
                raise MilpError(f"argument history: {hist.shape[0]} states, more than the "
                                f"horizon N + 1 = {self.N + 1}")
        if not np.all(np.isfinite(hist)):
            bad = int(np.argwhere(~np.isfinite(hist))[0][0])
            raise MilpError(f"argument z0/history: non-finite state at step {bad}")
        for k0, k1, H, h, text_c in self._implied_rows:
            ks = np.arange(k0, min(k1, hist.shape[0] - 1) + 1)
            if ks.size:
                viol = np.max(hist[ks] @ H.T - h, axis=1)
                if np.any(viol > 1e-9):
                    kbad = int(ks[np.argmax(viol > 1e-9)])
                    text = _subformula_text(self.formula)
                    raise MilpInfeasibleError(
                        f"'{text}' cannot be satisfied: the given state at step {kbad} violates "
                        f"the conjunct '{text_c}'", text, "certified", -_INF, -_INF)
        if self._box0 is None:
            self._box0 = (hist[0].copy(), hist[0].copy())
            self._build()
        outside = [k for k in range(hist.shape[0]) if not self._inside_bounds(k, hist[k])]
        if outside:
            self._anchors = [(k, hist[k].copy(), hist[k].copy()) for k in range(hist.shape[0])]
            if 0 in outside:
                lo0, hi0 = self._box0
                self._box0 = (np.minimum(lo0, hist[0]), np.maximum(hi0, hist[0]))
            self.rebuilds += 1
            self._build()
        return self._run(hist, raise_if_unsatisfied)

    def _run(self, hist: np.ndarray, raise_if_unsatisfied: bool) -> MilpPlan:
        h = self._model
        assert h is not None
        kf = hist.shape[0] - 1
        # reset what a previous solve fixed, then fix z_0 … z_kf and relax past dynamics
        prev = self._fixed_until
        if prev >= 0:
            cols = self.z_cols[: prev + 1].reshape(-1)
            h.changeColsBounds(len(cols), cols.astype(np.int32), self._col_lb[cols],
                               self._col_ub[cols])
            rows = self.dyn_rows[:prev].reshape(-1)
            if len(rows):
                h.changeRowsBounds(len(rows), rows.astype(np.int32), self._row_lb[rows],
                                   self._row_ub[rows])
        cols = self.z_cols[: kf + 1].reshape(-1)
        vals = hist.reshape(-1)
        h.changeColsBounds(len(cols), cols.astype(np.int32), vals, vals)
        rows = self.dyn_rows[:kf].reshape(-1)
        if len(rows):
            inf = highspy.kHighsInf
            h.changeRowsBounds(len(rows), rows.astype(np.int32), np.full(len(rows), -inf),
                               np.full(len(rows), inf))
        self._fixed_until = kf
        h.clearSolver()
        t0 = time.perf_counter()
        h.run()
        elapsed = time.perf_counter() - t0
        status = h.getModelStatus()
        status_text = h.modelStatusToString(status)
        info = h.getInfo()
        text = _subformula_text(self.formula)
        have = info.primal_solution_status == 2  # kSolutionStatusFeasible
        dual = float("nan")
        if self.objective == "robustness" and self.root_col is not None:
            # minimize −r_root + weight·‖v‖₁: dual bound on the objective → bound on r_root
            db = info.mip_dual_bound
            if math.isfinite(db):
                dual = -db if self.input_weight == 0 else float("nan")
        if status == highspy.HighsModelStatus.kInfeasible:
            raise MilpInfeasibleError(
                f"no input sequence in U' satisfies '{text}' from z0 = {hist[0].tolist()}"
                + (f" (with the realized past up to step {kf})" if kf else "")
                + " (HiGHS: infeasible)" + self._diagnose(hist), text, "certified", -_INF,
                -_INF)
        if not have:
            raise MilpInfeasibleError(
                f"HiGHS found no plan for '{text}' from z0 = {hist[0].tolist()} within "
                f"{self.time_limit} s (status: {status_text})", text, "inconclusive", -_INF, dual)
        x = np.asarray(h.getSolution().col_value)
        z, v, hold = self._clean(x, hist)
        r_milp = _INF if self.root_col is None else float(x[self.root_col])
        rho, sat, q = self._oracle(z, hold)
        plan = MilpPlan(
            times=self.period * np.arange(self.N + 1),
            z=z, q=q, v=v, hold_input=hold,
            milp_robustness=r_milp, robustness=rho, satisfied=sat,
            dual_bound=dual, status=status_text, solve_time_s=elapsed,
            approximation=self.approximation,
        )
        if raise_if_unsatisfied and self.objective == "robustness" and r_milp < 0:
            certified = math.isfinite(dual) and dual < 0
            raise MilpInfeasibleError(
                f"'{text}' is not satisfiable from z0 = {hist[0].tolist()} within the horizon of "
                f"{self.N} steps: best robustness {r_milp:.6g}, "
                + (f"certified by the MIP dual bound {dual:.6g} < 0"
                   if certified else "not certified (time limit or approximation)")
                + self._diagnose(hist),
                text, "certified" if certified else "inconclusive", r_milp, dual)
        return plan

    def _diagnose(self, hist: np.ndarray) -> str:
        """Which top-level conjuncts are unsatisfiable on their own (error path only).

        Solves one max-robustness MILP per conjunct from the same state(s); a conjunct whose
        MIP dual bound is < 0 is named with the steps its window covers.
        """
        f = self.formula
        conj = list(f.children) if isinstance(f, And) else [f]
        if getattr(self, "_diagnosing", False):
            return ""
        found = []
        for c in conj:
            if isinstance(c, (Atom, TrueFormula, FalseFormula)) and len(conj) > 1:
                steps = "k = 0"
            elif isinstance(c, (Eventually, Always, Until, Release)):
                lo, hi = c.interval.steps(self.period)
                steps = (f"k = {int(lo)}…{int(hi)}" if c.interval.bounded
                         else f"k >= {int(lo)}")
            else:
                steps = f"k = 0…{_horizon_steps(c, self.period, True)}"
            try:
                sub = StlMilp(self.system, c, terminal=self.terminal, horizon_steps=self.N,
                              initial_set=hist[0], norm_sides=self.norm_sides,
                              time_limit=self.time_limit)
                sub._diagnosing = True
                plan = sub.solve(None, history=hist, raise_if_unsatisfied=False)
                if math.isfinite(plan.dual_bound) and plan.dual_bound < 0:
                    found.append(f"'{_subformula_text(c)}' (window steps {steps}; best "
                                 f"robustness {plan.milp_robustness:.4g})")
            except MilpInfeasibleError:
                found.append(f"'{_subformula_text(c)}' (window steps {steps}; infeasible)")
        if not found:
            return ("; every top-level conjunct is satisfiable on its own, only their "
                    "conjunction is not" if len(conj) > 1 else "")
        alone = "alone" if len(conj) > 1 else ""
        return "; unsatisfiable " + alone + ": " + ", ".join(found)

    def _into_U(self, v: np.ndarray) -> np.ndarray:
        """Pull inputs that violate U′ by the solver tolerance (~1e-8) back inside it, by
        scaling towards the Chebyshev centre (exactly feasible afterwards)."""
        HU, hU = np.asarray(self.U.A), np.asarray(self.U.b)
        if not hasattr(self, "_u_centre"):
            self._u_centre = np.asarray(self.U.chebyshev_ball().center, float)
        c = self._u_centre
        slack_c = hU - HU @ c  # > 0
        d = (v - c) @ HU.T  # (n, m)
        with np.errstate(over="ignore"):  # a subnormal d > 0 gives +inf: no scaling needed
            ratio = np.divide(slack_c, d, out=np.full(d.shape, np.inf), where=d > 0)
        theta = np.minimum(1.0, np.min(ratio, axis=-1))
        return c + theta[..., None] * (v - c)

    def _clean(self, x: np.ndarray, hist: np.ndarray):
        """Inputs from the solution made exactly admissible, states re-simulated from them."""
        kf = hist.shape[0] - 1
        v = self._into_U(x[self.v_cols])
        z = np.empty((self.N + 1, self.n_z))
        z[: kf + 1] = hist
        for k in range(kf, self.N):
            z[k + 1] = self.A @ z[k] + self.B @ v[k] + self.c
        hold = None
        if self.hold_cols is not None:
            target = z[-1] - self.A @ z[-1] - self.c
            vbar, *_ = np.linalg.lstsq(self.B, target, rcond=None)
            HU, hU = np.asarray(self.U.A), np.asarray(self.U.b)
            if not (np.allclose(self.B @ vbar, target, atol=1e-12, rtol=0)
                    and np.all(HU @ vbar <= hU)):
                vbar = self._into_U(x[self.hold_cols])
            hold = vbar
        return z, v, hold

    def _oracle(self, z: np.ndarray, hold: np.ndarray | None) -> tuple[float, bool, np.ndarray]:
        q = z @ self.C.T
        trace = q
        if hold is not None:
            pad = _horizon_steps(self.formula, self.period, True) + 1
            trace = np.vstack([q, np.repeat(q[-1:], pad, axis=0)])
        times = self.period * np.arange(trace.shape[0])
        rho = float(self.formula.robustness(trace, times)[0])
        sat = bool(self.formula.satisfied(trace, times)[0])
        return rho, sat, q


_BANNER_SHOWN = False


def _new_highs() -> highspy.Highs:
    """A silent HiGHS instance (the C++ banner of the first instance goes to /dev/null)."""
    global _BANNER_SHOWN
    if _BANNER_SHOWN:
        h = highspy.Highs()
    else:
        import os
        import sys

        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as devnull:
                os.dup2(devnull.fileno(), 1)
                h = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        _BANNER_SHOWN = True
    h.silent()
    return h


def _is_box(H: np.ndarray) -> bool:
    """Whether every row of H is ±e_i (then column bounds already encode the polytope)."""
    H = np.asarray(H)
    nz = np.count_nonzero(np.abs(H) > 1e-15, axis=1)
    return bool(np.all(nz == 1) and np.allclose(np.abs(H).max(axis=1), 1.0))


def milp_initialize(abstract: Any, formula: Formula, eps: float, **options: Any) -> StlMilp:
    """Algorithm 1 with the MILP backend: φ^ε = ``formula.tighten(eps)``, then :class:`StlMilp`.

    ``options`` are passed to :class:`StlMilp` (``terminal="hold"`` for unbounded safety).
    """
    return StlMilp(abstract, formula.tighten(eps), **options)


@dataclass(frozen=True, eq=False)
class MilpProgress:
    """Progress of the MILP online controller: the current plan and the realized states."""

    plan: MilpPlan
    history: tuple[np.ndarray, ...]
    replans: int = 0


@dataclass(frozen=True, eq=False)
class MilpStepInfo:
    """What one online step did (same role as :class:`hierstl.ttlt.online.StepInfo`)."""

    k: int
    v: np.ndarray
    active: str
    events: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class MilpSynthesizer:
    """Drop-in for the tTLT online synthesizer in Algorithm 2 (lines 1–2), MILP backend.

    Same protocol as :class:`hierstl.ttlt.online.OnlineSynthesizer`:
    ``initial_progress(z0)``, ``step(z, k, progress) -> (v, progress, info)`` and
    ``update(progress, z, k) -> (progress, events)``. The plan is computed once in
    :meth:`initial_progress` (raises :class:`MilpInfeasibleError` if φ is not satisfiable from
    z₀, the counterpart of ``NotSatisfiableError``); a state that leaves the plan by more than
    ``tol`` triggers a re-plan from the realized past (bounds only).
    """

    program: StlMilp
    tol: float = 1e-7

    def initial_progress(self, z0: Any) -> MilpProgress:
        z0 = np.asarray(z0, dtype=float).reshape(-1)
        plan = self.program.solve(z0)
        return MilpProgress(plan, (z0,))

    def current_set(self, progress: MilpProgress, k: int) -> None:
        """No tube: the MILP plans a trajectory, not a set (``None`` = whole space)."""
        return None

    def update(self, progress: MilpProgress, z: Any, k: int) -> tuple[MilpProgress, tuple]:
        """Record z_k (nothing to drop: the plan covers the whole formula)."""
        z = np.asarray(z, dtype=float).reshape(-1)
        if k == len(progress.history):
            return replace(progress, history=(*progress.history, z)), ()
        if k == len(progress.history) - 1:
            return progress, ()
        raise MilpError(f"MilpSynthesizer: expected step {len(progress.history)} next, got {k}")

    def step(
        self, z: Any, k: int, progress: MilpProgress
    ) -> tuple[np.ndarray, MilpProgress, MilpStepInfo]:
        """v_k for the state z_k at step k (re-plans if z_k is off the plan)."""
        if not (isinstance(k, (int, np.integer)) and k >= 0):
            raise MilpError(f"MilpSynthesizer: step k must be an int >= 0, got {k!r}")
        z = np.asarray(z, dtype=float).reshape(-1)
        progress, _ = self.update(progress, z, k)
        plan = progress.plan
        ref = plan.z[min(k, plan.horizon_steps)]
        events: tuple[str, ...] = ()
        label = "plan" if k < plan.horizon_steps else "hold"
        if np.max(np.abs(z - ref)) > self.tol:
            if k > self.program.N:
                raise MilpError(
                    f"MilpSynthesizer: the state at step {k} left the held equilibrium of the "
                    f"plan (|z - z_N| = {np.max(np.abs(z - ref)):.3g}); past the horizon no "
                    "re-plan is possible"
                )
            plan = self.program.solve(None, history=np.asarray(progress.history))
            progress = replace(progress, plan=plan, replans=progress.replans + 1)
            events = (f"k={k}: re-planned (state off the plan by {np.max(np.abs(z - ref)):.3g})",)
        v = plan.input_at(k)
        return v, progress, MilpStepInfo(k, v, label, events)


@dataclass(eq=False)
class MilpHierarchicalController:
    """Algorithm 2 with the MILP backend: duck-types ``hierstl.hierarchy.HierarchicalController``
    (``concrete``, ``abstract``, ``u_v``, ``synthesizer``) so ``hierarchy.closed_loop`` runs it.

    Parameters
    ----------
    program : StlMilp
        The MILP of φ^ε on Σ′ (:func:`milp_initialize`).
    concrete, abstract
        Σ and Σ′.
    interface
        The control interface u_v (an ``AffineInterface`` or a batched callable).
    """

    program: StlMilp
    concrete: Any
    abstract: Any
    interface: Any
    synthesizer: MilpSynthesizer = field(init=False)

    def __post_init__(self) -> None:
        self.synthesizer = MilpSynthesizer(self.program)

    def u_v(self, v: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Batched interface u = u_v(v, x, z) (v, z shared by every realization x)."""
        x = np.asarray(x, dtype=float)
        lead = x.shape[:-1]
        v = np.broadcast_to(np.asarray(v, dtype=float), (*lead, np.shape(v)[-1]))
        z = np.broadcast_to(np.asarray(z, dtype=float), (*lead, np.shape(z)[-1]))
        return np.asarray(self.interface(v, x, z), dtype=float)


@dataclass
class MilpController:
    """``controller(z_k, k) -> v_k``: a stateful wrapper of :class:`MilpSynthesizer`.

    The open-loop plan is computed once at k = 0 (exact for the deterministic Σ′). If a state
    differs from the plan by more than ``tol``, the controller re-plans from the realized past
    (bounds only, see :meth:`StlMilp.solve`) and counts it in ``replans``.
    """

    program: StlMilp
    tol: float = 1e-7
    progress: MilpProgress | None = None

    @property
    def plan(self) -> MilpPlan | None:
        return None if self.progress is None else self.progress.plan

    @property
    def replans(self) -> int:
        return 0 if self.progress is None else self.progress.replans

    def reset(self) -> None:
        """Forget the plan and the history (start a new run)."""
        self.progress = None

    def __call__(self, z: Any, k: int) -> np.ndarray:
        syn = MilpSynthesizer(self.program, self.tol)
        if not (isinstance(k, (int, np.integer)) and k >= 0):
            raise MilpError(f"MilpController: step k must be an int >= 0, got {k!r}")
        if k == 0 or self.progress is None:
            self.progress = syn.initial_progress(z)
        v, self.progress, _ = syn.step(z, k, self.progress)
        return v
