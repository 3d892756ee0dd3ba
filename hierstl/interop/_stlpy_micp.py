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

* **Big-M per predicate** (``M=None``, the default). Each predicate instance a·y_t − b gets
  M_i = ρ̄ − min (a·y_t − b), the minimum over the box of the state bounds (x0 at t = 0) and
  the control bounds (y_t = C x_t + D u_t), and ρ gets the upper bound ρ̄ = the largest
  maximum of any predicate instance over the same box (stlpy's robustness is a max/min of
  predicate values, so it never exceeds ρ̄). With z = 0 the row then never binds, so the
  program is exactly stlpy's, with a far tighter relaxation than one M = 1000 (measured in
  ``benchmarks/bench_stlpy.py``). Where the bounds leave some predicate unbounded (no
  ``AddStateBounds``, say), stlpy's single M = 1000 is used for every predicate.
  ``M=<number>`` is stlpy's encoding with that one M (M ≤ 10⁶: beyond, HiGHS's integrality
  tolerance 10⁻⁶ times M is more than an output unit, so refused). ``big_m`` holds the
  constants of the last model, ``big_m_source`` where they came from.
* **A margin.** Each predicate row asks a·y_t − b ≥ ρ + ``MARGIN`` (10⁻⁶) where its binary
  is 1, and ρ ≥ max(0, ρ_min); the second stage (below) solves the continuous part with the
  binaries fixed at exactly 0 or 1 and a feasibility tolerance of 10⁻⁹. So the returned
  trajectory has stlpy robustness ≥ max(0, ρ_min) despite HiGHS's tolerances (without the
  margin, stlpy's robustness of an optimal plan came out as −5·10⁻¹⁴ on stlpy's
  stepping_stones). Predicates the bounds fix (those on x0 at t = 0) get no margin: their value
  is computed exactly, and a binary whose fixed predicate is below the floor is fixed to 0. A
  problem whose best robustness is reached only by a predicate that is not fixed, within
  10⁻⁶ of the floor, is reported infeasible. Should the final check ever fail (the second
  stage out of time), ``status`` says so instead of "Optimal".
