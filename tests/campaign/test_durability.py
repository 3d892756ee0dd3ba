"""The table cannot lose rows: two campaigns writing one ``--out`` at once, a retry with another
grid, and a SIGKILL of the campaign in the middle of each keep every finished row (issue 18,
items 1-2). The campaigns run as ``python -m hierstl campaign`` processes on the shared
2-worker cluster (``--scheduler``)."""

import os
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

from hierstl.campaign import parse_grid
from hierstl.campaign.run import run_campaign
from hierstl.campaign.table import read_table

ROOT = Path(__file__).resolve().parents[2]


def _sleeps(values, seconds=0.3):
    return ('[campaign]\nkind = "probe"\ntimeout = 20\n[fixed]\naction = "sleep"\n'
            f"seconds = {seconds}\n[sweep]\nvalue = {list(map(float, values))}\n")


def _start(grid: Path, out: Path, address: str, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    return subprocess.Popen([sys.executable, "-m", "hierstl", "campaign", str(grid), "--out",
                             str(out), "--scheduler", address, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)


def _progress_lines(process: subprocess.Popen, n: int, deadline: float = 120.0) -> list[str]:
    """The first ``n`` progress lines (``[i/N] ...``) the campaign printed on stderr."""
    lines: list[str] = []
    selector = selectors.DefaultSelector()
    selector.register(process.stderr, selectors.EVENT_READ)
    end = time.monotonic() + deadline
    while len(lines) < n and time.monotonic() < end:
        if selector.select(timeout=1.0):
            line = process.stderr.readline()
            if not line:
                break
            if line.startswith("["):
                lines.append(line)
    selector.close()
    assert len(lines) == n, f"saw only {lines}"
    return lines


def _kill(process: subprocess.Popen) -> None:
    """SIGKILL of the campaign process (and anything it started: its own session)."""
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    process.stdout.close()
    process.stderr.close()


def _printed_values(lines: list[str]) -> set[float]:
    return {float(line.split("value=")[1].split()[0]) for line in lines}


def test_two_campaigns_writing_one_table_at_once_keep_all_rows(dask_client, tmp_path):
    out = tmp_path / "shared.parquet"
    grids = []
    for name, values in (("a", range(1, 7)), ("b", range(11, 17))):
        grids.append(tmp_path / f"{name}.toml")
        grids[-1].write_text(_sleeps(values))
    address = dask_client.scheduler.address
    processes = [_start(grid, out, address) for grid in grids]
    for process in processes:
        _, err = process.communicate(timeout=180)
        assert process.returncode == 0, err
    table = read_table(out)
    assert sorted(table["value"]) == [float(v) for v in [*range(1, 7), *range(11, 17)]]
    assert set(table["status"]) == {"ok"}


def test_a_retry_with_another_grid_keeps_the_failed_rows_of_jobs_not_in_it(dask_client,
                                                                           tmp_path):
    out = tmp_path / "probe.parquet"
    probes = parse_grid('[campaign]\nkind = "probe"\ntimeout = 4\n[fixed]\nvalue = 2.0\n'
                        '[sweep]\naction = ["return", "raise", "exit", "crash", "hang"]\n')
    run_campaign(probes, out, client=dask_client, progress=None)
    before = read_table(out).set_index("action")["status"].to_dict()
    assert before == {"return": "ok", "raise": "error", "exit": "error", "crash": "error",
                      "hang": "timeout"}
    other = parse_grid('[campaign]\nkind = "probe"\n[sweep]\nvalue = [1.0, 2.0, 3.0, 4.0]\n')
    report = run_campaign(other, out, client=dask_client, progress=None, retry_failed=True)
    assert (report.ran, report.skipped) == (4, 0)
    table = read_table(out)
    assert len(table) == 9
    failed = table[table["status"] != "ok"].set_index("action")["status"].to_dict()
    assert failed == {"raise": "error", "exit": "error", "crash": "error", "hang": "timeout"}
    # retrying the probes themselves adds newer rows; the old ones stay in the history
    again = run_campaign(probes, out, client=dask_client, progress=None, retry_failed=True)
    assert again.ran == 4 and len(read_table(out)) == 9
    assert len(read_table(out, history=True)) == 9 + 4


def test_sigkill_of_a_campaign_keeps_every_row_it_reported(dask_client, tmp_path):
    grid, out = tmp_path / "g.toml", tmp_path / "k.parquet"
    grid.write_text(_sleeps(range(1, 13), seconds=0.5))
    process = _start(grid, out, dask_client.scheduler.address)
    printed = _printed_values(_progress_lines(process, 4))
    _kill(process)
    table = read_table(out)
    assert printed <= set(table["value"]) and set(table["status"]) == {"ok"}
    assert len(table) < 12  # it was killed in the middle
    # the restart runs only what is missing
    resumed = run_campaign(parse_grid(grid.read_text()), out, client=dask_client,
                           progress=None)
    assert resumed.skipped == len(table) and resumed.ran == 12 - len(table)
    assert sorted(read_table(out)["value"]) == [float(v) for v in range(1, 13)]


def test_sigkill_of_a_retry_keeps_the_old_failed_rows_and_the_new_ones(dask_client, tmp_path):
    grid, out = tmp_path / "g.toml", tmp_path / "r.parquet"
    raises = parse_grid('[campaign]\nkind = "probe"\n[fixed]\naction = "raise"\n'
                        '[sweep]\nvalue = [1.0, 2.0, 3.0, 4.0]\n')
    run_campaign(raises, out, client=dask_client, progress=None)
    # another grid: two of those failed jobs (retried) and ten slow new ones
    grid.write_text('[campaign]\nkind = "probe"\ntimeout = 20\n'
                    '[[sweep]]\naction = ["raise"]\nvalue = [1.0, 2.0]\n'
                    '[[sweep]]\naction = ["sleep"]\nseconds = [0.5]\n'
                    f"value = {[float(v) for v in range(11, 21)]}\n")
    process = _start(grid, out, dask_client.scheduler.address, "--retry-failed")
    printed = _printed_values(_progress_lines(process, 4))
    _kill(process)
    table = read_table(out).set_index("value")
    assert printed <= set(table.index)
    assert (table.loc[[3.0, 4.0], "status"] == "error").all()  # not in the retried grid
    assert (table.loc[[1.0, 2.0], "status"] == "error").all()  # retried or not: still there
    assert len(table) < 14


def test_ctrl_c_stops_a_campaign_at_once_and_keeps_its_rows(dask_client, tmp_path):
    """A real SIGINT while the campaign waits inside Dask for results (issue 18, item 7)."""
    grid, out = tmp_path / "g.toml", tmp_path / "c.parquet"
    grid.write_text(_sleeps(range(1, 41), seconds=0.5))
    process = _start(grid, out, dask_client.scheduler.address)
    printed = _printed_values(_progress_lines(process, 3))
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130 and "interrupted" in err
    table = read_table(out)
    assert printed <= set(table["value"]) and len(table) < 40
