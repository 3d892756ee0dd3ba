"""The campaign table: one row per job run, as a Delta Lake table that only ever grows.

Format
------
The table is a directory (``--out smoke.parquet`` makes ``smoke.parquet/``) holding a Delta
Lake table, written and read with ``deltalake`` (the delta-rs binding): Parquet files plus a
transaction log ``_delta_log/`` of numbered commits. Any Delta reader (pandas through
``deltalake``, Dask, DuckDB, Polars, Spark) opens it. What the format guarantees, and what the
campaign relies on:

* **One batch, one commit.** :func:`append_rows` writes a batch of rows as a Parquet file and
  then adds it to the log in one atomic commit (a new log file created only if its version does
  not exist yet): a reader sees all the rows of a batch or none. A process killed in the
  middle (SIGKILL included) leaves at most a Parquet file no commit references, which every
  reader ignores; the committed rows are intact. After the commit, its log file and its
  Parquet file are flushed to disk (``fsync``) before :func:`append_rows` returns.
* **Concurrent campaigns.** Two writers that commit the same version at once: one wins, the
  other's commit fails and is retried on the next version (optimistic concurrency; appends
  never conflict in content, so nothing is lost).
* **Newest row by commit version.** Rows are only ever added; a retry adds a newer row for the
  same key. Every batch carries an id (column ``batch``) that its commit records
  (``hierstl.batch`` in the commit's ``commitInfo``), so each row's commit version is known
  from the log, and :func:`read_table` keeps, per key, the row of the latest commit. No clock
  is consulted: writers on machines whose clocks disagree are ordered by the log alone. The
  log is kept (``delta.enableExpiredLogCleanup = false``) so that this order survives
  compaction.
* **Compaction.** :func:`compact_table` (``optimize``) rewrites many small files into few, in
  one commit that removes them from the table state (their rows are kept, in the new files);
  the campaign runs it when it ends and whenever the table holds more than
  :data:`COMPACT_FILES` files, so reading stays fast however many batches were written. The
  replaced files stay on disk (older versions remain readable) until Delta's ``vacuum``
  removes them.
* **Damage.** A damaged or missing file that a commit references makes :func:`read_table`
  raise :class:`~hierstl.errors.TableError` naming the file and the command that repairs the
  table (``python -m hierstl campaign --repair TABLE``: :func:`repair_table` moves the damaged
  files into ``TABLE/_damaged/`` and commits their removal; their jobs have no row any more
  and the next campaign runs them again). A stray file no commit references is never read.

Tables of earlier releases (a directory of ``part-*.parquet`` files without a log, or a single
Parquet file) are refused with a message saying so; they are not converted.

Columns
-------
The Delta table has fixed columns, whatever the jobs: ``key``, ``kind``, ``status``,
``message``, ``params`` and ``result`` (the job's parameters and the kind's result columns as
JSON objects: any name, any integer, a column whose type differs from job to job, all stored
as given), ``stdout`` and ``stderr`` (the last characters each the job printed), ``job_seconds``,
``worker``, ``finished_at`` (UTC, ISO 8601; shown, never used to order rows) and ``batch``.

:func:`read_table` returns the tidy frame: ``key``, ``kind``, the job's parameters (one column
each), ``status`` (``"ok"``, or the kind's own status, or ``"error"`` / ``"timeout"`` when the
campaign had to stop the job), ``message`` (why, for a failed job), the kind's result columns
(missing for a failed job), then :data:`RUN_COLUMNS`.
"""

from __future__ import annotations

import json
import os
import shutil
import time
import uuid
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hierstl.errors import TableError

from .kinds import JobKind

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["COMPACT_FILES", "FAILED", "RESERVED", "RUN_COLUMNS", "append_rows",
           "compact_table", "deterministic_columns", "file_count", "prepare_table",
           "read_table", "remove_if_empty", "repair_table", "summarize", "table_exists",
           "to_frame"]

