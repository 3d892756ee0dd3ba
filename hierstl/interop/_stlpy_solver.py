"""The hierarchy as a drop-in stlpy solver: :class:`HierarchicalSolver`.

A stlpy script changes one line::

    solver = HierarchicalSolver(spec, sys, x0, T)          # was GurobiMICPSolver(...)
    solver.AddControlBounds(u_min, u_max)
    solver.AddStateBounds(x_min, x_max)
    solver.AddQuadraticCost(Q, R)                           # accepted, not used (below)
    x, u, rho, solve_time = solver.Solve()
    runs = solver.run_closed_loop(n_runs=100, w_bar=0.01, seed=0)

What it chooses itself (the design layer, :mod:`hierstl.interop.stlpy`): Σ′ the single
integrator z⁺ = z + τ v, v ∈ [−s, s]^d (``speed`` s, default 0.2 for a double integrator and
1.0 for the unicycle), the interface (LQR-screened tracking for stlpy's ``DoubleIntegrator(d)``,
the look-ahead interface for its ``Unicycle``) and the certified ε for W = [−w̄, w̄]^n; then
Algorithm 1 (tTLT, or the MILP with ``backend="milp"``) of φ_syn^ε and Algorithm 2 in closed
loop. φ_syn = φ ∧ G (positions in the state bounds' position box): it only strengthens φ.

How stlpy's interface maps:

* ``AddControlBounds`` — U (required before ``Solve``); the interface keeps u ∈ U for every
  disturbance in W (certified).
* ``AddStateBounds`` — required; its position part is the planning workspace (a hard
  constraint); the velocity part is not enforced by the construction, it is checked on the
  returned runs (``Solve`` reports it in ``status``).
* ``AddQuadraticCost`` — validated and **ignored** (the hierarchy chooses inputs by its choice
  rule, not by a cost); recorded in ``ignored``.
* ``AddRobustnessCost`` — ignored (recorded); the hierarchy guarantees ρ ≥ 0 for every
  disturbance in W rather than maximizing ρ.
* ``AddRobustnessConstraint(rho_min)`` — ``rho_min <= 0`` is what the guarantee gives;
  ``rho_min > 0`` is refused.
* ``AddDynamicsConstraints``/``AddSTLConstraints`` — nothing to add (no optimization problem).
* ``Solve()`` — the closed loop with zero disturbance: ``x`` (n, T+1), ``u`` (m, T+1) (stlpy's
  shape; the last column repeats u_{T−1}, the last input applied), ``rho`` = stlpy's
  ``spec.robustness`` of the output, ``solve_time`` = construction + closed-loop seconds.
  ``None, None, -inf, t`` when the construction finds no plan (``status`` says why).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hierstl.errors import NoDesignError, StlpySolverError

from ._stlpy_backends import check_supported_system, problem, run_hierarchical
from ._stlpy_checks import (
    check_bounds,
    check_horizon_and_x0,
    check_number,
    check_psd,
    check_spec_linear,
    stlpy_solver_base,
)
from ._stlpy_scenarios import ScenarioResult, custom_setup

__all__ = ["HierarchicalSolver"]


class HierarchicalSolver(stlpy_solver_base()):  # type: ignore[misc]
    """The hierarchy (Algorithms 1–2) behind stlpy's solver interface (module docstring).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        Linear predicates (stlpy's circle predicates too, for the unicycle).
    sys : stlpy.systems.LinearSystem or stlpy.systems.Unicycle
        stlpy's ``DoubleIntegrator(d)`` (any d; the outputs must contain the positions) or
        ``Unicycle``.
    x0 : (n,) or (n, 1) array
        Initial state.
    T : int
        Horizon (≥ 1).
    w_bar : float
        The disturbance the design certifies: W = [−w̄, w̄]^n (default 0: stlpy's setting).
    speed : float, optional
        Half-width s of U′ = [−s, s]^d (default 0.2; unicycle 1.0). Larger s reaches further
        in T steps but certifies a larger ε.
    backend : {"ttlt", "milp"}
        Algorithm 1 by the tTLT (default) or by the MILP (HiGHS).
    verbose : bool
        Print the status after ``Solve`` (default False).
    robustness_cost : bool
        Accepted so that ``GurobiMICPSolver(spec, sys, x0, T, robustness_cost=True)`` becomes
        ``HierarchicalSolver(...)`` by its name alone; ignored like ``AddRobustnessCost``
        (recorded in ``ignored``).
    **options
        Passed to :func:`~hierstl.interop.stlpy.run_scenario`'s hierarchical backends
        (``rule``, ``gain``, ``max_step``, ``lookahead``, ``overlap``, ``max_branches``,
        ``ball_facets``, ``milp_time_limit``).

    Raises
    ------
    StlpySolverError
        An unsupported system (the message says what is needed), a non-linear predicate,
        T ≤ 0, x0 of the wrong shape, a bad w̄ or speed, an unknown backend or option.
    """

    _OPTIONS = frozenset({"rule", "gain", "max_step", "lookahead", "overlap", "max_branches",
                          "ball_facets", "milp_time_limit"})

    def __init__(self, spec: Any, sys: Any, x0: Any, T: int, w_bar: float = 0.0,
                 speed: float | None = None, backend: str = "ttlt", verbose: bool = False,
                 robustness_cost: bool = False, **options: Any) -> None:
        from stlpy.systems import Unicycle as StlpyUnicycle

        who = "HierarchicalSolver"
        check_supported_system(sys, who)
        T, x0 = check_horizon_and_x0(T, x0, int(sys.n), who)
        check_spec_linear(spec, int(sys.p), who, allow_circles=isinstance(sys, StlpyUnicycle))
        self.w_bar = check_number(w_bar, "w_bar", who)
        if speed is not None:
            speed = check_number(speed, "speed", who, strict=True)
        if backend not in ("ttlt", "milp"):
            raise StlpySolverError(f"{who}: argument backend must be 'ttlt' or 'milp', got "
                                   f"{backend!r}")
        unknown = sorted(set(options) - self._OPTIONS)
        if unknown:
            raise StlpySolverError(f"{who}: unknown option(s) {unknown}; known: "
                                   f"{sorted(self._OPTIONS)}")
        super().__init__(spec, sys, x0, T, verbose)
        self.horizon = T
        self.speed = speed
        self.backend = backend
        self.options = dict(options)
        self.bounds: dict[str, np.ndarray] = {}
        self.ignored: list[str] = ["robustness_cost=True"] if robustness_cost else []
        self.status = "not solved"
        self.result: ScenarioResult | None = None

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
        """ρ ≥ ``rho_min``: the guarantee gives rho_min ≤ 0; larger is refused.

        Parameters
        ----------
        rho_min : float
            Required robustness.
        """
        if float(rho_min) > 0:
            raise StlpySolverError(
                f"HierarchicalSolver.AddRobustnessConstraint: rho_min = {rho_min!r} > 0 is not "
                "supported; the certificate guarantees rho >= 0 (satisfaction) for every "
                "disturbance in W. For a margin, enlarge w_bar (a larger W gives a larger ε)")

    def AddControlBounds(self, u_min: Any, u_max: Any) -> None:
        """U = [u_min, u_max] (certified: u_k ∈ U in every run).

        Parameters
        ----------
        u_min, u_max : (m,) arrays
            Input bounds (finite).
        """
        lo, hi = check_bounds(u_min, u_max, int(self.sys.m), "u", "HierarchicalSolver")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise StlpySolverError("HierarchicalSolver.AddControlBounds: u_min and u_max must "
                                   "be finite (the interface is certified on a bounded U)")
        self.bounds["u_min"], self.bounds["u_max"] = lo, hi
        self.result = None

    def AddStateBounds(self, x_min: Any, x_max: Any) -> None:
        """X = [x_min, x_max]: the position part is where the hierarchy plans.

        Parameters
        ----------
        x_min, x_max : (n,) arrays
            State bounds; x0 must lie within them.
        """
        lo, hi = check_bounds(x_min, x_max, int(self.sys.n), "x", "HierarchicalSolver",
                              x0=np.asarray(self.x0, float))
        self.bounds["x_min"], self.bounds["x_max"] = lo, hi
        self.result = None

    def AddQuadraticCost(self, Q: Any, R: Any) -> None:
        """Validated and ignored (recorded in ``ignored``): inputs come from the choice rule.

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

    # -- solving ---------------------------------------------------------------------------
    def _setup(self) -> Any:
        missing = [k for k, f in (("u_min", "AddControlBounds"), ("x_min", "AddStateBounds"))
                   if k not in self.bounds]
        if missing:
            calls = " and ".join({"u_min": "AddControlBounds(u_min, u_max)",
                                  "x_min": "AddStateBounds(x_min, x_max)"}[k] for k in missing)
            raise StlpySolverError(f"HierarchicalSolver.Solve: call {calls} first (the "
                                   "interface is certified for U; the plan stays in X)")
        setup = custom_setup(self.spec, self.sys, self.x0, self.horizon, self.bounds,
                             "HierarchicalSolver", "HierarchicalSolver")
        if self.speed is not None:
            import dataclasses

            setup = dataclasses.replace(setup, speed=self.speed)
        return setup

    def run_closed_loop(self, n_runs: int = 100, w_bar: float | None = None, seed: int = 0,
                        disturbances: str = "uniform") -> ScenarioResult:
        """Algorithm 2 on ``n_runs`` disturbed realizations.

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
            ``x`` (B, T+1, n), ``u`` (B, T, m), stlpy's robustness per run, the verdict.
        """
        if isinstance(n_runs, bool) or not isinstance(n_runs, int | np.integer) or n_runs < 1:
            raise StlpySolverError(f"HierarchicalSolver.run_closed_loop: n_runs must be an int "
                                   f">= 1, got {n_runs!r}")
        w = self.w_bar if w_bar is None else check_number(w_bar, "w_bar", "run_closed_loop")
        return self._runs(int(n_runs), w, int(seed), disturbances)

    def _runs(self, n_runs: int, w: float, seed: int, disturbances: str) -> ScenarioResult:
        from ._stlpy_backends import empty_result

        setup = self._setup()
        try:
            prob = problem(setup, w, self.options)
        except NoDesignError as exc:
            return empty_result(setup.name, self.backend, seed, w, math.nan, self.horizon,
                                "no design", str(exc), exc.seconds, setup.speed,
                                n_x=int(self.sys.n), n_u=int(self.sys.m))
        return run_hierarchical(prob, setup.name, self.backend, n_runs, seed, w, self.options,
                                disturbances)

    def Solve(self) -> tuple[np.ndarray | None, np.ndarray | None, float, float]:
        """The closed loop with zero disturbance (design for ``w_bar``), in stlpy's shapes.

        Returns
        -------
        x : (n, T+1) array or None
        u : (m, T+1) array or None
            The last column repeats u_{T−1} (stlpy's trajectories carry T + 1 inputs).
        rho : float
            stlpy's ``spec.robustness`` at step 0 (−inf when nothing ran).
        solve_time : float
            Seconds of the construction and the run (interface design excluded: cached).
        """
        res = self.result = self._runs(1, self.w_bar, 0, "zero")
        self.status = f"{res.status}: {res.message}"
        if self.verbose:
            print(self.status)
        seconds = res.total_seconds
        if res.n_runs == 0:
            return None, None, -math.inf, seconds
        x = res.x[0].T.copy()
        u = np.concatenate([res.u[0], res.u[0, -1:]]).T.copy()
        lo, hi = self.bounds["x_min"], self.bounds["x_max"]
        if np.any(x.T < lo - 1e-9) or np.any(x.T > hi + 1e-9):
            self.status += "; the trajectory leaves the state bounds (only positions are planned)"
        return x, u, float(res.robustness[0]), seconds
