"""The campaign table on Delta Lake: one commit per batch, the newest row per key by commit
version (never a clock), concurrent writers and a SIGKILL in the middle of a commit lose no row,
a damaged file is named with the command that repairs the table, stray files are ignored,
compaction keeps every row; columns, summaries and their plots."""

import io
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest
from deltalake import DeltaTable

from hierstl.campaign.plots import campaign_figure, plot_success_rate, plot_times
from hierstl.campaign.table import (
    append_rows,
    compact_table,
    deterministic_columns,
    file_count,
    prepare_table,
    read_table,
    repair_table,
    summarize,
    to_frame,
)
from hierstl.cli import main
from hierstl.errors import TableError

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[2]
PARAMS = ("backend", "seed")


def _row(key, backend, seed, status="ok", success=True, seconds=1.0, **extra):
    row = {"key": key, "kind": "stlpy", "params": {"backend": backend, "seed": seed},
           "status": status, "message": "" if status == "ok" else "why", "result": None,
           "stdout": "", "stderr": "", "job_seconds": seconds + 0.1, "worker": "w",
           "finished_at": "2026-01-01T00:00:00+00:00"}
    if status not in ("error", "timeout"):
        row["result"] = {"success": success, "total_seconds": seconds, **extra}
    return row


ROWS = [
    _row("a", "ttlt", 0, seconds=0.5),
    _row("b", "ttlt", 1, seconds=0.7),
    _row("c", "ttlt", 2, status="timeout"),
    _row("d", "milp", 0, success=False, seconds=3.0),
    _row("e", "milp", 1, seconds=5.0, status="infeasible"),
    _row("f", "gradient", 0, status="error"),
]


def test_column_order_is_key_kind_parameters_status_results_run_columns():
    table = to_frame(ROWS, PARAMS)
    assert list(table.columns) == ["key", "kind", "backend", "seed", "status", "message",
                                   "success", "total_seconds", "stdout", "stderr",
                                   "job_seconds", "worker", "finished_at"]
    assert deterministic_columns(table) == ["key", "kind", "backend", "seed", "status",
                                            "message", "success"]


def test_one_batch_is_one_delta_commit_and_reads_back(tmp_path):
    path = tmp_path / "sub" / "t.parquet"
    append_rows(ROWS, path)
    log = DeltaTable(str(path))
    assert log.version() == 1 and len(log.file_uris()) == 1  # created, then one commit
    back = read_table(path)
    assert list(back.columns) == list(to_frame(ROWS, PARAMS).columns)
    assert back["key"].tolist() == list("abcdef")
    assert back["total_seconds"].iloc[:2].tolist() == [0.5, 0.7]
    assert math.isnan(back["total_seconds"].iloc[2])


def test_the_newest_row_is_that_of_the_latest_commit_whatever_the_clocks(tmp_path, monkeypatch):
    path = tmp_path / "t.parquet"
    append_rows(ROWS[:3], path)  # c timed out
    # the retry runs on a machine whose clock is an hour behind
    behind_ns, behind = time.time_ns() - 3600 * 10**9, time.time() - 3600
    monkeypatch.setattr(time, "time_ns", lambda: behind_ns)
    monkeypatch.setattr(time, "time", lambda: behind)
    retried = {**_row("c", "ttlt", 2, seconds=0.9), "finished_at": "2025-01-01T00:00:00+00:00"}
    append_rows([retried, _row("g", "direct", 0, extra_col=1.0)], path)
    table = read_table(path)
    assert table["key"].tolist() == ["a", "b", "c", "g"]
    assert table.set_index("key").loc["c", "status"] == "ok"
    assert table.set_index("key").loc["c", "total_seconds"] == 0.9
    assert list(table.columns[:6]) == ["key", "kind", "backend", "seed", "status", "message"]
    assert list(table.columns[-5:]) == ["stdout", "stderr", "job_seconds", "worker",
                                        "finished_at"]
    history = read_table(path, history=True)
    assert history["key"].tolist() == ["a", "b", "c", "c", "g"]
    assert history["status"].tolist()[2:4] == ["timeout", "ok"]


