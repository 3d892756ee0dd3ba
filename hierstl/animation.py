"""An animation of a closed-loop run: the active tube, q and the cloud of y, step by step.

:func:`animate_run` draws, for a selection of steps k, the workspace, the set of the tTLT tube
that is active at k (z_k lies in it), the abstract output path q_0 … q_k with q_k marked and the
ε-disc around it, and the concrete outputs y_k of every realization as a cloud of points. The
frames are rendered by matplotlib and returned as its JavaScript HTML animation
(:meth:`matplotlib.animation.Animation.to_jshtml`): every frame is embedded as a base64 PNG and
the player is inline JavaScript, so the animation plays offline in a static page and loads no
script from another host (the player's one remote resource, a CDN stylesheet for its button
icons, is removed by :func:`offline_html` and the icons replaced by text glyphs).
:func:`animate_closed_loop` reads these arrays from a
:class:`~hierstl.hierarchy.ClosedLoopResult`.

Keep animations small: the page stores every frame; 48 frames of the Section V run at the default
5.6 × 3.9 in and 100 dpi are about 1.6 MB of HTML.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.figure import Figure

from hierstl._validation import as_float_array, check_finite, sample_times
from hierstl.plotting import (
    ABSTRACT_COLOR,
    CONCRETE_COLOR,
    FONT_PT,
    plot_workspace,
)
from hierstl.treeplot import draw_set, pretty_label

__all__ = [
    "RunAnimation",
    "active_tubes",
    "animate_closed_loop",
    "animate_run",
    "frame_steps",
    "offline_html",
]

#: Text glyphs for the player's Font Awesome icons (the stylesheet would come from a CDN).
_ICONS = {
    "minus": "−", "fast-backward": "|◀", "step-backward": "◁|", "play fa-flip-horizontal": "◀",
    "pause": "❚❚", "play": "▶", "step-forward": "|▷", "fast-forward": "▶|", "plus": "+",
}
_REMOTE_STYLESHEET = re.compile(r"<link\s+rel=\"stylesheet\"\s+href=\"https?://[^\"]*\"\s*/?>")
_ICON = re.compile(r'<i class="fa fa-([a-z -]+?)"></i>')


def offline_html(html: str) -> str:
    """Matplotlib's JavaScript player without remote resources.

    ``to_jshtml`` links the Font Awesome stylesheet from a CDN for its button icons; offline the
    buttons would be blank. The link is dropped and every icon replaced by a text glyph.

    Parameters
    ----------
    html : str
        Output of :meth:`matplotlib.animation.Animation.to_jshtml`.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If an ``http(s)`` reference remains (a template this function does not know).
    """
    out = _REMOTE_STYLESHEET.sub("", html)
    out = _ICON.sub(lambda m: _ICONS.get(m.group(1), m.group(1)), out)
    left = re.findall(r"(?:src|href)\s*=\s*[\"']?https?://", out)
    if left:
        raise ValueError(f"offline_html: {len(left)} remote reference(s) remain in the player")
    return out


@dataclass(frozen=True)
class RunAnimation:
    """A rendered animation.

    Attributes
    ----------
    html
        The self-contained player (:meth:`~matplotlib.animation.Animation.to_jshtml`): inline
        JavaScript and the frames as base64 PNG images.
    steps
        The step k shown in each frame, in order.
    dpi
        Resolution of the frames.
    poster
        The last frame as a PNG: what a viewer without JavaScript shows (a notebook's
        ``image/png`` alternative to the HTML player; a static page shows the player).
    """

    html: str
    steps: tuple[int, ...]
    dpi: float
    poster: bytes = b""

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return len(self.steps)

    @property
    def size_bytes(self) -> int:
        """Size of the HTML (what the page stores)."""
        return len(self.html.encode("utf-8"))

    def _repr_html_(self) -> str:
        return self.html

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict[str, Any]:
        bundle: dict[str, Any] = {"text/html": self.html, "text/plain": str(self)}
        if self.poster:
            bundle["image/png"] = self.poster
        return bundle

    def __str__(self) -> str:
        return (f"animation: {self.n_frames} frames (k = {self.steps[0]}…{self.steps[-1]}), "
                f"{self.dpi:g} dpi, {self.size_bytes / 1e6:.2f} MB of HTML")


def frame_steps(n_samples: int, frames: int) -> tuple[int, ...]:
    """``frames`` distinct steps evenly spread over 0 … n_samples − 1 (both ends included).

    Parameters
    ----------
    n_samples : int
        Samples of the run (T).
    frames : int
        Number of steps wanted (2 ≤ frames ≤ n_samples).

    Returns
    -------
    tuple of int
        Strictly increasing, first 0, last n_samples − 1, gaps differing by at most one.

    Raises
    ------
    ValueError
        If ``frames`` < 2 or more frames than samples are asked for.
    """
    for name, value in (("n_samples", n_samples), ("frames", frames)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise TypeError(f"frame_steps: {name} must be an int, got {value!r}")
    n_samples, frames = int(n_samples), int(frames)
    if frames < 2:
        raise ValueError(f"frames: need at least 2 frames, got {frames}")
    if frames > n_samples:
        raise ValueError(f"frames: {frames} frames asked for a run of {n_samples} samples")
    # floor(x + 1/2), not numpy's half-to-even rounding: distinct for spacing >= 1
    picks = np.floor(np.linspace(0, n_samples - 1, frames) + 0.5).astype(int)
    return tuple(int(k) for k in picks)


def _steps(steps: Any, n_samples: int) -> tuple[int, ...]:
    if isinstance(steps, int | np.integer) and not isinstance(steps, bool):
        return frame_steps(n_samples, int(steps))
    if not isinstance(steps, Sequence) or len(steps) == 0:
        raise TypeError(f"frames: expected a number of frames or a non-empty sequence of steps, "
                        f"got {steps!r}")
    out = []
    for i, k in enumerate(steps):
        if isinstance(k, bool) or not isinstance(k, int | np.integer):
            raise TypeError(f"frames[{i}]: expected an int step, got {k!r}")
        if not 0 <= int(k) < n_samples:
            raise ValueError(f"frames[{i}] = {k}: outside the run's steps 0…{n_samples - 1}")
        out.append(int(k))
    return tuple(out)


def animate_run(
    times: Any,
    q: Any,
    y: Any,
    *,
    tube_sets: Sequence[Any] | None = None,
    labels: Sequence[str] | None = None,
    regions: Mapping[str, Any] | None = None,
    eps: float | None = None,
    frames: Any = 48,
    dpi: float = 100.0,
    figsize: tuple[float, float] = (5.6, 3.9),
    interval_ms: int = 160,
) -> RunAnimation:
    """Render the run as a JavaScript HTML animation (module docstring).

    The frames are shown at their pixel size (``figsize`` × ``dpi``), so the default keeps
    every text at least 9 pt on the page.

    Parameters
    ----------
    times
        ``(T,)`` sample times in seconds.
    q
        ``(T, 2)`` abstract outputs.
    y
        ``(B, T, 2)`` concrete outputs (or ``(T, 2)`` for one realization).
    tube_sets
        Optional, one entry per step: the active tube's set at k (``None`` or a non-set where
        there is none), e.g. ``AbstractRun.tube_sets``.
    labels
        Optional name of the active tube per step (a shorter sequence repeats its last entry).
    regions
        Workspace ``name -> region`` drawn in every frame.
    eps
        Draw the ε-disc around q_k.
    frames
        The number of frames (evenly spread, first and last step included) or the steps.
    dpi, figsize, interval_ms
        Frame resolution, size (inches) and delay between frames in the player.

    Returns
    -------
    RunAnimation

    Raises
    ------
    ValueError, TypeError
        Shapes that do not match, non-finite values, bad frame selections (named).
    """
    t, q_arr, y_arr, eps = _run_arrays(times, q, y, tube_sets, labels, eps)
    ks = _steps(frames, t.size)
    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    ax = fig.add_subplot()
    _frame_axes(ax, q_arr, y_arr, regions)
    frame = _Frame(ax, t, q_arr, y_arr, eps, tube_sets, labels)
    anim = FuncAnimation(fig, lambda i: frame.show(ks[i]), frames=len(ks), interval=interval_ms,
                         blit=False, repeat=True)
    html = offline_html(anim.to_jshtml(fps=max(1, round(1000 / interval_ms)),
                                       embed_frames=True, default_mode="loop"))
    frame.show(ks[-1])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return RunAnimation(html, ks, float(dpi), buffer.getvalue())


def _run_arrays(times: Any, q: Any, y: Any, tube_sets: Sequence[Any] | None,
                labels: Sequence[str] | None,
                eps: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, float | None]:
    """The checked ``times``, ``q``, ``y`` (as ``(B, T, 2)``) and ``eps`` of :func:`animate_run`."""
    t = sample_times(times)
    T = t.size
    q_arr = as_float_array(q, "q")
    if q_arr.shape != (T, 2):
        raise ValueError(f"q: expected shape ({T}, 2) to match times, got {q_arr.shape}")
    check_finite(q_arr, "q")
    y_arr = as_float_array(y, "y")
    if y_arr.ndim == 2:
        y_arr = y_arr[None]
    if y_arr.ndim != 3 or y_arr.shape[1:] != (T, 2):
        raise ValueError(f"y: expected shape (B, {T}, 2), got {y_arr.shape}")
    check_finite(y_arr, "y")
    if tube_sets is not None and len(tube_sets) != T:
        raise ValueError(f"tube_sets: expected one entry per sample ({T}), got {len(tube_sets)}")
    if labels is not None and len(labels) == 0:
        raise ValueError("labels: empty sequence")
    if eps is not None:
        eps = float(eps)
        if not (math.isfinite(eps) and eps > 0):
            raise ValueError(f"eps: expected a finite number > 0, got {eps}")
    return t, q_arr, y_arr, eps


def _frame_axes(ax: Any, q_arr: np.ndarray, y_arr: np.ndarray,
                regions: Mapping[str, Any] | None) -> None:
    """The workspace and limits that hold every frame (the regions, q and all y)."""
    if regions:
        plot_workspace(ax, regions)
    everything = np.vstack([q_arr, y_arr.reshape(-1, 2)])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    if regions:
        ax.autoscale_view()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        lo, hi = np.minimum(lo, [x0, y0]), np.maximum(hi, [x1, y1])
    pad = 0.03 * float(np.max(hi - lo) or 1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set(xlabel="output 1", ylabel="output 2")


class _Frame:
    """The artists of one frame (q so far, y_k, q_k, its ε-disc, the active tube), moved to
    step k by :meth:`show`."""

    def __init__(self, ax: Any, t: np.ndarray, q_arr: np.ndarray, y_arr: np.ndarray,
                 eps: float | None, tube_sets: Sequence[Any] | None,
                 labels: Sequence[str] | None) -> None:
        from matplotlib.patches import Circle, Patch

        self.ax, self.t, self.q, self.y = ax, t, q_arr, y_arr
        self.tube_sets, self.labels = tube_sets, labels
        (self.path,) = ax.plot([], [], color=ABSTRACT_COLOR, lw=1.4, zorder=6,
                               label=r"$\mathbf{q}$ (so far)")
        self.cloud = ax.scatter(y_arr[:, 0, 0], y_arr[:, 0, 1], s=7, color=CONCRETE_COLOR,
                                edgecolors="#2b6f9e", linewidths=0.3, zorder=7,
                                label=f"$y_k$ of {y_arr.shape[0]} runs")
        (self.head,) = ax.plot([], [], "o", color=ABSTRACT_COLOR, ms=4, zorder=8)
        self.disc = None
        if eps is not None:
            self.disc = Circle((q_arr[0, 0], q_arr[0, 1]), eps, fill=False, ls="--", lw=0.9,
                               color=ABSTRACT_COLOR, zorder=8,
                               label=r"$\varepsilon$-disc around $q_k$")
            ax.add_patch(self.disc)
        handles = [self.path, self.cloud] + ([self.disc] if self.disc is not None else [])
        if tube_sets is not None:
            handles.append(Patch(facecolor="#f7b267", label="active tube at $k$"))
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2,
                  fontsize=FONT_PT, frameon=False)
        self.drawn: list[Any] = []

    def label_at(self, k: int) -> str:
        if self.labels is None:
            return ""
        return pretty_label(str(self.labels[min(k, len(self.labels) - 1)]))

    def show(self, k: int) -> list[Any]:
        for artist in self.drawn:
            artist.remove()
        self.drawn.clear()
        if self.tube_sets is not None:
            region = self.tube_sets[k]
            if region is not None and hasattr(region, "contains"):
                before = len(self.ax.patches)
                draw_set(self.ax, region, f"tube_sets[{k}]")
                self.drawn.extend(self.ax.patches[before:])
        q = self.q
        self.path.set_data(q[: k + 1, 0], q[: k + 1, 1])
        self.head.set_data([q[k, 0]], [q[k, 1]])
        self.cloud.set_offsets(self.y[:, k])
        if self.disc is not None:
            self.disc.center = (q[k, 0], q[k, 1])
        active = self.label_at(k)
        self.ax.set_title(f"t = {self.t[k]:g} s (k = {k})"
                          + (f" · active: {active}" if active else ""), fontsize=FONT_PT)
        return [self.path, self.head, self.cloud]


def active_tubes(result: Any) -> tuple[dict[str, Any] | None, ...]:
    """The active tube per sample k = 0…T of a closed-loop run, as ``{label: set}``.

    Read from ``AbstractRun.tube_sets`` (the set z_k lies in) and ``AbstractRun.active`` (its
    label; the last label is repeated for the final sample). An entry is ``None`` where the run
    stores no set, or where the set does not contain z_k (a self-check). This is the ``tubes``
    argument of :func:`hierstl.recording.record_run`.

    Parameters
    ----------
    result : ClosedLoopResult
        A run of :func:`hierstl.hierarchy.closed_loop`.

    Returns
    -------
    tuple of (dict or None)
        One entry per sample.
    """
    abstract = result.abstract
    z = np.asarray(abstract.z, dtype=float)
    sets = list(getattr(abstract, "tube_sets", ()) or ())
    labels = list(abstract.active) or ["tube"]
    out: list[dict[str, Any] | None] = []
    for k in range(z.shape[0]):
        region = sets[k] if k < len(sets) else None
        if region is None or not hasattr(region, "contains") or not bool(
                np.all(region.contains(z[k][None]))):
            out.append(None)
        else:
            out.append({str(labels[min(k, len(labels) - 1)]): region})
    return tuple(out)


def animate_closed_loop(
    result: Any, regions: Mapping[str, Any] | None = None, *, frames: Any = 48, **kw: Any
) -> RunAnimation:
    """:func:`animate_run` on a :class:`~hierstl.hierarchy.ClosedLoopResult`: its times, q,
    the y of every realization, the active tube's set per step (``AbstractRun.tube_sets``),
    the active tube's label and ε.

    Parameters
    ----------
    result : ClosedLoopResult
        A run of :func:`hierstl.hierarchy.closed_loop`.
    regions : mapping, optional
        Workspace ``name -> region``.
    frames : int or sequence of int
        As in :func:`animate_run`.
    **kw
        Further arguments of :func:`animate_run` (``dpi``, ``figsize``, ``eps``, …).

    Returns
    -------
    RunAnimation
    """
    abstract, concrete = result.abstract, result.concrete
    sets = list(getattr(abstract, "tube_sets", ()) or ())
    tube_sets = sets if len(sets) == len(abstract.times) else None
    labels = list(abstract.active) or None
    kw.setdefault("eps", result.eps)
    return animate_run(abstract.times, abstract.q, concrete.y, tube_sets=tube_sets,
                       labels=labels, regions=regions, frames=frames, **kw)
