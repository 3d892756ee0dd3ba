"""The same-dimension abstraction of stlpy's ``Unicycle``: Σ′ is the deterministic unicycle.

x = (p_x, p_y, θ), u = (s, ω), x⁺ = x + dt (s cos θ, s sin θ, ω) (stlpy's forward Euler),
y = x. Σ′ is that map without disturbance and u = v (no error feedback), so with w̄ = 0 the run
*is* the plan. The plan is found by sequential MILPs (sequential convex programming with the
MILP of :func:`hierstl.interop._stlpy_same_dim.trajectory_model`): the dynamics linearized
around the current iterate (time-varying A_k, B_k, c_k), the inputs within the user's bounds and
a trust region of the iterate, stlpy's circle predicates as inscribed polygons (an inner
approximation: satisfaction is sound for the linear model), robustness ≥ 0.05 required. Each
iterate is re-simulated on the **nonlinear** map and checked with stlpy's own robustness and
every bound; the first that satisfies all is the plan. What it does not give: a certificate
under disturbances (no error bound for the nonlinear error dynamics is derived here), so
:meth:`~hierstl.interop.stlpy.HierarchicalSolver.run_closed_loop` with w̄ > 0 reports "no
certificate" for it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._stlpy_formula import from_stlpy
from ._stlpy_same_dim import solve_model, trajectory_model

__all__ = ["UnicyclePlan", "plan_unicycle"]

#: Iterations of the sequential MILP, and the first trust region (half-widths of u − ū).
ITERATIONS = 12
TRUST = (4.0, 2.0)
#: Robustness the linearized plan must have (room for the linearization error).
MARGIN = 0.05


@dataclass(frozen=True, eq=False)
class UnicyclePlan:
    """A verified nominal plan: x (T+1, 3), u (T+1, 2), stlpy's robustness, iterations."""

    x: np.ndarray
    u: np.ndarray
    robustness: float
    iterations: int
    seconds: float


def _rollout(dt: float, x0: np.ndarray, u: np.ndarray) -> np.ndarray:
    x = np.empty((u.shape[0], 3))
    x[0] = x0
    for k in range(u.shape[0] - 1):
        s, w = u[k]
        x[k + 1] = x[k] + dt * np.array([s * math.cos(x[k, 2]), s * math.sin(x[k, 2]), w])
    return x


def _linearized(dt: float, x: np.ndarray, u: np.ndarray
                ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    steps = []
    for k in range(u.shape[0] - 1):
        th, s = x[k, 2], u[k, 0]
        c, sn = math.cos(th), math.sin(th)
        A = np.eye(3)
        A[0, 2], A[1, 2] = -dt * s * sn, dt * s * c
        B = dt * np.array([[c, 0.0], [sn, 0.0], [0.0, 1.0]])
        f = x[k] + dt * np.array([s * c, s * sn, u[k, 1]])
        steps.append((A, B, f - A @ x[k] - B @ u[k]))
    return steps


def _score(spec: Any, x: np.ndarray, u: np.ndarray, bounds: dict[str, np.ndarray]) -> float:
    rho = float(np.asarray(spec.robustness(x.T, 0)).reshape(-1)[0])
    slack = min(float(np.min(x - bounds["x_min"])), float(np.min(bounds["x_max"] - x)),
                float(np.min(u - bounds["u_min"])), float(np.min(bounds["u_max"] - u)))
    return min(rho, slack)


def plan_unicycle(sys: Any, spec: Any, x0: np.ndarray, T: int, bounds: dict[str, np.ndarray],
                  time_limit: float = 60.0) -> tuple[UnicyclePlan | None, str]:
    """The nominal plan of the module docstring, or None and why.

    Parameters
    ----------
    sys : stlpy.systems.Unicycle
        Its ``dt``.
    spec : stlpy.STL.STLFormula
        Linear and circle predicates over y = x.
    x0 : (3,) array
        Initial state.
    T : int
        Horizon (steps).
    bounds : dict
        ``u_min``, ``u_max``, ``x_min``, ``x_max`` (all required, finite).
    time_limit : float
        Seconds of HiGHS per iteration.

    Returns
    -------
    (UnicyclePlan or None, message)
    """
    t0 = time.perf_counter()
    dt = float(sys.dt)
    u_lo, u_hi = bounds["u_min"], bounds["u_max"]
    phi = from_stlpy(spec, outputs=(0, 1), exact_robustness=False)  # predicates read p
    G = np.hstack([np.eye(2), np.zeros((2, 3))])
    u = np.tile(np.clip(np.array([(u_lo[0] + u_hi[0]) / 2, 0.0]), u_lo, u_hi), (T + 1, 1))
    x = _rollout(dt, x0, u)
    trust = np.array(TRUST)
    best = (-math.inf, x, u)
    last = ""
    for it in range(1, ITERATIONS + 1):
        z_lo = np.tile(bounds["x_min"], (T + 1, 1))
        z_hi = np.tile(bounds["x_max"], (T + 1, 1))
        z_lo[0] = z_hi[0] = x0
        v_lo, v_hi = np.maximum(u - trust, u_lo), np.minimum(u + trust, u_hi)
        status, xi, r = solve_model(*trajectory_model(_linearized(dt, x, u), G, phi,
                                                      (z_lo, z_hi), (v_lo, v_hi), MARGIN),
                                    time_limit)
        if xi is None:
            last = f"iteration {it}: HiGHS {status}"
            trust = trust * 2
            continue
        u_new = np.clip(xi[:, 3:], u_lo, u_hi)
        x_new = _rollout(dt, x0, u_new)
        score = _score(spec, x_new, u_new, bounds)
        if score > best[0]:
            best = (score, x_new, u_new)
        if score >= 0:
            return UnicyclePlan(x_new, u_new, float(np.asarray(spec.robustness(
                x_new.T, 0)).reshape(-1)[0]), it, time.perf_counter() - t0), (
                f"verified on the nonlinear unicycle after {it} sequential MILP(s)")
        last = (f"iteration {it}: linear-model robustness {r:.3g}, nonlinear robustness/bound "
                f"slack {score:.3g}")
        x, u = x_new, u_new
        trust = np.maximum(trust / 2, 0.05)
    return None, (f"no plan verified on the nonlinear unicycle in {ITERATIONS} sequential "
                  f"MILPs (best robustness/bound slack {best[0]:.3g}; {last})")