#: Statuses the campaign writes for jobs it had to stop (rerun with ``retry_failed``).
FAILED = ("error", "timeout")
#: Columns the campaign adds to every row after the kind's results.
RUN_COLUMNS = ("stdout", "stderr", "job_seconds", "worker", "finished_at")
_LEADING = ("key", "kind")
_STATUS = ("status", "message")
#: The tidy frame's own columns: no parameter or result may take these names.
RESERVED = (*_LEADING, *_STATUS, *RUN_COLUMNS)
#: The campaign compacts the table when it holds more files than this.
COMPACT_FILES = 64
_STORED = ("key", "kind", "status", "message", "params", "result", "stdout", "stderr",
           "job_seconds", "worker", "finished_at", "batch")
_BATCH_TAG = "hierstl.batch"
_CONFIGURATION = {"delta.enableExpiredLogCleanup": "false",
                  "delta.logRetentionDuration": "interval 36500 days"}
_COMMIT_RETRIES = 50
_REPAIR = "python -m hierstl campaign --repair {path}"


def _schema() -> Any:
    import pyarrow as pa

    return pa.schema([(name, pa.float64() if name == "job_seconds" else pa.string())
                      for name in _STORED])


# ---------------------------------------------------------------------------------------------
# rows
# ---------------------------------------------------------------------------------------------


def to_frame(records: Iterable[Mapping[str, Any]], parameters: Sequence[str] = ()) -> pd.DataFrame:
    """Records (one dict per job, its ``params`` and ``result`` as dicts, as
    :func:`hierstl.campaign.run.run_isolated` builds them) as the tidy table of the module
    docstring. A parameter or result named like a column of the table's own is kept as
    ``param.<name>`` / ``result.<name>`` (and a result named like a parameter as
    ``result.<name>``).

    Parameters
    ----------
    records : iterable of Mapping
        One per job.
    parameters : sequence of str
        Parameter columns, in the order they should appear (others follow in first-seen order).

    Returns
    -------
    pandas.DataFrame
    """
    records = list(records)
    base = {name: [r.get(name) for r in records] for name in (*_LEADING, *_STATUS)}
    base["message"] = [m or "" for m in base["message"]]
    run = {name: [r.get(name) for r in records] for name in RUN_COLUMNS
           if any(name in r for r in records)}
    return _frame(base, [r.get("params") or {} for r in records],
                  [r.get("result") for r in records], run, parameters)


def _frame(base: Mapping[str, list[Any]], params: list[Mapping[str, Any]],
           results: list[Mapping[str, Any] | None], run: Mapping[str, list[Any]],
           parameters: Sequence[str] = ()) -> pd.DataFrame:
    """The tidy frame from its parts, column by column."""
    import pandas as pd

    n = len(params)
    given = pd.DataFrame.from_records([p or {} for p in params], nrows=n) if n else \
        pd.DataFrame()
    given = given.rename(columns={c: f"param.{c}" for c in given.columns if c in RESERVED})
    found = pd.DataFrame.from_records([r or {} for r in results], nrows=n) if n else \
        pd.DataFrame()
    found = found.rename(columns={c: f"result.{c}" for c in found.columns
                                  if c in RESERVED or c in given.columns})
    parts = [pd.DataFrame({k: base[k] for k in _LEADING}), given,
             pd.DataFrame({k: base[k] for k in _STATUS}), found, pd.DataFrame(dict(run))]
    frame = pd.concat([p.reset_index(drop=True) for p in parts if len(p.columns)], axis=1)
    order = [*(p for p in parameters if p in given.columns), *given.columns]
    return frame[_ordered(frame.columns, order)]


def _ordered(columns: Iterable[str], parameters: Sequence[str]) -> list[str]:
    seen = list(dict.fromkeys(columns))
    params = [c for c in dict.fromkeys(parameters) if c in seen]
    tail = [c for c in RUN_COLUMNS if c in seen]
    fixed = {*_LEADING, *_STATUS, *params, *tail}
    results = [c for c in seen if c not in fixed]
    return [c for c in _LEADING if c in seen] + params + [c for c in _STATUS if c in seen] + \
        results + tail


