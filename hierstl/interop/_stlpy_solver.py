"""The hierarchy as a drop-in stlpy solver: :class:`HierarchicalSolver`.

A stlpy script changes one line::

    solver = HierarchicalSolver(spec, sys, x0, T)          # was GurobiMICPSolver(...)
    solver.AddControlBounds(u_min, u_max)
    solver.AddStateBounds(x_min, x_max)
    solver.AddQuadraticCost(Q, R)                           # accepted, not used (below)
    x, u, rho, solve_time = solver.Solve()
    print(solver.design)                                    # which abstraction, ε, K, bounds
    runs = solver.run_closed_loop(n_runs=100, w_bar=0.01, seed=0)

Which abstraction (``abstraction="auto"``, recorded with the reason in ``solver.design``):

1. stlpy's ``DoubleIntegrator(d)`` (both bounds set): first the 2-D single integrator
   z⁺ = z + v, v ∈ [−s, s]^d (``speed`` s, default 0.2), its certified tracking interface and the
   tTLT (or the MILP, ``backend="milp"``) of φ_syn^ε, φ_syn = φ ∧ G(positions in the bounds);
   with the tTLT, the MILP first decides whether a plan exists (the tree is built only then).
   Before any of that, a cheap certain test (:mod:`hierstl.interop._stlpy_prescreen`: an
   interval upper bound of ρ^φ over the 2-D Σ′'s reachable boxes < 0) skips the attempt.
   It is kept only when every run satisfies the spec with u ∈ U and **every** state component
   (velocities too) within the bounds.
2. Otherwise — it was infeasible, left a bound, or the system is another ``LinearSystem`` —
   the same-dimension abstraction Σ′: z⁺ = A z + B v with u = v − K (x − z) (module
   :mod:`hierstl.interop._stlpy_same_dim`: K, the error set, ε, U′ = U ⊖ K E, X′ = X ⊖ E, φ^ε
   by the MILP; predicates on inputs tightened through K). A system (A, B) that is not
   stabilizable is refused (:class:`~hierstl.errors.NotStabilizableError`).
3. stlpy's ``Unicycle``: first the look-ahead interface and the 2-D single integrator (speed
   1.0); when that fails, the deterministic unicycle itself as Σ′, planned by sequential MILPs
   and verified on the nonlinear model (:mod:`hierstl.interop._stlpy_unicycle`; nominal only:
   under disturbances it certifies nothing, which ``run_closed_loop`` prints).

How stlpy's interface maps (the shared semantics of :mod:`hierstl.interop._stlpy_checks`):

* ``AddControlBounds`` / ``AddStateBounds`` — constraints that accumulate (a second call
  intersects); each is kept for every disturbance in W where the design certifies it, and a
  result that leaves one is never reported as a success. Without control bounds, U′ is the box
  [−100, 100]^m (a restriction; the 2-D abstraction then is not tried).
* ``AddQuadraticCost`` — validated and **ignored** (recorded in ``ignored``).
* ``AddRobustnessCost`` / ``robustness_cost`` — ignored (recorded); the hierarchy requires
  ρ^{φ^ε} ≥ 0 of the plan, which gives ρ ≥ 0 for every disturbance in W.
* ``AddRobustnessConstraint(rho_min)`` — ``rho_min <= 0`` is what the guarantee gives;
  ``rho_min > 0`` and NaN/inf are refused.
* ``Solve()`` — the closed loop with zero disturbance at the design's w̄ (default 0): ``x``
  (n, T+1), ``u`` (m, T+1), ``rho`` = stlpy's ``spec.robustness``, ``solve_time`` = the seconds
  of the whole call; stlpy's ``(None, None, -inf, t)`` when there is no plan (``status`` and,
  when ``verbose``, the printed line say why, naming the subformula). A nominal plan whose
  exact ρ is 0 but whose floating-point ρ is in [−1e-9, 0) (equality chains) is moved by single
  ulps to stlpy's ρ ≥ 0, dynamics kept to 1e-12 (:mod:`hierstl.interop._stlpy_exact`; said in
  ``design``); no tolerance enters the verdict.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from hierstl.design import unreachable_unstable_mode
from hierstl.errors import (
    MilpInfeasibleError,
    NoDesignError,
    NotStabilizableError,
    StlpySolverError,
)

from ._stlpy_backends import (
    double_integrator_dimension,
    empty_result,
    position_rows,
    problem,
    run_hierarchical,
)
from ._stlpy_checks import (
    check_horizon_and_x0,
    check_number,
    check_psd,
    check_rho_min,
    check_spec_horizon,
    check_spec_linear,
    check_stlpy_options,
    every_run_satisfies,
    intersect_bounds,
    no_solution,
    print_outcome,
    stlpy_solver_base,
)
from ._stlpy_exact import MAX_DEFICIT, exact_nominal
from ._stlpy_prescreen import single_integrator_bound
from ._stlpy_same_dim import (
    DesignChoice,
    design_same_dimension,
    plan_same_dimension,
    run_same_dimension,
)
from ._stlpy_same_dim_ttlt import ttlt_plan
from ._stlpy_scenarios import ScenarioResult, custom_setup
from ._stlpy_unicycle import plan_unicycle

__all__ = ["HierarchicalSolver"]




def _outside(x: np.ndarray, bounds: dict[str, np.ndarray], lo_key: str, hi_key: str,
             tol: float = 1e-9) -> np.ndarray:
    """Per run: whether some component of x (B, T+1, n) leaves [lo, hi] (missing: unbounded)."""
    lo = bounds.get(lo_key)
    hi = bounds.get(hi_key)
    out = np.zeros(x.shape[0], bool)
    if lo is not None:
        out |= np.any(x < lo - tol, axis=(1, 2))
    if hi is not None:
        out |= np.any(x > hi + tol, axis=(1, 2))
    return out


def _robustness(spec: Any, sys: Any, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """stlpy's ``spec.robustness`` of each run, y = C x + D u with u of T+1 columns."""
    y = x @ np.asarray(sys.C, float).T + u @ np.asarray(sys.D, float).T
    return np.array([float(np.asarray(spec.robustness(y[b].T, 0)).reshape(-1)[0])
                     for b in range(x.shape[0])])


