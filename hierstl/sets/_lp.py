"""Linear-programming helpers (HiGHS via :func:`scipy.optimize.linprog`); private."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from .tolerance import HIGHS_FEASIBILITY

_OPTIONS = {"primal_feasibility_tolerance": HIGHS_FEASIBILITY,
            "dual_feasibility_tolerance": HIGHS_FEASIBILITY}


def solve(c, A_ub=None, b_ub=None, A_eq=None, b_eq=None, bounds=None):
    """Minimize ``c·x``; returns ``(status, x, fun)`` with status 0 optimal, 2 infeasible,
    3 unbounded (HiGHS codes as reported by scipy)."""
    c = np.asarray(c, dtype=float)
    if bounds is None:
        bounds = [(None, None)] * c.size
    res = linprog(
        c,
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=bounds,
        method="highs",
        options=_OPTIONS,
    )
    if res.status == 0:
        return 0, res.x, float(res.fun)
    if res.status == 2:
        return 2, None, np.inf
    if res.status == 3:
        return 3, None, -np.inf
    # numerical trouble (status 4) or iteration limit: report loudly rather than guess
    raise RuntimeError(f"linear program failed: {res.message}")


def support(A: np.ndarray, b: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """``max d·x`` over ``{A x ≤ b}`` for each row ``d`` of ``dirs`` (±inf when unbounded/empty)."""
    out = np.empty(dirs.shape[0])
    for k, d in enumerate(dirs):
        status, _, fun = solve(-d, A, b)
        out[k] = -np.inf if status == 2 else (np.inf if status == 3 else -fun)
    return out


def deepest_point(A: np.ndarray, b: np.ndarray, r_max: float | None = None):
    """Chebyshev LP ``max r : A x + r ≤ b`` (unit rows). Returns ``(x, r)``; ``r = inf`` when
    unbounded (then ``x`` is a point with ``r ≥ 1``); ``r < 0`` measures infeasibility."""
    m, n = A.shape
    if m == 0:
        return np.zeros(n), np.inf
    Aub = np.hstack((A, np.ones((m, 1))))
    c = np.zeros(n + 1)
    c[-1] = -1.0
    bounds = [(None, None)] * n + [(None, r_max)]
    status, z, _ = solve(c, Aub, b, bounds=bounds)
    if status == 3:
        _, z, _ = solve(c, Aub, b, bounds=[(None, None)] * n + [(None, 1.0)])
        return z[:n], np.inf
    if status != 0:
        raise RuntimeError("Chebyshev LP unexpectedly infeasible")
    return z[:n], float(z[-1])
