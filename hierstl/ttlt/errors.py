"""Errors of the tTLT layer: what Algorithm 1 ("infeasible") and the construction refuse.

Each message names the subformula (as text) and, where there is one, the time step.
"""

from __future__ import annotations

from .atoms import UnsupportedFormulaError

__all__ = [
    "ConvergenceError",
    "NoGuaranteeWarning",
    "NotSatisfiableError",
    "OverlapError",
    "TreeTooLargeError",
    "UnsupportedFormulaError",
]


class OverlapError(UnsupportedFormulaError):
    """Two reach tasks of a conjunction constrain the state at overlapping steps."""


class TreeTooLargeError(UnsupportedFormulaError):
    """The tree would need more tubes than the cap allows (names the subformula and the count)."""


class ConvergenceError(RuntimeError):
    """A fixed-point iteration (invariant set, unbounded F/U) did not converge within its cap."""


class NotSatisfiableError(ValueError):
    """The initial state is outside the satisfiable set (root tube at k = 0): Algorithm 1's
    "infeasible"; the message names the subformula and the step."""


class NoGuaranteeWarning(UserWarning):
    """The tree is neither EXACT nor INNER: its root set may contain states from which the
    formula cannot be satisfied, so nothing built on it is guaranteed."""
