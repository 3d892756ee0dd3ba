"""The tTLT of φ^ε on the same-dimension Σ′ where n_z ≤ 3 (Algorithm 1), on request.

Σ′: z⁺ = A z + B v, q = z (every state an output row of stlpy's y), v ∈ U′, built by
:func:`hierstl.hierarchy.initialize` (its general set engine) with the domain X′ (the tightened
state bounds) and ε of the design (at w̄ = 0, where ε = 0, the tTLT's least precision
:data:`EPS_FLOOR`: a stricter plan, still sound). The plan is the online synthesis of the tree
from z₀ = x₀ (rule "goal"), rolled out on Σ′, and it is used only when it meets
ρ^{φ^ε}(q) ≥ 0, z_k ∈ X′ and v_k ∈ U′ when checked; otherwise (and for n_z > 3, predicates on
inputs — the tree's atoms read q = z only — or a formula outside the tree's fragment) the caller
plans with the MILP, and the reason is recorded. It is not the default of
:class:`~hierstl.interop.stlpy.HierarchicalSolver`: cheap in n_z, the construction still took
18 s on a 2-state reach task of 15 steps where the MILP took 0.9 s (this 2-core sandbox).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hierstl.errors import HierstlError
from hierstl.hierarchy import initialize
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem
from hierstl.ttlt.online import OnlineSynthesizer

from ._stlpy_backends import position_rows
from ._stlpy_formula import from_stlpy
from ._stlpy_same_dim import DesignChoice, SameDimensionPlan, read_rows

__all__ = ["EPS_FLOOR", "MAX_TTLT_DIMENSION", "ttlt_plan"]

#: The tTLT is used for Σ′ of at most this many states.
MAX_TTLT_DIMENSION = 3
#: ε of the tree when the design's ε is 0 (the tTLT needs ε > 0).
EPS_FLOOR = 1e-6


def ttlt_plan(sys: Any, spec: Any, x0: np.ndarray, T: int, design: DesignChoice
              ) -> tuple[SameDimensionPlan | None, str]:
    """The tTLT plan of φ^ε on Σ′, or None and why not (module docstring).

    Parameters
    ----------
    sys : stlpy.systems.LinearSystem
        Σ's matrices.
    spec : stlpy.STL.STLFormula
        φ.
    x0 : (n,) array
        z₀.
    T : int
        Horizon (steps).
    design : DesignChoice
        ε, U′, X′.

    Returns
    -------
    (SameDimensionPlan or None, str)
        The plan and "the tTLT ..." saying how, or None and why the MILP plans instead.
    """
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    D = np.asarray(sys.D, float)
    n = A.shape[0]
    if n > MAX_TTLT_DIMENSION:
        return None, f"the MILP (n_z = {n} > {MAX_TTLT_DIMENSION}: no tTLT)"
    rows = list(read_rows(spec))
    if not rows:
        return None, "the MILP (no predicate)"
    if np.any(D[rows]):
        return None, "the MILP (a predicate reads an input: the tTLT's atoms read C z only)"
    t0 = time.perf_counter()
    eps = max(design.eps, EPS_FLOOR)
    lo, hi = np.asarray(design.x_min, float), np.asarray(design.x_max, float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return None, "the MILP (the tTLT needs finite state bounds for its domain)"
    state_rows = position_rows(sys, n)  # y rows equal to x_0 … x_{n−1}: then q = z
    if state_rows is None:
        return None, "the MILP (the tTLT needs every state as an output row y_i = x_j)"
    domain = Polytope.box(lo, hi)
    abstract = AbstractSystem.from_affine(AffineDynamics(A, B, C=np.eye(n)),
                                          Polytope.box(design.v_min, design.v_max), 1.0)
    phi = from_stlpy(spec, outputs=state_rows)
    try:
        tree = initialize(abstract, phi, eps, z0=x0, domain=domain, engine="sets")
        syn = OnlineSynthesizer(tree, rule="goal")
        z = np.empty((T + 1, n))
        v = np.empty((T + 1, B.shape[1]))
        z[0] = x0
        progress = syn.initial_progress(x0)
        for k in range(T):
            v[k], progress, _ = syn.step(z[k], k, progress)
            z[k + 1] = A @ z[k] + B @ v[k]
    except (HierstlError, ValueError) as exc:
        return None, f"the MILP (the tTLT: {' '.join(str(exc).split())[:300]})"
    v[T] = v[T - 1] if T > 0 else np.clip(0.0, design.v_min, design.v_max)
    rho = float(phi.tighten(eps).robustness(z, np.arange(T + 1.0))[0])
    tol = 1e-9
    inside = bool(np.all(z[1:] >= lo - tol) and np.all(z[1:] <= hi + tol)
                  and np.all(v >= design.v_min - tol) and np.all(v <= design.v_max + tol))
    if rho < 0 or not inside:
        return None, (f"the MILP (the tTLT's plan has rho^(phi^eps) = {rho:.3g}"
                      f"{'' if inside else ', leaves U or X'})")
    seconds = time.perf_counter() - t0
    return (SameDimensionPlan(z, v, rho, seconds, "tTLT"),
            f"the tTLT (n_z = {n} <= {MAX_TTLT_DIMENSION}; eps of the tree {eps:g}, "
            f"rho^(phi^eps) = {rho:.3g}, {seconds:.2f} s)")
