"""Rerun recordings (``.rrd``) of closed-loop runs, scrubbable along a time axis in seconds.

:func:`record_run` writes one file with a dedicated :class:`rerun.RecordingStream` saved to disk:
no viewer is spawned, nothing goes over the network, and the global recording is untouched. Open
the result with ``rerun logs/section5.rrd``; the file carries a default layout (the workspace
beside the output error and one plot per input component).

Written for rerun-sdk 0.41: timelines ``time`` (a duration, seconds) and ``step`` (the sample
index ``k``), columns sent in one call per entity with :meth:`rerun.RecordingStream.send_columns`
(no Python loop over time steps).

Entities
--------
``workspace/<name>``
    Static :class:`rerun.LineStrips2D`: closed outlines of every region (workspace, obstacles,
    targets), one strip per convex piece.
``workspace/q_path``, ``workspace/y_paths``
    Static strips of the whole abstract output and of every concrete realization.
``workspace/q``, ``workspace/y``
    :class:`rerun.Points2D` per step: ``q_k`` and the ``B`` points ``y_k`` of all realizations.
``workspace/tubes``
    Optional :class:`rerun.LineStrips2D` per step: outlines of the active tube(s) at step ``k``,
    labelled with the tube's name (no strips at steps where none is active).
``error/norm``, ``error/max``, ``error/eps``
    :class:`rerun.Scalars`: ``‖y_k − q_k‖`` of every realization (one series each), their maximum,
    and the precision ε if given.
``inputs/u1``, ``inputs/u2``, …, ``inputs/v1``, …
    :class:`rerun.Scalars`: each component of ``u_k`` (one series per realization) and ``v_k``,
    at the times ``τ_k`` of the step they act on (``k = 0 … T−2``).
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hierstl._validation import (
    as_float_array,
    check_finite,
    output_directory,
    positive_precision,
    sample_times,
)
from hierstl.plotting import region_outlines

__all__ = ["RecordingInfo", "record_run"]

_RED = (214, 39, 40)
_LIGHT_BLUE = (127, 191, 234)
_GREY = (140, 140, 140)
_GREEN = (44, 160, 44)
_BLACK = (20, 20, 20)
_TUBE = (148, 103, 189)


@dataclass(frozen=True)
class RecordingInfo:
    """What :func:`record_run` wrote.

    Attributes
    ----------
    path
        The ``.rrd`` file.
    entities
        Entity paths logged, in order.
    n_steps
        Number of samples ``T``.
    n_realizations
        Number of concrete realizations ``B``.
    """

    path: Path
    entities: tuple[str, ...]
    n_steps: int
    n_realizations: int


def _array(value: Any, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a finite float array of the given shape (``None`` = any size)."""
    arr = as_float_array(value, name)
    expected = "(" + ", ".join("·" if s is None else str(s) for s in shape) + ")"
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape,
                                                                              strict=True)):
        raise ValueError(f"{name}: expected shape {expected}, got {arr.shape}")
    check_finite(arr, name)
    return arr


def _region_color(name: str) -> tuple[int, int, int]:
    if name.upper().startswith("X"):
        return _BLACK
    if name.upper().startswith("O"):
        return _GREY
    return _GREEN


def _closed(outline: np.ndarray) -> np.ndarray:
    return np.vstack([outline, outline[:1]])


def _tube_strips(tubes: Sequence[Any], n_steps: int) -> tuple[list[np.ndarray], list[str],
                                                                 list[int]]:
    if len(tubes) != n_steps:
        raise ValueError(f"tubes: expected one entry per step ({n_steps}), got {len(tubes)}")
    strips: list[np.ndarray] = []
    labels: list[str] = []
    counts: list[int] = []
    for k, entry in enumerate(tubes):
        if entry is None:
            counts.append(0)
            continue
        named = entry.items() if isinstance(entry, Mapping) else [("tube", entry)]
        before = len(strips)
        for tube_name, region in named:
            if region is None:
                continue
            for outline in region_outlines(region, f"tubes[{k}][{tube_name!r}]"):
                strips.append(_closed(outline))
                labels.append(str(tube_name))
        counts.append(len(strips) - before)
    return strips, labels, counts


