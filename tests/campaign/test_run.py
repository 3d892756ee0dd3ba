"""Running campaigns: on a 2-worker LocalCluster the rows equal a serial run; a crash, an
exit, an exception or a hang ends only its own job; a restart skips the jobs already done."""

import time
import types

import numpy as np
import pandas as pd
import pytest

from hierstl.campaign import Job, parse_grid
from hierstl.campaign import run as run_module
from hierstl.campaign.run import execute, run_campaign, run_serial
from hierstl.campaign.table import deterministic_columns, read_table, to_frame

CLOSED_LOOP = """
[campaign]
kind = "closed_loop"
timeout = 120
[fixed]
scenario = "unicycle"
n_runs = 4
[sweep]
seed = [0, 1]
disturbances = ["uniform", "extreme"]
"""

PROBES = """
[campaign]
kind = "probe"
timeout = 2
[fixed]
value = 3.0
[sweep]
action = ["return", "raise", "exit", "crash", "hang", "sleep"]
"""


def _sorted(table: pd.DataFrame) -> pd.DataFrame:
    return table.sort_values("key").reset_index(drop=True)


def test_parallel_rows_equal_a_serial_run(dask_client, tmp_path):
    campaign = parse_grid(CLOSED_LOOP)
    report = run_campaign(campaign, tmp_path / "t.parquet", client=dask_client, progress=None)
    serial = run_serial(campaign)
    assert report.ran == 4 and report.statuses == {"ok": 4}
    parallel = _sorted(read_table(tmp_path / "t.parquet"))
    serial = _sorted(serial)
    columns = deterministic_columns(serial)
    assert columns == deterministic_columns(parallel)
    assert {"total_seconds", "job_seconds", "worker"}.isdisjoint(columns)
    assert {"success", "worst_robustness", "max_error", "seed", "eps"} <= set(columns)
    pd.testing.assert_frame_equal(parallel[columns], serial[columns], check_exact=True)
    # the seeds matter: different disturbances give different robustness
    assert parallel["worst_robustness"].nunique() > 1
    # both workers took part, each job in its own process
    assert parallel["worker"].nunique() == 2


def test_failures_are_isolated_and_the_campaign_goes_on(dask_client, tmp_path):
    workers_before = set(dask_client.scheduler_info()["workers"])
    report = run_campaign(parse_grid(PROBES), tmp_path / "p.parquet", client=dask_client,
                          progress=None)
    rows = report.table.set_index("action")
    assert report.ran == 6
    assert rows.loc["return", "status"] == "ok" and rows.loc["return", "value_squared"] == 9.0
    assert rows.loc["sleep", "status"] == "ok"
    assert rows.loc["raise", "status"] == "error"
    assert "RuntimeError: probe asked to raise (value=3)" in rows.loc["raise", "message"]
    assert "probe_job" in rows.loc["raise", "message"]
    assert rows.loc["exit", "status"] == "error"
    assert "exited with status 3" in rows.loc["exit", "message"]
    assert rows.loc["crash", "status"] == "error"
    assert "SIGSEGV" in rows.loc["crash", "message"]
    assert rows.loc["hang", "status"] == "timeout"
    assert "time limit of 2 s" in rows.loc["hang", "message"]
    assert rows.loc["hang", "job_seconds"] >= 2.0
    for action in ("raise", "exit", "crash", "hang"):
        assert np.isnan(rows.loc[action, "value_squared"])
    # no worker was lost
    assert set(dask_client.scheduler_info()["workers"]) == workers_before


def test_restart_skips_done_jobs_and_retry_reruns_failed_ones(dask_client, tmp_path):
    out = tmp_path / "r.parquet"
    small = parse_grid('[campaign]\nkind = "probe"\n[sweep]\nvalue = [1.0, 2.0]\n'
                       'action = ["return", "raise"]\n')
    first = run_campaign(small, out, client=dask_client, progress=None)
    assert (first.ran, first.skipped) == (4, 0)
    before = read_table(out).set_index("key")

    larger = parse_grid('[campaign]\nkind = "probe"\n[sweep]\nvalue = [1.0, 2.0, 5.0]\n'
                        'action = ["return", "raise"]\n')
    second = run_campaign(larger, out, client=dask_client, progress=None)
    assert (second.ran, second.skipped) == (2, 4)
    after = read_table(out).set_index("key")
    assert len(after) == 6 and after.index.is_unique
    pd.testing.assert_frame_equal(after.loc[before.index], before)  # old rows untouched

    third = run_campaign(larger, out, client=dask_client, progress=None)
    assert (third.ran, third.skipped) == (0, 6)

    retried = run_campaign(larger, out, client=dask_client, progress=None, retry_failed=True)
    assert (retried.ran, retried.skipped) == (3, 3)
    assert retried.statuses == {"error": 3}
    final = read_table(out)
    assert len(final) == 6 and final["key"].is_unique


def test_execute_checks_what_a_kind_returns():
    result, status, message = execute(Job("probe", {"action": "return", "value": 2.0}))
    assert status == "ok" and message == "" and result["value_squared"] == 4.0
    _, status, message = execute(Job(f"{__name__}:_returns_array", {}))
    assert status == "error" and "column 'x'" in message and "ndarray" in message
    # a returned column named like a parameter: dropped if equal, kept aside if not
    result, status, _ = execute(Job(f"{__name__}:_returns_other_seed", {"seed": 1}))
    assert status == "ok" and result == {"returned_seed": 2, "echo": 1}
    result, status, _ = execute(Job(f"{__name__}:_returns_other_seed", {"seed": 1, "same": 0}))
    assert result == {"returned_seed": 2, "echo": 1}
    # a column named like one the campaign writes is kept, under another name in the table
    row = run_module.run_isolated(Job(f"{__name__}:_returns_worker", {}), 30.0)
    assert row["status"] == "ok" and row["result"] == {"worker": "me"}
    table = to_frame([row])
    assert table["result.worker"].tolist() == ["me"] and table["worker"].tolist() == ["local"]
    result, status, message = execute(Job(f"{__name__}:_returns_own_status", {}))
    assert (status, message, result) == ("infeasible", "tube empties at k=3", {"n": 1})