def _json(value: Any) -> str:
    return json.dumps(value, allow_nan=True, ensure_ascii=False, separators=(",", ":"))


def _encode(records: Sequence[Mapping[str, Any]], batch: str) -> Any:
    """The records as an Arrow table of the stored schema."""
    import pyarrow as pa

    columns: dict[str, list[Any]] = {name: [] for name in _STORED}
    for record in records:
        for name in _STORED:
            if name in ("params", "result"):
                value = record.get(name)
                columns[name].append(None if value is None else _json(dict(value)))
            elif name == "batch":
                columns[name].append(batch)
            elif name == "job_seconds":
                columns[name].append(float(record.get(name, float("nan"))))
            else:
                value = record.get(name)
                columns[name].append(None if value is None else str(value))
    return pa.table(columns, schema=_schema())


# ---------------------------------------------------------------------------------------------
# the table on disk
# ---------------------------------------------------------------------------------------------


def table_exists(path: str | Path) -> bool:
    """Whether ``path`` holds a campaign table (a Delta table).

    Parameters
    ----------
    path : str or pathlib.Path
        The table's path (``--out``).

    Returns
    -------
    bool
    """
    from deltalake import DeltaTable

    return Path(path).is_dir() and DeltaTable.is_deltatable(str(path))


def _refuse_old_layout(path: Path) -> None:
    old = ("a table of an earlier release ({what}); campaign tables are Delta Lake tables now "
           "and old ones are not converted: give another --out, or read the old one with "
           "pandas.read_parquet")
    if path.is_file():
        raise TableError(f"{path}: {old.format(what='a single Parquet file')}")
    if path.is_dir() and not (path / "_delta_log").is_dir() and any(path.glob("part-*.parquet")):
        raise TableError(f"{path}: {old.format(what='a directory of Parquet parts, no log')}")


def prepare_table(path: str | Path) -> Path:
    """Create the Delta table at ``path`` unless it exists; before a campaign starts anything.

    Parameters
    ----------
    path : str or pathlib.Path
        The table (``--out``).

    Returns
    -------
    pathlib.Path
        The table's directory.

    Raises
    ------
    TableError
        A table of an earlier release, or a directory that cannot be created or written
        (read-only, not a directory, no permission); the message names the path.
    """
    from deltalake import DeltaTable

    path = Path(path)
    _refuse_old_layout(path)
    try:
        if not table_exists(path):
            path.mkdir(parents=True, exist_ok=True)
            try:
                DeltaTable.create(str(path), _schema(), mode="ignore",
                                  configuration=_CONFIGURATION)
            except Exception:  # another campaign created it at the same moment
                if not table_exists(path):
                    raise
        probe = path / f".tmp-writable-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise TableError(f"{path}: cannot write the campaign table there "
                         f"({exc.strerror or exc})") from None
    except Exception as exc:  # deltalake's own errors (DeltaError and its kin)
        raise TableError(f"{path}: cannot create the campaign table there ({exc})") from None
    return path


def remove_if_empty(path: str | Path) -> bool:
    """Remove the table at ``path`` if no commit but its creation is in it (a campaign that
    created it and ran nothing leaves nothing behind).

    Parameters
    ----------
    path : str or pathlib.Path
        The table.

    Returns
    -------
    bool
        Whether it was removed.
    """
    from deltalake import DeltaTable

    path = Path(path)
    try:
        if not table_exists(path) or DeltaTable(str(path)).version() > 0:
            return False
        shutil.rmtree(path)
    except Exception:  # nothing to clean up, or another campaign is using it
        return False
    return True


