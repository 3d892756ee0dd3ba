"""Running a campaign on Dask: every job in its own process, one row per job.

Execution
---------
:func:`run_campaign` sends the jobs to a ``dask.distributed`` cluster: a
:class:`~distributed.LocalCluster` on this machine by default (``n_workers`` single-threaded
worker processes), or any running scheduler (``scheduler="tcp://host:8786"``). On the worker,
:func:`run_isolated` runs the job in a child process (``multiprocessing`` forkserver: the
library is imported once per worker, each job is a fresh fork) and waits at most the time
limit. An exception, a crash of the child (segmentation fault, ``os._exit``, out of memory) or
a hang therefore ends only that job: its row has status ``"error"`` or ``"timeout"`` and a
message saying why, the worker stays up and the campaign goes on.

Rows are written to the Parquet table as they arrive (rewritten atomically every few seconds
and at the end, also when the campaign is interrupted). A restarted campaign reads the table
and skips every job whose key is already there (``retry_failed=True`` reruns those that
failed), so a long campaign can be stopped and resumed, or extended by a larger grid.

Progress is one line per finished job on stderr: ``[done/total] status seconds job``.

On more machines
----------------
Start a scheduler and workers with Dask's own commands, in the same environment (hierstl and
its dependencies importable on every worker, e.g. ``PYTHONPATH`` pointing at the checkout)::

    dask scheduler --port 8786                                  # on the head node
    DASK_DISTRIBUTED__WORKER__DAEMON=False \\
        dask worker tcp://head:8786 --nworkers 8 --nthreads 1   # on each machine
    python -m hierstl campaign grid.toml --scheduler tcp://head:8786 --out table.parquet

Workers must not be daemonic processes (Python forbids daemonic processes to have children,
and each job is a child): ``DASK_DISTRIBUTED__WORKER__DAEMON=False`` (or ``--no-nanny``) does
that; :func:`run_campaign` checks it before sending any job and says so. The local cluster is
started that way.
"""

from __future__ import annotations

import math
import multiprocessing
import signal
import sys
import time
import traceback
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

import pandas as pd

from .grid import Campaign, Job
from .kinds import job_kind, scalar
from .table import FAILED, RUN_COLUMNS, read_table, to_frame, write_table

__all__ = ["CampaignReport", "execute", "run_campaign", "run_isolated", "run_serial",
           "start_job_server"]

#: Modules the job processes' forkserver imports once (missing ones are skipped): the main
#: module (a script's children would import it again otherwise), the library, and a warm-up
#: that runs a tiny closed loop to load the compiled kernels before any job is forked.
PRELOAD = ("__main__", "hierstl.campaign.run", "hierstl.examples", "hierstl.interop.stlpy",
           "hierstl.campaign._warmup")
_RESERVED = ("key", "kind", *RUN_COLUMNS)


# ---------------------------------------------------------------------------------------------
# one job
# ---------------------------------------------------------------------------------------------


def execute(job: Job) -> tuple[dict[str, Any] | None, str, str]:
    """Run a job in this process.

    Parameters
    ----------
    job : Job
        The kind and parameters.

    Returns
    -------
    result : dict or None
        The kind's result columns (plain scalars), ``None`` if the job raised.
        A returned column named like a parameter is dropped when it equals the parameter and
        kept as ``returned_<name>`` when it differs (e.g. the number of runs a failed solve
        actually made).
    status : str
        The kind's ``status`` if it returns one, else ``"ok"``; ``"error"`` if the job raised
        or returned something that is not a row.
    message : str
        The kind's ``message``, or the exception and where it was raised.
    """
    try:
        raw = job_kind(job.kind).function()(**job.params)
        if not isinstance(raw, Mapping):
            raise TypeError(f"the job kind {job.kind!r} returned {type(raw).__name__}, "
                            "not a dict of columns")
        result = {str(k): scalar(str(k), v) for k, v in raw.items()}
        for column in _RESERVED:
            if column in result:
                raise ValueError(f"the job kind {job.kind!r} returned the column {column!r}, "
                                 "which the campaign writes itself")
        for name, given in job.params.items():  # the parameter's column stays the job's
            if name in result:
                returned = result.pop(name)
                if returned != given:
                    result[f"returned_{name}"] = returned
    except Exception as exc:
        return None, "error", _describe(exc)
    status = result.pop("status", None)
    message = result.pop("message", None)
    return result, "ok" if status is None else str(status), "" if message is None else str(message)


