"""Can a reader read a figure at the size the book shows it? Font sizes and raw TeX, measured.

The book shows a figure as the PNG its notebook displays (``dpi`` 100, tight bounding box), one
image pixel per CSS pixel, scaled down to the content column when it is wider
(:data:`~hierstl.plotting.base.COLUMN_WIDTH` inches at 96 CSS pixels per inch). A text of ``f``
points is then shown at ``f · 100/96 · scale`` CSS points. :func:`readability_problems` renders
the figure that way, records every text matplotlib actually draws (tick labels, legends,
titles, annotations, insets) and lists those shown smaller than the limit, and those with a
TeX-like fragment (``^{``, ``_{``, ``\\varphi``, ``y_k``) outside ``$…$`` — mathtext that was
meant but not typeset — and the labels written into one axes (``ax.text``, ``ax.annotate``)
whose drawn boxes overlap, so that one hides the other.

:func:`layout_problems` looks at the rendered pixels for what hides data or misleads:

* a label, a legend or a zoom inset drawn over lines, outlines or markers (the figure is drawn
  a second time without them, with the same layout, and the pixels under each are checked for
  marks: a uniform fill under a label is fine, an edge or a line is not);
* a labelled line (the reference signal **q**, say) that shows in another colour than its own
  (and its legend's) because other artists are drawn over it (unless it is marked as a
  backdrop, :data:`~hierstl.plotting.overlays.BACKDROP`);
* identifiers in snake_case as axis labels or tick labels (``total_seconds``, ``reach_avoid``);
* a figure whose panels have numbered axes but no axis label at all.
"""

from __future__ import annotations

import io
import re
import struct
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backend_bases import RendererBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex, to_rgb
from matplotlib.figure import Figure
from matplotlib.inset import InsetIndicator
from matplotlib.lines import Line2D
from matplotlib.text import Text

from .base import COLUMN_WIDTH, box_overlap
from .marks import densify
from .overlays import BACKDROP

__all__ = ["ShownText", "layout_problems", "overlapping_labels", "readability_problems",
           "shown_texts"]

#: Resolution of the PNG a notebook displays (``DisplayFigure._repr_png_``, matplotlib's inline
#: backend with the default ``figure.dpi``).
DISPLAY_DPI = 100.0
#: CSS pixels per inch.
CSS_DPI = 96.0
_TEX_LIKE = re.compile(r"\^\S|_\{|(?<![A-Za-z0-9])[A-Za-z]_\w(?!\w)|\\[A-Za-z]+")
_UNESCAPED_DOLLAR = re.compile(r"(?<!\\)\$")


@dataclass(frozen=True)
class ShownText:
    """A text as the page shows it: its string and its size in CSS points.

    Parameters
    ----------
    text : str
        The string drawn.
    points : float
        Its size at the size the book shows the figure, in CSS points.
    label_of : int or None
        ``id`` of the axes when the text is a label written into them (``ax.text``,
        ``ax.annotate``), else ``None`` (ticks, titles, legends).
    box : tuple of float or None
        Its drawn extent ``(x0, y0, x1, y1)`` in display pixels, for a label.
    """

    text: str
    points: float
    label_of: int | None = None
    box: tuple[float, float, float, float] | None = None


def _png_width(png: bytes) -> int:
    return struct.unpack(">I", png[16:20])[0]


def outside_math(text: str) -> str:
    """The parts of ``text`` outside ``$…$`` (mathtext) spans, joined by spaces."""
    return " ".join(_UNESCAPED_DOLLAR.split(text)[::2])


def shown_texts(fig: Figure, *, column_inches: float = COLUMN_WIDTH) -> list[ShownText]:
    """Every text drawn in ``fig`` with its size at the size the book shows the figure.

    Parameters
    ----------
    fig
        The figure.
    column_inches
        Width of the content column the figure is shown in.

    Returns
    -------
    list of ShownText
    """
    # by text, the last drawing wins (a tight bounding box draws the figure twice)
    drawn: dict[int, tuple[Text, int | None, tuple[float, float, float, float] | None]] = {}
    original = Text.draw

    def recording_draw(self: Artist, renderer: RendererBase) -> None:
        original(self, renderer)
        if isinstance(self, Text) and self.get_visible() and self.get_text().strip():
            ax = self.axes
            if ax is not None and self in ax.texts:
                extent = self.get_window_extent(renderer)
                drawn[id(self)] = (self, id(ax), (extent.x0, extent.y0, extent.x1, extent.y1))
            else:
                drawn[id(self)] = (self, None, None)

    buffer = io.BytesIO()
    Text.draw = recording_draw  # type: ignore[method-assign]  # patched while drawing
    try:
        fig.savefig(buffer, format="png", dpi=DISPLAY_DPI, bbox_inches="tight")
    finally:
        Text.draw = original  # type: ignore[method-assign]  # restored
    scale = min(1.0, column_inches * CSS_DPI / _png_width(buffer.getvalue()))
    factor = DISPLAY_DPI / CSS_DPI * scale
    return [ShownText(t.get_text(), float(t.get_fontsize()) * factor, axes, box)
            for t, axes, box in drawn.values()]


