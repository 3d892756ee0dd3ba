"""A job cannot take the campaign down: a huge or oddly typed result, a memory leak, prints
(also into a closed pipe), a killed campaign (no orphan job process), a reserved parameter name,
a bad value found only when the job runs, a long sweep list (issue 27, item 2)."""

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hierstl.campaign import grid as grid_module
from hierstl.campaign import parse_grid
from hierstl.campaign.run import OUTPUT_TAIL, run_campaign
from hierstl.campaign.table import append_rows, read_table
from hierstl.cli import main
from hierstl.errors import GridError

ROOT = Path(__file__).resolve().parents[2]


def _probes(fixed: str, sweep: str, timeout: int = 60) -> str:
    return f'[campaign]\nkind = "probe"\ntimeout = {timeout}\n[fixed]\n{fixed}\n[sweep]\n{sweep}\n'


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}


def test_results_of_any_size_type_and_memory_become_rows(dask_client, tmp_path):
    out = tmp_path / "t.parquet"
    grid = parse_grid(_probes("", 'action = ["large", "huge", "allocate", "return"]\n'
                                  "value = [1.0, 2.0]"))
    report = run_campaign(grid, out, client=dask_client, progress=None,
                          memory_limit=3 * 2**30, max_result_bytes=1_500_000)
    assert report.ran == 8
    rows = read_table(out).set_index(["action", "value"])
    # 1 MiB of string passes the 1.5 MB cap, 2 MiB does not: an error row, the rest goes on
    assert rows.loc[("large", 1.0), "status"] == "ok"
    assert len(rows.loc[("large", 1.0), "blob"]) == 2**20
    assert rows.loc[("large", 2.0), "status"] == "error"
    assert "more than the limit of 1500000" in rows.loc[("large", 2.0), "message"]
    # an integer above int64 and a column that is an integer here and a string there
    assert rows.loc[("huge", 1.0), "big"] == 2**70 + 1
    assert {rows.loc[("huge", 1.0), "mixed"], rows.loc[("huge", 2.0), "mixed"]} == {"1", 2}
    # a few MiB fit the 3 GiB address space, 4 GiB more do not: "memory"
    assert rows.loc[("allocate", 2.0), "allocated_bytes"] == 2 * 2**20
    big = run_campaign(parse_grid(_probes('action = "allocate"', "value = [4096.0]")), out,
                       client=dask_client, progress=None, memory_limit=3 * 2**30)
    assert big.statuses == {"error": 1}
    message = read_table(out).set_index("action").loc["allocate"]
    message = message[message["value"] == 4096.0]["message"].iloc[0]
    assert message.startswith("memory: the job needed more than its memory limit of 3072 MiB")
    # the table still takes rows of every type
    again = run_campaign(parse_grid(_probes('action = "huge"', "value = [3.0, 4.0]")), out,
                         client=dask_client, progress=None)
    assert again.statuses == {"ok": 2} and len(read_table(out)) == 11


def test_what_a_job_prints_is_captured_in_its_row_not_the_campaign_streams(dask_client,
                                                                           tmp_path, capfd):
    progress = io.StringIO()
    report = run_campaign(parse_grid(_probes('action = "print"', "value = [3.0, 5000.0]")),
                          tmp_path / "t.parquet", client=dask_client, progress=progress)
    rows = report.table.set_index("value")
    assert rows.loc[3.0, "stdout"] == "stdout line 0\nstdout line 1\nstdout line 2\n"
    assert rows.loc[3.0, "stderr"] == "stderr line 0\nstderr line 1\nstderr line 2\n"
    tail = rows.loc[5000.0, "stdout"]
    assert tail.endswith("stdout line 4999\n") and "stdout line 0\n" not in tail
    assert len(tail) < OUTPUT_TAIL + 100 and "bytes in all" in tail
    captured = capfd.readouterr()
    assert "stdout line" not in progress.getvalue() + captured.out + captured.err