def append_rows(records: Sequence[Mapping[str, Any]], path: str | Path) -> str:
    """Add rows to the table in one commit (module docstring), retried on a conflict with a
    concurrent writer; the commit is on disk (``fsync``) when this returns.

    Parameters
    ----------
    records : sequence of Mapping
        One per job (:func:`to_frame`'s records).
    path : str or pathlib.Path
        The table (created if needed).

    Returns
    -------
    str
        The batch id (column ``batch`` of these rows, ``hierstl.batch`` of their commit).

    Raises
    ------
    TableError
        The table cannot be written (the message names it and why).
    """
    from deltalake import CommitProperties, DeltaTable, write_deltalake
    from deltalake.exceptions import CommitFailedError

    path = prepare_table(path)
    batch = uuid.uuid4().hex
    data = _encode(records, batch)
    before = DeltaTable(str(path)).version()
    for attempt in range(_COMMIT_RETRIES):
        try:
            write_deltalake(str(path), data, mode="append", commit_properties=CommitProperties(
                custom_metadata={_BATCH_TAG: batch}, max_commit_retries=1000))
            break
        except CommitFailedError:  # another writer took the version: try the next one
            time.sleep(0.01 * (attempt + 1))
        except Exception as exc:  # OSError, DeltaError: the message says which
            raise TableError(f"{path}: cannot add rows to the campaign table ({exc})") from None
    else:
        raise TableError(f"{path}: {_COMMIT_RETRIES} commits in a row lost against other "
                         "writers; the rows were not added")
    _sync_commit(path, before, batch)
    return batch


def _commits(path: Path, after: int = -1) -> dict[str, int]:
    """batch id → commit version, from the log's commits newer than ``after``."""
    versions: dict[str, int] = {}
    log = path / "_delta_log"
    for name in os.listdir(log):
        if not name.endswith(".json") or not name[:-5].isdigit() or int(name[:-5]) <= after:
            continue
        with open(log / name, "rb") as handle:
            for line in handle:
                if b'"commitInfo"' in line:
                    batch = json.loads(line)["commitInfo"].get(_BATCH_TAG)
                    if batch:
                        versions[batch] = int(name[:-5])
                    break
    return versions


def _sync_commit(path: Path, before: int, batch: str) -> None:
    """``fsync`` of the commit that added ``batch``, the files it adds and their directories."""
    version = _commits(path, before).get(batch)
    if version is None:  # pragma: no cover - the commit just succeeded
        return
    commit = path / "_delta_log" / f"{version:020d}.json"
    files = [commit]
    with open(commit, "rb") as handle:
        for line in handle:
            action = json.loads(line)
            if "add" in action:
                files.append(path / action["add"]["path"])
    for target in (*files, path / "_delta_log", path):
        _fsync(target)


