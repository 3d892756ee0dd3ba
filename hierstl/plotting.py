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

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import io

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

__all__ = [
    "ABSTRACT_COLOR",
    "CONCRETE_COLOR",
    "DisplayFigure",
    "fig1_workspace",
    "fig2_components",
    "fig3_error",
    "fig4_inputs",
    "fig_example41",
    "new_figure",
    "plot_workspace",
    "region_outlines",
    "region_style",
    "save_figure",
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


def _as_float_array(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a numeric array, got {type(value).__name__}") from exc
    return arr


def _check_finite(arr: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name}: non-finite value at index {index}")


def _number(value: Any, name: str) -> float:
    """``float(value)`` with an error naming the argument."""
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a number, got {value!r}") from exc


def _precision(eps: Any, name: str = "eps") -> float:
    """A finite precision ε > 0."""
    value = _number(eps, name)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: expected a positive precision, got {eps!r}")
    return value


def _output_dir(directory: str | Path, name: str = "directory") -> Path:
    """``directory`` as a Path, created if missing; clear error if a file stands there."""
    out = Path(directory)
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise NotADirectoryError(f"{name}: {str(parent)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _times(times: Any) -> np.ndarray:
    t = _as_float_array(times, "times")
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"times: expected shape (T,) with T >= 2, got {t.shape}")
    _check_finite(t, "times")
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise ValueError(f"times: not strictly increasing at step {k + 1} ({t[k]} -> {t[k + 1]})")
    return t


def _outputs(y: Any, name: str, n_steps: int | None) -> np.ndarray:
    """Return ``y`` as ``(B, T, 2)``; accepts ``(T, 2)`` for a single realization."""
    arr = _as_float_array(y, name)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise ValueError(f"{name}: expected shape (B, T, 2) or (T, 2), got {np.shape(y)}")
    if n_steps is not None and arr.shape[1] != n_steps:
        raise ValueError(f"{name}: has {arr.shape[1]} samples, expected {n_steps}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name}: empty array of shape {arr.shape}")
    _check_finite(arr, name)
    return arr


def _path(q: Any, name: str, n_steps: int | None, width: int = 2) -> np.ndarray:
    arr = _as_float_array(q, name)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name}: expected shape (T, {width}), got {arr.shape}")
    if n_steps is not None and arr.shape[0] != n_steps:
        raise ValueError(f"{name}: has {arr.shape[0]} samples, expected {n_steps}")
    _check_finite(arr, name)
    return arr


def _box_bounds(bounds: Any, name: str, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds per input component.

    Accepts a pair ``(lo, hi)`` of length-``dim`` arrays (scalars broadcast), or a set with
    ``vertices()`` (then the bounds are its bounding box — exact for boxes, an outer
    approximation otherwise).
    """
    if hasattr(bounds, "vertices"):
        verts = bounds.vertices() if callable(bounds.vertices) else bounds.vertices
        verts = _as_float_array(verts, f"{name}.vertices()")
        if verts.ndim != 2 or verts.shape[1] != dim or verts.shape[0] == 0:
            raise ValueError(f"{name}: vertices of shape {verts.shape}, expected (m, {dim})")
        return verts.min(axis=0), verts.max(axis=0)
    try:
        lo, hi = bounds
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected (lo, hi) or a set with vertices()") from exc
    lo = np.broadcast_to(_as_float_array(lo, f"{name}[0]"), (dim,)).copy()
    hi = np.broadcast_to(_as_float_array(hi, f"{name}[1]"), (dim,)).copy()
    _check_finite(lo, f"{name}[0]")
    _check_finite(hi, f"{name}[1]")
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
        verts = _as_float_array(region, name)
        if verts.ndim != 2 or verts.shape[1] != 2:
            raise ValueError(f"{name}: expected polygon vertices (m, 2), got {verts.shape}")
        _check_finite(verts, name)
        return [verts] if verts.shape[0] else []
    if hasattr(region, "pieces"):
        outlines: list[np.ndarray] = []
        for i, piece in enumerate(region.pieces):
            outlines.extend(region_outlines(piece, f"{name}.pieces[{i}]"))
        return outlines
    if hasattr(region, "vertices"):
        verts = region.vertices() if callable(region.vertices) else region.vertices
        verts = _as_float_array(verts, f"{name}.vertices()")
        if verts.size == 0:
            return []
        if verts.ndim != 2 or verts.shape[1] != 2:
            raise ValueError(f"{name}: only 2-D regions can be drawn, vertices have {verts.shape}")
        _check_finite(verts, f"{name}.vertices()")
        return [_convex_order(verts)]
    if hasattr(region, "center") and hasattr(region, "radius"):
        centre = _as_float_array(region.center, f"{name}.center").reshape(-1)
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


def fig1_workspace(
    regions: Mapping[str, Any],
    y: Any,
    q: Any,
    *,
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    figsize: tuple[float, float] = (6.4, 5.2),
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

    Returns
    -------
    matplotlib.figure.Figure
    """
    y_arr = _outputs(y, "y", None)
    q_arr = _path(q, "q", y_arr.shape[1])
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    plot_workspace(ax, regions, styles)
    _lines(ax, y_arr[..., 0], y_arr[..., 1], colors=CONCRETE_COLOR, linewidths=0.8, zorder=3,
           label=f"y ({y_arr.shape[0]} realizations)")
    ax.plot(q_arr[:, 0], q_arr[:, 1], color=ABSTRACT_COLOR, linewidth=1.6, zorder=4, label="q")
    ax.plot(*q_arr[0], marker="o", color=ABSTRACT_COLOR, markersize=5, zorder=5)
    ax.set_xlabel(r"$y_{1,k}$, $q_{1,k}$")
    ax.set_ylabel(r"$y_{2,k}$, $q_{2,k}$")
    ax.legend(loc="best", fontsize=9)
    return fig


def fig2_components(
    times: Any,
    y: Any,
    q: Any,
    windows: Mapping[str, tuple[float, float]] | None = None,
    *,
    figsize: tuple[float, float] = (7.0, 5.0),
) -> Figure:
    """Fig. 2: both output components over time, with the formula's time windows shaded.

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
    t = _times(times)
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
    fig = new_figure(figsize)
    axes = fig.subplots(2, 1, sharex=True)
    shades = ["#f2d7a6", "#cde6c8", "#d9d2f0", "#f5c6cb"]
    for i, ax in enumerate(axes):
        for j, (name, (t0, t1)) in enumerate(windows.items()):
            ax.axvspan(t0, t1, color=shades[j % len(shades)], alpha=0.5, zorder=0,
                       label=name if i == 0 else None)
        _lines(ax, t, y_arr[..., i], colors=CONCRETE_COLOR, linewidths=0.8, zorder=2,
               label="y" if i == 0 else None)
        ax.plot(t, q_arr[:, i], color=ABSTRACT_COLOR, linewidth=1.4, zorder=3,
                label="q" if i == 0 else None)
        ax.set_ylabel(rf"$y_{{{i + 1},k}}$, $q_{{{i + 1},k}}$")
        ax.grid(True, linewidth=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(loc="best", fontsize=8)
    return fig


def fig3_error(times: Any, err: Any, eps: float, *, figsize: tuple[float, float] = (7.0, 3.4)
               ) -> Figure:
    """Fig. 3: the output error ``‖y_k − q_k‖`` of every realization against the precision ε.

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
    t = _times(times)
    e = _as_float_array(err, "err")
    if e.ndim == 1:
        e = e[None]
    if e.ndim != 2 or e.shape[1] != t.size:
        raise ValueError(f"err: expected shape (B, {t.size}), got {np.shape(err)}")
    _check_finite(e, "err")
    if (e < 0).any():
        index = tuple(int(i) for i in np.argwhere(e < 0)[0])
        raise ValueError(f"err: a norm cannot be negative (index {index})")
    eps = _precision(eps)
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    _lines(ax, t, e, colors=CONCRETE_COLOR, linewidths=0.8, label=r"$\|y_k - q_k\|$")
    ax.axhline(eps, color="black", linestyle="--", linewidth=1.2, label=rf"$\varepsilon = {eps:g}$")
    ax.set_ylim(0.0, max(eps, float(e.max())) * 1.15)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"$\|y_k - q_k\|$")
    ax.grid(True, linewidth=0.3)
    ax.legend(loc="upper right", fontsize=9)
    return fig


def fig4_inputs(
    times: Any,
    u: Any,
    v: Any,
    U_bounds: Any,
    V_bounds: Any,
    *,
    figsize: tuple[float, float] = (7.0, 5.0),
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
    t = _times(times)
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
        for bound in (u_lo[i], u_hi[i]):
            ax.axhline(bound, color=_U_BOUND_COLOR, linestyle="--", linewidth=1.0)
        for bound in (v_lo[i], v_hi[i]):
            ax.axhline(bound, color=_V_BOUND_COLOR, linestyle="--", linewidth=1.0)
        ax.set_ylabel(rf"$u_{{{i + 1},k}}$, $v_{{{i + 1},k}}$")
        ax.set_xlim(t[0], t[-1])
        ax.grid(True, linewidth=0.3)
        ax.legend(loc="upper right", fontsize=8, ncols=2)
    axes[-1].set_xlabel("time (s)")
    return fig


def fig_example41(
    computed: Mapping[str, float],
    paper: Mapping[str, float] | None = None,
    *,
    figsize: tuple[float, float] = (5.6, 5.2),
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
            value = _number(r, f"{kind}[{label!r}]")
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{kind}[{label!r}]: expected a radius >= 0, got {r!r}")
            radii[kind][str(label)] = value
    labels = list(dict.fromkeys([*radii["computed"], *radii["paper"]]))
    colours = dict(zip(labels, ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                "#8c564b"] * (len(labels) // 6 + 1), strict=False))
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    fig = new_figure(figsize)
    ax = fig.add_subplot()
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
    out = _output_dir(directory)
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