class HierarchicalSolver(stlpy_solver_base()):  # type: ignore[misc]  # stlpy is untyped
    """The hierarchy (Algorithms 1–2) behind stlpy's solver interface (module docstring).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        Linear predicates (stlpy's circle predicates too, for the unicycle); predicates may
        read inputs (y = C x + D u).
    sys : stlpy.systems.LinearSystem or stlpy.systems.Unicycle
        Any stabilizable ``LinearSystem`` (``DoubleIntegrator(d)`` included) or ``Unicycle``.
    x0 : (n,) or (n, 1) array
        Initial state.
    T : int
        Horizon (≥ the spec's horizon).
    w_bar : float
        The disturbance ``Solve`` designs for: W = [−w̄, w̄]^n (default 0: stlpy's setting).
    speed : float, optional
        Half-width s of the 2-D abstraction's U′ = [−s, s]^d (default 0.2; unicycle 1.0).
    backend : {"ttlt", "milp"}
        Algorithm 1 of the 2-D abstraction by the tTLT (default) or by the MILP (HiGHS); the
        same-dimension abstraction plans with the MILP (``same_dimension_planner`` below).
    abstraction : {"auto", "single_integrator", "same_dimension"}
        Which Σ′ (module docstring; default "auto").
    verbose : bool
        stlpy's default True: after ``Solve`` one line with the status, the seconds and the
        robustness (or the reason, naming the subformula), and the design.
    robustness_cost : bool
        Accepted as stlpy's MICP solvers take it; ignored like ``AddRobustnessCost``.
    time_limit : float
        HiGHS time limit (seconds) of each plan (default 60).
    **options
        The 2-D abstraction's options (``rule``, ``gain``, ``max_step``, ``lookahead``,
        ``overlap``, ``max_branches``, ``ball_facets``, ``milp_time_limit``), and
        ``same_dimension_planner``: ``"milp"`` (default) or ``"ttlt"`` — the tTLT of φ^ε on the
        same-dimension Σ′ where n_z ≤ 3, every state is an output and no predicate reads an
        input (:mod:`hierstl.interop._stlpy_same_dim_ttlt`; else the MILP, the reason in
        ``design.planner``). Not the default: on a 2-state example it took 18 s where the MILP
        took 0.9 s. Options of stlpy's
        other solvers (``M``, ``presolve``, ``k``, ``solver``, ``method``) are refused saying
        what to use instead.

    Raises
    ------
    StlpySolverError
        An unsupported system, a non-linear predicate, T ≤ 0 or shorter than the spec's
        horizon, x0 of the wrong shape, a bad w̄ or speed, an unknown backend or option.
    NotStabilizableError
        A ``LinearSystem`` whose (A, B) no feedback stabilizes (names the mode).
    """

    _OPTIONS = frozenset({"rule", "gain", "max_step", "lookahead", "overlap", "max_branches",
                          "ball_facets", "milp_time_limit", "same_dimension_planner"})
    _INSTEAD = {
        "M": "its MILP takes big-M constants from interval bounds of the states (drop M)",
        "presolve": "HiGHS presolves as it decides (drop presolve)",
        "solver": "it always plans with HiGHS (drop solver)",
        "k": "nothing is smoothed, the plan meets the exact robustness (drop k)",
        "method": "it plans with a MILP, not with scipy.optimize (drop method)",
    }
    _ABSTRACTIONS = ("auto", "single_integrator", "same_dimension")

    def __init__(self, spec: Any, sys: Any, x0: Any, T: int, w_bar: float = 0.0,
                 speed: float | None = None, backend: str = "ttlt", abstraction: str = "auto",
                 verbose: bool = True, robustness_cost: bool = True, time_limit: float = 60.0,
                 **options: Any) -> None:
        from stlpy.systems import LinearSystem
        from stlpy.systems import Unicycle as StlpyUnicycle

        who = "HierarchicalSolver"
        own = {k: options.pop(k) for k in list(options) if k in self._OPTIONS}
        check_stlpy_options(options, who, self._INSTEAD, (
            "w_bar", "speed", "backend", "abstraction", "verbose", "robustness_cost",
            "time_limit", *self._OPTIONS))
        unicycle = isinstance(sys, StlpyUnicycle)
        if not (unicycle or isinstance(sys, LinearSystem)):
            raise StlpySolverError(f"{who}: argument sys is a {type(sys).__name__}; expected an "
                                   "stlpy LinearSystem (any stabilizable one) or Unicycle")
        T, x0 = check_horizon_and_x0(T, x0, int(sys.n), who)
        check_spec_linear(spec, int(sys.p), who, allow_circles=unicycle)
        check_spec_horizon(spec, T, who)
        self.w_bar = check_number(w_bar, "w_bar", who)
        self.time_limit = check_number(time_limit, "time_limit", who, strict=True)
        if speed is not None:
            speed = check_number(speed, "speed", who, strict=True)
        if own.get("same_dimension_planner", "milp") not in ("milp", "ttlt"):
            raise StlpySolverError(f"{who}: option same_dimension_planner must be 'milp' or "
                                   f"'ttlt', got {own['same_dimension_planner']!r}")
        if backend not in ("ttlt", "milp"):
            raise StlpySolverError(f"{who}: argument backend must be 'ttlt' or 'milp', got "
                                   f"{backend!r}")
        if abstraction not in self._ABSTRACTIONS:
            raise StlpySolverError(f"{who}: argument abstraction must be one of "
                                   f"{self._ABSTRACTIONS}, got {abstraction!r}")
        if not unicycle:
            mode = unreachable_unstable_mode(sys.A, sys.B)
            if mode is not None:
                raise NotStabilizableError(
                    f"{who}: argument sys: (A, B) is not stabilizable — the mode with eigenvalue "
                    f"{mode[0]:.6g} is moved by no input, so no interface keeps the error of any "
                    "abstraction bounded; use HighsMICPSolver (open loop, no guarantee under "
                    "disturbances)")
        elif abstraction == "same_dimension":
            raise StlpySolverError(f"{who}: abstraction='same_dimension' needs a LinearSystem; "
                                   "stlpy's Unicycle uses the look-ahead interface (use 'auto')")
        super().__init__(spec, sys, x0, T, verbose)
        self.horizon = T
        self.speed = speed
        self.backend = backend
        self.abstraction = abstraction
        self.options = own
        self.bounds: dict[str, np.ndarray] = {}
        self.ignored: list[str] = ["robustness_cost=True"] if robustness_cost else []
        self.status = "not solved"
        self.result: ScenarioResult | None = None
        self.design: DesignChoice | None = None

    # -- stlpy's interface -----------------------------------------------------------------
    def AddDynamicsConstraints(self) -> None:
        """Nothing to add: the hierarchy simulates stlpy's own dynamics."""

    def AddSTLConstraints(self) -> None:
        """Nothing to add: Algorithm 1 builds the plan for the spec itself."""

    def AddRobustnessCost(self) -> None:
        """Ignored (recorded in ``ignored``): the hierarchy guarantees ρ ≥ 0 for every
        disturbance in W instead of maximizing ρ."""
        self.ignored.append("AddRobustnessCost")

    def AddRobustnessConstraint(self, rho_min: float = 0.0) -> None:
        """ρ ≥ ``rho_min``: the guarantee gives rho_min ≤ 0; larger, NaN and inf are refused.

        Parameters
        ----------
        rho_min : float
            Required robustness.
        """
        rho_min = check_rho_min(rho_min, "HierarchicalSolver")
        if rho_min > 0:
            raise StlpySolverError(
                f"HierarchicalSolver.AddRobustnessConstraint: rho_min = {rho_min!r} > 0 is not "
                "supported; the certificate guarantees rho >= 0 (satisfaction) for every "
                "disturbance in W. For a margin, enlarge w_bar (a larger W gives a larger ε)")

    def AddControlBounds(self, u_min: Any, u_max: Any) -> None:
        """u ∈ [u_min, u_max], added to earlier calls' bounds (certified: u_k ∈ U in every run).

        Parameters
        ----------
        u_min, u_max : (m,) arrays
            Input bounds (±inf allowed).
        """
        self._add("u", u_min, u_max, int(self.sys.m), None)

    def AddStateBounds(self, x_min: Any, x_max: Any) -> None:
        """x ∈ [x_min, x_max] for every state component, added to earlier calls' bounds.

        Parameters
        ----------
        x_min, x_max : (n,) arrays
            State bounds (±inf allowed); x0 must lie within them.
        """
        self._add("x", x_min, x_max, int(self.sys.n), np.asarray(self.x0, float))

    def _add(self, what: str, lo: Any, hi: Any, dim: int, x0: np.ndarray | None) -> None:
        prev = (self.bounds[f"{what}_min"], self.bounds[f"{what}_max"]) if (
            f"{what}_min" in self.bounds) else None
        lo, hi = intersect_bounds(prev, lo, hi, dim, what, "HierarchicalSolver", x0=x0)
        self.bounds[f"{what}_min"], self.bounds[f"{what}_max"] = lo, hi
        self.result = None

    def AddQuadraticCost(self, Q: Any, R: Any) -> None:
        """Validated and ignored (recorded in ``ignored``): inputs come from the plan.

        Parameters
        ----------
        Q : (n, n) array
            State weight.
        R : (m, m) array
            Input weight.
        """
        check_psd(Q, int(self.sys.n), "Q", "HierarchicalSolver")
        check_psd(R, int(self.sys.m), "R", "HierarchicalSolver")
        self.ignored.append("AddQuadraticCost")

    # -- the two abstractions ----------------------------------------------------------------
    def _two_d_reason(self) -> str:
        """Why the 2-D abstraction is not tried ("" when it is)."""
        from stlpy.systems import Unicycle as StlpyUnicycle

        if self.abstraction == "same_dimension":
            return "abstraction='same_dimension' was asked for"
        if isinstance(self.sys, StlpyUnicycle):
            return ""
        d = double_integrator_dimension(self.sys)
        if d is None:
            return "the system is not stlpy's double integrator"
        if position_rows(self.sys, d) is None:
            return "the positions are not outputs of the system"
        if any(k not in self.bounds for k in ("u_min", "x_min")):
            return "the 2-D abstraction needs control and state bounds"
        if not (np.all(np.isfinite(self.bounds["u_min"]))
                and np.all(np.isfinite(self.bounds["u_max"]))):
            return "the 2-D abstraction needs finite control bounds"
        return ""

    def _two_d_hopeless(self) -> str:
        """Why the 2-D abstraction certainly has no plan ("" when this cheap test cannot
        tell): an interval upper bound of ρ^φ over its reachable boxes is < 0
        (:mod:`hierstl.interop._stlpy_prescreen`). Only with ``abstraction="auto"`` and stlpy's
        double integrator (the unicycle's 2-D Σ′ is another one)."""
        from stlpy.systems import Unicycle as StlpyUnicycle

        if self.abstraction != "auto" or isinstance(self.sys, StlpyUnicycle):
            return ""
        d = double_integrator_dimension(self.sys)
        rows = position_rows(self.sys, d) if d is not None else None
        if rows is None:
            return ""
        setup = custom_setup(self.spec, self.sys, self.x0, self.horizon, self.bounds,
                             "HierarchicalSolver", "HierarchicalSolver")
        speed = setup.speed if self.speed is None else self.speed
        bound = single_integrator_bound(self.spec, rows, np.asarray(self.x0, float),
                                        self.horizon, speed, self.bounds["x_min"],
                                        self.bounds["x_max"])
        if bound >= 0:
            return ""
        return (f"the 2-D abstraction z+ = z + v, |v_i| <= {speed:g}, certainly has no plan: "
                f"over its reachable boxes within the position bounds, rho of the spec is at "
                f"most {bound:.4g} < 0 even at eps = 0 (interval bound), so its design and "
                "MILP were skipped")

    def _two_d(self, w: float, n_runs: int, seed: int, disturbances: str) -> ScenarioResult:
        setup = custom_setup(self.spec, self.sys, self.x0, self.horizon, self.bounds,
                             "HierarchicalSolver", "HierarchicalSolver")
        if self.speed is not None:
            setup = dataclasses.replace(setup, speed=self.speed)
        try:
            prob = problem(setup, w, self.options)
        except NoDesignError as exc:
            return empty_result(setup.name, self.backend, seed, w, math.nan, self.horizon,
                                "no design", str(exc), exc.seconds, setup.speed,
                                n_x=int(self.sys.n), n_u=int(self.sys.m))
        if self.backend == "ttlt" and self.abstraction == "auto":
            # the MILP of φ_syn^ε on the 2-D Σ′ decides whether a plan exists, in seconds;
            # the tTLT (whose construction may take much longer) is built only if one does
            check = run_hierarchical(prob, setup.name, "milp", 1, seed, w, self.options, "zero")
            if check.status != "ok":
                return check
        return run_hierarchical(prob, setup.name, self.backend, n_runs, seed, w, self.options,
                                disturbances)

    def _same_dim(self, w: float, n_runs: int, seed: int, disturbances: str, reason: str
                  ) -> tuple[ScenarioResult, DesignChoice]:
        t0 = time.perf_counter()
        design = design_same_dimension(self.sys, self.spec, self.bounds, w, reason)
        n, m, T = int(self.sys.n), int(self.sys.m), self.horizon
        if not design.certified:
            return empty_result("HierarchicalSolver", "same_dimension", seed, w, design.eps, T,
                                "no certificate", design.note, time.perf_counter() - t0,
                                n_x=n, n_u=m), design
        t1 = time.perf_counter()
        try:
            if self.options.get("same_dimension_planner", "milp") == "ttlt":
                plan, planner = ttlt_plan(self.sys, self.spec, np.asarray(self.x0, float), T,
                                          design)
            else:
                plan, planner = None, ("the MILP (default; same_dimension_planner='ttlt' asks "
                                       "for the tTLT where n_z <= 3)")
            design = dataclasses.replace(design, planner=planner)
            if plan is None:
                plan = plan_same_dimension(self.sys, self.spec, np.asarray(self.x0, float), T,
                                           design, self.time_limit)
        except MilpInfeasibleError as exc:
            kind = "infeasible" if exc.reason == "certified" else "timeout"
            return empty_result("HierarchicalSolver", "same_dimension", seed, w, design.eps, T,
                                kind, " ".join(str(exc).split()), t1 - t0,
                                construct_seconds=time.perf_counter() - t1, n_x=n,
                                n_u=m), design
        t2 = time.perf_counter()
        x, u = run_same_dimension(self.sys, plan, design, n_runs, w, seed, disturbances)
        rho = _robustness(self.spec, self.sys, x, u)
        repaired = ""
        if disturbances == "zero" and -MAX_DEFICIT <= rho[0] < 0:  # the nominal run: rounding
            x, u, rho, repaired = self._exact_nominal(x, u)
            design = dataclasses.replace(design, note=design.note + repaired)
        online = time.perf_counter() - t2
        u_ok = ~_outside(u, self.bounds, "u_min", "u_max")
        x_ok = ~_outside(x, self.bounds, "x_min", "x_max")
        bad = [f"{int(np.sum(~ok))} of {n_runs} runs {what}" for ok, what in (
            (rho >= 0, "have stlpy robustness < 0"), (u_ok, "leave the control bounds"),
            (x_ok, "leave the state bounds")) if not np.all(ok)]
        status = "violated" if bad else "ok"
        msg = ("; ".join(bad) if bad else f"{every_run_satisfies(n_runs)} the spec within every "
               f"bound (stlpy robustness >= {rho.min():.4g})")
        msg += (f"; eps = {design.eps:g}, plan rho^(phi^eps) >= {plan.milp_robustness:.3g}"
                + repaired)
        res = ScenarioResult("HierarchicalSolver", "same_dimension", seed, w, design.eps, T, x,
                             u[:, :T], rho, u_ok & x_ok, plan.seconds, online, status, msg,
                             t1 - t0, extra={"u_full": u, "states_in_X": x_ok})
        return res, design

    def _exact_nominal(self, x: np.ndarray, u: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
        """The zero-disturbance runs (all alike) moved by ulps to stlpy's ρ ≥ 0
        (:func:`~hierstl.interop._stlpy_exact.exact_nominal`), and the sentence saying so."""
        exact = exact_nominal(self.spec, self.sys, x[0], u[0], self.bounds)
        b = x.shape[0]
        return (np.repeat(exact.x[None], b, 0), np.repeat(exact.u[None], b, 0),
                np.full(b, exact.rho), f"; {exact.describe()}" if exact.moves else "")

    def _attempt(self, w: float, n_runs: int, seed: int, disturbances: str
                 ) -> tuple[ScenarioResult, DesignChoice]:
        """The 2-D abstraction where it applies and succeeds, else the same-dimension one."""
        from stlpy.systems import Unicycle as StlpyUnicycle

        why_not = self._two_d_reason() or self._two_d_hopeless()
        if not why_not:
            res = self._two_d(w, n_runs, seed, disturbances)
            x_ok = ~_outside(res.x, self.bounds, "x_min", "x_max") if res.n_runs else None
            if res.success and x_ok is not None and np.all(x_ok):
                return res, DesignChoice("single integrator", "the 2-D abstraction plans and "
                                         "keeps every bound", w, res.eps, True,
                                         note=res.message)
            left = "" if x_ok is None or np.all(x_ok) else "; a run leaves the state bounds"
            why_not = f"the 2-D abstraction failed ({res.status}: {res.message}{left})"
            if isinstance(self.sys, StlpyUnicycle) and self.abstraction == "auto":
                return self._unicycle(w, n_runs, seed, why_not)
            if isinstance(self.sys, StlpyUnicycle) or self.abstraction == "single_integrator":
                if res.status == "ok":  # a bound left: not a success
                    res = dataclasses.replace(res, status="violated",
                                              message=res.message + left)
                return res, DesignChoice("single integrator", why_not, w, res.eps, False,
                                         note=res.message)
        return self._same_dim(w, n_runs, seed, disturbances, why_not)

    def _unicycle(self, w: float, n_runs: int, seed: int, reason: str
                  ) -> tuple[ScenarioResult, DesignChoice]:
        """The deterministic unicycle as Σ′, planned by sequential MILPs (nominal only)."""
        T, name = self.horizon, "HierarchicalSolver"
        missing = [k for k in ("u_min", "u_max", "x_min", "x_max") if k not in self.bounds
                   or not np.all(np.isfinite(self.bounds[k]))]
        if missing:
            note = f"the unicycle's same-dimension plan needs finite bounds ({missing} missing)"
            return empty_result(name, "same_dimension", seed, w, math.nan, T, "no design",
                                note, n_x=3, n_u=2), DesignChoice(
                "same dimension (nonlinear unicycle)", reason, w, math.nan, False, note=note)
        t0 = time.perf_counter()
        plan, msg = plan_unicycle(self.sys, self.spec, np.asarray(self.x0, float), T,
                                  self.bounds, self.time_limit)
        design = DesignChoice("same dimension (nonlinear unicycle)", reason, w, 0.0, w == 0,
                              note=msg)
        if plan is None or w > 0:
            status = "infeasible" if plan is None else "no certificate"
            if plan is not None:
                msg += ("; no certified error bound for the nonlinear unicycle under "
                        f"disturbances (w_bar = {w:g}): only w_bar = 0 is planned")
                design = dataclasses.replace(design, note=msg)
            return empty_result(name, "same_dimension", seed, w, math.nan, T, status, msg,
                                construct_seconds=time.perf_counter() - t0, n_x=3,
                                n_u=2), design
        x = np.repeat(plan.x[None], n_runs, axis=0)
        u = np.repeat(plan.u[None], n_runs, axis=0)
        rho = np.full(n_runs, plan.robustness)
        res = ScenarioResult(name, "same_dimension", seed, w, 0.0, T, x, u[:, :T], rho,
                             np.ones(n_runs, bool), plan.seconds, 0.0, "ok",
                             f"{msg}; stlpy robustness {plan.robustness:.4g}, every bound kept",
                             extra={"u_full": u})
        return res, design

    # -- solving ---------------------------------------------------------------------------
    def run_closed_loop(self, n_runs: int = 100, w_bar: float | None = None, seed: int = 0,
                        disturbances: str = "uniform") -> ScenarioResult:
        """Algorithm 2 on ``n_runs`` disturbed realizations, designed for ``w_bar``.

        Where the design certifies no guarantee at this w̄ (or finds no plan of φ^ε), nothing
        is run: the result has status "no certificate" (or "infeasible") and the reason is
        printed.

        Parameters
        ----------
        n_runs : int
            Runs (≥ 1).
        w_bar : float, optional
            W = [−w̄, w̄]^n of the runs and of the design (default: the solver's ``w_bar``).
        seed : int
            Seed of the disturbance realizations.
        disturbances : {"uniform", "extreme", "zero"}
            Disturbance model.

        Returns
        -------
        ScenarioResult
            ``x`` (B, T+1, n), ``u`` (B, T, m), stlpy's robustness per run, the verdict
            (every bound the user set checked on every run).
        """
        if isinstance(n_runs, bool) or not isinstance(n_runs, int | np.integer) or n_runs < 1:
            raise StlpySolverError(f"HierarchicalSolver.run_closed_loop: n_runs must be an int "
                                   f">= 1, got {n_runs!r}")
        w = self.w_bar if w_bar is None else check_number(w_bar, "w_bar", "run_closed_loop")
        res, design = self._attempt(w, int(n_runs), int(seed), disturbances)
        if res.n_runs == 0:
            print(f"HierarchicalSolver.run_closed_loop: no guarantee at w_bar = {w:g} — "
                  f"{res.status}: {res.message}")
        elif self.verbose:
            print(f"HierarchicalSolver.run_closed_loop: {res.status}: {res.message}")
        return res

    def Solve(self) -> tuple[np.ndarray | None, np.ndarray | None, float, float]:
        """The closed loop with zero disturbance (design for ``w_bar``), in stlpy's shapes.

        Returns
        -------
        x : (n, T+1) array or None
        u : (m, T+1) array or None
            The same-dimension abstraction's last column is its u_T (read by y_T when D ≠ 0);
            the 2-D abstraction repeats u_{T−1}.
        rho : float
            stlpy's ``spec.robustness`` at step 0 (−inf when nothing ran), exact: of the
            returned arrays. Where a plan of ρ = 0 in exact arithmetic (equality atoms,
            towers_of_hanoi's stacked rings) evaluates to ρ ∈ [−1e-9, 0) in floating point, the
            same-dimension abstraction's nominal arrays are moved by single ulps until it is
            ≥ 0 (:mod:`hierstl.interop._stlpy_exact`); the dynamics then hold to ≤ 1e-12,
            and ``design`` and the message say how many moves and the residual.
        solve_time : float
            Seconds of the whole call (design, plan and run).
        """
        t0 = time.perf_counter()
        res, self.design = self._attempt(self.w_bar, 1, 0, "zero")
        self.result = res
        seconds = time.perf_counter() - t0
        self.status = f"{res.status}: {res.message}"
        if self.verbose:
            print_outcome("HierarchicalSolver", res.status, seconds,
                          float(res.robustness[0]) if res.n_runs and res.status == "ok"
                          else -math.inf, res.message)
            print(self.design)
        if res.n_runs == 0 or res.status != "ok":
            return no_solution(seconds)
        x = res.x[0].T.copy()
        full = res.extra.get("u_full")
        u = (full[0].T.copy() if full is not None
             else np.concatenate([res.u[0], res.u[0, -1:]]).T.copy())
        return x, u, float(res.robustness[0]), seconds
