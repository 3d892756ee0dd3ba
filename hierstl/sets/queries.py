"""Checks of set arguments and queries on the set types, for the layers above the sets.

Checks (:func:`as_set`, :func:`check_compact_set`, …) convert duck-typed objects that merely
carry ``A, b`` or ``center, radius`` and name the argument in every error. Queries: support
functions, support points, vertices, largest norm, batched membership (with the set layer's
tolerance policy or an explicit one) and sampling, for ``Polytope``, ``Ball`` and
``PolytopeUnion``, through the set layer's public API (``support``, ``contains``, ``vertices``,
``bounds``, ``Ball.sample``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl.errors import ArgumentError, ArgumentTypeError

from .ball import Ball
from .polytope import Polytope
from .union import PolytopeUnion

__all__ = [
    "as_set",
    "check_compact_set",
    "is_ball",
    "is_polytope",
    "set_dimension",
    "sample_set",
    "set_contains",
    "set_extreme_points",
    "set_max_norm",
    "set_support",
    "set_support_points",
]

SetLike = Any  # a Polytope or Ball (or an object with A, b / center, radius)


# ----------------------------------------------------------------------------------------------
# sets
# ----------------------------------------------------------------------------------------------


def is_ball(S: SetLike) -> bool:
    """Whether ``S`` is a Euclidean ball.

    Parameters
    ----------
    S : object
        A :class:`~hierstl.sets.Ball`, or any object with ``center`` and ``radius``.

    Returns
    -------
    bool
    """
    return isinstance(S, Ball) or (hasattr(S, "center") and hasattr(S, "radius"))


def is_polytope(S: SetLike) -> bool:
    """Whether ``S`` is an H-polytope.

    Parameters
    ----------
    S : object
        A :class:`~hierstl.sets.Polytope`, or any object with ``A`` and ``b`` (and no radius).

    Returns
    -------
    bool
    """
    return isinstance(S, Polytope) or (hasattr(S, "A") and hasattr(S, "b") and not is_ball(S))


def as_set(S: SetLike, name: str = "set", unions: bool = False) -> Polytope | Ball | PolytopeUnion:
    """``S`` as a set of :mod:`hierstl.sets` (duck-typed objects are converted).

    Parameters
    ----------
    S : Polytope, Ball, PolytopeUnion or object
        A set, or an object carrying ``A, b`` or ``center, radius``.
    name : str
        The argument name used in error messages.
    unions : bool
        Whether a :class:`~hierstl.sets.PolytopeUnion` is acceptable.

    Returns
    -------
    Polytope, Ball or PolytopeUnion
        ``S`` itself, or the set built from its fields.

    Raises
    ------
    TypeError
        If ``S`` is no set.
    ValueError
        If the set layer refuses the fields of a duck-typed object.
    """
    if isinstance(S, Polytope | Ball) or (unions and isinstance(S, PolytopeUnion)):
        return S
    try:
        if is_ball(S):
            return Ball(S.center, S.radius)
        if is_polytope(S):
            return Polytope(S.A, S.b)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"argument {name}: {exc}") from exc
    kinds = "Polytope, Ball or PolytopeUnion" if unions else "Polytope or Ball"
    raise ArgumentTypeError(
        f"argument {name}: expected a hierstl.sets {kinds}, got {type(S).__name__}"
    )


def set_dimension(S: SetLike, name: str = "set") -> int:
    """Ambient dimension of a Polytope or Ball.

    Parameters
    ----------
    S : Polytope or Ball
        The set.
    name : str
        The argument name used in error messages.

    Returns
    -------
    int

    Raises
    ------
    TypeError
        If ``S`` is no set.
    """
    return as_set(S, name).dim


def check_compact_set(S: SetLike, name: str, dim: int | None = None) -> None:
    """Raise a clear error unless ``S`` is a non-empty compact Polytope/Ball of dimension ``dim``.

    Emptiness and boundedness are decided by the set layer (``is_empty``, ``is_bounded``); an
    unbounded coordinate direction ``±e_i`` is named in the error.

    Parameters
    ----------
    S : Polytope or Ball
        The set.
    name : str
        The argument name used in error messages.
    dim : int, optional
        The required dimension.

    Raises
    ------
    TypeError
        If ``S`` is no set.
    ValueError
        If ``S`` has the wrong dimension, is empty or is unbounded.
    """
    S = as_set(S, name)
    if dim is not None and S.dim != dim:
        raise ArgumentError(f"argument {name}: set has dimension {S.dim}, expected {dim}")
    if isinstance(S, Ball):  # the Ball constructor guarantees a finite centre and radius >= 0
        return
    if S.is_empty():
        raise ArgumentError(f"argument {name}: polytope is empty (not compact non-empty)")
    if not S.is_bounded():
        lo, hi = S.bounds()
        where = [f"{sign}e_{i}" for i in range(S.dim)
                 for sign, bound in (("+", hi[i]), ("-", -lo[i])) if not np.isfinite(bound)]
        direction = f" in direction(s) {', '.join(where)}" if where else ""
        raise ArgumentError(
            f"argument {name}: polytope is unbounded{direction} (U and W must be compact, Eq. (1))"
        )


# ----------------------------------------------------------------------------------------------
# queries
# ----------------------------------------------------------------------------------------------



def set_extreme_points(S: SetLike) -> np.ndarray:
    """Vertices of a polytope (exact). For a ball there are infinitely many: raises TypeError.

    Parameters
    ----------
    S : Polytope
        The set.

    Returns
    -------
    numpy.ndarray
        ``(k, n)`` vertices.

    Raises
    ------
    TypeError
        For a ball.
    """
    S = as_set(S)
    if isinstance(S, Polytope):
        return np.asarray(S.vertices(), dtype=float)
    raise ArgumentTypeError("a ball has no finite set of extreme points; use set_support_points")


def _directions(S: Polytope | Ball, dirs: Any) -> np.ndarray:
    D = np.atleast_2d(np.asarray(dirs, dtype=float))
    if D.ndim != 2 or D.shape[1] != S.dim:
        raise ArgumentError(
            f"argument dirs: expected directions of shape (k, {S.dim}), got {np.shape(dirs)}"
        )
    return D


def set_support(S: SetLike, dirs: Any) -> np.ndarray:
    """Exact support function ``h_S(d) = max_{s∈S} d·s`` for a batch of directions ``(k, n)``
    (the set layer's ``support``).

    Parameters
    ----------
    S : Polytope or Ball
        The set.
    dirs : array_like
        ``(k, n)`` directions.

    Returns
    -------
    numpy.ndarray
        ``(k,)`` values.

    Raises
    ------
    ValueError
        For directions of the wrong shape.
    """
    S = as_set(S)
    return np.asarray(S.support(_directions(S, dirs)), dtype=float)


def set_support_points(S: SetLike, dirs: Any) -> np.ndarray:
    """A maximizer ``s ∈ S`` of ``d·s`` for each direction (``(k, n)`` → ``(k, n)``): a vertex of
    a polytope, ``c + r d/‖d‖`` for a ball (``c`` for ``d = 0``).

    Parameters
    ----------
    S : Polytope or Ball
        The set.
    dirs : array_like
        ``(k, n)`` directions.

    Returns
    -------
    numpy.ndarray
        ``(k, n)`` maximizers.

    Raises
    ------
    ValueError
        For directions of the wrong shape.
    """
    S = as_set(S)
    D = _directions(S, dirs)
    if isinstance(S, Ball):
        nrm = np.linalg.norm(D, axis=1, keepdims=True)
        unit = np.divide(D, nrm, out=np.zeros_like(D), where=nrm > 0)
        return S.center + S.radius * unit
    V = S.vertices()
    return V[np.argmax(D @ V.T, axis=1)]


def set_max_norm(S: SetLike) -> float:
    """Exact ``max_{s∈S} ‖s‖`` (Euclidean): ``‖c‖ + r`` for a ball, max over vertices otherwise.

    Parameters
    ----------
    S : Polytope or Ball
        A bounded set.

    Returns
    -------
    float
    """
    S = as_set(S)
    if isinstance(S, Ball):
        return float(np.linalg.norm(S.center) + S.radius)
    return float(np.max(np.linalg.norm(S.vertices(), axis=1)))


def set_contains(S: SetLike, points: Any, tol: float | None = None) -> np.ndarray:
    """Batched membership ``(…, n)`` → ``(…)`` in a Polytope, Ball or PolytopeUnion.

    ``tol=None`` (default): the set layer's ``contains`` with its single tolerance policy
    (:mod:`hierstl.sets.tolerance`). A number ``tol`` instead allows an absolute violation ``tol``
    of the Euclidean distance to each facet (rows of a polytope are unit-norm) or to the sphere.

    Parameters
    ----------
    S : Polytope, Ball or PolytopeUnion
        The set.
    points : array_like
        ``(…, n)``.
    tol : float, optional
        Absolute tolerance (see above).

    Returns
    -------
    numpy.ndarray
        Boolean, shape ``(…)``.

    Raises
    ------
    ValueError
        For points of the wrong dimension.
    """
    S = as_set(S, "S", unions=True)
    P = np.asarray(points, dtype=float)
    if P.ndim == 0 or P.shape[-1] != S.dim:
        raise ArgumentError(f"argument points: expected shape (..., {S.dim}), got {P.shape}")
    if tol is None:
        return np.asarray(S.contains(P))
    pieces = S.pieces if isinstance(S, PolytopeUnion) else (S,)
    if S.dim > _SMALL_DIM:
        inside = np.zeros(P.shape[:-1], dtype=bool)
        for piece in pieces:
            if isinstance(piece, Ball):
                inside |= np.linalg.norm(P - piece.center, axis=-1) <= piece.radius + tol
            elif not piece.is_empty():
                inside |= np.all(P @ piece.A.T <= piece.b + tol, axis=-1)
        return inside
    # small dimension: facet by facet on contiguous coordinate columns (no BLAS matmul, see
    # _SMALL_DIM)
    cols = [np.ascontiguousarray(c) for c in P.reshape(-1, S.dim).T]
    flat = np.zeros(cols[0].shape[0], dtype=bool)
    for piece in pieces:
        if isinstance(piece, Ball):
            d2 = _sum_of_columns([(c - x) ** 2 for c, x in zip(cols, piece.center.tolist(),
                                                               strict=True)])
            flat |= np.sqrt(d2) <= piece.radius + tol
        elif not piece.is_empty():
            flat |= _inside_halfspaces(cols, piece.A, piece.b + tol)
    return flat.reshape(P.shape[:-1])


#: Up to this dimension, batched affine maps of points are written as multiply-adds over the
#: coordinate columns: the ``(N, n) @ (n, m)`` product goes to multithreaded OpenBLAS, which on a
#: busy 2-core machine is 10–100× slower for N ~ 10⁵ than the columnwise loop.
_SMALL_DIM = 8


def _sum_of_columns(terms: list[np.ndarray]) -> np.ndarray:
    out = terms[0].copy() if len(terms) == 1 else terms[0] + terms[1]
    for t in terms[2:]:
        out += t
    return out


def _inside_halfspaces(cols: list[np.ndarray], A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``all_i A_i · p <= b_i`` for the points given by their coordinate columns."""
    ok = np.ones(cols[0].shape[0], dtype=bool)
    tmp = np.empty(cols[0].shape[0])
    term = np.empty(cols[0].shape[0])
    for a, bi in zip(A.tolist(), b.tolist(), strict=True):
        np.multiply(cols[0], a[0], out=tmp)
        for c, aj in zip(cols[1:], a[1:], strict=True):
            np.multiply(c, aj, out=term)
            tmp += term
        ok &= tmp <= bi
    return ok


def sample_set(S: SetLike, n: int, rng: np.random.Generator, kind: str = "uniform") -> np.ndarray:
    """``n`` points of ``S`` (``(n, dim)``): uniform in ``S`` or at random extreme points.

    ``kind="uniform"``: exact uniform sampling for boxes (uniform in the bounds) and balls
    (``Ball.sample``), rejection sampling in the bounding box for other polytopes
    (``Polytope.sample``, batches sized by the acceptance ratio).
    ``kind="extreme"``: a uniformly chosen vertex of a polytope, a uniform point on the sphere of
    a ball.

    Parameters
    ----------
    S : Polytope or Ball
        The set.
    n : int
        Number of points.
    rng : numpy.random.Generator
        The random source.
    kind : {"uniform", "extreme"}
        Uniform in ``S`` or at extreme points.

    Returns
    -------
    numpy.ndarray
        ``(n, dim)``.

    Raises
    ------
    ValueError
        For an unknown ``kind`` (or a polytope too thin to sample by rejection).
    """
    S = as_set(S)
    dim = S.dim
    if kind == "extreme":
        if isinstance(S, Ball):
            g = rng.standard_normal((n, dim))
            g /= np.linalg.norm(g, axis=1, keepdims=True)
            return S.center + S.radius * g
        V = S.vertices()
        return V[rng.integers(0, V.shape[0], size=n)]
    if kind != "uniform":
        raise ArgumentError(f"argument kind: expected 'uniform' or 'extreme', got {kind!r}")
    if isinstance(S, Ball):
        return S.sample(n, rng)
    lo, hi = S.bounds()
    if Polytope.box(lo, hi).is_subset(S):  # S is the box [lo, hi]
        return lo + (hi - lo) * rng.random((n, dim))
    # the set layer sizes its rejection batches by the acceptance ratio (volume / box volume),
    # so thin polytopes are sampled too; it refuses ratios below MIN_ACCEPTANCE with a clear error
    return S.sample(n, rng)
