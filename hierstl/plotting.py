"""Figures of the paper (Figs. 1–4 of Section V) from plain arrays and sets.

Every function takes plain NumPy arrays (and set-like regions), validates their shapes with an
error naming the argument, draws with matplotlib and returns the :class:`~matplotlib.figure.Figure`
(or the axes it was given). No library-internal state is read: the functions work on the output
of any closed loop. Figures are created as :class:`DisplayFigure` (a
:class:`matplotlib.figure.Figure` made directly, not through ``pyplot``), so they are safe under
the ``Agg`` backend, never open windows and are not kept alive by a global figure manager; and
they render as PNG in Jupyter whatever the kernel's matplotlib backend (a bare ``Figure`` shows
only its ``<Figure size …>`` text there unless ``pyplot``'s inline backend happens to be active).

Style follows the paper: the concrete outputs **y** of all realizations as light blue lines, the
abstract output **q** as a red line, bounds of input sets as dashed lines (``U`` blue, ``U′``
black), the workspace ``X`` as an outline, obstacles grey and targets green.

Shapes (``B`` realizations, ``T`` samples):

* ``times``: ``(T,)`` seconds, strictly increasing;
* ``y``: ``(B, T, 2)`` or ``(T, 2)`` (one realization); ``q``: ``(T, 2)``;
* ``err``: ``(B, T)``; ``u``: ``(B, T-1, 2)``; ``v``: ``(T-1, 2)``.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from hierstl._validation import (
    as_float_array,
    check_finite,
    float_number,
    output_directory,
    positive_precision,
    sample_times,
)

__all__ = [
    "ABSTRACT_COLOR",
    "CONCRETE_COLOR",
    "DisplayFigure",
    "fig1_workspace",
    "fig2_components",
    "fig3_error",
    "fig4_inputs",
    "fig_branch_roots",
    "fig_complexity",
    "fig_example41",
    "fig_initial_sets",
    "fig_input_set_tradeoff",
    "fig_path_robustness",
    "fig_plans",
    "fig_timing_growth",
    "fig_tube_steps",
    "fig_workspace_and_error",
    "new_figure",
    "plot_tube",
    "plot_workspace",
    "region_outlines",
    "region_style",
    "save_figure",
    "tightened_regions",
]

#: Light blue of the paper's concrete output lines **y** and inputs **u**.
CONCRETE_COLOR = "#7fbfea"
#: Red of the paper's abstract output line **q** and inputs **v**.
ABSTRACT_COLOR = "#d62728"
_U_BOUND_COLOR = "#1f5fbf"
_V_BOUND_COLOR = "black"
_CIRCLE_POINTS = 128


class DisplayFigure(Figure):
    """A matplotlib figure that Jupyter/IPython displays as a PNG under any backend.

    IPython looks for ``_repr_png_`` when no formatter is registered for the type; ``pyplot``'s
    inline backend registers one for :class:`~matplotlib.figure.Figure` (it then takes
    precedence, and the figure is still shown exactly once).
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














def _outputs(y: Any, name: str, n_steps: int | None) -> np.ndarray:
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


def _path(q: Any, name: str, n_steps: int | None, width: int = 2) -> np.ndarray:
    arr = as_float_array(q, name)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name}: expected shape (T, {width}), got {arr.shape}")
    if n_steps is not None and arr.shape[0] != n_steps:
        raise ValueError(f"{name}: has {arr.shape[0]} samples, expected {n_steps}")
    check_finite(arr, name)
    return arr


def _box_bounds(bounds: Any, name: str, dim: int) -> tuple[np.ndarray, np.ndarray]:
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


