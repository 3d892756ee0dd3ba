"""``python -m hierstl campaign``: a grid from the command line, on a LocalCluster or a given
scheduler."""

import io
from pathlib import Path

import pytest
from deltalake import DeltaTable

from hierstl.campaign.table import append_rows, read_table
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
    assert status == 0 and out.count("  done  ") == 4 and "4 jobs: 4 done in" in out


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


UNREACHABLE = ["--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1"]


def _refused(argv, *names):
    """Exit 2 with the names in the message, decided before any scheduler is contacted."""
    status, _, err = _run(argv)
    assert status == 2, err
    assert "cannot reach the Dask scheduler" not in err  # refused before connecting
    for name in names:
        assert name in err, err
    assert "Traceback" not in err


def test_refusals_are_exit_2_before_any_cluster_starts(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    # a table with a damaged file, and one of an earlier release
    table = tmp_path / "t.parquet"
    append_rows([{"key": "k", "kind": "probe", "params": {}, "status": "ok"}], table)
    (damaged,) = DeltaTable(str(table)).file_uris()
    Path(damaged).write_bytes(b"garbage")
    _refused(["campaign", str(grid), "--out", str(table), *UNREACHABLE],
             Path(damaged).name, "is damaged", "--repair")
    _refused(["campaign", str(grid), "--out", str(table), "--dry-run"], "--repair")
    old = tmp_path / "old.parquet"
    old.mkdir()
    (old / "part-1-1-x.parquet").write_bytes(b"garbage")
    _refused(["campaign", str(grid), "--out", str(old), *UNREACHABLE], "earlier release")
    # an --out that cannot be written
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    _refused(["campaign", str(grid), "--out", str(blocker / "t.parquet"), *UNREACHABLE],
             "cannot write the campaign table")
    # a kind that is not a function, an imported kind without the flag, too many jobs
    grid.write_text('[campaign]\nkind = "math:pi"\n')
    _refused(["campaign", str(grid), "--allow-imported-kinds", *UNREACHABLE], "not a function")
    grid.write_text('[campaign]\nkind = "os:system"\n[fixed]\ncommand = "true"\n')
    _refused(["campaign", str(grid), "--dry-run"], "--allow-imported-kinds")
    grid.write_text('[campaign]\nkind = "probe"\n[sweep]\nvalue = {start = 0, stop = 1000}\n')
    _refused(["campaign", str(grid), "--max-jobs", "999", *UNREACHABLE], "1000 jobs",
             "--max-jobs")


def test_a_timeout_the_timers_cannot_hold_is_refused(tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    for bad in ("inf", "2147484"):
        with pytest.raises(SystemExit) as info:
            _run(["campaign", str(grid), "--timeout", bad])
        assert info.value.code == 2 and "--timeout" in capsys.readouterr().err


def test_help_says_a_grid_is_as_trusted_as_code(capsys):
    with pytest.raises(SystemExit):
        main(["campaign", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "as trusted as code" in text and "--allow-imported-kinds" in text
    assert "--max-jobs" in text and "Delta Lake table" in text
