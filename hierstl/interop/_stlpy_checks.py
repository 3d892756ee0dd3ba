"""Argument checks shared by the stlpy solvers (every refusal names the argument and what would
work); see :mod:`hierstl.interop.stlpy`."""

from __future__ import annotations

import contextlib
import functools
import io
from collections.abc import Iterator
from typing import Any

import numpy as np

from hierstl._validation import (
    as_float_array,
    as_matrix,
    as_vector,
    integer_at_least,
    number_at_least,
)
from hierstl.errors import StlpySolverError


@functools.lru_cache(maxsize=1)
def stlpy_solver_base() -> type:
    """stlpy's ``STLSolver`` (imported with stlpy's Drake/Gurobi warnings silenced).

    Returns
    -------
    type
        ``stlpy.solvers.base.STLSolver``.
    """
    with contextlib.redirect_stdout(io.StringIO()):
        from stlpy.solvers.base import STLSolver
    return STLSolver


@contextlib.contextmanager
def refused_as_solver_error(hint: str = "") -> Iterator[None]:
    """Re-raise a ``ValueError`` of :mod:`hierstl._validation` as :class:`StlpySolverError`, the
    library's wording kept and ``hint`` appended (a ``TypeError``, a value that is not a number,
    stays a ``TypeError``).

    Parameters
    ----------
    hint : str
        Appended to the message (``" (the number of steps)"``).

    Yields
    ------
    None
    """
    try:
        yield
    except StlpySolverError:
        raise
    except ValueError as exc:
        raise StlpySolverError(f"{exc}{hint}") from None


def check_horizon_and_x0(T: Any, x0: Any, n: int, who: str) -> tuple[int, np.ndarray]:
    """The problem's horizon ``T`` (an integer ≥ 1) and initial state ``x0`` (finite, shape
    ``(n,)``, or stlpy's ``(n, 1)`` column).

    Parameters
    ----------
    T : Any
        The horizon in steps.
    x0 : Any
        The initial state.
    n : int
        The system's state dimension.
    who : str
        The caller's name.

    Returns
    -------
    T : int
    x0 : numpy.ndarray
        Read-only, shape ``(n,)``.
    """
    with refused_as_solver_error(" (the number of steps)"):
        T = integer_at_least(T, f"{who}: argument T", 1)
    name = f"{who}: argument x0"
    x = as_float_array(x0, name)
    with refused_as_solver_error(f" (the system has n = {n} states; stlpy's ({n}, 1) column is "
                                 "taken too)"):
        return T, as_vector(x[:, 0] if x.shape == (n, 1) else x, name, n)


def check_spec_linear(spec: Any, p: int, who: str, allow_circles: bool = False) -> None:
    """The spec is an stlpy formula over R^p with linear predicates only (or stlpy's circle
    predicates, when ``allow_circles``).

    Parameters
    ----------
    spec : Any
        The specification.
    p : int
        The system's output dimension.
    who : str
        The caller's name.
    allow_circles : bool
        Accept stlpy's ``inside_circle_formula`` predicates and their negations.
    """
    from stlpy.STL import LinearPredicate, NonlinearPredicate, STLFormula, STLTree

    from ._stlpy_formula import circle_of

    if not isinstance(spec, STLFormula):
        raise StlpySolverError(f"{who}: argument spec must be an stlpy STLFormula, got "
                               f"{type(spec).__name__}")
    if int(spec.d) != int(p):
        raise StlpySolverError(f"{who}: argument spec is over signals of dimension {spec.d}, the "
                               f"system's output y has p = {p}")
    stack = [spec]
    while stack:
        f = stack.pop()
        if isinstance(f, NonlinearPredicate):
            if allow_circles and circle_of(f.g) is not None:
                continue
            raise StlpySolverError(
                f"{who}: argument spec has the non-linear predicate {f.name or f!s}; this "
                "solver needs linear predicates (LinearPredicate, e.g. inside_rectangle_formula"
                + (", or stlpy's inside_circle_formula)" if allow_circles else ")"))
        if isinstance(f, STLTree):
            stack.extend(f.subformula_list)
        elif not isinstance(f, LinearPredicate):
            raise StlpySolverError(f"{who}: argument spec contains {type(f).__name__}, not an "
                                   "stlpy formula node")


def check_bounds(lo: Any, hi: Any, dim: int, what: str, who: str,
                 x0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Finite-or-infinite bounds lo ≤ hi of shape (dim,); with ``x0``, x0 must lie within.

    Parameters
    ----------
    lo, hi : Any
        The bounds.
    dim : int
        Their dimension.
    what : str
        "u" or "x" (for the message).
    who : str
        The caller's name.
    x0 : numpy.ndarray, optional
        The initial state (state bounds only).

    Returns
    -------
    (lo, hi) : tuple of numpy.ndarray
    """
    name = "AddControlBounds" if what == "u" else "AddStateBounds"
    try:
        lo = np.asarray(lo, float).reshape(-1)
        hi = np.asarray(hi, float).reshape(-1)
    except (TypeError, ValueError):
        raise StlpySolverError(f"{who}.{name}: {what}_min and {what}_max must be arrays of "
                               f"shape ({dim},)") from None
    if lo.shape != (dim,) or hi.shape != (dim,) or np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise StlpySolverError(f"{who}.{name}: {what}_min and {what}_max must have shape "
                               f"({dim},) and no NaN, got {lo.shape} and {hi.shape}")
    if np.any(lo > hi):
        i = int(np.argmax(lo > hi))
        raise StlpySolverError(f"{who}.{name}: {what}_min[{i}] = {lo[i]:g} > {what}_max[{i}] = "
                               f"{hi[i]:g} (empty bounds)")
    if x0 is not None:
        out = (x0 < lo) | (x0 > hi)
        if np.any(out):
            i = int(np.argmax(out))
            raise StlpySolverError(
                f"{who}.{name}: the bounds exclude x0: x0[{i}] = {x0[i]:g} is outside "
                f"[{lo[i]:g}, {hi[i]:g}]; widen x_min/x_max or start inside them")
    return lo, hi


def check_psd(W: Any, dim: int, what: str, who: str) -> np.ndarray:
    """A finite symmetric positive semidefinite (dim, dim) weight of ``AddQuadraticCost``.

    Parameters
    ----------
    W : Any
        The weight matrix.
    dim : int
        Its dimension.
    what : str
        "Q" or "R".
    who : str
        The caller's name.

    Returns
    -------
    numpy.ndarray
        Read-only.
    """
    name = f"{who}.AddQuadraticCost: {what}"
    with refused_as_solver_error(" (a symmetric positive semidefinite weight)"):
        W = as_matrix(W, name, dim, dim)
    if not np.allclose(W, W.T):
        raise StlpySolverError(f"{name} must be symmetric, got {W.tolist()}")
    if np.linalg.eigvalsh(W).min() < -1e-10 * max(1.0, float(np.abs(W).max())):
        raise StlpySolverError(f"{name} must be positive semidefinite")
    return W


def check_number(value: Any, what: str, who: str, minimum: float = 0.0,
                 strict: bool = False) -> float:
    """:func:`hierstl._validation.number_at_least`, refused as :class:`StlpySolverError`.

    Parameters
    ----------
    value : Any
        The number.
    what : str
        Its argument name.
    who : str
        The caller's name.
    minimum : float
        Lower limit.
    strict : bool
        Whether the limit itself is excluded.

    Returns
    -------
    float
    """
    with refused_as_solver_error():
        return number_at_least(value, f"{who}: argument {what}", minimum, strict=strict)