def _convex_order(vertices: np.ndarray) -> np.ndarray:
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
        return [_convex_order(verts)]
    if hasattr(region, "center") and hasattr(region, "radius"):
        centre = as_float_array(region.center, f"{name}.center").reshape(-1)
        if centre.shape != (2,):
            raise ValueError(f"{name}: only 2-D balls can be drawn, centre shape {centre.shape}")
        theta = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_POINTS, endpoint=False)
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
        Write each name at the centre of its first piece.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, with equal aspect ratio.
    """
    if not isinstance(regions, Mapping):
        raise TypeError(f"regions: expected a mapping name -> region, got {type(regions).__name__}")
    styles = styles or {}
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
            centre = outlines[0].mean(axis=0)
            ax.annotate(str(name), centre, ha="center", va="center", fontsize=10, zorder=6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    return ax


# --------------------------------------------------------------------------------------------
# Figures 1–4
# --------------------------------------------------------------------------------------------


def _lines(ax: Axes, x: np.ndarray, ys: np.ndarray, **kw: Any) -> LineCollection:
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


def _distance_to_path(points: np.ndarray, path: np.ndarray) -> np.ndarray:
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
    path = _path(q, "q", None)
    eps = positive_precision(eps)
    if resolution < 16:
        raise ValueError(f"resolution: expected >= 16, got {resolution!r}")
    lo, hi = path.min(axis=0) - 1.2 * eps, path.max(axis=0) + 1.2 * eps
    step = float((hi - lo).max()) / resolution
    xs = np.arange(lo[0], hi[0] + step, step)
    ys = np.arange(lo[1], hi[1] + step, step)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    dist = _distance_to_path(grid, path).reshape(len(ys), len(xs))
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


def fig1_workspace(
    regions: Mapping[str, Any],
    y: Any,
    q: Any,
    *,
    eps: float | None = None,
    tightened: Mapping[str, Any] | None = None,
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    figsize: tuple[float, float] = (8.6, 5.0),
) -> Figure:
    """Fig. 1: output trajectories in the workspace.

    Parameters
    ----------
    regions
        ``name -> region`` (see :func:`plot_workspace`), e.g. ``{"X": …, "O": …, "S1": …}``.
    y
        Concrete outputs, ``(B, T, 2)`` (light blue, one line per realization).
    q
        Abstract output, ``(T, 2)`` (red).
    eps
        If given, the ε-tube around ``q`` is shaded (Theorem 4.1: every ``y`` stays in it).
    tightened
        Regions of φ^ε (e.g. :func:`tightened_regions`), drawn as dashed outlines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    y_arr = _outputs(y, "y", None)
    q_arr = _path(q, "q", y_arr.shape[1])
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    plot_workspace(ax, regions, styles)
    if tightened:
        first = True
        for name, region in tightened.items():
            for outline in region_outlines(region, f"tightened[{name!r}]"):
                ax.add_patch(Polygon(outline, closed=True, facecolor="none", edgecolor="0.2",
                                     linestyle=(0, (3, 2)), linewidth=0.9, zorder=2.2,
                                     label=r"regions of $\varphi^\varepsilon$ (tightened)"
                                     if first else None))
                first = False
    if eps is not None:
        plot_tube(ax, q_arr, eps, label=f"ε-tube around q (ε = {positive_precision(eps):g})")
    _lines(ax, y_arr[..., 0], y_arr[..., 1], colors=CONCRETE_COLOR, linewidths=0.8, zorder=3,
           label=f"y ({y_arr.shape[0]} realizations)")
    ax.plot(q_arr[:, 0], q_arr[:, 1], color=ABSTRACT_COLOR, linewidth=1.6, zorder=4, label="q")
    ax.plot(*q_arr[0], marker="o", color=ABSTRACT_COLOR, markersize=5, zorder=5)
    ax.set_xlabel(r"$y_{1,k}$, $q_{1,k}$")
    ax.set_ylabel(r"$y_{2,k}$, $q_{2,k}$")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


