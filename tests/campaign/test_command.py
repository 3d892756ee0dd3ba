"""``python -m hierstl campaign``: a grid from the command line, on a LocalCluster or a given
scheduler."""

import io

from hierstl.campaign.table import read_table
from hierstl.cli import main

GRID = """
[campaign]
name = "cli"
kind = "probe"
timeout = 10
[sweep]
value = [1.0, 2.0, 3.0]
"""


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    status = main(argv, out=out, err=err)
    return status, out.getvalue(), err.getvalue()


def test_campaign_on_a_local_cluster_then_restart_on_the_scheduler(tmp_path, dask_client):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    table = tmp_path / "out.parquet"
    status, out, err = _run(["campaign", str(grid), "--workers", "1", "--out", str(table)])
    assert status == 0, err
    assert "3 jobs run (ok 3), 0 skipped, 3 rows" in out
    assert "[3/3] ok" in err  # one progress line per job
    assert sorted(read_table(table)["value_squared"]) == [1.0, 4.0, 9.0]

    grid.write_text(GRID.replace("[1.0, 2.0, 3.0]", "[1.0, 2.0, 3.0, 4.0]"))
    address = dask_client.scheduler.address
    status, out, _ = _run(["-q", "campaign", str(grid), "--scheduler", address,
                           "--out", str(table)])
    assert status == 0
    assert "1 jobs run (ok 1), 3 skipped, 4 rows" in out

    status, out, _ = _run(["campaign", str(grid), "--out", str(table), "--dry-run"])
    assert status == 0 and out.count("  done  ") == 4 and "4 jobs, 4 in" in out


def test_failed_jobs_give_exit_status_1(tmp_path, dask_client):
    grid = tmp_path / "grid.toml"
    grid.write_text('[campaign]\nkind = "probe"\n[fixed]\naction = "raise"\n')
    status, out, _ = _run(["-q", "campaign", str(grid), "--scheduler",
                           dask_client.scheduler.address, "--out", str(tmp_path / "t.parquet")])
    assert status == 1 and "(error 1)" in out


def test_a_bad_grid_is_refused_with_status_2(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text('[campaign]\nkind = "probe"\n[fixed]\nvalu = 1.0\n')
    status, _, err = _run(["campaign", str(grid)])
    assert status == 2 and "unknown key 'valu'" in err and str(grid) in err


def test_an_unreachable_scheduler_is_named(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    status, _, err = _run(["campaign", str(grid), "--scheduler", "tcp://127.0.0.1:1",
                           "--connect-timeout", "1", "--out", str(tmp_path / "t.parquet")])
    assert status == 2 and "cannot reach the Dask scheduler at 'tcp://127.0.0.1:1'" in err
    assert not (tmp_path / "t.parquet").exists()  # no empty table left to confuse a restart
