"""Predicate functions g_μ of STL atoms (paper, Section II-B: μ holds iff g_μ(y) ≥ 0).

Every predicate function is a small immutable value that

* evaluates vectorized over leading dimensions: ``g(y)`` with ``y`` of shape ``(..., n_y)``
  returns shape ``(...)``;
* knows its Euclidean Lipschitz constant ``lipschitz`` (``None`` when unknown), used by the
  tightening φ^ε (Section IV): |g(y) − g(q)| ≤ L ‖y − q‖;
* checks that a signal has enough output components (``check_dimension``).

Classes
-------
``AffineFunction(a, b)``
    g(y) = a·y + b, L = ‖a‖. ``a`` may be shorter than n_y (components y_{m+1}, … unused).
``NormBallFunction(center, radius)``
    g(y) = radius − ‖y − center‖, L = 1 (``center=None`` is the origin of any dimension).
``RegionFunction(A, b, name)``
    Membership of the H-polytope {y : A y ≤ b}: g(y) = min_i (b_i − A_i y)/‖A_i‖, L = 1 (a
    minimum of 1-Lipschitz signed facet distances). Inside the polytope g(y) is the exact
    Euclidean distance to the complement; outside it is minus the largest facet violation,
    which is ≥ minus the distance to the polytope (corners: the distance is larger).
``CallableFunction(fn, lipschitz=None, name=None, dimension=None)``
    Any vectorized user function; tightening refuses it while ``lipschitz`` is ``None``.

This module imports nothing from the rest of :mod:`hierstl`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hierstl.errors import ArgumentError, ArgumentTypeError

__all__ = [
    "AffineFunction",
    "CallableFunction",
    "NormBallFunction",
    "PredicateFunction",
    "RegionFunction",
    "format_number",
]

#: Up to this output dimension predicates are evaluated by multiply-adds over the coordinate
#: columns: the (N, n) @ (n, m) product goes to multithreaded OpenBLAS, which on a busy 2-core
#: machine is 10–100× slower for N ~ 10⁵ points than the columnwise loop.
_SMALL_DIM = 8


def format_number(x: float) -> str:
    """Shortest text that parses back to exactly ``x`` (integers without a decimal point).

    Parameters
    ----------
    x : float
        The number.

    Returns
    -------
    str
    """
    x = float(x)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def _finite_vector(values: Any, what: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{what} must be a real vector, got {values!r}") from exc
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ArgumentError(f"{what} must be a 1-D vector, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ArgumentError(f"{what} has a non-finite entry {arr[bad[0]]} at position {bad[0]}")
    return tuple(float(v) for v in arr)


def _finite_scalar(value: Any, what: str) -> float:
    if isinstance(value, bool):
        raise ArgumentError(f"{what} must be a real number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{what} must be a real number, got {value!r}") from exc
    if not math.isfinite(x):
        raise ArgumentError(f"{what} must be finite, got {x}")
    return x


def _trim(coefficients: tuple[float, ...]) -> tuple[float, ...]:
    n = len(coefficients)
    while n and coefficients[n - 1] == 0.0:
        n -= 1
    return coefficients[:n]


def _last_axis(y: np.ndarray, need: int | None, exact: bool, who: str) -> np.ndarray:
    y = np.asarray(y, dtype=float)
    if y.ndim == 0:
        raise ArgumentError(
            f"{who}: expected an array of outputs with shape (..., n_y), got a scalar"
        )
    if need is not None:
        n = y.shape[-1]
        if (exact and n != need) or n < need:
            rel = "exactly" if exact else "at least"
            raise ArgumentError(
                f"{who} needs {rel} {need} output components, got arrays with n_y = {n}"
            )
    return y


class PredicateFunction:
    """Base class of predicate functions g : R^{n_y} → R (vectorized over leading dims)."""

    @property
    def lipschitz(self) -> float | None:  # pragma: no cover - overridden
        raise NotImplementedError

    @property
    def dimension(self) -> int | None:
        """Number of output components the function reads (``None``: any)."""
        return None

    @property
    def exact_dimension(self) -> bool:
        """Whether n_y must equal ``dimension`` exactly (otherwise n_y ≥ dimension suffices)."""
        return True

    def check_dimension(self, n_y: int) -> None:
        """Raise ``ValueError`` if signals with ``n_y`` components cannot be evaluated.

        Parameters
        ----------
        n_y : int
            Number of signal components.

        Raises
        ------
        ValueError
            The function needs another number of components.
        """
        need = self.dimension
        if need is None:
            return
        if (self.exact_dimension and n_y != need) or n_y < need:
            rel = "exactly" if self.exact_dimension else "at least"
            raise ArgumentError(
                f"{self.describe()} needs {rel} {need} output components, the signal has {n_y}"
            )

    def describe(self) -> str:  # pragma: no cover - overridden
        raise NotImplementedError

    def __call__(self, y: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        """g(y) for outputs ``y`` of shape ``(..., n_y)`` (every function class defines it)."""
        raise NotImplementedError

    def atom_key(self, negated: bool, margin: float, strict: bool) -> tuple:
        """Canonical key of the atom robustness (±g) − margin, used for atom equality.

        Parameters
        ----------
        negated : bool
            Whether the atom is the negation ¬(g ≥ 0) (robustness −g).
        margin : float
            The margin subtracted from the robustness (the ε-tightening).
        strict : bool
            Whether the comparison is strict (``> 0``).

        Returns
        -------
        tuple
            A hashable key; equal keys mean equal atom robustness.
        """
        return (type(self).__name__, self, negated, float(margin), strict)

    def format_atom(self, negated: bool, margin: float, strict: bool, name: str | None) -> str:
        """Parseable text of the atom (±g − margin ≥ 0, or > 0 when ``strict``).

        Parameters
        ----------
        negated : bool
            Whether the atom is negated.
        margin : float
            The margin subtracted from the robustness.
        strict : bool
            Whether the comparison is strict (``> 0``).
        name : str or None
            The name the function has in ``predicates`` (required for regions and callables).

        Returns
        -------
        str
            Text that :func:`hierstl.stl.parse` reads back to the same atom.
        """
        label = name or getattr(self, "name", None) or f"<{self.describe()}>"
        return _format_named(label, negated, margin, strict)


def _format_named(label: str, negated: bool, margin: float, strict: bool) -> str:
    # value v = s*g - m; v >= 0 (v > 0 if strict)
    if not negated:
        if margin == 0.0 and not strict:
            return label
        return f"{label} {'>' if strict else '>='} {format_number(margin)}"
    if margin == 0.0 and strict:
        return f"!{label}"
    # -g - m >= 0  <=>  g <= -m
    return f"{label} {'<' if strict else '<='} {format_number(-margin)}"


@dataclass(frozen=True)
class AffineFunction(PredicateFunction):
    """g(y) = a·y + b (robustness of ``a·y + b >= 0`` as written); Lipschitz constant ‖a‖.

    Parameters
    ----------
    a : sequence of float
        Coefficients of y_1, …, y_m (m may be smaller than n_y; m = 0 gives a constant).
    b : float
        Offset.
    """

    a: tuple[float, ...]
    b: float = 0.0
    _a: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        coeffs = _finite_vector(self.a, "AffineFunction coefficient vector a")
        object.__setattr__(self, "a", coeffs)
        object.__setattr__(self, "b", _finite_scalar(self.b, "AffineFunction offset b"))
        object.__setattr__(self, "_a", np.asarray(coeffs, dtype=float))

    @property
    def lipschitz(self) -> float:
        return float(np.linalg.norm(self._a)) if self.a else 0.0

    @property
    def dimension(self) -> int:
        return len(self.a)

    @property
    def exact_dimension(self) -> bool:
        return False

    def __call__(self, y: np.ndarray) -> np.ndarray:
        y = _last_axis(y, len(self.a), False, self.describe())
        m = len(self.a)
        if m == 0:
            return np.full(y.shape[:-1], self.b)
        return y[..., :m] @ self._a + self.b

    def describe(self) -> str:
        return f"affine predicate {_linear_text(self.a, self.b)} >= 0"

    def atom_key(self, negated: bool, margin: float, strict: bool) -> tuple:
        s = -1.0 if negated else 1.0
        alpha = _trim(tuple(s * c for c in self.a))
        return ("affine", alpha, s * self.b - margin, strict)

    def format_atom(self, negated: bool, margin: float, strict: bool, name: str | None) -> str:
        s = -1.0 if negated else 1.0
        alpha = _trim(tuple(s * c for c in self.a))
        beta = s * self.b - margin  # value alpha·y + beta
        first = next((c for c in alpha if c != 0.0), 0.0)
        if first > 0.0:
            return f"{_linear_text(alpha, 0.0)} {'>' if strict else '>='} {format_number(-beta)}"
        lhs = _linear_text(tuple(-c for c in alpha), 0.0) if alpha else "0"
        return f"{lhs} {'<' if strict else '<='} {format_number(beta)}"


def _linear_text(coeffs: tuple[float, ...], const: float) -> str:
    parts: list[str] = []
    for i, c in enumerate(coeffs):
        if c == 0.0:
            continue
        mag = abs(c)
        term = f"y{i + 1}" if mag == 1.0 else f"{format_number(mag)}*y{i + 1}"
        if not parts:
            parts.append(term if c > 0 else f"-{term}")
        else:
            parts.append(f"+ {term}" if c > 0 else f"- {term}")
    if const != 0.0 or not parts:
        if not parts:
            parts.append(format_number(const))
        else:
            parts.append(f"+ {format_number(const)}" if const > 0 else f"- {format_number(-const)}")
    return " ".join(parts)


@dataclass(frozen=True)
class NormBallFunction(PredicateFunction):
    """g(y) = radius − ‖y − center‖ (Euclidean ball membership); Lipschitz constant 1.

    Parameters
    ----------
    center : sequence of float or None
        Ball centre; ``None`` is the origin in whatever dimension the signal has.
    radius : float
        Radius (finite; a negative radius gives an everywhere-false predicate).
    """

    center: tuple[float, ...] | None
    radius: float
    _c: np.ndarray | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.center is not None:
            c = _finite_vector(self.center, "NormBallFunction center")
            object.__setattr__(self, "center", c)
            object.__setattr__(self, "_c", np.asarray(c, dtype=float))
        else:
            object.__setattr__(self, "_c", None)
        object.__setattr__(self, "radius", _finite_scalar(self.radius, "NormBallFunction radius"))

    @property
    def lipschitz(self) -> float:
        return 1.0

    @property
    def dimension(self) -> int | None:
        return None if self.center is None else len(self.center)

    def __call__(self, y: np.ndarray) -> np.ndarray:
        y = _last_axis(y, self.dimension, True, self.describe())
        d = y if self._c is None else y - self._c
        return self.radius - np.sqrt(np.einsum("...i,...i->...", d, d))

    def _arg(self) -> str:
        if self.center is None:
            return "y"
        return "y - [" + ", ".join(format_number(c) for c in self.center) + "]"

    def describe(self) -> str:
        return f"norm-ball predicate norm({self._arg()}) <= {format_number(self.radius)}"

    def atom_key(self, negated: bool, margin: float, strict: bool) -> tuple:
        s = -1.0 if negated else 1.0
        return ("ball", self.center, s, s * self.radius - margin, strict)

    def format_atom(self, negated: bool, margin: float, strict: bool, name: str | None) -> str:
        if not negated:  # (r - m) - |y - c|
            bound = format_number(self.radius - margin)
            return f"norm({self._arg()}) {'<' if strict else '<='} {bound}"
        # |y - c| - (r + m)
        level = -(-self.radius - margin)
        return f"norm({self._arg()}) {'>' if strict else '>='} {format_number(level)}"


@dataclass(frozen=True)
class RegionFunction(PredicateFunction):
    """Membership of the H-polytope {y : A y ≤ b}: g(y) = min_i (b_i − A_i y)/‖A_i‖; L = 1.

    Parameters
    ----------
    A : array_like, shape (m, n_y)
        Facet normals (no zero rows).
    b : array_like, shape (m,)
        Offsets.
    name : str, optional
        Name used when printing formulas (``S1``, ``!O``); not part of equality.
    """

    A: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    name: str | None = field(default=None, compare=False)
    _An: np.ndarray = field(init=False, repr=False, compare=False)
    _bn: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        who = f"region {self.name!r}" if self.name else "region"
        try:
            A = np.asarray(self.A, dtype=float)
            b = np.asarray(self.b, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ArgumentError(f"{who}: A and b must be real arrays") from exc
        if A.ndim == 1 and b.ndim == 0:
            A, b = A.reshape(1, -1), b.reshape(1)
        if A.ndim != 2 or A.shape[0] == 0 or A.shape[1] == 0:
            raise ArgumentError(
                f"{who}: A must have shape (m, n_y) with m, n_y >= 1, got {A.shape}"
            )
        b = b.reshape(-1) if b.ndim == 2 and 1 in b.shape else b
        if b.shape != (A.shape[0],):
            raise ArgumentError(
                f"{who}: b must have shape ({A.shape[0]},) to match A, got {b.shape}"
            )
        for arr, nm in ((A, "A"), (b, "b")):
            bad = np.argwhere(~np.isfinite(arr))
            if bad.size:
                raise ArgumentError(f"{who}: {nm} has a non-finite entry at {tuple(bad[0])}")
        norms = np.linalg.norm(A, axis=1)
        zero = np.flatnonzero(norms == 0.0)
        if zero.size:
            raise ArgumentError(f"{who}: row {zero[0]} of A is zero (no facet normal)")
        object.__setattr__(self, "A", tuple(tuple(float(v) for v in row) for row in A))
        object.__setattr__(self, "b", tuple(float(v) for v in b))
        object.__setattr__(self, "_An", A / norms[:, None])
        object.__setattr__(self, "_bn", b / norms)

    @property
    def lipschitz(self) -> float:
        return 1.0

    @property
    def dimension(self) -> int:
        return len(self.A[0])

    @property
    def normalized(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of (A_i/‖A_i‖, b_i/‖A_i‖): g(y) = min_i (b̂_i − Â_i y)."""
        return self._An.copy(), self._bn.copy()

    def __call__(self, y: np.ndarray) -> np.ndarray:
        y = _last_axis(y, self.dimension, True, self.describe())
        flat = y.reshape(-1, y.shape[-1])
        if flat.shape[1] > _SMALL_DIM:
            z = self._An @ flat.T  # (m, N): reducing over the first axis is fast
            np.subtract(self._bn[:, None], z, out=z)
            return z.min(axis=0).reshape(y.shape[:-1])
        # min_i (b̂_i − Â_i·y) facet by facet on contiguous columns (no BLAS matmul)
        cols = [np.ascontiguousarray(c) for c in flat.T]
        out = np.empty(flat.shape[0])
        tmp = np.empty(flat.shape[0])
        term = np.empty(flat.shape[0])
        for i, (a, bi) in enumerate(zip(self._An.tolist(), self._bn.tolist(), strict=True)):
            np.multiply(cols[0], -a[0], out=tmp)
            for c, aj in zip(cols[1:], a[1:], strict=True):
                np.multiply(c, aj, out=term)
                tmp -= term
            tmp += bi
            if i == 0:
                out[:] = tmp
            else:
                np.minimum(out, tmp, out=out)
        return out.reshape(y.shape[:-1])

    def describe(self) -> str:
        label = f" {self.name}" if self.name else ""
        return f"region{label} ({len(self.b)} facets in R^{self.dimension})"

    def atom_key(self, negated: bool, margin: float, strict: bool) -> tuple:
        key = (tuple(map(tuple, self._An.tolist())), tuple(self._bn.tolist()))
        return ("region", key, negated, float(margin), strict)


