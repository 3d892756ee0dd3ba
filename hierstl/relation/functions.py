"""Class-K∞ functions and the norm-type simulation function of Definition 3.2.

:class:`LinearK` and :class:`KFunction` are the ``α̲, ᾱ, σ`` of Def. 3.2 (inequalities (5) and
(6)); :class:`NormSimulationFunction` is the candidate ``V(x, z) = ‖S (x − P z)‖``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._validation import as_batch, as_matrix, real_number

__all__ = [
    "KFunction",
    "KLike",
    "LinearK",
    "NormSimulationFunction",
    "as_kinf",
    "certificate_functions",
]


@dataclass(frozen=True)
class LinearK:
    """The class-K∞ function ``s ↦ slope·s`` (``slope > 0``); ``LinearK(1.0)`` is the identity.

    Parameters
    ----------
    slope : float
        ``> 0`` and finite.

    Raises
    ------
    TypeError
        If ``slope`` is not a number.
    ValueError
        If ``slope`` is not finite and positive.
    """

    slope: float

    def __post_init__(self) -> None:
        if not (math.isfinite(real_number(self.slope, "argument slope")) and self.slope > 0):
            raise ValueError(f"LinearK: slope must be finite and > 0, got {self.slope!r}")

    def __call__(self, s: Any) -> Any:
        return self.slope * np.asarray(s, dtype=float)


@dataclass(frozen=True)
class KFunction:
    """A general class-K∞ function given by a vectorized callable (checked on a grid).

    Parameters
    ----------
    fn : callable
        Vectorized ``s ↦ α(s)`` on arrays of ``s ≥ 0``.
    name : str
        Shown in error messages.
    """

    fn: Callable[[np.ndarray], np.ndarray]
    name: str = "α"

    def __call__(self, s: Any) -> Any:
        return np.asarray(self.fn(np.asarray(s, dtype=float)), dtype=float)


KLike = LinearK | KFunction | float | Callable


def as_kinf(obj: Any, name: str) -> LinearK | KFunction:
    """Convert a slope or callable into a K∞ function; clear error if it is not one.

    Parameters
    ----------
    obj : float, LinearK, KFunction or callable
        A positive slope (linear function) or a vectorized callable.
    name : str
        The argument name used in error messages.

    Returns
    -------
    LinearK or KFunction

    Raises
    ------
    TypeError
        If ``obj`` is neither a number nor callable.
    ValueError
        If the slope is not positive, or the callable is not vectorized or not of class K∞ (checked
        on a grid: ``f(0) = 0``, increasing).
    """
    if isinstance(obj, LinearK | KFunction):
        k = obj
    elif isinstance(obj, int | float) and not isinstance(obj, bool):
        if not (math.isfinite(obj) and obj > 0):
            raise ValueError(f"argument {name}: a linear K∞ function needs slope > 0, got {obj}")
        return LinearK(float(obj))
    elif callable(obj):
        k = KFunction(obj, name)
    else:
        raise TypeError(f"argument {name}: expected a slope or a K∞ callable, got {obj!r}")
    if isinstance(k, KFunction):
        s = np.concatenate([[0.0], np.logspace(-6, 6, 200)])
        try:
            vals = np.asarray(k(s), dtype=float)
        except Exception as exc:  # re-raised with the argument's name
            raise ValueError(f"argument {name}: evaluating the K∞ function failed: {exc}") from exc
        if vals.shape != s.shape or not np.all(np.isfinite(vals[:-20])):
            raise ValueError(f"argument {name}: must be vectorized, returning one value per input")
        if abs(vals[0]) > 1e-12 or np.any(np.diff(vals[np.isfinite(vals)]) <= 0):
            raise ValueError(f"argument {name}: not of class K∞ (needs f(0) = 0, increasing)")
    return k


def certificate_functions(alpha_lower: KLike, alpha_upper: KLike, sigma: KLike
                          ) -> tuple[LinearK | KFunction, LinearK | KFunction, LinearK | KFunction]:
    """``α̲, ᾱ, σ`` of Def. 3.2 as class-K∞ functions (:func:`as_kinf`, named as the arguments).

    Parameters
    ----------
    alpha_lower, alpha_upper, sigma : float, LinearK, KFunction or callable
        ``α̲, ᾱ, σ`` (a number is a slope).

    Returns
    -------
    tuple of LinearK or KFunction
        ``(α̲, ᾱ, σ)``.

    Raises
    ------
    TypeError, ValueError
        As :func:`as_kinf`, naming the argument.
    """
    return (as_kinf(alpha_lower, "alpha_lower"), as_kinf(alpha_upper, "alpha_upper"),
            as_kinf(sigma, "sigma"))


@dataclass(frozen=True, eq=False)
class NormSimulationFunction:
    """``V(x, z) = ‖S (x − P z)‖`` (Euclidean), a candidate for Def. 3.2.

    ``S = I, P = I`` is the paper's ``V(x, x′) = ‖x − x′‖``; ``S = M^{1/2}`` gives the weighted
    norm ``‖x − P z‖_M``.

    Parameters
    ----------
    S : (m, n_x) array
        Weight of the error.
    P : (n_x, n_z) array
        Embedding of the abstract state.

    Raises
    ------
    TypeError, ValueError
        If a matrix is not numeric, not finite or of mismatched shape.
    """

    S: np.ndarray
    P: np.ndarray

    def __post_init__(self) -> None:
        S = as_matrix(self.S, "argument S")
        P = as_matrix(self.P, "argument P", rows=S.shape[1])
        object.__setattr__(self, "S", S)
        object.__setattr__(self, "P", P)

    @classmethod
    def identity(cls, n: int) -> NormSimulationFunction:
        """``V(x, z) = ‖x − z‖`` on ``R^n``.

        Parameters
        ----------
        n : int
            The state dimension.

        Returns
        -------
        NormSimulationFunction
        """
        return cls(np.eye(n), np.eye(n))

    @classmethod
    def weighted(cls, M: Any, P: Any) -> NormSimulationFunction:
        """``V = ‖x − P z‖_M = sqrt((x − Pz)ᵀ M (x − Pz))`` for symmetric ``M ⪰ 0``.

        Parameters
        ----------
        M : (n_x, n_x) array
            Symmetric positive semidefinite weight.
        P : (n_x, n_z) array
            Embedding of the abstract state.

        Returns
        -------
        NormSimulationFunction
            With ``S = M^{1/2}``.

        Raises
        ------
        ValueError
            If ``M`` is not symmetric positive semidefinite.
        """
        M = as_matrix(M, "argument M")
        if not np.allclose(M, M.T, atol=1e-10):
            raise ValueError("argument M: must be symmetric")
        lam, U = np.linalg.eigh(M)
        if lam.min() < -1e-10:
            raise ValueError(f"argument M: must be positive semidefinite (eigenvalue {lam.min()})")
        return cls((U * np.sqrt(np.clip(lam, 0, None))) @ U.T, P)

    @property
    def n_x(self) -> int:
        return self.S.shape[1]

    @property
    def n_z(self) -> int:
        return self.P.shape[1]

    def __call__(self, x: Any, z: Any) -> np.ndarray:
        x = as_batch(x, "argument x", self.n_x)
        z = as_batch(z, "argument z", self.n_z)
        return np.linalg.norm((x - z @ self.P.T) @ self.S.T, axis=-1)
