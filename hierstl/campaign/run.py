"""Running a campaign on Dask: every job in its own process, one row per job.

Execution
---------
:func:`run_campaign` sends the jobs to a ``dask.distributed`` cluster: a
:class:`~distributed.LocalCluster` on this machine by default (``n_workers`` single-threaded
worker processes, :func:`local_cluster`), or any running scheduler
(``scheduler="tcp://host:8786"``). On the worker, :func:`run_isolated` runs the job in a child
process (:func:`hierstl.isolation.run_in_child`, ``multiprocessing`` forkserver: the library is
imported once per worker, each job is a fresh fork) and waits at most the time limit. An
exception, a crash of the child (segmentation fault, ``os._exit``), a hang, an allocation above
the memory limit (``memory_limit``, default :data:`DEFAULT_MEMORY_LIMIT`: the row's message
starts with ``memory:``) or a result above ``max_result_bytes`` (default
:data:`DEFAULT_MAX_RESULT_BYTES` of JSON) therefore ends only that job: its row has status
``"error"`` or ``"timeout"`` and a message saying why, the worker stays up and the campaign
goes on. What the job prints goes to files, never to the campaign's or the worker's streams;
the row keeps the last :data:`OUTPUT_TAIL` characters of each (``stdout``, ``stderr``). A job
process is killed when its worker dies (Linux: ``PR_SET_PDEATHSIG``), so a killed campaign
leaves no job running.

What a campaign guarantees
--------------------------
* **No lost rows.** Each batch of finished jobs is added to the table in one Delta commit
  (:mod:`hierstl.campaign.table`) *before* its progress lines are printed; no row is ever
  rewritten or removed. The table is compacted when the campaign ends and whenever it holds
  more than :data:`~hierstl.campaign.table.COMPACT_FILES` files. Two campaigns on one table,
  a retry with another grid, a Ctrl-C or a SIGKILL of the campaign keep every row whose
  progress line was printed.
* **Restart.** A restarted campaign skips every job whose key has a row (``retry_failed=True``
  reruns those whose newest row failed: a newer row is added, the failed one stays in the
  table's history), so a long campaign can be stopped and resumed, or extended by a larger
  grid.
* **Worker death.** If a worker process dies (killed, out of memory), Dask runs its job again
  on another worker (up to ``distributed.scheduler.allowed-failures`` times, then the row says
  that the worker running it died). The local cluster keeps Dask's daemon mode off for its
  whole life, so the worker its nanny restarts can start job processes too.
* **Bounded start-up.** Jobs are drawn from the grid lazily and at most ``max_pending`` are
  submitted at a time: memory and start-up do not grow with the grid, and Ctrl-C is honoured
  between two results (the jobs still queued are cancelled).
* **Refusals first.** A table that cannot be read or written is refused before any cluster
  starts (:class:`~hierstl.errors.TableError`); a failure after the jobs started is a
  :class:`~hierstl.errors.CampaignAbortedError`.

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
and each job is a child): ``DASK_DISTRIBUTED__WORKER__DAEMON=False`` in the environment of
``dask worker`` (its nannies read it again for every restart) or ``--no-nanny`` does that;
:func:`run_campaign` checks it before sending any job and says so.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import json
import multiprocessing
import sys
import time
from collections.abc import Callable, Generator, Iterable, Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

import pandas as pd

from hierstl.errors import CampaignAbortedError, IsolationError
from hierstl.isolation import check_timeout, describe_exception, exit_text, run_in_child

from .grid import Campaign, Job
from .kinds import job_kind, scalar
from .table import (
    COMPACT_FILES,
    FAILED,
    append_rows,
    compact_table,
    file_count,
    prepare_table,
    read_table,
    remove_if_empty,
    table_exists,
    to_frame,
)

__all__ = ["DEFAULT_MAX_RESULT_BYTES", "DEFAULT_MEMORY_LIMIT", "KIND_PRELOAD", "OUTPUT_TAIL",
           "PRELOAD", "CampaignReport", "JobLimits", "done_keys", "execute", "local_cluster",
           "preload_for", "run_campaign", "run_isolated", "run_serial", "start_job_server"]

#: Modules the job processes' forkserver imports once (missing ones are skipped): the main
#: module (a script's children would import it again otherwise), the campaign, and
#: :mod:`hierstl.campaign._server` (the forkserver dies with its worker).
PRELOAD = ("__main__", "hierstl.campaign.run", "hierstl.campaign._server")
#: What the forkserver imports in addition for a kind's jobs: the modules they use, and a
#: warm-up that runs a tiny closed loop to load the compiled kernels before any job is forked.
KIND_PRELOAD = {
    "closed_loop": ("hierstl.examples", "hierstl.campaign._warmup"),
    "stlpy": ("hierstl.examples", "hierstl.interop.stlpy", "hierstl.campaign._warmup"),
}


def preload_for(kind: str) -> tuple[str, ...]:
    """The modules the job forkserver preloads for jobs of ``kind``: :data:`PRELOAD`, then
    :data:`KIND_PRELOAD` (an imported kind ``package.module:function``: its module).

    Parameters
    ----------
    kind : str
        A job kind's name.

    Returns
    -------
    tuple of str
    """
    extra = KIND_PRELOAD.get(kind, (kind.partition(":")[0],) if ":" in kind else ())
    return PRELOAD + tuple(extra)


#: Bytes of address space a job's process may use unless the campaign says otherwise.
DEFAULT_MEMORY_LIMIT = 4 * 2**30
#: The largest result (bytes of its JSON) a job may return unless the campaign says otherwise.
DEFAULT_MAX_RESULT_BYTES = 1_000_000
#: Characters of a job's standard output and of its error kept in its row (the last ones).
OUTPUT_TAIL = 2000
#: Characters of a failed job's message kept in its row (the first ones and the last ones).
MESSAGE_LIMIT = 4000
#: Seconds past its time limit after which a job's process ends itself (SIGALRM, whose default
#: action the kernel carries out even inside compiled code): no orphan outlives a lost worker.
BACKSTOP_SECONDS = 10


# ---------------------------------------------------------------------------------------------
# one job
# ---------------------------------------------------------------------------------------------


def execute(job: Job, max_result_bytes: int = DEFAULT_MAX_RESULT_BYTES
            ) -> tuple[dict[str, Any] | None, str, str]:
    """Run a job in this process.

    Parameters
    ----------
    job : Job
        The kind and parameters.
    max_result_bytes : int
        The largest result, in bytes of its JSON; a larger one is an error (its columns are
        dropped).

    Returns
    -------
    result : dict or None
        The kind's result columns (plain scalars), ``None`` if the job raised.
        A returned column named like a parameter is dropped when it equals the parameter and
        kept as ``returned_<name>`` when it differs (e.g. the number of runs a failed solve
        actually made); one named like a column the campaign writes (``key``, ``worker``, …)
        is kept, and shown as ``result.<name>`` (:func:`hierstl.campaign.table.to_frame`).
    status : str
        The kind's ``status`` if it returns one, else ``"ok"``; ``"error"`` if the job raised,
        returned something that is not a row or a result above ``max_result_bytes``.
    message : str
        The kind's ``message``, or the exception and where it was raised.
    """
    try:
        kind = job_kind(job.kind)
        kind.check_job(job.params)
        raw = kind.function()(**job.params)
        if not isinstance(raw, Mapping):
            raise TypeError(f"the job kind {job.kind!r} returned {type(raw).__name__}, "
                            "not a dict of columns")
        result = {str(k): scalar(str(k), v) for k, v in raw.items()}
        for name, given in job.params.items():  # the parameter's column stays the job's
            if name in result:
                returned = result.pop(name)
                if returned != given:
                    result[f"returned_{name}"] = returned
        size = len(json.dumps(result, allow_nan=True, ensure_ascii=False).encode())
        if size > max_result_bytes:
            raise ValueError(f"the job returned {size} bytes of results (as JSON), more than "
                             f"the limit of {max_result_bytes} (max_result_bytes, "
                             "--max-result-bytes); its columns are dropped")
    except Exception as exc:
        return None, "error", describe_exception(exc)
    status = result.pop("status", None)
    message = result.pop("message", None)
    return result, "ok" if status is None else str(status), "" if message is None else str(message)


def _row(job: Job, result: Mapping[str, Any] | None, status: str, message: str,
         seconds: float, worker: str, stdout: str = "", stderr: str = "") -> dict[str, Any]:
    if len(message) > MESSAGE_LIMIT:
        half = MESSAGE_LIMIT // 2
        message = f"{message[:half]} [... {len(message) - MESSAGE_LIMIT} characters ...] " \
                  f"{message[-half:]}"
    return {"key": job.key, "kind": job.kind, "params": dict(job.params), "status": status,
            "message": message, "result": None if result is None else dict(result),
            "stdout": stdout, "stderr": stderr, "job_seconds": seconds, "worker": worker,
            "finished_at": datetime.now(UTC).isoformat(timespec="microseconds")}


def run_isolated(job: Job, timeout: float, worker: str = "", *,
                 memory_limit: int | None = DEFAULT_MEMORY_LIMIT,
                 max_result_bytes: int = DEFAULT_MAX_RESULT_BYTES) -> dict[str, Any]:
    """Run a job in a child process with a time limit; always returns its record (the row,
    its parameters and results as dicts: :func:`hierstl.campaign.table.to_frame`).

    Parameters
    ----------
    job : Job
        The kind and parameters.
    timeout : float
        Seconds the child may run; then it is killed and the row says ``"timeout"``.
    worker : str
        Recorded in the row's ``worker`` column (default: the Dask worker's address if this
        runs on one, else ``"local"``).
    memory_limit : int or None
        Bytes of address space the job's process may use (None: no limit); above it the row
        says ``memory: ...``.
    max_result_bytes : int
        The largest result (:func:`execute`).

    Returns
    -------
    dict
        The record of the table row (:mod:`hierstl.campaign.table`).

    Raises
    ------
    IsolationError
        This process is daemonic and may not start children (a Dask worker started without
        ``DASK_DISTRIBUTED__WORKER__DAEMON=False``); also a ``RuntimeError``.
    """
    if _is_daemonic():
        raise IsolationError(_DAEMON_TEXT)
    worker = worker or _worker_address()
    outcome = run_in_child(execute, (job, max_result_bytes), timeout=timeout,
                           start_method="forkserver", preload=preload_for(job.kind),
                           backstop=BACKSTOP_SECONDS, memory_limit=memory_limit,
                           name=f"hierstl-job-{job.key}", capture=True, tail=OUTPUT_TAIL,
                           cancelled=_task_released())
    if outcome.ok:
        result, status, message = outcome.value
    elif outcome.status == "crashed":
        result, status = None, "error"
        message = f"the job's process {exit_text(outcome.exitcode)} before returning a result"
    else:  # timeout, or an error outside the kind (execute catches the kind's own)
        result, status, message = None, outcome.status, outcome.message
    if memory_limit is not None and status == "error" and "MemoryError" in message:
        message = (f"memory: the job needed more than its memory limit of "
                   f"{memory_limit / 2**20:.0f} MiB (memory_limit, --memory-limit): {message}")
    return _row(job, result, status, message, outcome.seconds, worker, outcome.stdout,
                outcome.stderr)


def _task_released() -> Callable[[], bool] | None:
    """On a Dask worker: whether the task running this call was released (its campaign is
    gone: nobody waits for the row), asked while the job runs. None elsewhere."""
    try:
        from distributed import get_worker

        worker = get_worker()
        key = worker.get_current_task()
    except (ImportError, ValueError, AttributeError, KeyError):
        return None

    def released() -> bool:
        task = worker.state.tasks.get(key)
        return task is None or task.state in ("cancelled", "released", "forgotten")

    return released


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


def start_job_server(kind: str = "closed_loop") -> bool:
    """Start this process's job forkserver (imports and warm-up of :func:`preload_for` the
    kind) and wait until it serves; run on every worker before the first job so that no job's
    time includes it. A forkserver already running stays as it is (its preloads too: they
    only save time).

    Parameters
    ----------
    kind : str
        The kind of the jobs to come.

    Returns
    -------
    bool
        Whether it could start (False in a daemonic process, which may not have children).
    """
    if _is_daemonic():
        return False
    run_in_child(_noop, timeout=600.0, start_method="forkserver", preload=preload_for(kind),
                 name="hierstl-job-server-ready")
    return True


# ---------------------------------------------------------------------------------------------
# the cluster
# ---------------------------------------------------------------------------------------------


@contextlib.contextmanager
def local_cluster(n_workers: int = 2) -> Iterator[Any]:
    """A client of a LocalCluster whose workers may start job processes, for its whole life.

    Dask's nanny reads ``distributed.worker.daemon`` each time it starts a worker process,
    also when it restarts one that died; the setting is therefore held off until the cluster
    is closed (not only while it starts).

    Parameters
    ----------
    n_workers : int
        Single-threaded worker processes.

    Yields
    ------
    distributed.Client
        Closed, with its cluster, on exit.
    """
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.worker.daemon": False}):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        try:
            client = Client(cluster)
            try:
                yield client
            finally:
                client.close()
        finally:
            cluster.close()


@contextlib.contextmanager
def _connect(client: Any, scheduler: str | None, n_workers: int, connect_seconds: float,
             kind: str) -> Iterator[Any]:
    """The given client, a client of a scheduler, or a LocalCluster; checked for daemonic
    workers and with every worker's job server started."""
    with contextlib.ExitStack() as stack:
        if client is None and scheduler is not None:
            from distributed import Client

            try:
                client = Client(scheduler, timeout=connect_seconds)
            except (OSError, ValueError, TypeError) as exc:
                raise ConnectionError(f"cannot reach the Dask scheduler at {scheduler!r} "
                                      f"({exc})") from None
            stack.callback(client.close)
        elif client is None:
            client = stack.enter_context(local_cluster(n_workers))
        try:
            daemonic = client.run(_is_daemonic)
        except Exception:  # pragma: no cover - a scheduler without workers yet
            daemonic = {}
        if any(daemonic.values()):
            bad = ", ".join(sorted(k for k, v in daemonic.items() if v))
            raise IsolationError(f"{_DAEMON_TEXT} (daemonic: {bad})")
        client.run(start_job_server, kind)
        yield client


