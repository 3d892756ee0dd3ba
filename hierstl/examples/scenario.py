"""The scenario value type shared by the paper's examples, and what the examples beyond the
paper share (a scenario with its own concrete initial state, number validation)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hierstl.hierarchy import ClosedLoopResult, HierarchicalController, closed_loop, initialize

__all__ = ["Scenario", "ScenarioWithInitialState"]


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything needed to run the hierarchical approach on one example.

    Parameters
    ----------
    name
        Short identifier.
    concrete, abstract
        Σ (:class:`~hierstl.systems.ConcreteSystem`) and Σ′
        (:class:`~hierstl.systems.AbstractSystem`).
    interface
        The control interface u_v.
    eps
        The precision ε.
    formula
        φ (untightened).
    text
        φ as written (parser syntax).
    regions
        Output-space sets by name (workspace geometry; Section V: X, O, S1, S2).
    targets
        The regions whose entering/leaving times are reported.
    z0
        Initial abstract state (x₀ = z₀ by default).
    n_steps
        Number of inputs of a closed-loop run (trajectories have n_steps + 1 samples).
    rule, gain, max_step
        Online choice rule (see :class:`hierstl.ttlt.online.OnlineSynthesizer`).
    provenance
        Which data is the paper's and which is ours, one line each.
    """

    name: str
    concrete: Any
    abstract: Any
    interface: Any
    eps: float
    formula: Any
    text: str
    regions: dict[str, Any]
    targets: tuple[str, ...]
    z0: np.ndarray
    n_steps: int
    rule: str = "goal"
    gain: float = 1.0
    max_step: float | None = None
    provenance: tuple[str, ...] = field(default=())

    @property
    def target_regions(self) -> dict[str, Any]:
        """name → region for the reported targets."""
        return {k: self.regions[k] for k in self.targets}

    def initialize(self, **construct_kw: Any) -> Any:
        """Algorithm 1 on this scenario: the tTLT of φ^ε on Σ′.

        Parameters
        ----------
        **construct_kw
            Passed to :func:`hierstl.hierarchy.initialize`.

        Returns
        -------
        TTLT
        """
        return initialize(self.abstract, self.formula, self.eps, **construct_kw)

    def controller(self, tree: Any = None, **rule_kw: Any) -> HierarchicalController:
        """The hierarchical controller (builds the tree if not given).

        Parameters
        ----------
        tree : TTLT, optional
            T_{φ^ε} (built if not given).
        **rule_kw
            Overrides of the scenario's choice rule (``rule``, ``gain``, ``max_step``).

        Returns
        -------
        HierarchicalController
        """
        tree = self.initialize() if tree is None else tree
        kw: dict[str, Any] = {"rule": self.rule, "gain": self.gain, "max_step": self.max_step}
        kw.update(rule_kw)
        return HierarchicalController(tree, self.concrete, self.abstract, self.interface, **kw)

    def run(
        self, n_runs: int = 100, disturbances: Any = "uniform", seed: Any = 0,
        controller: HierarchicalController | None = None, **kw: Any,
    ) -> ClosedLoopResult:
        """Algorithm 2 in closed loop: one abstract run, ``n_runs`` concrete realizations.

        Parameters
        ----------
        n_runs : int
            Concrete realizations.
        disturbances : str or array
            Disturbance model or sequences (see :func:`hierstl.hierarchy.closed_loop`).
        seed : int
            Seed of the disturbance model.
        controller : HierarchicalController, optional
            Built if not given.
        **kw
            Passed to :func:`hierstl.hierarchy.closed_loop` (e.g. ``x0``).

        Returns
        -------
        ClosedLoopResult
        """
        ctrl = self.controller() if controller is None else controller
        return closed_loop(ctrl, self.z0, self.n_steps, n_runs=n_runs, disturbances=disturbances,
                           seed=seed, eps=self.eps, formula=self.formula,
                           regions=self.target_regions, **kw)


@dataclass(frozen=True, eq=False)
class ScenarioWithInitialState:
    """A :class:`Scenario` whose concrete system has its own state (n_x ≠ n_z), with the
    concrete initial state x₀ its runs start from (the examples beyond the paper).

    Parameters
    ----------
    scenario : Scenario
        Σ, Σ′, the interface, ε, formula and regions; ``scenario.run(..., x0=x0)`` runs
        Algorithm 2.
    x0 : (n_x,) array
        The concrete initial state, with ‖h(x₀) − κ(z₀)‖ ≤ ε.
    """

    scenario: Scenario
    x0: np.ndarray

    @property
    def eps(self) -> float:
        """The scenario's precision ε."""
        return float(self.scenario.eps)

    def run(self, n_runs: int = 100, disturbances: Any = "uniform", seed: Any = 0,
            controller: Any = None) -> Any:
        """Algorithm 2 in closed loop (tTLT controller unless ``controller`` is given).

        Parameters
        ----------
        n_runs : int
            Concrete realizations.
        disturbances : str or array
            Disturbance model or sequences.
        seed : int
            Seed of the disturbance model.
        controller : HierarchicalController or MilpHierarchicalController, optional
            The controller (default: the tTLT controller).

        Returns
        -------
        ClosedLoopResult
        """
        return self.scenario.run(n_runs=n_runs, disturbances=disturbances, seed=seed,
                                 controller=controller, x0=self.x0)
