"""stlpy 0.3.0's benchmark scenarios through the hierarchy, side by side with stlpy's solvers.

Public API::

    from hierstl.interop.stlpy import (HierarchicalSolver, HighsMICPSolver, run_scenario,
                                       side_by_side, SCENARIOS, BACKENDS, OPTIONS)
    # drop-in stlpy solvers (stlpy.solvers.base.STLSolver): one line of a stlpy script changes
    solver = HierarchicalSolver(spec, sys, x0, T)      # or HighsMICPSolver(spec, sys, x0, T)
    solver.AddControlBounds(u_min, u_max); solver.AddStateBounds(x_min, x_max)
    x, u, rho, solve_time = solver.Solve()             # (n, T+1), (m, T+1), stlpy's rho, s
    runs = solver.run_closed_loop(n_runs=100, w_bar=0.01, seed=0)   # HierarchicalSolver
    # scenarios by name (the example scripts' parameters), or a benchmark object of your own
    res = run_scenario("reach_avoid", n_runs=100, seed=0, backend="ttlt", w_bar=0.01)
    res = run_scenario(my_benchmark, x0=x0, u_min=..., u_max=..., x_min=..., x_max=..., T=T)
    res.x, res.u            # (B, T+1, n_x), (B, T, n_u): stlpy's state and input conventions
    res.robustness          # (B,) stlpy's own spec.robustness(y, 0) per run
    res.success, res.row()  # every run has robustness >= 0 (and u_k in U); a tidy-table row

:class:`HierarchicalSolver` (module ``_stlpy_solver``) and :class:`HighsMICPSolver` (module
``_stlpy_micp``: stlpy's ``GurobiMICPSolver`` program solved with HiGHS) document how each of
stlpy's ``Add…`` calls is used or ignored.

Each scenario (:data:`SETUPS`) is stlpy's benchmark class with the parameters of stlpy's own
example script (``examples/*.py`` of github.com/vincekurtz/stlpy: regions, T, x₀, u and x bounds).
The concrete Σ is stlpy's system plus W = [−w̄, w̄]^{n_x} (:func:`system_from_stlpy`), Σ′ the
single integrator z⁺ = z + τ v, v ∈ [−s, s]² (τ = stlpy's dt), the interface certified by
:func:`~hierstl.examples.double_integrator.certify_tracking` (double integrator,
:func:`design_stlpy_tracking`) or by the closed form of :mod:`hierstl.examples.unicycle`
(NonlinearReachAvoid), φ^ε = from_stlpy(spec) tightened by the certified ε.

Synthesis formula. The hierarchy plans φ_syn = φ ∧ G_[0,T] (p ∈ workspace), the workspace being
the position bounds of the example script (x_min, x_max): it bounds the tTLT's complements
(``domain=``) and keeps the runs in the example's state bounds; it only strengthens φ, so a run
satisfying φ_syn satisfies φ. Circles (NonlinearReachAvoid) are planned with the sign-equivalent
norm-ball atoms (``from_stlpy(exact_robustness=False)``); the unicycle's spec is on the axle
position p while the certificate bounds the look-ahead point, so ε_p = ε_look-ahead + ℓ.

Backends (``backend=``)
-----------------------
* ``"ttlt"`` — Algorithm 1 (tTLT of φ_syn^ε on Σ′) + Algorithm 2 in closed loop;
* ``"milp"`` — the same with :mod:`hierstl.milp` (HiGHS) in place of the tTLT;
* ``"gradient"`` — stlpy's ``ScipyGradientSolver`` on the *deterministic* Σ (no input bounds:
  it supports none), its open-loop inputs then applied to the disturbed Σ; a run whose inputs
  leave U counts as a failure (the example scripts bound u);
* ``"direct"`` — the robust tTLT of φ_syn on the 4-D Σ (no abstraction), with the online
  synthesis on Σ itself, in a child process killed after ``direct_cap`` seconds;
* ``"micp"`` — stlpy's MICP (:class:`HighsMICPSolver`, robustness cost, the example's u and x
  bounds, no quadratic cost) on the full system, planned once with w = 0 (``micp_time_limit``),
  its inputs applied open loop to the disturbed runs (refused for the unicycle: "not
  supported");
* ``"micp_mpc"`` — the same MICP re-planned at every step over the remaining horizon with the
  realized past fixed (shrinking-horizon MPC: model built once, only bounds change, warm start
  from the previous solution, ``micp_step_limit`` s per re-plan, ``mpc_cap`` s for all runs);
* ``"gradient_stlpy"`` — ``ScipyGradientSolver`` in stlpy's own setting: the example's
  quadratic cost, w̄ = 0 (other w̄ refused), verdict by stlpy's robustness alone (the message
  says whether u leaves U).

Plans that do not depend on w̄ (``micp``, the gradient solvers) are computed once per process
for a named scenario and reported with the seconds they took then.

``gradient`` and ``direct`` run in a forked child process with a cap; inside a daemonic process
(e.g. a Dask worker, which may not have children) they run in-process and the cap is checked
when they return (:func:`hierstl.isolation.run_in_child` with ``inline_when_daemonic``; a hang is
then bounded only by the caller's own time limit). Times exclude the interface design (cached
per (U, W, U′); in ``design_seconds``) and stlpy's oracle.

A result is never a silent failure: ``status`` is ``"ok"``, ``"violated"`` (some run has stlpy
robustness < 0), ``"infeasible"`` (the tree's root excludes z₀: ``message`` names the tube that
empties, from :func:`~hierstl.ttlt.explain_unsatisfiable`; or the MILP certifies it),
``"infeasible step"`` (U(z_k, k) empty online, named), ``"no design"`` (no admissible interface
at this speed), ``"inputs outside U"``, ``"solver
failed"``, ``"timeout"`` (a cap, or the MILP's time limit without a certificate) or ``"not
supported"`` (the construction refuses the formula, named).

Horizon. stlpy's horizons are short for a certified abstraction: reaching D output units in T
steps needs speed s ≳ D / T, hence ε ≳ √2 D / T, while the 1 × 1 regions need ε < 0.5.
``T=`` builds the same benchmark with another horizon (stlpy's classes take T as a parameter);
:data:`STRETCHED_T` lists the horizons the book and the benchmark use next to stlpy's.
"""

from ._stlpy_formula import from_stlpy
from ._stlpy_micp import HighsMICPSolver
from ._stlpy_run import (
    OPTIONS,
    epsilon_for_speed,
    largest_w_bar,
    run_scenario,
    side_by_side,
    speed_lower_bound,
)
from ._stlpy_scenarios import (
    BACKENDS,
    SCENARIOS,
    SETUPS,
    STRETCHED_T,
    ScenarioResult,
    ScenarioSetup,
    stlpy_robustness,
)
from ._stlpy_setup import StlpyTrackingDesign, design_stlpy_tracking, system_from_stlpy
from ._stlpy_solver import HierarchicalSolver
from ._stlpy_table import COLUMN_TITLES, table_frames, table_summary

__all__ = [
    "BACKENDS",
    "COLUMN_TITLES",
    "HierarchicalSolver",
    "HighsMICPSolver",
    "OPTIONS",
    "SCENARIOS",
    "SETUPS",
    "STRETCHED_T",
    "ScenarioResult",
    "ScenarioSetup",
    "StlpyTrackingDesign",
    "design_stlpy_tracking",
    "epsilon_for_speed",
    "from_stlpy",
    "largest_w_bar",
    "run_scenario",
    "side_by_side",
    "speed_lower_bound",
    "stlpy_robustness",
    "system_from_stlpy",
    "table_frames",
    "table_summary",
]