def _describe(exc: BaseException) -> str:
    """``Type: message (at file:line in function)`` of the innermost frame."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    if frames:
        last = frames[-1]
        where = f" (at {Path(last.filename).name}:{last.lineno} in {last.name})"
    return f"{type(exc).__name__}: {exc}{where}"


def _row(job: Job, result: Mapping[str, Any] | None, status: str, message: str,
         seconds: float, worker: str) -> dict[str, Any]:
    return {"key": job.key, "kind": job.kind, **job.params, "status": status,
            "message": message, **(result or {}), "job_seconds": seconds, "worker": worker,
            "finished_at": datetime.now(UTC).isoformat(timespec="seconds")}


#: Seconds past its time limit after which a job's process ends itself (SIGALRM, whose default
#: action the kernel carries out even inside compiled code): no orphan outlives a lost worker.
BACKSTOP_SECONDS = 10


def _child(job: Job, conn: Any, lifetime: int) -> None:  # pragma: no cover - job's process
    """The job's process: sends ``execute(job)``; ends itself after ``lifetime`` seconds."""
    if hasattr(signal, "alarm"):
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.alarm(lifetime)
    try:
        conn.send(execute(job))
    finally:
        conn.close()


def _context() -> Any:
    """The forkserver context (library imported once in the server), or spawn without it."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - Windows


def _exit_text(code: int | None) -> str:
    if code is None:
        return "did not exit"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"was killed by {name}"
    return f"exited with status {code}"


def run_isolated(job: Job, timeout: float, worker: str = "") -> dict[str, Any]:
    """Run a job in a child process with a time limit; always returns its row.

    Parameters
    ----------
    job : Job
        The kind and parameters.
    timeout : float
        Seconds the child may run; then it is killed and the row says ``"timeout"``.
    worker : str
        Recorded in the row's ``worker`` column (default: the Dask worker's address if this
        runs on one, else ``"local"``).

    Returns
    -------
    dict
        The table row (:mod:`hierstl.campaign.table`).

    Raises
    ------
    RuntimeError
        This process is daemonic and may not start children (a Dask worker started without
        ``DASK_DISTRIBUTED__WORKER__DAEMON=False``).
    """
    if multiprocessing.current_process().daemon:
        raise RuntimeError(_DAEMON_TEXT)
    worker = worker or _worker_address()
    ctx = _context()
    receive, send = ctx.Pipe(duplex=False)
    process = ctx.Process(target=_child, args=(job, send, math.ceil(timeout) + BACKSTOP_SECONDS),
                          name=f"hierstl-job-{job.key}")
    start = time.perf_counter()
    process.start()
    send.close()
    try:
        if receive.poll(timeout):
            try:
                result, status, message = receive.recv()
            except EOFError:  # the child ended without a result
                process.join()
                result, status = None, "error"
                message = (f"the job's process {_exit_text(process.exitcode)} before returning "
                           "a result")
        else:
            process.kill()
            process.join()
            result, status = None, "timeout"
            message = f"exceeded the time limit of {timeout:g} s; its process was killed"
        seconds = time.perf_counter() - start
    finally:
        receive.close()
        process.join(timeout=5.0)
        if process.is_alive():  # pragma: no cover - a child that hangs after sending
            process.kill()
            process.join()
    return _row(job, result, status, message, seconds, worker)


def _worker_address() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return "local"


_DAEMON_TEXT = ("the Dask worker is a daemonic process, which Python does not allow to start "
                "the job's child process: start the workers with "
                "DASK_DISTRIBUTED__WORKER__DAEMON=False (or `dask worker --no-nanny`)")


def _is_daemonic() -> bool:
    return bool(multiprocessing.current_process().daemon)


def _noop() -> None:  # pragma: no cover - runs in a job process
    pass


def start_job_server() -> bool:
    """Start this process's job forkserver (imports and warm-up of :data:`PRELOAD`) and wait
    until it serves; run on every worker before the first job so that no job's time includes
    it.

    Returns
    -------
    bool
        Whether it could start (False in a daemonic process, which may not have children).
    """
    if _is_daemonic():
        return False
    process = _context().Process(target=_noop, name="hierstl-job-server-ready")
    process.start()
    process.join()
    return True


# ---------------------------------------------------------------------------------------------
# a campaign
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CampaignReport:
    """What a campaign run did.

    Attributes
    ----------
    table : pandas.DataFrame
        Every row of the table after the run (earlier rows included).
    ran : int
        Jobs run this time.
    skipped : int
        Jobs of the grid already in the table.
    statuses : dict
        status → number of rows, over the jobs run this time.
    out : pathlib.Path or None
        The Parquet file written.
    seconds : float
        Wall time of the run (cluster start included).
    """

    table: pd.DataFrame
    ran: int
    skipped: int
    statuses: dict[str, int]
    out: Path | None
    seconds: float


def run_serial(jobs: Campaign | Iterable[Job]) -> pd.DataFrame:
    """Run jobs one after the other in this process (no Dask, no child process): the
    reference a parallel run is compared with.

    Parameters
    ----------
    jobs : Campaign or iterable of Job
        What to run, in order.

    Returns
    -------
    pandas.DataFrame
        One row per job, as :func:`run_campaign` writes them.
    """
    jobs = list(jobs.jobs if isinstance(jobs, Campaign) else jobs)
    rows = []
    for job in jobs:
        start = time.perf_counter()
        result, status, message = execute(job)
        rows.append(_row(job, result, status, message, time.perf_counter() - start, "serial"))
    return to_frame(rows, _parameter_order(jobs))


def _parameter_order(jobs: Iterable[Job]) -> list[str]:
    order: dict[str, None] = {}
    for job in jobs:
        order.update(dict.fromkeys(job.params))
    return list(order)


def run_campaign(campaign: Campaign, out: str | Path | None = None, *,
                 scheduler: str | None = None, client: Any = None, n_workers: int = 2,
                 timeout: float | None = None, retry_failed: bool = False,
                 progress: TextIO | None = sys.stderr, flush_seconds: float = 5.0,
                 connect_seconds: float = 30.0) -> CampaignReport:
    """Run a campaign on Dask, one row per job in a Parquet table, skipping done jobs.

    Parameters
    ----------
    campaign : Campaign
        From :func:`hierstl.campaign.grid.load_grid`.
    out : str or pathlib.Path, optional
        The table (default: the grid's ``out``; neither: rows are only returned).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); default: a LocalCluster.
    client : distributed.Client, optional
        An existing client to use instead (not closed afterwards).
    n_workers : int
        Worker processes of the LocalCluster (one thread each).
    timeout : float, optional
        Seconds per job (default: the grid's).
    retry_failed : bool
        Rerun jobs whose row says ``"error"`` or ``"timeout"`` (their rows are replaced).
    progress : text stream or None
        Where the progress lines go (None: silent).
    flush_seconds : float
        The table is rewritten at most this often while rows arrive (and at the end).
    connect_seconds : float
        How long to try to reach ``scheduler``.

    Returns
    -------
    CampaignReport

    Raises
    ------
    ValueError
        ``n_workers`` < 1 or a timeout ≤ 0.
    RuntimeError
        The cluster's workers are daemonic (see the module docstring).
    ConnectionError
        The scheduler cannot be reached (its address in the message).
    """
    started = time.perf_counter()
    if n_workers < 1:
        raise ValueError(f"argument n_workers: expected an integer >= 1, got {n_workers}")
    limit = campaign.timeout if timeout is None else float(timeout)
    if not limit > 0:
        raise ValueError(f"argument timeout: expected seconds > 0, got {timeout!r}")
    path = Path(out) if out is not None else campaign.out
    previous = read_table(path) if path is not None and path.exists() else None
    kept, todo = _split(campaign.jobs, previous, retry_failed)
    skipped = len(campaign.jobs) - len(todo)
    params = _parameter_order(campaign.jobs)
    rows: list[dict[str, Any]] = []

    def table() -> pd.DataFrame:
        new = to_frame(rows, params)
        if kept is None or kept.empty:
            return new
        return pd.concat([kept, new], ignore_index=True) if rows else kept

    def say(text: str) -> None:
        if progress is not None:
            print(text, file=progress, flush=True)

    labels = {job.key: job.label() for job in todo}
    say(f"campaign {campaign.name}: {len(campaign.jobs)} jobs of kind {campaign.kind}, "
        f"{skipped} already in {path} (skipped), {len(todo)} to run, time limit {limit:g} s")
    last_flush = time.perf_counter()
    try:
        if todo:
            with _connect(client, scheduler, n_workers, connect_seconds) as dask_client:
                say(f"  on {dask_client.scheduler.address} "
                    f"({len(dask_client.scheduler_info()['workers'])} workers)")
                for row in _submit(dask_client, todo, limit):
                    rows.append(row)
                    say(f"[{len(rows):>{len(str(len(todo)))}}/{len(todo)}] {row['status']:<7} "
                        f"{row['job_seconds']:7.2f} s  {labels[row['key']]}"
                        + (f"  -- {row['message']}" if row["status"] in FAILED else ""))
                    if path is not None and time.perf_counter() - last_flush >= flush_seconds:
                        write_table(table(), path)
                        last_flush = time.perf_counter()
    finally:
        final = table()
        if path is not None and rows:
            write_table(final, path)
    statuses: dict[str, int] = {}
    for row in rows:
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    counts = ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())) or "none"
    where = f"; table {path}" if path is not None else ""
    say(f"campaign {campaign.name}: ran {len(rows)} ({counts}), skipped {skipped}{where}")
    return CampaignReport(final, len(rows), skipped, statuses, path,
                          time.perf_counter() - started)


def _split(jobs: tuple[Job, ...], previous: pd.DataFrame | None,
           retry_failed: bool) -> tuple[pd.DataFrame | None, list[Job]]:
    """(rows to keep, jobs to run): a job is done if its key has a row (a failed one unless
    ``retry_failed``)."""
    if previous is None:
        return None, list(jobs)
    if retry_failed:
        previous = previous[~previous["status"].isin(FAILED)]
    done = set(previous["key"])
    return previous.reset_index(drop=True), [job for job in jobs if job.key not in done]


class _connect:
    """Context manager: the given client, a client of a scheduler, or a LocalCluster."""

    def __init__(self, client: Any, scheduler: str | None, n_workers: int,
                 connect_seconds: float = 30.0) -> None:
        self.given, self.scheduler, self.n_workers = client, scheduler, n_workers
        self.connect_seconds = connect_seconds
        self.owned: list[Any] = []

    def __enter__(self) -> Any:
        import dask
        from distributed import Client, LocalCluster

        if self.given is not None:
            client = self.given
        elif self.scheduler is not None:
            try:
                client = Client(self.scheduler, timeout=self.connect_seconds)
            except (OSError, ValueError, TypeError) as exc:
                raise ConnectionError(f"cannot reach the Dask scheduler at {self.scheduler!r} "
                                      f"({exc})") from None
            self.owned.append(client)
        else:
            with dask.config.set({"distributed.worker.daemon": False}):
                cluster = LocalCluster(n_workers=self.n_workers, threads_per_worker=1,
                                       processes=True, dashboard_address=":0")
            client = Client(cluster)
            self.owned += [client, cluster]
        try:
            daemonic = client.run(_is_daemonic)
        except Exception:  # pragma: no cover - a scheduler without workers yet
            daemonic = {}
        if any(daemonic.values()):
            self.__exit__(None, None, None)
            raise RuntimeError(f"{_DAEMON_TEXT} (daemonic: {', '.join(sorted(daemonic))})")
        client.run(start_job_server)
        return client

    def __exit__(self, *exc: object) -> None:
        for thing in self.owned:
            thing.close()
        self.owned.clear()


def _submit(client: Any, jobs: list[Job], timeout: float) -> Iterable[dict[str, Any]]:
    """Rows of the jobs as they finish (a job Dask itself lost becomes an error row)."""
    from distributed import as_completed

    futures = {client.submit(run_isolated, job, timeout, key=f"hierstl-job-{job.key}",
                             pure=False, retries=0): job for job in jobs}
    for future in as_completed(futures):
        job = futures[future]
        try:
            row = future.result()
        except Exception as exc:  # the worker died or the task could not run there
            row = _row(job, None, "error", f"the cluster lost the job: {_describe(exc)}",
                       float("nan"), "")
        future.release()
        yield row
