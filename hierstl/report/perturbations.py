"""Perturbed signals and disturbance spreads: signals within ε of a signal (the STL chapter) and
the open-loop reach of the disturbance (Definition 4.2 read literally)."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np

from hierstl._validation import positive_precision

__all__ = ["open_loop_disturbance_spread", "perturbations_within"]


def perturbations_within(q: Any, eps: float, *, n: int = 2000, seed: int = 0) -> np.ndarray:
    """``n`` signals within ε of ``q`` at every sample; at each sample half of them (on
    average) lie exactly at distance ε, the others uniformly inside the ball.

    Parameters
    ----------
    q
        ``(T, d)`` signal.
    eps
        Radius ε > 0.
    n
        Number of signals.
    seed
        Seed of the random directions and radii.

    Returns
    -------
    numpy.ndarray
        ``(n, T, d)``.

    Raises
    ------
    ValueError
        If ``q`` is not two-dimensional or ``eps`` is not a finite positive precision
        (:func:`hierstl._validation.positive_precision`, as everywhere).
    """
    base = np.asarray(q, dtype=float)
    if base.ndim != 2:
        raise ValueError(f"q: expected shape (T, d), got {base.shape}")
    eps = positive_precision(eps)
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(n, *base.shape))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    on_sphere = rng.random((n, base.shape[0])) < 0.5
    radius = np.where(on_sphere, 1.0, rng.random((n, base.shape[0])) ** (1 / base.shape[1]))
    return base + eps * radius[..., None] * direction


def open_loop_disturbance_spread(gain: Fraction | float, w_bar: Fraction | float,
                                 steps: int) -> Fraction | float:
    """Radius of the disturbance's reach after ``steps`` open-loop steps of ``x⁺ = gain·x + u + w``.

    Read literally, Definition 4.2 asks for one input sequence that works for every disturbance
    sequence: then ``x_k`` lies in a ball of radius ``w̄ · Σ_{j<k} gain^j`` around the nominal
    state, whatever the inputs are.

    Parameters
    ----------
    gain : Fraction or float
        The scalar gain of the dynamics.
    w_bar : Fraction or float
        The disturbance bound w̄ (``|w| ≤ w̄``).
    steps : int
        Number of open-loop steps k (≥ 0).

    Returns
    -------
    Fraction or float
        ``w̄ · Σ_{j<k} gain^j`` (exact for :class:`~fractions.Fraction` arguments).

    Raises
    ------
    ValueError
        If ``steps`` is negative.
    """
    if steps < 0:
        raise ValueError(f"steps: expected >= 0, got {steps!r}")
    return w_bar * sum(gain**j for j in range(steps))