def test_the_exit_status_does_not_depend_on_a_closed_output_pipe(dask_client, tmp_path):
    """``python -m hierstl campaign ... | head -0``: the reader is gone before the summary."""
    grid = tmp_path / "g.toml"
    grid.write_text(_probes("value = 1.0", 'action = ["print", "raise"]'))
    process = subprocess.Popen([sys.executable, "-m", "hierstl", "campaign", str(grid),
                                "--scheduler", dask_client.scheduler.address,
                                "--out", str(tmp_path / "t.parquet")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    process.stdout.close()  # like `| head` that has already exited
    _, err = process.communicate(timeout=240)
    assert process.returncode == 1, err.decode()  # one job failed: 1, not 2, no traceback
    assert b"Traceback" not in err and b"BrokenPipeError" not in err
    rows = read_table(tmp_path / "t.parquet").set_index("action")
    assert rows.loc["print", "status"] == "ok" and rows.loc["print", "stdout"] == "stdout line 0\n"


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as stat:
                    parent = int(stat.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            tree.setdefault(parent, []).append(int(name))
    return tree


def _descendants(pid: int) -> list[int]:
    tree, found, stack = _children(), [], [pid]
    while stack:
        for child in tree.get(stack.pop(), []):
            found.append(child)
            stack.append(child)
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_no_job_process_outlives_a_killed_campaign(tmp_path):
    grid = tmp_path / "g.toml"
    grid.write_text(_probes('action = "sleep"', "seconds = [0.1, 120.0]", timeout=300))
    process = subprocess.Popen([sys.executable, "-m", "hierstl", "campaign", str(grid),
                                "--workers", "1", "--out", str(tmp_path / "t.parquet")],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               env=_env())
    try:
        while not process.stderr.readline().startswith("[1/2]"):  # the long job is next
            assert process.poll() is None
        deadline = time.monotonic() + 60
        while len(_descendants(process.pid)) < 4:  # worker, forkserver, job (+ tracker)
            assert time.monotonic() < deadline, _descendants(process.pid)
            time.sleep(0.2)
        time.sleep(0.5)
        started = _descendants(process.pid)
    finally:
        process.send_signal(signal.SIGKILL)  # the campaign only, not its process group
        process.wait(timeout=30)
        process.stderr.close()
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in started) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [pid for pid in started if _alive(pid)]
    for pid in left:  # do not leave them to the next test
        os.kill(pid, signal.SIGKILL)
    assert not left, "processes of the killed campaign still running"


def test_a_job_of_a_campaign_that_is_gone_stops_on_a_shared_cluster(dask_client, tmp_path):
    """A campaign killed while its job runs on a cluster it does not own: the job's process
    is stopped (its task was released), not left running up to its time limit."""
    grid = tmp_path / "g.toml"
    grid.write_text(_probes('action = "sleep"', "seconds = [0.1, 120.0]", timeout=300))
    process = subprocess.Popen([sys.executable, "-m", "hierstl", "campaign", str(grid),
                                "--scheduler", dask_client.scheduler.address, "--out",
                                str(tmp_path / "t.parquet")],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               env=_env(), start_new_session=True)
    workers = list(dask_client.run(os.getpid).values())

    def jobs():
        return [pid for worker in workers for pid in _descendants(worker) if _alive(pid)]

    idle = len(jobs())  # the forkservers
    try:
        while not process.stderr.readline().startswith("[1/2]"):
            assert process.poll() is None
        deadline = time.monotonic() + 60
        while len(jobs()) <= idle:
            assert time.monotonic() < deadline
            time.sleep(0.2)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
        process.stderr.close()
    deadline = time.monotonic() + 30
    while len(jobs()) > idle and time.monotonic() < deadline:
        time.sleep(0.2)
    assert len(jobs()) == idle


def test_dry_run_with_retry_failed_lists_what_the_retry_runs(tmp_path):
    grid = tmp_path / "g.toml"
    grid.write_text(_probes("", "value = [1.0, 2.0, 3.0]"))
    table = tmp_path / "t.parquet"
    jobs = parse_grid(grid.read_text()).jobs
    append_rows([{"key": jobs[0].key, "kind": "probe", "params": jobs[0].params,
                  "status": "ok"},
                 {"key": jobs[1].key, "kind": "probe", "params": jobs[1].params,
                  "status": "timeout"}], table)
    lines = {}
    for extra in ([], ["--retry-failed"]):
        out, err = io.StringIO(), io.StringIO()
        assert main(["campaign", str(grid), "--out", str(table), "--dry-run", *extra],
                    out=out, err=err) == 0, err.getvalue()
        lines[bool(extra)] = out.getvalue().splitlines()
    assert [line.split()[1] for line in lines[False][:3]] == ["done", "done", "todo"]
    assert [line.split()[1] for line in lines[True][:3]] == ["done", "retry", "todo"]
    assert lines[True][3].endswith("1 done in " + str(table) + ", 1 to retry, 1 to run")


def _kind_with_reserved_names(key: int = 0, worker: str = "", value: float = 0.0) -> dict:
    return {"value": value}


@pytest.mark.parametrize("name", ["key", "worker", "status", "stdout"])
def test_a_parameter_named_like_a_column_of_the_table_is_refused(name):
    grid = f'[campaign]\nkind = "{__name__}:_kind_with_reserved_names"\n[fixed]\n{name} = 1\n'
    with pytest.raises(GridError, match=f"key '{name}'.*column the campaign writes"):
        parse_grid(grid, allow_imports=True)


def test_every_value_is_checked_before_the_cluster_starts(tmp_path):
    grid = tmp_path / "g.toml"
    for fixed, sweep, named in (
            ('scenario = "unicycle"\nn_runs = -5', "seed = [0, 1]", "n_runs"),
            ('scenario = "unicycle"', "n_runs = [4, 0]", "n_runs"),
            ('scenario = "double_integrator"', "speed = [1.0, -1.0]", "speed")):
        grid.write_text(f'[campaign]\nkind = "closed_loop"\n[fixed]\n{fixed}\n[sweep]\n{sweep}\n')
        out, err = io.StringIO(), io.StringIO()
        status = main(["campaign", str(grid), "--scheduler", "tcp://127.0.0.1:1",
                       "--connect-timeout", "1", "--out", str(tmp_path / "t.parquet")],
                      out=out, err=err)
        assert status == 2 and f"parameter {named}" in err.getvalue(), err.getvalue()
        assert "cannot reach the Dask scheduler" not in err.getvalue()
    with pytest.raises(GridError, match="parameter seconds"):
        parse_grid(_probes('action = "sleep"', "seconds = [1.0, -1.0]"))


def test_sweep_blocks_are_linear_in_their_value_lists(monkeypatch):
    """Two ``[[sweep]]`` blocks of n values each: the jobs are drawn with O(n) value
    comparisons (8 000 values took 51 s when each job scanned the other block's list)."""
    calls = 0
    token = grid_module._token

    def counted(value):
        nonlocal calls
        calls += 1
        return token(value)

    monkeypatch.setattr(grid_module, "_token", counted)
    n = 2000
    values = [float(v) for v in range(n)]
    campaign = parse_grid(f'[campaign]\nkind = "probe"\n[[sweep]]\nvalue = {values}\n'
                          f'[[sweep]]\nvalue = {values[n // 2:] + [-v - 1 for v in values]}\n')
    assert sum(1 for _ in campaign.iter_jobs()) == 2 * n
    assert calls < 20 * n


def test_the_command_line_limits_and_a_failure_after_jobs_ran_is_exit_1(dask_client, tmp_path,
                                                                        monkeypatch):
    from hierstl.campaign import run as run_module
    from hierstl.errors import TableError

    grid = tmp_path / "g.toml"
    grid.write_text(_probes("", 'action = ["large", "allocate"]\nvalue = [1.0]'))
    address = dask_client.scheduler.address
    out, err = io.StringIO(), io.StringIO()
    status = main(["-q", "campaign", str(grid), "--scheduler", address, "--out",
                   str(tmp_path / "t.parquet"), "--max-result-bytes", "1000",
                   "--memory-limit", "3072"], out=out, err=err)
    assert status == 1 and "(error 1, ok 1)" in out.getvalue(), err.getvalue()
    rows = read_table(tmp_path / "t.parquet").set_index("action")
    assert "more than the limit of 1000" in rows.loc["large", "message"]

    def full(*args, **kwargs):
        raise TableError("disk full")

    monkeypatch.setattr(run_module, "append_rows", full)  # the table breaks once jobs ran
    grid.write_text(_probes("", "value = [7.0]"))
    out, err = io.StringIO(), io.StringIO()
    status = main(["-q", "campaign", str(grid), "--scheduler", address, "--out",
                   str(tmp_path / "t.parquet")], out=out, err=err)
    assert status == 1 and "stopped after 0 jobs had finished" in err.getvalue()
    assert "disk full" in err.getvalue()
