"""Drawing so that a reader can read it: a set (a union of convex pieces) as one merged fill
with the outline of the union, a zoom inset on a set that is small in its axes, and disturbed
runs drawn as one translucent layer under the nominal path."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from matplotlib.patches import Polygon
from numpy.typing import ArrayLike

from .base import (
    ABSTRACT_COLOR,
    CONCRETE_COLOR,
    as_outputs,
    as_path,
    line_collection,
    region_outlines,
)
from .marks import drawn_points, points_in_box

__all__ = [
    "BACKDROP",
    "LayerOpacity",
    "blend",
    "fill_set",
    "plot_runs",
    "union_boundary",
    "inset_spot",
    "zoom_inset",
]



#: ``gid`` of a line drawn under others on purpose (:func:`plot_runs` with ``q_on_top=False``).
BACKDROP = "backdrop"


def blend(color: Any, alpha: float) -> tuple[float, float, float]:
    """The opaque colour that ``color`` at opacity ``alpha`` shows over white.

    Overlapping pieces filled with it do not show darker where they overlap (as translucent
    fills do), so a union drawn piece by piece reads as one set.

    Parameters
    ----------
    color
        Any matplotlib colour.
    alpha
        Opacity in ``[0, 1]``.

    Returns
    -------
    tuple of float
        RGB in ``[0, 1]``.
    """
    alpha = float(alpha)
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha: expected a number in [0, 1], got {alpha!r}")
    r, g, b = (float(alpha * c + (1.0 - alpha)) for c in to_rgb(color))
    return r, g, b


def _halfspaces(outline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals ``N`` and offsets ``c`` (``N p ≤ c`` inside) of a convex polygon."""
    edges = np.roll(outline, -1, axis=0) - outline
    area2 = float(np.sum(outline[:, 0] * np.roll(outline[:, 1], -1)
                         - np.roll(outline[:, 0], -1) * outline[:, 1]))
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) * (1.0 if area2 > 0 else -1.0)
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 0
    normals = normals[keep] / lengths[keep, None]
    return normals, np.einsum("ij,ij->i", normals, outline[keep])


def _covered(a: np.ndarray, b: np.ndarray, normals: np.ndarray, offsets: np.ndarray,
             tol: float) -> tuple[float, float] | None:
    """Parameter interval of the segment ``a + t (b − a)``, ``t ∈ [0, 1]``, inside a polygon."""
    num = offsets + tol - normals @ a
    den = normals @ (b - a)
    lo, hi = 0.0, 1.0
    parallel = np.abs(den) <= 1e-15
    if np.any(parallel & (num < 0)):
        return None
    t = num[~parallel] / den[~parallel]
    entering = den[~parallel] < 0
    if entering.any():
        lo = max(lo, float(t[entering].max()))
    if (~entering).any():
        hi = min(hi, float(t[~entering].min()))
    return (lo, hi) if hi > lo else None


def union_boundary(outlines: Sequence[np.ndarray]) -> list[np.ndarray]:
    """The boundary of a union of convex polygons, as segments (each ``(2, 2)``).

    An edge piece of one polygon belongs to the boundary of the union when the points just
    outside it (along its outward normal) lie in no polygon; edges shared by touching pieces
    and edges inside another piece are therefore left out.

    Parameters
    ----------
    outlines
        Convex polygons, each ``(m, 2)`` (vertex order either way, first vertex not repeated).

    Returns
    -------
    list of numpy.ndarray
        Segments ``[[x0, y0], [x1, y1]]``.
    """
    polygons = [np.asarray(o, dtype=float) for o in outlines if len(o) >= 3]
    if not polygons:
        return []
    scale = float(np.ptp(np.vstack(polygons), axis=0).max()) or 1.0
    shift, tol = 1e-7 * scale, 1e-9 * scale
    spaces = [_halfspaces(p) for p in polygons]
    segments: list[np.ndarray] = []
    for j, poly in enumerate(polygons):
        normals, _ = spaces[j]
        starts, ends = poly, np.roll(poly, -1, axis=0)
        keep = np.linalg.norm(ends - starts, axis=1) > 0
        for a, b, n in zip(starts[keep], ends[keep], normals, strict=True):
            cover = sorted(iv for i, (N, c) in enumerate(spaces) if i != j
                           if (iv := _covered(a + shift * n, b + shift * n, N, c, tol)))
            t = 0.0
            for lo, hi in [*cover, (1.0, 1.0)]:
                if lo > t + 1e-9:
                    segments.append(np.array([a + t * (b - a), a + lo * (b - a)]))
                t = max(t, hi)
    return segments


