"""Construction of :class:`hierstl.sets.Polytope` (internal): validation of ``(A, b)``, checked
normalized rows, boxes, hulls of points, sets from rows or from a counter-clockwise cycle.

Pure functions: the validators return arrays (the class stores them), the builders take the
class as ``cls`` and build through its public constructors (``cls.from_normalized``,
``cls.empty``), so this module imports :mod:`hierstl.sets.polytope` for typing only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from hierstl._validation import as_float_array
from hierstl.errors import ArgumentError, ArgumentTypeError

from . import _planar
from . import _representation as rep
from .approximation import Approximation
from .tolerance import UNIT_ROW, check_offsets

if TYPE_CHECKING:
    from .polytope import Polytope


def validated_rows(A: Any, b: Any, approximation: Any) -> tuple[np.ndarray, np.ndarray, bool]:
    """Checked and unit-normalized rows of ``Polytope(A, b, approximation)``:
    ``(A, b, known_empty)``."""
    A = as_float_array(A, "Polytope: A")
    b = as_float_array(b, "Polytope: b")
    if A.ndim != 2 or A.shape[1] == 0:
        raise ArgumentError(f"Polytope: A must have shape (m, n) with n >= 1, got {A.shape}")
    if b.shape != (A.shape[0],):
        raise ArgumentError(
            f"Polytope: b must have shape ({A.shape[0]},) to match A {A.shape}, got {b.shape}"
        )
    if not np.all(np.isfinite(A)):
        i = int(np.argwhere(~np.isfinite(A))[0][0])
        raise ArgumentError(f"Polytope: A has a non-finite entry in row {i}")
    if np.any(np.isnan(b)):
        raise ArgumentError(f"Polytope: b is NaN at index {int(np.flatnonzero(np.isnan(b))[0])}")
    if not isinstance(approximation, Approximation):
        raise ArgumentTypeError(
            f"Polytope: approximation must be an Approximation, got {approximation!r}"
        )
    A, b, empty = rep.normalize(A, b)
    check_offsets(b, "Polytope")
    return A, b, empty


def normalized_arrays(
    A: Any, b: Any, approximation: Any, vertices: Any, check: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Copies of the arrays of :meth:`Polytope.from_normalized`, checked (see its docstring)."""
    A = np.array(A, dtype=float)
    b = np.array(b, dtype=float)
    if A.ndim != 2 or A.shape[1] == 0:
        raise ArgumentError(
            f"Polytope.from_normalized: A must have shape (m, n) with n >= 1, got {A.shape}"
        )
    m, n = A.shape
    if b.shape != (m,):
        raise ArgumentError(
            f"Polytope.from_normalized: b must have shape ({m},) to match A {A.shape}, "
            f"got {b.shape}"
        )
    V = None
    if vertices is not None:
        V = np.array(vertices, dtype=float)
        if V.ndim != 2 or V.shape[1] != n:
            raise ArgumentError(
                f"Polytope.from_normalized: vertices must have shape (k, {n}), got {V.shape}"
            )
    if not isinstance(approximation, Approximation):
        raise ArgumentTypeError(
            "Polytope.from_normalized: approximation must be an Approximation, "
            f"got {approximation!r}"
        )
    if check:
        for name, arr in (("A", A), ("b", b), ("vertices", V)):
            if arr is not None and not np.all(np.isfinite(arr)):
                pos = np.argwhere(~np.isfinite(arr))[0]
                where = f"row {int(pos[0])}" if arr.ndim == 2 else f"index {int(pos[0])}"
                raise ArgumentError(
                    f"Polytope.from_normalized: {name} has a non-finite entry in {where}"
                )
        dev = np.abs(np.linalg.norm(A, axis=1) - 1.0)
        if m and dev.max() > UNIT_ROW:
            i = int(np.argmax(dev))
            raise ArgumentError(
                f"Polytope.from_normalized: row {i} of A has norm "
                f"{np.linalg.norm(A[i]):.12g}, not 1; use Polytope(A, b) to normalize"
            )
        check_offsets(b, "Polytope.from_normalized")
    return A, b, V


def box(cls, lo: Any, hi: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
    """The body of :meth:`Polytope.box` (see its docstring)."""
    lo = as_float_array(lo, "box: lo").reshape(-1)
    hi = as_float_array(hi, "box: hi").reshape(-1)
    if lo.shape != hi.shape or lo.size == 0:
        raise ArgumentError(
            f"box: lo and hi must be equal-length vectors, got {lo.shape}, {hi.shape}"
        )
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise ArgumentError("box: bounds contain NaN")
    if np.any(lo > hi):
        i = int(np.flatnonzero(lo > hi)[0])
        raise ArgumentError(f"box: lo[{i}] = {lo[i]} > hi[{i}] = {hi[i]}")
    n = lo.size
    A = np.vstack((np.eye(n), -np.eye(n)))
    b = np.concatenate((hi, -lo))
    keep = np.isfinite(b)
    check_offsets(b[keep], "box")
    V = None
    if keep.all() and n == 2:
        V = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        V = _planar.hull(V)
        if len(V) >= 3:
            order = [2, 1, 3, 0]
            return cls.from_normalized(A[order], b[order], approximation, V, check=False)
    return cls.from_normalized(A[keep], b[keep], approximation, V, check=False)


def from_vertices(cls, V: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
    """The body of :meth:`Polytope.from_vertices` (see its docstring)."""
    V = as_float_array(V, "from_vertices: V")
    if V.ndim != 2 or V.shape[0] == 0 or V.shape[1] == 0:
        raise ArgumentError(
            f"from_vertices: V must have shape (p, n) with p, n >= 1, got {V.shape}"
        )
    if not np.all(np.isfinite(V)):
        i = int(np.argwhere(~np.isfinite(V))[0][0])
        raise ArgumentError(f"from_vertices: point {i} is not finite")
    check_offsets(V.ravel(), "from_vertices")
    A, b, Vh = rep.hull_hrep(V)
    return cls.from_normalized(A, b, approximation, Vh, check=False)


def from_ccw(cls, V: np.ndarray, approximation: Approximation) -> Polytope:
    """The polygon of a clean counter-clockwise vertex cycle (2-D), with those vertices."""
    if len(V) == 0:
        return cls.empty(2, approximation)
    A, b = _planar.hrep_from_ccw(V)
    return cls.from_normalized(A, b, approximation, V, check=False)


def from_rows(cls, A: np.ndarray, b: np.ndarray, approximation: Approximation = Approximation.EXACT,
              vertices: np.ndarray | None = None) -> Polytope:
    """``{A x ≤ b}`` for finite rows of any norm (normalized here), optionally with its known
    vertices; the canonical empty set when a zero row is violated."""
    A, b, empty = rep.normalize(np.asarray(A, float), np.asarray(b, float))
    if empty:
        return cls.empty(A.shape[1], approximation)
    return cls.from_normalized(A, b, approximation, vertices, check=False)
