"""Bad input to hierstl.cli.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import io

import pytest

from hierstl import cli


@pytest.mark.parametrize(
    ("argv", "fragments"),
    [
        (["run", "-n", "0"], ("argument -n/--realizations", "positive integer, got 0")),
        (["run", "-n", "x"], ("argument -n/--realizations", "'x'")),
        (["run", "--seed", "-3"], ("argument --seed", "non-negative integer, got -3")),
        (["figures", "--seed", "1.5"], ("argument --seed", "'1.5'")),
        (["run", "--scenario", "nope"], ("argument --scenario", "invalid choice: 'nope'")),
        (["check", "--scenario", "x"], ("argument --scenario",)),
        (["nope"], ("invalid choice: 'nope'",)),
        ([], ("required: COMMAND",)),
        (["run", "--bogus"], ("unrecognized arguments: --bogus",)),
    ],
)
def test_cli_bad_arguments(capsys, argv, fragments):
    with pytest.raises(SystemExit) as info:
        cli.main(argv, out=io.StringIO(), err=io.StringIO())
    assert info.value.code == 2
    err = capsys.readouterr().err
    for fragment in fragments:
        assert fragment in err, err


def test_cli_output_directories_are_checked_before_any_work(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    for option in ("--figures", "--logs"):
        with pytest.raises(SystemExit) as info:
            cli.main(["figures", option, str(tmp_path / "file")], out=io.StringIO(),
                     err=io.StringIO())
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert f"argument {option}" in err and "is not a directory" in err