def _fsync(target: Path) -> None:
    try:
        fd = os.open(target, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. a directory that cannot be opened (Windows)
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - a file system without fsync for directories
        pass
    finally:
        os.close(fd)


def file_count(path: str | Path) -> int:
    """The number of data files in the table's current state.

    Parameters
    ----------
    path : str or pathlib.Path
        The table.

    Returns
    -------
    int
    """
    from deltalake import DeltaTable

    return len(DeltaTable(str(path)).file_uris())


def compact_table(path: str | Path) -> int:
    """Rewrite the table's small files into few (Delta's ``optimize``), in one commit; rows and
    their order by commit version are kept.

    Parameters
    ----------
    path : str or pathlib.Path
        The table.

    Returns
    -------
    int
        Files removed from the table's state (0 when another writer compacted at the same
        time: its compaction stands).

    Raises
    ------
    TableError
        The table cannot be written.
    """
    from deltalake import DeltaTable
    from deltalake.exceptions import CommitFailedError

    try:
        metrics = DeltaTable(str(path)).optimize.compact()
    except CommitFailedError:
        return 0
    except Exception as exc:
        raise TableError(f"{path}: cannot compact the campaign table ({exc})") from None
    return int(metrics.get("numFilesRemoved", 0))


def _damaged(path: Path, table: Any) -> list[tuple[str, str]]:
    """(file, why) of every file of the current state that cannot be read whole."""
    import pyarrow.parquet as pq

    bad = []
    for uri in table.file_uris():
        file = uri.removeprefix("file://")
        try:
            pq.read_table(file)
        except Exception as exc:  # pyarrow's errors for a truncated or foreign file vary
            bad.append((file, f"{type(exc).__name__}: {' '.join(str(exc).split())}"))
    return bad


def _load(path: Path) -> Any:
    """The current state as an Arrow table; a damaged file named with the repair command."""
    from deltalake import DeltaTable

    try:
        table = DeltaTable(str(path))
    except Exception as exc:
        raise TableError(f"{path}: not a readable campaign table ({exc})") from None
    try:
        data = table.to_pyarrow_table()
    except Exception as exc:
        bad = _damaged(path, table)
        named = "; ".join(f"{file} ({why})" for file, why in bad) or \
            " ".join(str(exc).split())
        raise TableError(f"{path}: a file of the campaign table is damaged or missing: {named}. "
                         f"`{_REPAIR.format(path=path)}` removes it from the table (the jobs "
                         "whose rows were in it run again in the next campaign)") from None
    missing = [c for c in ("key", "kind", "status", "params", "batch")
               if c not in data.column_names]
    if missing:
        raise TableError(f"{path}: not a campaign table (no column {', '.join(missing)})")
    return data


def read_table(path: str | Path, *, history: bool = False) -> pd.DataFrame:
    """Read a campaign table: the row of the latest commit for each job (module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The table's directory.
    history : bool
        Every row ever written, in the order of their commits, instead of the newest per key.

    Returns
    -------
    pandas.DataFrame
        The tidy frame of the module docstring; rows in the order of their commits.

    Raises
    ------
    FileNotFoundError
        No table there.
    TableError
        A table of an earlier release, a directory that is not a campaign table, or a damaged
        or missing file (the message names it and the command that repairs the table).
    """
    path = Path(path)
    _refuse_old_layout(path)
    if not table_exists(path):
        raise FileNotFoundError(f"{path}: no campaign table there")
    data = _load(path)
    versions = _commits(path)
    batches = data.column("batch").to_pylist()
    order = sorted(range(data.num_rows), key=lambda i: versions.get(batches[i], -1))
    columns = {name: data.column(name).to_pylist() for name in _STORED if name != "batch"}
    if not history:  # the last row of each key in commit order
        newest = {columns["key"][i]: i for i in order}
        order = [i for i in order if newest[columns["key"][i]] == i]
    picked = {name: [values[i] for i in order] for name, values in columns.items()}
    base = {name: picked[name] for name in (*_LEADING, *_STATUS)}
    base["message"] = [m or "" for m in base["message"]]
    return _frame(base, _json_column(picked["params"]), _json_column(picked["result"]),
                  {name: picked[name] for name in RUN_COLUMNS})


def _json_column(texts: list[str | None]) -> list[Any]:
    """A column of JSON objects (or nulls) parsed in one call."""
    return list(json.loads(f"[{','.join(t or 'null' for t in texts)}]"))


def repair_table(path: str | Path) -> list[str]:
    """Remove the damaged and missing files from the table's current state (moved into
    ``TABLE/_damaged/``), in one commit; what ``python -m hierstl campaign --repair`` runs.

    Parameters
    ----------
    path : str or pathlib.Path
        The table.

    Returns
    -------
    list of str
        The files removed (their jobs have no row any more; a campaign runs them again).

    Raises
    ------
    FileNotFoundError
        No table there.
    TableError
        The table cannot be written.
    """
    from deltalake import DeltaTable

    path = Path(path)
    _refuse_old_layout(path)
    if not table_exists(path):
        raise FileNotFoundError(f"{path}: no campaign table there")
    table = DeltaTable(str(path))
    bad = [file for file, _ in _damaged(path, table)]
    quarantine = path / "_damaged"
    try:
        for file in bad:
            if Path(file).exists():
                quarantine.mkdir(exist_ok=True)
                shutil.move(file, quarantine / Path(file).name)
        if bad:
            table.repair()
    except Exception as exc:
        raise TableError(f"{path}: cannot repair the campaign table ({exc})") from None
    return bad


def deterministic_columns(table: pd.DataFrame) -> list[str]:
    """The columns that two runs of the same jobs must agree on: all but wall-clock times
    (``*_seconds``), the worker, the finishing time and what the job printed.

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
    import pandas as pd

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
