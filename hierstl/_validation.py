"""Argument checks shared by the layers of hierstl: arrays, counts, precisions and user maps.

Every check raises an error that names the argument (``argument A must have 3 rows,
got shape (2, 2)``), never a message from deep inside NumPy: an
:class:`~hierstl.errors.ArgumentError` (a ``ValueError``), an
:class:`~hierstl.errors.ArgumentTypeError` (a ``TypeError``) or, for a size whose arrays would
not fit in memory, an :class:`~hierstl.errors.ArgumentTooLargeError` (a ``MemoryError``).
Complex arrays are refused (never truncated to their real parts). This module imports nothing
else of hierstl but :mod:`hierstl.errors` (and NumPy), so it sits in the bottom layer below
:mod:`hierstl.sets`, which uses it for its own array checks; the checks of *set* arguments
are in :mod:`hierstl.sets.queries`.

Conventions
-----------
* Every check takes ``(value, name, …)``: the value first, the name it is reported under second
  (``"argument P"`` for a bare argument, ``"Pre: E"`` for an argument of a named operation),
  then what the value must satisfy. The one exception is :func:`broadcast_batch`, whose arrays
  are variadic.
* One wording per kind of mistake: a value of the wrong type is ``"<name>: expected a number,
  got …"`` (``ArgumentTypeError``); a value out of range is ``"<name>: expected a positive
  integer, got 0"`` (``ArgumentError``; a count that is a ``bool`` or ``2.5`` is out of range
  too); an array of the wrong shape is ``"<name> must have shape (2,), got shape (3,)"``
  (``ArgumentError``); a NaN or infinite entry is ``"<name>: non-finite value (NaN or infinite)
  at index (i, j)"`` (``ArgumentError``); a size too large is ``"<name>: … would need 2.3 TiB"``
  (``ArgumentTooLargeError``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from hierstl.errors import ArgumentError, ArgumentTooLargeError, ArgumentTypeError

__all__ = [
    "as_batch",
    "as_float_array",
    "as_matrix",
    "as_vector",
    "check_memory",
    "broadcast_batch",
    "call_map",
    "check_finite",
    "check_map_output",
    "first_nonfinite",
    "float_points",
    "integer_at_least",
    "make_rng",
    "number_at_least",
    "output_directory",
    "positive_precision",
    "readonly",
    "real_number",
    "same_dimension",
    "sample_times",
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
    ArgumentTypeError
        If ``value`` is not an array of numbers.
    """
    if value is None:
        raise ArgumentTypeError(f"{name}: expected a numeric array, got None")
    if _is_complex(value):
        raise ArgumentTypeError(f"{name}: expected a real array, got a complex one (complex "
                                "entries are refused, not truncated to their real parts)")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise ArgumentTypeError(
            f"{name}: expected a numeric array (an array of numbers, rows of one length), got "
            f"{type(value).__name__} {shown}"
        ) from None


def _is_complex(value: Any) -> bool:
    """Whether ``value`` holds complex numbers (an array of complex dtype, a complex scalar, or a
    sequence with one)."""
    if isinstance(value, complex | np.complexfloating):
        return True
    if isinstance(value, np.ndarray):
        return bool(np.iscomplexobj(value)) or (
            value.dtype == object and any(isinstance(v, complex) for v in value.flat))
    if isinstance(value, list | tuple):
        try:
            return bool(np.iscomplexobj(np.asarray(value)))
        except (TypeError, ValueError):  # ragged: the float conversion names the argument
            return False
    return False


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
    ArgumentTypeError
        If ``value`` is not an array of numbers.
    """
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        return value
    return as_float_array(value, name)


def first_nonfinite(arr: np.ndarray) -> tuple[int, ...] | None:
    """The index of the first NaN or infinite entry of ``arr``, or ``None`` when all are finite.

    Parameters
    ----------
    arr : numpy.ndarray
        The values.

    Returns
    -------
    tuple of int or None
        The index (one entry per axis), or ``None``.
    """
    bad = ~np.isfinite(arr)
    if not bad.any():
        return None
    return tuple(int(i) for i in np.argwhere(bad)[0])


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
    ArgumentError
        If an entry is not finite.
    """
    index = first_nonfinite(arr)
    if index is not None:
        raise ArgumentError(f"{name}: non-finite value (NaN or infinite) at index {index}")


def as_matrix(
    value: Any, name: str, rows: int | None = None, cols: int | None = None
) -> np.ndarray:
    """A finite, read-only 2-D float matrix with the given numbers of rows and columns.

    A scalar is read as ``value·I`` when ``rows == cols`` is given; a vector as a column when
    ``cols == 1``.

    Parameters
    ----------
    value : array_like
        The matrix.
    name : str
        The argument name used in error messages (``"argument P"``, ``"Pre: E"``).
    rows, cols : int, optional
        Required numbers of rows and columns (``None``: any).

    Returns
    -------
    numpy.ndarray
        A read-only copy.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not numeric.
    ArgumentError
        If the shape is wrong or an entry is NaN or infinite (its position is named).
    """
    m = as_float_array(value, name)
    if m.ndim == 0 and rows is not None and rows == cols:
        m = float(m) * np.eye(rows)
    if m.ndim == 1 and cols == 1:
        m = m[:, None]
    if m.ndim != 2:
        raise ArgumentError(f"{name} must be a 2-D array, got shape {m.shape}")
    if rows is not None and m.shape[0] != rows:
        raise ArgumentError(f"{name} must have {rows} rows, got shape {m.shape}")
    if cols is not None and m.shape[1] != cols:
        raise ArgumentError(f"{name} must have {cols} columns, got shape {m.shape}")
    check_finite(m, name)
    return readonly(m)