# ---------------------------------------------------------------------------------------------
# a campaign
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CampaignReport:
    """What a campaign run did.

    Attributes
    ----------
    table : pandas.DataFrame
        The table after the run: the newest row of every job in it (earlier rows and other
        grids' included), or only this run's rows when there is no ``out``.
    ran : int
        Jobs run this time.
    skipped : int
        Jobs of the grid already in the table.
    statuses : dict
        status → number of rows, over the jobs run this time.
    out : pathlib.Path or None
        The table's directory.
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
    jobs = list(jobs.iter_jobs() if isinstance(jobs, Campaign) else jobs)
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


def done_keys(path: Path | None, retry_failed: bool) -> set[str]:
    """The keys whose newest row counts as done (a failed one does not with ``retry_failed``).

    Parameters
    ----------
    path : pathlib.Path or None
        The table (None or no table there: none).
    retry_failed : bool
        Whether a failed row counts as not done.

    Returns
    -------
    set of str
    """
    if path is None or not table_exists(path):
        return set()
    newest = read_table(path)
    if retry_failed:
        newest = newest[~newest["status"].isin(FAILED)]
    return set(newest["key"])


@dataclass(frozen=True)
class JobLimits:
    """What each job of a campaign may take.

    Attributes
    ----------
    timeout : float
        Seconds (:func:`hierstl.isolation.check_timeout`).
    memory_limit : int or None
        Bytes of address space of the job's process (None: no limit).
    max_result_bytes : int
        The largest result, in bytes of its JSON.
    """

    timeout: float
    memory_limit: int | None = DEFAULT_MEMORY_LIMIT
    max_result_bytes: int = DEFAULT_MAX_RESULT_BYTES


def run_campaign(campaign: Campaign, out: str | Path | None = None, *,
                 scheduler: str | None = None, client: Any = None, n_workers: int = 2,
                 timeout: float | None = None, retry_failed: bool = False,
                 progress: TextIO | None = sys.stderr, connect_seconds: float = 30.0,
                 max_pending: int | None = None, memory_limit: int | None = DEFAULT_MEMORY_LIMIT,
                 max_result_bytes: int = DEFAULT_MAX_RESULT_BYTES) -> CampaignReport:
    """Run a campaign on Dask, one row per job in a Delta table, skipping done jobs.

    Parameters
    ----------
    campaign : Campaign
        From :func:`hierstl.campaign.grid.load_grid`.
    out : str or pathlib.Path, optional
        The table's directory (default: the grid's ``out``; neither: rows are only returned).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); default: a LocalCluster.
    client : distributed.Client, optional
        An existing client to use instead (not closed afterwards).
    n_workers : int
        Worker processes of the LocalCluster (one thread each).
    timeout : float, optional
        Seconds per job (default: the grid's).
    retry_failed : bool
        Rerun jobs whose newest row says ``"error"`` or ``"timeout"`` (a newer row is added).
    progress : text stream or None
        Where the progress lines go (None: silent; a stream that breaks, e.g. a closed pipe,
        is dropped and the campaign goes on).
    connect_seconds : float
        How long to try to reach ``scheduler``.
    max_pending : int, optional
        Jobs submitted to the cluster at a time (default: four per worker, at least 8).
    memory_limit : int or None
        Bytes of address space each job's process may use (default
        :data:`DEFAULT_MEMORY_LIMIT`; None: no limit).
    max_result_bytes : int
        The largest result a job may return, in bytes of JSON (default
        :data:`DEFAULT_MAX_RESULT_BYTES`); a larger one is an error row.

    Returns
    -------
    CampaignReport

    Raises
    ------
    ValueError
        ``n_workers``, ``max_pending``, ``memory_limit`` or ``max_result_bytes`` < 1, or a
        timeout that is not a finite number of seconds in (0, 2**31 ms).
    TableError
        The table cannot be read (a damaged file) or written (named), before anything starts.
    IsolationError
        The cluster's workers are daemonic (see the module docstring); a ``RuntimeError``.
    ConnectionError
        The scheduler cannot be reached (its address in the message).
    CampaignAbortedError
        Something failed after the jobs had started (the table cannot be written any more,
        the cluster was lost); the rows reported before are in the table.
    """
    started = time.perf_counter()
    limits = _check_arguments(campaign, n_workers, max_pending, JobLimits(
        campaign.timeout if timeout is None else timeout, memory_limit, max_result_bytes))
    path = Path(out) if out is not None else campaign.out
    todo, created = _Todo(campaign, done_keys(path, retry_failed)), _prepare(path)
    say = _Say(progress, todo.count())
    say(f"campaign {campaign.name}: {todo.describe()}; kind {campaign.kind}, time limit "
        f"{limits.timeout:g} s, table {path}")
    run = _Run(path, _parameter_order(_first_jobs(campaign)))
    try:
        first = next(todo, None)
        if first is not None:
            with _connect(client, scheduler, n_workers, connect_seconds,
                          campaign.kind) as dask_client:
                _run_jobs(dask_client, itertools.chain([first], todo), limits, max_pending,
                          run, say)
    finally:
        if created and path is not None and run.ran == 0:  # leave no empty table behind
            remove_if_empty(path)
    say(f"campaign {campaign.name}: ran {run.ran} ({run.counts()}), skipped {todo.skipped}"
        + (f"; table {path}" if path is not None else ""))
    return CampaignReport(run.table(), run.ran, todo.skipped, run.statuses, path,
                          time.perf_counter() - started)


def _prepare(path: Path | None) -> bool:
    """Create the table unless there is one (refusing what cannot be written); whether this
    created it."""
    if path is None:
        return False
    created = not path.exists()
    prepare_table(path)
    return created


def _check_arguments(campaign: Campaign, n_workers: int, max_pending: int | None,
                     limits: JobLimits) -> JobLimits:
    """The limits, after refusing bad arguments."""
    for name, value in (("n_workers", n_workers), ("max_pending", max_pending),
                        ("memory_limit", limits.memory_limit),
                        ("max_result_bytes", limits.max_result_bytes)):
        if name in ("max_pending", "memory_limit") and value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"argument {name}: expected an integer >= 1, got {value!r}")
    return dataclasses.replace(limits, timeout=check_timeout(limits.timeout))


def _run_jobs(client: Any, jobs: Iterator[Job], limits: JobLimits, max_pending: int | None,
              run: _Run, say: _Say) -> None:
    """The jobs on the cluster; anything but Ctrl-C that fails once they started is a
    :class:`~hierstl.errors.CampaignAbortedError`."""
    workers = len(client.scheduler_info()["workers"])
    say(f"  on {client.scheduler.address} ({workers} workers)")
    pending = max_pending or max(8, 4 * workers)
    try:
        with contextlib.closing(_submit(client, jobs, limits, pending)) as batches:
            for batch in batches:
                run.add(batch, say)
    except Exception as exc:
        raise CampaignAbortedError(f"the campaign stopped after {run.ran} jobs had finished "
                                   f"(their rows are in the table): {exc}") from exc
    finally:
        run.close()


#: A grid of at most this many jobs is counted before it runs (exact totals in the progress
#: lines, about a second per 100 000 jobs); a larger one starts at once, its progress lines
#: counting against the grid's size.
COUNT_LIMIT = 100_000


class _Todo:
    """The jobs of the grid without a done row, drawn lazily; counts those it skips."""

    def __init__(self, campaign: Campaign, done: set[str]) -> None:
        self.campaign, self.done = campaign, done
        self.jobs = campaign.iter_jobs()
        self.skipped = 0
        self.n_jobs: int | None = None
        self.n_todo: int | None = None

    def count(self) -> int:
        """The jobs to run (exact up to :data:`COUNT_LIMIT`, else the grid's size)."""
        if self.campaign.size_bound > COUNT_LIMIT:
            return self.campaign.size_bound
        self.n_jobs = self.campaign.n_jobs
        self.n_todo = sum(job.key not in self.done for job in self.campaign.iter_jobs())
        return self.n_todo

    def describe(self) -> str:
        if self.n_jobs is None or self.n_todo is None:
            return f"up to {self.campaign.size_bound} jobs (not counted ahead)"
        return (f"{self.n_jobs} jobs, {self.n_jobs - self.n_todo} already in the table "
                f"(skipped), {self.n_todo} to run")

    def __iter__(self) -> Iterator[Job]:
        return self

    def __next__(self) -> Job:
        for job in self.jobs:
            if job.key not in self.done:
                return job
            self.skipped += 1
        raise StopIteration


def _first_jobs(campaign: Campaign) -> Iterator[Job]:
    """One job per sweep block (their parameters give the column order)."""
    for block in campaign.blocks:
        yield Job(campaign.kind, block.params([axis.value(0) for axis in block.axes]))


class _Say:
    """Progress lines (nothing without a stream; a stream that breaks is dropped)."""

    def __init__(self, stream: TextIO | None, total: int) -> None:
        self.stream, self.total, self.done = stream, total, 0

    def __call__(self, text: str) -> None:
        if self.stream is not None:
            try:
                print(text, file=self.stream, flush=True)
            except (OSError, ValueError):  # a closed pipe or stream: the campaign goes on
                self.stream = None

    def job(self, row: Mapping[str, Any], label: str) -> None:
        self.done += 1
        failed = f"  -- {row['message']}" if row["status"] in FAILED else ""
        self(f"[{self.done:>{len(str(self.total))}}/{self.total}] {row['status']:<7} "
             f"{row['job_seconds']:7.2f} s  {label}{failed}")


class _Run:
    """The rows of this run: each batch added to the table (one commit) before it is
    reported; the table compacted above :data:`~hierstl.campaign.table.COMPACT_FILES` files
    and at the end."""

    def __init__(self, path: Path | None, parameters: list[str]) -> None:
        self.path, self.parameters = path, parameters
        self.rows: list[dict[str, Any]] = []  # kept only without a table
        self.ran = 0
        self.statuses: dict[str, int] = {}
        self.files = file_count(path) if path is not None and table_exists(path) else 0
        self.commits = 0

    def add(self, batch: list[tuple[Job, dict[str, Any]]], say: _Say) -> None:
        rows = [row for _, row in batch]
        if self.path is not None:
            append_rows(rows, self.path)
            self.commits += 1
            self.files += 1
            if self.files > COMPACT_FILES:
                compact_table(self.path)
                self.files = file_count(self.path)
        else:
            self.rows += rows
        for job, row in batch:
            self.ran += 1
            self.statuses[row["status"]] = self.statuses.get(row["status"], 0) + 1
            say.job(row, job.label())

    def counts(self) -> str:
        """``"error 1, ok 3"``: the statuses of this run's rows."""
        return ", ".join(f"{k} {v}" for k, v in sorted(self.statuses.items())) or "none"

    def close(self) -> None:
        """Compact the table if this run added to it (also when interrupted)."""
        if self.path is not None and self.commits:
            with contextlib.suppress(Exception):  # a failed compaction loses nothing
                compact_table(self.path)

    def table(self) -> pd.DataFrame:
        if self.path is not None:
            return read_table(self.path) if table_exists(self.path) else to_frame([])
        return to_frame(self.rows, self.parameters)


def _lost_row(job: Job, exc: BaseException) -> dict[str, Any]:
    """The row of a job the cluster could not run (its worker died too often)."""
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        text = ("the worker running the job died (killed or crashed) each time Dask ran it "
                f"(distributed.scheduler.allowed-failures): {describe_exception(exc)}")
    else:
        text = f"the cluster lost the job: {describe_exception(exc)}"
    return _row(job, None, "error", text, float("nan"), "")


def _submit(client: Any, jobs: Iterator[Job], limits: JobLimits,
            max_pending: int) -> Generator[list[tuple[Job, dict[str, Any]]], None, None]:
    """Batches of (job, row) as they finish, with at most ``max_pending`` jobs submitted at a
    time (the rest drawn from ``jobs`` as results come back); on exit the jobs still pending
    are cancelled."""
    from distributed import as_completed

    pending: dict[Any, Job] = {}

    def submit_next() -> bool:
        job = next(jobs, None)
        if job is None:
            return False
        future = client.submit(run_isolated, job, limits.timeout,
                               memory_limit=limits.memory_limit,
                               max_result_bytes=limits.max_result_bytes,
                               key=f"hierstl-job-{job.key}", pure=False, retries=0)
        pending[future] = job
        queue.add(future)
        return True

    queue = as_completed()
    try:
        while len(pending) < max_pending and submit_next():
            pass
        for futures in queue.batches():
            batch = []
            for future in futures:
                job = pending.pop(future)
                try:
                    row = future.result()
                except Exception as exc:  # the worker died, or the task could not run there
                    row = _lost_row(job, exc)
                future.release()
                batch.append((job, row))
            while len(pending) < max_pending and submit_next():
                pass
            yield batch
    finally:
        if pending:
            client.cancel(list(pending), force=True)
