"""The ``campaign`` subcommand of ``python -m hierstl``::

    python -m hierstl campaign GRID.toml [--scheduler tcp://host:8786] [--workers N]
                               [--out TABLE.parquet] [--timeout SECONDS] [--retry-failed]
                               [--memory-limit MIB] [--max-result-bytes N]
                               [--max-jobs N] [--allow-imported-kinds] [--dry-run]
    python -m hierstl campaign --repair TABLE.parquet

Reads the grid (:mod:`hierstl.campaign.grid`), runs the jobs not yet in the table on a
LocalCluster of ``N`` workers or on the scheduler given (:mod:`hierstl.campaign.run`) and
prints one progress line per job on stderr and a summary on stdout (per scenario and backend,
where the table has them: jobs, failed jobs, success rate, median and largest time).

``--out`` is a directory holding the table as a Delta Lake table, one commit per batch of
finished jobs; rows are only ever added (:mod:`hierstl.campaign.table`), so two campaigns may
share it. ``--repair TABLE`` removes the damaged files a reader named from it (their jobs run
again in the next campaign). ``--dry-run`` lists every job as ``done``, ``todo`` or, with
``--retry-failed``, ``retry`` (its newest row failed), and runs nothing.

A grid is as trusted as code: it names the functions the jobs call. Only hierstl's own job
kinds run unless ``--allow-imported-kinds`` is given (then ``kind = "package.module:function"``
imports that module and calls that function, also to check a ``--dry-run``).

Exit status: 0 when every job of this run finished, 1 when some ended in error or timeout
(their rows say why) or the campaign stopped after its jobs started, 2 when something is
refused before any job runs: the grid (also above ``--max-jobs``), a table that cannot be read
or written, an unreachable scheduler or workers that cannot start job processes, 130 when
interrupted (Ctrl-C: the rows reported so far are in the table, and the same command resumes).
The status does not depend on the output streams: a closed pipe (``... | head``) only stops
the lines printed to it.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
from pathlib import Path
from typing import Any, TextIO, cast

__all__ = ["add_campaign_command", "cmd_campaign"]

_TRUST = ("A grid is as trusted as code: it names the function every job calls. Only "
          "hierstl's own kinds (closed_loop, stlpy, probe) run unless --allow-imported-kinds "
          "is given. --out is a directory (a Delta Lake table, one commit per batch of "
          "finished jobs); rows are only ever added, a retry adds a newer row per job and "
          "readers (hierstl.campaign.table.read_table) take the one of the latest commit. "
          "Exit status: 0 all jobs finished, 1 some failed (their rows say why) or the "
          "campaign stopped after jobs started, 2 refused before any job ran, 130 interrupted "
          "(the same command resumes).")


def _positive(kind: type) -> Any:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got "
                                             f"{text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}")
        return value
    return parse


def _seconds(text: str) -> float:
    from hierstl.isolation import check_timeout

    try:
        return check_timeout(float(text), "--timeout")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("argument --timeout: ")) from None


def add_campaign_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``campaign`` on the subparsers of ``python -m hierstl``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The subcommand's parser (its handler is :func:`cmd_campaign`).
    """
    from .grid import DEFAULT_MAX_JOBS

    parser = subparsers.add_parser(
        "campaign", help="run a grid of jobs on Dask into a Delta Lake table",
        description="Run the jobs of a TOML grid on a Dask LocalCluster (or a scheduler), one "
                    "process per job with a time limit, one row per job in a Delta Lake table; "
                    "jobs already in the table are skipped.", epilog=_TRUST)
    from .run import DEFAULT_MAX_RESULT_BYTES, DEFAULT_MEMORY_LIMIT

    parser.add_argument("grid", metavar="GRID.toml", nargs="?",
                        help="the campaign grid (not with --repair)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler, e.g. tcp://host:8786 (default: start a "
                             "LocalCluster)")
    parser.add_argument("--connect-timeout", type=_positive(float), default=30.0,
                        metavar="SECONDS", help="how long to try to reach --scheduler "
                                                "(default: 30)")
    parser.add_argument("--workers", type=_positive(int), default=2, metavar="N",
                        help="worker processes of the LocalCluster (default: 2)")
    parser.add_argument("--out", metavar="TABLE.parquet",
                        help="the table's directory, a Delta Lake table (default: the grid's "
                             "`out`, else GRID.parquet here)")
    parser.add_argument("--timeout", type=_seconds, metavar="SECONDS",
                        help="time limit per job (default: the grid's, else 600; at most "
                             "about 24.8 days, 2**31 ms)")
    parser.add_argument("--retry-failed", action="store_true",
                        help="rerun the jobs whose newest row says error or timeout (a newer "
                             "row is added; nothing is removed)")
    parser.add_argument("--memory-limit", type=_positive(int), metavar="MIB",
                        default=DEFAULT_MEMORY_LIMIT // 2**20,
                        help="address space per job process, in MiB; a job above it has an "
                             "error row saying memory (default: "
                             f"{DEFAULT_MEMORY_LIMIT // 2**20})")
    parser.add_argument("--max-result-bytes", type=_positive(int), metavar="N",
                        default=DEFAULT_MAX_RESULT_BYTES,
                        help="the largest result a job may return, in bytes of JSON; a "
                             f"larger one is an error row (default: {DEFAULT_MAX_RESULT_BYTES})")
    parser.add_argument("--repair", metavar="TABLE",
                        help="remove the damaged or missing files from the table TABLE (their "
                             "jobs run again in the next campaign) and exit")
    parser.add_argument("--max-jobs", type=_positive(int), default=DEFAULT_MAX_JOBS,
                        metavar="N", help="refuse a grid of more jobs, before anything starts "
                                          f"(default: {DEFAULT_MAX_JOBS})")
    parser.add_argument("--allow-imported-kinds", action="store_true",
                        help="also run kinds named 'package.module:function' (imports and "
                             "calls that function: only for grids you trust as code)")
    parser.add_argument("--dry-run", action="store_true",
                        help="list the jobs (done, todo, or retry with --retry-failed) and "
                             "how many of each, run nothing")
    parser.set_defaults(handler=cmd_campaign)
    return parser


