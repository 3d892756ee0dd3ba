"""stlpy's mixed-integer program (MICP) on the full linear system, solved with HiGHS.

:class:`HighsMICPSolver` is stlpy 0.3.0's ``GurobiMICPSolver`` with HiGHS in place of Gurobi:
the same variables (y, x, u with T + 1 columns, one robustness variable ρ ≥ 0), the same big-M
encoding of stlpy's formula tree (Belta et al. 2019, as in ``gurobi_micp.py``):

* a ``LinearPredicate`` a·y_t − b at step t gets a binary z with a·y_t − b + (1 − z) M ≥ ρ;
* an "and" node: z ≤ z_i for every child, an "or" node: z ≤ Σ z_i (children at their own
  ``timesteps``; node variables continuous ≥ 0, as stlpy's ``addMVar`` defaults), z_spec = 1;
* ``robustness_cost=True``: minimize −ρ; ``AddRobustnessConstraint(ρ_min)``: ρ ≥ ρ_min.

The model is assembled with :class:`hierstl.milp.encoding.ModelBuilder` and solved with the
HiGHS instance of :func:`hierstl.milp.program.new_highs`. :class:`hierstl.milp.StlMilp` itself
is not used: it encodes hierstl formulas with interval big-M constants over an abstract system's
outputs and has no place for stlpy's ``AddStateBounds`` rows other than as a conjunct of the
formula, which would then enter the maximized robustness — it would not be stlpy's program.

Differences from ``GurobiMICPSolver`` (all explicit):

* ``AddQuadraticCost(Q, R)``: HiGHS solves no mixed-integer QP. The MILP is solved first; then,
  with its binaries fixed, the convex QP in the continuous variables (cost −ρ + Σ xᵀQx + uᵀRu)
  is solved. That is the optimum for the MILP's discrete choice, not necessarily the MIQP
  optimum Gurobi returns (``quadratic_stage`` says whether it ran and how it ended).
* ``time_limit`` (seconds, per solve): at the limit the incumbent is returned when one exists
  (it satisfies every constraint, ρ ≥ 0 included); ``status`` says so. Gurobi's stlpy wrapper
  returns ``None`` unless the status is optimal.
* ``Solve()`` returns stlpy's ``spec.robustness`` of the returned trajectory as ``rho``; the
  MICP's own ρ variable (a lower bound, equal to it at the optimum with the robustness cost) is
  ``micp_rho``.
* :meth:`HighsMICPSolver.replan`: the same model re-solved with the realized past fixed by
  column bounds (shrinking-horizon MPC); the model is never rebuilt. The previous solution is
  passed to HiGHS as a start (``setSolution``); HiGHS uses a start only if it is feasible, and
  after a disturbance the previous solution's past no longer matches the realized one, so the
  warm start helps little in practice (measured: many re-plans within a 1 s limit find nothing
  and the previous plan's input is applied — the backends count them).
"""

from __future__ import annotations

import math
import time
from typing import Any

import highspy
import numpy as np

from hierstl.errors import StlpySolverError
from hierstl.milp.encoding import ModelBuilder
from hierstl.milp.program import new_highs

from ._stlpy_checks import (
    check_horizon_and_x0,
    check_psd,
    check_rho_min,
    check_spec_horizon,
    check_spec_linear,
    check_stlpy_options,
    intersect_bounds,
    no_solution,
    print_outcome,
    stlpy_solver_base,
)

__all__ = ["HighsMICPSolver"]

_INF = math.inf


