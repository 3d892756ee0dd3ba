"""A worker killed with SIGKILL in the middle of a campaign (its nanny restarts it) does not
poison the campaign: the lost job runs again elsewhere and the restarted worker is not daemonic,
so the jobs sent to it run (issue 18, item 3). Its own 2-worker LocalCluster: the shared one
keeps its workers."""

import os
import signal
import time
import types

from hierstl.campaign import parse_grid
from hierstl.campaign.run import _is_daemonic, local_cluster, run_campaign


class _KillAWorkerAt:
    """A progress stream that SIGKILLs one worker process at the n-th finished job."""

    def __init__(self, n, pid):
        self.n, self.pid, self.seen = n, pid, 0

    def write(self, text):
        if text.startswith("["):
            self.seen += 1
            if self.seen == self.n:
                os.kill(self.pid, signal.SIGKILL)
        return len(text)

    def flush(self):
        pass


def _wait_for_workers(client, n, seconds):
    deadline = time.monotonic() + seconds
    while len(client.scheduler_info()["workers"]) < n:
        assert time.monotonic() < deadline, f"the nanny did not restart the worker in {seconds} s"
        time.sleep(0.5)


def _sleeps(values, seconds):
    return parse_grid('[campaign]\nkind = "probe"\ntimeout = 30\n[fixed]\naction = "sleep"\n'
                      f"seconds = {seconds}\n[sweep]\nvalue = {list(map(float, values))}\n")


def test_a_killed_worker_loses_no_row_and_its_restart_runs_jobs(tmp_path):
    out = tmp_path / "w.parquet"
    with local_cluster(2) as client:
        pids = client.run(os.getpid)
        victim_address, victim = sorted(pids.items())[0]
        report = run_campaign(_sleeps(range(8), 1.0), out, client=client,
                              progress=_KillAWorkerAt(1, victim))
        assert report.ran == 8
        rows = report.table
        assert len(rows) == 8 and set(rows["status"]) == {"ok"}, rows[["status", "message"]]
        # the nanny restarted the worker: a new address, and not daemonic
        _wait_for_workers(client, 2, seconds=300)  # a spawn on a loaded machine is slow
        restarted = set(client.run(os.getpid)) - set(pids)
        assert len(restarted) == 1 and victim_address not in client.run(os.getpid)
        assert not any(client.run(_is_daemonic).values())
        later = run_campaign(_sleeps(range(10, 16), 0.3), out, client=client, progress=None)
        assert later.statuses == {"ok": 6}
        assert set(later.table["worker"]) >= restarted  # jobs sent to it ran


def test_a_job_whose_worker_dies_every_time_has_a_row_saying_so():
    from distributed import KilledWorker

    from hierstl.campaign import Job
    from hierstl.campaign.run import _lost_row

    try:
        raise KilledWorker("hierstl-job-x", types.SimpleNamespace(address="tcp://w:1"), 3)
    except KilledWorker as exc:
        row = _lost_row(Job("probe", {"value": 1.0}), exc)
    assert row["status"] == "error" and row["params"] == {"value": 1.0}
    assert "the worker running the job died" in row["message"]
    assert "allowed-failures" in row["message"] and "tcp://w:1" in row["message"]
