"""Figures of the book's chapters beyond the paper's four: robustness along a path, initial sets,
the U′/ε trade-off, tubes at chosen steps, timing growth, plans, branch roots and the complexity
comparison.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from hierstl._validation import (
    as_float_array,
    positive_precision,
    sample_times,
)

from .base import (
    ABSTRACT_COLOR,
    CONCRETE_COLOR,
    FONT_PT,
    PAGE_WIDTH,
    as_outputs,
    as_path,
    line_collection,
    new_figure,
    plot_workspace,
)
from .overlays import fill_set, plot_runs
from .panels import (
    draw_sets_panel,
    grid_size,
    label_plane_axes,
    pretty_label,
    tube_set_at,
    workspace_limits,
)

__all__ = [
    "fig_branch_roots",
    "fig_complexity",
    "fig_initial_sets",
    "fig_input_set_tradeoff",
    "fig_path_robustness",
    "fig_plans",
    "fig_timing_growth",
    "fig_tube_steps",
    "fig_workspace_and_error",
]


def fig_path_robustness(regions: Mapping[str, Any], q: Any, times: Any,
                        parts: Mapping[str, Any], *,
                        figsize: tuple[float, float] = (PAGE_WIDTH, 3.6)) -> Figure:
    """A path among the regions (left) and the robustness of formulas from every sample (right).

    Samples where a robustness is ``−∞`` (an F-window past the end of the trace) or ``+∞`` are
    not part of the curve; they are marked with ▼ at the bottom (▲ at the top) of the axes in
    the curve's colour, and the legend says from when, so that the figure shows which formula
    reaches ``±∞`` and which stays finite.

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
        (``±inf`` where a window runs past the end of the trace). Labels in the parser's syntax
        are shown with logical symbols (:func:`pretty_label`).
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``q`` is not ``(T, 2)`` with ``T`` matching ``times`` or has non-finite values.
    TypeError
        If a part has no ``robustness`` method.
    """
    t = sample_times(times)
    path = as_path(q, "q", t.size)
    fig = new_figure(figsize)
    ax0, ax1 = fig.subplots(1, 2)
    plot_workspace(ax0, regions)
    _fit_workspace(ax0, regions)
    ax0.plot(path[:, 0], path[:, 1], ".-", color=ABSTRACT_COLOR, markersize=3, zorder=5)
    ax0.set(xlabel="$y_1$", ylabel="$y_2$")
    ax0.set_title(r"path $\mathbf{q}$ (red) and regions", fontsize=FONT_PT)
    for n, (label, formula) in enumerate(parts.items()):
        if not hasattr(formula, "robustness"):
            raise TypeError(f"parts[{label!r}]: expected a formula with robustness(), got "
                            f"{type(formula).__name__}")
        rho = np.asarray(formula.robustness(path, t), dtype=float)
        _robustness_curve(ax1, t, rho, pretty_label(str(label)), f"C{n}")
    ax1.axhline(0, color="k", linewidth=0.5)
    ax1.set(xlabel=r"$\tau_k$ (s)", ylabel=r"$\rho(\mathbf{q}, k)$")
    ax1.set_title("robustness from each sample $k$", fontsize=FONT_PT)
    ax1.grid(True, linewidth=0.3)
    fig.legend(*ax1.get_legend_handles_labels(), loc="outside lower center", ncols=1,
               fontsize=FONT_PT, frameon=False)
    return fig


def _fit_workspace(ax: Any, regions: Mapping[str, Any]) -> None:
    """Limits of ``ax`` on the workspace (with equal aspect, the axes box shrinks, not the
    data range grows)."""
    limits = workspace_limits(regions)
    if limits is not None:
        ax.set_xlim(limits[0][0], limits[1][0])
        ax.set_ylim(limits[0][1], limits[1][1])
    ax.set_aspect("equal", adjustable="box")


def _robustness_curve(ax: Any, t: np.ndarray, rho: np.ndarray, label: str, colour: str) -> None:
    """The finite part of a robustness signal, with ``±∞`` samples marked at the axes' edges."""
    text = label
    for value, marker, y in ((-np.inf, "v", 0.015), (np.inf, "^", 0.985)):
        hit = rho == value
        if hit.any():
            ax.plot(t[hit], np.full(hit.sum(), y), marker, color=colour, markersize=4,
                    linestyle="none", transform=ax.get_xaxis_transform(), clip_on=False)
            sign = "−" if value < 0 else "+"
            text += f"; {sign}∞ from {t[hit][0]:g} s ({'▼' if value < 0 else '▲'})"
    ax.plot(t, np.where(np.isfinite(rho), rho, np.nan), color=colour, label=text)


