"""A campaign on a 2-worker Dask LocalCluster against the same jobs run serially in-process.

Rows (``run() -> list[dict]``, see ``benchmarks/run.py``), measured in the same run, on the
smoke grid ``benchmarks/campaigns/smoke.toml`` (12 closed-loop jobs: unicycle and double
integrator, 3 seeds, uniform and extreme disturbances, 20 realizations each):

1. ``ours`` = :func:`hierstl.campaign.run.run_campaign` on a fresh 2-worker LocalCluster,
   cluster start and each worker's job server (imports + warm-up) included; ``peer`` =
   :func:`hierstl.campaign.run.run_serial`, the same jobs one after the other in this process
   (no isolation); ``ratio`` = peer / ours (> 1: the cluster is faster). Both tables are checked
   equal on their deterministic columns.
2. The isolation overhead per job: the median over the jobs of the job's process time
   (``job_seconds``, as the worker saw it) minus the job's own ``total_seconds``.

On the shared 2-core development machine the ratio mostly measures the cluster's start-up; it
grows with the campaign (the start-up is paid once).
"""

from __future__ import annotations

import io
import statistics
import tempfile
import time
from pathlib import Path

import pandas as pd

from hierstl.campaign import load_grid
from hierstl.campaign.run import run_campaign, run_serial
from hierstl.campaign.table import deterministic_columns

GRID = Path(__file__).resolve().parent / "campaigns" / "smoke.toml"


def run() -> list[dict]:
    campaign = load_grid(GRID)
    with tempfile.TemporaryDirectory() as tmp:  # a fresh table: no job is skipped
        start = time.perf_counter()
        report = run_campaign(campaign, Path(tmp) / "smoke.parquet", n_workers=2,
                              progress=io.StringIO())
        ours = time.perf_counter() - start
    assert report.ran == len(campaign.jobs)
    start = time.perf_counter()
    serial = run_serial(campaign)
    peer = time.perf_counter() - start
    parallel = report.table.sort_values("key").reset_index(drop=True)
    serial = serial.sort_values("key").reset_index(drop=True)
    columns = deterministic_columns(serial)
    pd.testing.assert_frame_equal(parallel[columns], serial[columns], check_exact=True)
    overhead = statistics.median(parallel["job_seconds"] - parallel["total_seconds"])
    return [
        {"name": f"campaign smoke.toml ({len(campaign.jobs)} jobs), 2 workers vs serial",
         "ours_s": ours, "peer": "serial in-process", "peer_s": peer, "ratio": peer / ours,
         "rows_equal": True, "statuses": dict(report.statuses)},
        {"name": "isolation overhead per job (process time - job time), median",
         "ours_s": overhead},
    ]
