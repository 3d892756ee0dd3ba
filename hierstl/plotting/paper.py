"""The paper's figures: Figs. 1–4 of Section V and the balls of Example 4.1, from plain arrays.

Each function validates its arrays (errors name the argument) and returns a
:class:`~hierstl.plotting.base.DisplayFigure`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from hierstl._validation import (
    as_float_array,
    check_finite,
    positive_precision,
    real_number,
    sample_times,
)

from .base import (
    ABSTRACT_COLOR,
    CONCRETE_COLOR,
    FONT_PT,
    PAGE_WIDTH,
    U_BOUND_COLOR,
    V_BOUND_COLOR,
    as_box_bounds,
    as_outputs,
    as_path,
    line_collection,
    new_figure,
    plot_tube,
    plot_workspace,
    region_outlines,
)
from .overlays import LayerOpacity, plot_runs

__all__ = ["fig1_workspace", "fig2_components", "fig3_error", "fig4_inputs", "fig_example41"]


def fig1_workspace(
    regions: Mapping[str, Any],
    y: Any,
    q: Any,
    *,
    eps: float | None = None,
    tightened: Mapping[str, Any] | None = None,
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    figsize: tuple[float, float] = (PAGE_WIDTH, 5.0),
) -> Figure:
    """Fig. 1: output trajectories in the workspace.

    The abstract path ``q`` (red) is drawn over the disturbed runs ``y`` (one translucent
    layer, :func:`~hierstl.plotting.overlays.plot_runs`), so that it shows red and the runs'
    spread shows on both sides of it.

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
    styles
        Optional ``name -> patch keyword arguments`` overriding :func:`region_style`.
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``y`` or ``q`` has the wrong shape or non-finite values, a region cannot be outlined
        or ``eps`` is not positive.
    """
    y_arr = as_outputs(y, "y", None)
    q_arr = as_path(q, "q", y_arr.shape[1])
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
        plot_tube(ax, q_arr, eps, label=r"$\varepsilon$-tube around $\mathbf{q}$ "
                                         rf"($\varepsilon = {positive_precision(eps):g}$)")
    plot_runs(ax, y_arr, q_arr, y_label=rf"$\mathbf{{y}}$ ({y_arr.shape[0]} realizations)",
              q_label=r"$\mathbf{q}$", y_width=0.7)
    ax.set_xlabel(r"$y_{1,k}$, $q_{1,k}$")
    ax.set_ylabel(r"$y_{2,k}$, $q_{2,k}$")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=FONT_PT, ncols=2,
              frameon=False)
    return fig


def fig2_components(
    times: Any,
    y: Any,
    q: Any,
    windows: Mapping[str, tuple[float, float]] | None = None,
    *,
    bands: Mapping[str, Any] | None = None,
    events: Mapping[str, Sequence[float]] | None = None,
    figsize: tuple[float, float] = (PAGE_WIDTH, 5.6),
) -> Figure:
    """Fig. 2: both output components over time, with the formula's time windows shaded.

    ``q`` (red) is drawn over the runs ``y`` (one translucent layer).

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
    bands
        ``name -> region``: ``(lo, hi)`` bounds or a set with ``vertices()``; its coordinate
        band is shaded on each axis.
    events
        ``label -> times`` in seconds (non-finite times are skipped), drawn as dotted lines.
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked axes, ``y₁`` and ``y₂`` against time.

    Raises
    ------
    ValueError
        If an array has the wrong shape or non-finite values, or a window is not ``(t0, t1)``
        with ``t0 ≤ t1``.
    TypeError
        If a band is neither ``(lo, hi)`` nor a set with ``vertices()``.
    """
    t = sample_times(times)
    y_arr = as_outputs(y, "y", t.size)
    q_arr = as_path(q, "q", t.size)
    spans = _time_windows(windows)
    band_bounds = {name: as_box_bounds(region, f"bands[{name!r}]", 2)
                   for name, region in (bands or {}).items()}
    event_times = _event_times(events)
    fig = new_figure(figsize)
    axes = fig.subplots(2, 1, sharex=True)
    for i, ax in enumerate(axes):
        _component_axis(ax, i, t, y_arr[..., i], q_arr[:, i], spans, band_bounds, event_times)
    axes[-1].set_xlabel("time (s)")
    if event_times:  # close times would overlap as labels on the lines: list them above
        listed = "; ".join(f"{label} " + ", ".join(f"{v:g}" for v in values) + " s"
                           for label, values in event_times.items())
        axes[0].set_title(f"dotted lines: {listed}", fontsize=FONT_PT, wrap=True)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=FONT_PT)
    return fig


def _time_windows(windows: Mapping[str, Any] | None) -> dict[str, tuple[float, float]]:
    """``name -> (t0, t1)`` with ``t0 ≤ t1`` (errors name the window)."""
    out = {}
    for name, window in (windows or {}).items():
        try:
            t0, t1 = (float(s) for s in window)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"windows[{name!r}]: expected (t0, t1), got {window!r}") from exc
        if not t0 <= t1:
            raise ValueError(f"windows[{name!r}]: t0 = {t0} > t1 = {t1}")
        out[name] = (t0, t1)
    return out


def _event_times(events: Mapping[str, Sequence[float]] | None) -> dict[str, list[float]]:
    """``label -> sorted distinct finite times``."""
    out = {}
    for label, values in (events or {}).items():
        arr = as_float_array(values, f"events[{label!r}]").reshape(-1)
        out[label] = sorted({float(v) for v in arr[np.isfinite(arr)]})
    return out


def _component_axis(ax: Any, i: int, t: np.ndarray, y_i: np.ndarray, q_i: np.ndarray,
                    windows: Mapping[str, tuple[float, float]],
                    bands: Mapping[str, tuple[np.ndarray, np.ndarray]],
                    events: Mapping[str, list[float]]) -> None:
    """Component ``i`` of Fig. 2: windows, bands, event lines, ``q`` over ``y``."""
    shades = ["#f2d7a6", "#cde6c8", "#d9d2f0", "#f5c6cb"]
    band_colors = ["#2ca02c", "#17becf", "#bcbd22", "#8c564b"]
    first = i == 0
    colour_of = {name: band_colors[j % len(band_colors)] for j, name in enumerate(bands)}
    for j, (name, (t0, t1)) in enumerate(windows.items()):
        # a window of a task on a target takes the target's colour (lighter, and vertical)
        named = [b for b in bands if re.search(rf"(?<!\w){re.escape(b)}(?!\w)", name)]
        colour = colour_of[named[-1]] if named else shades[j % len(shades)]
        ax.axvspan(t0, t1, facecolor=colour, alpha=0.12, edgecolor="none", zorder=0,
                   label=f"window of {name}" if first else None)
    for name, (lo, hi) in bands.items():
        ax.axhspan(lo[i], hi[i], facecolor=colour_of[name], alpha=0.35, edgecolor="none",
                   zorder=0.5, label=f"{name} (its coordinate band)" if first else None)
    for values in events.values():
        for v in values:
            ax.axvline(v, color="0.25", linestyle=":", linewidth=0.9, zorder=1)
    ax.plot(t, q_i, color=ABSTRACT_COLOR, linewidth=1.6, zorder=4,
            label=r"$\mathbf{q}$" if first else None)
    runs = line_collection(ax, t, y_i, colors=CONCRETE_COLOR, linewidths=0.8, zorder=3,
                           label=r"$\mathbf{y}$" if first else None)
    runs.set_agg_filter(LayerOpacity(0.6))  # one translucent layer under q
    ax.set_ylabel(rf"$y_{{{i + 1},k}}$, $q_{{{i + 1},k}}$")
    ax.grid(True, linewidth=0.3)


def fig3_error(times: Any, err: Any, eps: float, *, bound: float | None = None,
               figsize: tuple[float, float] = (PAGE_WIDTH, 3.6)) -> Figure:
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
    bound
        Optional certified worst one-step error (≥ 0), drawn as a dotted line.
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``err`` has the wrong shape, non-finite or negative values, ``eps`` is not positive
        or ``bound`` is not a finite number ≥ 0.
    TypeError
        If ``bound`` is not a number.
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
        bound = real_number(bound, "argument bound")
        if not np.isfinite(bound) or bound < 0:
            raise ValueError(f"bound: expected a finite number >= 0, got {bound!r}")
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    line_collection(ax, t, e, colors=CONCRETE_COLOR, linewidths=0.5, alpha=0.45,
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
    ax.legend(loc="upper right", fontsize=FONT_PT, ncols=2)
    return fig


def fig4_inputs(
    times: Any,
    u: Any,
    v: Any,
    U_bounds: Any,
    V_bounds: Any,
    *,
    figsize: tuple[float, float] = (PAGE_WIDTH, 5.0),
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
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked axes, component 1 and 2.

    Raises
    ------
    ValueError
        If an array has the wrong shape or non-finite values, or a lower bound exceeds its
        upper bound.
    TypeError
        If a bound is neither ``(lo, hi)`` nor a set with ``vertices()``.
    """
    t = sample_times(times)
    u_arr = as_outputs(u, "u", t.size - 1)
    v_arr = as_path(v, "v", t.size - 1)
    u_lo, u_hi = as_box_bounds(U_bounds, "U_bounds", 2)
    v_lo, v_hi = as_box_bounds(V_bounds, "V_bounds", 2)
    # zero-order hold: each input drawn over [t_k, t_{k+1}]
    t_step = np.repeat(t, 2)[1:-1]
    fig = new_figure(figsize)
    axes = fig.subplots(2, 1, sharex=True)
    for i, ax in enumerate(axes):
        u_step = np.repeat(u_arr[..., i], 2, axis=1)
        v_step = np.repeat(v_arr[:, i], 2)
        ax.plot(t_step, v_step, color=ABSTRACT_COLOR, linewidth=1.6, zorder=4,
                label=rf"$v_{{{i + 1},k}}$")
        runs = line_collection(ax, t_step, u_step, colors=CONCRETE_COLOR, linewidths=0.8,
                               zorder=3, label=rf"$u_{{{i + 1},k}}$")
        runs.set_agg_filter(LayerOpacity(0.6))
        for n, bound in enumerate((u_lo[i], u_hi[i])):
            ax.axhline(bound, color=U_BOUND_COLOR, linestyle="--", linewidth=1.0,
                       label=f"bounds of U: [{u_lo[i]:g}, {u_hi[i]:g}]" if n == 0 else None)
        for n, bound in enumerate((v_lo[i], v_hi[i])):
            ax.axhline(bound, color=V_BOUND_COLOR, linestyle="--", linewidth=1.0,
                       label=f"bounds of U′: [{v_lo[i]:g}, {v_hi[i]:g}]" if n == 0 else None)
        ax.set_ylabel(rf"$u_{{{i + 1},k}}$, $v_{{{i + 1},k}}$")
        ax.set_xlim(t[0], t[-1])
        ax.grid(True, linewidth=0.3)
        # outside the axes, so that the legend never covers the bounds it names
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=FONT_PT)
    axes[-1].set_xlabel("time (s)")
    return fig