def cmd_campaign(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Run ``python -m hierstl campaign`` (module docstring).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (:func:`add_campaign_command`).
    out, err : text streams
        Summary and job list (``out``); progress lines and errors (``err``).

    Returns
    -------
    int
        0 when every job run finished, 1 when some ended in error or timeout, 2 when something
        was refused before any job ran (grid, table, scheduler, daemonic workers), 130 when
        interrupted.
    """
    from hierstl.errors import CampaignAbortedError, HierstlError

    out, err = cast(TextIO, _Guarded(out)), cast(TextIO, _Guarded(err))
    try:
        return _campaign(args, out, err)
    except CampaignAbortedError as exc:  # after jobs ran
        print(f"error: {exc}", file=err)
        return 1
    except (HierstlError, ConnectionError, FileNotFoundError) as exc:  # before any job ran
        print(f"error: {exc}", file=err)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: the batches reported so far are in the table
        print("interrupted: the rows of the jobs reported as finished are in the table; run "
              "the same command again to resume", file=err)
        return 130


class _Guarded(io.TextIOBase):
    """A stream whose writes stop, silently, once its reader has gone (a closed pipe): the
    campaign, and its exit status, do not depend on it. The file descriptor is pointed at
    ``/dev/null`` then, so that the interpreter's last flush does not fail either."""

    def __init__(self, stream: TextIO) -> None:
        super().__init__()
        self.stream: TextIO | None = stream

    def write(self, text: str) -> int:
        if self.stream is not None:
            try:
                self.stream.write(text)
                self.stream.flush()
            except (OSError, ValueError):  # BrokenPipeError, or a closed stream
                self._drop()
        return len(text)

    def flush(self) -> None:
        if self.stream is not None:
            try:
                self.stream.flush()
            except (OSError, ValueError):
                self._drop()

    def _drop(self) -> None:
        stream, self.stream = self.stream, None
        if stream is None:
            return
        with contextlib.suppress(Exception):  # not a file (a StringIO), or already gone
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, stream.fileno())
            os.close(null)


def _campaign(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from hierstl.errors import GridError

    from .grid import load_grid

    if args.repair:
        return _repair(Path(args.repair), out)
    if args.grid is None:
        raise GridError("the grid is missing: python -m hierstl campaign GRID.toml [options] "
                        "(or --repair TABLE)")
    campaign = load_grid(args.grid, max_jobs=args.max_jobs,
                         allow_imports=args.allow_imported_kinds)
    path = Path(args.out) if args.out else campaign.out or Path(f"{Path(args.grid).stem}.parquet")
    if args.dry_run:
        return _dry_run(campaign, path, args.retry_failed, out)
    from .run import run_campaign

    report = run_campaign(campaign, path, scheduler=args.scheduler, n_workers=args.workers,
                          timeout=args.timeout, retry_failed=args.retry_failed,
                          progress=None if getattr(args, "quiet", False) else err,
                          connect_seconds=args.connect_timeout,
                          memory_limit=args.memory_limit * 2**20,
                          max_result_bytes=args.max_result_bytes)
    counts = ", ".join(f"{k} {v}" for k, v in sorted(report.statuses.items())) or "none"
    print(f"campaign {campaign.name}: {report.ran} jobs run ({counts}), {report.skipped} "
          f"skipped, {len(report.table)} rows in {path} ({report.seconds:.1f} s)", file=out)
    by = [c for c in ("scenario", "backend") if c in report.table.columns]
    if by and {"success", "total_seconds"} <= set(report.table.columns):
        from .table import summarize

        print(summarize(report.table, by).to_string(float_format=lambda x: f"{x:.4g}"),
              file=out)
    failed = sum(report.statuses.get(s, 0) for s in ("error", "timeout"))
    return 1 if failed else 0


def _dry_run(campaign: Any, path: Path, retry_failed: bool, out: TextIO) -> int:
    """Each job as done, todo or retry (what a run with the same options would run)."""
    from .table import FAILED, read_table, table_exists

    newest: dict[str, str] = {}
    if table_exists(path):
        table = read_table(path)
        newest = dict(zip(table["key"], table["status"], strict=True))
    counts = {"done": 0, "todo": 0, "retry": 0}
    for job in campaign.iter_jobs():
        status = newest.get(job.key)
        state = ("todo" if status is None else
                 "retry" if retry_failed and status in FAILED else "done")
        counts[state] += 1
        print(f"{job.key}  {state:<5}  {job.label()}", file=out)
    print(f"{sum(counts.values())} jobs: {counts['done']} done in {path}, {counts['retry']} to "
          f"retry, {counts['todo']} to run", file=out)
    return 0


def _repair(path: Path, out: TextIO) -> int:
    from .table import repair_table

    removed = repair_table(path)
    for file in removed:
        print(f"removed {file} (moved into {path / '_damaged'})", file=out)
    print(f"{path}: {len(removed)} damaged or missing files removed; the next campaign runs "
          "their jobs again", file=out)
    return 0
