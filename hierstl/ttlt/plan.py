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
    Formula,
)

from .model import BackwardModel
from .tree import EMPTY, TTLT, Tube


@dataclass(frozen=True, eq=False)
class TaskPlan:
    """One reach task of the sequenced conjunction (see module docstring).

    ``tube.at(t)`` (absolute t ≤ ``window[1]``): states at t from which this task and all later
    ones (with every state constraint) are satisfiable, the task not yet satisfied.
    ``accept[t − a]``: states at t ∈ [a, b] at which the task may be satisfied (F, U) or its
    inner G activated (F G) so that the rest stays satisfiable. ``inner``: the activated G tube
    (relative steps, one sequence per activation step).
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
    formula: Formula = field(repr=False)

    @property
    def span(self) -> tuple[int, int]:
        """Steps at which the task constrains the state."""
        return _span(self.kind, self.window, self.inner_window)

    @property
    def completion_bound(self) -> int:
        """Last step at which the task can be completed."""
        return self.span[1]


@dataclass(frozen=True, eq=False)
class Plan:
    """Compiled tTLT data for :mod:`hierstl.ttlt.online`.

    ``tasks`` in execution order; ``safety``: the safety tube E (absolute steps 0…T) and
    ``tail`` (the set for every step after T: C, or ``None`` for the whole space).
    """

    tasks: tuple[TaskPlan, ...]
    safety: Tube
    tail: Any
    model: BackwardModel
    domain: Polytope | None
    naive: bool = False

    def safety_at(self, t: int) -> Any:
        """E_t (the tail after the stored range)."""
        if t > self.safety.steps[-1]:
            return self.tail
        return self.safety.at(t)


def _span(kind: str, window: tuple[int, int], inner: tuple[int, int] | None) -> tuple[int, int]:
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
        every window is open: they no longer matter)."""
        return frozenset((i, 0) if self.windows[i][1] is None else (i, ta) for i, ta in q)

    def tube_at(self, t: int, q: frozenset) -> Any:
        """Z(t, q) (the steady-state set of q after the horizon)."""
        if t > self.horizon:
            hit = self.tails.get(q)
            return hit if hit is not None or q in self.tails else \
                self.tails.get(self.normal(q), EMPTY)
        return self.tubes.get((t, q), EMPTY)

    def alternatives_at(self, t: int, q: frozenset) -> tuple[tuple[Any, frozenset], ...]:
        """(Y, q′) pairs of q at t (after the horizon: the steady-state alternatives)."""
        if t > self.horizon:
            return tuple(self.steady.get(self.normal(q), ((None, q),)))
        return self.alternatives[(t, q)]