def fill_set(
    ax: Axes,
    region: Any,
    *,
    color: Any = "#ff7f0e",
    alpha: float = 0.45,
    fill: bool = True,
    edgecolor: Any = None,
    linewidth: float = 1.0,
    linestyle: Any = "-",
    hatch: str | None = None,
    zorder: float = 1.5,
    label: str | None = None,
    what: str = "set",
) -> int:
    """Draw a 2-D set (a union of convex pieces) as **one** set: a merged fill and its outline.

    The pieces are filled opaquely with ``color`` blended to ``alpha`` over white
    (:func:`blend`), so overlaps do not stack into a patchwork, and only the boundary of the
    union (:func:`union_boundary`) is outlined, not the edges between pieces. With
    ``fill=False`` the set is its outline (and ``hatch``, if given) only, for a set drawn over
    another one.

    Parameters
    ----------
    ax
        Axes to draw on.
    region
        Anything :func:`region_outlines` accepts (a union with ``pieces``, a polytope, …).
    color, alpha
        Fill colour and the opacity it imitates.
    fill
        Fill the set (else outline and hatch only).
    edgecolor, linewidth, linestyle
        The outline (default: ``color``).
    hatch
        Optional hatch pattern over the set, in ``edgecolor``.
    zorder
        Drawing order of the fill (the outline is drawn just above it).
    label
        Legend entry (a swatch with the fill, outline and hatch).
    what
        Name used in error messages.

    Returns
    -------
    int
        The number of convex pieces drawn.
    """
    outlines = region_outlines(region, what)
    edge = color if edgecolor is None else edgecolor
    face = blend(color, alpha) if fill else "none"
    for outline in outlines:
        if fill:
            ax.add_patch(Polygon(outline, closed=True, facecolor=face, edgecolor="none",
                                 linewidth=0.0, zorder=zorder))
        if hatch:
            ax.add_patch(Polygon(outline, closed=True, facecolor="none", edgecolor=edge,
                                 linewidth=0.0, hatch=hatch, zorder=zorder + 0.005))
    segments = union_boundary(outlines)
    if segments:
        ax.add_collection(LineCollection(segments, colors=[edge], linewidths=linewidth,
                                         linestyles=linestyle, zorder=zorder + 0.01))
    if label and outlines:
        at = np.repeat(outlines[0][:1], 3, axis=0)  # a swatch only: no area, no extent
        ax.add_patch(Polygon(at, closed=True, facecolor=face, edgecolor=edge,
                             linewidth=linewidth, linestyle=linestyle, hatch=hatch,
                             label=label))
    return len(outlines)


def zoom_inset(
    ax: Axes,
    region: Any,
    draw: Any,
    *,
    threshold: float = 0.15,
    size: float = 0.55,
) -> Axes | None:
    """A zoom inset on ``region`` when it is small in ``ax`` (a tightened target, say).

    Call it after the limits of ``ax`` are final. If the region's bounding box spans less than
    ``threshold`` of the axes' data range (in both directions), an inset of ``size`` (fraction
    of the axes) is placed in the corner away from the region, ``draw(inset)`` draws into it,
    its limits are set around the region and the zoomed rectangle is marked on ``ax``. The
    inset goes where it hides no line, outline or marker of ``ax`` (:func:`inset_spot`).

    Parameters
    ----------
    ax
        The axes showing the region at full scale.
    region
        Anything :func:`region_outlines` accepts; an empty region gets no inset.
    draw
        ``draw(inset_axes)``: draws the picture (again) into the inset.
    threshold
        Largest relative size that still counts as small.
    size
        Largest side of the inset as a fraction of the axes (smaller if no spot of this
        size is free).

    Returns
    -------
    matplotlib.axes.Axes or None
        The inset, or ``None`` if the region is not small (or empty).
    """
    outlines = region_outlines(region, "region")
    if not outlines:
        return None
    points = np.vstack(outlines)
    lo, hi = points.min(axis=0), points.max(axis=0)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ranges = np.array([abs(x1 - x0), abs(y1 - y0)])
    if np.any((hi - lo) >= threshold * ranges):
        return None
    centre = 0.5 * (lo + hi)
    corner, size = inset_spot(ax, lo, hi, size)
    inset = ax.inset_axes((corner[0], corner[1], size, size))
    draw(inset)
    half = max(0.8 * float((hi - lo).max()), 0.015 * float(ranges.max()))
    inset.set_xlim(centre[0] - half, centre[0] + half)
    inset.set_ylim(centre[1] - half, centre[1] + half)
    inset.set_aspect("equal", adjustable="box")
    inset.set_xticks([])
    inset.set_yticks([])
    inset.set_zorder(10)
    ax.indicate_inset_zoom(inset, edgecolor="0.25", linewidth=0.8)
    return inset


