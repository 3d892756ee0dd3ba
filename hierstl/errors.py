"""Every exception and warning that hierstl defines, in one place (python-control's discipline).

Each class derives from :class:`HierstlError` (warnings from :class:`HierstlWarning`) *and* from
the builtin it stands for, so ``except ValueError`` written against an earlier release keeps
working while ``except HierstlError`` catches everything the library refuses on purpose.

The exceptions, each with the builtin it also subclasses:

* :class:`ParseError` (``ValueError``): STL text that does not parse (names the position);
* :class:`SetTooLargeError` (``MemoryError``): a set operation would allocate above the cap;
* :class:`SetPrecisionError` (``ValueError``): a set whose coordinates the set layer's
  floating-point tolerance policy cannot serve (refused rather than answered wrongly);
* :class:`ConvergenceError` (``RuntimeError``): a fixed point (invariant set, unbounded F/U)
  hit its iteration cap;
* :class:`UnsupportedFormulaError` (``ValueError``), with :class:`OverlapError` and
  :class:`TreeTooLargeError`: a (sub)formula the tTLT construction does not build;
* :class:`NotSatisfiableError` (``ValueError``): the root set is empty or excludes z0
  (Algorithm 1's "infeasible");
* :class:`InfeasibleStepError` (``RuntimeError``): the online feasible input set is empty;
* :class:`MilpError` (``ValueError``), with :class:`UnboundedFormulaError` and
  :class:`MilpInfeasibleError` (also ``RuntimeError``): the MILP backend's refusals;
* :class:`GridError` (``ValueError``): a campaign grid that cannot be turned into jobs;
* :class:`TableError` (``ValueError``): a campaign table that cannot be read or written;
* :class:`IsolationError` (``RuntimeError``): a child process cannot be started (the caller is
  a daemonic process);
* :class:`StlpyConversionError` (``ValueError``): an stlpy object that cannot be converted;
* :class:`StlpySolverError` (``ValueError``): an stlpy problem an interop solver cannot take;
* :class:`TocError` (``LookupError``): a chapter the book's table of contents does not list, or
  a ``_toc.yml`` that cannot be read;
* :class:`WorkBudgetError` (``RuntimeError``): an enumeration ran out of its work budget (the
  general tTLT construction's count of modes; it turns it into :class:`TreeTooLargeError`);
* :class:`NoGuaranteeWarning` (``UserWarning``, through :class:`HierstlWarning`): a tTLT whose
  root set guarantees nothing.

Every module of hierstl imports them from here; none re-exports them.
"""

from __future__ import annotations

__all__ = [
    "ConvergenceError",
    "GridError",
    "HierstlError",
    "HierstlWarning",
    "InfeasibleStepError",
    "IsolationError",
    "MilpError",
    "MilpInfeasibleError",
    "NoGuaranteeWarning",
    "NotSatisfiableError",
    "OverlapError",
    "ParseError",
    "SetPrecisionError",
    "SetTooLargeError",
    "StlpyConversionError",
    "StlpySolverError",
    "TableError",
    "TocError",
    "TreeTooLargeError",
    "UnboundedFormulaError",
    "UnsupportedFormulaError",
    "WorkBudgetError",
]


class HierstlError(Exception):
    """Base of every exception hierstl raises on purpose (each also subclasses a builtin)."""


class HierstlWarning(UserWarning):
    """Base of every warning hierstl issues."""


# --- STL ------------------------------------------------------------------------------------


class ParseError(HierstlError, ValueError):
    """Syntax error in an STL formula text.

    Parameters
    ----------
    message : str
        What is wrong (the position is appended).
    text : str
        The full text.
    position : int
        0-based offset of the offending token.
    expected : str, optional
        What the parser expected there.

    Attributes
    ----------
    text : str
        The full text.
    position : int
        0-based offset of the offending token.
    line, column : int
        1-based line and column of the offending token.
    expected : str or None
        What the parser expected there.
    """

    def __init__(self, message: str, text: str, position: int, expected: str | None = None):
        self.text = text
        self.position = position
        self.expected = expected
        before = text[:position]
        self.line = before.count("\n") + 1
        line_start = before.rfind("\n") + 1
        self.column = position - line_start + 1
        line_end = text.find("\n", position)
        line_text = text[line_start : len(text) if line_end < 0 else line_end]
        where = (
            f"line {self.line}, column {self.column}" if "\n" in text else f"column {self.column}"
        )
        self.message = message
        super().__init__(f"{message} (at {where})\n  {line_text}\n  {' ' * (self.column - 1)}^")


# --- sets -----------------------------------------------------------------------------------


