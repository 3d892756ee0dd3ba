"""What the MILP backend returns and raises: plans, program sizes, errors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hierstl.errors import MilpError
from hierstl.sets import Approximation

__all__ = ["MilpPlan", "MilpStats"]


@dataclass(frozen=True, eq=False)
class MilpStats:
    """Size of the mixed-integer program and the time it took to build it.

    Attributes
    ----------
    n_continuous, n_binary : int
        Number of continuous and binary columns.
    n_rows, n_nonzeros : int
        Number of rows and of nonzero matrix entries.
    horizon_steps : int
        N, the number of planned steps.
    build_time_s : float
        Build time in seconds.
    """

    n_continuous: int
    n_binary: int
    n_rows: int
    n_nonzeros: int
    horizon_steps: int
    build_time_s: float


@dataclass(frozen=True, eq=False)
class MilpPlan:
    """An open-loop plan of Σ′ (steps 0 … N; with ``hold`` the state z_N is held forever).

    Attributes
    ----------
    times : (N+1,) array
        τ_k = k·Δ.
    z, q : (N+1, n_z), (N+1, n_y) arrays
        Planned states and outputs.
    v : (N, n_v) array
        Planned inputs.
    hold_input : (n_v,) array or None
        The equilibrium input v̄ applied for k ≥ N (``terminal="hold"``).
    milp_robustness : float
        Value of the root robustness variable: a lower bound of ρ^φ(q, 0), equal to it at the
        optimum of ``objective="robustness"`` with exact (affine/region) atoms.
    robustness : float
        ρ^φ(q, 0) recomputed by :meth:`Formula.robustness` (independent oracle) on the plan
        (padded with the constant tail when ``hold``).
    satisfied : bool
        :meth:`Formula.satisfied` (Boolean semantics, Definition 2.1) of the same trace.
    dual_bound : float
        Upper bound on max ρ reported by HiGHS (robustness objective; ``nan`` otherwise).
    status : str
        HiGHS model status.
    solve_time_s : float
        HiGHS run time of this solve.
    approximation : Approximation
        EXACT, or INNER when norm atoms were replaced by polygons (robustness is then a lower
        bound; satisfaction remains sound).
    """

    times: np.ndarray
    z: np.ndarray
    q: np.ndarray
    v: np.ndarray
    hold_input: np.ndarray | None
    milp_robustness: float
    robustness: float
    satisfied: bool
    dual_bound: float
    status: str
    solve_time_s: float
    approximation: Approximation

    @property
    def horizon_steps(self) -> int:
        """N, the number of planned input steps."""
        return int(self.v.shape[0])

    def input_at(self, k: int) -> np.ndarray:
        """v_k of the plan (v̄ for k ≥ N with ``hold``).

        Parameters
        ----------
        k : int
            The step (≥ 0).

        Returns
        -------
        numpy.ndarray
            A copy of v_k.

        Raises
        ------
        MilpError
            ``k < 0``, or ``k ≥ N`` without a terminal hold.
        """
        if k < 0:
            raise MilpError(f"input_at: step k must be >= 0, got {k}")
        if k < self.v.shape[0]:
            return self.v[k].copy()
        if self.hold_input is not None:
            return self.hold_input.copy()
        raise MilpError(
            f"input_at: step {k} is past the plan horizon N = {self.v.shape[0]} of a bounded "
            "formula (no terminal hold)"
        )