def fig_initial_sets(regions: Mapping[str, Any], sets: Mapping[str, Any], *,
                     figsize: tuple[float, float] = (PAGE_WIDTH, 4.6)) -> Figure:
    """Initial sets of several approaches drawn over the workspace.

    Each set is drawn as *one* set, whatever its number of convex pieces: the first as a merged
    fill with the outline of its union, the others as the outline of their union with a hatch
    (no translucent fills stacked over each other), each in its own colour.

    Parameters
    ----------
    regions
        ``name -> region`` of the workspace (see :func:`plot_workspace`).
    sets
        ``label -> set`` (a union with ``pieces``, a polytope, …; see :func:`region_outlines`),
        e.g. ``{"direct": …, "hierarchical": …}`` (mathtext such as
        ``r"$\\mathbb{S}^{\\Sigma}_{\\varphi}$"`` is typeset).
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``sets`` is not a non-empty mapping or a set cannot be outlined.
    """
    if not isinstance(sets, Mapping) or not sets:
        raise ValueError("sets: expected a non-empty mapping label -> set")
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    plot_workspace(ax, regions)
    looks = [("#1f77b4", None), ("#ff7f0e", "\\\\"), ("#9467bd", ".."), ("#8c564b", "xx")]
    for n, (label, region) in enumerate(sets.items()):
        colour, hatch = looks[n % len(looks)]
        fill_set(ax, region, color=colour, alpha=0.35, fill=n == 0, hatch=hatch,
                 linewidth=1.0 if n == 0 else 1.8, zorder=3 + n, label=str(label),
                 what=f"sets[{label!r}]")
    limits = workspace_limits(regions)
    if limits is not None:
        ax.set_xlim(limits[0][0], limits[1][0])
        ax.set_ylim(limits[0][1], limits[1][1])
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=FONT_PT, ncols=1,
              frameon=False)
    ax.set_xlabel(r"$x_1$")
    ax.set_ylabel(r"$x_2$")
    return fig


