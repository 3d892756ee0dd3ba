"""The campaign table: one row per job run, tidy (one column per parameter and per result), as
a Parquet dataset that only ever grows.

Layout
------
The table is a directory (``--out smoke.parquet`` makes ``smoke.parquet/``) of Parquet files
``part-<time>-<pid>-<random>.parquet``, one per batch of jobs that finished together. Each
part is written under a hidden temporary name (``.tmp-…``) and renamed into place in one step
(``os.replace``), so a reader sees a part whole or not at all, and a campaign killed at any
moment (SIGKILL included) leaves every part it had renamed. Rows are only ever added: no file is
rewritten or removed, so two campaigns writing to one table at once, a retry of the failed jobs
(which adds a newer row for the same key) or an interrupted run lose nothing.

:func:`read_table` is the one reader (the campaign, its plots and the book use it): it reads
every part, in the order they were written, and keeps the newest row of each key
(``history=True`` returns every row). A table written by an earlier release as one Parquet
file is read as it is, and is moved into a directory (as its first part) by the first campaign
that adds rows to it (:func:`prepare_table`).

Columns
-------
In order: ``key`` (the job's stable key), ``kind``, the job's parameters, ``status``
(``"ok"``, or the kind's own status, or ``"error"`` / ``"timeout"`` when the campaign had to
stop the job), ``message`` (why, for a failed job: the exception and where it was raised, the
signal that killed the process, the time limit, or the worker that died), the kind's result
columns (missing for a failed job), then ``job_seconds`` (wall time of the job's process, as
the worker saw it), ``worker`` (its address) and ``finished_at`` (UTC, ISO 8601).
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from hierstl.errors import TableError

from .kinds import JobKind

__all__ = ["FAILED", "RUN_COLUMNS", "append_rows", "deterministic_columns", "prepare_table",
           "read_table", "summarize", "table_exists", "to_frame", "write_table"]

#: Statuses the campaign writes for jobs it had to stop (rerun with ``retry_failed``).
FAILED = ("error", "timeout")
#: Columns the campaign adds to every row after the kind's results.
RUN_COLUMNS = ("job_seconds", "worker", "finished_at")
_LEADING = ("key", "kind")
_STATUS = ("status", "message")
_PART = "part-"
#: The name a single-file table of an earlier release gets as the first part of its directory.
_LEGACY_PART = f"{_PART}{0:020d}-legacy.parquet"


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
    return pd.DataFrame(rows, columns=_ordered(seen, parameters))


def _ordered(columns: Iterable[str], parameters: Sequence[str]) -> list[str]:
    seen = list(dict.fromkeys(columns))
    params = [c for c in parameters if c in seen]
    tail = [c for c in RUN_COLUMNS if c in seen]
    fixed = {*_LEADING, *_STATUS, *params, *tail}
    results = [c for c in seen if c not in fixed]
    return [c for c in _LEADING if c in seen] + params + [c for c in _STATUS if c in seen] + \
        results + tail


def table_exists(path: str | Path) -> bool:
    """Whether ``path`` holds a campaign table (a dataset directory or an old single file).

    Parameters
    ----------
    path : str or pathlib.Path
        The table's path (``--out``).

    Returns
    -------
    bool
    """
    path = Path(path)
    return path.is_file() or (path.is_dir() and any(_parts(path)))


def _parts(directory: Path) -> list[Path]:
    """The finished parts, in the order they were written (names start with the time)."""
    return sorted(p for p in directory.iterdir()
                  if p.name.startswith(_PART) and p.name.endswith(".parquet"))


def prepare_table(path: str | Path) -> Path:
    """Make ``path`` a dataset directory this process can add parts to; before a campaign
    starts anything.

    An old single-file table is moved into the directory as its first part (atomically: a
    campaign running at the same time sees the file or the directory).

    Parameters
    ----------
    path : str or pathlib.Path
        The table (``--out``).

    Returns
    -------
    pathlib.Path
        The directory.

    Raises
    ------
    TableError
        The directory cannot be created or written (read-only, not a directory, no
        permission); the message names the path.
    """
    path = Path(path)
    try:
        if path.is_file():
            _migrate(path)
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".tmp-writable-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise TableError(f"{path}: cannot write the campaign table there "
                         f"({exc.strerror or exc})") from None
    return path


def _migrate(path: Path) -> None:
    moving = path.with_name(f".{path.name}.migrating-{os.getpid()}")
    try:
        os.replace(path, moving)
    except FileNotFoundError:  # another campaign is moving it
        for _ in range(100):
            if path.is_dir():
                return
            time.sleep(0.05)
        raise
    try:
        path.mkdir(parents=True, exist_ok=True)
    finally:
        os.replace(moving, path / _LEGACY_PART if path.is_dir() else path)


def append_rows(table: pd.DataFrame, path: str | Path) -> Path:
    """Add rows to the table as one new part (temporary name, then atomic rename).

    A column mixing strings with numbers (a kind that returns both under one name) is written
    as strings, since Parquet columns have one type.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of a campaign table (:func:`to_frame`).
    path : str or pathlib.Path
        The table's directory (created, and an old single file moved into it, if needed).

    Returns
    -------
    pathlib.Path
        The part written.

    Raises
    ------
    TableError
        The directory cannot be written.
    """
    path = Path(path)
    if not path.is_dir():
        prepare_table(path)
    table = table.copy()
    for column in table.columns:
        if table[column].dtype == object:
            kinds = {type(v) for v in table[column] if v is not None and not _is_nan(v)}
            if str in kinds and len(kinds) > 1:
                table[column] = [None if v is None or _is_nan(v) else str(v)
                                 for v in table[column]]
    name = f"{time.time_ns():020d}-{os.getpid()}-{uuid.uuid4().hex[:8]}.parquet"
    tmp, part = path / f".tmp-{name}", path / f"{_PART}{name}"
    try:
        table.to_parquet(tmp, engine="pyarrow", index=False)
        os.replace(tmp, part)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise TableError(f"{path}: cannot write the campaign table there "
                         f"({exc.strerror or exc})") from None
    return part


def write_table(table: pd.DataFrame, path: str | Path) -> Path:
    """Add the rows of ``table`` to the table at ``path`` (:func:`append_rows`; nothing that is
    there already is replaced).

    Parameters
    ----------
    table : pandas.DataFrame
        A campaign table (:func:`to_frame`).
    path : str or pathlib.Path
        The table's directory.

    Returns
    -------
    pathlib.Path
        The directory.
    """
    append_rows(table, path)
    return Path(path)


def _is_nan(value: Any) -> bool:
    return isinstance(value, float) and value != value


def _read_part(path: Path) -> pd.DataFrame:
    try:
        part = pd.read_parquet(path, engine="pyarrow")
    except Exception as exc:  # pyarrow's errors for a truncated or foreign file vary
        raise TableError(f"{path}: not a readable Parquet file ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())})") from None
    missing = [c for c in ("key", "kind", "status") if c not in part.columns]
    if missing:
        raise TableError(f"{path}: not a campaign table (no column {', '.join(missing)})")
    return part


def read_table(path: str | Path, *, history: bool = False) -> pd.DataFrame:
    """Read a campaign table: the newest row of each job (module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The table's directory, or a single Parquet file of an earlier release.
    history : bool
        Every row ever written, oldest first, instead of the newest per key.

    Returns
    -------
    pandas.DataFrame
        Columns in the order of the module docstring; rows in the order they were written.

    Raises
    ------
    FileNotFoundError
        No such file or directory.
    TableError
        A part that is not a readable Parquet file or not a campaign table (no ``key``,
        ``kind`` or ``status`` column); the message names the file.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no campaign table there")
    parts = [_read_part(p) for p in _parts(path)] if path.is_dir() else [_read_part(path)]
    parts = [p for p in parts if len(p)]
    if not parts:
        return pd.DataFrame(columns=[*_LEADING, *_STATUS])
    parameters: dict[str, None] = {}
    for part in parts:  # a part's parameters are the columns between kind and status
        columns = list(part.columns)
        parameters.update(dict.fromkeys(columns[2:columns.index("status")]))
    table = pd.concat(parts, ignore_index=True) if len(parts) > 1 else parts[0]
    table = table[_ordered(table.columns, list(parameters))]
    if not history:
        table = table.drop_duplicates("key", keep="last")
    return table.reset_index(drop=True)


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
