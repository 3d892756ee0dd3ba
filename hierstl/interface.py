"""Control interfaces ``u_v(v, x, z)`` (Eq. (4)) and the hierarchical closed loop.

* :class:`ControlInterface` wraps any batched callable ``u_v(v, x, z)`` and validates the shapes of
  what goes in and comes out.
* :class:`AffineInterface` is the structured family ``u = R v + Q z − K (x − P z)``; the relation
  checks of :mod:`hierstl.relation` are exact for it. :func:`paper_interface` is the paper's choice
  ``u = v − K (x − z)`` (Example 4.1 with ``K = 2.5``, Section V with ``K = [[2, .01], [.01, 2]]``).
* :func:`simulate_closed_loop` runs Σ′ under a given abstract input sequence and Σ under
  ``u_k = u_v(v_k, x_k, z_k)`` for many disturbance realizations at once (Algorithm 2, lines 3–5,
  with the abstract inputs given).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._html import html_table, html_title
from hierstl._validation import (
    as_batch,
    as_matrix,
    broadcast_batch,
    call_map,
    integer_at_least,
    readonly,
)
from hierstl.errors import ArgumentError, ArgumentTypeError
from hierstl.simulation import AbstractTrajectory, Trajectory, checked_input, initial_batch
from hierstl.systems import AbstractSystem, ConcreteSystem

__all__ = [
    "AffineInterface",
    "ClosedLoopTrajectory",
    "ControlInterface",
    "Interface",
    "check_interface_dims",
    "paper_interface",
    "simulate_closed_loop",
]


def _check_args(n_v: int, n_x: int, n_z: int, v: Any, x: Any,
                z: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, ...]]:
    v = as_batch(v, "argument v", n_v)
    x = as_batch(x, "argument x", n_x)
    z = as_batch(z, "argument z", n_z)
    return v, x, z, broadcast_batch("v, x, z", v, x, z)


@dataclass(frozen=True, eq=False)
class ControlInterface:
    """A control interface ``u_v : R^{n_v} × R^{n_x} × R^{n_z} → R^{n_u}`` (Eq. (4)).

    Parameters
    ----------
    fn : callable
        Batched ``fn(v, x, z)`` → ``u`` with shapes ``(…, n_v), (…, n_x), (…, n_z)`` →
        ``(…, n_u)``; leading axes broadcast.
    n_v, n_x, n_z, n_u : int
    name : str

    Raises
    ------
    TypeError
        If ``fn`` is not callable.
    ValueError
        If a dimension is not a positive integer.
    """

    fn: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    n_v: int
    n_x: int
    n_z: int
    n_u: int
    name: str = "u_v"

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ArgumentTypeError("argument fn: expected a callable u_v(v, x, z)")
        for nm in ("n_v", "n_x", "n_z", "n_u"):
            object.__setattr__(self, nm, integer_at_least(getattr(self, nm), f"argument {nm}", 1))

    def __call__(self, v: Any, x: Any, z: Any) -> np.ndarray:
        v, x, z, shape = _check_args(self.n_v, self.n_x, self.n_z, v, x, z)
        raw = call_map(self.fn, f"interface {self.name}", v, x, z)
        return checked_input(raw, f"interface {self.name}", (*shape, self.n_u),
                             hint=f" (batch {shape}, n_u = {self.n_u})")


@dataclass(frozen=True, eq=False)
class AffineInterface:
    """``u = R v + Q z − K (x − P z)`` (an affine instance of Eq. (4)).

    Parameters
    ----------
    R : (n_u, n_v) array
    Q : (n_u, n_z) array
    K : (n_u, n_x) array
        Error-feedback gain.
    P : (n_x, n_z) array
        Embedding of the abstract state into the concrete state space (``I`` for equal
        dimensions); the feedback acts on ``x − P z``.

    name : str
        Shown in error messages.

    Raises
    ------
    TypeError, ValueError
        If a matrix is not numeric, not finite or of mismatched shape.
    """

    R: np.ndarray
    Q: np.ndarray
    K: np.ndarray
    P: np.ndarray
    name: str = "u_v"

    def __post_init__(self) -> None:
        K = as_matrix(self.K, "argument K")
        n_u, n_x = K.shape
        P = as_matrix(self.P, "argument P", rows=n_x)
        n_z = P.shape[1]
        R = as_matrix(self.R, "argument R", rows=n_u)
        Q = as_matrix(self.Q, "argument Q", rows=n_u, cols=n_z)
        for nm, val in (("R", R), ("Q", Q), ("K", K), ("P", P)):
            object.__setattr__(self, nm, val)

    @property
    def n_u(self) -> int:
        return self.K.shape[0]

    @property
    def n_x(self) -> int:
        return self.K.shape[1]

    @property
    def n_z(self) -> int:
        return self.P.shape[1]

    @property
    def n_v(self) -> int:
        return self.R.shape[1]

    def __call__(self, v: Any, x: Any, z: Any) -> np.ndarray:
        v, x, z, _ = _check_args(self.n_v, self.n_x, self.n_z, v, x, z)
        return v @ self.R.T + z @ self.Q.T - (x - z @ self.P.T) @ self.K.T

    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """``(R, L)`` with ``u = R v + L [x; z]``, ``L = [−K, Q + K P]``.

        Returns
        -------
        R, L : numpy.ndarray
        """
        return self.R, np.hstack([-self.K, self.Q + self.K @ self.P])


#: Either kind of interface.
Interface = ControlInterface | AffineInterface


def paper_interface(K: Any, dim: int | None = None) -> AffineInterface:
    """The paper's interface ``u_v(v, x, z) = v − K (x − z)`` (``R = I``, ``Q = 0``, ``P = I``).

    Parameters
    ----------
    K : scalar or (n, n) array
        The gain; a scalar means ``K·I`` and then ``dim`` is required.
    dim : int, optional
        State dimension for a scalar gain.

    Returns
    -------
    AffineInterface

    Raises
    ------
    ValueError
        If a scalar gain comes without ``dim`` or the gain is not square.
    """
    Karr = np.asarray(K, dtype=float)
    if Karr.ndim == 0:
        if dim is None:
            raise ArgumentError("argument dim: required when K is a scalar (K·I of which size?)")
        Karr = float(Karr) * np.eye(integer_at_least(dim, "argument dim", 1))
    Km = as_matrix(Karr, "argument K")
    n = Km.shape[1]
    if Km.shape != (n, n):
        raise ArgumentError(
            f"argument K: u = v − K(x − z) needs a square gain (n_u = n_v = n_x = n_z), got "
            f"shape {Km.shape}"
        )
    return AffineInterface(R=np.eye(n), Q=np.zeros((n, n)), K=Km, P=np.eye(n), name="v − K(x − z)")


def check_interface_dims(
    interface: Interface, concrete: ConcreteSystem, abstract: AbstractSystem
) -> None:
    """Raise a clear error when the interface does not fit the pair (Σ, Σ′).

    Parameters
    ----------
    interface : ControlInterface or AffineInterface
        u_v.
    concrete : ConcreteSystem
        Σ.
    abstract : AbstractSystem
        Σ′.

    Raises
    ------
    TypeError
        If ``interface`` is no interface.
    ValueError
        If a dimension disagrees (named) or Σ and Σ′ have different output spaces.
    """
    if not isinstance(interface, ControlInterface | AffineInterface):
        raise ArgumentTypeError(
            f"argument interface: expected a ControlInterface or AffineInterface, got "
            f"{type(interface).__name__}"
        )
    want = {"n_v": abstract.n_v, "n_x": concrete.n_x, "n_z": abstract.n_z, "n_u": concrete.n_u}
    for nm, val in want.items():
        if getattr(interface, nm) != val:
            raise ArgumentError(
                f"argument interface: {nm} = {getattr(interface, nm)} but the system pair needs "
                f"{nm} = {val}"
            )
    if concrete.n_y != abstract.n_y:
        raise ArgumentError(
            f"arguments concrete/abstract: output dimensions differ ({concrete.n_y} vs "
            f"{abstract.n_y}); Σ and Σ′ must share the output space"
        )


@dataclass(frozen=True, eq=False)
class ClosedLoopTrajectory:
    """Σ′ and Σ run together: ``concrete`` and ``abstract`` trajectories and the output error
    ``‖y_k − q_k‖`` per run and step (``(R, T+1)``).

    Parameters
    ----------
    concrete : Trajectory
    abstract : AbstractTrajectory
    output_error : (R, T+1) array
    """

    concrete: Trajectory
    abstract: AbstractTrajectory
    output_error: np.ndarray

    @property
    def max_output_error(self) -> float:
        """``max ‖y_k − q_k‖`` over runs and steps."""
        return float(np.max(self.output_error))

    def _repr_html_(self) -> str:
        c, a = self.concrete, self.abstract
        rows = [("runs", c.n_runs), ("steps", c.n_steps),
                ("max ‖y_k − q_k‖", self.max_output_error),
                ("runs with u_k ∈ U for all k", f"{int(np.all(c.input_in_U, axis=1).sum())}/"
                                                f"{c.n_runs}"),
                ("runs with v_k ∈ U′ for all k", f"{int(np.all(a.input_in_V, axis=1).sum())}/"
                                                 f"{a.n_runs}")]
        return (html_title("Σ′ and Σ under u_v (closed loop)")
                + html_table(("quantity", "value"), rows))


def simulate_closed_loop(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    x0: Any,
    z0: Any,
    v: Any,
    disturbances: Any = "uniform",
    *,
    n_runs: int | None = None,
    seed: Any = None,
    on_input_violation: str = "raise",
) -> ClosedLoopTrajectory:
    """Run Σ′ with inputs ``v`` (an array ``(T, n_v)`` / ``(R, T, n_v)``, not a law) and Σ with
    ``u_k = u_v(v_k, x_k, z_k)``, for many disturbance realizations at once.

    Inputs outside ``U`` (or ``U′``) raise an error naming run and step unless
    ``on_input_violation="record"``.

    Parameters
    ----------
    concrete : ConcreteSystem
        Σ.
    abstract : AbstractSystem
        Σ′.
    interface : ControlInterface or AffineInterface
        u_v.
    x0, z0 : array_like
        Initial states, ``(n,)`` or ``(R, n)``.
    v : array_like
        Abstract inputs, ``(T, n_v)`` or ``(R, T, n_v)``.
    disturbances : str or array_like
        A model of :func:`~hierstl.simulation.sample_disturbances` or a sequence in ``W``.
    n_runs : int, optional
        Number of runs when nothing else fixes it.
    seed : int or Generator, optional
        Seed of the disturbance model.
    on_input_violation : {"raise", "record"}
        What to do with inputs outside ``U`` / ``U′``.

    Returns
    -------
    ClosedLoopTrajectory

    Raises
    ------
    TypeError
        If ``v`` is a callable.
    ValueError
        For bad shapes, or inputs outside ``U``/``U′`` with ``"raise"``.
    """
    check_interface_dims(interface, concrete, abstract)
    if callable(v):
        raise ArgumentTypeError(
            "argument v: give the abstract inputs as an array; for feedback laws on z run "
            "AbstractSystem.simulate first and pass its v"
        )
    v_arr = as_batch(v, "argument v", abstract.n_v)
    if v_arr.ndim not in (2, 3) or v_arr.shape[-2] == 0:
        raise ArgumentError(
            f"argument v: expected shape (T, {abstract.n_v}) or (runs, T, {abstract.n_v}) with "
            f"T >= 1 steps, got {v_arr.shape}"
        )
    n_steps = v_arr.shape[-2]
    runs = _number_of_runs(n_runs, x0, z0, v_arr, disturbances)
    z0b = initial_batch("z0", z0, abstract.n_z, runs)
    abs_traj = abstract.simulate(
        z0b, n_steps, v_arr, n_runs=runs, on_input_violation=on_input_violation
    )
    zs, vs = abs_traj.z, abs_traj.v

    def law(k: int, x: np.ndarray) -> np.ndarray:
        return interface(vs[:, k], x, zs[:, k])

    con = concrete.simulate(
        x0, n_steps, law, disturbances, n_runs=runs, seed=seed,
        on_input_violation=on_input_violation,
    )
    err = np.linalg.norm(con.y - abs_traj.q, axis=-1)
    return ClosedLoopTrajectory(concrete=con, abstract=abs_traj, output_error=readonly(err))


def _number_of_runs(n_runs: int | None, x0: Any, z0: Any, v: np.ndarray,
                    disturbances: Any) -> int:
    """The runs of :func:`simulate_closed_loop`: ``n_runs``, else the batch of the first
    batched argument (``x0``, ``z0``, ``v``, then the disturbances), else 1."""
    runs = n_runs
    if runs is None:
        for a, nd in ((x0, 2), (z0, 2), (v, 3)):
            if np.ndim(a) == nd:
                runs = int(np.shape(a)[0])
                break
        if runs is None and not isinstance(disturbances, str) and np.ndim(disturbances) == 3:
            runs = int(np.shape(disturbances)[0])
    return runs or 1