def fig_input_set_tradeoff(panels: Mapping[str, Any], chosen: Mapping[str, tuple[float, float]],
                           *, figsize: tuple[float, float] = (PAGE_WIDTH, 3.4)) -> Figure:
    """Largest admissible ``U′`` against ε, one panel per example.

    Parameters
    ----------
    panels
        ``title -> tradeoff`` with arrays ``eps``, ``designed``, ``fixed`` and a ``size_name``
        (e.g. :class:`hierstl.report.InputSetTradeoff`).
    chosen
        ``title -> (ε, size)`` of the paper's choice, drawn as a red dot.
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``panels`` is empty.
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
        ax.set(xlabel=r"$\varepsilon$", ylabel=f"largest $U'$ {curve.size_name}")
        ax.set_title(title, fontsize=FONT_PT)
        ax.grid(True, linewidth=0.3)
        ax.legend(fontsize=FONT_PT)
    return fig


def fig_tube_steps(regions: Mapping[str, Any], rows: Sequence[tuple[Any, Sequence[int], str]],
                   *, figsize: tuple[float, float] | None = None) -> Figure:
    """Tubes of a tTLT at a few steps: one row of panels per tube, one panel per step.

    Each row is titled with its tube's subformula; each panel draws the set as one merged fill
    with its outline (:func:`~hierstl.plotting.base.fill_set`) and gets a zoom inset where the
    set is small in the workspace (near a deadline the tube is the tightened target).

    Parameters
    ----------
    regions
        ``name -> region`` drawn under every panel (see :func:`plot_workspace`).
    rows
        ``(tube, steps, colour)``: a tube with ``at(k)`` (e.g. :class:`hierstl.ttlt.Tube`), the
        steps ``k`` to draw and the fill colour.
    figsize
        Figure size in inches; default the page width, the height from the workspace.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``rows`` is empty, or a tube stores no set (or the whole space) at a requested step.
    """
    if not rows:
        raise ValueError("rows: expected at least one (tube, steps, colour)")
    n_cols = max(len(steps) for _, steps, _ in rows)
    limits = workspace_limits(regions)
    fig = new_figure(figsize or grid_size(limits, len(rows), n_cols, row_title=0.25))
    subfigs: Any = fig.subfigures(len(rows), 1, squeeze=False)  # an array of SubFigure
    for subfig, (tube, steps, colour) in zip(np.ravel(subfigs), rows, strict=True):
        label = pretty_label(str(getattr(tube, "label", "")))
        base = "s" if getattr(tube, "time_base", "absolute") == "relative" else "k"
        subfig.suptitle(f"tube of {label}" if label else "tube", fontsize=FONT_PT)
        axes = np.atleast_1d(subfig.subplots(1, n_cols, squeeze=False)).reshape(-1)
        for c, ax in enumerate(axes):
            if c >= len(steps):
                ax.set_visible(False)
                continue
            region, kind = tube_set_at(tube, int(steps[c]))
            if kind != "set":
                what = "empty" if kind == "empty" else f"the {kind}"
                raise ValueError(f"rows: tube {label!r} is {what} at step {steps[c]}, "
                                 "nothing to draw")
            draw_sets_panel(ax, regions, [(None, region, colour)], limits=limits)
            ax.set_title(f"{base} = {int(steps[c])}", fontsize=FONT_PT)
    return label_plane_axes(fig)


def fig_timing_growth(counts: Sequence[int], closed_loop_seconds: Sequence[float],
                      growth: Any, *, figsize: tuple[float, float] = (PAGE_WIDTH, 3.4)) -> Figure:
    """Cost against the number of realizations (left) and against the window length (right).

    Parameters
    ----------
    counts, closed_loop_seconds
        Numbers of realizations and the closed-loop time for each.
    growth
        Construction times per window end: attributes ``windows``, ``reach_seconds``,
        ``reach_safe_seconds`` (e.g. :class:`hierstl.report.ConstructionGrowth`).
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``counts`` and ``closed_loop_seconds`` are not non-empty 1-D arrays of one shape.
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
    ax0.set_title("abstract run once + batched realizations", fontsize=FONT_PT)
    ax0.grid(True, which="both", linewidth=0.3)
    windows = as_float_array(growth.windows, "growth.windows")
    ax1.plot(windows, 1e3 * as_float_array(growth.reach_seconds, "reach_seconds"), "o-",
             label=r"$F_{[0,b]} S_1$")
    ax1.plot(windows, 1e3 * as_float_array(growth.reach_safe_seconds, "reach_safe_seconds"),
             "s-", label=r"$G_{[0,\infty)}(X \wedge \neg O) \wedge F_{[0,b]} S_1$")
    ax1.set(xlabel="window end b (s)", ylabel="construction (ms)")
    ax1.set_title("Algorithm 1 against the window length", fontsize=FONT_PT)
    ax1.grid(True, linewidth=0.3)
    ax1.legend(fontsize=FONT_PT)
    return fig


