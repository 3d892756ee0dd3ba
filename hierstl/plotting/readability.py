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
"""

from __future__ import annotations

import io
import re
import struct
from dataclasses import dataclass

from matplotlib.figure import Figure
from matplotlib.text import Text

from .base import COLUMN_WIDTH, box_overlap

__all__ = ["ShownText", "overlapping_labels", "readability_problems", "shown_texts"]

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

    def recording_draw(self: Text, renderer: object) -> None:
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            ax = self.axes
            if ax is not None and self in ax.texts:
                extent = self.get_window_extent(renderer)
                drawn[id(self)] = (self, id(ax), (extent.x0, extent.y0, extent.x1, extent.y1))
            else:
                drawn[id(self)] = (self, None, None)

    buffer = io.BytesIO()
    Text.draw = recording_draw  # type: ignore[method-assign]
    try:
        fig.savefig(buffer, format="png", dpi=DISPLAY_DPI, bbox_inches="tight")
    finally:
        Text.draw = original  # type: ignore[method-assign]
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
    labels = [t for t in shown if t.label_of is not None and t.box is not None]
    return [(a.text, b.text) for i, a in enumerate(labels) for b in labels[i + 1:]
            if a.label_of == b.label_of
            and min(box_overlap(a.box, b.box)) > OVERLAP_PIXELS]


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
    return problems
