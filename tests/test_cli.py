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


def test_check_example41_certifies_the_relation_and_theorem31():
    code, out, err = run_cli("check", "--scenario", "example41")
    assert code == 0, out + err
    assert "Def. 3.3" in out and "Theorem 3.1 with ε = 0.5" in out
    assert out.strip().endswith("verdicts: CERTIFIED, CERTIFIED")
    assert "[1/1] relation checks, example41" in err


def test_figures_writes_every_file_and_records_the_library_run(tmp_path):
    import numpy as np
    from rerun.chunk import RrdReader

    from hierstl.examples import section5

    code, out, err = run_cli("figures", "--figures", str(tmp_path / "fig"), "--logs",
                             str(tmp_path / "logs"), "-n", "4", "--seed", "3")
    assert code == 0, out + err
    for stem in ("fig1", "fig2", "fig3", "fig4", "example41"):
        for ext in ("png", "svg"):
            path = tmp_path / "fig" / f"{stem}.{ext}"
            assert path.is_file() and path.stat().st_size > 1000, path
            assert f"wrote {path}" in out
    assert "verdict: all guarantees hold" in out
    assert "[2/7] tTLT construction (Algorithm 1)" in err
    # the chapters are named as book/_toc.yml numbers them, not typed
    from hierstl.report import chapter

    ch5, ch41 = chapter("section5"), chapter("example41")
    assert (f"the book shows these figures in {ch5.label} (section5.html), {ch41.label} "
            "(example41.html)") in out
    # the recording holds exactly the concrete outputs of the library's own run
    expected = section5().run(n_runs=4, seed=3).concrete.y
    rows, tubes = {}, {}
    for chunk in RrdReader(str(tmp_path / "logs" / "section5.rrd")).store().stream().to_chunks():
        data = chunk.to_record_batch().to_pydict()
        if chunk.entity_path == "/workspace/y" and not chunk.is_static:
            rows.update(zip(data["step"], data["Points2D:positions"], strict=True))
        if chunk.entity_path == "/workspace/tubes":
            tubes.update(zip(data["step"], data["LineStrips2D:strips"], strict=True))
    y = np.array([rows[k] for k in sorted(rows)]).transpose(1, 0, 2)
    np.testing.assert_allclose(y, expected, rtol=1e-6, atol=1e-6)
    # an active tube (checked to contain z_k by the CLI) is recorded at every sample
    assert sorted(tubes) == list(range(expected.shape[1]))
    assert all(len(strips) > 0 for strips in tubes.values())
    assert f"active tube at {expected.shape[1]}/{expected.shape[1]} steps" in err


def test_run_reports_every_realization(capsys):
    code, out, err = run_cli("run", "--scenario", "section5", "-n", "6", "--extreme")
    assert code == 0, out + err
    assert "scenario section5: 6 realizations, 161 samples (0–80 s)" in out
    assert "satisfied 6/6" in out and "u_k in U for all k: 6/6" in out
    assert "enter S1:" in out and "verdict: all guarantees hold" in out


@pytest.mark.parametrize("name, eps", [("unicycle", "0.14"), ("double_integrator", "0.5")])
def test_run_scenarios_beyond_the_paper(name, eps):
    code, out, err = run_cli("run", "--scenario", name, "-n", "5", "--extreme")
    assert code == 0, out + err
    assert f"scenario {name}: 5 realizations" in out and f"(eps = {eps}; within: 5/5)" in out
    assert "verdict: all guarantees hold" in out


def test_check_scenarios_beyond_the_paper_print_their_certificates():
    code, out, err = run_cli("check", "--scenario", "unicycle")
    assert code == 0, out + err
    assert "unicycle certificate (exact)" in out and "sup ||e+|| = 0.130704" in out
    assert "second opinion" in out and "worst case 0.130704" in out
    assert out.strip().endswith("verdicts: CERTIFIED")
    code, out, err = run_cli("check", "--scenario", "double_integrator")
    assert code == 0, out + err
    assert "tracking certificate" in out and "(scenario eps = 0.5)" in out
    assert "Def. 3.3, u = u_v): FALSIFIED" in out  # the literal relation leaves velocity free
