"""Drawing primitives of the figures: colours, :class:`DisplayFigure`, argument checks of arrays,
regions and workspaces, the ε-tube, tightened regions and saving (the paper's style: concrete
outputs **y** light blue, abstract output **q** red, ``U`` bounds blue and ``U′`` bounds black
dashed, workspace outlined, obstacles grey, targets green)."""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from matplotlib.text import Annotation

from hierstl._validation import (
    as_float_array,
    check_finite,
    output_directory,
    positive_precision,
)

from .marks import drawn_points, points_in_box

__all__ = [
    "ABSTRACT_COLOR",
    "CONCRETE_COLOR",
    "CIRCLE_POINTS",
    "COLUMN_WIDTH",
    "DisplayFigure",
    "RegionLabels",
    "FONT_PT",
    "PAGE_WIDTH",
    "U_BOUND_COLOR",
    "V_BOUND_COLOR",
    "as_box_bounds",
    "as_outputs",
    "as_path",
    "box_overlap",
    "convex_order",
    "distance_to_path",
    "duration_text",
    "line_collection",
    "new_figure",
    "place_labels",
    "plot_tube",
    "plot_workspace",
    "region_outlines",
    "region_style",
    "save_figure",
    "tightened_regions",
]

HAlign = Literal["left", "center", "right"]
VAlign = Literal["bottom", "center", "top"]

#: Light blue of the paper's concrete output lines **y** and inputs **u**.
CONCRETE_COLOR = "#7fbfea"
#: Red of the paper's abstract output line **q** and inputs **v**.
ABSTRACT_COLOR = "#d62728"
U_BOUND_COLOR = "#1f5fbf"
V_BOUND_COLOR = "black"
CIRCLE_POINTS = 128
#: Width in inches of the book's content column (sphinx-book-theme, at 96 CSS pixels per inch).
COLUMN_WIDTH = 7.0
#: Width in inches of a page-wide figure: a little narrower than the column, so that with the
#: tight bounding box it is shown at its own size (a wider figure is scaled down, and its fonts).
PAGE_WIDTH = 6.8
#: Font size in points of legends, panel titles and annotations (the smallest text of a figure).
FONT_PT = 9.0


class DisplayFigure(Figure):
    """A matplotlib figure that Jupyter/IPython displays as a PNG under any backend.

    IPython looks for ``_repr_png_`` when no formatter is registered for the type; ``pyplot``'s
    inline backend registers one for :class:`~matplotlib.figure.Figure` (it then takes
    precedence, and the figure is still shown exactly once).

    Parameters
    ----------
    figsize, dpi, facecolor, edgecolor, linewidth, frameon
        As for :class:`matplotlib.figure.Figure` (the constructor is inherited unchanged).
    subplotpars, tight_layout, constrained_layout, layout, **kwargs
        As for :class:`matplotlib.figure.Figure`.
    """

    def _repr_png_(self) -> bytes:
        buffer = io.BytesIO()
        self.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
        return buffer.getvalue()


def new_figure(figsize: tuple[float, float], **kwargs: Any) -> DisplayFigure:
    """A :class:`DisplayFigure` with constrained layout (the figures of this module).

    Parameters
    ----------
    figsize
        Width and height in inches.
    **kwargs
        Passed to :class:`matplotlib.figure.Figure`.

    Returns
    -------
    DisplayFigure
    """
    kwargs.setdefault("layout", "constrained")
    return DisplayFigure(figsize=figsize, **kwargs)


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------


def as_outputs(y: Any, name: str, n_steps: int | None) -> np.ndarray:
    """Return ``y`` as ``(B, T, 2)``; accepts ``(T, 2)`` for a single realization."""
    arr = as_float_array(y, name)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise ValueError(f"{name}: expected shape (B, T, 2) or (T, 2), got {np.shape(y)}")
    if n_steps is not None and arr.shape[1] != n_steps:
        raise ValueError(f"{name}: has {arr.shape[1]} samples, expected {n_steps}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name}: empty array of shape {arr.shape}")
    check_finite(arr, name)
    return arr