def fig2_components(
    times: Any,
    y: Any,
    q: Any,
    windows: Mapping[str, tuple[float, float]] | None = None,
    *,
    bands: Mapping[str, Any] | None = None,
    events: Mapping[str, Sequence[float]] | None = None,
    figsize: tuple[float, float] = (7.5, 5.6),
) -> Figure:
    """Fig. 2: both output components over time, with the formula's time windows shaded.

    ``bands`` (e.g. the targets) are drawn as the coordinate band of each region on each axis
    (its bounding box), and ``events`` (``label -> times``, e.g. entering and leaving times) as
    dotted vertical lines labelled at the top.

    Parameters
    ----------
    times
        ``(T,)`` sample times in seconds.
    y
        ``(B, T, 2)`` concrete outputs (light blue).
    q
        ``(T, 2)`` abstract output (red).
    windows
        ``name -> (t0, t1)`` time windows to shade (e.g. ``{"F[0,35] G[0,5] S1": (0, 40)}``).

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked axes, ``y₁`` and ``y₂`` against time.
    """
    t = sample_times(times)
    y_arr = _outputs(y, "y", t.size)
    q_arr = _path(q, "q", t.size)
    windows = dict(windows or {})
    for name, window in windows.items():
        try:
            t0, t1 = (float(s) for s in window)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"windows[{name!r}]: expected (t0, t1), got {window!r}") from exc
        if not t0 <= t1:
            raise ValueError(f"windows[{name!r}]: t0 = {t0} > t1 = {t1}")
        windows[name] = (t0, t1)
    band_bounds = {name: _box_bounds(region, f"bands[{name!r}]", 2)
                   for name, region in (bands or {}).items()}
    event_times = {}
    for label, values in (events or {}).items():
        arr = as_float_array(values, f"events[{label!r}]").reshape(-1)
        event_times[label] = sorted({float(v) for v in arr[np.isfinite(arr)]})
    fig = new_figure(figsize)
    axes = fig.subplots(2, 1, sharex=True)
    shades = ["#f2d7a6", "#cde6c8", "#d9d2f0", "#f5c6cb"]
    band_colors = ["#2ca02c", "#17becf", "#bcbd22", "#8c564b"]
    for i, ax in enumerate(axes):
        for j, (name, (t0, t1)) in enumerate(windows.items()):
            ax.axvspan(t0, t1, color=shades[j % len(shades)], alpha=0.5, zorder=0,
                       label=name if i == 0 else None)
        for j, (name, (lo, hi)) in enumerate(band_bounds.items()):
            ax.axhspan(lo[i], hi[i], color=band_colors[j % len(band_colors)], alpha=0.22,
                       zorder=0.5, label=f"{name} band" if i == 0 else None)
        for values in event_times.values():
            for v in values:
                ax.axvline(v, color="0.25", linestyle=":", linewidth=0.9, zorder=1)
        _lines(ax, t, y_arr[..., i], colors=CONCRETE_COLOR, linewidths=0.8, zorder=2,
               label="y" if i == 0 else None)
        ax.plot(t, q_arr[:, i], color=ABSTRACT_COLOR, linewidth=1.4, zorder=3,
                label="q" if i == 0 else None)
        ax.set_ylabel(rf"$y_{{{i + 1},k}}$, $q_{{{i + 1},k}}$")
        ax.grid(True, linewidth=0.3)
    axes[-1].set_xlabel("time (s)")
    if event_times:  # close times would overlap as labels on the lines: list them above
        listed = "; ".join(f"{label} " + ", ".join(f"{v:g}" for v in values) + " s"
                           for label, values in event_times.items())
        axes[0].set_title(f"dotted lines: {listed}", fontsize=8)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