def fig_example41(
    computed: Mapping[str, float],
    paper: Mapping[str, float] | None = None,
    *,
    figsize: tuple[float, float] = (PAGE_WIDTH, 5.0),
) -> Figure:
    """Example 4.1: satisfiable sets (centred Euclidean balls) as circles, ours beside the paper's.

    Parameters
    ----------
    computed
        ``label -> radius`` of the sets we computed (solid circles), e.g.
        ``{r"$\\mathbb{S}^{\\Sigma}_{\\varphi}$": 2.500127…}`` (mathtext is typeset). The
        legend says which lines are computed (exact) and which are the paper's; the labels
        name the sets only.
    paper
        ``label -> radius`` stated in the paper (dashed circles, same colour as the computed set
        of the same label; labels without a computed twin get their own colour).
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``computed`` is empty or a radius is negative or not finite.
    TypeError
        If a radius is not a number.
    """
    if not isinstance(computed, Mapping) or not computed:
        raise ValueError("computed: expected a non-empty mapping label -> radius")
    paper = dict(paper or {})
    radii: dict[str, dict[str, float]] = {"computed": {}, "paper": {}}
    for kind, mapping in (("computed", computed), ("paper", paper)):
        for label, r in mapping.items():
            value = real_number(r, f"argument {kind}[{label!r}]")
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{kind}[{label!r}]: expected a radius >= 0, got {r!r}")
            radii[kind][str(label)] = value
    labels = list(dict.fromkeys([*radii["computed"], *radii["paper"]]))
    colours = dict(zip(labels, ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                "#8c564b"] * (len(labels) // 6 + 1), strict=False))
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    fig = new_figure(figsize)
    ax, zoom = fig.subplots(1, 2, width_ratios=[1.1, 1])
    widths = _nested_widths(radii["computed"])
    for kind, style in (("computed", "-"), ("paper", "--")):
        for label, r in sorted(radii[kind].items(), key=lambda kv: -kv[1]):
            ax.plot(r * np.cos(theta), r * np.sin(theta), linestyle=style, color=colours[label],
                    linewidth=widths.get(label, 1.6) if kind == "computed" else 1.6)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x_1$")
    ax.set_ylabel(r"$x_2$")
    ax.grid(True, linewidth=0.3)
    fig.legend(handles=_example41_legend(radii, colours), loc="outside lower center",
               fontsize=FONT_PT, ncols=1, frameon=False)
    # the same circles cut along the x₁ axis, zoomed on the computed radii: close radii
    # (Example 4.1's 2.500127 and 2.475127) are apart here
    ours = radii["computed"]
    lo, hi = min(ours.values()), max(ours.values())
    pad = max(0.02, 0.15 * (hi - lo))
    for row, (label, r) in enumerate(sorted(ours.items(), key=lambda kv: kv[1])):
        zoom.plot([r, r], [row - 0.35, row + 0.35], color=colours[label], linewidth=2.2)
        zoom.annotate(_radius_text(r), (r, row + 0.4), ha="center", va="bottom",
                      fontsize=FONT_PT)
        zoom.annotate(label, (lo - pad * 0.9, row), ha="left", va="center", fontsize=FONT_PT,
                      color=colours[label])
    zoom.set_xlim(lo - pad, hi + pad)
    zoom.set_ylim(-0.7, len(ours) - 0.1)
    zoom.set_yticks([])
    zoom.set_xlabel("radius (computed sets)")
    zoom.grid(True, axis="x", linewidth=0.3)
    zoom.set_title("zoom: where each circle meets the $x_1$ axis", fontsize=FONT_PT)
    return fig


def _radius_text(r: float) -> str:
    """A radius as the figure writes it, in the legend and on the zoom alike (six decimals,
    trailing zeros dropped)."""
    return f"{r:.6f}".rstrip("0").rstrip(".")


def _nested_widths(radii: Mapping[str, float], close: float = 0.02) -> dict[str, float]:
    """Line widths of circles so that near-coincident ones all show.

    Circles are drawn from the largest down; one whose radius is within ``close`` (relative)
    of smaller ones is drawn wider by 2.4 pt for each of them, so that it shows as a band on
    both sides of the narrower circles drawn over it (Example 4.1: the direct set's circle,
    r = 2.500127, and the hierarchical one, r = 2.475127, are 0.6 px apart at the book's size).
    """
    return {label: 1.6 + 2.4 * sum(1 for other in radii.values()
                                   if other < r and r - other <= close * max(r, 1e-12))
            for label, r in radii.items()}


def _example41_legend(radii: Mapping[str, Mapping[str, float]],
                      colours: Mapping[str, str]) -> list[Any]:
    """One entry per set (its colour, both radii) and one per line style (what it shows).

    Only the solid lines are computed here, exactly; the dashed ones are the paper's stated
    radii, whatever the labels say.
    """
    handles: list[Any] = []
    widths = _nested_widths(radii["computed"])
    for label, colour in colours.items():
        parts = []
        if label in radii["computed"]:
            parts.append(f"r = {_radius_text(radii['computed'][label])} here")
        if label in radii["paper"]:
            parts.append(f"r = {_radius_text(radii['paper'][label])} in the paper")
        handles.append(Line2D([], [], color=colour, linewidth=widths.get(label, 1.6),
                              label=f"{label}: " + ", ".join(parts)))
    handles.append(Line2D([], [], color="0.2", linestyle="-",
                          label="solid: computed here (exact)"))
    if radii["paper"]:
        handles.append(Line2D([], [], color="0.2", linestyle="--",
                              label="dashed: stated in the paper"))
    return handles
