"""Argument checks of the set layer (internal): arrays of numbers, shapes, finiteness, counts.

The set layer is the bottom of :mod:`hierstl` and stays importable on its own, so it keeps these
few checks here rather than sharing the upper layers' validation module. Every failure is a
``ValueError`` (``TypeError`` for a non-integer count) whose message names the argument.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["as_float_array", "check_count", "check_matrix", "check_vector", "points_arg",
           "readonly"]


def as_float_array(x: Any, what: str) -> np.ndarray:
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} must be an array of numbers ({exc})") from None
    return arr


def points_arg(x: Any, what: str) -> np.ndarray:
    if isinstance(x, np.ndarray) and x.dtype == np.float64:
        return x
    return as_float_array(x, what)


def readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.flags.writeable = False
    return a


def check_matrix(M: Any, what: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    M = as_float_array(M, what)
    if M.ndim != 2:
        raise ValueError(f"{what} must be a 2-D array, got shape {M.shape}")
    for k, (want, got) in enumerate(zip(shape, M.shape, strict=True)):
        if want is not None and want != got:
            raise ValueError(f"{what} has shape {M.shape}; axis {k} must have length {want}")
    if not np.all(np.isfinite(M)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(M))[0])
        raise ValueError(f"{what} has a non-finite entry at position {bad}")
    return M


def check_vector(v: Any, what: str, n: int) -> np.ndarray:
    v = as_float_array(v, what)
    if v.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{what} has a non-finite entry at index {int(np.argmin(np.isfinite(v)))}")
    return v


def check_count(value: Any, what: str) -> int:
    """A nonnegative integer count (``int`` or NumPy integer; ``bool`` and floats such as ``2.5``
    are refused rather than silently truncated)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{what} must be a nonnegative integer, got {value!r}")
    if value < 0:
        raise ValueError(f"{what} must be >= 0, got {int(value)}")
    return int(value)
