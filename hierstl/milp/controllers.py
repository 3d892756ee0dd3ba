"""Online use of the MILP plan: Algorithm 2's synthesizer and controllers, MILP backend.

:class:`MilpSynthesizer` has the protocol of :class:`hierstl.ttlt.online.OnlineSynthesizer`, so
:func:`hierstl.hierarchy.closed_loop` runs :class:`MilpHierarchicalController` as it runs the
tTLT controller; :class:`MilpController` is the plain ``controller(z_k, k) -> v_k`` form.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hierstl.errors import MilpError

from .program import StlMilp
from .results import MilpPlan

__all__ = ["MilpController", "MilpHierarchicalController", "MilpProgress", "MilpStepInfo",
           "MilpSynthesizer"]


@dataclass(frozen=True, eq=False)
class MilpProgress:
    """Progress of the MILP online controller: the current plan and the realized states.

    Attributes
    ----------
    plan : MilpPlan
        The plan followed now.
    history : tuple of numpy.ndarray
        The realized states z_0 … z_k.
    replans : int
        How many times the controller re-planned.
    """

    plan: MilpPlan
    history: tuple[np.ndarray, ...]
    replans: int = 0


@dataclass(frozen=True, eq=False)
class MilpStepInfo:
    """What one online step did (same role as :class:`hierstl.ttlt.online.StepInfo`).

    Attributes
    ----------
    k : int
        The step.
    v : numpy.ndarray
        The abstract input applied.
    active : str
        ``"plan"`` (k < N) or ``"hold"`` (the held equilibrium input).
    events : tuple of str
        What happened (a re-plan).
    """

    k: int
    v: np.ndarray
    active: str
    events: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class MilpSynthesizer:
    """Drop-in for the tTLT online synthesizer in Algorithm 2 (lines 1–2), MILP backend.

    Same protocol as :class:`hierstl.ttlt.online.OnlineSynthesizer`:
    ``initial_progress(z0)``, ``step(z, k, progress) -> (v, progress, info)`` and
    ``update(progress, z, k) -> (progress, events)``. The plan is computed once in
    :meth:`initial_progress` (raises :class:`MilpInfeasibleError` if φ is not satisfiable from
    z₀, the counterpart of ``NotSatisfiableError``); a state that leaves the plan by more than
    ``tol`` triggers a re-plan from the realized past (bounds only).

    Attributes
    ----------
    program : StlMilp
        The MILP of φ^ε on Σ′.
    tol : float
        Largest deviation of a state from the plan that is not re-planned (max-norm).
    """

    program: StlMilp
    tol: float = 1e-7

    def initial_progress(self, z0: Any) -> MilpProgress:
        """Plan from z₀ (Algorithm 2, line 1).

        Parameters
        ----------
        z0 : array_like
            The initial abstract state.

        Returns
        -------
        MilpProgress
            The plan and the history ``(z0,)``.

        Raises
        ------
        MilpInfeasibleError
            No plan satisfies φ^ε from z₀.
        """
        z0 = np.asarray(z0, dtype=float).reshape(-1)
        plan = self.program.solve(z0)
        return MilpProgress(plan, (z0,))

    def current_set(self, progress: MilpProgress, k: int) -> None:
        """No tube: the MILP plans a trajectory, not a set (``None`` = whole space).

        Parameters
        ----------
        progress : MilpProgress
            The current progress (unused).
        k : int
            The step (unused).

        Returns
        -------
        None
            The whole space.
        """
        return None

    def update(self, progress: MilpProgress, z: Any, k: int) -> tuple[MilpProgress, tuple]:
        """Record z_k (nothing to drop: the plan covers the whole formula).

        Parameters
        ----------
        progress : MilpProgress
            The progress up to step k − 1 (or k: then z_k is already recorded).
        z : array_like
            The state z_k.
        k : int
            The step.

        Returns
        -------
        tuple
            ``(progress, events)``; there are no events.

        Raises
        ------
        MilpError
            ``k`` is not the next step.
        """
        z = np.asarray(z, dtype=float).reshape(-1)
        if k == len(progress.history):
            return replace(progress, history=(*progress.history, z)), ()
        if k == len(progress.history) - 1:
            return progress, ()
        raise MilpError(f"MilpSynthesizer: expected step {len(progress.history)} next, got {k}")

    def step(
        self, z: Any, k: int, progress: MilpProgress
    ) -> tuple[np.ndarray, MilpProgress, MilpStepInfo]:
        """v_k for the state z_k at step k (re-plans if z_k is off the plan).

        Parameters
        ----------
        z : array_like
            The state z_k.
        k : int
            The step (≥ 0, the next one).
        progress : MilpProgress
            The progress so far.

        Returns
        -------
        tuple
            ``(v_k, progress, info)`` with a :class:`MilpStepInfo`.

        Raises
        ------
        MilpError
            Bad step, or the state left the held equilibrium past the horizon.
        MilpInfeasibleError
            A re-plan found no satisfying plan.
        """
        if not (isinstance(k, (int, np.integer)) and k >= 0):
            raise MilpError(f"MilpSynthesizer: step k must be an int >= 0, got {k!r}")
        z = np.asarray(z, dtype=float).reshape(-1)
        progress, _ = self.update(progress, z, k)
        plan = progress.plan
        ref = plan.z[min(k, plan.horizon_steps)]
        events: tuple[str, ...] = ()
        label = "plan" if k < plan.horizon_steps else "hold"
        if np.max(np.abs(z - ref)) > self.tol:
            if k > self.program.N:
                raise MilpError(
                    f"MilpSynthesizer: the state at step {k} left the held equilibrium of the "
                    f"plan (|z - z_N| = {np.max(np.abs(z - ref)):.3g}); past the horizon no "
                    "re-plan is possible"
                )
            plan = self.program.solve(None, history=np.asarray(progress.history))
            progress = replace(progress, plan=plan, replans=progress.replans + 1)
            events = (f"k={k}: re-planned (state off the plan by {np.max(np.abs(z - ref)):.3g})",)
        v = plan.input_at(k)
        return v, progress, MilpStepInfo(k, v, label, events)


@dataclass(eq=False)
class MilpHierarchicalController:
    """Algorithm 2 with the MILP backend: duck-types ``hierstl.hierarchy.HierarchicalController``
    (``concrete``, ``abstract``, ``u_v``, ``synthesizer``) so ``hierarchy.closed_loop`` runs it.

    Parameters
    ----------
    program : StlMilp
        The MILP of φ^ε on Σ′ (:func:`milp_initialize`).
    concrete, abstract
        Σ and Σ′.
    interface
        The control interface u_v (an ``AffineInterface`` or a batched callable).

    Attributes
    ----------
    synthesizer : MilpSynthesizer
        The online synthesizer of ``program`` (made on construction).
    """

    program: StlMilp
    concrete: Any
    abstract: Any
    interface: Any
    synthesizer: MilpSynthesizer = field(init=False)

    def __post_init__(self) -> None:
        self.synthesizer = MilpSynthesizer(self.program)

    def u_v(self, v: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Batched interface u = u_v(v, x, z) (v, z shared by every realization x).

        Parameters
        ----------
        v : numpy.ndarray
            Abstract input, ``(n_v,)`` or batched.
        x : numpy.ndarray
            Concrete states, ``(..., n_x)``.
        z : numpy.ndarray
            Abstract state, ``(n_z,)`` or batched.

        Returns
        -------
        numpy.ndarray
            Concrete inputs, ``(..., n_u)``.
        """
        x = np.asarray(x, dtype=float)
        lead = x.shape[:-1]
        v = np.broadcast_to(np.asarray(v, dtype=float), (*lead, np.shape(v)[-1]))
        z = np.broadcast_to(np.asarray(z, dtype=float), (*lead, np.shape(z)[-1]))
        return np.asarray(self.interface(v, x, z), dtype=float)


