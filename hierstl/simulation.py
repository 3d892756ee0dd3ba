"""Batched simulation: disturbance models, trajectories and the one time loop.

Every simulation of the library — Σ and Σ′ under open-loop inputs or feedback laws
(:meth:`hierstl.systems.ConcreteSystem.simulate`), the pair under the interface
(:func:`hierstl.interface.simulate_closed_loop`) and the hierarchical closed loop of Algorithm 2
(:func:`hierstl.hierarchy.closed_loop`) — runs through :func:`simulate_steps`, vectorized over
runs and looping over time only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._validation import as_batch, call_map, integer_at_least, make_rng
from hierstl.errors import ArgumentError, ArgumentTypeError
from hierstl.sets.queries import SetLike, sample_set, set_contains, set_dimension

__all__ = [
    "DISTURBANCE_KINDS",
    "AbstractTrajectory",
    "Trajectory",
    "check_input_policy",
    "checked_input",
    "initial_batch",
    "input_provider",
    "runs_of",
    "sample_disturbances",
    "simulate_steps",
    "validate_disturbances",
]

#: Disturbance models understood by :func:`sample_disturbances`.
DISTURBANCE_KINDS = ("uniform", "extreme", "zero")


def sample_disturbances(
    W: SetLike, n_runs: int, n_steps: int, kind: str = "uniform", seed: Any = None
) -> np.ndarray:
    """Seeded disturbance realizations, shape ``(n_runs, n_steps, n_w)``.

    Parameters
    ----------
    W : Polytope or Ball
        The disturbance set of Eq. (1).
    n_runs, n_steps : int
        Number of realizations and their length.
    kind : {"uniform", "extreme", "zero"}
        Uniform in ``W``; i.i.d. random extreme points (vertices; points on the sphere of a ball);
        or ``w = 0`` (which must lie in ``W``).
    seed : int, numpy Generator or None
        Passed to :func:`numpy.random.default_rng`.

    Returns
    -------
    numpy.ndarray
        ``(n_runs, n_steps, n_w)``.

    Raises
    ------
    ValueError
        For a bad count, an unknown model, ``w = 0 ∉ W`` with ``"zero"``, or a bad seed.
    """
    n_runs = integer_at_least(n_runs, "argument n_runs", 1)
    n_steps = integer_at_least(n_steps, "argument n_steps", 1)
    dim = set_dimension(W, "W")
    if kind == "zero":
        if not bool(set_contains(W, np.zeros(dim))):
            raise ArgumentError("disturbance model 'zero': w = 0 is not in W")
        return np.zeros((n_runs, n_steps, dim))
    if kind not in DISTURBANCE_KINDS:
        raise ArgumentError(f"argument kind: expected one of {DISTURBANCE_KINDS}, got {kind!r}")
    return sample_set(W, n_runs * n_steps, make_rng(seed), kind).reshape(n_runs, n_steps, dim)


def validate_disturbances(
    W: SetLike, w: Any, n_runs: int | None = None, n_steps: int | None = None,
    tol: float | None = None,
) -> np.ndarray:
    """Check a user disturbance sequence lies in ``W``; return it as ``(runs, steps, n_w)``.

    A 2-D array ``(steps, n_w)`` is broadcast to every run. The error for a point outside ``W``
    names the run and the time step.

    Parameters
    ----------
    W : Polytope or Ball
        The disturbance set.
    w : array_like
        ``(steps, n_w)`` or ``(runs, steps, n_w)``.
    n_runs, n_steps : int, optional
        Required numbers of runs and (at least) steps.
    tol : float, optional
        Membership tolerance (default: the set layer's policy).

    Returns
    -------
    numpy.ndarray
        ``(runs, steps, n_w)``.

    Raises
    ------
    ValueError
        For a bad shape or a point outside ``W`` (run and step named).
    """
    dim = set_dimension(W, "W")
    a = as_batch(w, "argument disturbances", dim)
    if a.ndim == 2:
        a = np.broadcast_to(a, (n_runs or 1, *a.shape))
    if a.ndim != 3:
        raise ArgumentError(
            f"argument disturbances: expected shape (steps, {dim}) or (runs, steps, {dim}), "
            f"got {a.shape}"
        )
    if n_steps is not None and a.shape[1] < n_steps:
        raise ArgumentError(
            f"argument disturbances: {a.shape[1]} steps supplied, {n_steps} needed"
        )
    if n_runs is not None and a.shape[0] != n_runs:
        raise ArgumentError(f"argument disturbances: {a.shape[0]} runs supplied, {n_runs} needed")
    inside = set_contains(W, a, tol)
    if not np.all(inside):
        r, k = (int(i) for i in np.argwhere(~inside)[0])
        raise ArgumentError(
            f"argument disturbances: w at run {r}, step {k} = {a[r, k].tolist()} is not in W"
        )
    return a




@dataclass(frozen=True, eq=False)
class Trajectory:
    """Batched trajectories of Σ: ``x (R, T+1, n_x)``, ``y (R, T+1, n_y)``, ``u (R, T, n_u)``,
    ``w (R, T, n_w)`` at ``times (T+1,)``; ``input_in_U (R, T)`` records ``u_k ∈ U``.

    Parameters
    ----------
    times : (T+1,) array
    x : (R, T+1, n_x) array
    y : (R, T+1, n_y) array
    u : (R, T, n_u) array
    w : (R, T, n_w) array
    input_in_U : (R, T) bool array
    """

    times: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    w: np.ndarray
    input_in_U: np.ndarray

    @property
    def n_runs(self) -> int:
        return self.x.shape[0]

    @property
    def n_steps(self) -> int:
        return self.u.shape[1]


@dataclass(frozen=True, eq=False)
class AbstractTrajectory:
    """Batched trajectories of Σ′: ``z (R, T+1, n_z)``, ``q (R, T+1, n_y)``, ``v (R, T, n_v)``.

    Parameters
    ----------
    times : (T+1,) array
    z : (R, T+1, n_z) array
    q : (R, T+1, n_y) array
    v : (R, T, n_v) array
    input_in_V : (R, T) bool array
        ``v_k ∈ U′``.
    """

    times: np.ndarray
    z: np.ndarray
    q: np.ndarray
    v: np.ndarray
    input_in_V: np.ndarray

    @property
    def n_runs(self) -> int:
        return self.z.shape[0]

    @property
    def n_steps(self) -> int:
        return self.v.shape[1]


def initial_batch(name: str, x0: Any, dim: int, n_runs: int | None) -> np.ndarray:
    """Initial states as a ``(runs, dim)`` batch (a single state is repeated).

    Parameters
    ----------
    name : str
        The argument name used in error messages.
    x0 : array_like
        ``(dim,)`` or ``(runs, dim)``.
    dim : int
        State dimension.
    n_runs : int or None
        Required number of runs.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        For a bad shape or a run count that disagrees with ``n_runs``.
    """
    x0 = as_batch(x0, f"argument {name}", dim)
    if x0.ndim == 1:
        x0 = np.broadcast_to(x0, (n_runs or 1, dim))
    if x0.ndim != 2:
        raise ArgumentError(
            f"argument {name}: expected shape ({dim},) or (runs, {dim}), got {x0.shape}"
        )
    if n_runs is not None and x0.shape[0] != n_runs:
        raise ArgumentError(f"argument {name}: {x0.shape[0]} runs given, n_runs = {n_runs}")
    return np.array(x0)


def checked_input(raw: Any, who: str, shape: tuple[int, ...], *, where: str = "",
                  hint: str = "", shared: bool = False) -> np.ndarray:
    """What a user's input map (an interface ``u_v``, an input law) returned, as a finite float
    array of ``shape``; the errors name the map, where it was called and what was expected.

    Parameters
    ----------
    raw : object
        The map's value.
    who : str
        The map, as error messages name it (``"input law"``, ``"interface u_v"``).
    shape : tuple of int
        The expected shape ``(*batch, dim)``.
    where : str
        Appended to the map's name in messages (e.g. ``" at step 3"``).
    hint : str
        Appended to a shape error (e.g. how the expected shape comes about).
    shared : bool
        Accept one input ``(dim,)`` for the whole batch (broadcast, read-only).

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    TypeError
        If the value is not numeric.
    ValueError
        If its shape is wrong or a value is not finite.
    """
    try:
        out = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(
            f"{who} returned {type(raw).__name__}{where}, not a numeric array"
        ) from exc
    if shared and out.shape == shape[-1:]:
        out = np.broadcast_to(out, shape)
    if out.shape != shape:
        raise ArgumentError(f"{who} returned shape {out.shape}{where}, expected {shape}{hint}")
    if not np.all(np.isfinite(out)):
        raise ArgumentError(f"{who} returned a non-finite input{where}")
    return out


def input_provider(
    name: str, inputs: Any, dim: int, n_runs: int, n_steps: int
) -> Callable[[int, np.ndarray], np.ndarray]:
    """Turn an input array or a law ``law(k, state)`` into a per-step batched provider.

    Turn an input array or a law ``law(k, state)`` into a per-step batched provider.

    Parameters
    ----------
    name : str
        The argument name used in error messages.
    inputs : array_like or callable
        ``(T, dim)`` / ``(R, T, dim)`` inputs, or a law returning ``(R, dim)`` (or ``(dim,)``).
    dim : int
        Input dimension.
    n_runs, n_steps : int
        Batch size and horizon.

    Returns
    -------
    callable
        ``provider(k, state) -> (R, dim)``; a law's output is checked each step (shape, finite).

    Raises
    ------
    ValueError
        For a bad input array shape.
    """
    if callable(inputs):
        def law(k: int, s: np.ndarray) -> np.ndarray:
            raw = call_map(lambda st: inputs(k, st), f"input law (step {k})", s)
            return checked_input(raw, "input law", (n_runs, dim), where=f" at step {k}",
                                 shared=True)

        return law
    a = as_batch(inputs, f"argument {name}", dim)
    if a.ndim == 2:
        a = np.broadcast_to(a, (n_runs, *a.shape))
    if a.ndim != 3 or a.shape[0] != n_runs or a.shape[1] < n_steps:
        raise ArgumentError(
            f"argument {name}: expected shape ({n_steps}, {dim}) or ({n_runs}, {n_steps}, {dim}), "
            f"got {np.shape(inputs)}"
        )
    return lambda k, s: a[:, k]


def runs_of(*arrays: Any, batched_ndim: tuple[int, ...]) -> int | None:
    """The number of runs fixed by the first batched argument (None if none is batched).

    Parameters
    ----------
    *arrays : array_like, callable, str or None
        Arguments; callables, strings and None fix nothing.
    batched_ndim : tuple of int
        The number of dimensions of each argument when batched.

    Returns
    -------
    int or None
    """
    for a, nd in zip(arrays, batched_ndim, strict=True):
        if a is None or callable(a) or isinstance(a, str):
            continue
        s = np.shape(a)
        if len(s) == nd:
            return int(s[0])
    return None


def check_input_policy(on_input_violation: str) -> None:
    """Check the ``on_input_violation`` argument.

    Parameters
    ----------
    on_input_violation : str
        ``"raise"`` or ``"record"``.

    Raises
    ------
    ValueError
        For any other value.
    """
    if on_input_violation not in ("raise", "record"):
        raise ArgumentError(
            f"argument on_input_violation: expected 'raise' or 'record', got {on_input_violation!r}"
        )


def simulate_steps(
    step: Callable[..., np.ndarray],
    provider: Callable[[int, np.ndarray], np.ndarray],
    s0: np.ndarray,
    n_steps: int,
    n_in: int,
    input_set: SetLike,
    violation: tuple[str, str, str],
    w: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The time loop shared by both systems (vectorized over runs): states ``(R, T+1, n)``,
    inputs ``(R, T, n_in)`` and ``input ∈ set`` flags ``(R, T)``.

    ``violation = (what, set_name, policy)``: with policy ``"raise"`` an input outside the set
    raises naming run and step; ``w`` (``(R, T, n_w)``) is passed to ``step`` when given.

    Parameters
    ----------
    step : callable
        ``step(s, u)`` or ``step(s, u, w)`` → next states (batched).
    provider : callable
        ``provider(k, s_k) -> (R, n_in)`` (see :func:`input_provider`).
    s0 : (R, n) array
        Initial states.
    n_steps : int
        Horizon ``T``.
    n_in : int
        Input dimension.
    input_set : Polytope or Ball
        The set inputs are checked against.
    violation : tuple of str
        ``(what, set_name, policy)``.
    w : (R, T, n_w) array, optional
        Disturbances.

    Returns
    -------
    states : (R, T+1, n) array
    inputs : (R, T, n_in) array
    in_set : (R, T) bool array

    Raises
    ------
    ValueError
        With policy ``"raise"``, for an input outside the set (run and step named); for a failing
        map (the step named).
    """
    what, set_name, policy = violation
    runs = s0.shape[0]
    states = np.empty((runs, n_steps + 1, s0.shape[1]))
    inputs = np.empty((runs, n_steps, n_in))
    ok = np.empty((runs, n_steps), dtype=bool)
    states[:, 0] = s0
    for k in range(n_steps):
        u = provider(k, states[:, k])
        ok[:, k] = set_contains(input_set, u)
        if policy == "raise" and not np.all(ok[:, k]):
            r = int(np.argmin(ok[:, k]))
            raise ArgumentError(
                f"{what} at run {r}, step {k} = {u[r].tolist()} is not in {set_name} "
                "(pass on_input_violation='record' to keep simulating and record it)"
            )
        inputs[:, k] = u
        args = (states[:, k], u) if w is None else (states[:, k], u, w[:, k])
        states[:, k + 1] = step_at(k, step, *args)
    return states, inputs, ok



def step_at(k: int, step: Callable[..., np.ndarray], *args: np.ndarray) -> np.ndarray:
    """One simulation step; a map failure names the time step.

    One simulation step; a map failure names the time step.

    Parameters
    ----------
    k : int
        The step.
    step : callable
        The step map.
    *args : numpy.ndarray
        Its arguments.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        If the map raised ValueError (re-raised naming step ``k``).
    """
    try:
        return step(*args)
    except ValueError as exc:
        raise ArgumentError(f"simulation step {k}: {exc}") from exc
