"""The campaign table: one row per job, tidy (one column per parameter and per result), in
Parquet (pandas + pyarrow).

Columns, in order: ``key`` (the job's stable key), ``kind``, the job's parameters, ``status``
(``"ok"``, or the kind's own status, or ``"error"`` / ``"timeout"`` when the campaign had to
stop the job), ``message`` (why, for a failed job: the exception and where it was raised, the
signal that killed the process, or the time limit), the kind's result columns (missing for a
failed job), then ``job_seconds`` (wall time of the job's process, as the worker saw it),
``worker`` (its address) and ``finished_at`` (UTC, ISO 8601).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from .kinds import JobKind

__all__ = ["FAILED", "RUN_COLUMNS", "deterministic_columns", "read_table", "summarize",
           "to_frame", "write_table"]

#: Statuses the campaign writes for jobs it had to stop (rerun with ``retry_failed``).
FAILED = ("error", "timeout")
#: Columns the campaign adds to every row after the kind's results.
RUN_COLUMNS = ("job_seconds", "worker", "finished_at")
_LEADING = ("key", "kind")
_STATUS = ("status", "message")


def to_frame(rows: Iterable[Mapping[str, Any]], parameters: Sequence[str] = ()) -> pd.DataFrame:
    """Rows (dicts) as a table in the column order of the module docstring.

    Parameters
    ----------
    rows : iterable of Mapping
        One dict per job (as :func:`hierstl.campaign.run.run_campaign` builds them).
    parameters : sequence of str
        Parameter columns, in the order they should appear (others follow in first-seen order).

    Returns
    -------
    pandas.DataFrame
    """
    rows = list(rows)
    seen: dict[str, None] = {}
    for row in rows:
        seen.update(dict.fromkeys(row))
    params = [c for c in parameters if c in seen]
    tail = [c for c in RUN_COLUMNS if c in seen]
    fixed = {*_LEADING, *_STATUS, *params, *tail}
    results = [c for c in seen if c not in fixed]
    columns = [c for c in _LEADING if c in seen] + params + [c for c in _STATUS if c in seen]
    return pd.DataFrame(rows, columns=columns + results + tail)


def write_table(table: pd.DataFrame, path: str | Path) -> Path:
    """Write the table to Parquet atomically (a temporary file renamed over the old one).

    A column mixing strings with numbers (a kind that returns both under one name) is written
    as strings, since Parquet columns have one type.

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table (:func:`to_frame`).
    path : str or pathlib.Path
        The Parquet file (parent directories are created).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = table.copy()
    for column in table.columns:
        if table[column].dtype == object:
            kinds = {type(v) for v in table[column] if v is not None and not _is_nan(v)}
            if str in kinds and len(kinds) > 1:
                table[column] = [None if v is None or _is_nan(v) else str(v)
                                 for v in table[column]]
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    table.to_parquet(tmp, engine="pyarrow", index=False)
    os.replace(tmp, path)
    return path


def _is_nan(value: Any) -> bool:
    return isinstance(value, float) and value != value


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a campaign table.

    Parameters
    ----------
    path : str or pathlib.Path
        A Parquet file written by :func:`write_table`.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        The file is not a campaign table (no ``key`` or ``status`` column).
    """
    table = pd.read_parquet(path, engine="pyarrow")
    missing = [c for c in ("key", "kind", "status") if c not in table.columns]
    if missing:
        raise ValueError(f"{path}: not a campaign table (no column {', '.join(missing)})")
    return table


def deterministic_columns(table: pd.DataFrame) -> list[str]:
    """The columns that two runs of the same jobs must agree on: all but wall-clock times
    (``*_seconds``), the worker and the finishing time.

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table.

    Returns
    -------
    list of str
    """
    return [c for c in table.columns
            if c not in RUN_COLUMNS and not JobKind.is_timing(str(c))]


def summarize(table: pd.DataFrame, by: str | Sequence[str] = "backend",
              time_column: str = "total_seconds") -> pd.DataFrame:
    """Per group: number of jobs, of failed jobs, success rate and median time.

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table with a boolean ``success`` column.
    by : str or sequence of str
        Grouping column(s), e.g. ``"backend"`` or ``["scenario", "backend"]``.
    time_column : str
        The time to summarize.

    Returns
    -------
    pandas.DataFrame
        Indexed by the groups: ``jobs``; ``failed`` (status error or timeout);
        ``success_rate`` (jobs whose every run met the spec, over all jobs of the group, a failed
        job counting as no success); ``median_seconds`` and ``max_seconds`` over the jobs that
        finished.

    Raises
    ------
    KeyError
        A grouping column, ``success`` or the time column is missing; the message names it.
    """
    keys = [by] if isinstance(by, str) else list(by)
    for column in (*keys, "success", time_column):
        if column not in table.columns:
            raise KeyError(f"the campaign table has no column {column!r} "
                           f"(columns: {', '.join(map(str, table.columns))})")
    failed = table["status"].isin(FAILED)
    success = table["success"].where(~failed, False).fillna(False).astype(bool)
    frame = pd.DataFrame({**{k: table[k] for k in keys}, "failed": failed, "success": success,
                          "seconds": table[time_column].where(~failed)})
    grouped = frame.groupby(keys, sort=True, dropna=False)
    return pd.DataFrame({
        "jobs": grouped.size(),
        "failed": grouped["failed"].sum(),
        "success_rate": grouped["success"].mean(),
        "median_seconds": grouped["seconds"].median(),
        "max_seconds": grouped["seconds"].max(),
    })