def test_any_name_and_any_value_type_is_stored_as_given(tmp_path):
    path = tmp_path / "t.parquet"
    odd = {**_row("a", "ttlt", 0), "params": {"status": "p", "worker": 2**70, "seed": 0}}
    odd["result"] = {"big": 2**64 + 1, "mixed": 1, "key": "k", "nan": float("nan")}
    other = _row("b", "ttlt", 1)
    other["result"] = {"big": -(2**63) - 1, "mixed": "one", "note": "é\n\x00"}
    append_rows([odd], path)
    append_rows([other], path)
    table = read_table(path).set_index("key")
    assert table.loc["a", "param.status"] == "p" and table.loc["a", "param.worker"] == 2**70
    assert table.loc["a", "status"] == "ok" and table.loc["a", "worker"] == "w"
    assert table.loc["a", "big"] == 2**64 + 1 and table.loc["b", "big"] == -(2**63) - 1
    assert table["mixed"].tolist() == [1, "one"]
    assert table.loc["a", "result.key"] == "k" and math.isnan(table.loc["a", "nan"])
    assert table.loc["b", "note"] == "é\n\x00"


@pytest.mark.parametrize("layout", ["file", "parts"])
def test_a_table_of_an_earlier_release_is_refused_not_converted(tmp_path, layout):
    old = tmp_path / "old.parquet"
    frame = pd.DataFrame({"key": ["a"], "kind": ["probe"], "status": ["ok"]})
    if layout == "file":
        frame.to_parquet(old, index=False)
    else:
        old.mkdir()
        frame.to_parquet(old / "part-00000000000000000001-1-abc.parquet", index=False)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    for call in (read_table, prepare_table, lambda p: append_rows(ROWS, p)):
        with pytest.raises(TableError, match="earlier release.*not converted"):
            call(old)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing moved


def test_a_stray_or_damaged_file_no_commit_references_is_ignored(tmp_path):
    path = tmp_path / "t.parquet"
    append_rows(ROWS, path)
    (path / "part-00000-stray-c000.snappy.parquet").write_bytes(b"PAR1 not parquet")
    (path / "leftover.parquet").write_bytes(b"")
    assert read_table(path)["key"].tolist() == list("abcdef")


def test_a_damaged_committed_file_is_named_with_the_command_that_repairs_the_table(tmp_path):
    path = tmp_path / "t.parquet"
    append_rows(ROWS[:2], path)
    append_rows(ROWS[2:], path)
    (damaged,) = [Path(u) for u in DeltaTable(str(path)).file_uris()
                  if pd.read_parquet(u)["key"].tolist() == list("cdef")]
    damaged.write_bytes(damaged.read_bytes()[:50])  # truncated
    with pytest.raises(TableError) as refusal:
        read_table(path)
    text = str(refusal.value)
    assert damaged.name in text and f"python -m hierstl campaign --repair {path}" in text
    out, err = io.StringIO(), io.StringIO()
    assert main(["campaign", "--repair", str(path)], out=out, err=err) == 0, err.getvalue()
    assert damaged.name in out.getvalue() and "1 damaged or missing files removed" in out.getvalue()
    assert read_table(path)["key"].tolist() == ["a", "b"]  # the rest reads again
    assert (path / "_damaged" / damaged.name).exists()
    assert repair_table(path) == []


def test_compaction_keeps_every_row_and_the_order_of_the_commits(tmp_path):
    path = tmp_path / "t.parquet"
    for n in range(12):
        append_rows([_row(f"k{n % 5}", "ttlt", n, seconds=float(n))], path)
    before = read_table(path, history=True)
    assert file_count(path) == 12
    assert compact_table(path) == 12 and file_count(path) == 1
    pd.testing.assert_frame_equal(read_table(path, history=True), before)
    newest = read_table(path).set_index("key")["total_seconds"].to_dict()
    assert newest == {"k0": 10.0, "k1": 11.0, "k2": 7.0, "k3": 8.0, "k4": 9.0}


