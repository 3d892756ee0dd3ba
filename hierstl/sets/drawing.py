"""Matplotlib drawing of 2-D sets (matplotlib is imported lazily, only when drawing)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["plot_ball", "plot_polytope"]


def _axes(ax: Any) -> Any:
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.gca()
    return ax


def plot_polytope(P: Any, ax: Any = None, **kwargs: Any) -> Any:
    """Draw a bounded 2-D :class:`~hierstl.sets.Polytope`; returns the artist (None if empty).

    Defaults: ``facecolor="C0"``, ``alpha=0.3``, ``edgecolor="k"``, ``linewidth=1``; any keyword
    of :class:`matplotlib.patches.Polygon` overrides them.

    Parameters
    ----------
    P : Polytope
        A bounded 2-D polytope.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: the current axes).
    **kwargs
        Keywords of :class:`matplotlib.patches.Polygon`.

    Returns
    -------
    matplotlib.artist.Artist or None
        The patch (a line for a point or a segment), ``None`` for the empty set.

    Raises
    ------
    ValueError
        If ``P`` is not 2-D or unbounded.
    """
    if P.dim != 2:
        raise ValueError(
            f"plot: only 2-D sets can be drawn (this one has dim {P.dim}); project first"
        )
    if not P.is_bounded():
        raise ValueError("plot: cannot draw an unbounded polyhedron; intersect it with a box")
    ax = _axes(ax)
    V = np.asarray(P.vertices())
    if len(V) == 0:
        return None
    if len(V) <= 2:
        style = {
            "color": kwargs.get("edgecolor", kwargs.get("color", "k")),
            "marker": "o" if len(V) == 1 else None,
        }
        (line,) = ax.plot(V[:, 0], V[:, 1], **style)
        return line
    from matplotlib.patches import Polygon as _Patch

    style = {"facecolor": "C0", "alpha": 0.3, "edgecolor": "k", "linewidth": 1.0}
    style.update(kwargs)
    patch = _Patch(V, closed=True, **style)
    ax.add_patch(patch)
    ax.update_datalim(V)
    ax.autoscale_view()
    return patch


def plot_ball(B: Any, ax: Any = None, **kwargs: Any) -> Any:
    """Draw a 2-D :class:`~hierstl.sets.Ball` as a circle patch.

    Parameters
    ----------
    B : Ball
        A 2-D ball.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: the current axes).
    **kwargs
        Keywords of :class:`matplotlib.patches.Circle`.

    Returns
    -------
    matplotlib.patches.Circle

    Raises
    ------
    ValueError
        If ``B`` is not 2-D.
    """
    if B.dim != 2:
        raise ValueError(f"plot: only 2-D balls can be drawn (dim {B.dim})")
    ax = _axes(ax)
    from matplotlib.patches import Circle

    style = {"facecolor": "C1", "alpha": 0.3, "edgecolor": "k", "linewidth": 1.0}
    style.update(kwargs)
    patch = Circle(tuple(B.center), B.radius, **style)
    ax.add_patch(patch)
    r = B.radius
    ax.update_datalim(np.array([B.center - r, B.center + r]))
    ax.autoscale_view()
    return patch
