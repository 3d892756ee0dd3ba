"""What the online synthesis (onlineControlSynthesis, Algorithm 5 of [27]; Algorithm 2 line 1)
reads from a constructed tTLT: the plan of a sequenced conjunction and of a disjunction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hierstl.sets import (
    Polytope,
)
from hierstl.stl import (
    Eventually,
    Until,
)

from .model import BackwardModel
from .tree import TTLT, Tube, empty_set

__all__ = ["DisjunctionPlan", "ModePlan", "Plan", "TaskPlan", "task_span"]


@dataclass(frozen=True, eq=False)
class TaskPlan:
    """One reach task of the sequenced conjunction (see module docstring).

    ``tube.at(t)`` (absolute t ≤ ``window[1]``): states at t from which this task and all later
    ones (with every state constraint) are satisfiable, the task not yet satisfied.
    ``accept[t − a]``: states at t ∈ [a, b] at which the task may be satisfied (F, U) or its
    inner G activated (F G) so that the rest stays satisfiable. ``inner``: the activated G tube
    (relative steps, one sequence per activation step).

    Attributes
    ----------
    kind : str
        ``"F"`` (eventually), ``"FG"`` (eventually always) or ``"U"`` (until).
    label : str
        The task's subformula as text.
    window : tuple of int
        The outer window ``(a, b)`` in steps.
    inner_window : tuple of int or None
        The window of the inner G of an F G task in steps (``None`` for F and U).
    tube : Tube
        The tube of states at absolute t ≤ ``window[1]`` before the task is satisfied.
    accept : tuple
        ``accept[t − a]``: the sets at t ∈ [a, b] at which the task may be satisfied (or its
        inner G activated).
    inner : Tube or None
        The activated G tube of an F G task (relative steps), else ``None``.
    leaf : object
        The task's target set in the state space.
    leaf_output : object
        The task's target set in the output space.
    formula : Eventually or Until
        The task's subformula.
    """

    kind: str
    label: str
    window: tuple[int, int]
    inner_window: tuple[int, int] | None
    tube: Tube
    accept: tuple[Any, ...]
    inner: Tube | None
    leaf: Any
    leaf_output: Any
    formula: Eventually | Until = field(repr=False)

    def inner_g(self) -> tuple[Tube, int]:
        """The activated G tube of an F G task and the length of its window in steps.

        Returns
        -------
        tuple of (Tube, int)
            ``inner`` and ``inner_window[1]``.

        Raises
        ------
        ValueError
            For an F or U task (it has no inner G).
        """
        if self.inner is None or self.inner_window is None:
            raise ValueError(f"task {self.label!r} ({self.kind}) has no inner G")
        return self.inner, self.inner_window[1]

    @property
    def span(self) -> tuple[int, int]:
        """Steps at which the task constrains the state."""
        return task_span(self.kind, self.window, self.inner_window)


@dataclass(frozen=True, eq=False)
class Plan:
    """Compiled tTLT data for :mod:`hierstl.ttlt.online`.

    ``tasks`` in execution order; ``safety``: the safety tube E (absolute steps 0…T) and
    ``tail`` (the set for every step after T: C, or :func:`~hierstl.ttlt.tree.whole_space`).

    Attributes
    ----------
    tasks : tuple of TaskPlan
        The reach tasks in execution order.
    safety : Tube
        The safety tube E over the absolute steps 0…T.
    tail : PolytopeUnion
        The set for every step after T (C, or the whole space), a tube set.
    model : BackwardModel
        The one-step backward model (Pre) the tubes were computed with.
    domain : Polytope or None
        The bounded domain the sets were intersected with, if any.
    naive : bool
        Whether the plan came from the naive (unsequenced) construction.
    """

    tasks: tuple[TaskPlan, ...]
    safety: Tube
    tail: Any
    model: BackwardModel
    domain: Polytope | None
    naive: bool = False

    def safety_at(self, t: int) -> Any:
        """E_t (the tail after the stored range).

        Parameters
        ----------
        t : int
            Absolute step.

        Returns
        -------
        object
            The safety set at ``t``: ``tail`` after the last stored step, the empty set before
            the first.
        """
        if t > self.safety.steps[-1]:
            return self.tail
        return self.safety.at(t)


def task_span(kind: str, window: tuple[int, int], inner: tuple[int, int] | None) -> tuple[int, int]:
    """The steps ``(first, last)`` at which a task constrains the state.

    Parameters
    ----------
    kind : str
        ``"F"``, ``"FG"`` or ``"U"``.
    window : tuple of int
        The task's window in steps.
    inner : tuple of int or None
        The inner G's window (``"FG"``).

    Returns
    -------
    tuple of int
    """
    a, b = window
    if kind == "F":
        return a, b
    if kind == "FG":
        assert inner is not None
        return a + inner[0], b + inner[1]
    return 0, b  # U



@dataclass(frozen=True, eq=False)
class DisjunctionPlan:
    """Compiled data of a disjunction φ₁ ∨ … ∨ φ_m of conjunctions: one tree per branch.

    The online synthesis commits at k = 0 to the branch whose root set z₀ lies deepest in and
    follows that branch's plan (:mod:`hierstl.ttlt.online`).

    Attributes
    ----------
    branches : tuple of TTLT
        One constructed tree per disjunct.
    model : BackwardModel
        The one-step backward model (Pre) shared by the branches.
    kind : str
        ``"disjunction"`` (the branches of a disjunction) or ``"orders"`` (the completion
        orders of overlapping reach tasks); the online synthesis names it in its events.
    labels : tuple of str
        The disjuncts as text.
    exact_orders : bool
        ``False`` when some branch is an order with an F G task (then INNER, not EXACT).
    """

    branches: tuple[TTLT, ...]
    model: BackwardModel
    kind: str = "disjunction"
    labels: tuple[str, ...] = ()
    exact_orders: bool = True  # False: some branches are orders with an F G task (INNER)

    @property
    def tasks(self) -> tuple[TaskPlan, ...]:
        """The reach tasks of every branch (for inspection; each branch keeps its own order)."""
        return tuple(t for b in self.branches for t in b.plan.tasks)



@dataclass(frozen=True, eq=False)
class ModePlan:
    """Compiled data of the general construction (:mod:`hierstl.ttlt.obligations`).

    ``tubes[(t, q)]``: Z(t, q), the states at step t from which the pending obligations q are
    satisfiable (t ≤ ``horizon``; after it ``tails[q]``). ``alternatives[(t, q)]``: the pairs
    (Y, q′) of what the obligations ask at t and what stays pending; Z(t, q) = ⋃ Y ∩ Pre(Z(t+1,
    q′)). After the horizon: ``steady`` alternatives of the normalized modes, and for modes with
    an unbounded reach obligation the fixpoint ``layers`` Z¹ ⊆ Z² ⊆ … (rank of a state).
    ``labels[i]``/``kinds[i]``/``goals[i]``/``windows[i]``: text, kind, target set (state
    space) and window in steps of formula node i.

    Attributes
    ----------
    tubes : dict
        ``(t, q) → Z(t, q)`` for t ≤ ``horizon``.
    alternatives : dict
        ``(t, q) → ((Y, q′), …)``: what the obligations ask at t and what stays pending.
    tails : dict
        ``q → Z(q)`` for every step after the horizon.
    root_mode : frozenset
        The pending obligations at step 0.
    horizon : int
        Last step with a stored, time-dependent set.
    labels : tuple of str
        Text of formula node i.
    kinds : tuple of str
        Kind of formula node i.
    goals : tuple
        Target set (state space) of formula node i.
    windows : tuple
        Window in steps of formula node i (``(a, None)`` for an unbounded window, ``None`` for
        a node without one).
    child_state : tuple of bool
        Whether formula node i's child is a state formula.
    model : BackwardModel
        The one-step backward model (Pre) the sets were computed with.
    domain : Polytope or None
        The bounded domain the sets were intersected with, if any.
    steady : dict
        Alternatives of the normalized modes after the horizon.
    layers : dict
        For modes with an unbounded reach obligation: the fixpoint layers Z¹ ⊆ Z² ⊆ ….
    kind : str
        Always ``"modes"`` (how the online synthesis dispatches on the plan).
    """

    tubes: dict
    alternatives: dict
    tails: dict
    root_mode: frozenset
    horizon: int
    labels: tuple[str, ...]
    kinds: tuple[str, ...]
    goals: tuple[Any, ...]
    windows: tuple[tuple[int, int | None] | None, ...]
    child_state: tuple[bool, ...]
    model: BackwardModel
    domain: Polytope | None
    steady: dict = field(default_factory=dict)
    layers: dict = field(default_factory=dict)
    kind: str = "modes"

    @property
    def tasks(self) -> tuple[TaskPlan, ...]:
        """No sequenced tasks (the obligations play their part)."""
        return ()

    def normal(self, q: frozenset) -> frozenset:
        """q with the activation steps of unbounded obligations set to 0 (after the horizon
        every window is open: they no longer matter).

        Parameters
        ----------
        q : frozenset
            Pending obligations as ``(node index, activation step)`` pairs.

        Returns
        -------
        frozenset
            The normalized mode.
        """
        return frozenset((i, 0) if self.windows[i][1] is None else (i, ta) for i, ta in q)

    def tube_at(self, t: int, q: frozenset) -> Any:
        """Z(t, q) (the steady-state set of q after the horizon).

        Parameters
        ----------
        t : int
            Absolute step.
        q : frozenset
            Pending obligations as ``(node index, activation step)`` pairs.

        Returns
        -------
        object
            The set (the empty set for a mode with no stored set).
        """
        if t > self.horizon:
            hit = self.tails.get(q)
            return hit if hit is not None or q in self.tails else \
                self.tails.get(self.normal(q), empty_set(self.model.n_x))
        return self.tubes.get((t, q), empty_set(self.model.n_x))

    def alternatives_at(self, t: int, q: frozenset) -> tuple[tuple[Any, frozenset], ...]:
        """(Y, q′) pairs of q at t (after the horizon: the steady-state alternatives).

        Parameters
        ----------
        t : int
            Absolute step.
        q : frozenset
            Pending obligations as ``(node index, activation step)`` pairs.

        Returns
        -------
        tuple
            ``(Y, q′)`` pairs: the set asked for at t and the obligations left pending.

        Raises
        ------
        KeyError
            If no alternatives are stored for ``(t, q)`` with t ≤ ``horizon``.
        """
        if t > self.horizon:
            return tuple(self.steady.get(self.normal(q), ((None, q),)))
        return self.alternatives[(t, q)]