def as_vector(
    value: Any, name: str, dim: int | None = None, *, repeat_scalar: bool = False
) -> np.ndarray:
    """A finite, read-only 1-D float vector of length ``dim``.

    Parameters
    ----------
    value : array_like
        The vector.
    name : str
        The argument name used in error messages.
    dim : int, optional
        Required length (``None``: any).
    repeat_scalar : bool, optional
        Read a scalar as ``dim`` copies of it (``False``, the default, refuses a scalar).

    Returns
    -------
    numpy.ndarray
        A read-only copy.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not numeric.
    ArgumentError
        If the shape is wrong or an entry is NaN or infinite (its index is named).
    """
    v = as_float_array(value, name)
    if v.ndim == 0 and dim is not None and repeat_scalar:
        v = np.full(dim, float(v))
    if v.ndim != 1 or (dim is not None and v.shape[0] != dim):
        want = "a 1-D array" if dim is None else f"shape ({dim},)"
        raise ArgumentError(f"{name} must have {want}, got shape {v.shape}")
    check_finite(v, name)
    return readonly(v)


def as_batch(value: Any, name: str, dim: int) -> np.ndarray:
    """A finite batched float array whose last axis has length ``dim``.

    Parameters
    ----------
    value : array_like
        Shape ``(…, dim)``.
    name : str
        The argument name used in error messages.
    dim : int
        Length of the last axis.

    Returns
    -------
    numpy.ndarray
        The values (no copy when already a float array).

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not numeric.
    ArgumentError
        If the last axis has the wrong length or an entry is not finite (the index is named).
    """
    a = as_float_array(value, name)
    if a.ndim == 0 or a.shape[-1] != dim:
        raise ArgumentError(f"{name} must have a last axis of length {dim}, got shape {a.shape}")
    check_finite(a, name)
    return a


#: The most bytes one argument may ask the library to allocate (4 GiB): above it a call is
#: refused up front by :func:`check_memory` instead of failing inside NumPy (or the OS killing the
#: process) after minutes of work.
MAX_ARGUMENT_BYTES = 4 * 2**30


def check_memory(n_bytes: float, name: str, what: str) -> None:
    """Refuse an argument whose arrays would need more than :data:`MAX_ARGUMENT_BYTES`.

    Parameters
    ----------
    n_bytes : float
        The estimate of the bytes the call would allocate (a float: it may exceed int64).
    name : str
        The argument name used in the error message (``"closed_loop: argument n_runs"``).
    what : str
        What would be allocated (``"10**9 runs of 26 samples of 2 states"``).

    Raises
    ------
    ArgumentTooLargeError
        If the estimate exceeds the limit.
    """
    if n_bytes > MAX_ARGUMENT_BYTES:
        size = n_bytes / 2**30
        unit = "GiB"
        if size >= 1024:
            size, unit = size / 1024, "TiB"
        raise ArgumentTooLargeError(
            f"{name}: {what} would need about {size:.3g} {unit} "
            f"(limit {MAX_ARGUMENT_BYTES / 2**30:g} GiB); ask for less")


def _is_integer(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer)


def integer_at_least(value: Any, name: str, minimum: int) -> int:
    """An integer ``≥ minimum`` (``int`` or NumPy integer): a count, a dimension, a step number.

    ``bool`` and floats such as ``2.5`` are refused rather than silently truncated.

    Parameters
    ----------
    value : object
        The number.
    name : str
        The argument name used in the error message.
    minimum : int
        The least value allowed (``0`` for a count, ``1`` for a dimension).

    Returns
    -------
    int
        The value.

    Raises
    ------
    ArgumentError
        If ``value`` is not an integer ``≥ minimum``.
    """
    if not _is_integer(value) or value < minimum:
        what = {0: "a nonnegative integer", 1: "a positive integer"}.get(
            minimum, f"an integer >= {minimum}"
        )
        raise ArgumentError(f"{name}: expected {what}, got {value!r}")
    return int(value)


