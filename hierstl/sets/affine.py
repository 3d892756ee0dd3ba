"""The affine model ``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x`` (Eqs. (1) and (3)).

One record of the structured dynamics, shared by the systems (:mod:`hierstl.systems`), the
controlled predecessor of the set layer (:class:`hierstl.sets.reach.Predecessor` holds it) and
the tTLT (:class:`hierstl.ttlt.model.BackwardModel` holds its affine part). ``p`` is an optional
nonlinearity with a compact set ``nonlinearity_bound`` that contains ``p(x)`` for every ``x``
(Section V: ``p(x) = 0.1 sin(x) ∈ [−0.1, 0.1]²``). It lives in the set layer so that the set
layer stays importable on its own.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._validation import as_matrix, as_vector, check_map_output, readonly
from hierstl.errors import ArgumentError, ArgumentTypeError

from .queries import as_set, check_compact_set

__all__ = ["AffineDynamics", "AffineRecordView", "BatchMap"]

BatchMap = Callable[..., np.ndarray]
SetLike = Any


@dataclass(frozen=True, eq=False, init=False)
class AffineDynamics:
    """``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x`` (the structured case of Eq. (1)/(3)).

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    E : (n, l) array, optional
        Disturbance matrix, default identity (``l = n``). Irrelevant for an abstract system.
    c : (n,) array, optional
        Constant drift, default 0.
    C : (n_y, n) array, optional
        Output matrix, default identity.
    nonlinearity : callable, optional
        Batched ``p(x)``: ``(…, n)`` → ``(…, n)``.
    nonlinearity_bound : Polytope or Ball, optional
        A compact set containing ``p(x)`` for every ``x`` (required with ``nonlinearity``). It is
        probed on seeded random states at construction (a sanity check, not a proof).

    Raises
    ------
    TypeError
        If a matrix is not numeric or ``nonlinearity`` is not callable.
    ValueError
        If shapes disagree, an entry is not finite, or the bound is missing, not compact or
        does not contain a probed value of ``p(x)``.

    Notes
    -----
    The defaults are resolved at construction: ``E``, ``c`` and ``C`` are always arrays.
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    c: np.ndarray
    C: np.ndarray
    nonlinearity: BatchMap | None
    nonlinearity_bound: SetLike | None

    def __init__(self, A: Any, B: Any, E: Any = None, c: Any = None, C: Any = None,
                 nonlinearity: BatchMap | None = None,
                 nonlinearity_bound: SetLike | None = None) -> None:
        object.__setattr__(self, "nonlinearity", nonlinearity)
        object.__setattr__(self, "nonlinearity_bound", nonlinearity_bound)
        self._resolve(A, B, E, c, C)

    def _resolve(self, A: Any, B: Any, E: Any, c: Any, C: Any) -> None:
        A = as_matrix(A, "argument A")
        n = A.shape[0]
        if A.shape != (n, n):
            raise ArgumentError(f"argument A: expected a square matrix, got shape {A.shape}")
        B = as_matrix(B, "argument B", rows=n)
        E = readonly(np.eye(n)) if E is None else as_matrix(E, "argument E", rows=n)
        c = (
            readonly(np.zeros(n))
            if c is None
            else as_vector(c, "argument c", n, repeat_scalar=True)
        )
        C = readonly(np.eye(n)) if C is None else as_matrix(C, "argument C", cols=n)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "C", C)
        if self.nonlinearity is not None:
            if not callable(self.nonlinearity):
                raise ArgumentTypeError("argument nonlinearity: expected a callable p(x)")
            if self.nonlinearity_bound is None:
                raise ArgumentError(
                    "argument nonlinearity_bound: required with a nonlinearity (a compact set "
                    "containing p(x) for all x)"
                )
            bound = as_set(self.nonlinearity_bound, "nonlinearity_bound")
            object.__setattr__(self, "nonlinearity_bound", bound)
            check_compact_set(bound, "nonlinearity_bound", n)
            rng = np.random.default_rng(0)
            probe = rng.standard_normal((256, n)) * np.array([1.0, 10.0, 100.0, 1000.0]).repeat(
                64
            )[:, None]
            out = check_map_output(self.nonlinearity(probe), "nonlinearity p(x)", probe.shape)
            inside = np.asarray(self.nonlinearity_bound.contains(out))
            if not np.all(inside):
                i = int(np.argmin(inside))
                raise ArgumentError(
                    f"argument nonlinearity_bound: p(x) = {out[i].tolist()} at probe x = "
                    f"{probe[i].tolist()} lies outside the bound"
                )
        elif self.nonlinearity_bound is not None:
            raise ArgumentError("argument nonlinearity_bound: given without a nonlinearity")

    def without_nonlinearity(self) -> AffineDynamics:
        """The affine part ``x⁺ = A x + B u + E w + c``, ``y = C x`` (this record if it has no
        ``p``).

        Returns
        -------
        AffineDynamics
        """
        if self.nonlinearity is None:
            return self
        return AffineDynamics(self.A, self.B, self.E, self.c, self.C)

    @property
    def n_x(self) -> int:
        """State dimension ``n``."""
        return self.A.shape[0]

    @property
    def n_u(self) -> int:
        """Input dimension ``m``."""
        return self.B.shape[1]

    @property
    def n_w(self) -> int:
        """Disturbance dimension ``l``."""
        return self.E.shape[1]

    @property
    def n_y(self) -> int:
        """Output dimension."""
        return self.C.shape[0]

    def p(self, x: np.ndarray) -> np.ndarray:
        """The nonlinearity ``p(x)`` (zeros if none), batched.

        Parameters
        ----------
        x : numpy.ndarray
            States ``(…, n)``.

        Returns
        -------
        numpy.ndarray
            ``p(x)``, shape ``(…, n)``.
        """
        if self.nonlinearity is None:
            return np.zeros_like(x)
        return np.asarray(self.nonlinearity(x), dtype=float)

    def step(self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """``A x + B u + E w + c + p(x)`` (batched; ``w = None`` means 0).

        Parameters
        ----------
        x, u : numpy.ndarray
            States ``(…, n)`` and inputs ``(…, m)``.
        w : numpy.ndarray, optional
            Disturbances ``(…, l)``.

        Returns
        -------
        numpy.ndarray
            The successor states.
        """
        out = x @ self.A.T + u @ self.B.T + self.c + self.p(x)
        if w is not None:
            out = out + w @ self.E.T
        return out

    def output(self, x: np.ndarray) -> np.ndarray:
        """``C x`` (batched).

        Parameters
        ----------
        x : numpy.ndarray
            States ``(…, n)``.

        Returns
        -------
        numpy.ndarray
            Outputs ``(…, n_y)``.
        """
        return x @ self.C.T


class AffineRecordView:
    """Read access to the :class:`AffineDynamics` record an object holds as ``dynamics``.

    :class:`hierstl.sets.Predecessor` and :class:`hierstl.ttlt.BackwardModel` hold the one record
    and read ``A, B, C, E, c`` and the dimensions from it through these properties (no copy).
    """

    dynamics: AffineDynamics

    @property
    def A(self) -> np.ndarray:
        """State matrix ``A`` of the record."""
        return self.dynamics.A

    @property
    def B(self) -> np.ndarray:
        """Input matrix ``B`` of the record."""
        return self.dynamics.B

    @property
    def C(self) -> np.ndarray:
        """Output matrix ``C`` of the record."""
        return self.dynamics.C

    @property
    def E(self) -> np.ndarray:
        """Disturbance matrix ``E`` of the record (identity unless given)."""
        return self.dynamics.E

    @property
    def c(self) -> np.ndarray:
        """Constant drift ``c`` of the record."""
        return self.dynamics.c

    @property
    def n_x(self) -> int:
        """State dimension."""
        return int(self.dynamics.A.shape[0])

    @property
    def n_u(self) -> int:
        """Input dimension."""
        return int(self.dynamics.B.shape[1])

    @property
    def n_y(self) -> int:
        """Output dimension."""
        return int(self.dynamics.C.shape[0])
