"""The mixed-integer program of an STL formula on a linear abstract system: build once, solve often.

:class:`StlMilp` assembles the model (dynamics, input set, implied safety rows and the
robustness encoding of :mod:`hierstl.milp.encoding`) once, hands it to HiGHS, and
:meth:`StlMilp.solve` re-plans by changing bounds only. The plan is checked by the formula's
own semantics (independent oracle) before it is returned. The package docstring
(:mod:`hierstl.milp`) states the encoding, the terminal hold and the receding horizon.
"""

from __future__ import annotations

import math
import time
from typing import Any

import highspy
import numpy as np

from hierstl import stl
from hierstl.errors import MilpError, MilpInfeasibleError
from hierstl.sets import Approximation, Polytope
from hierstl.stl import AffineFunction, Formula, NormBallFunction, RegionFunction

from . import encoding
from .encoding import (
    ModelBuilder,
    RobustnessEncoding,
    state_bounds,
    subformula_text,
)
from .results import MilpPlan, MilpStats

__all__ = ["StlMilp", "highs_lp", "is_box", "milp_initialize", "new_highs"]

_INF = math.inf
#: HiGHS primal and MIP feasibility tolerance (the MIP default 1e-6 would let r_root exceed the
#: robustness it bounds by 1e-6).
_FEAS_TOL = 1e-9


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
        input_weight = _checked_options(formula, objective, terminal, norm_sides, input_weight,
                                        time_limit, mip_rel_gap, mip_abs_gap, min_robustness)
        dyn = getattr(system, "affine", None)
        if dyn is None:
            raise MilpError(
                "argument system: the MILP backend needs a linear abstract system "
                "(AbstractSystem.from_affine(AffineDynamics(A, B, c=..., C=...), U', period))"
            )
        period = getattr(system, "sampling_period", None)
        if period is None or np.ndim(period) != 0:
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
        self.N = _horizon(formula, self.period, terminal, horizon_steps)
        self._check_atoms()
        self._implied_rows = (encoding.implied_constraints(formula, self.C, self.period, self.N)
                              if implied_constraints else [])
        self.rebuilds = 0
        self._box0: tuple[np.ndarray, np.ndarray] | None = (
            None if initial_set is None else _box_of(initial_set, self.n_z, "argument initial_set"))
        self._diagnosing = False  # True in the per-conjunct problems of a diagnosis
        self._anchors: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._model: highspy.Highs | None = None
        self.stats: MilpStats | None = None
        if self._box0 is not None:
            self._build()

    # -- validation ------------------------------------------------------------------------
    def _check_atoms(self) -> None:
        for atom in self.formula.atoms():
            fn = atom.function
            text = subformula_text(atom)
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


    # -- building --------------------------------------------------------------------------
    def _build(self) -> None:
        t0 = time.perf_counter()
        N, nz, nv = self.N, self.n_z, self.n_v
        if self._box0 is None:
            raise MilpError("the MILP is built once the initial state (or set) is known")
        lo0, hi0 = self._box0
        zlo, zhi = state_bounds((self.A, self.B, self.c), self.U, self._implied_rows,
                                [(0, lo0, hi0), *self._anchors], N, self.formula)
        self._zlo, self._zhi = zlo, zhi
        ulo, uhi = self.U.bounds()
        bld = ModelBuilder()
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
        box_rows = is_box(HU)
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
        robustness = RobustnessEncoding(bld, self.z_cols, (zlo, zhi), self.C,
                                        period=self.period, horizon=N,
                                        hold=self.terminal == "hold", norm_sides=self.norm_sides)
        root = robustness.encode(self.formula, 0)
        text = subformula_text(self.formula)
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
        self._col_lb = np.asarray(bld.lb)
        self._col_ub = np.asarray(bld.ub)
        self._row_lb = np.asarray(bld.row_lo)
        self._row_ub = np.asarray(bld.row_hi)
        lp = highs_lp(bld.matrix(), np.asarray(bld.cost), self._col_lb, self._col_ub,
                      self._row_lb, self._row_ub, np.asarray(bld.integer, bool))
        h = new_highs()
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
                    text = subformula_text(self.formula)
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
        text = subformula_text(self.formula)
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
        conj = list(f.children) if isinstance(f, stl.And) else [f]
        if self._diagnosing:
            return ""
        found = []
        for c in conj:
            if isinstance(c, (stl.Atom, stl.TrueFormula, stl.FalseFormula)) and len(conj) > 1:
                steps = "k = 0"
            elif isinstance(c, (stl.Eventually, stl.Always, stl.Until, stl.Release)):
                lo, hi = c.interval.steps(self.period)
                steps = (f"k = {int(lo)}…{int(hi)}" if c.interval.bounded
                         else f"k >= {int(lo)}")
            else:
                steps = f"k = 0…{encoding.horizon_steps(c, self.period, True)}"
            try:
                sub = StlMilp(self.system, c, terminal=self.terminal, horizon_steps=self.N,
                              initial_set=hist[0], norm_sides=self.norm_sides,
                              time_limit=self.time_limit)
                sub._diagnosing = True
                plan = sub.solve(None, history=hist, raise_if_unsatisfied=False)
                if math.isfinite(plan.dual_bound) and plan.dual_bound < 0:
                    found.append(f"'{subformula_text(c)}' (window steps {steps}; best "
                                 f"robustness {plan.milp_robustness:.4g})")
            except MilpInfeasibleError:
                found.append(f"'{subformula_text(c)}' (window steps {steps}; infeasible)")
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
            pad = encoding.horizon_steps(self.formula, self.period, True) + 1
            trace = np.vstack([q, np.repeat(q[-1:], pad, axis=0)])
        times = self.period * np.arange(trace.shape[0])
        rho = float(self.formula.robustness(trace, times)[0])
        sat = bool(self.formula.satisfied(trace, times)[0])
        return rho, sat, q


