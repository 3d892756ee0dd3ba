"""Concrete and abstract systems of the hierarchy (Eqs. (1) and (3) of Yu & Dimarogonas).

* :class:`ConcreteSystem` — Σ: ``x⁺ = f(x, u, w)``, ``y = h(x)``, ``u ∈ U``, ``w ∈ W`` (Eq. 1),
  sampled at ``τ_k`` (a period, ``τ_k = period·k``, or an explicit increasing array of times).
* :class:`AbstractSystem` — Σ′: ``z⁺ = g(z, v)``, ``q = κ(z)``, ``v ∈ U′`` (Eq. 3). Σ′ may have a
  different (lower) state dimension; only the output space ``R^{n_y}`` is shared.
* Either is built from the structured record :class:`~hierstl.sets.affine.AffineDynamics`
  (``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x``) by ``from_affine``; the relation checks of
  :mod:`hierstl.relation` are exact (or sound bounds) exactly when this structure is available.

All maps are *batched*: they act on arrays whose last axis is the state/input/disturbance and
whose leading axes are arbitrary. Simulation (:mod:`hierstl.simulation`) is vectorized over runs
(many disturbance realizations at once) and loops over time only.

The affine record, the trajectory types and disturbance models and the set queries these
systems use are imported from where they are defined (:mod:`hierstl.sets.affine`,
:mod:`hierstl.simulation`, :mod:`hierstl.sets.queries`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hierstl._validation import (
    as_batch,
    broadcast_batch,
    call_map,
    check_map_output,
    integer_at_least,
    readonly,
)
from hierstl.sets.affine import AffineDynamics, BatchMap
from hierstl.sets.queries import (
    SetLike,
    as_set,
    check_compact_set,
    set_max_norm,
)
from hierstl.simulation import (
    AbstractTrajectory,
    Trajectory,
    check_input_policy,
    initial_batch,
    input_provider,
    runs_of,
    sample_disturbances,
    simulate_steps,
    validate_disturbances,
)

__all__ = ["AbstractSystem", "ConcreteSystem"]


# ----------------------------------------------------------------------------------------------
# sampling times
# ----------------------------------------------------------------------------------------------


def _check_sampling(value: Any) -> float | np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        if not np.isfinite(a) or a <= 0:
            raise ValueError(f"argument sampling_period: expected a positive number, got {value!r}")
        return float(a)
    if a.ndim != 1 or a.size < 2 or a[0] != 0.0 or np.any(np.diff(a) <= 0) or not np.all(
        np.isfinite(a)
    ):
        raise ValueError(
            "argument sampling_period: a times array must be 1-D, start at τ_0 = 0 and be strictly "
            "increasing (τ(k) < τ(k+1))"
        )
    return readonly(a)


def _sampling_times(self: Any, n_steps: int) -> np.ndarray:
    """Sampling instants ``τ_0, …, τ_{n_steps}``.

    Parameters
    ----------
    n_steps : int
        Number of steps.

    Returns
    -------
    numpy.ndarray
        ``(n_steps + 1,)``.

    Raises
    ------
    ValueError
        If ``n_steps`` is not positive or exceeds an explicit times array.
    """
    n_steps = integer_at_least(n_steps, "argument n_steps", 1)
    sampling = self.sampling_period
    if isinstance(sampling, float):
        return sampling * np.arange(n_steps + 1, dtype=float)
    if n_steps + 1 > sampling.shape[0]:
        raise ValueError(
            f"times array has {sampling.shape[0]} samples, {n_steps + 1} needed for {n_steps} steps"
        )
    return np.array(sampling[: n_steps + 1])


def _probe_map(name: str, fn: BatchMap, args: tuple[np.ndarray, ...], out_dim: int) -> None:
    out = call_map(fn, name, *args)
    check_map_output(out, name, (*args[0].shape[:-1], out_dim), finite=False)


@dataclass(frozen=True, eq=False)
class ConcreteSystem:
    """Σ of Eq. (1): ``x_{k+1} = f(x_k, u_k, w_k)``, ``y_k = h(x_k)``, ``u ∈ U``, ``w ∈ W``.

    Parameters
    ----------
    f : callable
        Batched ``f(x, u, w)`` with shapes ``(…, n_x), (…, n_u), (…, n_w)`` → ``(…, n_x)``.
    h : callable
        Batched output map ``(…, n_x)`` → ``(…, n_y)``.
    U, W : Polytope or Ball
        Compact input and disturbance sets (checked).
    n_x, n_u, n_w, n_y : int
    sampling_period : float or array
        ``τ_k = sampling_period·k``, or an explicit strictly increasing times array with τ_0 = 0.
    affine : AffineDynamics, optional
        The structured form of ``f``, ``h`` (set by :meth:`from_affine`); enables exact checks.
    """

    f: BatchMap
    h: BatchMap
    U: SetLike
    W: SetLike
    n_x: int
    n_u: int
    n_w: int
    n_y: int
    sampling_period: float | np.ndarray = 1.0
    affine: AffineDynamics | None = field(default=None)

    def __post_init__(self) -> None:
        for nm in ("n_x", "n_u", "n_w", "n_y"):
            object.__setattr__(self, nm, integer_at_least(getattr(self, nm), f"argument {nm}", 1))
        if not callable(self.f) or not callable(self.h):
            raise TypeError("arguments f and h: expected batched callables")
        for nm, dim in (("U", self.n_u), ("W", self.n_w)):
            object.__setattr__(self, nm, as_set(getattr(self, nm), nm))
            check_compact_set(getattr(self, nm), nm, dim)
        object.__setattr__(self, "sampling_period", _check_sampling(self.sampling_period))
        if self.affine is not None:
            a = self.affine
            if (a.n_x, a.n_u, a.n_w, a.n_y) != (self.n_x, self.n_u, self.n_w, self.n_y):
                raise ValueError("argument affine: dimensions disagree with n_x, n_u, n_w, n_y")
        probe = (np.zeros((2, self.n_x)), np.zeros((2, self.n_u)), np.zeros((2, self.n_w)))
        _probe_map("f", self.f, probe, self.n_x)
        _probe_map("h", self.h, probe[:1], self.n_y)

    @classmethod
    def from_affine(
        cls, dyn: AffineDynamics, U: SetLike, W: SetLike, sampling_period: float | Any = 1.0
    ) -> ConcreteSystem:
        """Σ from :class:`AffineDynamics` (``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x``).

        Parameters
        ----------
        dyn : AffineDynamics
            The structured dynamics.
        U, W : Polytope or Ball
            Input and disturbance sets.
        sampling_period : float or array
            As for the constructor.

        Returns
        -------
        ConcreteSystem

        Raises
        ------
        TypeError
            If ``dyn`` is not an AffineDynamics.
        """
        if not isinstance(dyn, AffineDynamics):
            raise TypeError("argument dyn: expected an AffineDynamics")
        return cls(
            f=dyn.step, h=dyn.output, U=U, W=W, n_x=dyn.n_x, n_u=dyn.n_u, n_w=dyn.n_w,
            n_y=dyn.n_y, sampling_period=sampling_period, affine=dyn,
        )

    @property
    def w_bar(self) -> float:
        """Smallest ``w̄`` of Assumption 2.1: ``max_{w∈W} ‖w‖`` (Euclidean, exact).

        For a box ``[−a, a]^n`` this is the corner radius ``a√n`` (Section V: ``0.2√2``).
        """
        return set_max_norm(self.W)

    times = _sampling_times

    def step(self, x: Any, u: Any, w: Any) -> np.ndarray:
        """One batched step ``f(x, u, w)`` with validated shapes.

        Parameters
        ----------
        x, u, w : array_like
            ``(…, n_x)``, ``(…, n_u)``, ``(…, n_w)``; batch shapes broadcast.

        Returns
        -------
        numpy.ndarray
            ``(…, n_x)``.

        Raises
        ------
        ValueError
            For bad shapes or non-finite values (named), or a failing ``f``.
        """
        x = as_batch(x, "argument x", self.n_x)
        u = as_batch(u, "argument u", self.n_u)
        w = as_batch(w, "argument w", self.n_w)
        shape = broadcast_batch("x, u, w", x, u, w)
        return check_map_output(call_map(self.f, "f", x, u, w), "f", (*shape, self.n_x))

    def output(self, x: Any) -> np.ndarray:
        """Batched ``h(x)``.

        Parameters
        ----------
        x : array_like
            ``(…, n_x)``.

        Returns
        -------
        numpy.ndarray
            ``(…, n_y)``.

        Raises
        ------
        ValueError
            For a bad shape or a failing ``h``.
        """
        x = as_batch(x, "argument x", self.n_x)
        return check_map_output(call_map(self.h, "h", x), "h", (*x.shape[:-1], self.n_y))

    def simulate(
        self,
        x0: Any,
        n_steps: int,
        inputs: Any,
        disturbances: Any = "uniform",
        *,
        n_runs: int | None = None,
        seed: Any = None,
        on_input_violation: str = "raise",
    ) -> Trajectory:
        """Batched simulation of many disturbance realizations (vectorized over runs).

        Parameters
        ----------
        x0 : (n_x,) or (R, n_x)
        n_steps : int
        inputs : array (T, n_u) / (R, T, n_u), or callable ``law(k, x_k) -> (R, n_u)``
            Open-loop inputs or a closed-loop, batched per-step law.
        disturbances : {"uniform", "extreme", "zero"} or array (T, n_w) / (R, T, n_w)
            A disturbance model (see :func:`sample_disturbances`) or a user sequence, validated to
            lie in ``W`` (the error names run and step).
        n_runs : int, optional
            Number of runs when nothing else fixes it (default 1).
        seed : int or Generator, optional
            Seed of the disturbance model.
        on_input_violation : {"raise", "record"}
            What to do when some ``u_k ∉ U``: raise an error naming run and step, or record it in
            ``Trajectory.input_in_U``.

        Returns
        -------
        Trajectory

        Raises
        ------
        ValueError
            For bad shapes, a disturbance outside ``W`` or (policy ``"raise"``) an input
            outside ``U``.
        """
        n_steps = integer_at_least(n_steps, "argument n_steps", 1)
        check_input_policy(on_input_violation)
        runs = n_runs or runs_of(x0, inputs, disturbances, batched_ndim=(2, 3, 3)) or 1
        x = initial_batch("x0", x0, self.n_x, runs)
        if isinstance(disturbances, str):
            w = sample_disturbances(self.W, runs, n_steps, disturbances, seed)
        else:
            w = validate_disturbances(self.W, disturbances, runs, n_steps)
        provider = input_provider("inputs", inputs, self.n_u, runs, n_steps)
        xs, us, ok = simulate_steps(self.step, provider, x, n_steps, self.n_u, self.U,
                          ("input u", "U", on_input_violation), w)
        return Trajectory(
            times=self.times(n_steps), x=xs, y=self.output(xs), u=us,
            w=np.array(w[:, :n_steps]), input_in_U=ok,
        )


@dataclass(frozen=True, eq=False)
class AbstractSystem:
    """Σ′ of Eq. (3): ``z_{k+1} = g(z_k, v_k)``, ``q_k = κ(z_k)``, ``v ∈ U′`` (here ``V``).

    Parameters
    ----------
    g : callable
        Batched ``g(z, v)``: ``(…, n_z), (…, n_v)`` → ``(…, n_z)``.
    kappa : callable
        Batched output map ``(…, n_z)`` → ``(…, n_y)``.
    V : Polytope or Ball
        The abstract input set ``U′`` (compact, non-empty). Also available as :attr:`input_set`.
    n_z, n_v, n_y : int
    sampling_period : float or array
    affine : AffineDynamics, optional
        Structured form (``E``/``nonlinearity`` must be absent: Σ′ is deterministic).
    """

    g: BatchMap
    kappa: BatchMap
    V: SetLike
    n_z: int
    n_v: int
    n_y: int
    sampling_period: float | np.ndarray = 1.0
    affine: AffineDynamics | None = field(default=None)

    def __post_init__(self) -> None:
        for nm in ("n_z", "n_v", "n_y"):
            object.__setattr__(self, nm, integer_at_least(getattr(self, nm), f"argument {nm}", 1))
        if not callable(self.g) or not callable(self.kappa):
            raise TypeError("arguments g and kappa: expected batched callables")
        object.__setattr__(self, "V", as_set(self.V, "V (the abstract input set U')"))
        check_compact_set(self.V, "V (the abstract input set U')", self.n_v)
        object.__setattr__(self, "sampling_period", _check_sampling(self.sampling_period))
        if self.affine is not None:
            a = self.affine
            if (a.n_x, a.n_u, a.n_y) != (self.n_z, self.n_v, self.n_y):
                raise ValueError("argument affine: dimensions disagree with n_z, n_v, n_y")
            if a.nonlinearity is not None:
                raise ValueError("argument affine: an abstract system has no nonlinearity here")
        probe = (np.zeros((2, self.n_z)), np.zeros((2, self.n_v)))
        _probe_map("g", self.g, probe, self.n_z)
        _probe_map("kappa", self.kappa, probe[:1], self.n_y)

    @classmethod
    def from_affine(
        cls, dyn: AffineDynamics, V: SetLike, sampling_period: float | Any = 1.0
    ) -> AbstractSystem:
        """Σ′ from :class:`AffineDynamics` ``z⁺ = A z + B v + c``, ``q = C z`` (``E`` ignored).

        Parameters
        ----------
        dyn : AffineDynamics
            The structured dynamics (no nonlinearity).
        V : Polytope or Ball
            ``U′``.
        sampling_period : float or array
            As for the constructor.

        Returns
        -------
        AbstractSystem

        Raises
        ------
        TypeError
            If ``dyn`` is not an AffineDynamics.
        ValueError
            If it has a nonlinearity.
        """
        if not isinstance(dyn, AffineDynamics):
            raise TypeError("argument dyn: expected an AffineDynamics")
        if dyn.nonlinearity is not None:
            raise ValueError("argument dyn: the abstract system must be deterministic and affine")

        def g(z: np.ndarray, v: np.ndarray) -> np.ndarray:
            return dyn.step(z, v)

        return cls(
            g=g, kappa=dyn.output, V=V, n_z=dyn.n_x, n_v=dyn.n_u, n_y=dyn.n_y,
            sampling_period=sampling_period, affine=dyn,
        )

    @property
    def input_set(self) -> SetLike:
        """``U′`` (same object as :attr:`V`)."""
        return self.V

    times = _sampling_times

    def step(self, z: Any, v: Any) -> np.ndarray:
        """One batched step ``g(z, v)`` with validated shapes.

        Parameters
        ----------
        z, v : array_like
            ``(…, n_z)``, ``(…, n_v)``; batch shapes broadcast.

        Returns
        -------
        numpy.ndarray
            ``(…, n_z)``.

        Raises
        ------
        ValueError
            For bad shapes or a failing ``g``.
        """
        z = as_batch(z, "argument z", self.n_z)
        v = as_batch(v, "argument v", self.n_v)
        shape = broadcast_batch("z, v", z, v)
        return check_map_output(call_map(self.g, "g", z, v), "g", (*shape, self.n_z))

    def output(self, z: Any) -> np.ndarray:
        """Batched ``κ(z)``.

        Parameters
        ----------
        z : array_like
            ``(…, n_z)``.

        Returns
        -------
        numpy.ndarray
            ``(…, n_y)``.
        """
        z = as_batch(z, "argument z", self.n_z)
        return check_map_output(
            call_map(self.kappa, "kappa", z), "kappa", (*z.shape[:-1], self.n_y)
        )

    def simulate(
        self, z0: Any, n_steps: int, inputs: Any, *, n_runs: int | None = None,
        on_input_violation: str = "raise",
    ) -> AbstractTrajectory:
        """Batched deterministic simulation; ``inputs`` an array or a law ``law(k, z_k)``.

        Parameters
        ----------
        z0 : (n_z,) or (R, n_z) array
            Initial state(s).
        n_steps : int
            Horizon.
        inputs : array (T, n_v) / (R, T, n_v), or callable ``law(k, z_k)``
            Abstract inputs.
        n_runs : int, optional
            Number of runs when nothing else fixes it.
        on_input_violation : {"raise", "record"}
            What to do when some ``v_k ∉ U′``.

        Returns
        -------
        AbstractTrajectory

        Raises
        ------
        ValueError
            For bad shapes or (policy ``"raise"``) an input outside ``U′``.
        """
        n_steps = integer_at_least(n_steps, "argument n_steps", 1)
        check_input_policy(on_input_violation)
        runs = n_runs or runs_of(z0, inputs, batched_ndim=(2, 3)) or 1
        z = initial_batch("z0", z0, self.n_z, runs)
        provider = input_provider("inputs", inputs, self.n_v, runs, n_steps)
        zs, vs, ok = simulate_steps(self.step, provider, z, n_steps, self.n_v, self.V,
                          ("abstract input v", "U'", on_input_violation))
        return AbstractTrajectory(
            times=self.times(n_steps), z=zs, q=self.output(zs), v=vs, input_in_V=ok
        )
