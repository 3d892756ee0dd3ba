"""How large a tTLT may be: the horizon cap checked before anything is built, and the tube
count kept while it is built.

* :func:`check_horizon`: the horizon in steps (windows Ω(τ_k + a, τ_k + b) of Definition 2.1 at
  the sampling period; an unbounded window counts its lower end, after which the construction
  switches to a fixed point) against ``max_horizon`` (default :data:`MAX_HORIZON`) — cheap and
  certain, the one refusal made before building.
* :func:`tube_budget`, :func:`charge_tube`: the step sets built, counted while they are built
  (one per predecessor computation of an engine, :mod:`hierstl.ttlt.engine`) over the whole
  tree — every branch of a disjunction, every completion order — and the construction stopped
  at ``max_tubes`` with :class:`~hierstl.errors.TreeTooLargeError` naming the subformula being
  built (:func:`building`). A formula that builds within the cap is never refused by a count.
* :func:`mode_estimate`: an upper bound on the (step, mode) tubes of the general construction
  (:mod:`hierstl.ttlt.obligations`), by counting, for every subformula activated at a step, the
  sets of obligations it can leave pending s steps later (∧: product, ∨: sum, F: pending or
  discharged at one of the steps so far, G: the product over its activations, …, with the
  reduction of repeated F/U instances over state formulas that the construction applies). It
  ignores the pruning by empty leaf intersections and by dominance, so it can exceed the count
  the construction reaches; it never falls below it. It refuses nothing: the general
  construction counts its modes exactly (symbolically) against what is left of the cap
  (:func:`remaining_tubes`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from itertools import accumulate

from hierstl._memo import IdentityMemo
from hierstl.errors import TreeTooLargeError
from hierstl.stl import Always, And, Eventually, Formula, Or, Release, Until, format_formula

from .atoms import is_state_formula

__all__ = ["MAX_HORIZON", "ModeEstimate", "TubeBudget", "building", "charge_tube",
           "check_horizon", "mode_estimate", "remaining_tubes", "tube_budget"]

#: Default of ``construct(max_horizon=...)``: most steps the construction looks ahead.
MAX_HORIZON = 1000

_BIG = 1e100  # counts saturate here (an estimate only needs to exceed the cap)
_TEMPORAL = (Eventually, Always, Until, Release)


def _window(f: Eventually | Always | Until | Release, period: float) -> tuple[int, int | None]:
    lo, hi = f.interval.steps(period)
    return int(lo), (None if not math.isfinite(hi) else int(hi))


def horizon_steps(f: Formula, period: float) -> tuple[int, Formula]:
    """The steps the construction of ``f`` spans, and the subformula whose window reaches
    furthest (the one to name in a refusal)."""
    if is_state_formula(f):
        return 0, f
    if isinstance(f, And | Or):
        return max((horizon_steps(c, period) for c in f.children), key=lambda x: x[0])
    assert isinstance(f, _TEMPORAL)  # PNF: the rest are state formulas
    lo, hi = _window(f, period)
    sub, who = max((horizon_steps(c, period) for c in f.children), key=lambda x: x[0])
    own = lo if hi is None else hi
    return own + sub, (f if own >= sub else who)


def check_horizon(f: Formula, period: float, max_horizon: int) -> int:
    """The horizon of ``f`` in steps; :class:`TreeTooLargeError` above ``max_horizon``."""
    steps, who = horizon_steps(f, period)
    if steps > max_horizon:
        raise TreeTooLargeError(
            f"subformula {format_formula(who)}: the construction would look "
            f"{steps if steps < 10**12 else format(float(steps), '.3g')} steps ahead "
            f"(sampling period {period:g}), more than max_horizon = {max_horizon}; raise "
            "max_horizon (construct(..., max_horizon=...)) or shorten the window")
    return steps


@dataclass
class TubeBudget:
    """The tubes (step sets) one construction has built so far, against its cap.

    Attributes
    ----------
    cap : int
        ``max_tubes``: the most step sets the whole tree may hold (all branches together).
    count : int
        Step sets built so far (one per predecessor computation ``X ∩ Pre(Z)`` of an engine:
        memoized, so a set shared by several tubes or branches counts once).
    label : str
        The subformula being built (named when the cap is reached).
    """

    cap: int
    count: int = 0
    label: str = ""


_BUDGET: ContextVar[TubeBudget | None] = ContextVar("hierstl_tube_budget", default=None)


@contextmanager
def tube_budget(cap: int, label: str) -> Iterator[TubeBudget]:
    """Count the tubes built inside the block against ``cap`` (:func:`charge_tube`).

    Parameters
    ----------
    cap : int
        ``max_tubes``.
    label : str
        The formula being built.

    Yields
    ------
    TubeBudget
        The budget (its ``count`` after the block: the step sets built).
    """
    budget = TubeBudget(cap, 0, label)
    token = _BUDGET.set(budget)
    try:
        yield budget
    finally:
        _BUDGET.reset(token)


@contextmanager
def building(label: str) -> Iterator[None]:
    """Name ``label`` as the subformula being built inside the block (a branch of a
    disjunction, a completion order), for the refusal of :func:`charge_tube`.

    Parameters
    ----------
    label : str
        The subformula.
    """
    budget = _BUDGET.get()
    if budget is None:
        yield
        return
    outer, budget.label = budget.label, label
    try:
        yield
    finally:
        budget.label = outer


def charge_tube() -> None:
    """Count one step set built; :class:`TreeTooLargeError` when the tree would hold more than
    ``max_tubes`` (naming the subformula being built). Outside :func:`tube_budget`: nothing.

    Raises
    ------
    TreeTooLargeError
        The budget's count passes its cap.
    """
    budget = _BUDGET.get()
    if budget is None:
        return
    budget.count += 1
    if budget.count > budget.cap:
        raise TreeTooLargeError(
            f"subformula {budget.label}: the construction has built max_tubes = {budget.cap} "
            f"tubes (step sets, counted over all branches of the tree together) and needs "
            "more; raise max_tubes (construct(..., max_tubes=...)) or split the specification")


def remaining_tubes(cap: int) -> int:
    """The step sets the active :func:`tube_budget` still allows (``cap`` outside one).

    Parameters
    ----------
    cap : int
        ``max_tubes``.

    Returns
    -------
    int
        What is left of the cap.
    """
    budget = _BUDGET.get()
    return cap if budget is None else max(0, budget.cap - budget.count)


@dataclass(frozen=True)
class ModeEstimate:
    """Upper bound on the (step, mode) tubes of the general construction.

    Attributes
    ----------
    count : float
        Σ over the steps t = 0 … T + 1 of the modes the root can be in (saturates at 1e100).
    worst_step : int
        The step with the most modes.
    count_at_worst : float
        The modes at that step.
    culprits : tuple of str
        The top-level conjuncts (or the formula) that hold several modes at that step.
    """

    count: float
    worst_step: int
    count_at_worst: float
    culprits: tuple[str, ...]

    def describe(self) -> str:
        """The culprits as text: "subformula …" or "overlapping tasks …" (at most six named)."""
        names = list(self.culprits)
        if len(names) == 1:
            return f"subformula {names[0]}"
        shown = ", ".join(names[:6]) + (f", … ({len(names)} in all)" if len(names) > 6 else "")
        return f"overlapping tasks {shown}"


class _Counter:
    """R(f, s): how many sets of obligations an instance of ``f`` activated at relative step 0
    can leave pending at the start of relative step s (s = 0 … horizon + 1)."""

    def __init__(self, period: float, steps: int) -> None:
        self.period = period
        self.n = steps + 2
        self._memo: IdentityMemo[Formula, list[float]] = IdentityMemo()

    def counts(self, f: Formula) -> list[float]:
        return self._memo.get(f, self._counts)

    def _counts(self, f: Formula) -> list[float]:
        n = self.n
        if is_state_formula(f):
            return [1.0] * n
        if isinstance(f, And | Or):
            kids = [self.counts(c) for c in f.children]
            if isinstance(f, And):
                return [min(_BIG, math.prod(k[s] for k in kids)) for s in range(n)]
            return [min(_BIG, sum(k[s] for k in kids)) for s in range(n)]
        assert isinstance(f, _TEMPORAL)  # PNF: the rest are state formulas
        lo, hi = _window(f, self.period)
        hi_ = n if hi is None else hi
        if isinstance(f, Eventually):
            return self._eventually(f.child, lo, hi_)
        if isinstance(f, Always):
            return self._always(f.child, lo, hi_)
        return self._until_release(f, lo, hi_)

    def _range_sum(self, prefix: list[float], s: int, lo: int, hi: int) -> float:
        """Σ over activations s′ ∈ [lo, min(s − 1, hi)] of child[s − s′] (prefix sums)."""
        first, last = s - min(s - 1, hi), s - lo  # child indices u = s − s′
        if first > last:
            return 0.0
        return prefix[last + 1] - prefix[first]

    def _eventually(self, child: Formula, lo: int, hi: int) -> list[float]:
        n = self.n
        if is_state_formula(child):  # pending, or discharged (nothing left)
            return [float(s <= hi) + float(s > lo) for s in range(n)]
        kid = self.counts(child)
        prefix = [0.0, *accumulate(kid)]
        return [min(_BIG, float(s <= hi) + self._range_sum(prefix, s, lo, hi)) for s in range(n)]

    def _always(self, child: Formula, lo: int, hi: int) -> list[float]:
        n = self.n
        if isinstance(child, Eventually | Until) and all(
                is_state_formula(c) for c in child.children):
            # instances inside their window collapse to the earliest (canonical form)
            c_lo, c_hi = _window(child, self.period)
            c_hi_ = n if c_hi is None else c_hi
            out = []
            for s in range(n):
                first, last = max(lo, s - c_hi_), min(s - 1, hi, s - c_lo)
                out.append(1.0 + max(0, last - first + 1))
            return out
        kid = self.counts(child)
        logs = [0.0, *accumulate(math.log(max(k, 1.0)) for k in kid)]
        cap = math.log(_BIG)
        return [math.exp(min(cap, self._range_sum(logs, s, lo, hi))) for s in range(n)]

    def _until_release(self, f: Until | Release, lo: int, hi: int) -> list[float]:
        n = self.n
        left, right = self.counts(f.children[0]), self.counts(f.children[1])
        cap = math.log(_BIG)
        if isinstance(f, Until):  # left at every step so far × (pending or done via right)
            logs = [0.0, *accumulate(math.log(max(k, 1.0)) for k in left)]
            prefix = [0.0, *accumulate(right)]
            # over state operands, done leaves nothing pending whenever it happened
            state = all(is_state_formula(c) for c in f.children)
            return [min(_BIG, math.exp(min(cap, self._range_sum(logs, s, 0, s)))
                        * (float(s <= hi) + (float(s > lo) if state
                                             else self._range_sum(prefix, s, lo, hi))))
                    for s in range(n)]
        prefix = [0.0, *accumulate(left)]
        logs = [0.0, *accumulate(math.log(max(k, 1.0)) for k in right)]
        state = all(is_state_formula(c) for c in f.children)  # released: nothing pending
        return [min(_BIG, (1.0 + (float(s > 0) if state else self._range_sum(prefix, s, 0, hi)))
                    * math.exp(min(cap, self._range_sum(logs, s, lo, hi))))
                for s in range(n)]


def mode_estimate(f: Formula, period: float, steps: int) -> ModeEstimate:
    """Upper bound on the (step, mode) tubes of the general construction of ``f`` (PNF) over
    ``steps`` steps (its horizon), see the module docstring."""
    counter = _Counter(period, steps)
    root = counter.counts(f)
    root = [1.0, *root[1:]]
    worst = max(range(len(root)), key=root.__getitem__)
    parts = f.children if isinstance(f, And) else (f,)
    culprits = tuple(format_formula(c) for c in parts
                     if not is_state_formula(c) and counter.counts(c)[worst] > 1.0)
    return ModeEstimate(min(_BIG, sum(root)), worst, root[worst], culprits or (format_formula(f),))