def fig_plans(regions: Mapping[str, Any], plans: Mapping[str, Any], *, start: Any = None,
              title: str = "", figsize: tuple[float, float] = (PAGE_WIDTH, 4.6)) -> Figure:
    """Abstract paths ``q`` of several planners over the workspace (one colour each).

    Parameters
    ----------
    regions
        ``name -> region`` (see :func:`plot_workspace`).
    plans
        ``label -> (T, 2) path``.
    start
        Optional start point, drawn as a black dot.
    title
        Axes title.
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``plans`` is empty or a path is not ``(T, 2)`` with finite values.
    """
    if not plans:
        raise ValueError("plans: expected at least one path")
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    plot_workspace(ax, regions)
    _fit_workspace(ax, regions)
    colours = ["tab:red", "tab:blue", "tab:purple", "tab:orange", "tab:brown"]
    for n, (label, q) in enumerate(plans.items()):
        path = as_path(q, f"plans[{label!r}]", None)
        ax.plot(path[:, 0], path[:, 1], color=colours[n % len(colours)], label=str(label),
                zorder=5)
    if start is not None:
        ax.plot(*as_float_array(start, "start").reshape(2), "ko", zorder=6)
    ax.set(xlabel="$q_1$", ylabel="$q_2$")
    ax.set_title(title, fontsize=FONT_PT)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=FONT_PT, ncols=2,
              frameon=False)
    return fig


def fig_workspace_and_error(regions: Mapping[str, Any], y: Any, q: Any, times: Any, err: Any,
                            eps: float, *,
                            figsize: tuple[float, float] = (PAGE_WIDTH, 3.2)) -> Figure:
    """Outputs in the workspace (left, as Fig. 1) and their error against ε (right, as Fig. 3).

    Parameters
    ----------
    regions
        ``name -> region`` (see :func:`plot_workspace`).
    y
        ``(B, T, 2)`` (or ``(T, 2)``) concrete outputs.
    q
        ``(T, 2)`` abstract output.
    times
        ``(T,)`` sample times.
    err
        ``(B, T)`` errors ``‖y_k − q_k‖``.
    eps
        The certified precision ε > 0 (dashed line).
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If an array has the wrong shape or non-finite values, or ``eps`` is not positive.
    """
    y_arr = as_outputs(y, "y", None)
    q_arr = as_path(q, "q", y_arr.shape[1])
    t = sample_times(times)
    e = as_float_array(err, "err")
    if e.ndim != 2 or e.shape[1] != t.size:
        raise ValueError(f"err: expected shape (B, {t.size}), got {e.shape}")
    eps = positive_precision(eps)
    fig = new_figure(figsize)
    ax0, ax1 = fig.subplots(1, 2)
    plot_workspace(ax0, regions)
    _fit_workspace(ax0, regions)
    plot_runs(ax0, y_arr, q_arr, q_label="q (abstract)", y_width=0.6)
    ax0.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=FONT_PT, ncols=2,
               frameon=False)
    line_collection(ax1, t, e, colors=CONCRETE_COLOR, linewidths=0.5, alpha=0.45)
    ax1.plot(t, e.max(axis=0), color="#08306b", linewidth=1.2, label="max over runs")
    ax1.axhline(eps, color="k", linestyle="--", label=f"certified ε = {eps:g}")
    ax1.set(xlabel="time (s)", ylabel=r"$\|y_k - q_k\|$", ylim=(0, 1.3 * max(eps, e.max())))
    ax1.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=FONT_PT, ncols=2,
               frameon=False)
    return fig