#: Boxes that share less than this (display pixels, in either direction) do not hide each
#: other's glyphs: a text box includes the font's ascent and descent above and below them.
OVERLAP_PIXELS = 2.0


def overlapping_labels(shown: list[ShownText]) -> list[tuple[str, str]]:
    """The pairs of labels of one axes whose drawn boxes overlap (by more than
    :data:`OVERLAP_PIXELS` both ways).

    Parameters
    ----------
    shown : list of ShownText
        What :func:`shown_texts` recorded.

    Returns
    -------
    list of tuple of str
        ``(first, second)`` label strings, in drawing order.
    """
    labels = [(t.text, t.label_of, t.box) for t in shown
              if t.label_of is not None and t.box is not None]
    return [(a, b) for i, (a, axes_a, box_a) in enumerate(labels)
            for b, axes_b, box_b in labels[i + 1:]
            if axes_a == axes_b and min(box_overlap(box_a, box_b)) > OVERLAP_PIXELS]


def readability_problems(fig: Figure, *, min_points: float = 9.0,
                         column_inches: float = COLUMN_WIDTH) -> list[str]:
    """What a reader cannot read in ``fig`` at its shown size (module docstring).

    Parameters
    ----------
    fig
        The figure.
    min_points
        Smallest font size (CSS points) at the shown size.
    column_inches
        Width of the content column.

    Returns
    -------
    list of str
        One line per problem; empty if there is none.
    """
    problems = []
    texts = shown_texts(fig, column_inches=column_inches)
    for shown in texts:
        if shown.points < min_points - 1e-9:
            problems.append(f"{shown.text!r}: {shown.points:.1f} pt at the shown size "
                            f"(< {min_points:g})")
        if _TEX_LIKE.search(outside_math(shown.text)):
            problems.append(f"{shown.text!r}: TeX-like fragment outside $…$")
    for first, second in overlapping_labels(texts):
        problems.append(f"{first!r} and {second!r}: labels overlap")
    return problems + layout_problems(fig)


#: A pixel is a mark when a channel differs by more than this from the median colour of the
#: box it is in (a thin grey grid line, antialiased, stays below it; an outline does not).
MARK_CONTRAST = 0.35
#: Fewest mark pixels under a box that count as hiding something.
MARK_PIXELS = 4
#: A line shows its own colour where no channel of the pixel at its centre differs by this
#: much (antialiasing lightens the centre of a 1.5 pt line by up to about 0.21).
COLOUR_TOLERANCE = 0.25
_SNAKE = re.compile(r"(?<![\\\w])[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)+(?!\w)")


@contextmanager
def _agg_canvas(fig: Figure) -> Iterator[FigureCanvasAgg]:
    """``fig`` on an Agg canvas at :data:`DISPLAY_DPI`; its canvas and dpi restored after."""
    canvas, dpi = fig.canvas, fig.dpi
    agg = FigureCanvasAgg(fig)
    fig.set_dpi(DISPLAY_DPI)
    try:
        yield agg
    finally:
        fig.set_dpi(dpi)
        fig.set_canvas(canvas)


def _pixels(canvas: FigureCanvasAgg) -> np.ndarray:
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].astype(float) / 255.0


def mark_pixels(image: np.ndarray, box: Any, margin: float = 1.0) -> int:
    """Pixels of ``image`` inside ``box`` (display pixels, origin bottom left) that are marks.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` RGB in ``[0, 1]``, first row at the top.
    box : sequence of float
        ``(x0, y0, x1, y1)``.
    margin : float
        Taken off each side of the box (antialiased borders of the box itself).

    Returns
    -------
    int
        Pixels differing from the box's median colour by more than :data:`MARK_CONTRAST`.
    """
    height, width = image.shape[:2]
    x0, y0, x1, y1 = (float(v) for v in box)
    c0, c1 = max(int(np.ceil(x0 + margin)), 0), min(int(np.floor(x1 - margin)), width)
    r0, r1 = max(int(np.ceil(height - y1 + margin)), 0), min(int(np.floor(height - y0 - margin)),
                                                             height)
    if c1 <= c0 or r1 <= r0:
        return 0
    patch = image[r0:r1, c0:c1].reshape(-1, 3)
    median = np.median(patch, axis=0)
    return int((np.abs(patch - median).max(axis=1) > MARK_CONTRAST).sum())


def _covers(fig: Figure, canvas: FigureCanvasAgg) -> list[tuple[str, Artist, Any]]:
    """What may hide data: labels in axes, legends and insets, as ``(what, artist, box)``."""
    renderer = canvas.get_renderer()
    found: list[tuple[str, Artist, Any]] = []
    for ax in fig.axes:
        for text in ax.texts:
            if text.get_visible() and text.get_text().strip():
                found.append((f"label {text.get_text()!r}", text,
                              text.get_window_extent(renderer).extents))
        for child in ax.child_axes:
            if child.get_visible():
                found.append((f"zoom inset in {_axes_name(ax)}", child, child.bbox.extents))
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            found.append((f"legend of {_axes_name(ax)}", legend,
                          legend.get_window_extent(renderer).extents))
    for legend in fig.legends:
        found.append(("figure legend", legend, legend.get_window_extent(renderer).extents))
    return found


