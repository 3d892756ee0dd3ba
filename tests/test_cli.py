"""Tests of the command line ``python -m hierstl``."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest

from hierstl import cli


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_help_reads_like_the_readme():
    proc = subprocess.run([sys.executable, "-m", "hierstl", "--help"], capture_output=True,
                          text=True, check=True, timeout=60)
    text = proc.stdout
    assert "Yu and D. V. Dimarogonas" in text
    for command in ("figures", "run", "check"):
        assert command in text
    assert "make figures" in text and "rerun logs/section5.rrd" in text


@pytest.mark.parametrize("command", ["figures", "run", "check"])
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([command, "--help"])
    assert exc.value.code == 0
    assert "usage: python -m hierstl " + command in capsys.readouterr().out


def test_bad_arguments_are_named(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["run", "-n", "0"])
    assert exc.value.code == 2
    assert "expected a positive integer, got 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["run", "--scenario", "nope"])
    assert "invalid choice: 'nope'" in capsys.readouterr().err


def test_missing_layer_stops_with_a_message_naming_it(monkeypatch):
    real = cli.importlib.import_module

    def fake_import(name, *args):
        if name == "hierstl.examples":
            raise ModuleNotFoundError("No module named 'hierstl.examples'")
        return real(name, *args)

    monkeypatch.setattr(cli.importlib, "import_module", fake_import)
    code, out, err = run_cli("figures", "--figures", "unused", "--logs", "unused")
    assert code == 2
    assert "needs `hierstl.examples.section5`" in err
    assert "has not landed yet" in err


def test_check_example41_certifies_the_relation_and_theorem31():
    code, out, err = run_cli("check", "--scenario", "example41")
    assert code == 0, out + err
    assert "Def. 3.3" in out and "Theorem 3.1 with ε = 0.5" in out
    assert out.strip().endswith("verdicts: CERTIFIED, CERTIFIED")
    assert "[1/1] relation checks, example41" in err
