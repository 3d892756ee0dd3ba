"""Example 4.1's polygon tubes against the exact balls: the propagated error bound and its check.

The general construction replaces balls by inscribed polygons; :func:`inscribed_polygon_bounds`
propagates their Hausdorff error backward, :func:`inscribed_tube_check` compares a built tree with
the exact radii step by step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .book_table import Table

__all__ = ["inscribed_polygon_bounds", "inscribed_tube_check"]


def inscribed_polygon_bounds(radius: float, input_radius: float, *, gain: float = 3.0,
                             window: tuple[int, int] = (5, 10), vertices: int = 64
                             ) -> np.ndarray:
    """Hausdorff error bound of the inscribed-polygon tube of ``G_[a,b](‖y‖ ≤ radius)``.

    Example 4.1's general construction replaces the balls of radius ``radius`` (the predicate)
    and ``input_radius`` (the input set) by inscribed ``vertices``-gons, whose Hausdorff error is
    ``e = r(1 − cos(π/vertices))``. Through ``x⁺ = gain·x + u`` the error propagates backward as
    ``e_s = (e_{s+1} + e_U)/gain``, and inside the window it is at least ``e_Y`` again.

    Parameters
    ----------
    radius : float
        Radius of the predicate's ball ``‖y‖ ≤ radius`` (> 0).
    input_radius : float
        Radius of the input ball (> 0).
    gain : float, default 3.0
        The scalar gain of ``x⁺ = gain·x + u`` (> 0).
    window : tuple of int, default (5, 10)
        The window ``(a, b)`` of the G in steps, ``0 ≤ a ≤ b``.
    vertices : int, default 64
        Number of vertices of the inscribed polygons.

    Returns
    -------
    numpy.ndarray
        ``e_s`` for ``s = 0 … b``: every polygon of the tube must contain the exact ball shrunk by
        ``e_s``.

    Raises
    ------
    ValueError
        If the window is not ``0 ≤ a ≤ b`` or ``gain``, ``radius`` or ``input_radius`` is not
        positive.
    """
    a, b = window
    if not 0 <= a <= b:
        raise ValueError(f"window: expected 0 <= a <= b, got {window!r}")
    if gain <= 0:
        raise ValueError(f"gain: expected > 0, got {gain!r}")
    if radius <= 0 or input_radius <= 0:
        raise ValueError(f"radius, input_radius: expected > 0, got {radius!r}, {input_radius!r}")
    e_y = radius * (1 - np.cos(np.pi / vertices))
    e_u = input_radius * (1 - np.cos(np.pi / vertices))
    bound = np.zeros(b + 1)
    bound[b] = e_y
    for s in range(b - 1, -1, -1):
        pre = (bound[s + 1] + e_u) / gain
        bound[s] = max(e_y, pre) if s >= a else pre
    return bound


def inscribed_tube_check(tree: Any, exact_radii: Sequence[Any], radius: float,
                         input_radius: float, *, vertices: int = 64, tol: float = 1e-9
                         ) -> tuple[Table, bool]:
    """Compare the polygon tube of a tree of ``G_[5,10](‖y‖ ≤ radius)`` with the exact balls.

    Every polygon must lie inside the exact ball (soundness: circumscribed radius ≤ ``r_s``) and
    contain the ball shrunk by the propagated bound of :func:`inscribed_polygon_bounds`
    (inscribed radius ≥ ``r_s − e_s``).

    Parameters
    ----------
    tree : TTLT
        The tree whose root tube holds one polygon per step.
    exact_radii : sequence of float
        The exact radii ``r_s`` for ``s = 0 … b`` (``b ≥ 5``).
    radius : float
        Radius of the predicate's ball.
    input_radius : float
        Radius of the input ball.
    vertices : int, default 64
        Number of vertices of the inscribed polygons.
    tol : float, default 1e-9
        Tolerance of both comparisons.

    Returns
    -------
    (Table, bool)
        One row per step ``s`` and whether every step is within the bound.

    Raises
    ------
    ValueError
        If fewer than six radii are given or ``radius``/``input_radius`` is not positive (see
        :func:`inscribed_polygon_bounds`).
    """
    exact = [float(r) for r in exact_radii]
    bound = inscribed_polygon_bounds(radius, input_radius, vertices=vertices,
                                     window=(5, len(exact) - 1))
    rows, ok = [], True
    for s, r in enumerate(exact):
        piece = tree.root.at(s).pieces[0]
        r_in = float(np.min(piece.b))
        r_out = float(np.max(np.linalg.norm(piece.vertices(), axis=1)))
        ok &= (r_out <= r + tol) and (r_in >= r - bound[s] - tol)
        rows.append((s, f"{r:.6f}", f"{r_in:.6f}", f"{r_out:.6f}", f"{bound[s]:.2e}"))
    return Table(("s", "exact r_s", "inscribed", "circumscribed", "bound e_s"), rows), bool(ok)
