"""The campaign table: column order, Parquet round trip, summaries and their plots."""

import math

import matplotlib
import numpy as np
import pandas as pd
import pytest

from hierstl.campaign.plots import campaign_figure, plot_success_rate, plot_times
from hierstl.campaign.table import (
    append_rows,
    deterministic_columns,
    prepare_table,
    read_table,
    summarize,
    table_exists,
    to_frame,
    write_table,
)
from hierstl.errors import TableError

matplotlib.use("Agg")


def _row(key, backend, seed, status="ok", success=True, seconds=1.0, **extra):
    row = {"key": key, "kind": "stlpy", "backend": backend, "seed": seed, "status": status,
           "message": "" if status == "ok" else "why", "job_seconds": seconds + 0.1,
           "worker": "w", "finished_at": "2026-01-01T00:00:00+00:00"}
    if status not in ("error", "timeout"):
        row.update(success=success, total_seconds=seconds, **extra)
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
    table = to_frame(ROWS, ["backend", "seed"])
    assert list(table.columns) == ["key", "kind", "backend", "seed", "status", "message",
                                   "success", "total_seconds", "job_seconds", "worker",
                                   "finished_at"]
    assert deterministic_columns(table) == ["key", "kind", "backend", "seed", "status",
                                            "message", "success"]


def test_parquet_round_trip(tmp_path):
    table = to_frame(ROWS, ["backend", "seed"])
    path = write_table(table, tmp_path / "sub" / "t.parquet")
    assert path.is_dir() and len(list(path.glob("part-*.parquet"))) == 1
    back = read_table(path)
    assert list(back.columns) == list(table.columns)
    assert back["key"].tolist() == list("abcdef")
    assert back["total_seconds"].iloc[:2].tolist() == [0.5, 0.7]
    assert math.isnan(back["total_seconds"].iloc[2])
    assert not list(path.glob(".*"))  # the temporary file was renamed


def test_parts_only_add_rows_and_the_reader_takes_the_newest_row_per_key(tmp_path):
    path = tmp_path / "t.parquet"
    append_rows(to_frame(ROWS[:3], ["backend", "seed"]), path)  # c timed out
    retried = _row("c", "ttlt", 2, seconds=0.9)
    append_rows(to_frame([retried, _row("g", "direct", 0, extra_col=1.0)],
                         ["backend", "seed"]), path)
    table = read_table(path)
    assert table["key"].tolist() == ["a", "b", "c", "g"]
    assert table.set_index("key").loc["c", "status"] == "ok"
    assert table.set_index("key").loc["c", "total_seconds"] == 0.9
    # parameters first, results after status, run columns last, whatever the part
    assert list(table.columns[:6]) == ["key", "kind", "backend", "seed", "status", "message"]
    assert list(table.columns[-3:]) == ["job_seconds", "worker", "finished_at"]
    history = read_table(path, history=True)
    assert history["key"].tolist() == ["a", "b", "c", "c", "g"]
    assert history["status"].tolist()[2:4] == ["timeout", "ok"]


def test_a_single_file_table_of_an_earlier_release_is_read_and_moved_into_a_directory(tmp_path):
    old = tmp_path / "old.parquet"
    to_frame(ROWS[:2], ["backend", "seed"]).to_parquet(old, index=False)
    assert table_exists(old) and read_table(old)["key"].tolist() == ["a", "b"]
    append_rows(to_frame([_row("c", "ttlt", 2)], ["backend", "seed"]), old)
    assert old.is_dir() and len(list(old.glob("part-*.parquet"))) == 2
    assert read_table(old)["key"].tolist() == ["a", "b", "c"]


def test_a_corrupt_part_is_refused_by_name(tmp_path):
    path = write_table(to_frame(ROWS, ["backend", "seed"]), tmp_path / "t.parquet")
    bad = path / "part-99999999999999999999-1-x.parquet"
    bad.write_bytes(b"PAR1 this is not parquet")
    with pytest.raises(TableError, match="part-9999.*not a readable Parquet file"):
        read_table(path)


def test_an_unwritable_table_is_refused_by_name(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(TableError, match="a_file/t.parquet: cannot write the campaign table"):
        prepare_table(blocker / "t.parquet")
    with pytest.raises(TableError, match="cannot write"):
        append_rows(to_frame(ROWS), blocker / "t.parquet")


def test_a_column_mixing_strings_and_numbers_is_written_as_strings(tmp_path):
    table = to_frame([_row("a", "ttlt", 0, note=1.5), _row("b", "ttlt", 1, note="n/a")])
    back = read_table(write_table(table, tmp_path / "t.parquet"))
    assert back["note"].tolist() == ["1.5", "n/a"]


def test_a_parquet_file_that_is_not_a_campaign_table_is_refused(tmp_path):
    pd.DataFrame({"x": [1]}).to_parquet(tmp_path / "x.parquet")
    with pytest.raises(TableError, match="not a campaign table.*key"):
        read_table(tmp_path / "x.parquet")


def test_summary_counts_failed_jobs_as_no_success():
    summary = summarize(to_frame(ROWS, ["backend", "seed"]), "backend")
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
    table = to_frame(ROWS, ["backend", "seed"])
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
    table = to_frame(ROWS, ["backend", "seed"])
    ax = plot_success_rate(table, by=["backend", "seed"])
    assert len(ax.patches) == 6
    assert ax.get_xticklabels()[0].get_text() == "gradient\n0"  # one line per group part


def test_campaign_figure_has_both_panels():
    fig = campaign_figure(to_frame(ROWS, ["backend", "seed"]))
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
