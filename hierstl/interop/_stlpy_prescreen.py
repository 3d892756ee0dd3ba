"""A cheap, certain test that the 2-D single-integrator abstraction has no plan.

The 2-D Σ′ of :class:`~hierstl.interop.stlpy.HierarchicalSolver` for stlpy's
``DoubleIntegrator(d)`` is z⁺ = z + v, v ∈ [−s, s]^d, z₀ = the initial positions, and it plans
φ_syn^ε = (φ ∧ G(positions in the state bounds))^ε with ε ≥ 0. Its k-step reachable set is
exactly the box z₀ + k[−s, s]^d; intersected with the position bounds, these boxes contain every
z_k of every trajectory that keeps the bounds (interval propagation of
:func:`hierstl.milp.encoding.state_bounds`: an **outer** approximation of the reachable sets,
exact here up to the clipping). The robustness encoding of :mod:`hierstl.milp` bounds each
subformula's robustness over those boxes (min/max of the atoms' interval bounds, the Chebyshev
radius of each region): an upper bound of ρ^φ over all of them. If that bound is < 0, no
trajectory of the 2-D Σ′ satisfies φ, hence none satisfies φ^ε for any ε ≥ 0 (tightening only
lowers robustness): the 2-D attempt (its interface design and its MILP, seconds) is skipped
with that reason. A bound ≥ 0 decides nothing (the 2-D attempt is then made).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hierstl.errors import MilpInfeasibleError
from hierstl.milp.encoding import state_bounds
from hierstl.sets import Polytope

from ._stlpy_formula import from_stlpy
from ._stlpy_same_dim import trajectory_model

__all__ = ["single_integrator_bound"]


def single_integrator_bound(spec: Any, rows: tuple[int, ...], x0: np.ndarray, T: int,
                            speed: float, x_min: np.ndarray, x_max: np.ndarray) -> float:
    """An upper bound of ρ^φ over the trajectories of the 2-D Σ′ within the position bounds.

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        φ (linear predicates over stlpy's y).
    rows : tuple of int
        The rows of y that are the positions (the 2-D Σ′'s outputs).
    x0 : (n,) array
        Initial state; its first d components are z₀.
    T : int
        Horizon (steps).
    speed : float
        s of V = [−s, s]^d.
    x_min, x_max : (n,) arrays
        State bounds (their first d components bound the positions).

    Returns
    -------
    float
        The bound (−inf: no trajectory keeps the bounds, or a window selects no sample).
    """
    d = len(rows)
    phi = from_stlpy(spec, outputs=rows).to_pnf()
    A, B, c = np.eye(d), np.eye(d), np.zeros(d)
    V = Polytope.box(-speed * np.ones(d), speed * np.ones(d))
    lo, hi = np.asarray(x_min, float)[:d], np.asarray(x_max, float)[:d]
    z0 = np.asarray(x0, float)[:d]
    H = np.vstack([np.eye(d), -np.eye(d)])
    h = np.concatenate([hi, -lo])
    keep = np.isfinite(h)
    implied = [(1, T, H[keep], h[keep], "position bounds")] if keep.any() else []
    try:
        zlo, zhi = state_bounds((A, B, c), V, implied, [(0, z0, z0)], T, phi)
        zlo[1:], zhi[1:] = np.maximum(zlo[1:], lo), np.minimum(zhi[1:], hi)
        if np.any(zlo > zhi):
            return -math.inf
        vbox = (np.tile(-speed * np.ones(d), (T + 1, 1)), np.tile(speed * np.ones(d), (T + 1, 1)))
        bld, _, root = trajectory_model([(A, B, c)] * T, np.hstack([np.eye(d), np.zeros((d, d))]),
                                        phi, (zlo, zhi), vbox, None)
    except MilpInfeasibleError:
        return -math.inf
    if isinstance(root, float):
        return root
    return float(bld.ub[int(root)])