def _returns_array():
    return {"x": np.zeros(3)}


def _returns_other_seed(seed, same=None):
    return {"seed": seed + 1, "echo": seed, **({} if same is None else {"same": same})}


def _returns_worker():
    return {"worker": "me"}


def _returns_own_status():
    return {"n": np.int64(1), "status": "infeasible", "message": "tube empties at k=3"}


def test_an_unsatisfiable_design_is_a_result_not_a_crash():
    """U' = [-2, 2]^2: the certified eps empties the tightened targets; the row says so."""
    result, status, message = execute(Job("closed_loop", {"scenario": "double_integrator",
                                                          "n_runs": 2, "speed": 2.0}))
    assert status == "infeasible" and "S1" in message and "is empty" in message
    assert result["success"] is False and result["eps"] > 1.0
    _, status, message = execute(Job("closed_loop", {"scenario": "section5", "speed": 1.0}))
    assert status == "error" and "parameter speed" in message


def test_a_daemonic_worker_is_refused_with_the_fix(monkeypatch):
    monkeypatch.setattr(run_module.multiprocessing, "current_process",
                        lambda: types.SimpleNamespace(daemon=True))
    with pytest.raises(RuntimeError, match="DASK_DISTRIBUTED__WORKER__DAEMON=False"):
        run_module.run_isolated(Job("probe", {}), 1.0)


def test_bad_arguments_are_refused():
    campaign = parse_grid('[campaign]\nkind = "probe"\n[fixed]\nvalue = 1.0\n')
    with pytest.raises(ValueError, match="n_workers"):
        run_campaign(campaign, n_workers=0, progress=None)
    with pytest.raises(ValueError, match="timeout"):
        run_campaign(campaign, timeout=0, progress=None)
    with pytest.raises(ValueError, match="timeout.*2\\*\\*31 ms"):
        run_campaign(campaign, timeout=float("inf"), progress=None)
    with pytest.raises(ValueError, match="max_pending"):
        run_campaign(campaign, max_pending=0, progress=None)


class _InterruptAfter:
    """A progress stream that raises KeyboardInterrupt (Ctrl-C) at the n-th finished job."""

    def __init__(self, n):
        self.n, self.seen = n, 0

    def write(self, text):
        if text.startswith("["):
            self.seen += 1
            if self.seen == self.n:
                raise KeyboardInterrupt
        return len(text)

    def flush(self):
        pass


def test_an_interrupted_campaign_keeps_its_rows_and_resumes(dask_client, tmp_path):
    out = tmp_path / "i.parquet"
    campaign = parse_grid('[campaign]\nkind = "probe"\n[fixed]\naction = "sleep"\n'
                          'seconds = 0.2\n[sweep]\nvalue = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]\n')
    with pytest.raises(KeyboardInterrupt):
        run_campaign(campaign, out, client=dask_client, progress=_InterruptAfter(3))
    kept = read_table(out)  # the rows reported, and those of their batch
    assert 3 <= len(kept) < 6 and set(kept["status"]) == {"ok"}
    resumed = run_campaign(campaign, out, client=dask_client, progress=None)
    assert (resumed.ran, resumed.skipped) == (6 - len(kept), len(kept))
    assert sorted(read_table(out)["value"]) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]


def test_a_huge_grid_starts_at_once_and_ctrl_c_is_honoured(dask_client, tmp_path,
                                                           memory_headroom):
    """10^9 jobs (max_jobs raised): nothing is expanded or counted ahead, at most max_pending
    jobs are submitted, Ctrl-C stops it at the second result and cancels what is queued."""
    out = tmp_path / "huge.parquet"
    campaign = parse_grid('[campaign]\nkind = "probe"\n[sweep]\n'
                          'value = { start = 0, stop = 1000000000 }\n', max_jobs=10**9)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        run_campaign(campaign, out, client=dask_client, progress=_InterruptAfter(2),
                     max_pending=4)
    assert time.perf_counter() - start < 60  # seconds, not the grid's size
    kept = read_table(out)
    assert 2 <= len(kept) <= 8 and max(kept["value"]) < 8  # two batches of at most 4
    deadline = time.monotonic() + 30
    while dask_client.processing() and any(dask_client.processing().values()):
        assert time.monotonic() < deadline, "jobs were left queued"
        time.sleep(0.2)


def test_the_table_is_compacted_above_the_file_threshold_and_at_the_end(dask_client, tmp_path,
                                                                        monkeypatch):
    from deltalake import DeltaTable

    from hierstl.campaign.table import file_count

    monkeypatch.setattr(run_module, "COMPACT_FILES", 2)
    out = tmp_path / "c.parquet"
    grid = parse_grid('[campaign]\nkind = "probe"\n[sweep]\nvalue = [1.0, 2.0, 3.0, 4.0, 5.0]\n')
    report = run_campaign(grid, out, client=dask_client, progress=None, max_pending=1)
    assert report.ran == 5 and len(read_table(out)) == 5
    operations = [entry["operation"] for entry in DeltaTable(str(out)).history()]
    assert operations.count("WRITE") == 5  # one commit per batch (one job at a time here)
    assert operations.count("OPTIMIZE") >= 2  # above 2 files during the run, and at the end
    assert file_count(out) == 1