def as_path(q: Any, name: str, n_steps: int | None, width: int = 2) -> np.ndarray:
    arr = as_float_array(q, name)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name}: expected shape (T, {width}), got {arr.shape}")
    if n_steps is not None and arr.shape[0] != n_steps:
        raise ValueError(f"{name}: has {arr.shape[0]} samples, expected {n_steps}")
    check_finite(arr, name)
    return arr


def as_box_bounds(bounds: Any, name: str, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds per input component.

    Accepts a pair ``(lo, hi)`` of length-``dim`` arrays (scalars broadcast), or a set with
    ``vertices()`` (then the bounds are its bounding box — exact for boxes, an outer
    approximation otherwise).
    """
    if hasattr(bounds, "vertices"):
        verts = bounds.vertices() if callable(bounds.vertices) else bounds.vertices
        verts = as_float_array(verts, f"{name}.vertices()")
        if verts.ndim != 2 or verts.shape[1] != dim or verts.shape[0] == 0:
            raise ValueError(f"{name}: vertices of shape {verts.shape}, expected (m, {dim})")
        return verts.min(axis=0), verts.max(axis=0)
    try:
        lo, hi = bounds
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected (lo, hi) or a set with vertices()") from exc
    lo = np.broadcast_to(as_float_array(lo, f"{name}[0]"), (dim,)).copy()
    hi = np.broadcast_to(as_float_array(hi, f"{name}[1]"), (dim,)).copy()
    check_finite(lo, f"{name}[0]")
    check_finite(hi, f"{name}[1]")
    if (lo > hi).any():
        i = int(np.argmax(lo > hi))
        raise ValueError(f"{name}: lower bound {lo[i]} > upper bound {hi[i]} in component {i}")
    return lo, hi


# --------------------------------------------------------------------------------------------
# regions
# --------------------------------------------------------------------------------------------


def convex_order(vertices: np.ndarray) -> np.ndarray:
    """Order the vertices of a convex polygon counter-clockwise around their mean."""
    centre = vertices.mean(axis=0)
    angles = np.arctan2(vertices[:, 1] - centre[1], vertices[:, 0] - centre[0])
    return vertices[np.argsort(angles, kind="stable")]


def region_outlines(region: Any, name: str = "region") -> list[np.ndarray]:
    """Closed 2-D outlines (each ``(m, 2)``, first vertex not repeated) of a region.

    Parameters
    ----------
    region
        One of: an ``(m, 2)`` array of polygon vertices **in drawing order**; an object with a
        ``pieces`` attribute (a union, e.g. :class:`hierstl.sets.PolytopeUnion`), outlined piece
        by piece; an object with ``vertices()`` (a convex polytope, e.g.
        :class:`hierstl.sets.Polytope`; vertices are ordered by angle around their mean); or an
        object with ``center`` and ``radius`` (a Euclidean ball, drawn as a 128-gon).
    name
        Used in error messages.

    Returns
    -------
    list of numpy.ndarray
        One outline per convex piece (empty for an empty set).
    """
    if isinstance(region, np.ndarray | list | tuple):
        verts = as_float_array(region, name)
        if verts.ndim != 2 or verts.shape[1] != 2:
            raise ValueError(f"{name}: expected polygon vertices (m, 2), got {verts.shape}")
        check_finite(verts, name)
        return [verts] if verts.shape[0] else []
    if hasattr(region, "pieces"):
        outlines: list[np.ndarray] = []
        for i, piece in enumerate(region.pieces):
            outlines.extend(region_outlines(piece, f"{name}.pieces[{i}]"))
        return outlines
    if hasattr(region, "vertices"):
        verts = region.vertices() if callable(region.vertices) else region.vertices
        verts = as_float_array(verts, f"{name}.vertices()")
        if verts.size == 0:
            return []
        if verts.ndim != 2 or verts.shape[1] != 2:
            raise ValueError(f"{name}: only 2-D regions can be drawn, vertices have {verts.shape}")
        check_finite(verts, f"{name}.vertices()")
        return [convex_order(verts)]
    if hasattr(region, "center") and hasattr(region, "radius"):
        centre = as_float_array(region.center, f"{name}.center").reshape(-1)
        if centre.shape != (2,):
            raise ValueError(f"{name}: only 2-D balls can be drawn, centre shape {centre.shape}")
        theta = np.linspace(0.0, 2.0 * np.pi, CIRCLE_POINTS, endpoint=False)
        circle = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        return [centre + float(region.radius) * circle]
    raise TypeError(
        f"{name}: cannot outline a {type(region).__name__}; pass an (m, 2) vertex array, a set "
        "with vertices(), a union with .pieces, or a ball with center and radius"
    )


def region_style(name: str) -> dict[str, Any]:
    """Default drawing style for a named region, following Fig. 1 of the paper.

    ``X…`` (the workspace) is an outline, ``O…`` (obstacles) grey, anything else (targets such as
    ``S1``, ``S2``) green.

    Parameters
    ----------
    name
        The region's name (only its first letter matters, case-insensitively).

    Returns
    -------
    dict
        Keyword arguments of :class:`matplotlib.patches.Polygon`.
    """
    if name.upper().startswith("X"):
        return {"facecolor": "none", "edgecolor": "black", "linewidth": 1.5, "zorder": 1}
    if name.upper().startswith("O"):
        return {"facecolor": "0.6", "edgecolor": "0.35", "linewidth": 1.0, "zorder": 2}
    return {"facecolor": "#2ca02c", "edgecolor": "#1a7a1a", "alpha": 0.55, "linewidth": 1.0,
            "zorder": 2}


def plot_workspace(
    ax: Axes,
    regions: Mapping[str, Any],
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    labels: bool = True,
) -> Axes:
    """Draw named 2-D regions (workspace, obstacles, targets) on ``ax``.

    Parameters
    ----------
    ax
        Matplotlib axes to draw on.
    regions
        ``name -> region``; a region is anything :func:`region_outlines` accepts. Objects it
        cannot outline but that have ``plot(ax, **kw)`` are drawn by their own method.
    styles
        Optional ``name -> patch keyword arguments`` overriding :func:`region_style`.
    labels
        Write each name at the centre of its pieces (above, below or beside them where the centre
        would hide another label or a line, decided when the figure is drawn:
        :class:`RegionLabels`).

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, with equal aspect ratio.
    """
    if not isinstance(regions, Mapping):
        raise TypeError(f"regions: expected a mapping name -> region, got {type(regions).__name__}")
    styles = styles or {}
    named: list[tuple[str, np.ndarray]] = []
    for name, region in regions.items():
        style = {**region_style(str(name)), **styles.get(name, {})}
        try:
            outlines = region_outlines(region, f"regions[{name!r}]")
        except TypeError:
            if hasattr(region, "plot"):
                region.plot(ax, **style)
                continue
            raise
        for outline in outlines:
            ax.add_patch(Polygon(outline, closed=True, **style))
        if labels and outlines and not str(name).upper().startswith("X"):
            named.append((str(name), np.vstack(outlines)))
    if named:
        texts = [ax.annotate(name, outline.mean(axis=0), xytext=(0.0, 0.0),
                             textcoords="offset points", ha="center", va="center",
                             fontsize=FONT_PT, zorder=6) for name, outline in named]
        ax.add_artist(RegionLabels([(t, o) for t, (_, o) in zip(texts, named, strict=True)]))
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    return ax


class RegionLabels(Artist):
    """Places the region labels of one axes when the axes are drawn (:func:`place_labels`).

    Added by :func:`plot_workspace` below the labels' z-order, so that it runs in the same draw
    as the labels, with the final axes limits, layout and renderer: a label is moved only where,
    as drawn, it would hide another.

    Parameters
    ----------
    labels : sequence of (matplotlib.text.Annotation, numpy.ndarray)
        The labels (``ax.annotate`` texts) and the outlines, ``(k, 2)`` vertex arrays, they name.
    """

    def __init__(self, labels: Sequence[tuple[Annotation, np.ndarray]]) -> None:
        super().__init__()
        self.labels = list(labels)
        self.set_zorder(min((t.get_zorder() for t, _ in self.labels), default=6) - 0.01)

    def draw(self, renderer: Any) -> None:
        if isinstance(self.axes, Axes) and self.get_visible():
            place_labels(self.axes, self.labels, renderer)


def place_labels(ax: Axes, labels: Sequence[tuple[Annotation, np.ndarray]],
                 renderer: Any) -> None:
    """Put each label where it hides neither a label nor a line, an outline or a marker.

    Labels are placed in order, each at the first of: the centre of its outline, above its top
    edge, below its bottom edge, right of it, left of it and at its four corners, outside (all
    but the centre only if the label stays inside the axes) where its box overlaps no label
    already placed and covers no mark of the axes
    (:func:`~hierstl.plotting.marks.drawn_points`: its own outline too, when the label does not
    fit inside it). Where every spot hides something, at the one that overlaps the placed
    labels least, then covers the fewest marks.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    labels : sequence of (matplotlib.text.Annotation, numpy.ndarray)
        The labels and their outlines.
    renderer : matplotlib.backend_bases.RendererBase
        The renderer of the draw in progress (boxes are measured with it).
    """
    frame = ax.bbox
    marks = drawn_points(ax)
    placed: list[Any] = []
    for text, outline in labels:
        if not text.get_visible():
            continue  # hidden labels have no extent: they keep their place
        (x0, y0), (x1, y1) = outline.min(axis=0), outline.max(axis=0)
        cx, cy = outline.mean(axis=0)
        best = None
        spots: list[tuple[tuple[float, float], HAlign, VAlign, tuple[float, float]]] = [
            ((cx, cy), "center", "center", (0.0, 0.0)),
            ((cx, y1), "center", "bottom", (0.0, 2.0)),
            ((cx, y0), "center", "top", (0.0, -2.0)),
            ((x1, cy), "left", "center", (2.0, 0.0)),
            ((x0, cy), "right", "center", (-2.0, 0.0)),
            ((x1, y1), "left", "bottom", (1.0, 1.0)),
            ((x0, y1), "right", "bottom", (-1.0, 1.0)),
            ((x1, y0), "left", "top", (1.0, -1.0)),
            ((x0, y0), "right", "top", (-1.0, -1.0))
        ]
        for xy, ha, va, lift in spots:
            text.xy, text.xyann = xy, lift
            text.set_horizontalalignment(ha)
            text.set_verticalalignment(va)
            box = text.get_window_extent(renderer)
            inside = (frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0
                      and box.y1 <= frame.y1)
            if not inside and lift != (0.0, 0.0):
                continue
            hidden = sum(math.prod(box_overlap(box.extents, other.extents)) for other in placed)
            score = (hidden, points_in_box(marks, box.extents, -1.5))
            if best is None or score < best[0]:
                best = (score, xy, ha, va, lift, box)
            if score == (0.0, 0):
                break
        assert best is not None  # the centre is always a candidate
        _, xy, ha, va, lift, box = best
        text.xy, text.xyann = xy, lift
        text.set_horizontalalignment(ha)
        text.set_verticalalignment(va)
        placed.append(box)


def box_overlap(a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    """Width and height of the intersection of two boxes ``(x0, y0, x1, y1)`` (0 if apart).

    Parameters
    ----------
    a, b : sequence of float
        The boxes, as ``Bbox.extents``.

    Returns
    -------
    tuple of float
        ``(width, height)`` of the common part, each ``≥ 0``.
    """
    width = min(a[2], b[2]) - max(a[0], b[0])
    height = min(a[3], b[3]) - max(a[1], b[1])
    return max(width, 0.0), max(height, 0.0)


# --------------------------------------------------------------------------------------------


# Figures 1–4
# --------------------------------------------------------------------------------------------


def line_collection(ax: Axes, x: np.ndarray, ys: np.ndarray, **kw: Any) -> LineCollection:
    """Add ``len(ys)`` polylines (``x`` shared, or per line) as a single LineCollection."""
    if x.ndim == 1:
        segs = np.stack([np.broadcast_to(x, ys.shape), ys], axis=-1)
    else:
        segs = np.stack([x, ys], axis=-1)
    collection = LineCollection(list(segs), **kw)
    ax.add_collection(collection)
    ax.autoscale_view()
    return collection


def tightened_regions(regions: Mapping[str, Any], eps: float) -> dict[str, Any]:
    """The regions of the tightened formula φ^ε, for polytope regions ``{y : A y ≤ b}``.

    With unit facet normals (as :class:`hierstl.sets.Polytope` stores them) the predicate
    ``g(y) = min_i (b_i − A_i y)`` tightened to ``g ≥ ε`` is ``A y ≤ b − ε`` (the workspace ``X…``
    and the targets shrink), and ``¬O`` tightened to ``−g ≥ ε`` keeps ``y`` outside
    ``A y ≤ b + ε`` (obstacles ``O…`` grow facet-wise). Names get a ``^ε`` suffix.

    Parameters
    ----------
    regions
        ``name -> Polytope`` (anything with ``A``, ``b`` and a constructor ``type(P)(A, b)``).
    eps
        The precision ε > 0.

    Returns
    -------
    dict
        ``name + "^ε" -> tightened polytope``; regions that are empty after tightening are left
        out.

    Raises
    ------
    TypeError
        If a region has no ``A``/``b`` (only polytopes can be tightened facet-wise here).
    """
    eps = positive_precision(eps)
    out = {}
    for name, region in regions.items():
        if not (hasattr(region, "A") and hasattr(region, "b")):
            raise TypeError(f"regions[{name!r}]: expected a polytope with A and b, got "
                            f"{type(region).__name__}")
        A = np.asarray(region.A, dtype=float)
        norms = np.linalg.norm(A, axis=1)
        shift = eps * norms if str(name).upper().startswith("O") else -eps * norms
        tightened = type(region)(A, np.asarray(region.b, dtype=float) + shift)
        if hasattr(tightened, "is_empty") and tightened.is_empty():
            continue
        out[f"{name}^ε"] = tightened
    return out


def distance_to_path(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Euclidean distance of every point ``(N, 2)`` to the polyline ``path`` ``(T, 2)``."""
    if len(path) == 1:
        return np.linalg.norm(points - path[0], axis=1)
    a, b = path[:-1], path[1:]
    ab = b - a
    length2 = np.maximum((ab**2).sum(axis=1), 1e-300)
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 4096):  # bounded memory: 4096 points × T segments
        pts = points[start:start + 4096, None, :]
        t = np.clip(((pts - a) * ab).sum(axis=2) / length2, 0.0, 1.0)
        d = np.linalg.norm(pts - (a + t[..., None] * ab), axis=2).min(axis=1)
        best[start:start + 4096] = d
    return best


