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
        raise ValueError(f"{name} must have shape (..., {dim}), got {p.shape}")
    if finite:
        if not np.isfinite(p).all():
            raise ValueError(f"{name} must be finite")
    elif np.isnan(p).any():
        raise ValueError(f"{name} contain NaN")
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
        raise ValueError(f"{name} must have shape ({dim},) or (k, {dim}), got {d.shape}")
    if not np.isfinite(d).all():
        raise ValueError(f"{name} must be finite")
    return d


#: The numpydoc sections of the shared methods, by method name; ``{kind}`` is the class name.
SECTIONS: dict[str, str] = {
    "contains": """
    Parameters
    ----------
    points : array_like
        One point ``(n,)`` or a batch ``(..., n)``.

    Returns
    -------
    bool or numpy.ndarray
        Membership, shape ``(...)``.

    Raises
    ------
    ValueError
        Wrong dimension or NaN entries.
    """,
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
    "closest_point": """
    Parameters
    ----------
    points : array_like
        One point ``(n,)`` or a batch ``(..., n)``.

    Returns
    -------
    numpy.ndarray
        The projections, same shape as ``points``.

    Raises
    ------
    ValueError
        Wrong dimension, non-finite entries, or an empty set.
    """,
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
    "affine_image": """
    Parameters
    ----------
    M : array_like
        ``(k, n)`` matrix.
    c : array_like, optional
        Offset ``(k,)`` (default 0).

    Returns
    -------
    {kind}
        The image.
    """,
    "preimage": """
    Parameters
    ----------
    M : array_like
        ``(n, k)`` matrix.
    c : array_like, optional
        Offset ``(n,)`` (default 0).

    Returns
    -------
    {kind}
        The preimage (in ``ℝᵏ``).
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


def interface_doc(kind: str, summary: str, more: str = "") -> Callable[[F], F]:
    """Decorator: the method's docstring is ``summary``, the shared sections of its name
    (:data:`SECTIONS`, with ``{kind}`` filled in) and ``more`` (e.g. its own Raises section).

    Parameters
    ----------
    kind : str
        The class name, the type of a set-valued result.
    summary : str
        What the method computes for this class (first line, then details).
    more : str
        Further numpydoc sections of this class's method (default none).

    Returns
    -------
    callable
        The decorator (it sets ``__doc__`` and returns the function).
    """

    def apply(fn: F) -> F:
        parts = [cleandoc(summary), cleandoc(SECTIONS[fn.__name__].format(kind=kind))]
        if more:
            parts.append(cleandoc(more))
        fn.__doc__ = "\n\n".join(parts)
        return fn

    return apply
