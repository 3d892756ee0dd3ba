"""The interface the set types share (:class:`~hierstl.sets.Ball`,
:class:`~hierstl.sets.Polytope`, :class:`~hierstl.sets.PolytopeUnion`), written once (internal).

* The checks of the point and direction arguments of their queries (``contains``, ``support``,
  ``closest_point``): one shape rule and one message per query, value first
  (``(value, name, dim)``, the order of :mod:`hierstl._validation`).
* The numpydoc sections of the methods every set type offers. Each class keeps its own summary
  (what the method computes for that type, how, and whether exactly) and takes the
  Parameters / Returns / Raises text from :data:`SECTIONS` through :func:`interface_doc`, so
  ``help(Ball.contains)`` shows the whole numpydoc text and the three classes cannot drift apart.

This module imports no set class (the classes import it).
"""

from __future__ import annotations

from collections.abc import Callable
from inspect import cleandoc
from typing import Any, TypeVar

import numpy as np

from hierstl._validation import float_points
from hierstl.errors import ArgumentError

F = TypeVar("F", bound=Callable[..., Any])


def points_argument(points: Any, name: str, dim: int, *, finite: bool = False) -> np.ndarray:
    """``points`` as floats of shape ``(dim,)`` or ``(..., dim)``.

    Parameters
    ----------
    points : array_like
        One point ``(dim,)`` or a batch ``(..., dim)``.
    name : str
        The argument in error messages (``"contains: points"``).
    dim : int
        The ambient dimension.
    finite : bool
        Refuse infinite entries too (default: only NaN is refused).

    Returns
    -------
    numpy.ndarray
        The points (a ``float64`` array is returned as is).

    Raises
    ------
    TypeError
        Not an array of numbers.
    ValueError
        Wrong shape, NaN entries (or, with ``finite``, infinite entries).
    """
    p = float_points(points, name)
    if p.ndim == 0 or p.shape[-1] != dim:
        raise ArgumentError(f"{name} must have shape (..., {dim}), got {p.shape}")
    if finite:
        if not np.isfinite(p).all():
            raise ArgumentError(f"{name} must be finite")
    elif np.isnan(p).any():
        raise ArgumentError(f"{name} contain NaN")
    return p


def directions_argument(directions: Any, name: str, dim: int) -> np.ndarray:
    """``directions`` as finite floats of shape ``(dim,)`` or ``(k, dim)``.

    Parameters
    ----------
    directions : array_like
        One direction ``(dim,)`` or a batch ``(k, dim)``.
    name : str
        The argument in error messages (``"support: directions"``).
    dim : int
        The ambient dimension.

    Returns
    -------
    numpy.ndarray
        The directions.

    Raises
    ------
    TypeError
        Not an array of numbers.
    ValueError
        Wrong shape or non-finite entries.
    """
    d = float_points(directions, name)
    if d.ndim not in (1, 2) or d.shape[-1] != dim:
        raise ArgumentError(f"{name} must have shape ({dim},) or (k, {dim}), got {d.shape}")
    if d.size == 0:
        raise ArgumentError(f"{name} must have at least one direction, got shape {d.shape}")
    if not np.isfinite(d).all():
        raise ArgumentError(f"{name} must be finite")
    return d


_MAP = """
    Parameters
    ----------
    M : array_like
        ``{shape}`` matrix.
    c : array_like, optional
        Offset ``({rows},)`` (default 0).

    Returns
    -------
    {{kind}}
        The {what}.
    """

_BINARY = """
    Parameters
    ----------
    other : {{other}}
        {role}

    Returns
    -------
    {{kind}}
        The {what}.
    """

_POINT_QUERY = """
    Parameters
    ----------
    points : array_like
        One point ``(n,)`` or a batch ``(..., n)``.

    Returns
    -------
    {returns}
        {what}

    Raises
    ------
    ValueError
        {refused}
    """

