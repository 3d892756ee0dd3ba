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

3. The Delta table (:mod:`hierstl.campaign.table`): 10 000 jobs' rows added in 200 commits
   (batches of 50), then ``read_table(history=True)`` before and after compaction
   (``compact_table``, Delta's ``optimize``), against ``pandas.read_parquet`` of the same rows in
   one plain Parquet file (the peer: what one file costs).
4. Four processes appending 50 one-row commits each to one table at once: the rows kept, the
   commit conflicts the log records as retried, and the time to compact the 200 files.

On the shared 2-core development machine the ratio mostly measures the cluster's start-up; it
grows with the campaign (the start-up is paid once).
"""

from __future__ import annotations

import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

from hierstl.campaign import load_grid
from hierstl.campaign.run import run_campaign, run_serial
from hierstl.campaign.table import (
    append_rows,
    compact_table,
    deterministic_columns,
    file_count,
    prepare_table,
    read_table,
)

GRID = Path(__file__).resolve().parent / "campaigns" / "smoke.toml"


ROOT = Path(__file__).resolve().parents[1]


def _record(i: int) -> dict:
    return {"key": f"{i % 9000:016x}", "kind": "stlpy",
            "params": {"scenario": "RandomMultitarget", "backend": ("ttlt", "milp")[i % 2],
                       "seed": i, "w_bar": 0.01},
            "status": "ok", "message": "",
            "result": {"eps": 0.1, "success": True, "success_rate": 1.0,
                       "worst_robustness": 0.05 * i, "total_seconds": 1.5},
            "stdout": "", "stderr": "", "job_seconds": 1.6, "worker": "tcp://127.0.0.1:1",
            "finished_at": "2026-12-24T00:00:00+00:00"}


def _best(function, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def _table_reads(tmp: Path) -> list[dict]:
    path = tmp / "jobs.parquet"
    records = [_record(i) for i in range(10_000)]
    for start in range(0, len(records), 50):
        append_rows(records[start:start + 50], path)
    history = read_table(path, history=True)
    assert len(history) == 10_000
    plain = tmp / "plain.parquet"
    history.drop(columns=["big"], errors="ignore").to_parquet(plain, index=False)
    peer = _best(lambda: pd.read_parquet(plain))
    before = _best(lambda: read_table(path, history=True), repeat=1)
    start = time.perf_counter()
    removed = compact_table(path)
    compact = time.perf_counter() - start
    after = _best(lambda: read_table(path, history=True))
    newest = _best(lambda: read_table(path))
    assert removed == 200 and file_count(path) == 1
    return [
        {"name": "read_table(history=True), 10^4 rows in 200 commits, not compacted",
         "ours_s": before, "peer": "pandas.read_parquet, one file", "peer_s": peer,
         "ratio": peer / before},
        {"name": "compact_table (optimize) of those 200 files", "ours_s": compact},
        {"name": "read_table(history=True), 10^4 rows, compacted", "ours_s": after,
         "peer": "pandas.read_parquet, one file", "peer_s": peer, "ratio": peer / after},
        {"name": "read_table (newest per key: 9000 of 10^4 rows), compacted", "ours_s": newest,
         "peer": "pandas.read_parquet, one file", "peer_s": peer, "ratio": peer / newest},
    ]


_WRITER = """
import sys
from hierstl.campaign.table import append_rows
path, name, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
for i in range(n):
    append_rows([{"key": f"{name}-{i}", "kind": "probe", "params": {"value": float(i)},
                  "status": "ok", "result": {"writer": name}, "job_seconds": 0.0}], path)
"""


def _concurrent_writers(tmp: Path, writers: int = 4, commits: int = 50) -> list[dict]:
    path = prepare_table(tmp / "shared.parquet")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    start = time.perf_counter()
    processes = [subprocess.Popen([sys.executable, "-c", _WRITER, str(path), f"w{n}",
                                   str(commits)], env=env) for n in range(writers)]
    assert all(p.wait() == 0 for p in processes)
    seconds = time.perf_counter() - start
    retries = 0
    for name in os.listdir(path / "_delta_log"):
        if name.endswith(".json"):
            info = json.loads((path / "_delta_log" / name).read_text().splitlines()[0])
            retries += info.get("commitInfo", {}).get("operationMetrics", {}).get(
                "num_retries", 0)
    kept = len(read_table(path, history=True))
    start = time.perf_counter()
    removed = compact_table(path)
    compact = time.perf_counter() - start
    return [{"name": f"{writers} processes x {commits} commits to one table at once",
             "ours_s": seconds, "rows_kept": f"{kept}/{writers * commits}",
             "conflicts_retried": retries},
            {"name": f"compact_table of their {removed} files", "ours_s": compact}]


def run() -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        rows = _table_reads(Path(tmp)) + _concurrent_writers(Path(tmp))
    return _campaign_rows() + rows


def _campaign_rows() -> list[dict]:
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
