"""stlpy's solver semantics shared by :class:`~hierstl.interop.stlpy.HierarchicalSolver` and
:class:`~hierstl.interop.stlpy.HighsMICPSolver` (every refusal names the argument and what would
work); see :mod:`hierstl.interop.stlpy`.

What both solvers do as stlpy 0.3.0's solvers do (``stlpy/solvers/*``), through these functions:

* bounds accumulate: a second ``AddControlBounds``/``AddStateBounds`` adds its constraints to the
  first ones (the intersection, :func:`intersect_bounds`); an empty intersection, or state bounds
  that exclude x0, are refused by name (stlpy's solvers would report "infeasible");
* constructor options of stlpy's other solvers (:data:`STLPY_OPTIONS`: ``M``, ``presolve``,
  ``robustness_cost``, ``k``, ``solver``, ``method``, ``verbose``) are taken by a solver's
  signature or refused with what to use instead (:func:`check_stlpy_options`);
* ``verbose`` defaults to True (stlpy's default); :func:`print_outcome` is the one summary line
  (status, seconds, robustness or the reason);
* no solution returns stlpy's ``(None, None, -inf, solve_time)`` (:func:`no_solution`);
* ``AddRobustnessConstraint(rho_min)`` takes a finite number (:func:`check_rho_min`);
* T shorter than the spec's horizon is refused naming both (:func:`check_spec_horizon`).
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

import numpy as np
from stlpy.STL import LinearPredicate, NonlinearPredicate, STLFormula, STLTree

from hierstl._validation import (
    as_float_array,
    as_matrix,
    as_vector,
    integer_at_least,
    number_at_least,
)
from hierstl.errors import StlpySolverError

from ._stlpy_formula import circle_of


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
    if not isinstance(spec, STLFormula):
        raise StlpySolverError(f"{who}: argument spec must be an stlpy STLFormula, got "
                               f"{type(spec).__name__}")
    if int(spec.d) != int(p):
        raise StlpySolverError(f"{who}: argument spec is over signals of dimension {spec.d}, the "
                               f"system's output y has p = {p}")
    stack = [spec]
    seen: set[int] = set()  # stlpy repeats one subformula object at every step of F/G
    while stack:
        f = stack.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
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


# ----------------------------------------------------------------------------------------------
# stlpy's solver semantics
# ----------------------------------------------------------------------------------------------
#: The constructor options of stlpy 0.3.0's solvers, each with the solver(s) that take it.
STLPY_OPTIONS: Mapping[str, str] = {
    "M": "the big-M constant of stlpy's GurobiMICPSolver, DrakeMICPSolver and DrakeSos1Solver",
    "robustness_cost": "the robustness-cost switch of stlpy's MICP solvers",
    "presolve": "the (Gurobi) presolve switch of stlpy's MICP solvers",
    "solver": "the back end of stlpy's DrakeMICPSolver/DrakeSos1Solver ('gurobi', 'mosek', "
              "'bnb')",
    "k": "the smoothing parameter of stlpy's DrakeSmoothSolver",
    "method": "the scipy.optimize.minimize method of stlpy's ScipyGradientSolver",
    "verbose": "the print switch of every stlpy solver",
}


def check_stlpy_options(options: Mapping[str, Any], who: str, instead: Mapping[str, str],
                        takes: Iterable[str] = ()) -> None:
    """Refuse the keyword arguments a solver's signature did not take.

    An option of another stlpy solver (:data:`STLPY_OPTIONS`) is refused saying whose option it
    is and what to use instead (``instead[name]``, or "drop it"); any other name is refused
    listing what the solver takes.

    Parameters
    ----------
    options : mapping
        The keyword arguments left over after the solver's own parameters.
    who : str
        The solver's name.
    instead : mapping of str to str
        For stlpy options this solver does not take: what to do instead.
    takes : iterable of str
        The solver's own keyword parameters (listed for an unknown name).

    Raises
    ------
    StlpySolverError
        For the first option in ``options`` (sorted by name).
    """
    for name in sorted(options):
        if name in STLPY_OPTIONS:
            raise StlpySolverError(
                f"{who}: option {name}={options[name]!r} is {STLPY_OPTIONS[name]}; {who} does "
                f"not take it: {instead.get(name, 'drop it')}")
        raise StlpySolverError(f"{who}: unknown option {name}={options[name]!r}; {who} takes "
                               f"{', '.join(sorted(takes)) or 'no options'}")


def intersect_bounds(previous: tuple[np.ndarray, np.ndarray] | None, lo: Any, hi: Any,
                     dim: int, what: str, who: str, x0: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The bounds after one more ``AddControlBounds``/``AddStateBounds`` call: stlpy's solvers
    add each call's constraints, so the bounds are the intersection of all calls.

    Parameters
    ----------
    previous : (lo, hi) or None
        The bounds of the earlier calls (None: none yet).
    lo, hi : Any
        This call's bounds, shape ``(dim,)`` (±inf allowed, NaN refused).
    dim : int
        Their dimension.
    what : str
        "u" or "x" (for the message).
    who : str
        The solver's name.
    x0 : numpy.ndarray, optional
        The initial state (state bounds only): it must lie within the intersection.

    Returns
    -------
    (lo, hi) : tuple of numpy.ndarray
        The intersection (new arrays).

    Raises
    ------
    StlpySolverError
        Bad shapes or NaN, lo > hi in this call, an empty intersection with the earlier calls
        (names the component and both intervals), bounds that exclude x0.
    """
    lo, hi = check_bounds(lo, hi, dim, what, who)
    if previous is not None:
        p_lo, p_hi = previous
        new_lo, new_hi = np.maximum(p_lo, lo), np.minimum(p_hi, hi)
        if np.any(new_lo > new_hi):
            i = int(np.argmax(new_lo > new_hi))
            name = "AddControlBounds" if what == "u" else "AddStateBounds"
            raise StlpySolverError(
                f"{who}.{name}: bounds accumulate (stlpy's solvers add every call's "
                f"constraints); {what}[{i}] in [{lo[i]:g}, {hi[i]:g}] and in the earlier "
                f"[{p_lo[i]:g}, {p_hi[i]:g}] leaves nothing")
        lo, hi = new_lo, new_hi
    return check_bounds(lo, hi, dim, what, who, x0=x0)