class HighsMICPSolver(stlpy_solver_base()):  # type: ignore[misc]
    """stlpy's MICP (``GurobiMICPSolver``) solved with HiGHS (module docstring).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        The specification; linear predicates only.
    sys : stlpy.systems.LinearSystem
        x⁺ = A x + B u, y = C x + D u (e.g. ``DoubleIntegrator(d)``).
    x0 : (n,) or (n, 1) array
        Initial state.
    T : int
        Horizon (≥ 1); the trajectory has T + 1 steps.
    M : float
        Big-M constant (> 0), stlpy's default 1000.
    robustness_cost : bool
        Maximize ρ (stlpy's default True).
    presolve : bool
        HiGHS presolve on (default) or off.
    verbose : bool
        stlpy's default True: HiGHS's log on the console and, after ``Solve``, one line with
        the status, the seconds and stlpy's robustness (or why there is no trajectory).
    time_limit : float
        Seconds per solve (default 60).
    **options
        Options of stlpy's other solvers (``solver``, ``k``, ``method``) are refused saying
        what to use instead; any other name is refused.

    Raises
    ------
    StlpySolverError
        A system other than a ``LinearSystem``, a non-linear predicate, T ≤ 0 or shorter than
        the spec's horizon, x0 of the wrong shape, M ≤ 0, a bad time limit, an option of
        another stlpy solver (the message names the argument).
    """

    #: What to use instead of the stlpy options this solver does not take.
    _INSTEAD = {
        "solver": "it always solves with HiGHS (for Gurobi or Mosek use stlpy's own solver)",
        "k": "it solves the exact MICP, nothing is smoothed (drop k)",
        "method": "it solves the MICP with HiGHS, not with scipy.optimize (drop method)",
    }

    def __init__(self, spec: Any, sys: Any, x0: Any, T: int, M: float = 1000.0,
                 robustness_cost: bool = True, presolve: bool = True, verbose: bool = True,
                 time_limit: float = 60.0, **options: Any) -> None:
        from stlpy.systems import LinearSystem

        check_stlpy_options(options, "HighsMICPSolver", self._INSTEAD,
                            ("M", "robustness_cost", "presolve", "verbose", "time_limit"))

        if not isinstance(sys, LinearSystem):
            raise StlpySolverError(
                f"HighsMICPSolver: argument sys must be an stlpy LinearSystem (x+ = A x + B u, "
                f"y = C x + D u), got {type(sys).__name__}; for nonlinear systems use "
                "HierarchicalSolver (stlpy's Unicycle) or stlpy's ScipyGradientSolver")
        T, x0 = check_horizon_and_x0(T, x0, sys.n, "HighsMICPSolver")
        check_spec_linear(spec, sys.p, "HighsMICPSolver")
        check_spec_horizon(spec, T, "HighsMICPSolver")
        if not (isinstance(M, int | float) and math.isfinite(M) and M > 0):
            raise StlpySolverError(f"HighsMICPSolver: argument M must be a finite number > 0 "
                                   f"(stlpy's default 1000), got {M!r}")
        if not (isinstance(time_limit, int | float) and time_limit > 0):
            raise StlpySolverError(f"HighsMICPSolver: argument time_limit must be a number of "
                                   f"seconds > 0, got {time_limit!r}")
        super().__init__(spec, sys, x0, T, verbose)
        self.M = float(M)
        self.presolve = bool(presolve)
        self.time_limit = float(time_limit)
        self.robustness_cost = bool(robustness_cost)
        self.status = "not solved"
        self.micp_rho = math.nan
        self.quadratic_stage = "none"
        self._Q: np.ndarray | None = None
        self._R: np.ndarray | None = None
        self._model: highspy.Highs | None = None
        self.bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._last: np.ndarray | None = None
        n, m, p, N = sys.n, sys.m, sys.p, self.T  # self.T = T + 1 columns (stlpy's convention)
        b = ModelBuilder()
        self._b = b
        self.y_cols = b.cols(p * N, -_INF, _INF).reshape(N, p)
        self.x_cols = b.cols(n * N, -_INF, _INF).reshape(N, n)
        self.u_cols = b.cols(m * N, -_INF, _INF).reshape(N, m)
        self.rho_col = int(b.cols(1, 0.0, _INF)[0])
        self.AddDynamicsConstraints()
        self.AddSTLConstraints()
        self.AddRobustnessConstraint()
        if robustness_cost:
            self.AddRobustnessCost()

    # -- stlpy's interface -----------------------------------------------------------------
    def AddDynamicsConstraints(self) -> None:
        """x_0 = x0 (column bounds), x_{t+1} = A x_t + B u_t, y_t = C x_t + D u_t."""
        b, sys = self._b, self.sys
        A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
        C, D = np.asarray(sys.C, float), np.asarray(sys.D, float)
        n, p = sys.n, sys.p
        for i, c in enumerate(self.x_cols[0]):
            b.lb[c] = b.ub[c] = float(self.x0[i])
        Dk = np.hstack([np.eye(n), -A, -B])
        self.dyn_rows = np.empty((self.T - 1, n), dtype=np.int64)
        for t in range(self.T - 1):
            cols = np.concatenate([self.x_cols[t + 1], self.x_cols[t], self.u_cols[t]])
            self.dyn_rows[t] = b.rows(Dk, cols, 0.0, 0.0)
        Yk = np.hstack([np.eye(p), -C, -D])
        for t in range(self.T):
            b.rows(Yk, np.concatenate([self.y_cols[t], self.x_cols[t], self.u_cols[t]]), 0.0, 0.0)

    def AddSTLConstraints(self) -> None:
        """The big-M encoding of stlpy's formula tree (module docstring)."""
        z_spec = int(self._b.cols(1, 1.0, 1.0)[0])  # z_spec == 1
        self._subformula(self.spec, z_spec, 0)

    def _subformula(self, formula: Any, z: int, t: int) -> None:
        from stlpy.STL import LinearPredicate

        b = self._b
        if isinstance(formula, LinearPredicate):
            # a·y_t − b + (1 − z) M ≥ ρ  ⇔  a·y_t − M z − ρ ≥ b − M, z binary
            a = np.asarray(formula.a, float).reshape(-1)
            rhs = float(np.asarray(formula.b, float).reshape(-1)[0]) - self.M
            b.integer[z] = True
            b.lb[z], b.ub[z] = max(b.lb[z], 0.0), 1.0
            b.row(np.concatenate([self.y_cols[t], [z, self.rho_col]]),
                  np.concatenate([a, [-self.M, -1.0]]), rhs, _INF)
            return
        subs = []
        for sub, ts in zip(formula.subformula_list, formula.timesteps, strict=True):
            z_sub = int(b.cols(1, 0.0, _INF)[0])
            subs.append(z_sub)
            self._subformula(sub, z_sub, t + int(ts))
        if formula.combination_type == "and":
            for z_sub in subs:
                b.row([z, z_sub], [1.0, -1.0], -_INF, 0.0)
        else:
            b.row([z, *subs], [1.0] + [-1.0] * len(subs), -_INF, 0.0)

    def AddRobustnessCost(self) -> None:
        """Minimize −ρ."""
        self._b.cost[self.rho_col] -= 1.0

    def AddRobustnessConstraint(self, rho_min: float = 0.0) -> None:
        """ρ ≥ ρ_min (as a column bound: stlpy's ρ ≥ 0 is already its lower bound).

        Parameters
        ----------
        rho_min : float
            Minimum robustness (0: satisfaction); finite (NaN and ±inf are refused).
        """
        rho_min = check_rho_min(rho_min, "HighsMICPSolver")
        b = self._b
        b.lb[self.rho_col] = max(b.lb[self.rho_col], rho_min)
        self._model = None

    def AddControlBounds(self, u_min: Any, u_max: Any) -> None:
        """u_min ≤ u_t ≤ u_max for every t = 0 … T (column bounds); a second call intersects,
        as stlpy's solvers (which add the constraints again) do.

        Parameters
        ----------
        u_min, u_max : (m,) arrays
            Input bounds.
        """
        self._bounds(self.u_cols, u_min, u_max, "u", self.sys.m)

    def AddStateBounds(self, x_min: Any, x_max: Any) -> None:
        """x_min ≤ x_t ≤ x_max for every t = 0 … T (column bounds; x0 must satisfy them); a
        second call intersects.

        Parameters
        ----------
        x_min, x_max : (n,) arrays
            State bounds.
        """
        self._bounds(self.x_cols, x_min, x_max, "x", self.sys.n)

    def _bounds(self, cols: np.ndarray, lo: Any, hi: Any, what: str, dim: int) -> None:
        lo, hi = intersect_bounds(self.bounds.get(what), lo, hi, dim, what, "HighsMICPSolver",
                                  x0=self.x0 if what == "x" else None)
        self.bounds[what] = (lo, hi)
        b = self._b
        for row in cols:
            for i, c in enumerate(row):
                b.lb[c], b.ub[c] = max(b.lb[c], lo[i]), min(b.ub[c], hi[i])
        self._model = None

    def AddQuadraticCost(self, Q: Any, R: Any) -> None:
        """Σ_t x_tᵀ Q x_t + u_tᵀ R u_t, minimized in a QP with the MILP's binaries fixed
        (module docstring: HiGHS has no MIQP).

        Parameters
        ----------
        Q : (n, n) array
            State weight (symmetric positive semidefinite).
        R : (m, m) array
            Input weight (symmetric positive semidefinite).
        """
        Q = check_psd(Q, self.sys.n, "Q", "HighsMICPSolver")
        R = check_psd(R, self.sys.m, "R", "HighsMICPSolver")
        self._Q = Q if self._Q is None else self._Q + Q
        self._R = R if self._R is None else self._R + R

    # -- solving ---------------------------------------------------------------------------
    def _highs(self) -> highspy.Highs:
        if self._model is None:
            b = self._b
            A = b.matrix()
            lp = highspy.HighsLp()
            lp.num_col_, lp.num_row_ = b.n_cols, b.n_rows
            inf = highspy.kHighsInf

            def fin(v: list[float]) -> np.ndarray:
                return np.clip(np.asarray(v, float), -inf, inf)

            lp.col_cost_ = np.asarray(b.cost, float)
            lp.col_lower_, lp.col_upper_ = fin(b.lb), fin(b.ub)
            lp.row_lower_, lp.row_upper_ = fin(b.row_lo), fin(b.row_hi)
            lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
            lp.a_matrix_.start_ = A.indptr.astype(np.int32)
            lp.a_matrix_.index_ = A.indices.astype(np.int32)
            lp.a_matrix_.value_ = A.data
            lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = b.n_cols, b.n_rows
            lp.integrality_ = [highspy.HighsVarType.kInteger if i else
                               highspy.HighsVarType.kContinuous for i in b.integer]
            h = new_highs()
            if self.verbose:
                h.setOptionValue("output_flag", True)
            h.setOptionValue("time_limit", self.time_limit)
            h.setOptionValue("presolve", "on" if self.presolve else "off")
            h.setOptionValue("random_seed", 0)
            h.setOptionValue("threads", 1)
            h.passModel(lp)
            self._col_lb, self._col_ub = fin(b.lb), fin(b.ub)
            self._row_lb, self._row_ub = fin(b.row_lo), fin(b.row_hi)
            self._fixed = 0  # past steps fixed by a replan
            self._model = h
        return self._model

    def Solve(self) -> tuple[np.ndarray | None, np.ndarray | None, float, float]:
        """Solve the MICP (then the QP stage, if a quadratic cost was added).

        Returns
        -------
        x : (n, T+1) array or None
        u : (m, T+1) array or None
        rho : float
            stlpy's ``spec.robustness`` of (x, u) at step 0 (−inf when no solution).
        solve_time : float
            HiGHS seconds (both stages).
        """
        self._highs()
        x, u, rho, seconds = self._solve()
        if self.verbose:
            print_outcome("HighsMICPSolver", self.status, seconds, rho,
                          "" if x is not None else self._reason())
        return x, u, rho, seconds

    def _reason(self) -> str:
        if self.status == "Infeasible":
            return ("HiGHS proves that no trajectory within the bounds satisfies the spec "
                    f"with robustness >= {self._b.lb[self.rho_col]:g}")
        return f"no feasible trajectory found within time_limit = {self.time_limit:g} s"

    def _solve(self) -> tuple[np.ndarray | None, np.ndarray | None, float, float]:
        h = self._model
        assert h is not None
        h.setOptionValue("time_limit", self.time_limit)
        if self._last is not None:  # warm start: the previous solution as a starting point
            sol = highspy.HighsSolution()
            sol.col_value = list(self._last)
            sol.value_valid = True
            h.setSolution(sol)
        t0 = time.perf_counter()
        h.run()
        elapsed = time.perf_counter() - t0
        status = h.getModelStatus()
        info = h.getInfo()
        self.status = h.modelStatusToString(status)
        if info.primal_solution_status != 2:
            self.micp_rho = -math.inf
            return no_solution(elapsed)
        col = np.asarray(h.getSolution().col_value, float)
        self._last = col.copy()
        self.quadratic_stage = "none"
        if self._Q is not None:
            col, extra = self._quadratic_stage(col)
            elapsed += extra
        x = col[self.x_cols].T.copy()
        u = col[self.u_cols].T.copy()
        self.micp_rho = float(col[self.rho_col])
        y = col[self.y_cols].T
        rho = float(np.asarray(self.spec.robustness(y, 0)).reshape(-1)[0])
        return x, u, rho, elapsed

    def _quadratic_stage(self, col: np.ndarray) -> tuple[np.ndarray, float]:
        """The convex QP with the binaries fixed at ``col``'s values."""
        b = self._b
        h = self._model
        assert h is not None
        q = highspy.Highs()
        q.silent()
        q.passModel(h.getLp())
        ints = np.flatnonzero(b.integer).astype(np.int32)
        if ints.size:
            vals = np.round(col[ints])
            q.changeColsIntegrality(ints.size, ints, np.array(
                [highspy.HighsVarType.kContinuous] * ints.size))
            q.changeColsBounds(ints.size, ints, vals, vals)
        n_cols = b.n_cols
        diag: dict[int, dict[int, float]] = {}
        for t in range(self.T):
            for blk, cols in ((self._Q, self.x_cols[t]), (self._R, self.u_cols[t])):
                if blk is None:
                    continue
                for i, ci in enumerate(cols):
                    for j, cj in enumerate(cols):
                        if cj >= ci and blk[i, j] != 0:  # lower triangle, column-wise
                            diag.setdefault(int(ci), {})[int(cj)] = 2.0 * float(blk[i, j])
        start, index, value = [0], [], []
        for c in range(n_cols):
            for r, v in sorted(diag.get(c, {}).items()):
                index.append(r)
                value.append(v)
            start.append(len(index))
        q.setOptionValue("time_limit", self.time_limit)
        q.passHessian(n_cols, len(value), highspy.HessianFormat.kTriangular,
                      np.array(start, np.int32), np.array(index, np.int32),
                      np.array(value, float))
        t0 = time.perf_counter()
        q.run()
        extra = time.perf_counter() - t0
        if q.getInfo().primal_solution_status != 2:
            self.quadratic_stage = f"QP failed ({q.modelStatusToString(q.getModelStatus())}); " \
                                   "MILP solution kept"
            return col, extra
        self.quadratic_stage = "QP with the MILP's binaries fixed: " + \
            q.modelStatusToString(q.getModelStatus())
        return np.asarray(q.getSolution().col_value, float), extra

    def replan(self, x_past: Any, u_past: Any) -> tuple[np.ndarray | None, np.ndarray | None,
                                                         float, float]:
        """Re-solve with the realized past fixed (shrinking-horizon MPC, warm-started).

        Parameters
        ----------
        x_past : (n, k+1) array
            Realized states x_0 … x_k (x_0 must be this solver's x0).
        u_past : (m, k) array
            Applied inputs u_0 … u_{k−1}.

        Returns
        -------
        The tuple of :meth:`Solve` for the whole horizon (its first k + 1 states are the past).
        Only column and row bounds change: the past dynamics rows are relaxed (the realized
        states came from the disturbed system), the past columns fixed; the quadratic stage is
        skipped (MPC runs on the MILP).
        """
        x_past = np.asarray(x_past, float)
        u_past = np.asarray(u_past, float)
        k = x_past.shape[1] - 1
        if x_past.shape[0] != self.sys.n or u_past.shape != (self.sys.m, k) or not 0 <= k < self.T:
            raise StlpySolverError(f"HighsMICPSolver.replan: expected x_past (n, k+1) and u_past "
                                   f"(m, k) with k < T + 1, got {x_past.shape}, {u_past.shape}")
        h = self._highs()
        prev = self._fixed
        if prev:  # undo the previous replan's fixing
            cols = np.concatenate([self.x_cols[1:prev + 1].ravel(), self.u_cols[:prev].ravel()])
            h.changeColsBounds(cols.size, cols.astype(np.int32), self._col_lb[cols],
                               self._col_ub[cols])
            rows = self.dyn_rows[:prev].ravel()
            h.changeRowsBounds(rows.size, rows.astype(np.int32), self._row_lb[rows],
                               self._row_ub[rows])
        if k:
            cols = np.concatenate([self.x_cols[1:k + 1].ravel(), self.u_cols[:k].ravel()])
            vals = np.concatenate([x_past[:, 1:].T.ravel(), u_past.T.ravel()])
            h.changeColsBounds(cols.size, cols.astype(np.int32), vals, vals)
            rows = self.dyn_rows[:k].ravel()
            inf = highspy.kHighsInf
            h.changeRowsBounds(rows.size, rows.astype(np.int32), np.full(rows.size, -inf),
                               np.full(rows.size, inf))
        self._fixed = k
        Q = self._Q
        self._Q = None
        try:
            return self._solve()
        finally:
            self._Q = Q
