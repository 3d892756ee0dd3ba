"""The ``campaign`` subcommand of ``python -m hierstl``::

    python -m hierstl campaign GRID.toml [--scheduler tcp://host:8786] [--workers N]
                               [--out TABLE.parquet] [--timeout SECONDS] [--retry-failed]
                               [--max-jobs N] [--allow-imported-kinds] [--dry-run]

Reads the grid (:mod:`hierstl.campaign.grid`), runs the jobs not yet in the table on a
LocalCluster of ``N`` workers or on the scheduler given (:mod:`hierstl.campaign.run`) and
prints one progress line per job on stderr and a summary on stdout (per scenario and backend,
where the table has them: jobs, failed jobs, success rate, median and largest time).

``--out`` is a directory holding the table as a Parquet dataset, one file per batch of finished
jobs; rows are only ever added (:mod:`hierstl.campaign.table`), so two campaigns may share it.

A grid is as trusted as code: it names the functions the jobs call. Only hierstl's own job
kinds run unless ``--allow-imported-kinds`` is given (then ``kind = "package.module:function"``
imports that module and calls that function, also to check a ``--dry-run``).

Exit status: 0 when every job of this run finished, 1 when some ended in error or timeout
(their rows say why), 2 when something is refused before any job runs: the grid (also above
``--max-jobs``), a table that cannot be read or written, an unreachable scheduler or workers
that cannot start job processes, 130 when interrupted (Ctrl-C: the rows reported so far are in
the table, and the same command resumes).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, TextIO

__all__ = ["add_campaign_command", "cmd_campaign"]

_TRUST = ("A grid is as trusted as code: it names the function every job calls. Only "
          "hierstl's own kinds (closed_loop, stlpy, probe) run unless --allow-imported-kinds "
          "is given. --out is a directory (a Parquet dataset, one file per batch of finished "
          "jobs); rows are only ever added, a retry adds a newer row per job and readers "
          "(hierstl.campaign.table.read_table) take the newest. Exit status: 0 all jobs "
          "finished, 1 some failed (their rows say why), 2 refused before any job ran, 130 "
          "interrupted (the same command resumes).")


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
        "campaign", help="run a grid of jobs on Dask into a Parquet table",
        description="Run the jobs of a TOML grid on a Dask LocalCluster (or a scheduler), one "
                    "process per job with a time limit, one row per job in a Parquet table; "
                    "jobs already in the table are skipped.", epilog=_TRUST)
    parser.add_argument("grid", metavar="GRID.toml", help="the campaign grid")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler, e.g. tcp://host:8786 (default: start a "
                             "LocalCluster)")
    parser.add_argument("--connect-timeout", type=_positive(float), default=30.0,
                        metavar="SECONDS", help="how long to try to reach --scheduler "
                                                "(default: 30)")
    parser.add_argument("--workers", type=_positive(int), default=2, metavar="N",
                        help="worker processes of the LocalCluster (default: 2)")
    parser.add_argument("--out", metavar="TABLE.parquet",
                        help="the table's directory (default: the grid's `out`, else "
                             "GRID.parquet here); an old single-file table is moved into it")
    parser.add_argument("--timeout", type=_seconds, metavar="SECONDS",
                        help="time limit per job (default: the grid's, else 600; at most "
                             "about 24.8 days, 2**31 ms)")
    parser.add_argument("--retry-failed", action="store_true",
                        help="rerun the jobs whose newest row says error or timeout (a newer "
                             "row is added; nothing is removed)")
    parser.add_argument("--max-jobs", type=_positive(int), default=DEFAULT_MAX_JOBS,
                        metavar="N", help="refuse a grid of more jobs, before anything starts "
                                          f"(default: {DEFAULT_MAX_JOBS})")
    parser.add_argument("--allow-imported-kinds", action="store_true",
                        help="also run kinds named 'package.module:function' (imports and "
                             "calls that function: only for grids you trust as code)")
    parser.add_argument("--dry-run", action="store_true",
                        help="list the jobs and how many are done, run nothing")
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
    from hierstl.errors import HierstlError

    try:
        return _campaign(args, out, err)
    except (HierstlError, ConnectionError) as exc:  # refused before any job ran
        print(f"error: {exc}", file=err)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: the batches reported so far are in the table
        print("interrupted: the rows of the jobs reported as finished are in the table; run "
              "the same command again to resume", file=err)
        return 130


def _campaign(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .grid import load_grid
    from .table import read_table, table_exists

    campaign = load_grid(args.grid, max_jobs=args.max_jobs,
                         allow_imports=args.allow_imported_kinds)
    path = Path(args.out) if args.out else campaign.out or Path(f"{Path(args.grid).stem}.parquet")
    if args.dry_run:
        done = set(read_table(path)["key"]) if table_exists(path) else set()
        n_jobs = n_done = 0
        for job in campaign.iter_jobs():
            n_jobs += 1
            n_done += job.key in done
            print(f"{job.key}  {'done' if job.key in done else 'todo'}  {job.label()}", file=out)
        print(f"{n_jobs} jobs, {n_done} in {path}", file=out)
        return 0
    from .run import run_campaign

    report = run_campaign(campaign, path, scheduler=args.scheduler, n_workers=args.workers,
                          timeout=args.timeout, retry_failed=args.retry_failed,
                          progress=None if getattr(args, "quiet", False) else err,
                          connect_seconds=args.connect_timeout)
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