def plot_tube(ax: Axes, q: Any, eps: float, *, resolution: int = 400, **style: Any) -> Axes:
    """Shade the ε-tube ``{y : min_k ‖y − q(t)‖ ≤ ε}`` around the polyline ``q`` on ``ax``.

    The tube around the piecewise-linear path (it contains the balls around every sample
    ``q_k``) is drawn as a filled contour of the distance on a ``resolution``-point grid along the
    longer side.

    Parameters
    ----------
    ax
        Axes to draw on.
    q
        ``(T, 2)`` path.
    eps
        Tube radius ε > 0.
    resolution
        Grid points along the longer side of the tube's bounding box (at least 16).
    **style
        ``color``, ``alpha``, ``label``, ``zorder`` of the shading.

    Returns
    -------
    matplotlib.axes.Axes
    """
    path = as_path(q, "q", None)
    eps = positive_precision(eps)
    if resolution < 16:
        raise ValueError(f"resolution: expected >= 16, got {resolution!r}")
    lo, hi = path.min(axis=0) - 1.2 * eps, path.max(axis=0) + 1.2 * eps
    step = float((hi - lo).max()) / resolution
    xs = np.arange(lo[0], hi[0] + step, step)
    ys = np.arange(lo[1], hi[1] + step, step)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    dist = distance_to_path(grid, path).reshape(len(ys), len(xs))
    color = style.pop("color", ABSTRACT_COLOR)
    alpha = style.pop("alpha", 0.18)
    label = style.pop("label", None)
    zorder = style.pop("zorder", 2.5)
    if style:
        raise TypeError(f"plot_tube: unexpected style keywords {sorted(style)}")
    ax.contourf(xs, ys, dist, levels=[0.0, eps], colors=[color], alpha=alpha, zorder=zorder)
    if label:
        ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, facecolor=color, alpha=alpha,
                             edgecolor="none", label=label))
    return ax