def test_an_unwritable_table_is_refused_by_name(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(TableError, match="a_file/t.parquet: cannot write the campaign table"):
        prepare_table(blocker / "t.parquet")
    with pytest.raises(TableError, match="cannot write"):
        append_rows(ROWS, blocker / "t.parquet")


def test_a_directory_that_is_not_a_table_is_no_table(tmp_path):
    with pytest.raises(FileNotFoundError, match="no campaign table"):
        read_table(tmp_path)


# ---------------------------------------------------------------------------------------------
# several processes
# ---------------------------------------------------------------------------------------------

WRITER = """
import sys
from hierstl.campaign.table import append_rows
path, name, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
for i in range(n):
    row = {"key": f"{name}-{i}", "kind": "probe", "params": {"value": float(i)},
           "status": "ok", "message": "", "result": {"writer": name}, "job_seconds": 0.0}
    append_rows([row], path)
    print(f"{name}-{i}", flush=True)
"""


def _writer(path, name, n):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    return subprocess.Popen([sys.executable, "-c", WRITER, str(path), name, str(n)],
                            stdout=subprocess.PIPE, text=True, env=env)


def test_concurrent_writers_lose_no_row(tmp_path):
    path = tmp_path / "t.parquet"
    prepare_table(path)
    writers = [_writer(path, name, 8) for name in "abc"]
    for writer in writers:
        writer.communicate(timeout=240)
        assert writer.returncode == 0
    history = read_table(path, history=True)
    assert sorted(history["key"]) == sorted(f"{n}-{i}" for n in "abc" for i in range(8))
    assert DeltaTable(str(path)).version() == 24  # one commit per batch, none lost


def test_sigkill_in_the_middle_of_commits_keeps_every_committed_row(tmp_path):
    path = tmp_path / "t.parquet"
    prepare_table(path)
    committed: set[str] = set()
    for attempt, delay in enumerate((0.05, 0.13, 0.21)):
        writer = _writer(path, f"w{attempt}", 1000)
        committed.add(writer.stdout.readline().strip())  # it is committing by now
        time.sleep(delay)  # part-way through some commit: a file, the log, or in between
        writer.send_signal(signal.SIGKILL)
        out, _ = writer.communicate(timeout=30)
        committed |= set(out.split())
        keys = set(read_table(path, history=True)["key"])
        assert committed <= keys  # every commit that returned is there
    assert len(committed) >= 3
    append_rows(ROWS, path)  # and the table takes commits as before
    assert set(read_table(path)["key"]) >= committed | set("abcdef")


def test_summary_counts_failed_jobs_as_no_success():
    summary = summarize(to_frame(ROWS, PARAMS), "backend")
    assert summary.index.tolist() == ["gradient", "milp", "ttlt"]
    assert summary["jobs"].tolist() == [1, 2, 3]
    assert summary["failed"].tolist() == [1, 0, 1]
    np.testing.assert_allclose(summary["success_rate"], [0.0, 0.5, 2 / 3])
    np.testing.assert_allclose(summary.loc["ttlt", ["median_seconds", "max_seconds"]],
                               [0.6, 0.7])
    assert math.isnan(summary.loc["gradient", "median_seconds"])


def test_summary_names_a_missing_column():
    with pytest.raises(KeyError, match="'scenario'"):
        summarize(to_frame(ROWS), "scenario")


def test_plots_show_the_summary():
    table = to_frame(ROWS, PARAMS)
    ax = plot_success_rate(table)
    heights = [bar.get_height() for bar in ax.patches]
    np.testing.assert_allclose(heights, [0.0, 0.5, 2 / 3])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["gradient", "MILP", "tTLT"]
    assert [t.get_text() for t in ax.texts] == ["1 jobs, 1 failed", "2 jobs", "3 jobs, 1 failed"]
    ax = plot_times(table)
    assert ax.get_yscale() == "log"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["gradient", "MILP", "tTLT"]
    assert ax.get_ylabel() == "time per job (s)"  # not the column's name, total_seconds
    # per box: 2 whiskers, 2 caps, the box, the median, the outliers
    medians = [line.get_ydata()[0] for line in ax.lines[5::7]]
    assert medians[1:] == [4.0, 0.6]


def test_plots_group_by_several_columns():
    table = to_frame(ROWS, PARAMS)
    ax = plot_success_rate(table, by=["backend", "seed"])
    assert len(ax.patches) == 6
    assert ax.get_xticklabels()[0].get_text() == "gradient\n0"  # one line per group part


def test_campaign_figure_has_both_panels():
    fig = campaign_figure(to_frame(ROWS, PARAMS))
    left, right = fig.axes
    np.testing.assert_allclose([bar.get_height() for bar in left.patches], [0.0, 0.5, 2 / 3])
    assert right.get_yscale() == "log"


def test_campaign_figure_shows_robustness_when_every_job_succeeded():
    # a panel of bars all at 1.0 said nothing; the worst robustness of each job does
    from hierstl.plotting import readability_problems

    rows = [_row(k, b, seed, seconds=0.5) for k, (b, seed) in
            zip("abcd", [("reach_avoid_ttlt", 0), ("reach_avoid_ttlt", 1), ("milp", 0),
                         ("milp", 1)], strict=True)]
    table = to_frame(rows, ["backend", "seed"])
    table["worst_robustness"] = [0.1, 0.2, 0.3, 0.25]
    fig = campaign_figure(table)
    left, right = fig.axes
    assert left.get_ylabel() == "worst robustness of a job's runs"
    assert sorted(float(y) for line in left.lines for y in line.get_ydata()
                  if line.get_marker() == "o") == [0.1, 0.2, 0.25, 0.3]
    assert readability_problems(fig) == []