@dataclass
class MilpController:
    """``controller(z_k, k) -> v_k``: a stateful wrapper of :class:`MilpSynthesizer`.

    The open-loop plan is computed once at k = 0 (exact for the deterministic Σ′). If a state
    differs from the plan by more than ``tol``, the controller re-plans from the realized past
    (bounds only, see :meth:`StlMilp.solve`) and counts it in ``replans``.

    Parameters
    ----------
    program : StlMilp
        The MILP of φ^ε on Σ′.
    tol : float
        Largest deviation of a state from the plan that is not re-planned (max-norm).
    progress : MilpProgress, optional
        Progress of a run under way (default: none; the first call plans).
    """

    program: StlMilp
    tol: float = 1e-7
    progress: MilpProgress | None = None

    @property
    def plan(self) -> MilpPlan | None:
        """The plan followed now (``None`` before the first call)."""
        return None if self.progress is None else self.progress.plan

    @property
    def replans(self) -> int:
        """How many times the controller re-planned in this run."""
        return 0 if self.progress is None else self.progress.replans

    def reset(self) -> None:
        """Forget the plan and the history (start a new run)."""
        self.progress = None

    def __call__(self, z: Any, k: int) -> np.ndarray:
        """v_k for the state z_k (plans at k = 0, re-plans when z_k is off the plan).

        Parameters
        ----------
        z : array_like
            The state z_k.
        k : int
            The step.

        Returns
        -------
        numpy.ndarray
            The abstract input v_k.

        Raises
        ------
        MilpError
            Bad step.
        MilpInfeasibleError
            No plan satisfies φ^ε.
        """
        syn = MilpSynthesizer(self.program, self.tol)
        if not (isinstance(k, (int, np.integer)) and k >= 0):
            raise MilpError(f"MilpController: step k must be an int >= 0, got {k!r}")
        if k == 0 or self.progress is None:
            self.progress = syn.initial_progress(z)
        v, self.progress, _ = syn.step(z, k, self.progress)
        return v