def duration_text(seconds: float, *, sep: str = "\n") -> str:
    """A duration in at most three digits and its unit (µs, ms or s), for a small cell.

    ``0.0000078`` → ``"7.8␤µs"``, ``0.17`` → ``"170␤ms"``, ``2.5`` → ``"2.5␤s"`` (``sep``
    between number and unit: a line break by default, so that a cell is three digits wide).

    Parameters
    ----------
    seconds : float
        The duration (≥ 0, finite).
    sep : str
        Between the number and the unit.

    Returns
    -------
    str
    """
    value = float(seconds)
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"seconds: expected a finite duration >= 0, got {seconds!r}")
    for scale, unit in ((1e-3, "µs"), (1.0, "ms"), (1e3, "s")):
        shown = value * 1e3 / scale
        if shown < 999.5 or unit == "s":
            number = f"{shown:.1f}" if shown < 9.95 else f"{shown:.0f}"
            return f"{number}{sep}{unit}"
    raise AssertionError("unreachable")  # the loop returns at "s"


def save_figure(
    fig: Figure, stem: str, directory: str | Path, formats: Sequence[str] = ("png", "svg"),
    dpi: int = 150,
) -> list[Path]:
    """Write ``fig`` as ``directory/stem.png`` and ``directory/stem.svg`` (reproducible metadata).

    Parameters
    ----------
    fig
        The figure.
    stem
        File name without extension (no directory separators).
    directory
        Created if missing.
    formats
        File formats, each understood by :meth:`matplotlib.figure.Figure.savefig`.
    dpi
        Resolution of raster formats.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of ``formats``.
    """
    if not isinstance(fig, Figure):
        raise TypeError(f"fig: expected a matplotlib Figure, got {type(fig).__name__}")
    if not stem or Path(stem).name != stem:
        raise ValueError(f"stem: expected a bare file name, got {stem!r}")
    out = output_directory(directory)
    paths = []
    for fmt in formats:
        path = out / f"{stem}.{fmt}"
        metadata = {"Date": None} if fmt in {"svg", "pdf"} else None
        if fmt == "svg":
            import matplotlib

            with matplotlib.rc_context({"svg.hashsalt": stem}):
                fig.savefig(path, format=fmt, dpi=dpi, metadata=metadata)
        else:
            fig.savefig(path, format=fmt, dpi=dpi, metadata=metadata)
        paths.append(path)
    return paths

