"""The stlpy comparison as the book states it: one verdict, its counts, and where they come from.

The stlpy chapter's table is computed once (``benchmarks/bench_stlpy.py --table``) and checked
in; the book reads it. Everything the book says about it is written here, from that file, so
the first page, the overview and the chapter say the same thing and follow whatever table is
checked in:

* :func:`stlpy_table` loads it (``None`` when the checkout has none);
* :func:`stored_run` writes the sentence that goes wherever a page reads a stored run: the
  file, the command, the commit, the date and the machine (each resumed part of the run too);
* :func:`stlpy_verdict` is the one sentence with the counts (cells in which every run of a
  method satisfies the specification) *and* what changes their meaning: the horizons, the
  number of runs, that a solve past its time limit counts as a failure, the re-planned MICP's
  cap per cell and the time limits of the run;
* :func:`stlpy_counts` and :func:`open_loop_drift` give the numbers the chapter's prose quotes;
* :func:`stlpy_speed_table` sets the hierarchy's seconds beside the MILP backend's, per cell;
  :func:`solved_cells` names the cells a method solves;
* :func:`stlpy_map_figure` draws the map of the horizon × disturbance campaign.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

from .book_table import Table
from .toc import BOOK_DIR

__all__ = ["STLPY_RESULTS", "open_loop_drift", "solved_cells", "stlpy_counts",
           "stlpy_map_figure", "stlpy_speed_table", "stlpy_table", "stlpy_verdict", "stored_run"]

#: The folder of the stored runs the book reads (``stlpy_table.json``, ``stlpy_speed.json``,
#: ``stlpy_map.parquet`` and its provenance).
STLPY_RESULTS = BOOK_DIR.parent / "benchmarks" / "results"
#: The time limits of a run, in the words of the verdict (key of the provenance's ``limits``).
_LIMITS = {"milp_time_limit": "a MILP solve", "micp_time_limit": "an MICP solve",
           "micp_step_limit": "a re-plan", "gradient_cap": "a gradient solve",
           "direct_cap": "a direct tTLT"}


def _path(name: str, results: Path | str | None) -> Path:
    where = Path(results) if results is not None else STLPY_RESULTS
    return where / name if where.is_dir() else where


def stlpy_table(results: Path | str | None = None) -> dict[str, Any] | None:
    """The checked-in stlpy table, or ``None`` when there is none (or it cannot be read).

    Parameters
    ----------
    results : path, optional
        The table (``stlpy_table.json``) or the folder holding it; :data:`STLPY_RESULTS` by
        default.

    Returns
    -------
    dict or None
        The JSON document (``provenance``, ``columns``, ``complete``, ``rows``).
    """
    try:
        doc = json.loads(_path("stlpy_table.json", results).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and "rows" in doc else None


def _runs(provenance: Mapping[str, Any] | None) -> list[Mapping[str, Any]]:
    """The parts of a (possibly resumed) run, latest first."""
    out = []
    while provenance:
        out.append(provenance)
        provenance = provenance.get("resumed_from")
    return out


def _day(stamp: str) -> str:
    try:
        return datetime.fromisoformat(stamp).strftime("%-d %b %Y")
    except (TypeError, ValueError):
        return str(stamp)


def _command(text: str) -> str:
    """The command without its environment prefix (``PYTHONPATH=… python`` → ``python``)."""
    words = [w for w in str(text).split() if "=" not in w.split("/")[0]]
    if words and words[0].endswith("python"):
        words[0] = "python"
    return " ".join(words)


def stored_run(provenance: Mapping[str, Any] | None, file: str) -> str:
    """The sentence for a page that reads a stored run: what, by which command, when, where.

    Parameters
    ----------
    provenance : Mapping or None
        The run's provenance (``command``, ``commit``, ``date``, ``machine``, ``nproc``; a
        resumed run's earlier parts under ``resumed_from``). ``None``: the file is missing.
    file : str
        The file read, relative to the repository (``benchmarks/results/…``).

    Returns
    -------
    str
        MyST markdown, one sentence.
    """
    if not provenance:
        return (f"Not shown in this build: the stored run `{file}` is not in this checkout "
                "(it is computed by `make bench`).")
    runs = _runs(provenance)
    first, last = runs[-1], runs[0]
    commits = ", ".join(f"`{str(r.get('commit', '?'))[:7]}`" for r in reversed(runs))
    when = _day(first.get("date", "?"))
    if last.get("finished") or len(runs) > 1:
        end = _day(last.get("finished", last.get("date", "?")))
        when = when if end == when else f"{when} to {end}"
    parts = f" in {len(runs)} parts" if len(runs) > 1 else ""
    cores = f" with {last['nproc']} cores shared with other jobs" if last.get("nproc") else ""
    words = str(last.get("machine", "")).split()
    machine = f"a {words[0]} {words[-2] if len(words) > 2 else ''} machine".replace("  ", " ") \
        if words else "an unrecorded machine"
    return (f"Read from a stored run, not computed when this page was built: `{file}`, written "
            f"by `{_command(last.get('command', '?'))}`{parts} at "
            f"commit{'s' if len(runs) > 1 else ''} {commits}, {when}, on {machine}{cores}.")


def _applicable(doc: Mapping[str, Any], w_bar: float) -> list[str]:
    from hierstl.interop.stlpy import COLUMN_TITLES

    present = {r["backend"] for r in doc["rows"]
               if float(r["w_bar"]) == w_bar and r.get("status") != "not applicable"}
    order = [c for c in doc.get("columns", COLUMN_TITLES) if c in present]
    return order + sorted(present - set(order))


def _levels(doc: Mapping[str, Any]) -> list[float]:
    return sorted({float(r["w_bar"]) for r in doc["rows"]})


def stlpy_counts(doc: Mapping[str, Any]) -> dict[str, int]:
    """The counts the verdict states, by name: ``cells_w<i>`` and ``solved_<backend>_w<i>``.

    ``i`` numbers the disturbance levels of the table from the smallest (``w0``: w̄ = 0).

    Parameters
    ----------
    doc : Mapping
        The table document (:func:`stlpy_table`).

    Returns
    -------
    dict of str to int
    """
    from hierstl.interop.stlpy import table_summary

    out = {}
    for i, w_bar in enumerate(_levels(doc)):
        summary = table_summary(dict(doc), w_bar)
        out[f"cells_w{i}"] = summary["cells"]
        for backend in _applicable(doc, w_bar):
            out[f"solved_{backend}_w{i}"] = summary["solved"].get(backend, 0)
    return out


def _limits(doc: Mapping[str, Any]) -> tuple[str, str]:
    """(the time limits per solve, the re-planned MICP's cap per cell), over every part."""
    values: dict[str, set[float]] = {}
    for run in _runs(doc.get("provenance")):
        for key, value in (run.get("limits") or {}).items():
            values.setdefault(key, set()).add(float(value))

    def span(key: str) -> str:
        got = sorted(values[key])
        return f"{got[0]:g}–{got[-1]:g}" if len(got) > 1 else f"{got[0]:g}"

    per_solve = ", ".join(f"{span(k)} s for {what}" for k, what in _LIMITS.items()
                          if k in values)
    cap = span("mpc_cap") if "mpc_cap" in values else ""
    return per_solve, cap


def _count(n: int, noun: str) -> str:
    """``"1 scenario"``, ``"7 scenarios"``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _horizons(doc: Mapping[str, Any]) -> str:
    kinds = list(dict.fromkeys(str(r.get("horizon", "")) for r in doc["rows"]))
    words = {"stlpy": "stlpy's own horizon T", "stretched": "a longer T of ours"}
    named = [words.get(k, k) for k in kinds if k]
    return f"{_count(len(named), 'horizon')} ({' and '.join(named)})"


def stlpy_verdict(doc: Mapping[str, Any] | None = None) -> str | None:
    """The verdict of the stlpy comparison, in one paragraph, from the checked-in table.

    For each disturbance level w̄ of the table and each method, the number of (scenario,
    horizon) cells in which every run satisfied the specification by stlpy's own robustness
    with u ∈ U — and, in the same paragraph, what changes the meaning of those numbers: which
    horizons, how many runs per cell, that a solve past its time limit counts as a failure,
    the re-planned MICP's cap per cell, and the run's limits and provenance.

    Parameters
    ----------
    doc : Mapping, optional
        The table document; :func:`stlpy_table` by default.

    Returns
    -------
    str or None
        MyST markdown; ``None`` when there is no table.
    """
    from hierstl.interop.stlpy import COLUMN_TITLES

    doc = doc if doc is not None else stlpy_table()
    if doc is None or not doc.get("rows"):
        return None
    counts = stlpy_counts(doc)
    scenarios = len({r["scenario"] for r in doc["rows"]})
    levels = _levels(doc)
    n_runs = doc.get("provenance", {}).get("n_runs")
    parts = []
    for i, w_bar in enumerate(levels):
        said = ", ".join(f"{COLUMN_TITLES.get(b, b).replace(', ', ' with ')} "
                         f"**{counts[f'solved_{b}_w{i}']}**" for b in _applicable(doc, w_bar))
        parts.append(f"at $\\bar w = {w_bar:g}$: {said}")
    per_solve, cap = _limits(doc)
    cap_text = (f" The re-planned MICP stops at a cap of {cap} s per cell; a capped cell shows "
                "its rate over the runs that finished and does not count as solved."
                if cap else "")
    incomplete = "" if doc.get("complete", True) else " The run did not compute every cell."
    cells = _count(counts["cells_w0"], "cell")
    return (f"{_count(scenarios, 'scenario')} × {_horizons(doc)} = {cells}, "
            f"{n_runs or 'several'} runs per cell; a cell counts for a method when "
            "every run satisfies the specification by stlpy's robustness with $u \\in U$ — "
            + "; ".join(parts) + f". A solve past its time limit ({per_solve}) is a "
            f"timeout and counts as a failure.{cap_text}{incomplete} "
            + stored_run(doc.get("provenance"), "benchmarks/results/stlpy_table.json"))


def open_loop_drift(doc: Mapping[str, Any], backend: str = "micp") -> dict[str, Any]:
    """How a plan computed once fares under disturbance: its cells' success rates at the
    largest w̄.

    Parameters
    ----------
    doc : Mapping
        The table document.
    backend : str, default "micp"
        The method (the open-loop MICP by default).

    Returns
    -------
    dict
        ``w_bar``, ``cells`` (cells where it planned), ``all_runs`` (cells where every run
        satisfied φ), ``half_or_fewer`` (cells where at most half did) and ``median`` (the
        median rate).
    """
    w_bar = _levels(doc)[-1]
    rates = [float(r["success_rate"]) for r in doc["rows"]
             if r["backend"] == backend and float(r["w_bar"]) == w_bar and r.get("n_runs")]
    return {"w_bar": w_bar, "cells": len(rates), "all_runs": sum(r == 1.0 for r in rates),
            "half_or_fewer": sum(r <= 0.5 for r in rates),
            "median": statistics.median(rates) if rates else math.nan}


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def stlpy_speed_table(doc: Mapping[str, Any], w_bar: float | None = None) -> Table:
    """The hierarchy's seconds per cell beside the MILP backend's, at the stretched horizons.

    The two backends of a cell ran back to back on the same scenario, so their ratio is the
    fairer reading of times taken on a shared machine.

    Parameters
    ----------
    doc : Mapping
        The table document.
    w_bar : float, optional
        The disturbance level (the table's largest by default).

    Returns
    -------
    Table
        Scenario, T, the tTLT's construction, its closed-loop runs and their total, the MILP
        backend's total and the ratio MILP / tTLT (> 1: the tTLT is faster).
    """
    from hierstl.interop.stlpy import SCENARIOS

    level = _levels(doc)[-1] if w_bar is None else w_bar
    cell = {(r["scenario"], r["backend"]): r for r in doc["rows"]
            if r.get("horizon") == "stretched" and float(r["w_bar"]) == level}
    rows = []
    for name in SCENARIOS:
        t, m = cell.get((name, "ttlt")), cell.get((name, "milp"))
        if t is None:
            continue
        if not t.get("n_runs"):
            rows.append((name, t["T"], "—", "—", f"— ({t.get('status', 'no runs')})", "—", "—"))
            continue
        total = m.get("total_seconds") if m is not None and m.get("n_runs") else None
        if _finite(total):
            m_txt, ratio = f"{total:.3f}", f"{total / t['total_seconds']:.2f}"
        else:
            m_txt, ratio = f"— ({m.get('status') if m else 'not run'})", "—"
        rows.append((name, t["T"], f"{t['construct_seconds']:.3f}", f"{t['online_seconds']:.3f}",
                     f"{t['total_seconds']:.3f}", m_txt, ratio))
    n_runs = doc.get("provenance", {}).get("n_runs")
    runs = f"tTLT, {n_runs} runs (s)" if n_runs else "tTLT runs (s)"
    return Table(("scenario", "T", "tTLT construction (s)", runs, "tTLT total (s)",
                  "MILP total (s)", "MILP / tTLT"), tuple(rows),
                 title=f"The hierarchy's cost per cell (w̄ = {level:g}, the stretched horizons)")


def solved_cells(doc: Mapping[str, Any], backend: str, w_bar: float) -> str:
    """The cells in which every run of ``backend`` satisfied φ at ``w_bar``, as text.

    Parameters
    ----------
    doc : Mapping
        The table document.
    backend : str
        A column of the table (``"ttlt"``, ``"gradient"`` …).
    w_bar : float
        The disturbance level.

    Returns
    -------
    str
        ``"reach_avoid (T = 60) and either_or (T = 80)"``, or ``"no cell"``.
    """
    from hierstl.interop.stlpy import table_summary

    where = table_summary(dict(doc), w_bar)["solved_where"].get(backend, [])
    named = [w.replace(" T=", " (T = ") + ")" for w in where]
    if not named:
        return "no cell"
    return named[0] if len(named) == 1 else ", ".join(named[:-1]) + " and " + named[-1]


def stlpy_map_figure(grid: Any, methods: tuple[str, ...] = ("ttlt", "micp", "micp_mpc")) -> Any:
    """The map of a horizon × disturbance campaign: one panel per scenario and method.

    Each panel's colour is the success rate over the jobs' runs; the number in a cell is the
    online time per step and run (three digits and a unit); a hatched cell is a job that
    produced no runs.

    Parameters
    ----------
    grid : pandas.DataFrame
        The campaign's table (columns scenario, backend, T, w_bar, success_rate,
        worst_robustness, seconds_per_step).
    methods : tuple of str
        The methods drawn, in this order (those absent from the table are left out).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    import numpy as np

    from hierstl.interop.stlpy import COLUMN_TITLES
    from hierstl.plotting import PAGE_WIDTH, duration_text

    shown = [b for b in methods if b in set(grid["backend"])]
    names = list(dict.fromkeys(grid["scenario"]))
    fig, axes = plt.subplots(len(names), len(shown), squeeze=False, constrained_layout=True,
                             figsize=(PAGE_WIDTH, 2.7 * len(names)))
    image = None
    for i, name in enumerate(names):
        sub = grid[grid["scenario"] == name]
        horizons, levels = sorted(set(sub["T"])), sorted(set(sub["w_bar"]))
        for j, backend in enumerate(shown):
            ax = axes[i, j]
            rate = np.full((len(levels), len(horizons)), np.nan)
            for _, r in sub[sub["backend"] == backend].iterrows():
                a, c = levels.index(r["w_bar"]), horizons.index(r["T"])
                if math.isfinite(r["worst_robustness"]):
                    rate[a, c] = r["success_rate"]
                    step = r.get("seconds_per_step")
                    if _finite(step):
                        ax.text(c, a, duration_text(step), ha="center", va="center", fontsize=9)
                else:  # the job ran no runs
                    ax.add_patch(plt.Rectangle((c - 0.5, a - 0.5), 1, 1, fill=False,
                                               hatch="//", color="0.5"))
            image = ax.imshow(rate, vmin=0, vmax=1, cmap="RdYlGn", origin="lower",
                              aspect="auto")
            ax.set_xticks(range(len(horizons)), [str(t) for t in horizons])
            ax.set_yticks(range(len(levels)), [f"{w:g}" for w in levels])
            ax.set_xlabel("horizon T")
            ax.set_ylabel("w̄")
            ax.set_title(f"{name.replace('_', ' ')}\n{COLUMN_TITLES.get(backend, backend)}",
                         fontsize=9)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.6, label="success rate")
    return fig