def fig_complexity(rows: Sequence[Any], *,
                   figsize: tuple[float, float] = (PAGE_WIDTH, 3.4)) -> Figure:
    """Construction time (left) and facets stored in the tree (right) against the dimension.

    ``rows`` have ``dims``, ``approach``, ``finished``, ``time_s``, ``cap_s`` and ``n_facets``
    (e.g. :func:`hierstl.complexity.run_approach`); the concrete dimension is ``2·dims``. A run
    stopped at its cap is a cross at the cap, labelled ``> cap``.

    Parameters
    ----------
    rows
        The runs, with the attributes above.
    figsize
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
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
                ax0.semilogy([2 * r.dims], [r.cap_s], "x", color=col, ms=10,
                             label=f"{approach}: stopped at its cap")
                ax0.annotate(f"> {r.cap_s:g} s", (2 * r.dims, r.cap_s), color=col,
                             textcoords="offset points", xytext=(-8, 0), ha="right",
                             va="center", fontsize=FONT_PT)
        with_facets = [r for r in done if r.n_facets is not None]
        if with_facets:
            ax1.semilogy([2 * r.dims for r in with_facets], [r.n_facets for r in with_facets],
                         "o-", color=col, label=approach)
    ax0.set(xlabel="concrete dimension $n_x$", ylabel="construction time (s)")
    ax1.set(xlabel="concrete dimension $n_x$", ylabel="facets stored in the tree")
    for ax in (ax0, ax1):
        ax.set_xticks(sorted({2 * r.dims for r in rows}))
        ax.grid(True, which="both", linewidth=0.3)
        ax.margins(x=0.08, y=0.12)  # the crosses at the cap and the end points off the frame
    # one legend for both panels, below them: inside, it covered a data point
    handles, labels = ax0.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(handles), 4),
                   fontsize=FONT_PT, frameon=False)
    return fig


def fig_branch_roots(regions: Mapping[str, Any], roots: Mapping[str, Any],
                     runs: Mapping[str, Any] | None = None, *,
                     figsize: tuple[float, float] | None = None) -> Figure:
    """The root set of each branch of a disjunction at ``k = 0`` (one panel each); the abstract
    runs ``label -> (T, 2) path`` are drawn on the last panel.

    A root that is a union of pieces is drawn as one merged fill with the outline of the union.

    Parameters
    ----------
    regions
        ``name -> region`` drawn under every panel (see :func:`plot_workspace`).
    roots
        ``title -> root tube`` of each branch (with ``at(k)``, e.g. :class:`hierstl.ttlt.Tube`).
    runs
        Optional ``label -> (T, 2) path``, drawn on the last panel (legend below the figure).
    figsize
        Figure size in inches (default: the page width).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``roots`` is empty, a root stores no set at ``k = 0`` or a path is not ``(T, 2)``.
    """
    if not roots:
        raise ValueError("roots: expected at least one root tube")
    limits = workspace_limits(regions)
    fig = new_figure(figsize or grid_size(limits, 1, len(roots), legend=bool(runs)))
    axes = np.atleast_1d(fig.subplots(1, len(roots)))
    for ax, (title, tube) in zip(axes, roots.items(), strict=True):
        region, kind = tube_set_at(tube, 0)
        if kind != "set":
            what = "empty" if kind == "empty" else f"the {kind}"
            raise ValueError(f"roots[{title!r}]: the root is {what} at k = 0")
        draw_sets_panel(ax, regions, [(None, region, "tab:orange")], limits=limits)
        ax.set_title(f"{title} at k = 0", fontsize=FONT_PT)
    colours = ["tab:red", "tab:blue", "tab:purple"]
    for n, (label, q) in enumerate((runs or {}).items()):
        path = as_path(q, f"runs[{label!r}]", None)
        axes[-1].plot(path[:, 0], path[:, 1], color=colours[n % len(colours)], label=str(label),
                      linewidth=1.6, zorder=5)
        axes[-1].plot(*path[0], "o", color=colours[n % len(colours)], markersize=4, zorder=6)
    if runs:
        fig.legend(*axes[-1].get_legend_handles_labels(), loc="outside lower center",
                   ncols=len(runs), fontsize=FONT_PT, frameon=False)
    return label_plane_axes(fig)