* **The second stage.** After the MILP, the continuous program with its binaries fixed is
  solved: an LP (cost −ρ with the robustness cost; HiGHS's simplex), or with
  ``AddQuadraticCost(Q, R)`` the convex QP (cost −ρ + Σ xᵀQx + uᵀRu; Clarabel, pinned for
  :mod:`hierstl.design`, since HiGHS's QP solver did not finish it on stlpy's
  RandomMultitarget in 30 s). HiGHS solves no mixed-integer QP, so that is the optimum for the
  MILP's discrete choice, not necessarily the MIQP optimum Gurobi returns. When the QP is not
  solved, the LP is solved instead (the quadratic cost is then not minimized).
  ``second_stage`` says what ran and how it ended. Only the rows that can bind enter it: the
  dynamics and outputs, and a·y_t − ρ ≥ b (+ margin) of the predicates whose binary is 1.
* **One time limit** (``time_limit`` seconds) for the whole ``Solve()``: passing the model,
  the MILP and the second stage share it (the MILP gets 90 % of what passing the model left,
  the second stage the rest — its LP/QP has no binaries and takes a fraction of that; none
  left: it is skipped and ``second_stage`` says so). At the limit the incumbent is returned
  when one exists; ``status`` says so. Gurobi's stlpy wrapper returns ``None`` unless optimal.
* **Add… after Solve.** Every ``Add…`` call changes the recorded problem (bounds intersect,
  costs add up, ρ_min only rises, as stlpy's constraints would); the next ``Solve()`` passes
  the changed model to HiGHS (the rows over the formula tree are built once, in the
  constructor; the big-M constants follow the bounds). ``AddDynamicsConstraints`` and
  ``AddSTLConstraints`` are called by the constructor; a repeated call adds nothing (stlpy's
  would add an identical copy).
* ``Solve()`` returns stlpy's ``spec.robustness`` of the returned trajectory (y = C x + D u of
  the returned x, u) as ``rho``; the MICP's own ρ variable is ``micp_rho``, HiGHS's relative
  MIP gap ``mip_gap``.
* **Size.** The model's columns, rows and nonzeros are counted from the formula tree before
  anything is built (:func:`micp_size`); above :data:`MAX_NONZEROS` the constructor refuses.
* **Infeasible.** ``Solve()`` returns stlpy's ``(None, None, -inf, seconds)``; ``reason`` says
  why and, for a conjunction at the root, names the first conjunct that is infeasible on its
  own (with the dynamics and the bounds) when the remaining time allows finding it.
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
from collections import Counter
from dataclasses import dataclass
from typing import Any

import highspy
import numpy as np
from scipy import sparse
from stlpy.STL import LinearPredicate

from hierstl.errors import StlpySolverError
from hierstl.milp.encoding import ModelBuilder
from hierstl.milp.program import highs_lp, new_highs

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

__all__ = ["MARGIN", "MAX_M", "MAX_NONZEROS", "SECOND_STAGE_SHARE", "HighsMICPSolver", "MicpSize",
           "micp_size"]

_INF = math.inf
#: The margin on ρ (module docstring).
MARGIN = 1e-6
#: The largest single big-M accepted (module docstring).
MAX_M = 1e6
#: The share of the time left after passing the model that ``Solve`` keeps for the second
#: stage (the MILP gets the rest).
SECOND_STAGE_SHARE = 0.1
#: The largest model built (nonzeros of the constraint matrix): measured, 4.3 million
#: nonzeros (stlpy's ReachAvoid at T = 60000) take 4 s and 1 GB to build, before HiGHS.
MAX_NONZEROS = 5_000_000
_STLPY_M = 1000.0


@dataclass(frozen=True)
class MicpSize:
    """The size of stlpy's MICP for (spec, sys, T), counted without building it.

    Attributes
    ----------
    columns, rows, nonzeros : int
        Of the constraint matrix.
    binaries : int
        Predicate instances (one binary each).
    """

    columns: int
    rows: int
    nonzeros: int
    binaries: int


def micp_size(spec: Any, sys: Any, T: int) -> MicpSize:
    """Count the MICP of :class:`HighsMICPSolver` (shared subformulas counted once, then
    multiplied by their occurrences).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        Linear predicates only.
    sys : stlpy.systems.LinearSystem
        The system.
    T : int
        The horizon.

    Returns
    -------
    MicpSize
    """
    memo: dict[int, tuple[int, int, int, int]] = {}

    def visit(f: Any) -> tuple[int, int, int, int]:  # columns below, rows, nonzeros, binaries
        key = id(f)
        if key not in memo:
            if isinstance(f, LinearPredicate):
                memo[key] = (0, 1, int(np.count_nonzero(f.a)) + 2, 1)
            else:
                objs = {id(g): g for g in f.subformula_list}
                times = Counter(map(id, f.subformula_list))
                subs = [(times[i], visit(g)) for i, g in objs.items()]
                k = len(f.subformula_list)
                own = (k, 2 * k) if f.combination_type == "and" else (1, k + 1)
                memo[key] = (k + sum(c * s[0] for c, s in subs),
                             own[0] + sum(c * s[1] for c, s in subs),
                             own[1] + sum(c * s[2] for c, s in subs),
                             sum(c * s[3] for c, s in subs))
        return memo[key]

    below, rows, nnz, binaries = visit(spec)
    n, m, p, N = int(sys.n), int(sys.m), int(sys.p), int(T) + 1
    dyn = (N - 1) * (n + int(np.count_nonzero(sys.A)) + int(np.count_nonzero(sys.B)))
    out = N * (p + int(np.count_nonzero(sys.C)) + int(np.count_nonzero(sys.D)))
    return MicpSize((p + n + m) * N + 2 + below, (N - 1) * n + N * p + rows, dyn + out + nnz,
                    binaries)


def _highs_lp_solve(lp: highspy.HighsLp, left: float) -> tuple[np.ndarray | None, str]:
    """HiGHS's simplex on ``lp`` to a primal tolerance of 1e-9, within ``left`` seconds."""
    q = highspy.Highs()
    q.silent()
    q.passModel(lp)
    q.setOptionValue("time_limit", left)
    q.setOptionValue("primal_feasibility_tolerance", 1e-9)
    q.run()
    outcome = q.modelStatusToString(q.getModelStatus())
    if q.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None, outcome
    return np.asarray(q.getSolution().col_value, float), outcome


def _clarabel_qp(H: sparse.csc_matrix, cost: np.ndarray, A: sparse.csc_matrix, lb: np.ndarray,
                 ub: np.ndarray, lo: np.ndarray, hi: np.ndarray, left: float
                 ) -> tuple[np.ndarray | None, str]:
    """min ½ vᵀ H v + costᵀ v s.t. lo ≤ A v ≤ hi, lb ≤ v ≤ ub with Clarabel (interior point,
    feasibility tolerance 1e-9); HiGHS's active-set QP solver does not finish this QP on
    stlpy's RandomMultitarget in 30 s (its Hessian is singular on y and ρ)."""
    import clarabel  # type: ignore[import-untyped]  # no py.typed at the pinned 0.11.1

    n = A.shape[1]
    E = sparse.vstack([A, sparse.identity(n, format="csc")]).tocsc()
    low, high = np.concatenate([lo, lb]), np.concatenate([hi, ub])
    eq = low == high
    up = ~eq & np.isfinite(high)
    down = ~eq & np.isfinite(low)
    M = sparse.vstack([E[eq], E[up], -E[down]]).tocsc()
    rhs = np.concatenate([low[eq], high[up], -low[down]])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.time_limit = float(left)
    settings.tol_feas = 1e-9
    cones = [clarabel.ZeroConeT(int(eq.sum())),
             clarabel.NonnegativeConeT(int(up.sum() + down.sum()))]
    sol = clarabel.DefaultSolver(sparse.triu(H).tocsc(), cost, M, rhs, cones, settings).solve()
    outcome = f"Clarabel: {sol.status}"
    if sol.status != clarabel.SolverStatus.Solved:
        return None, outcome
    x = np.clip(np.asarray(sol.x, float), lb, ub)  # fixed columns (x0) exactly
    return x, outcome


@dataclass(frozen=True)
class _Predicates:
    """The predicate instances of the MICP: row, binary column, step, a (rows), b."""

    rows: np.ndarray
    z: np.ndarray
    t: np.ndarray
    a: np.ndarray
    b: np.ndarray


def _interval(g: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of g · v: their minimum and maximum over lo ≤ v ≤ hi (0 · inf = 0)."""
    with np.errstate(invalid="ignore"):
        a, b = g * lo, g * hi
    a = np.where(g == 0, 0.0, a)
    b = np.where(g == 0, 0.0, b)
    return np.minimum(a, b).sum(axis=1), np.maximum(a, b).sum(axis=1)


class HighsMICPSolver(stlpy_solver_base()):  # type: ignore[misc]  # stlpy is untyped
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
        Horizon (≥ the spec's horizon); the trajectory has T + 1 steps.
    M : float, optional
        None (default): a big-M per predicate from the bounds; a number in (0, 10⁶]: stlpy's
        single big-M (stlpy's default is 1000).
    robustness_cost : bool
        Maximize ρ (stlpy's default True).
    presolve : bool
        HiGHS presolve on (default) or off.
    verbose : bool
        stlpy's default True: HiGHS's log on the console and, after ``Solve``, one line with
        the status, the seconds and stlpy's robustness (or why there is no trajectory).
    time_limit : float
        Seconds for the whole ``Solve()`` (default 60).
    **options
        Options of stlpy's other solvers (``solver``, ``k``, ``method``) are refused saying
        what to use instead; any other name is refused.

    Raises
    ------
    StlpySolverError
        A system other than a ``LinearSystem``, a non-linear predicate, T ≤ 0 or shorter than
        the spec's horizon, x0 of the wrong shape, M ≤ 0 or above 10⁶, a bad time limit, an
        option of another stlpy solver, a model above :data:`MAX_NONZEROS` (the message names
        the argument).
    """

    #: What to use instead of the stlpy options this solver does not take.
    _INSTEAD = {
        "solver": "it always solves with HiGHS (for Gurobi or Mosek use stlpy's own solver)",
        "k": "it solves the exact MICP, nothing is smoothed (drop k)",
        "method": "it solves the MICP with HiGHS, not with scipy.optimize (drop method)",
    }

    def __init__(self, spec: Any, sys: Any, x0: Any, T: int, M: float | None = None,
                 robustness_cost: bool = True, presolve: bool = True, verbose: bool = True,
                 time_limit: float = 60.0, **options: Any) -> None:
        who = "HighsMICPSolver"
        check_stlpy_options(options, who, self._INSTEAD,
                            ("M", "robustness_cost", "presolve", "verbose", "time_limit"))
        _check_system(sys)
        T, x0 = check_horizon_and_x0(T, x0, sys.n, who)
        check_spec_linear(spec, sys.p, who)
        check_spec_horizon(spec, T, who)
        _check_m(M)
        if isinstance(time_limit, bool) or not (isinstance(time_limit, int | float)
                                                and time_limit > 0):
            raise StlpySolverError(f"{who}: argument time_limit must be a number of seconds > 0,"
                                   f" got {time_limit!r}")
        size = micp_size(spec, sys, T)
        if size.nonzeros > MAX_NONZEROS:
            raise StlpySolverError(
                f"{who}: the model would have {size.columns:,} columns, {size.rows:,} rows and "
                f"{size.nonzeros:,} nonzeros (T = {T}), above the {MAX_NONZEROS:,} this solver "
                "builds (about 250 bytes each, before HiGHS copies them); shorten T or simplify "
                "the spec")
        super().__init__(spec, sys, x0, T, verbose)
        self.size = size
        self.M = None if M is None else float(M)
        self.presolve = bool(presolve)
        self.time_limit = float(time_limit)
        self.robustness_cost = False
        self.rho_min = 0.0
        self.bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.status = "not solved"
        self.reason = ""
        self.micp_rho = math.nan
        self.mip_gap = math.nan
        self.second_stage = "none"
        self.big_m: np.ndarray = np.zeros(0)
        self.big_m_source = ""
        self.stage_seconds: dict[str, float] = {}
        self.stage_limits: dict[str, float] = {}
        self._Q: np.ndarray | None = None
        self._R: np.ndarray | None = None
        self._model: highspy.Highs | None = None
        self._last: np.ndarray | None = None
        self._pred = _Predicates(*(np.zeros(0, np.int64),) * 3, np.zeros((0, sys.p)),
                                 np.zeros(0))
        self._root_rows: list[tuple[int, Any]] = []
        self._added = {"dynamics": False, "stl": False}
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
        """x_0 = x0, x_{t+1} = A x_t + B u_t, y_t = C x_t + D u_t (once; module docstring)."""
        if self._added["dynamics"]:
            return
        self._added["dynamics"] = True
        sys = self.sys
        A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
        C, D = np.asarray(sys.C, float), np.asarray(sys.D, float)
        n, p = sys.n, sys.p
        dyn = np.hstack([np.eye(n), -A, -B])
        cols = np.hstack([self.x_cols[1:], self.x_cols[:-1], self.u_cols[:-1]])
        self.dyn_rows = self._block_rows(dyn, cols).reshape(self.T - 1, n)
        out = np.hstack([np.eye(p), -C, -D])
        self._block_rows(out, np.hstack([self.y_cols, self.x_cols, self.u_cols]))
        self._first_tree_row = self._b.n_rows

    def _block_rows(self, pattern: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``pattern @ v[cols[t]] = 0`` for every t (one block of rows per t)."""
        ii, jj = np.nonzero(pattern)
        steps, r = cols.shape[0], pattern.shape[0]
        t = np.repeat(np.arange(steps), ii.size)
        zero = np.zeros(steps * r)
        return self._b.sparse_rows(t * r + np.tile(ii, steps), cols[t, np.tile(jj, steps)],
                                   np.tile(pattern[ii, jj], steps), zero, zero)

    def AddSTLConstraints(self) -> None:
        """The big-M encoding of stlpy's formula tree (once; module docstring).

        One column per (subformula, step) instance, numbered in a walk of the tree; then every
        row at once: a·y_t − ρ (its −M z entry and its bound follow the bounds, set when the
        model is passed) per predicate, z ≤ z_i per "and" child, z ≤ Σ z_i per "or".
        """
        if self._added["stl"]:
            return
        self._added["stl"] = True
        b = self._b
        base = b.n_cols  # z_spec; the instances follow
        preds: list[tuple[Any, int, int]] = []  # (predicate, z, t)
        pairs: list[tuple[int, int]] = []  # "and": (z, z_child)
        ors_i: list[int] = []
        ors_j: list[int] = []
        ors_v: list[float] = []
        n_or = 0
        root_children: list[Any] = []
        stack: list[tuple[Any, int, int]] = [(self.spec, base, 0)]
        nxt = base + 1
        while stack:
            f, z, t = stack.pop()
            if isinstance(f, LinearPredicate):
                preds.append((f, z, t))
                continue
            k = len(f.subformula_list)
            kids = range(nxt, nxt + k)
            nxt += k
            if f.combination_type == "and":
                pairs.extend((z, c) for c in kids)
                if z == base:
                    root_children = list(f.subformula_list)
            else:
                ors_i.extend([n_or] * (k + 1))
                ors_j.append(z)
                ors_j.extend(kids)
                ors_v.append(1.0)
                ors_v.extend([-1.0] * k)
                n_or += 1
            # reversed: the first child is taken next (the columns in the order of a
            # recursive walk, stlpy's own)
            stack.extend(reversed(list(zip(f.subformula_list, kids,
                                           (t + int(ts) for ts in f.timesteps), strict=True))))
        lb = np.zeros(nxt - base)
        lb[0] = 1.0  # z_spec == 1
        ub = np.full(nxt - base, _INF)
        ub[0] = 1.0
        z_pred = np.array([q[1] for q in preds], np.int64)
        ub[z_pred - base] = 1.0
        b.cols(nxt - base, lb, ub)
        for c in z_pred.tolist():
            b.integer[c] = True
        self._encode_predicates(preds, z_pred)
        if pairs:
            pz = np.array(pairs, np.int64)
            i = np.repeat(np.arange(len(pairs)), 2)
            v = np.tile([1.0, -1.0], len(pairs))
            rows = b.sparse_rows(i, pz.ravel(), v, np.full(len(pairs), -_INF),
                                 np.zeros(len(pairs)))
            at_root = pz[:, 0] == base
            self._root_rows = list(zip(rows[at_root].tolist(), root_children, strict=True))
        if n_or:
            b.sparse_rows(np.array(ors_i), np.array(ors_j), np.array(ors_v),
                          np.full(n_or, -_INF), np.zeros(n_or))

    def _encode_predicates(self, preds: list[tuple[Any, int, int]], z: np.ndarray) -> None:
        """The rows a·y_t − ρ of the predicate instances (bounds and −M z set later)."""
        distinct: dict[int, int] = {}
        vecs: list[np.ndarray] = []
        offs: list[float] = []
        which = np.empty(len(preds), np.int64)
        for k, (f, _, _) in enumerate(preds):
            key = id(f)
            if key not in distinct:
                distinct[key] = len(vecs)
                vecs.append(np.asarray(f.a, float).reshape(-1))
                offs.append(float(np.asarray(f.b, float).reshape(-1)[0]))
            which[k] = distinct[key]
        G = np.asarray(vecs).reshape(len(vecs), self.sys.p)[which]
        t = np.array([q[2] for q in preds], np.int64)
        n_p = len(preds)
        ii, jj = np.nonzero(G)
        i = np.concatenate([ii, np.arange(n_p)])
        j = np.concatenate([self.y_cols[t[ii], jj], np.full(n_p, self.rho_col)])
        v = np.concatenate([G[ii, jj], -np.ones(n_p)])
        rows = self._b.sparse_rows(i, j, v, np.full(n_p, -_INF), np.full(n_p, _INF))
        self._pred = _Predicates(rows, z, t, G, np.asarray(offs)[which])

    def AddRobustnessCost(self) -> None:
        """Minimize −ρ (the next ``Solve`` uses it, also after an earlier one)."""
        self.robustness_cost = True
        self._model = None

    def AddRobustnessConstraint(self, rho_min: float = 0.0) -> None:
        """ρ ≥ ρ_min; ρ ≥ 0 holds anyway (stlpy's), and a second call keeps the larger ρ_min.

        Parameters
        ----------
        rho_min : float
            Minimum robustness (0: satisfaction); finite (NaN and ±inf are refused).
        """
        self.rho_min = max(self.rho_min, check_rho_min(rho_min, "HighsMICPSolver"))
        self._model = None

    def AddControlBounds(self, u_min: Any, u_max: Any) -> None:
        """u_min ≤ u_t ≤ u_max for every t = 0 … T; a second call intersects, as stlpy's
        solvers (which add the constraints again) do.

        Parameters
        ----------
        u_min, u_max : (m,) arrays
            Input bounds.
        """
        self.bounds["u"] = intersect_bounds(self.bounds.get("u"), u_min, u_max, self.sys.m, "u",
                                            "HighsMICPSolver")
        self._model = None

    def AddStateBounds(self, x_min: Any, x_max: Any) -> None:
        """x_min ≤ x_t ≤ x_max for every t = 0 … T (x0 must satisfy them); a second call
        intersects.

        Parameters
        ----------
        x_min, x_max : (n,) arrays
            State bounds.
        """
        self.bounds["x"] = intersect_bounds(self.bounds.get("x"), x_min, x_max, self.sys.n, "x",
                                            "HighsMICPSolver", x0=np.asarray(self.x0, float))
        self._model = None

    def AddQuadraticCost(self, Q: Any, R: Any) -> None:
        """Σ_t x_tᵀ Q x_t + u_tᵀ R u_t (added to earlier ones), minimized in the second stage
        with the MILP's binaries fixed (module docstring: HiGHS has no MIQP).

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

    # -- the model -------------------------------------------------------------------------
    def _box(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n, m = self.sys.n, self.sys.m
        x_lo, x_hi = self.bounds.get("x", (np.full(n, -_INF), np.full(n, _INF)))
        u_lo, u_hi = self.bounds.get("u", (np.full(m, -_INF), np.full(m, _INF)))
        return x_lo, x_hi, u_lo, u_hi

    def _predicate_ranges(self) -> tuple[np.ndarray, np.ndarray]:
        """Each predicate instance's minimum and maximum of a·y_t − b over the box of the
        bounds (x_0 = x0)."""
        P = self._pred
        C, D = np.asarray(self.sys.C, float), np.asarray(self.sys.D, float)
        gx, gu = P.a @ C, P.a @ D
        x_lo, x_hi, u_lo, u_hi = self._box()
        at0 = P.t == 0
        lo_x, hi_x = _interval(gx, x_lo, x_hi)
        lo_x[at0] = hi_x[at0] = gx[at0] @ np.asarray(self.x0, float)
        lo_u, hi_u = _interval(gu, u_lo, u_hi)
        return lo_x + lo_u - P.b, hi_x + hi_u - P.b

    def _big_m(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, float]:
        """The big-M of each predicate row and ρ's upper bound (module docstring), for rows
        that ask a·y_t − b ≥ ρ + MARGIN."""
        if self.M is not None:
            self.big_m_source = f"M = {self.M:g} (given)"
            return np.full(lo.size, self.M), _INF
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            self.big_m_source = ("stlpy's M = 1000: the bounds leave some predicate unbounded "
                                 "(add state and control bounds for a per-predicate big-M)")
            return np.full(lo.size, _STLPY_M), _INF
        rho_max = float(hi.max())
        self.big_m_source = "per predicate, from the state and control bounds"
        return np.maximum(rho_max + MARGIN - lo, 1e-3), rho_max

    def _lp(self) -> highspy.HighsLp:
        """The HighsLp of the recorded problem (bounds, costs, ρ's bounds, big-M constants)."""
        b = self._b
        inf = highspy.kHighsInf
        lb, ub = np.asarray(b.lb, float), np.asarray(b.ub, float)
        x_lo, x_hi, u_lo, u_hi = self._box()
        lb[self.x_cols[1:]], ub[self.x_cols[1:]] = x_lo, x_hi
        lb[self.x_cols[0]] = ub[self.x_cols[0]] = np.asarray(self.x0, float)
        lb[self.u_cols], ub[self.u_cols] = u_lo, u_hi
        p_lo, p_hi = self._predicate_ranges()
        M, rho_max = self._big_m(p_lo, p_hi)
        self.big_m = M
        floor = max(0.0, self.rho_min)
        lb[self.rho_col], ub[self.rho_col] = floor, rho_max
        rows, zs = self._pred.rows, self._pred.z
        # a predicate the bounds fix (x0 at t = 0) needs no margin: stlpy computes the same
        # number; when it is below the floor its binary is 0
        fixed = p_lo == p_hi
        ub[zs[fixed & (p_lo < floor)]] = 0.0
        row_lo, row_hi = np.asarray(b.row_lo, float), np.asarray(b.row_hi, float)
        row_lo[rows] = self._pred.b - M + np.where(fixed, 0.0, MARGIN)
        A = (b.matrix() + sparse.csc_matrix((-M, (rows, zs)), shape=(b.n_rows, b.n_cols))).tocsc()
        cost = np.zeros(b.n_cols)
        cost[self.rho_col] = -1.0 if self.robustness_cost else 0.0
        self._col_lb, self._col_ub = np.clip(lb, -inf, inf), np.clip(ub, -inf, inf)
        self._row_lb, self._row_ub = np.clip(row_lo, -inf, inf), np.clip(row_hi, -inf, inf)
        self._matrix = A
        return highs_lp(A, cost, self._col_lb, self._col_ub, self._row_lb, self._row_ub,
                         np.asarray(b.integer, bool))

    def _highs(self) -> highspy.Highs:
        """The HiGHS model, passed again when an ``Add…`` changed the problem."""
        if self._model is None:
            h = new_highs()
            if self.verbose:
                h.setOptionValue("output_flag", True)
            h.setOptionValue("presolve", "on" if self.presolve else "off")
            h.setOptionValue("random_seed", 0)
            h.setOptionValue("threads", 1)
            h.passModel(self._lp())
            self._fixed = 0  # past steps fixed by a replan
            self._model = h
        return self._model

    # -- solving ---------------------------------------------------------------------------
    def Solve(self) -> tuple[np.ndarray | None, np.ndarray | None, float, float]:
        """Solve the MICP, then the second stage, within ``time_limit`` seconds in all.

        Returns
        -------
        x : (n, T+1) array or None
        u : (m, T+1) array or None
        rho : float
            stlpy's ``spec.robustness`` of (x, u) at step 0 (−inf when no solution).
        solve_time : float
            Seconds of the whole call.
        """
        t0 = time.perf_counter()
        self._highs()
        self.stage_seconds = {"model": time.perf_counter() - t0}
        x, u, rho, seconds = self._solve(t0, second_stage=True)
        self.reason = ""
        if x is None:
            self.reason = self._explain(t0)
            seconds = time.perf_counter() - t0
        if self.verbose:
            print_outcome("HighsMICPSolver", self.status, seconds, rho,
                          self.reason or f"second stage: {self.second_stage}")
        return x, u, rho, seconds

    def _solve(self, t0: float, second_stage: bool
               ) -> tuple[np.ndarray | None, np.ndarray | None, float, float]:
        h = self._model
        assert h is not None
        left = self.time_limit - (time.perf_counter() - t0)
        share = SECOND_STAGE_SHARE if second_stage else 0.0
        self.stage_limits = {"milp": max((1.0 - share) * left, 1e-3)}
        h.setOptionValue("time_limit", self.stage_limits["milp"])
        if self._last is not None:  # warm start: the previous solution as a starting point
            sol = highspy.HighsSolution()
            sol.col_value = list(self._last)
            sol.value_valid = True
            h.setSolution(sol)
        t1 = time.perf_counter()
        h.run()
        self.stage_seconds["milp"] = time.perf_counter() - t1
        self.status = h.modelStatusToString(h.getModelStatus())
        self.mip_gap = float(h.getInfo().mip_gap)
        self.second_stage = "none"
        if h.getInfo().primal_solution_status != 2:
            self.micp_rho = -math.inf
            return no_solution(time.perf_counter() - t0)
        col = np.asarray(h.getSolution().col_value, float)
        self._last = col.copy()
        self.micp_rho = float(col[self.rho_col])
        if second_stage:
            left = self.time_limit - (time.perf_counter() - t0)
            self.stage_limits["second"] = left
            if left > 1e-3:
                col = self._second(col, left)
            else:
                self.second_stage = "skipped: the MILP used up time_limit"
        x = col[self.x_cols].T.copy()
        u = col[self.u_cols].T.copy()
        y = np.asarray(self.sys.C, float) @ x + np.asarray(self.sys.D, float) @ u
        rho = float(np.asarray(self.spec.robustness(y, 0)).reshape(-1)[0])
        floor = max(0.0, self.rho_min)
        if rho < floor:
            self.status += (f" (but stlpy's robustness {rho:.3g} < {floor:g}: HiGHS's "
                            f"tolerances; second stage: {self.second_stage})")
        return x, u, rho, time.perf_counter() - t0

    def _second(self, col: np.ndarray, left: float) -> np.ndarray:
        """The QP (with a quadratic cost) or LP with the binaries fixed at ``col``'s rounded
        values; a QP HiGHS does not solve falls back to the LP (module docstring)."""
        t1 = time.perf_counter()
        note = ""
        if self._Q is not None and self._R is not None:
            out, outcome = self._fixed_binaries(col, left, quadratic=True)
            if out is not None:
                self.second_stage = f"QP with the MILP's binaries fixed: {outcome}"
                self.stage_seconds["second"] = time.perf_counter() - t1
                return out
            note = f"QP failed ({outcome}), quadratic cost not minimized; "
        out, outcome = self._fixed_binaries(col, left - (time.perf_counter() - t1), False)
        self.stage_seconds["second"] = time.perf_counter() - t1
        if out is None:
            self.second_stage = f"{note}LP failed ({outcome}); MILP solution kept"
            return col
        self.second_stage = f"{note}LP with the MILP's binaries fixed: {outcome}"
        return out

    def _fixed_binaries(self, col: np.ndarray, left: float, quadratic: bool
                        ) -> tuple[np.ndarray | None, str]:
        """The continuous program for the binaries of ``col`` (rounded): the columns y, x, u,
        ρ, the dynamics and output rows, and a·y_t − ρ ≥ b (+ margin) for each predicate
        whose binary is 1 (the others' rows, and the tree's, do not bind)."""
        if left <= 1e-3:
            return None, "no time left"
        nc = self.rho_col + 1  # y, x, u and ρ are the first columns
        on = np.round(col[self._pred.z]) == 1
        rows = np.concatenate([np.arange(self._first_tree_row), self._pred.rows[on]])
        A = self._matrix[rows][:, :nc].tocsc()
        lo = self._row_lb[rows].copy()
        lo[self._first_tree_row:] += self.big_m[on]
        cost = np.zeros(nc)
        cost[self.rho_col] = -1.0 if self.robustness_cost else 0.0
        lb, ub, hi = self._col_lb[:nc], self._col_ub[:nc], self._row_ub[rows]
        if quadratic:
            x, outcome = _clarabel_qp(self._hessian(nc), cost, A, lb, ub, lo, hi, left)
        else:
            x, outcome = _highs_lp_solve(highs_lp(A, cost, lb, ub, lo, hi, np.zeros(nc, bool)),
                                         left)
        if x is None:
            return None, outcome
        out = col.copy()
        out[:nc] = x
        return out, outcome

    def _hessian(self, n_cols: int) -> sparse.csc_matrix:
        """H of Σ_t x_tᵀ Q x_t + u_tᵀ R u_t = ½ vᵀ H v (H = 2 Q, 2 R blocks) over the first
        ``n_cols`` columns."""
        assert self._Q is not None and self._R is not None
        ii, jj, vv = [], [], []
        for blk, cols in ((self._Q, self.x_cols), (self._R, self.u_cols)):
            r, c = np.nonzero(blk)
            ii.append(cols[:, r].ravel())
            jj.append(cols[:, c].ravel())
            vv.append(np.tile(2.0 * blk[r, c], cols.shape[0]))
        return sparse.csc_matrix((np.concatenate(vv), (np.concatenate(ii), np.concatenate(jj))),
                                 shape=(n_cols, n_cols))

    def _explain(self, t0: float) -> str:
        """Why there is no trajectory; for an infeasible conjunction at the root, the first
        conjunct that is infeasible alone (within the time left)."""
        rho_lb = max(0.0, self.rho_min)
        if self.status != "Infeasible":
            return (f"HiGHS: {self.status}; no feasible trajectory found within time_limit = "
                    f"{self.time_limit:g} s")
        base = (f"HiGHS proves that no trajectory within the bounds satisfies the spec with "
                f"robustness >= {rho_lb:g}")
        h = self._model
        assert h is not None
        lp = h.getLp()
        for i, (_, sub) in enumerate(self._root_rows):
            left = self.time_limit - (time.perf_counter() - t0)
            if left <= 1e-2 or len(self._root_rows) < 2:
                break
            q = new_highs()
            q.passModel(lp)
            for j, (other, _) in enumerate(self._root_rows):
                if j != i:
                    q.changeRowBounds(other, -highspy.kHighsInf, highspy.kHighsInf)
            q.setOptionValue("time_limit", left)
            q.run()
            if q.getModelStatus() == highspy.HighsModelStatus.kInfeasible:
                return f"{base}: {_describe(sub, i)} alone is infeasible"
        return base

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
        states came from the disturbed system), the past columns fixed; the second stage is
        skipped (MPC runs on the MILP); ``time_limit`` bounds each re-plan.
        """
        x_past = np.asarray(x_past, float)
        u_past = np.asarray(u_past, float)
        k = x_past.shape[1] - 1
        if x_past.shape[0] != self.sys.n or u_past.shape != (self.sys.m, k) or not 0 <= k < self.T:
            raise StlpySolverError(f"HighsMICPSolver.replan: expected x_past (n, k+1) and u_past "
                                   f"(m, k) with k < T + 1, got {x_past.shape}, {u_past.shape}")
        t0 = time.perf_counter()
        h = self._highs()
        inf = highspy.kHighsInf
        prev = self._fixed
        if prev:  # undo the previous replan's fixing
            cols = np.concatenate([self.x_cols[1:prev + 1].ravel(), self.u_cols[:prev].ravel()])
            h.changeColsBounds(cols.size, cols.astype(np.int32), self._col_lb[cols],
                               self._col_ub[cols])
            for r in self.dyn_rows[:prev].ravel():
                h.changeRowBounds(int(r), float(self._row_lb[r]), float(self._row_ub[r]))
        if k:
            cols = np.concatenate([self.x_cols[1:k + 1].ravel(), self.u_cols[:k].ravel()])
            vals = np.concatenate([x_past[:, 1:].T.ravel(), u_past.T.ravel()])
            h.changeColsBounds(cols.size, cols.astype(np.int32), vals, vals)
            for r in self.dyn_rows[:k].ravel():
                h.changeRowBounds(int(r), -inf, inf)
        self._fixed = k
        return self._solve(t0, second_stage=False)


def _describe(f: Any, i: int) -> str:
    """Conjunct ``i`` of the spec, in words (stlpy's name when it has one)."""
    if f.name:
        return f"the subformula '{f.name}' (conjunct {i} of the spec)"
    subs = getattr(f, "subformula_list", ())
    if subs and all(g is subs[0] for g in subs):
        op = "always" if f.combination_type == "and" else "eventually"
        inner = f" '{subs[0].name}'" if subs[0].name else ""
        return (f"conjunct {i} of the spec ({op} [{min(f.timesteps)}, {max(f.timesteps)}] of "
                f"a subformula{inner})")
    return f"conjunct {i} of the spec"


def _check_system(sys: Any) -> None:
    from stlpy.systems import LinearSystem

    if not isinstance(sys, LinearSystem):
        raise StlpySolverError(
            f"HighsMICPSolver: argument sys must be an stlpy LinearSystem (x+ = A x + B u, "
            f"y = C x + D u), got {type(sys).__name__}; for nonlinear systems use "
            "HierarchicalSolver (stlpy's Unicycle) or stlpy's ScipyGradientSolver")


def _check_m(M: Any) -> None:
    if M is None:
        return
    if isinstance(M, bool) or not (isinstance(M, int | float) and math.isfinite(M) and M > 0):
        raise StlpySolverError(f"HighsMICPSolver: argument M must be None (a big-M per "
                               f"predicate from the bounds) or a finite number > 0 (stlpy's "
                               f"default 1000), got {M!r}")
    if M > MAX_M:
        raise StlpySolverError(
            f"HighsMICPSolver: argument M = {M:g} is above {MAX_M:g}: HiGHS accepts a binary "
            f"within 1e-6 of 0 or 1, which relaxes a predicate by M * 1e-6 (here {M * 1e-6:g} "
            "output units); use M=None (a big-M per predicate from the bounds) or M <= 1e6")
