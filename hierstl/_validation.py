"""Argument checks shared by the layers of hierstl: arrays, counts, precisions and user maps.

Every check raises an error that names the argument (``argument A: expected 3 rows, got
shape (2, 2)``), never a message from deep inside NumPy. This module imports nothing else of
hierstl (NumPy only), so it sits in the bottom layer below :mod:`hierstl.sets`, which uses it
for its own array checks; the checks of *set* arguments are in :mod:`hierstl.sets.queries`.

Conventions
-----------
* A check of one value takes ``(value, name, …)`` — the value first, the argument's name
  second (as :func:`positive_precision` ``(eps, name="eps")``, the one ε check of the library);
  the older ``as_matrix`` / ``as_vector`` / ``real_number`` / ``positive_int`` / ``as_batch``
  family and the map helpers take the name first, and keep it (their callers span the layers).
* One exception type per kind of mistake: not a number / not an array of numbers →
  ``TypeError``; wrong shape, non-finite entry, value out of range, or a count that is not a
  nonnegative integer (a ``bool``, ``2.5``) → ``ValueError``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = [
    "check_count",
    "check_finite",
    "check_matrix",
    "check_vector",
    "float_points",
    "same_dimension",
    "output_directory",
    "positive_precision",
    "sample_times",
    "as_batch",
    "as_float_array",
    "as_matrix",
    "as_vector",
    "broadcast_batch",
    "call_map",
    "check_map_output",
    "make_rng",
    "positive_int",
    "readonly",
    "real_number",
]


# ----------------------------------------------------------------------------------------------
# arrays
# ----------------------------------------------------------------------------------------------


def readonly(a: Any, copy: bool = True) -> np.ndarray:
    """A read-only contiguous float array of ``a``.

    Parameters
    ----------
    a : array_like
        The values.
    copy : bool
        ``True`` (default): always a new array, the caller's is left writeable. ``False``: a
        float contiguous array is frozen in place (for arrays the caller owns and hands over).

    Returns
    -------
    numpy.ndarray
        A float array with ``writeable = False``.
    """
    a = np.array(a, dtype=float, copy=True) if copy else np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def as_float_array(value: Any, name: str) -> np.ndarray:
    """``numpy.asarray(value, dtype=float)`` with an error naming the argument.

    Parameters
    ----------
    value : array_like
        The values.
    name : str
        The argument name used in the error message.

    Returns
    -------
    numpy.ndarray
        The values as floats (no copy when already a float array).

    Raises
    ------
    TypeError
        If ``value`` is not an array of numbers.
    """
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name}: expected a numeric array (an array of numbers), got "
            f"{type(value).__name__} ({exc})"
        ) from None


def float_points(value: Any, name: str) -> np.ndarray:
    """Points as a float array; a ``float64`` array is returned as is (the hot path).

    Parameters
    ----------
    value : array_like
        The points.
    name : str
        The argument name used in the error message.

    Returns
    -------
    numpy.ndarray
        The points as floats.

    Raises
    ------
    TypeError
        If ``value`` is not an array of numbers.
    """
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        return value
    return as_float_array(value, name)


def check_matrix(value: Any, name: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    """A finite 2-D float array whose axes have the given lengths (``None``: any).

    Parameters
    ----------
    value : array_like
        The matrix.
    name : str
        The argument name used in error messages.
    shape : tuple of (int or None)
        Required lengths of the two axes.

    Returns
    -------
    numpy.ndarray
        The matrix as floats.

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        If it is not 2-D, an axis has the wrong length, or an entry is not finite.
    """
    M = as_float_array(value, name)
    if M.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array, got shape {M.shape}")
    for k, (want, got) in enumerate(zip(shape, M.shape, strict=True)):
        if want is not None and want != got:
            raise ValueError(f"{name} has shape {M.shape}; axis {k} must have length {want}")
    if not np.all(np.isfinite(M)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(M))[0])
        raise ValueError(f"{name} has a non-finite entry at position {bad}")
    return M


def check_vector(value: Any, name: str, n: int) -> np.ndarray:
    """A finite float vector of shape ``(n,)``.

    Parameters
    ----------
    value : array_like
        The vector.
    name : str
        The argument name used in error messages.
    n : int
        Required length.

    Returns
    -------
    numpy.ndarray
        The vector as floats.

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        If the shape is not ``(n,)`` or an entry is not finite.
    """
    v = as_float_array(value, name)
    if v.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} has a non-finite entry at index {int(np.argmin(np.isfinite(v)))}")
    return v


def _is_integer(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer)


def check_count(value: Any, name: str) -> int:
    """A nonnegative integer count (``int`` or NumPy integer).

    ``bool`` and floats such as ``2.5`` are refused rather than silently truncated.

    Parameters
    ----------
    value : object
        The count.
    name : str
        The argument name used in the error message.

    Returns
    -------
    int
        The count.

    Raises
    ------
    ValueError
        If ``value`` is not an integer ``≥ 0``.
    """
    if not _is_integer(value) or value < 0:
        raise ValueError(f"{name} must be a nonnegative integer, got {value!r}")
    return int(value)


def same_dimension(what: str, dim: int, other: Any) -> None:
    """Refuse an operand whose ``dim`` differs from ``dim``.

    Parameters
    ----------
    what : str
        The operation, used in the error message.
    dim : int
        The dimension required.
    other : object
        The operand (anything with a ``dim`` attribute).

    Raises
    ------
    ValueError
        If ``other.dim != dim`` (or ``other`` has no ``dim``).
    """
    if getattr(other, "dim", None) != dim:
        raise ValueError(f"{what}: dimension mismatch, {dim} vs {getattr(other, 'dim', other)!r}")


def real_number(name: str, value: Any) -> float:
    """``float(value)`` with an error naming the argument (booleans are refused).

    Parameters
    ----------
    name : str
        The argument name used in the error message.
    value : object
        The number.

    Returns
    -------
    float
        The value.

    Raises
    ------
    TypeError
        If ``value`` is a boolean or not a number.
    """
    if isinstance(value, bool):
        raise TypeError(f"argument {name}: expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a number, got {value!r}") from exc


def as_matrix(
    name: str, value: Any, rows: int | None = None, cols: int | None = None
) -> np.ndarray:
    """A finite, read-only 2-D float matrix of the expected shape.

    A scalar is read as ``value·I`` when ``rows == cols`` is given; a vector as a column when
    ``cols == 1``.

    Parameters
    ----------
    name : str
        The argument name used in error messages.
    value : array_like
        The matrix.
    rows, cols : int, optional
        Required numbers of rows and columns.

    Returns
    -------
    numpy.ndarray
        A read-only copy.

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        If the shape is wrong or an entry is NaN or infinite.
    """
    try:
        m = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a numeric matrix, got {value!r}") from exc
    if m.ndim == 0 and rows is not None and cols is not None and rows == cols:
        m = float(m) * np.eye(rows)
    if m.ndim == 1 and cols == 1:
        m = m[:, None]
    if m.ndim != 2:
        raise ValueError(f"argument {name}: expected a 2-D matrix, got shape {m.shape}")
    if rows is not None and m.shape[0] != rows:
        raise ValueError(f"argument {name}: expected {rows} rows, got shape {m.shape}")
    if cols is not None and m.shape[1] != cols:
        raise ValueError(f"argument {name}: expected {cols} columns, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"argument {name}: contains NaN or infinite entries")
    return readonly(m)


def as_vector(name: str, value: Any, dim: int | None = None) -> np.ndarray:
    """A finite, read-only 1-D float vector (a scalar is repeated ``dim`` times).

    Parameters
    ----------
    name : str
        The argument name used in error messages.
    value : array_like
        The vector.
    dim : int, optional
        Required length.

    Returns
    -------
    numpy.ndarray
        A read-only copy.

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        If the shape is wrong or an entry is NaN or infinite.
    """
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a numeric vector, got {value!r}") from exc
    if v.ndim == 0 and dim is not None:
        v = np.full(dim, float(v))
    if v.ndim != 1:
        raise ValueError(f"argument {name}: expected a 1-D vector, got shape {v.shape}")
    if dim is not None and v.shape[0] != dim:
        raise ValueError(f"argument {name}: expected length {dim}, got {v.shape[0]}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"argument {name}: contains NaN or infinite entries")
    return readonly(v)


def positive_int(name: str, value: Any) -> int:
    """A positive integer (``bool`` refused).

    Parameters
    ----------
    name : str
        The argument name used in the error message.
    value : object
        The number.

    Returns
    -------
    int
        The value.

    Raises
    ------
    ValueError
        If ``value`` is not an integer ``≥ 1``.
    """
    if not _is_integer(value) or value < 1:
        raise ValueError(f"argument {name}: expected a positive integer, got {value!r}")
    return int(value)


def as_batch(name: str, value: Any, dim: int) -> np.ndarray:
    """A finite batched float array whose last axis has length ``dim``.

    Parameters
    ----------
    name : str
        The argument name used in error messages.
    value : array_like
        Shape ``(…, dim)``.
    dim : int
        Length of the last axis.

    Returns
    -------
    numpy.ndarray
        The values (no copy when already a float array).

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        If the last axis has the wrong length or an entry is not finite (the index is named).
    """
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a numeric array, got {type(value)}") from exc
    if a.ndim == 0 or a.shape[-1] != dim:
        raise ValueError(
            f"argument {name}: expected last axis of length {dim}, got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"argument {name}: non-finite entry at index {tuple(int(i) for i in bad)}")
    return a


def broadcast_batch(names: str, *arrays: np.ndarray) -> tuple[int, ...]:
    """Common batch shape of ``arrays`` (last axis excluded).

    Parameters
    ----------
    names : str
        The argument names used in the error message (``"x, u, w"``).
    *arrays : numpy.ndarray
        Batched arrays.

    Returns
    -------
    tuple of int
        The broadcast batch shape.

    Raises
    ------
    ValueError
        If the batch shapes do not broadcast.
    """
    try:
        return np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        shapes = ", ".join(str(a.shape[:-1]) for a in arrays)
        raise ValueError(f"arguments {names}: batch shapes {shapes} do not broadcast") from None


def make_rng(seed: Any) -> np.random.Generator:
    """``numpy.random.default_rng(seed)`` with an error naming the argument.

    Parameters
    ----------
    seed : None, int or numpy.random.Generator
        The seed.

    Returns
    -------
    numpy.random.Generator
        The generator.

    Raises
    ------
    ValueError
        If NumPy refuses the seed.
    """
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"argument seed: expected None, a non-negative integer or a numpy Generator, got "
            f"{seed!r}"
        ) from exc


# ----------------------------------------------------------------------------------------------
# user maps
# ----------------------------------------------------------------------------------------------


def call_map(name: str, fn: Callable[..., Any], *args: np.ndarray) -> Any:
    """``fn(*args)``; an exception inside the user's map is re-raised naming the map.

    Parameters
    ----------
    name : str
        The map's name (``"f"``, ``"interface u_v"``).
    fn : callable
        The user's batched map.
    *args : numpy.ndarray
        Its arguments.

    Returns
    -------
    object
        What ``fn`` returned.

    Raises
    ------
    ValueError
        If ``fn`` raised (the message names the map and the input shapes).
    """
    try:
        return fn(*args)
    except Exception as exc:  # re-raised with the name of the map
        shapes = ", ".join(str(a.shape) for a in args)
        raise ValueError(f"{name} failed on inputs of shape {shapes}: {exc}") from exc


def check_map_output(
    name: str, out: Any, shape: tuple[int, ...], finite: bool = True
) -> np.ndarray:
    """What a user's map returned, as a float array of the expected shape.

    Parameters
    ----------
    name : str
        The map's name used in error messages.
    out : array_like
        The map's value.
    shape : tuple of int
        The expected shape.
    finite : bool
        Whether non-finite values are refused.

    Returns
    -------
    numpy.ndarray
        The value as floats.

    Raises
    ------
    TypeError
        If the value is not numeric.
    ValueError
        If the shape is wrong or (with ``finite``) a value is not finite.
    """
    try:
        out = np.asarray(out, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} returned {type(out).__name__}, not a numeric array") from exc
    if out.shape != shape:
        raise ValueError(f"{name} returned an array of shape {out.shape}, expected {shape}")
    if finite and not np.all(np.isfinite(out)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(out))[0])
        raise ValueError(f"{name} returned a non-finite value at index {bad}")
    return out


# ----------------------------------------------------------------------------------------------
# figures and recordings: finiteness, precisions, sample times, output folders
# ----------------------------------------------------------------------------------------------


def check_finite(arr: np.ndarray, name: str) -> None:
    """Refuse NaN and infinity, naming the first bad index.

    Parameters
    ----------
    arr : numpy.ndarray
        The values.
    name : str
        The argument name used in the error message.

    Raises
    ------
    ValueError
        If an entry is not finite.
    """
    bad = ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name}: non-finite value at index {index}")


def positive_precision(eps: Any, name: str = "eps") -> float:
    """A finite precision ε > 0.

    Parameters
    ----------
    eps : float
        The precision.
    name : str, optional
        The argument name used in the error message.

    Returns
    -------
    float
        ε.

    Raises
    ------
    TypeError
        If ``eps`` is not a number (a boolean is refused too).
    ValueError
        If it is not finite and positive.
    """
    value = real_number(name, eps)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"argument {name}: expected a positive precision, got {eps!r}")
    return value


def output_directory(directory: Any, name: str = "directory") -> Any:
    """``directory`` as a :class:`pathlib.Path`, created if missing.

    Parameters
    ----------
    directory : str or os.PathLike
        The folder.
    name : str, optional
        The argument name used in the error message.

    Returns
    -------
    pathlib.Path
        The folder (it exists on return).

    Raises
    ------
    NotADirectoryError
        If a file stands where the folder or one of its parents should be.
    """
    from pathlib import Path

    out = Path(directory)
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise NotADirectoryError(f"{name}: {str(parent)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def sample_times(times: Any) -> np.ndarray:
    """Sampling times τ₀ < τ₁ < …: a finite, strictly increasing 1-D array of length ≥ 2.

    Parameters
    ----------
    times : array_like
        The sampling times.

    Returns
    -------
    numpy.ndarray
        The times as floats.

    Raises
    ------
    TypeError
        If they are not numeric.
    ValueError
        If the shape is wrong, an entry is not finite, or they do not increase strictly.
    """
    t = as_float_array(times, "times")
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"times: expected shape (T,) with T >= 2, got {t.shape}")
    check_finite(t, "times")
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise ValueError(f"times: not strictly increasing at step {k + 1} ({t[k]} -> {t[k + 1]})")
    return t