def inset_spot(ax: Axes, lo: np.ndarray, hi: np.ndarray,
               size: float) -> tuple[tuple[float, float], float]:
    """Where an inset on the data box ``[lo, hi]`` hides nothing drawn in ``ax``.

    Squares of side ``size``, then ``0.8·size``, ``0.65·size`` and ``0.5·size`` (fractions of
    the axes) on an 11 × 11 grid of positions are tried; the first size with a spot that holds
    no mark of the axes (:func:`~hierstl.plotting.marks.drawn_points`) and not the zoomed box
    wins, the spot farthest from the zoomed box among the free ones. If no spot is free, the
    smallest square that hides the fewest marks.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes, with final limits.
    lo, hi : numpy.ndarray
        Corners of the zoomed box, in data coordinates.
    size : float
        Largest side, as a fraction of the axes.

    Returns
    -------
    tuple
        Lower-left corner ``(x, y)`` and side, in axes fractions.
    """
    ax.apply_aspect()
    to_axes = ax.transData + ax.transAxes.inverted()
    marks = ax.transAxes.inverted().transform(drawn_points(ax, step=1.5))
    (bx0, by0), (bx1, by1) = to_axes.transform(np.array([lo, hi]))
    target = np.array([0.5 * (bx0 + bx1), 0.5 * (by0 + by1)])
    best: tuple[int, float, tuple[float, float], float] | None = None
    for side in (size, 0.8 * size, 0.65 * size, 0.5 * size):
        free = []
        for x in np.linspace(0.015, 0.985 - side, 11):
            for y in np.linspace(0.015, 0.985 - side, 11):
                box = (x - 0.01, y - 0.01, x + side + 0.01, y + side + 0.01)
                if box[0] < bx1 and bx0 < box[2] and box[1] < by1 and by0 < box[3]:
                    continue  # hides what it zooms on
                hidden = points_in_box(marks, box)
                far = float(np.linalg.norm(np.array([x, y]) + side / 2 - target))
                if hidden == 0:
                    free.append((far, (float(x), float(y))))
                if best is None or (hidden, -far) < best[:2]:
                    best = (hidden, -far, (float(x), float(y)), side)
        if free:
            return max(free)[1], side
    assert best is not None  # the grid is never empty
    return best[2], best[3]


class LayerOpacity:
    """An ``agg_filter`` that makes a rendered artist translucent as one layer.

    Parameters
    ----------
    alpha
        Opacity in ``[0, 1]`` applied to the artist's rendered image.
    """

    def __init__(self, alpha: float) -> None:
        blend("black", alpha)  # the same range check
        self.alpha = float(alpha)

    def __call__(self, image: ArrayLike, dpi: float) -> tuple[np.ndarray, float, float]:
        out = np.array(image, copy=True)
        out[..., 3] *= self.alpha
        return out, 0, 0


def plot_runs(
    ax: Axes,
    y: Any,
    q: Any,
    *,
    y_label: str | None = None,
    q_label: str | None = "q",
    y_color: Any = CONCRETE_COLOR,
    q_color: Any = ABSTRACT_COLOR,
    y_width: float = 0.7,
    q_width: float = 1.6,
    y_alpha: float = 0.6,
    q_on_top: bool = True,
) -> tuple[LineCollection, Any]:
    """Disturbed runs ``y`` drawn **under** the nominal (abstract) path ``q`` in the plane.

    The runs are one translucent layer (the opacity ``y_alpha`` is applied to the layer as a
    whole, so a hundred overlapping runs do not add up to an opaque band) and ``q`` a line of
    its own colour on top (higher ``zorder``), narrower than the band of runs around it: ``q``
    shows the colour its legend shows, and the runs' spread stays visible on both sides of it.
    ``q``'s start is a dot above all. (In vector output the runs' layer is rasterized.)

    Parameters
    ----------
    ax
        Axes to draw on.
    y
        ``(B, T, 2)`` (or ``(T, 2)``) disturbed runs.
    q
        ``(T', 2)`` nominal path.
    y_label, q_label
        Legend entries (default for ``y``: ``"y (B runs)"``).
    y_color, q_color
        Colours of the runs and of the path.
    y_width, q_width
        Line widths.
    y_alpha
        Opacity of the runs' layer.
    q_on_top
        Draw ``q`` over the runs (default). ``False`` draws it under them, as a wide backdrop
        (a grey reference the runs follow), marked ``gid="backdrop"`` so that the readability
        check does not take it for a line hidden by mistake.

    Returns
    -------
    tuple
        The runs' :class:`~matplotlib.collections.LineCollection` and ``q``'s line.
    """
    y_arr = as_outputs(y, "y", None)
    q_arr = as_path(q, "q", None)
    (path,) = ax.plot(q_arr[:, 0], q_arr[:, 1], color=q_color, linewidth=q_width,
                      zorder=4 if q_on_top else 2.9,
                      solid_capstyle="round", label=q_label,
                      gid=None if q_on_top else BACKDROP)
    label = f"y ({y_arr.shape[0]} runs)" if y_label is None else y_label
    runs = line_collection(ax, y_arr[..., 0], y_arr[..., 1], colors=y_color,
                           linewidths=y_width, zorder=3, label=label)
    runs.set_agg_filter(LayerOpacity(y_alpha))
    ax.plot(*q_arr[0], marker="o", color=q_color, markeredgecolor="black", markersize=5,
            zorder=5)
    return runs, path