def _blueprint(n_u: int, n_v: int) -> Any:
    """Default viewer layout: the workspace beside the error and one plot per input component."""
    import rerun.blueprint as rrb

    inputs = [rrb.TimeSeriesView(origin="inputs", name=f"inputs, component {i + 1}",
                                 contents=[f"/inputs/u{i + 1}", f"/inputs/v{i + 1}"])
              for i in range(max(n_u, n_v))]
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial2DView(origin="workspace", name="workspace: y (blue), q (red), tube"),
        rrb.Vertical(rrb.TimeSeriesView(origin="error", name="‖y_k − q_k‖ and ε"), *inputs),
    ))


def record_run(
    path: str | Path,
    times: Any,
    regions: Mapping[str, Any],
    q: Any,
    y: Any,
    u: Any,
    v: Any,
    errors: Any | None = None,
    tubes: Sequence[Any] | None = None,
    *,
    eps: float | None = None,
    application_id: str = "hierstl",
    recording_id: str | None = None,
) -> RecordingInfo:
    """Write a closed-loop run to an ``.rrd`` file.

    Parameters
    ----------
    path
        Output file (parent directories are created).
    times
        ``(T,)`` sample times ``τ_k`` in seconds, strictly increasing.
    regions
        ``name -> region`` (anything :func:`hierstl.plotting.region_outlines` accepts).
    q
        ``(T, 2)`` abstract output.
    y
        ``(B, T, 2)`` concrete outputs.
    u
        ``(B, T-1, n_u)`` concrete inputs.
    v
        ``(T-1, n_v)`` abstract inputs.
    errors
        ``(B, T)`` output errors ``‖y_k − q_k‖``; computed from ``y`` and ``q`` if ``None``.
    tubes
        Optional, one entry per step: ``None``, a region, or ``name -> region`` of the tube(s)
        active at step ``k``.
    eps
        Optional precision ε, logged as the series ``error/eps``.
    application_id, recording_id
        Rerun store identifiers (a random recording id if ``None``).

    Returns
    -------
    RecordingInfo
    """
    import rerun as rr

    t = sample_times(times)
    arrays = _run_arrays(t, q, y, u, v, errors)
    if not isinstance(regions, Mapping):
        raise TypeError(f"regions: expected a mapping name -> region, got {type(regions).__name__}")
    region_strips = {str(name): [_closed(o) for o in region_outlines(reg, f"regions[{name!r}]")]
                     for name, reg in regions.items()}
    tube_data = _tube_strips(tubes, t.size) if tubes is not None else None
    if eps is not None:
        eps = positive_precision(eps)

    out = Path(path)
    if out.is_dir():
        raise IsADirectoryError(f"path: {str(out)!r} is a directory, expected an .rrd file name")
    output_directory(out.parent, "path")
    rec = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()),
                             make_default=False, make_thread_default=False)
    rec.save(out, default_blueprint=_blueprint(arrays.u.shape[2], arrays.v.shape[1]))
    log = _Log(rec, t)
    try:
        _log_workspace(log, region_strips, arrays, tube_data)
        _log_errors(log, arrays, eps)
        _log_inputs(log, arrays)
        rec.flush()
    finally:
        rec.disconnect()
    return RecordingInfo(out, tuple(log.entities), t.size, arrays.y.shape[0])


@dataclass(frozen=True)
class _RunArrays:
    """The checked arrays of one run: ``q (T, 2)``, ``y (B, T, 2)``, ``u (B, T-1, n_u)``,
    ``v (T-1, n_v)``, ``err (B, T)``."""

    q: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    err: np.ndarray


def _run_arrays(t: np.ndarray, q: Any, y: Any, u: Any, v: Any, errors: Any) -> _RunArrays:
    n_steps = t.size
    y_arr = _array(y, "y", (None, n_steps, 2))
    n_real = y_arr.shape[0]
    if n_real == 0:
        raise ValueError("y: no realizations (B = 0)")
    q_arr = _array(q, "q", (n_steps, 2))
    u_arr = _array(u, "u", (n_real, n_steps - 1, None))
    v_arr = _array(v, "v", (n_steps - 1, None))
    if errors is None:
        err = np.linalg.norm(y_arr - q_arr[None], axis=-1)
    else:
        err = _array(errors, "errors", (n_real, n_steps))
    return _RunArrays(q_arr, y_arr, u_arr, v_arr, err)


