"""Argument checks shared by :mod:`hierstl.plotting` and :mod:`hierstl.recording` (private).

Each raises an error that names the argument, instead of a traceback from deep inside NumPy.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def _as_float_array(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a numeric array, got {type(value).__name__}") from exc
    return arr


def _check_finite(arr: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name}: non-finite value at index {index}")


def _number(value: Any, name: str) -> float:
    """``float(value)`` with an error naming the argument."""
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a number, got {value!r}") from exc


def _precision(eps: Any, name: str = "eps") -> float:
    """A finite precision ε > 0."""
    value = _number(eps, name)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: expected a positive precision, got {eps!r}")
    return value


def _output_dir(directory: str | Path, name: str = "directory") -> Path:
    """``directory`` as a Path, created if missing; clear error if a file stands there."""
    out = Path(directory)
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise NotADirectoryError(f"{name}: {str(parent)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _times(times: Any) -> np.ndarray:
    t = _as_float_array(times, "times")
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"times: expected shape (T,) with T >= 2, got {t.shape}")
    _check_finite(t, "times")
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise ValueError(f"times: not strictly increasing at step {k + 1} ({t[k]} -> {t[k + 1]})")
    return t
