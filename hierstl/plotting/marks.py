"""Where an axes has drawn marks — lines, outlines, markers — as points in display pixels.

The figures use it to put a zoom inset or a label where it hides nothing
(:func:`~hierstl.plotting.overlays.zoom_inset`, :func:`~hierstl.plotting.base.place_labels`).
Only the *edges* of a filled set count as marks: the inside of a large uniform fill holds no
information that an inset or label over it would hide. The points are geometric (what lies
under an opaque patch still counts); the readability check looks at the rendered pixels instead
(:mod:`hierstl.plotting.readability`).
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

__all__ = ["densify", "drawn_points", "points_in_box"]


def densify(polyline: np.ndarray, step: float) -> np.ndarray:
    """Points along a polyline ``(m, 2)`` at most ``step`` apart (its vertices included).

    Parameters
    ----------
    polyline : numpy.ndarray
        Vertices ``(m, 2)``.
    step : float
        Largest distance between consecutive points returned (> 0).

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` points.
    """
    pts = np.asarray(polyline, dtype=float)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) < 2:
        return pts
    a, b = pts[:-1], pts[1:]
    counts = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(int), 1)
    counts = np.minimum(counts, 2000)  # a segment far outside the axes: bounded work
    seg = np.repeat(np.arange(len(a)), counts)
    frac = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)) / \
        np.repeat(counts, counts)
    return np.vstack([a[seg] + frac[:, None] * (b - a)[seg], pts[-1:]])


def _edge_visible(patch: Patch) -> bool:
    return patch.get_linewidth() > 0 and to_rgba(patch.get_edgecolor())[3] > 0


def _artist_polylines(artist: Artist) -> list[np.ndarray]:
    """The polylines (display pixels) an artist draws as marks (empty: it draws none)."""
    if not artist.get_visible():
        return []
    if isinstance(artist, Line2D):
        xy = artist.get_transform().transform(artist.get_xydata())
        if artist.get_linestyle() in ("None", "none", "", " "):
            return [xy[i:i + 1] for i in range(len(xy))] if artist.get_marker() else []
        return [xy]
    if isinstance(artist, Patch):
        if not _edge_visible(artist):
            return []
        path = artist.get_transform().transform_path(artist.get_path())
        return [np.asarray(p) for p in path.to_polygons(closed_only=False)]
    if hasattr(artist, "get_paths") and hasattr(artist, "get_transform"):
        transform = artist.get_transform()
        return [np.asarray(poly) for p in artist.get_paths()
                for poly in transform.transform_path(p).to_polygons(closed_only=False)]
    return []


def drawn_points(ax: Axes, *, step: float = 2.0,
                 skip: Collection[Artist] = ()) -> np.ndarray:
    """Points (display pixels) along every line, outline and marker of ``ax``.

    Lines and markers (``ax.lines``), the edges of patches whose edge is drawn
    (``ax.patches``) and the paths of collections (line collections, filled contours) count;
    ``ax.artists`` (inset indicators, placement helpers), texts, images and the ``skip``
    artists do not. Call it when the axes' limits and position are final (at draw time).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    step : float
        Spacing of the points along each line, in pixels.
    skip : collection of matplotlib.artist.Artist
        Artists left out.

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` display coordinates.
    """
    left = set(map(id, skip))
    polylines = [poly for artist in [*ax.lines, *ax.patches, *ax.collections]
                 if id(artist) not in left for poly in _artist_polylines(artist)]
    if not polylines:
        return np.zeros((0, 2))
    return np.vstack([densify(p, step) for p in polylines if len(p)])


def points_in_box(points: np.ndarray, box: Any, margin: float = 0.0) -> int:
    """How many ``points`` lie inside ``box`` ``(x0, y0, x1, y1)`` shrunk by ``margin``.

    Parameters
    ----------
    points : numpy.ndarray
        ``(n, 2)`` points.
    box : sequence of float
        The box, as ``Bbox.extents``.
    margin : float
        Taken off each side of the box (negative: added).

    Returns
    -------
    int
    """
    x0, y0, x1, y1 = (float(v) for v in box)
    inside = ((points[:, 0] > x0 + margin) & (points[:, 0] < x1 - margin)
              & (points[:, 1] > y0 + margin) & (points[:, 1] < y1 - margin))
    return int(inside.sum())