class _Log:
    """Logging into one recording stream: static archetypes and columns on the ``time``
    (duration, seconds) and ``step`` timelines; remembers the entities in order."""

    def __init__(self, rec: Any, t: np.ndarray) -> None:
        self.rec, self.t = rec, t
        self.entities: list[str] = []

    def static(self, entity: str, archetype: Any) -> None:
        self.rec.log(entity, archetype, static=True)
        self.entities.append(entity)

    def columns(self, entity: str, n: int, cols: Any) -> None:
        import rerun as rr

        index = [rr.TimeColumn("time", duration=self.t[:n]),
                 rr.TimeColumn("step", sequence=np.arange(n))]
        self.rec.send_columns(entity, indexes=index, columns=cols)
        if entity not in self.entities:
            self.entities.append(entity)


def _log_workspace(log: _Log, region_strips: Mapping[str, list[np.ndarray]], arrays: _RunArrays,
                   tube_data: tuple[list[np.ndarray], list[str], list[int]] | None) -> None:
    """Regions and whole paths (static), q_k and the y_k per step, the active tubes."""
    import rerun as rr

    q_arr, y_arr = arrays.q, arrays.y
    n_real, n_steps = y_arr.shape[0], y_arr.shape[1]
    for name, strips in region_strips.items():
        log.static(f"workspace/{name}", rr.LineStrips2D(strips, colors=[_region_color(name)],
                                                        labels=[name] * len(strips)))
    log.static("workspace/q_path", rr.LineStrips2D([q_arr], colors=[_RED], radii=[0.04]))
    log.static("workspace/y_paths", rr.LineStrips2D(list(y_arr), colors=[_LIGHT_BLUE],
                                                    radii=[0.01]))
    log.columns("workspace/q", n_steps, rr.Points2D.columns(positions=q_arr, colors=[_RED] *
                                                            n_steps, radii=[0.12] * n_steps))
    y_steps = np.ascontiguousarray(y_arr.transpose(1, 0, 2)).reshape(-1, 2)
    log.columns("workspace/y", n_steps,
                rr.Points2D.columns(positions=y_steps).partition([n_real] * n_steps))
    if tube_data is not None:
        strips, labels, counts = tube_data
        log.columns("workspace/tubes", n_steps,
                    rr.LineStrips2D.columns(strips=strips, labels=labels).partition(counts))


def _realization_names(n_real: int) -> list[str]:
    return [f"realization {b}" for b in range(n_real)]


def _log_errors(log: _Log, arrays: _RunArrays, eps: float | None) -> None:
    """``‖y_k − q_k‖`` of every realization, their maximum and ε."""
    import rerun as rr

    err = arrays.err
    n_real, n_steps = err.shape
    log.static("error/norm", rr.SeriesLines(colors=[_LIGHT_BLUE] * n_real,
                                            names=_realization_names(n_real)))
    log.columns("error/norm", n_steps,
                rr.Scalars.columns(scalars=err.T.reshape(-1)).partition([n_real] * n_steps))
    log.columns("error/max", n_steps, rr.Scalars.columns(scalars=err.max(axis=0)))
    if eps is not None:
        log.static("error/eps", rr.SeriesLines(colors=[_BLACK], names=["ε"]))
        log.columns("error/eps", n_steps, rr.Scalars.columns(scalars=np.full(n_steps, eps)))


def _log_inputs(log: _Log, arrays: _RunArrays) -> None:
    """Each component of ``u_k`` (one series per realization) and of ``v_k``."""
    import rerun as rr

    u_arr, v_arr = arrays.u, arrays.v
    n_real, n_inputs = u_arr.shape[0], u_arr.shape[1]
    for i in range(u_arr.shape[2]):
        entity = f"inputs/u{i + 1}"
        log.static(entity, rr.SeriesLines(colors=[_LIGHT_BLUE] * n_real,
                                          names=_realization_names(n_real)))
        values = np.ascontiguousarray(u_arr[:, :, i].T).reshape(-1)
        log.columns(entity, n_inputs,
                    rr.Scalars.columns(scalars=values).partition([n_real] * n_inputs))
    for i in range(v_arr.shape[1]):
        entity = f"inputs/v{i + 1}"
        log.static(entity, rr.SeriesLines(colors=[_RED], names=[f"v{i + 1}"]))
        log.columns(entity, n_inputs, rr.Scalars.columns(scalars=v_arr[:, i]))