@dataclass(frozen=True)
class CallableFunction(PredicateFunction):
    """A user predicate function ``fn(y) -> (...)`` for ``y`` of shape ``(..., n_y)``.

    Parameters
    ----------
    fn : callable
        Vectorized over leading dimensions; must return finite values of shape ``y.shape[:-1]``.
    lipschitz : float, optional
        Euclidean Lipschitz constant; ``None`` (unknown) makes :meth:`Formula.tighten` refuse.
    name : str, optional
        Name used when printing (and to look the function up again when parsing).
    dimension : int, optional
        Required n_y, if any.
    """

    fn: Callable[[np.ndarray], np.ndarray]
    lipschitz_constant: float | None = None
    name: str | None = None
    n_y: int | None = None

    def __init__(
        self,
        fn: Callable[[np.ndarray], np.ndarray],
        lipschitz: float | None = None,
        name: str | None = None,
        dimension: int | None = None,
    ) -> None:
        if not callable(fn):
            raise ArgumentTypeError(
                f"CallableFunction: fn must be callable, got {type(fn).__name__}"
            )
        if lipschitz is not None:
            lipschitz = _finite_scalar(lipschitz, "CallableFunction lipschitz")
            if lipschitz < 0:
                raise ArgumentError(f"CallableFunction lipschitz must be >= 0, got {lipschitz}")
        if dimension is not None and (not isinstance(dimension, int) or dimension < 1):
            raise ArgumentError(
                f"CallableFunction dimension must be a positive int, got {dimension!r}"
            )
        object.__setattr__(self, "fn", fn)
        object.__setattr__(self, "lipschitz_constant", lipschitz)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "n_y", dimension)

    @property
    def lipschitz(self) -> float | None:
        return self.lipschitz_constant

    @property
    def dimension(self) -> int | None:
        return self.n_y

    def __call__(self, y: np.ndarray) -> np.ndarray:
        y = _last_axis(y, self.n_y, True, self.describe())
        out = np.asarray(self.fn(y), dtype=float)
        if out.shape != y.shape[:-1]:
            raise ArgumentError(
                f"{self.describe()} returned shape {out.shape} for inputs of shape {y.shape};"
                f" expected {y.shape[:-1]}"
            )
        if not np.all(np.isfinite(out)):
            raise ArgumentError(f"{self.describe()} returned a non-finite value")
        return out

    def describe(self) -> str:
        return f"predicate function {self.name or getattr(self.fn, '__name__', 'fn')}"

    def atom_key(self, negated: bool, margin: float, strict: bool) -> tuple:
        return (
            "callable",
            self.fn,
            self.lipschitz_constant,
            self.n_y,
            negated,
            float(margin),
            strict,
        )
