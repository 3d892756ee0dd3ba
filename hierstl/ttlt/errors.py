"""Errors of the tTLT layer: what Algorithm 1 ("infeasible") and the construction refuse.

Each message names the subformula (as text) and, where there is one, the time step. The classes
live in :mod:`hierstl.errors`; they are re-exported here under their old import path.
"""

from __future__ import annotations

from hierstl.errors import (
    ConvergenceError,
    InfeasibleStepError,
    NoGuaranteeWarning,
    NotSatisfiableError,
    OverlapError,
    TreeTooLargeError,
    UnsupportedFormulaError,
)

__all__ = [
    "ConvergenceError",
    "InfeasibleStepError",
    "NoGuaranteeWarning",
    "NotSatisfiableError",
    "OverlapError",
    "TreeTooLargeError",
    "UnsupportedFormulaError",
]