class SetTooLargeError(HierstlError, MemoryError):
    """A set operation would allocate an intermediate array above
    :data:`hierstl.sets.memory.MAX_DENSE_ENTRIES`.

    The message names the operation, the array shape, its size in GiB and the facet/vertex
    counts of the operands, so the caller sees *why* the computation is infeasible (e.g. a 6-D
    Minkowski sum whose hull has hundreds of thousands of facets) instead of a numpy
    allocation failure.
    """


class SetPrecisionError(HierstlError, ValueError):
    """A set the tolerance policy of :mod:`hierstl.sets.tolerance` cannot serve.

    Raised, instead of an answer that could be wrong while flagged EXACT, for offsets or
    coordinates beyond :data:`hierstl.sets.tolerance.MAX_COORDINATE` (where double precision
    leaves no room between the rounding error and the set's own size) and for a qhull input
    that is numerically degenerate at its scale. The message names the operation and the
    value; rescaling the problem (other units) is the remedy.
    """


class ConvergenceError(HierstlError, RuntimeError):
    """A fixed-point iteration (invariant set, unbounded F/U) did not converge within its cap."""


# --- tTLT -----------------------------------------------------------------------------------


class UnsupportedFormulaError(HierstlError, ValueError):
    """A (sub)formula lies outside the fragment the construction implements; names it."""


class OverlapError(UnsupportedFormulaError):
    """Two reach tasks of a conjunction constrain the state at overlapping steps."""


class TreeTooLargeError(UnsupportedFormulaError):
    """The tree would need more tubes than the cap allows (names the subformula and the count)."""


class NotSatisfiableError(HierstlError, ValueError):
    """The initial state is outside the satisfiable set (root tube at k = 0): Algorithm 1's
    "infeasible"; the message names the subformula and the step."""


class InfeasibleStepError(HierstlError, RuntimeError):
    """The feasible input set U(z_k, k) is empty (names the step and the active subformula).

    Parameters
    ----------
    message : str
        The error message.
    step : int
        The time step k.
    label : str
        The active subformula (text form).
    """

    def __init__(self, message: str, step: int, label: str) -> None:
        super().__init__(message)
        self.step = step
        self.label = label


class NoGuaranteeWarning(HierstlWarning):
    """The tree is neither EXACT nor INNER: its root set may contain states from which the
    formula cannot be satisfied, so nothing built on it is guaranteed."""


# --- MILP backend ---------------------------------------------------------------------------


class MilpError(HierstlError, ValueError):
    """Bad input to the MILP backend (the message names the argument or subformula)."""


class UnboundedFormulaError(MilpError):
    """The formula has an unbounded interval and ``terminal="hold"`` was not requested."""


class MilpInfeasibleError(MilpError, RuntimeError):
    """No plan satisfies the formula from the given initial state (or none was found).

    Parameters
    ----------
    message : str
        The error message.
    formula, reason, best_robustness, dual_bound
        Stored as the attributes below.

    Attributes
    ----------
    formula : str
        The formula (text form).
    reason : str
        ``"certified"`` (the MIP dual bound, an upper bound on max ρ, is < the required
        robustness, or the constraints of Σ′ alone are infeasible) or ``"inconclusive"``
        (time limit reached without a certificate).
    best_robustness : float
        Best robustness found (−inf if none).
    dual_bound : float
        Upper bound on the achievable robustness (robustness objective), if known.
    """

    def __init__(
        self, message: str, formula: str, reason: str, best_robustness: float, dual_bound: float
    ) -> None:
        super().__init__(message)
        self.formula = formula
        self.reason = reason
        self.best_robustness = best_robustness
        self.dual_bound = dual_bound


# --- campaigns and interop ------------------------------------------------------------------


class GridError(HierstlError, ValueError):
    """A campaign grid that cannot be turned into jobs (names the file, table and key)."""


class TableError(HierstlError, ValueError):
    """A campaign table that cannot be read (corrupt, not a campaign table) or written (names
    the path)."""


class IsolationError(HierstlError, RuntimeError):
    """A function cannot be run in a child process: the caller is a daemonic process."""


class StlpyConversionError(HierstlError, ValueError):
    """An stlpy object that cannot be converted (names the object and why)."""


class StlpySolverError(HierstlError, ValueError):
    """An stlpy problem (spec, system, x0, T, bounds or option) an interop solver cannot take;
    names the argument and what would work."""


class TocError(HierstlError, LookupError):
    """A chapter is not in the table of contents, or ``_toc.yml`` cannot be read."""


class WorkBudgetError(HierstlError, RuntimeError):
    """An enumeration ran out of its work budget. The general tTLT construction raises it while
    counting the modes of pending obligations and turns it into :class:`TreeTooLargeError`
    naming the subformula; it does not reach a caller of the public API."""
