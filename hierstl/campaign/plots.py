"""The campaign table as figures: success rate and time per group (e.g. per backend).

Both functions read a campaign table (:mod:`hierstl.campaign.table`) through
:func:`~hierstl.campaign.table.summarize` and draw on a :class:`matplotlib.figure.Figure` made
directly (no ``pyplot``: safe under ``Agg``, nothing kept alive globally), or on the axes given.
A failed job (status error or timeout) counts as no success and has no time; the number of
failed jobs is written on its bar.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from hierstl.plotting import DisplayFigure

from .table import FAILED, summarize

__all__ = ["campaign_figure", "plot_success_rate", "plot_times", "plot_worst_robustness"]

#: How the figures write column and group names (one not listed: with spaces for ``_``).
WORDS = {"total_seconds": "time per job", "construct_seconds": "construction per job",
         "online_seconds": "online time per job", "job_seconds": "wall time per job",
         "milp": "MILP", "ttlt": "tTLT", "micp": "MICP", "micp_mpc": "MICP re-planned"}


def _words(name: str) -> str:
    """A column or group name as words (``reach_avoid`` → ``reach avoid``)."""
    return WORDS.get(name, name.replace("_", " "))


def _axes(ax: Axes | None, figsize: tuple[float, float]) -> Axes:
    if ax is not None:
        return ax
    return DisplayFigure(figsize=figsize, layout="constrained").add_subplot()


def _group_axis(ax: Axes, by: str | Sequence[str]) -> None:
    """Name the grouping column(s) on the x axis, in words."""
    ax.set_xlabel(_words(by) if isinstance(by, str) else " / ".join(map(_words, by)))


def _labels(index: pd.Index) -> list[str]:
    """One tick label per group; the parts of a multi-column group on separate lines."""
    parts = [k if isinstance(k, tuple) else (k,) for k in index]
    return ["\n".join(textwrap.fill(_words(str(p)), 10) for p in k) for k in parts]


def plot_success_rate(table: pd.DataFrame, by: str | Sequence[str] = "backend", *,
                      ax: Axes | None = None, figsize: tuple[float, float] = (6.0, 3.2)) -> Axes:
    """Bar chart: fraction of the jobs of each group whose every run met the specification.

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table with ``success`` and ``status`` columns.
    by : str or sequence of str
        Grouping column(s).
    ax : matplotlib.axes.Axes, optional
        Draw here (default: a new figure, ``ax.figure``).
    figsize : (float, float)
        Size of a new figure.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    KeyError
        A column is missing (named).
    """
    summary = summarize(table, by)
    ax = _axes(ax, figsize)
    labels = _labels(summary.index)
    bars = ax.bar(labels, summary["success_rate"].to_numpy(float), color="#4c8c4a")
    for bar, jobs, failed in zip(bars, summary["jobs"], summary["failed"], strict=True):
        note = f"{int(jobs)} jobs" + (f", {int(failed)} failed" if failed else "")
        ax.annotate(note, (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center", va="bottom", fontsize=9, xytext=(0, 2),
                    textcoords="offset points")
    ax.set_ylim(0.0, 1.1)
    ax.set_ylabel("success rate (jobs)")
    _group_axis(ax, by)
    return ax


def plot_times(table: pd.DataFrame, by: str | Sequence[str] = "backend",
               time_column: str = "total_seconds", *, ax: Axes | None = None,
               figsize: tuple[float, float] = (6.0, 3.2)) -> Axes:
    """Box plot (log scale) of a time column per group, over the jobs that finished.

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table.
    time_column : str
        Seconds to show (default ``total_seconds``).
    by, ax, figsize
        As for :func:`plot_success_rate`.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    KeyError
        A column is missing (named).
    """
    summary = summarize(table, by, time_column)  # checks the columns
    keys = [by] if isinstance(by, str) else list(by)
    finished = table[~table["status"].isin(FAILED)]
    groups = {(k if isinstance(k, tuple) else (k,)): v.dropna().to_numpy(float)
              for k, v in finished.groupby(keys, sort=True, dropna=False)[time_column]}
    ax = _axes(ax, figsize)
    data = [groups.get(k if isinstance(k, tuple) else (k,), np.array([])) for k in summary.index]
    data = [values if values.size else np.array([np.nan]) for values in data]
    ax.boxplot(data, tick_labels=_labels(summary.index))
    ax.set_yscale("log")
    ax.set_ylabel(f"{_words(time_column)} (s)")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    _group_axis(ax, by)
    return ax


def plot_worst_robustness(table: pd.DataFrame, by: str | Sequence[str] = "backend", *,
                          ax: Axes | None = None,
                          figsize: tuple[float, float] = (6.0, 3.2)) -> Axes:
    """The worst robustness over the runs of each finished job, one dot per job, per group.

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table with ``worst_robustness`` and ``status`` columns.
    by, ax, figsize
        As for :func:`plot_success_rate`.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    KeyError
        A column is missing (named).
    """
    summary = summarize(table, by, "worst_robustness")  # checks the columns
    keys = [by] if isinstance(by, str) else list(by)
    finished = table[~table["status"].isin(FAILED)]
    groups = {(k if isinstance(k, tuple) else (k,)): v.dropna().to_numpy(float)
              for k, v in finished.groupby(keys, sort=True, dropna=False)["worst_robustness"]}
    ax = _axes(ax, figsize)
    for n, k in enumerate(summary.index):
        values = groups.get(k if isinstance(k, tuple) else (k,), np.array([]))
        ax.plot(np.full(values.size, n), values, "o", color="#4c8c4a", alpha=0.8)
    ax.set_xticks(range(len(summary.index)), _labels(summary.index))
    ax.set_xlim(-0.5, len(summary.index) - 0.5)
    ax.axhline(0.0, color="0.3", linewidth=0.8)
    ax.set_ylabel("worst robustness of a job's runs")
    _group_axis(ax, by)
    return ax


def campaign_figure(table: pd.DataFrame, by: str | Sequence[str] = "backend",
                    time_column: str = "total_seconds", *,
                    figsize: tuple[float, float] = (6.8, 3.4)) -> Figure:
    """Success rate (or, when every job succeeded, the worst robustness of each job: a panel of
    bars all at 1 says nothing more than its title) and time per group side by side (the
    book's campaign figure).

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table.
    by : str or sequence of str
        Grouping column(s).
    time_column : str
        Seconds shown in the right panel.
    figsize : (float, float)
        Figure size.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    KeyError
        A column is missing (named).
    """
    fig = DisplayFigure(figsize=figsize, layout="constrained")
    left, right = fig.subplots(1, 2)
    summary = summarize(table, by, time_column)
    if "worst_robustness" in table.columns and (summary["success_rate"] == 1.0).all():
        plot_worst_robustness(table, by, ax=left)
        left.set_title(f"every job succeeded ({int(summary['jobs'].sum())} jobs)", fontsize=9)
    else:
        plot_success_rate(table, by, ax=left)
    plot_times(table, by, time_column, ax=right)
    return fig
