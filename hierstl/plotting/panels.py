"""Sets over the workspace as small multiples: tubes at chosen steps, branch roots, modes.

Each panel draws the workspace and one or more sets, each set as one merged fill with the
outline of the union (:func:`~hierstl.plotting.base.fill_set`, never stacked translucent
pieces), and adds a zoom inset where the sets that matter are small in the workspace (a
tightened target, say: :func:`~hierstl.plotting.base.zoom_inset`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from hierstl.sets import PolytopeUnion
from hierstl.ttlt.tree import is_whole_space

from .base import FONT_PT, PAGE_WIDTH, new_figure, plot_workspace, region_outlines
from .overlays import fill_set, zoom_inset

__all__ = [
    "SET_COLORS",
    "draw_sets_panel",
    "fig_set_panels",
    "grid_size",
    "label_plane_axes",
    "pretty_label",
    "tube_set_at",
    "workspace_limits",
]

#: Fill colours of the sets of a panel, in order.
SET_COLORS = ("#ff7f0e", "#2ca02c", "#9467bd", "#1f77b4", "#8c564b")

_REPLACEMENTS = (
    (">=", "≥"),
    ("<=", "≤"),
    ("&", "∧"),
    ("|", "∨"),
    ("!", "¬"),
    ("inf", "∞"),
)


def pretty_label(label: str) -> str:
    """A subformula label with logical symbols (``&`` → ∧, ``>=`` → ≥, ``inf`` → ∞, …).

    Parameters
    ----------
    label : str
        A label in the parser's syntax (e.g. ``Tube.label``).

    Returns
    -------
    str

    Raises
    ------
    TypeError
        If ``label`` is not a string.
    """
    if not isinstance(label, str):
        raise TypeError(f"pretty_label: expected a str, got {type(label).__name__}")
    out = label
    for old, new in _REPLACEMENTS:
        out = out.replace(old, new)
    return out


def tube_set_at(tube: Any, step: int, activation: int | None = None) -> tuple[Any, str]:
    """The set a tube stores at ``step`` and what it is: ``"set"``, ``"whole space"`` or
    ``"empty"``.

    Parameters
    ----------
    tube
        A tube node with ``at(step, activation)`` (e.g. :class:`hierstl.ttlt.Tube`), whose sets
        are :class:`~hierstl.sets.PolytopeUnion` (the whole space a piece without rows, no set
        the union of no pieces).
    step
        The step (absolute or relative, per the tube's time base).
    activation
        Activation step of tubes stored per activation.

    Returns
    -------
    tuple
        ``(set or None, kind)``.
    """
    region = tube.at(int(step), activation)
    if is_whole_space(region):
        return None, "whole space"
    if isinstance(region, PolytopeUnion) and not region.pieces:
        return None, "empty"
    return region, "set"


def workspace_limits(regions: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounding box of all regions, padded by 3 % (``None`` without regions)."""
    outlines = [o for name, r in regions.items() for o in region_outlines(r, f"regions[{name!r}]")]
    if not outlines:
        return None
    points = np.vstack(outlines)
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.03 * float((hi - lo).max() or 1.0)
    return lo - pad, hi + pad


def _darker(colour: Any) -> tuple[float, float, float]:
    r, g, b = (float(0.6 * c) for c in to_rgb(colour))
    return r, g, b


def draw_sets_panel(
    ax: Axes,
    regions: Mapping[str, Any],
    sets: Sequence[tuple[str | None, Any, Any]],
    *,
    limits: tuple[np.ndarray, np.ndarray] | None = None,
    labels: bool = True,
    zoom: bool = True,
) -> Axes | None:
    """One panel: the workspace and the sets ``(label, set, colour)`` drawn over it, in order.

    Each set is one merged fill with the outline of its union, drawn over the regions (whose
    outlines are drawn again on top); a later set is drawn over an earlier one. If the sets
    that are small in the panel (all of them, or the smallest ones when others are large)
    span less than 15 % of the panel, a zoom inset shows them.

    Parameters
    ----------
    ax
        Axes to draw on.
    regions
        Workspace ``name -> region`` (see :func:`~hierstl.plotting.base.plot_workspace`).
    sets
        ``(legend label or None, set, colour)``; a ``None`` set is skipped.
    limits
        ``(lo, hi)`` of the panel (default: :func:`workspace_limits`).
    labels
        Write the region names.
    zoom
        Add the zoom inset on small sets.

    Returns
    -------
    matplotlib.axes.Axes or None
        The zoom inset, if one was added.
    """
    shown = [(label, region, colour) for label, region, colour in sets if region is not None]

    def draw(target: Axes, main: bool) -> None:
        if regions:
            plot_workspace(target, regions, labels=labels and main)
        for n, (label, region, colour) in enumerate(shown):
            fill_set(target, region, color=colour, alpha=0.55, edgecolor=_darker(colour),
                     linewidth=1.0, zorder=2.1 + 0.02 * n, label=label if main else None,
                     what=f"set {label!r}" if label else "set")
        if regions and shown:  # the sets are drawn over the regions: keep their outlines
            outlines = {name: {"facecolor": "none", "edgecolor": "0.2", "linewidth": 0.8,
                               "alpha": 1.0, "zorder": 2.5}
                        for name in regions if not str(name).upper().startswith("X")}
            plot_workspace(target, {n: regions[n] for n in outlines}, outlines, labels=False)

    draw(ax, True)
    limits = limits if limits is not None else workspace_limits(regions)
    if limits is not None:
        ax.set_xlim(limits[0][0], limits[1][0])
        ax.set_ylim(limits[0][1], limits[1][1])
    ax.set_aspect("equal", adjustable="box")
    if not zoom or not shown:
        return None
    boxes = []
    for _, region, _ in shown:
        outlines = region_outlines(region)
        if outlines:
            points = np.vstack(outlines)
            boxes.append((points.min(axis=0), points.max(axis=0)))
    if not boxes:
        return None
    smallest = min(float((hi - lo).max()) for lo, hi in boxes)
    small = [(lo, hi) for lo, hi in boxes if float((hi - lo).max()) <= 3.0 * smallest + 1e-12]
    lo = np.min([b[0] for b in small], axis=0)
    hi = np.max([b[1] for b in small], axis=0)
    box = np.array([lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]])
    return zoom_inset(ax, box, lambda inset: draw(inset, False))