def _axes_name(ax: Axes) -> str:
    title = ax.get_title() or ax.get_title("left")
    return f"axes {title!r}" if title else "an axes"


def _hidden_marks(fig: Figure, canvas: FigureCanvasAgg) -> list[str]:
    """Labels, legends and insets over marks: drawn again without them, same layout."""
    covers = _covers(fig, canvas)
    hide: list[Artist] = [artist for _, artist, _ in covers]
    hide += [a for ax in fig.axes for a in ax.artists if isinstance(a, InsetIndicator)]
    shown = [a.get_visible() for a in hide]
    engine = fig.get_layout_engine()
    fig.set_layout_engine("none")
    for artist in hide:
        artist.set_visible(False)
    try:
        bare = _pixels(canvas)
    finally:
        for artist, visible in zip(hide, shown, strict=True):
            artist.set_visible(visible)
        fig.set_layout_engine(engine)
    return [f"{what}: drawn over {n} px of lines, outlines or markers"
            for what, _, box in covers if (n := mark_pixels(bare, box)) >= MARK_PIXELS]


def _line_samples(line: Line2D, ax: Axes) -> np.ndarray:
    """Display points along ``line`` inside ``ax`` (2 px in from its edges)."""
    points = densify(line.get_transform().transform(line.get_xydata()), 6.0)
    x0, y0, x1, y1 = ax.bbox.extents
    inside = ((points[:, 0] > x0 + 2) & (points[:, 0] < x1 - 2) & (points[:, 1] > y0 + 2)
              & (points[:, 1] < y1 - 2))
    return points[inside]


def _covered_lines(fig: Figure, image: np.ndarray) -> list[str]:
    """Labelled solid lines that show in another colour than their own (drawn over)."""
    problems = []
    height, width = image.shape[:2]
    for ax in fig.axes:
        for line in ax.lines:
            label = str(line.get_label())
            if (label.startswith("_") or line.get_gid() == BACKDROP or not line.get_visible()
                    or line.get_linestyle() != "-"
                    or line.get_linewidth() < 1.5 or (line.get_alpha() or 1.0) < 1.0):
                continue
            points = _line_samples(line, ax)
            if len(points) < 5:
                continue
            own = np.asarray(to_rgb(line.get_color()))
            cols = np.clip(np.round(points[:, 0]).astype(int), 0, width - 1)
            rows = np.clip(np.round(height - points[:, 1]).astype(int), 0, height - 1)
            seen = image[rows, cols]
            close = np.abs(seen - own).max(axis=1) < COLOUR_TOLERANCE
            if close.mean() < 0.5:
                shows = to_hex(_rgb(np.median(seen[~close], axis=0)))
                problems.append(f"line {label!r} shows as {shows}, not its colour "
                                f"{to_hex(_rgb(own))}: other artists are drawn over it")
    return problems


def _rgb(values: np.ndarray) -> tuple[float, float, float]:
    return float(values[0]), float(values[1]), float(values[2])


def _label_words(fig: Figure) -> list[str]:
    """Axis labels and tick labels written as identifiers (snake_case)."""
    problems = []
    for ax in fig.axes:
        texts = [ax.xaxis.label, ax.yaxis.label, *ax.get_xticklabels(), *ax.get_yticklabels()]
        for text in texts:
            words = _SNAKE.findall(outside_math(text.get_text())) if text.get_visible() else []
            if words:
                problems.append(f"{text.get_text()!r}: identifier {words[0]!r} as a label "
                                "(write words)")
    return problems


def _missing_axis_labels(fig: Figure) -> list[str]:
    """Numbered axes in a figure that labels none of them."""
    problems = []
    for axis in ("x", "y"):
        numbered = any(t.get_visible() and t.get_text() for ax in fig.axes if ax.axison
                       and ax.get_visible() for t in getattr(ax, f"get_{axis}ticklabels")())
        labelled = any(getattr(ax, f"get_{axis}label")() for ax in fig.axes) or any(
            t.get_text() and (t.get_rotation() == 90) == (axis == "y") for t in fig.texts)
        if numbered and not labelled:
            problems.append(f"numbered {axis} axes without an axis label")
    return problems


def layout_problems(fig: Figure) -> list[str]:
    """What hides data or misleads in ``fig`` as drawn (module docstring).

    Parameters
    ----------
    fig
        The figure (drawn on an Agg canvas at :data:`DISPLAY_DPI`; its own canvas, dpi and
        layout engine are restored).

    Returns
    -------
    list of str
        One line per problem; empty if there is none.
    """
    with _agg_canvas(fig) as canvas:
        image = _pixels(canvas)
        problems = _covered_lines(fig, image) + _label_words(fig) + _missing_axis_labels(fig)
        return problems + _hidden_marks(fig, canvas)