def check_rho_min(rho_min: Any, who: str) -> float:
    """``AddRobustnessConstraint``'s ``rho_min``: a finite number (NaN and ±inf refused).

    Parameters
    ----------
    rho_min : Any
        The required robustness.
    who : str
        The solver's name.

    Returns
    -------
    float
    """
    name = f"{who}.AddRobustnessConstraint: rho_min"
    if isinstance(rho_min, bool) or not isinstance(rho_min, int | float | np.integer |
                                                   np.floating):
        raise StlpySolverError(f"{name} must be a finite number, got {rho_min!r}")
    value = float(rho_min)
    if not math.isfinite(value):
        raise StlpySolverError(f"{name} must be a finite number, got {value!r} (rho >= inf "
                               "holds for no trajectory; NaN compares false with everything)")
    return value


def spec_horizon(spec: Any) -> int:
    """The steps an stlpy formula reads after its start: a predicate 0, a node the largest
    ``timestep + horizon`` over its subformulas (stlpy's robustness at step 0 reads y_0 …
    y_horizon).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        The formula (shared subformulas are visited once).

    Returns
    -------
    int
    """
    memo: dict[int, int] = {}

    def visit(f: Any) -> int:
        key = id(f)
        if key not in memo:
            last: dict[int, tuple[Any, int]] = {}  # each distinct subformula, its last step
            if isinstance(f, STLTree):
                for g, t in zip(f.subformula_list, f.timesteps, strict=True):
                    if id(g) not in last or t > last[id(g)][1]:
                        last[id(g)] = (g, t)
            memo[key] = max((int(t) + visit(g) for g, t in last.values()), default=0)
        return memo[key]

    return visit(spec)


def check_spec_horizon(spec: Any, T: int, who: str) -> None:
    """T must cover the spec: stlpy's robustness at step 0 reads y_0 … y_h, h =
    :func:`spec_horizon`, and the trajectory has y_0 … y_T.

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        The specification.
    T : int
        The horizon (steps).
    who : str
        The solver's name.

    Raises
    ------
    StlpySolverError
        T < h (names both).
    """
    h = spec_horizon(spec)
    if T < h:
        raise StlpySolverError(f"{who}: argument T = {T} is shorter than the spec's horizon of "
                               f"{h} steps (its robustness reads y_0 ... y_{h}); pass T >= {h}")


def no_solution(seconds: float) -> tuple[None, None, float, float]:
    """What stlpy's solvers' ``Solve()`` returns when they find no trajectory.

    Parameters
    ----------
    seconds : float
        The solve time.

    Returns
    -------
    (None, None, -inf, seconds)
    """
    return None, None, -math.inf, float(seconds)


def every_run_satisfies(n_runs: int) -> str:
    """``"the run satisfies"`` or ``"all 7 runs satisfy"``: the subject of a success message.

    Parameters
    ----------
    n_runs : int
        How many runs the message speaks of.

    Returns
    -------
    str
    """
    return "the run satisfies" if n_runs == 1 else f"all {n_runs} runs satisfy"


def print_outcome(who: str, status: str, seconds: float, rho: float, reason: str = "") -> None:
    """The one summary line of a verbose ``Solve()``: status, seconds, and stlpy's robustness
    of the returned trajectory or, without one, the reason.

    Parameters
    ----------
    who : str
        The solver's name.
    status : str
        The solver's status.
    seconds : float
        The solve time.
    rho : float
        stlpy's robustness of the trajectory (−inf: none).
    reason : str
        Why there is no trajectory (printed when ``rho`` is −inf), or a note.
    """
    head = f"{who}: {status} in {seconds:.3g} s"
    if math.isfinite(rho):
        print(f"{head}; robustness {rho:.6g}" + (f"; {reason}" if reason else ""))
    else:
        print(f"{head}; no trajectory" + (f": {reason}" if reason else ""))