def real_number(value: Any, name: str) -> float:
    """``float(value)`` with an error naming the argument (booleans and strings are refused).

    Parameters
    ----------
    value : object
        The number.
    name : str
        The argument name used in the error message.

    Returns
    -------
    float
        The value.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is a boolean, a string or not a number.
    """
    if isinstance(value, bool | str | bytes):
        raise ArgumentTypeError(f"{name}: expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"{name}: expected a number, got {value!r}") from exc


def number_at_least(value: Any, name: str, minimum: float, *, strict: bool = False) -> float:
    """A finite real number ``≥ minimum`` (``> minimum`` with ``strict``): a gain, a speed, a
    bound on a disturbance, a time limit.

    Parameters
    ----------
    value : object
        The number.
    name : str
        The argument name used in the error message.
    minimum : float
        The least value allowed (excluded itself with ``strict``).
    strict : bool, optional
        Whether ``minimum`` itself is refused (``0`` with ``strict``: a positive number).

    Returns
    -------
    float
        The value.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is a boolean or not a number.
    ArgumentError
        If it is NaN, infinite or below the limit.
    """
    x = real_number(value, name)
    if not np.isfinite(x) or x < minimum or (strict and x == minimum):
        raise ArgumentError(f"{name}: expected a finite number {'>' if strict else '>='} "
                         f"{minimum:g}, got {value!r}")
    return x


def same_dimension(other: Any, dim: int, what: str) -> None:
    """Refuse an operand whose ``dim`` differs from ``dim``.

    Parameters
    ----------
    other : object
        The operand (anything with a ``dim`` attribute).
    dim : int
        The dimension required.
    what : str
        The operation, used in the error message.

    Raises
    ------
    ArgumentTypeError
        If ``other`` has no integer ``dim`` (not a set).
    ArgumentError
        If ``other.dim != dim``.
    """
    if not isinstance(getattr(other, "dim", None), int | np.integer):
        raise ArgumentTypeError(f"{what}: expected a set of dimension {dim}, got "
                                f"{type(other).__name__}")
    if other.dim != dim:
        raise ArgumentError(f"{what}: dimension mismatch, {dim} vs {other.dim!r}")


def broadcast_batch(names: str, *arrays: np.ndarray) -> tuple[int, ...]:
    """Common batch shape of ``arrays`` (last axis excluded).

    The one check of several values at once: the names come first because the arrays are
    variadic.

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
    ArgumentError
        If the batch shapes do not broadcast.
    """
    try:
        return np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        shapes = ", ".join(str(a.shape[:-1]) for a in arrays)
        raise ArgumentError(f"arguments {names}: batch shapes {shapes} do not broadcast") from None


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
    ArgumentError
        If NumPy refuses the seed.
    """
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(
            f"argument seed: expected None, a non-negative integer or a numpy Generator, got "
            f"{seed!r}"
        ) from exc


# ----------------------------------------------------------------------------------------------
# user maps
# ----------------------------------------------------------------------------------------------


def call_map(fn: Callable[..., Any], name: str, *args: np.ndarray) -> Any:
    """``fn(*args)``; an exception inside the user's map is re-raised naming the map.

    Parameters
    ----------
    fn : callable
        The user's batched map.
    name : str
        The map's name (``"f"``, ``"interface u_v"``).
    *args : numpy.ndarray
        Its arguments.

    Returns
    -------
    object
        What ``fn`` returned.

    Raises
    ------
    ArgumentError
        If ``fn`` raised (the message names the map and the input shapes).
    """
    try:
        return fn(*args)
    except Exception as exc:  # re-raised with the name of the map
        shapes = ", ".join(str(a.shape) for a in args)
        raise ArgumentError(f"{name} failed on inputs of shape {shapes}: {exc}") from exc


def check_map_output(
    out: Any, name: str, shape: tuple[int, ...], finite: bool = True
) -> np.ndarray:
    """What a user's map returned, as a float array of the expected shape.

    Parameters
    ----------
    out : array_like
        The map's value.
    name : str
        The map's name used in error messages.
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
    ArgumentTypeError
        If the value is not numeric.
    ArgumentError
        If the shape is wrong or (with ``finite``) a value is not finite.
    """
    try:
        out = np.asarray(out, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(
            f"{name} returned {type(out).__name__}, not a numeric array") from exc
    if out.shape != shape:
        raise ArgumentError(f"{name} returned an array of shape {out.shape}, expected {shape}")
    bad = first_nonfinite(out) if finite else None
    if bad is not None:
        raise ArgumentError(f"{name} returned a non-finite value at index {bad}")
    return out


# ----------------------------------------------------------------------------------------------
# figures and recordings: finiteness, precisions, sample times, output folders
# ----------------------------------------------------------------------------------------------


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
    ArgumentTypeError
        If ``eps`` is not a number (a boolean is refused too).
    ArgumentError
        If it is not finite and positive.
    """
    value = real_number(eps, f"argument {name}")
    if not np.isfinite(value) or value <= 0:
        raise ArgumentError(f"argument {name}: expected a positive precision, got {eps!r}")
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
    ArgumentTypeError
        If they are not numeric.
    ArgumentError
        If the shape is wrong, an entry is not finite, or they do not increase strictly.
    """
    t = as_float_array(times, "times")
    if t.ndim != 1 or t.size < 2:
        raise ArgumentError(f"times: expected shape (T,) with T >= 2, got {t.shape}")
    check_finite(t, "times")
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise ArgumentError(
            f"times: not strictly increasing at step {k + 1} ({t[k]} -> {t[k + 1]})")
    return t