def label_plane_axes(fig: Figure, names: tuple[str, str] = ("$q_1$", "$q_2$")) -> Figure:
    """Name the two coordinates of a grid of planar panels: below the bottom row (of the last
    subfigure, when the grid is made of a column of them), left of the first column.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure of the panels.
    names : tuple of str
        Horizontal and vertical coordinate (default: the abstract output ``q``, in whose
        plane the workspace and the tubes are drawn).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    bottom = fig.subfigs[-1] if fig.subfigs else fig
    for ax in fig.axes:
        spec = ax.get_subplotspec()
        if spec is None or not ax.get_visible() or not ax.axison:
            continue
        if spec.is_last_row() and ax in bottom.axes:
            ax.set_xlabel(names[0], fontsize=FONT_PT + 1, labelpad=1.0)
        if spec.is_first_col():
            ax.set_ylabel(names[1], fontsize=FONT_PT + 1, labelpad=1.0)
    return fig


def fig_set_panels(
    regions: Mapping[str, Any],
    panels: Mapping[str, Sequence[tuple[str | None, Any]] | Mapping[str, Any]],
    *,
    ncols: int | None = None,
    colors: Mapping[str, Any] | None = None,
    figsize: tuple[float, float] | None = None,
) -> Figure:
    """Small multiples of sets over the workspace: one panel per title, one legend below.

    Parameters
    ----------
    regions
        Workspace ``name -> region`` drawn under every panel.
    panels
        ``title -> {label: set}`` (or a sequence of ``(label, set)``); a label keeps its colour
        across panels.
    ncols
        Panels per row (default: all in one row, at most 4).
    colors
        Optional ``label -> colour`` (default: :data:`SET_COLORS` in order of appearance).
    figsize
        Figure size in inches (default: the page width, the height from the workspace).

    Returns
    -------
    matplotlib.figure.Figure
        ``axes`` in row-major order (zoom insets are children of their panel).

    Raises
    ------
    ValueError
        If ``panels`` is empty.
    """
    if not isinstance(panels, Mapping) or not panels:
        raise ValueError("panels: expected a non-empty mapping title -> {label: set}")
    items = {title: list(sets.items() if isinstance(sets, Mapping) else sets)
             for title, sets in panels.items()}
    order = list(dict.fromkeys(label for sets in items.values() for label, _ in sets))
    colours = {label: SET_COLORS[n % len(SET_COLORS)] for n, label in enumerate(order)}
    colours.update(colors or {})
    ncols = ncols or min(len(items), 4)
    nrows = -(-len(items) // ncols)
    limits = workspace_limits(regions)
    fig = new_figure(figsize or grid_size(limits, nrows, ncols, legend=True))
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).reshape(-1)
    seen: set[str] = set()
    for ax, (title, sets) in zip(axes, items.items(), strict=False):
        drawn = []
        for label, region in sets:
            drawn.append((label if label not in seen else None, region, colours[label]))
            if label is not None:
                seen.add(label)
        draw_sets_panel(ax, regions, drawn, limits=limits)
        ax.set_title(str(title), fontsize=FONT_PT)
    for ax in axes[len(items):]:
        ax.set_visible(False)
    handles = [h for ax in axes for h in ax.get_legend_handles_labels()[0]]
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 3),
                   fontsize=FONT_PT, frameon=False)
    return label_plane_axes(fig)


def grid_size(limits: tuple[np.ndarray, np.ndarray] | None, nrows: int, ncols: int, *,
               legend: bool = False, row_title: float = 0.0) -> tuple[float, float]:
    """Page-wide figure size for ``nrows × ncols`` panels of the workspace's aspect.

    Parameters
    ----------
    limits
        ``(lo, hi)`` of the workspace (:func:`workspace_limits`), or ``None`` (aspect 0.6).
    nrows, ncols
        The grid.
    legend
        Leave room for a legend below.
    row_title
        Inches per row for a row title.

    Returns
    -------
    tuple of float
        Width and height in inches.
    """
    aspect = 0.6 if limits is None else float((limits[1][1] - limits[0][1])
                                                / (limits[1][0] - limits[0][0]))
    panel_w = (PAGE_WIDTH - 0.45) / ncols
    height = nrows * (panel_w * aspect + 0.45 + row_title) + (0.4 if legend else 0.0)
    return PAGE_WIDTH, height