#: The numpydoc sections of the shared methods, by method name; ``{kind}`` is the type of the
#: result (by default the class name), ``{other}`` the type of a second operand.
SECTIONS: dict[str, str] = {
    "contains": _POINT_QUERY.format(
        returns="bool or numpy.ndarray", what="Membership, shape ``(...)``.",
        refused="Wrong dimension or NaN entries.",
    ),
    "support": """
    Parameters
    ----------
    directions : array_like
        One direction ``(n,)`` or a batch ``(k, n)``.

    Returns
    -------
    float or numpy.ndarray
        ``h(d)`` per direction.

    Raises
    ------
    ValueError
        Wrong dimension or non-finite entries.
    """,
    "closest_point": _POINT_QUERY.format(
        returns="numpy.ndarray", what="The projections, same shape as ``points``.",
        refused="Wrong dimension, non-finite entries, or an empty set.",
    ),
    "translate": """
    Parameters
    ----------
    t : array_like
        The translation ``(n,)``.

    Returns
    -------
    {kind}
        The translated set.
    """,
    "affine_image": _MAP.format(shape="(k, n)", rows="k", what="image"),
    "preimage": _MAP.format(shape="(n, k)", rows="n", what="preimage (in ``ℝᵏ``)"),
    "intersect": _BINARY.format(role="The second set.", what="intersection"),
    "union": _BINARY.format(role="The second set.", what="union"),
    "minkowski_sum": _BINARY.format(role="The second summand.", what="sum"),
    "difference": """
    Parameters
    ----------
    other : {other}
        The set removed.
    keep_thin : bool
        Keep pieces without interior (default: drop them).

    Returns
    -------
    PolytopeUnion
        The closure of the difference, pieces with pairwise disjoint interiors.
    """,
    "is_subset": """
    Parameters
    ----------
    other : {other}
        The candidate superset.
    strict : bool
        For a union ``other``: ignore only slivers thinner than ``slack(scale)`` (default:
        thinner than ``10·slack(scale)``), see :meth:`Polytope.is_subset`.

    Returns
    -------
    bool
        Whether ``self ⊆ other`` to tolerance.
    """,
    "equals": """
    Parameters
    ----------
    other : {other}
        The second set.

    Returns
    -------
    bool
        Whether the sets are equal to tolerance (mutual containment).
    """,
    "project": """
    Parameters
    ----------
    dims : sequence of int
        The coordinates kept, in that order.

    Returns
    -------
    {kind}
        The projection.
    """,
    "sample": """
    Parameters
    ----------
    n : int
        Number of samples.
    rng : numpy.random.Generator, int or None
        Random generator or seed (default: fresh entropy).

    Returns
    -------
    numpy.ndarray
        ``(n, dim)`` samples.
    """,
    "with_approximation": """
    Parameters
    ----------
    approximation : Approximation
        The new flag.

    Returns
    -------
    {kind}
        The same set with that flag.
    """,
    "plot": """
    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default: the current axes).
    **kwargs
        Passed to matplotlib.
    """,
}


def interface_doc(kind: str, summary: str, more: str = "",
                  other: str = "Polytope or PolytopeUnion") -> Callable[[F], F]:
    """Decorator: the method's docstring is ``summary``, the shared sections of its name
    (:data:`SECTIONS`, with ``{kind}`` and ``{other}`` filled in) and ``more`` (e.g. its own
    Raises section).

    Parameters
    ----------
    kind : str
        The type of a set-valued result (usually the class name).
    summary : str
        What the method computes for this class (first line, then details).
    more : str
        Further numpydoc sections of this class's method (default none).
    other : str
        The type of the second operand of a binary operation.

    Returns
    -------
    callable
        The decorator (it sets ``__doc__`` and returns the function).
    """

    def apply(fn: F) -> F:
        parts = [cleandoc(summary), cleandoc(SECTIONS[fn.__name__].format(kind=kind, other=other))]
        if more:
            parts.append(cleandoc(more))
        fn.__doc__ = "\n\n".join(parts)
        return fn

    return apply
