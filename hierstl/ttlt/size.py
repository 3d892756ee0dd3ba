"""How large a tTLT would be, from the formula alone: the horizon cap and the tube-count estimates
that :func:`hierstl.ttlt.construct` checks *before* it computes a single set.

* :func:`check_horizon`: the horizon in steps (windows Ω(τ_k + a, τ_k + b) of Definition 2.1 at
  the sampling period; an unbounded window counts its lower end, after which the construction
  switches to a fixed point) against ``max_horizon`` (default :data:`MAX_HORIZON`).
* :func:`sequenced_tube_count`: the tubes of one branch of the sequenced conjunction (one set per
  step of the safety tube, of each task tube and its accept sets, of each F G activation tube),
  exact up to the memo that shares equal activation tubes, so an upper bound; the branches
  (disjuncts × completion orders) are capped by ``max_branches`` on their own.
* :func:`mode_estimate`: an upper bound on the (step, mode) tubes of the general construction
  (:mod:`hierstl.ttlt.obligations`), by counting, for every subformula activated at a step, the
  sets of obligations it can leave pending s steps later (∧: product, ∨: sum, F: pending or
  discharged at one of the steps so far, G: the product over its activations, …, with the
  reduction of repeated F/U instances over state formulas that the construction applies). It
  ignores the pruning by empty leaf intersections and by dominance, so it can exceed the count
  the construction reaches; it never falls below it.

All three refuse with :class:`~hierstl.errors.TreeTooLargeError` naming the subformula (for
overlapping tasks: the tasks) and the number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import accumulate

from hierstl._memo import IdentityMemo
from hierstl.errors import TreeTooLargeError
from hierstl.stl import Always, And, Eventually, Formula, Or, Release, Until, format_formula

from .atoms import is_state_formula

__all__ = ["MAX_HORIZON", "ModeEstimate", "check_horizon", "mode_estimate",
           "sequenced_tube_count"]

#: Default of ``construct(max_horizon=...)``: most steps the construction looks ahead.
MAX_HORIZON = 1000

_BIG = 1e100  # counts saturate here (an estimate only needs to exceed the cap)
_TEMPORAL = (Eventually, Always, Until, Release)


def _window(f: Formula, period: float) -> tuple[int, int | None]:
    lo, hi = f.interval.steps(period)
    return int(lo), (None if not math.isfinite(hi) else int(hi))


def horizon_steps(f: Formula, period: float) -> tuple[int, Formula]:
    """The steps the construction of ``f`` spans, and the subformula whose window reaches
    furthest (the one to name in a refusal)."""
    if is_state_formula(f):
        return 0, f
    if isinstance(f, And | Or):
        return max((horizon_steps(c, period) for c in f.children), key=lambda x: x[0])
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


def sequenced_tube_count(safety_steps: int,
                         task_windows: list[tuple[tuple[int, int], tuple[int, int] | None]],
                         branches: int) -> int:
    """Sets the sequenced construction stores for ``branches`` branches of one conjunction:
    the safety tube (``safety_steps`` + 1), each task tube (b + 1) with its accept sets
    (b − a + 1) and, for F G, an activation tube (d + 1 steps) per activation step."""
    per = safety_steps + 1
    for (a, b), inner in task_windows:
        per += (b + 1) + (b - a + 1)
        if inner is not None:
            per += (b - a + 1) * (inner[1] + 1)
    return per * branches


def check_sequenced(safety_steps: int, tasks: list, max_tubes: int, names: list[str]) -> None:
    """:class:`TreeTooLargeError` when a branch's :func:`sequenced_tube_count` exceeds
    ``max_tubes``."""
    count = sequenced_tube_count(safety_steps, [(t.window, t.inner_window) for t in tasks], 1)
    if count > max_tubes:
        what = ", ".join(names) if names else "the safety constraints"
        raise TreeTooLargeError(
            f"reach tasks {what}: the sequenced construction needs {count} tubes (step sets "
            f"of one branch over {safety_steps + 1} steps), more than max_tubes = "
            f"{max_tubes}; raise max_tubes or split the specification")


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

    def _until_release(self, f: Formula, lo: int, hi: int) -> list[float]:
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