def fig3_error(times: Any, err: Any, eps: float, *, bound: float | None = None,
               figsize: tuple[float, float] = (7.0, 3.6)) -> Figure:
    """Fig. 3: the output error ``‖y_k − q_k‖`` of every realization against the precision ε.

    The realizations are a light cloud; their envelope (the maximum over runs at each sample) is
    drawn above it, ε dashed and, if given, the certified worst one-step error ``bound`` dotted.

    Parameters
    ----------
    times
        ``(T,)`` sample times in seconds.
    err
        ``(B, T)`` errors (or ``(T,)`` for one realization).
    eps
        The precision ε of Definition 3.3, drawn as a dashed line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = sample_times(times)
    e = as_float_array(err, "err")
    if e.ndim == 1:
        e = e[None]
    if e.ndim != 2 or e.shape[1] != t.size:
        raise ValueError(f"err: expected shape (B, {t.size}), got {np.shape(err)}")
    check_finite(e, "err")
    if (e < 0).any():
        index = tuple(int(i) for i in np.argwhere(e < 0)[0])
        raise ValueError(f"err: a norm cannot be negative (index {index})")
    eps = positive_precision(eps)
    if bound is not None:
        bound = float_number(bound, "bound")
        if not np.isfinite(bound) or bound < 0:
            raise ValueError(f"bound: expected a finite number >= 0, got {bound!r}")
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    _lines(ax, t, e, colors=CONCRETE_COLOR, linewidths=0.5, alpha=0.45,
           label=rf"$\|y_k - q_k\|$, {e.shape[0]} runs")
    ax.plot(t, e.max(axis=0), color="#08306b", linewidth=1.3, zorder=3, label="max over runs")
    ax.axhline(eps, color="black", linestyle="--", linewidth=1.2, label=rf"$\varepsilon = {eps:g}$")
    if bound is not None:
        ax.axhline(bound, color=ABSTRACT_COLOR, linestyle=":", linewidth=1.5,
                   label=f"certified worst one-step error {bound:.6g}")
    ax.set_ylim(0.0, max(eps, float(e.max()), bound or 0.0) * 1.35)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"$\|y_k - q_k\|$")
    ax.grid(True, linewidth=0.3)
    ax.legend(loc="upper right", fontsize=8, ncols=2)
    return fig


def fig4_inputs(
    times: Any,
    u: Any,
    v: Any,
    U_bounds: Any,
    V_bounds: Any,
    *,
    figsize: tuple[float, float] = (8.4, 5.0),
) -> Figure:
    """Fig. 4: input components of all realizations (u, light blue) and the abstract input (v, red).

    Inputs are held constant between samples (drawn as steps). The bounds of ``U`` are dashed
    blue, those of ``U′`` dashed black.

    Parameters
    ----------
    times
        ``(T,)`` sample times; input ``k`` acts on ``[times[k], times[k+1])``.
    u
        ``(B, T-1, 2)`` concrete inputs (or ``(T-1, 2)``).
    v
        ``(T-1, 2)`` abstract inputs.
    U_bounds, V_bounds
        ``(lo, hi)`` per component, or sets with ``vertices()`` (bounding box is drawn).

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked axes, component 1 and 2.
    """
    t = sample_times(times)
    u_arr = _outputs(u, "u", t.size - 1)
    v_arr = _path(v, "v", t.size - 1)
    u_lo, u_hi = _box_bounds(U_bounds, "U_bounds", 2)
    v_lo, v_hi = _box_bounds(V_bounds, "V_bounds", 2)
    # zero-order hold: each input drawn over [t_k, t_{k+1}]
    t_step = np.repeat(t, 2)[1:-1]
    fig = new_figure(figsize)
    axes = fig.subplots(2, 1, sharex=True)
    for i, ax in enumerate(axes):
        u_step = np.repeat(u_arr[..., i], 2, axis=1)
        v_step = np.repeat(v_arr[:, i], 2)
        _lines(ax, t_step, u_step, colors=CONCRETE_COLOR, linewidths=0.8, zorder=2,
               label=rf"$u_{{{i + 1},k}}$")
        ax.plot(t_step, v_step, color=ABSTRACT_COLOR, linewidth=1.3, zorder=3,
                label=rf"$v_{{{i + 1},k}}$")
        for n, bound in enumerate((u_lo[i], u_hi[i])):
            ax.axhline(bound, color=_U_BOUND_COLOR, linestyle="--", linewidth=1.0,
                       label=f"bounds of U: [{u_lo[i]:g}, {u_hi[i]:g}]" if n == 0 else None)
        for n, bound in enumerate((v_lo[i], v_hi[i])):
            ax.axhline(bound, color=_V_BOUND_COLOR, linestyle="--", linewidth=1.0,
                       label=f"bounds of U′: [{v_lo[i]:g}, {v_hi[i]:g}]" if n == 0 else None)
        ax.set_ylabel(rf"$u_{{{i + 1},k}}$, $v_{{{i + 1},k}}$")
        ax.set_xlim(t[0], t[-1])
        ax.grid(True, linewidth=0.3)
        # outside the axes, so that the legend never covers the bounds it names
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[-1].set_xlabel("time (s)")
    return fig


def fig_example41(
    computed: Mapping[str, float],
    paper: Mapping[str, float] | None = None,
    *,
    figsize: tuple[float, float] = (9.0, 5.4),
) -> Figure:
    """Example 4.1: satisfiable sets (centred Euclidean balls) as circles, ours beside the paper's.

    Parameters
    ----------
    computed
        ``label -> radius`` of the sets we computed (solid circles), e.g.
        ``{"S^Σ_φ": 3.33…, "S^Σ′_φε": 4.48…}``.
    paper
        ``label -> radius`` stated in the paper (dashed circles, same colour as the computed set
        of the same label; labels without a computed twin get their own colour).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(computed, Mapping) or not computed:
        raise ValueError("computed: expected a non-empty mapping label -> radius")
    paper = dict(paper or {})
    radii: dict[str, dict[str, float]] = {"computed": {}, "paper": {}}
    for kind, mapping in (("computed", computed), ("paper", paper)):
        for label, r in mapping.items():
            value = float_number(r, f"{kind}[{label!r}]")
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{kind}[{label!r}]: expected a radius >= 0, got {r!r}")
            radii[kind][str(label)] = value
    labels = list(dict.fromkeys([*radii["computed"], *radii["paper"]]))
    colours = dict(zip(labels, ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                "#8c564b"] * (len(labels) // 6 + 1), strict=False))
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    fig = new_figure(figsize)
    ax, zoom = fig.subplots(1, 2, width_ratios=[1.25, 1])
    for kind, style in (("computed", "-"), ("paper", "--")):
        for label, r in radii[kind].items():
            ax.plot(r * np.cos(theta), r * np.sin(theta), linestyle=style, color=colours[label],
                    linewidth=1.6, label=f"{label}, {'ours' if kind == 'computed' else 'paper'}:"
                                         f" r = {r:.6g}")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x_1$")
    ax.set_ylabel(r"$x_2$")
    ax.grid(True, linewidth=0.3)
    ax.set_title("solid: computed here, dashed: stated in the paper", fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=8, ncols=1)
    # the same circles cut along the x₁ axis, zoomed on the computed radii: close radii
    # (Example 4.1's 2.500127 and 2.475127) are apart here
    ours = radii["computed"]
    lo, hi = min(ours.values()), max(ours.values())
    pad = max(0.02, 0.15 * (hi - lo))
    for row, (label, r) in enumerate(sorted(ours.items(), key=lambda kv: kv[1])):
        zoom.plot([r, r], [row - 0.35, row + 0.35], color=colours[label], linewidth=2.2)
        zoom.annotate(f"{r:.6f}", (r, row + 0.4), ha="center", va="bottom", fontsize=8)
        zoom.annotate(label, (lo - pad * 0.9, row), ha="left", va="center", fontsize=8,
                      color=colours[label])
    zoom.set_xlim(lo - pad, hi + pad)
    zoom.set_ylim(-0.7, len(ours) - 0.1)
    zoom.set_yticks([])
    zoom.set_xlabel("radius (computed sets)")
    zoom.grid(True, axis="x", linewidth=0.3)
    zoom.set_title("zoom: where each circle meets the $x_1$ axis", fontsize=9)
    return fig


def fig_path_robustness(regions: Mapping[str, Any], q: Any, times: Any,
                        parts: Mapping[str, Any], *,
                        figsize: tuple[float, float] = (11.0, 4.2)) -> Figure:
    """A path among the regions (left) and the robustness of formulas from every sample (right).

    Parameters
    ----------
    regions
        ``name -> region`` (see :func:`plot_workspace`).
    q
        ``(T, 2)`` path.
    times
        ``(T,)`` sample times.
    parts
        ``label -> formula``; each needs ``robustness(q, times)`` returning ``(T,)`` values
        (``±inf`` where a window runs past the end of the trace; those samples are not drawn).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = sample_times(times)
    path = _path(q, "q", t.size)
    fig = new_figure(figsize)
    ax0, ax1 = fig.subplots(1, 2)
    plot_workspace(ax0, regions)
    ax0.plot(path[:, 0], path[:, 1], ".-", color=ABSTRACT_COLOR, markersize=3, zorder=5,
             label="q")
    ax0.set(xlabel="$y_1$", ylabel="$y_2$", title="path and regions")
    ax0.legend(loc="best", fontsize=8)
    for label, formula in parts.items():
        if not hasattr(formula, "robustness"):
            raise TypeError(f"parts[{label!r}]: expected a formula with robustness(), got "
                            f"{type(formula).__name__}")
        rho = np.asarray(formula.robustness(path, t), dtype=float)
        ax1.plot(t, np.where(np.isfinite(rho), rho, np.nan), label=str(label))
    ax1.axhline(0, color="k", linewidth=0.5)
    ax1.set(xlabel=r"$\tau_k$ (s)", ylabel=r"$\rho(\mathbf{q}, k)$",
            title="robustness from each sample $k$")
    ax1.grid(True, linewidth=0.3)
    ax1.legend(fontsize=8)
    return fig


def fig_initial_sets(regions: Mapping[str, Any], sets: Mapping[str, Any], *,
                     figsize: tuple[float, float] = (7.0, 4.6)) -> Figure:
    """Initial sets of several approaches drawn over the workspace (outlined and tinted).

    Parameters
    ----------
    regions
        ``name -> region`` of the workspace (see :func:`plot_workspace`).
    sets
        ``label -> set`` (a union with ``pieces``, a polytope, …; see :func:`region_outlines`),
        e.g. ``{"direct S^Σ_φ": …, "hierarchical S^Σ′ ⊕ B_ε": …}``. Each gets its own colour and
        hatch, so overlapping sets stay distinguishable.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(sets, Mapping) or not sets:
        raise ValueError("sets: expected a non-empty mapping label -> set")
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    plot_workspace(ax, regions)
    looks = [("#1f77b4", "////"), ("#ff7f0e", "\\\\"), ("#9467bd", ".."), ("#8c564b", "xx")]
    for n, (label, region) in enumerate(sets.items()):
        colour, hatch = looks[n % len(looks)]
        for m, outline in enumerate(region_outlines(region, f"sets[{label!r}]")):
            ax.add_patch(Polygon(outline, closed=True, facecolor=colour, alpha=0.18,
                                 edgecolor="none", zorder=3 + n))
            ax.add_patch(Polygon(outline, closed=True, facecolor="none", edgecolor=colour,
                                 hatch=hatch, linewidth=1.0, zorder=3 + n,
                                 label=label if m == 0 else None))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_xlabel(r"$x_1$")
    ax.set_ylabel(r"$x_2$")
    return fig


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


def fig_input_set_tradeoff(panels: Mapping[str, Any], chosen: Mapping[str, tuple[float, float]],
                           *, figsize: tuple[float, float] = (10.0, 3.6)) -> Figure:
    """Largest admissible ``U′`` against ε, one panel per example.

    Parameters
    ----------
    panels
        ``title -> tradeoff`` with arrays ``eps``, ``designed``, ``fixed`` and a ``size_name``
        (e.g. :class:`hierstl.report.InputSetTradeoff`).
    chosen
        ``title -> (ε, size)`` of the paper's choice, drawn as a red dot.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not panels:
        raise ValueError("panels: expected at least one trade-off")
    fig = new_figure(figsize)
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    for ax, (title, curve) in zip(axes, panels.items(), strict=True):
        eps = as_float_array(curve.eps, f"panels[{title!r}].eps")
        ax.plot(eps, as_float_array(curve.designed, "designed"), label="designed K (SDP)")
        ax.plot(eps, as_float_array(curve.fixed, "fixed"), "--", label="paper's K (exact)")
        if title in chosen:
            ax.plot(*chosen[title], "o", color=ABSTRACT_COLOR, label="paper's choice")
        ax.set(xlabel="ε", ylabel=f"largest U′ {curve.size_name}", title=title)
        ax.grid(True, linewidth=0.3)
        ax.legend(fontsize=8)
    return fig


def fig_tube_steps(regions: Mapping[str, Any], rows: Sequence[tuple[Any, Sequence[int], str]],
                   *, figsize: tuple[float, float] | None = None) -> Figure:
    """Tubes of a tTLT at a few steps: one row of panels per tube, one panel per step.

    Parameters
    ----------
    regions
        ``name -> region`` drawn under every panel (see :func:`plot_workspace`).
    rows
        ``(tube, steps, colour)``: a tube with ``plot(k, ax=…, facecolor=…, alpha=…)`` (e.g.
        :class:`hierstl.ttlt.Tube`), the steps ``k`` to draw and the fill colour.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not rows:
        raise ValueError("rows: expected at least one (tube, steps, colour)")
    n_cols = max(len(steps) for _, steps, _ in rows)
    fig = new_figure(figsize or (3.25 * n_cols, 2.6 * len(rows)))
    axes = np.atleast_2d(fig.subplots(len(rows), n_cols, squeeze=False))
    for r, (tube, steps, colour) in enumerate(rows):
        for c in range(n_cols):
            ax = axes[r, c]
            if c >= len(steps):
                ax.set_visible(False)
                continue
            plot_workspace(ax, regions)
            tube.plot(int(steps[c]), ax=ax, facecolor=colour, alpha=0.45)  # titles itself
    return fig


def fig_timing_growth(counts: Sequence[int], closed_loop_seconds: Sequence[float],
                      growth: Any, *, figsize: tuple[float, float] = (9.5, 3.6)) -> Figure:
    """Cost against the number of realizations (left) and against the window length (right).

    Parameters
    ----------
    counts, closed_loop_seconds
        Numbers of realizations and the closed-loop time for each.
    growth
        Construction times per window end: attributes ``windows``, ``reach_seconds``,
        ``reach_safe_seconds`` (e.g. :class:`hierstl.report.ConstructionGrowth`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = as_float_array(counts, "counts")
    t = as_float_array(closed_loop_seconds, "closed_loop_seconds")
    if n.shape != t.shape or n.ndim != 1 or n.size == 0:
        raise ValueError(f"counts and closed_loop_seconds: expected equal 1-D shapes, got "
                         f"{n.shape} and {t.shape}")
    fig = new_figure(figsize)
    ax0, ax1 = fig.subplots(1, 2)
    ax0.loglog(n, t, "o-", color="#1f77b4")
    ax0.set(xlabel="realizations", ylabel="closed loop (s)")
    ax0.set_title("abstract run once + batched realizations", fontsize=10)
    ax0.grid(True, which="both", linewidth=0.3)
    windows = as_float_array(growth.windows, "growth.windows")
    ax1.plot(windows, 1e3 * as_float_array(growth.reach_seconds, "reach_seconds"), "o-",
             label=r"$F_{[0,b]} S_1$")
    ax1.plot(windows, 1e3 * as_float_array(growth.reach_safe_seconds, "reach_safe_seconds"),
             "s-", label=r"$G_{[0,\infty)}(X \wedge \neg O) \wedge F_{[0,b]} S_1$")
    ax1.set(xlabel="window end b (s)", ylabel="construction (ms)")
    ax1.set_title("Algorithm 1 against the window length", fontsize=10)
    ax1.grid(True, linewidth=0.3)
    ax1.legend(fontsize=8)
    return fig


def fig_plans(regions: Mapping[str, Any], plans: Mapping[str, Any], *, start: Any = None,
              title: str = "", figsize: tuple[float, float] = (8.2, 4.4)) -> Figure:
    """Abstract paths ``q`` of several planners over the workspace (one colour each).

    Parameters
    ----------
    regions
        ``name -> region`` (see :func:`plot_workspace`).
    plans
        ``label -> (T, 2) path``.
    start
        Optional start point, drawn as a black dot.
    """
    if not plans:
        raise ValueError("plans: expected at least one path")
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    plot_workspace(ax, regions)
    colours = ["tab:red", "tab:blue", "tab:purple", "tab:orange", "tab:brown"]
    for n, (label, q) in enumerate(plans.items()):
        path = _path(q, f"plans[{label!r}]", None)
        ax.plot(path[:, 0], path[:, 1], color=colours[n % len(colours)], label=str(label),
                zorder=5)
    if start is not None:
        ax.plot(*as_float_array(start, "start").reshape(2), "ko", zorder=6)
    ax.set(xlabel="$q_1$", ylabel="$q_2$", title=title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


def fig_workspace_and_error(regions: Mapping[str, Any], y: Any, q: Any, times: Any, err: Any,
                            eps: float, *, figsize: tuple[float, float] = (11.0, 3.8)) -> Figure:
    """Outputs in the workspace (left, as Fig. 1) and their error against ε (right, as Fig. 3)."""
    y_arr = _outputs(y, "y", None)
    q_arr = _path(q, "q", y_arr.shape[1])
    t = sample_times(times)
    e = as_float_array(err, "err")
    if e.ndim != 2 or e.shape[1] != t.size:
        raise ValueError(f"err: expected shape (B, {t.size}), got {e.shape}")
    eps = positive_precision(eps)
    fig = new_figure(figsize)
    ax0, ax1 = fig.subplots(1, 2)
    plot_workspace(ax0, regions)
    _lines(ax0, y_arr[..., 0], y_arr[..., 1], colors=CONCRETE_COLOR, linewidths=0.6, zorder=3,
           label=f"y ({y_arr.shape[0]} runs)")
    ax0.plot(q_arr[:, 0], q_arr[:, 1], color=ABSTRACT_COLOR, zorder=4, label="q (abstract)")
    ax0.legend(loc="upper right", fontsize=8)
    _lines(ax1, t, e, colors=CONCRETE_COLOR, linewidths=0.5, alpha=0.45)
    ax1.plot(t, e.max(axis=0), color="#08306b", linewidth=1.2, label="max over runs")
    ax1.axhline(eps, color="k", linestyle="--", label=f"certified ε = {eps:g}")
    ax1.set(xlabel="time (s)", ylabel=r"$\|y_k - q_k\|$", ylim=(0, 1.3 * max(eps, e.max())))
    ax1.legend(loc="upper right", fontsize=8)
    return fig


def fig_complexity(rows: Sequence[Any], *, figsize: tuple[float, float] = (11.0, 3.6)) -> Figure:
    """Construction time (left) and facets stored in the tree (right) against the dimension.

    ``rows`` have ``dims``, ``approach``, ``finished``, ``time_s``, ``cap_s`` and ``n_facets``
    (e.g. :func:`hierstl.complexity.run_approach`); the concrete dimension is ``2·dims``. A run
    stopped at its cap is a cross at the cap, labelled ``> cap``.
    """
    fig = new_figure(figsize)
    ax0, ax1 = fig.subplots(1, 2)
    colours = {"direct": "tab:red", "hierarchical": "tab:blue", "milp": "tab:purple"}
    for approach in dict.fromkeys(r.approach for r in rows):
        col = colours.get(approach, "tab:gray")
        mine = [r for r in rows if r.approach == approach]
        done = [r for r in mine if r.finished]
        ax0.semilogy([2 * r.dims for r in done], [r.time_s for r in done], "o-", color=col,
                     label=approach)
        for r in mine:
            if not r.finished:
                ax0.semilogy([2 * r.dims], [r.cap_s], "x", color=col, ms=10)
                ax0.annotate(f"> {r.cap_s:g} s", (2 * r.dims, r.cap_s),
                             textcoords="offset points", xytext=(5, 5))
        with_facets = [r for r in done if r.n_facets is not None]
        if with_facets:
            ax1.semilogy([2 * r.dims for r in with_facets], [r.n_facets for r in with_facets],
                         "o-", color=col, label=approach)
    ax0.set(xlabel="concrete dimension $n_x$", ylabel="construction time (s)")
    ax1.set(xlabel="concrete dimension $n_x$", ylabel="facets stored in the tree")
    for ax in (ax0, ax1):
        ax.set_xticks(sorted({2 * r.dims for r in rows}))
        ax.grid(True, which="both", linewidth=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    return fig


def fig_branch_roots(regions: Mapping[str, Any], roots: Mapping[str, Any],
                     runs: Mapping[str, Any] | None = None, *,
                     figsize: tuple[float, float] = (13.0, 3.6)) -> Figure:
    """The root set of each branch of a disjunction at ``k = 0`` (one panel each); the abstract
    runs ``label -> (T, 2) path`` are drawn on the last panel."""
    if not roots:
        raise ValueError("roots: expected at least one root tube")
    fig = new_figure(figsize)
    axes = np.atleast_1d(fig.subplots(1, len(roots)))
    for ax, (title, tube) in zip(axes, roots.items(), strict=True):
        plot_workspace(ax, regions)
        tube.plot(0, ax, facecolor="tab:orange", alpha=0.35)
        ax.set(title=f"{title} at k = 0", aspect="equal")
    colours = ["tab:red", "tab:blue", "tab:purple"]
    for n, (label, q) in enumerate((runs or {}).items()):
        path = _path(q, f"runs[{label!r}]", None)
        axes[-1].plot(path[:, 0], path[:, 1], color=colours[n % len(colours)], label=str(label))
    if runs:
        axes[-1].legend(loc="lower right", fontsize=8)
    return fig