_BANNER_SHOWN = False


def highs_lp(A: Any, cost: np.ndarray, col_lower: np.ndarray, col_upper: np.ndarray,
             row_lower: np.ndarray, row_upper: np.ndarray, integer: np.ndarray
             ) -> highspy.HighsLp:
    """A HiGHS model: column-wise ``A``, bounds clipped to HiGHS's infinity, integrality.

    Parameters
    ----------
    A : scipy.sparse matrix
        The row coefficients, shape (rows, columns).
    cost : (columns,) array
        The linear cost.
    col_lower, col_upper : (columns,) arrays
        Column bounds (±inf allowed).
    row_lower, row_upper : (rows,) arrays
        Row bounds (±inf allowed).
    integer : (columns,) bool array
        Which columns are integer.

    Returns
    -------
    highspy.HighsLp
    """
    A = A.tocsc()
    A.sort_indices()
    inf = highspy.kHighsInf
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
    lp.col_cost_ = np.asarray(cost, float)
    lp.col_lower_ = np.clip(np.asarray(col_lower, float), -inf, inf)
    lp.col_upper_ = np.clip(np.asarray(col_upper, float), -inf, inf)
    lp.row_lower_ = np.clip(np.asarray(row_lower, float), -inf, inf)
    lp.row_upper_ = np.clip(np.asarray(row_upper, float), -inf, inf)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = A.shape[1], A.shape[0]
    if np.any(integer):
        lp.integrality_ = [highspy.HighsVarType.kInteger if i else
                           highspy.HighsVarType.kContinuous for i in integer]
    return lp


def new_highs() -> highspy.Highs:
    """A silent HiGHS instance (the C++ banner of the first instance goes to /dev/null).

    Returns
    -------
    highspy.Highs
        A new solver instance with output switched off.
    """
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


def is_box(H: np.ndarray) -> bool:
    """Whether every row of H is ±e_i (then column bounds already encode the polytope).

    Parameters
    ----------
    H : numpy.ndarray
        Constraint rows.

    Returns
    -------
    bool
        True if every row has exactly one nonzero entry, of magnitude 1.
    """
    H = np.asarray(H)
    nz = np.count_nonzero(np.abs(H) > 1e-15, axis=1)
    return bool(np.all(nz == 1) and np.allclose(np.abs(H).max(axis=1), 1.0))


def milp_initialize(abstract: Any, formula: Formula, eps: float, **options: Any) -> StlMilp:
    """Algorithm 1 with the MILP backend: φ^ε = ``formula.tighten(eps)``, then :class:`StlMilp`.

    Parameters
    ----------
    abstract : AbstractSystem
        The linear abstract system Σ′.
    formula : Formula
        The PNF specification φ.
    eps : float
        The tightening ε (Section IV).
    **options
        Passed to :class:`StlMilp` (``terminal="hold"`` for unbounded safety).

    Returns
    -------
    StlMilp
        The program of φ^ε on Σ′.

    Raises
    ------
    MilpError
        Bad input (see :class:`StlMilp`).
    """
    return StlMilp(abstract, formula.tighten(eps), **options)


def _checked_options(formula: Any, objective: Any, terminal: Any, norm_sides: Any,
                     input_weight: Any, time_limit: Any, mip_rel_gap: Any, mip_abs_gap: Any,
                     min_robustness: Any) -> float:
    """The checks of :class:`StlMilp`'s options; returns the input weight (its default depends
    on the objective)."""
    if not isinstance(formula, Formula):
        raise MilpError(f"argument formula: expected a hierstl.stl Formula, got {formula!r}")
    if not formula.is_pnf:
        raise MilpError(
            f"argument formula: '{subformula_text(formula)}' is not in PNF; call to_pnf()"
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
    return input_weight


def _horizon(formula: Formula, period: float, terminal: str, horizon_steps: Any) -> int:
    """N: ``horizon_steps`` checked against the steps the formula's semantics reads, or those."""
    needed = encoding.horizon_steps(formula, period, terminal == "hold")
    if horizon_steps is None:
        N = max(needed, 1)
    else:
        if not (isinstance(horizon_steps, int) and horizon_steps >= 1):
            raise MilpError(f"argument horizon_steps: expected an int >= 1, got "
                            f"{horizon_steps!r}")
        if horizon_steps < needed and terminal != "hold":
            raise MilpError(
                f"argument horizon_steps: {horizon_steps} < {needed}, the number of steps "
                f"the semantics of '{subformula_text(formula)}' reads"
            )
        N = horizon_steps
    return N
