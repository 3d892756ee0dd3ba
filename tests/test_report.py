"""hierstl.report: tables, timing helpers, build information and the recomputations of the book."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl import report
from hierstl.errors import TocError
from hierstl.report import Link, Table

cells = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")),
                max_size=12)


@given(st.integers(1, 4).flatmap(
    lambda n: st.tuples(st.lists(cells, min_size=n, max_size=n),
                        st.lists(st.lists(cells, min_size=n, max_size=n), max_size=5))))
def test_table_text_and_html_keep_every_cell(data):
    columns, rows = data
    table = Table(columns, rows, title="t")
    text = str(table)
    for row in rows:
        for cell in row:
            assert cell in text
    html = table._repr_html_()
    assert html.count("<tr>") == len(rows) + 1
    assert html.count("<td>") == len(rows) * len(columns)


def test_table_escapes_html_and_renders_links():
    table = Table(("a", "b"), [("<b>x</b>", Link("chapter", "example41.html"))])
    html = table._repr_html_()
    assert "&lt;b&gt;x&lt;/b&gt;" in html and "<b>x</b>" not in html
    assert '<a href="example41.html">chapter</a>' in html
    assert "chapter" in str(table)
    assert table.column("b") == (Link("chapter", "example41.html"),)


def test_table_rejects_ragged_rows_and_unknown_columns():
    with pytest.raises(ValueError, match=r"rows\[1\]: has 1 cells, expected 2"):
        Table(("a", "b"), [(1, 2), (3,)])
    with pytest.raises(ValueError, match="at least one column"):
        Table((), [])
    with pytest.raises(KeyError, match="no column 'c'"):
        Table(("a",), [(1,)]).column("c")


def test_median_seconds_is_the_median_per_call():
    calls = []
    assert report.median_seconds(lambda: calls.append(1), repeat=3, number=4) >= 0
    assert len(calls) == 12
    with pytest.raises(ValueError, match="repeat: expected a positive integer"):
        report.median_seconds(lambda: None, repeat=0)
    with pytest.raises(TypeError, match="fn: expected a callable"):
        report.median_seconds(3)


def test_machine_and_versions_are_read_from_this_machine():
    assert report.cpu_model()
    mem = report.memory_gib()
    assert math.isnan(mem) or mem > 0
    table = report.machine_table()
    assert table.column("")[0] == "paper" and len(table.rows) == 2
    versions = dict(report.versions_table().rows)
    assert versions["numpy"] == np.__version__
    assert report.package_versions(["surely-not-a-package-xyz"]) == {
        "surely-not-a-package-xyz": "not installed"}


def test_git_commit_outside_a_checkout(tmp_path):
    assert report.git_commit(tmp_path).startswith("unknown")


@given(st.integers(3, 256), st.floats(0.5, 20), st.floats(0.5, 20))
def test_inscribed_polygon_bounds_follow_the_recursion(n, radius, u_bar):
    bound = report.inscribed_polygon_bounds(radius, u_bar, vertices=n)
    e_y = radius * (1 - np.cos(np.pi / n))
    e_u = u_bar * (1 - np.cos(np.pi / n))
    assert bound[10] == pytest.approx(e_y)
    for s in range(10):
        pre = (bound[s + 1] + e_u) / 3
        assert bound[s] == pytest.approx(max(e_y, pre) if s >= 5 else pre)


def test_inscribed_polygon_bounds_reject_bad_windows():
    with pytest.raises(ValueError, match="window"):
        report.inscribed_polygon_bounds(1.0, 1.0, window=(5, 2))


def test_rtamt_robustness_of_a_box_matches_hierstl():
    from hierstl.stl import RegionFunction, parse

    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    regions = {"S": RegionFunction(A, [2.0, 0.0, 2.0, 0.0], name="S")}
    box = report.rtamt_box_formula({"S": ((0, 0), (2, 2))})["S"]
    rng = np.random.default_rng(0)
    y = rng.uniform(-1, 3, size=(3, 12, 2))
    times = np.arange(12.0)
    ours = parse("F[0,4] S", regions).robustness(y, times)
    peer = report.rtamt_robustness(f"eventually[0,4]({box})", y, times)
    finite = np.isfinite(ours)
    # a box with unit facet normals: hierstl's region function min_i (b_i - A_i y) is exactly
    # rtamt's conjunction of the four comparisons
    assert np.array_equal(finite, np.isfinite(peer))
    assert np.allclose(ours[finite], peer[finite], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="signals: expected shape"):
        report.rtamt_robustness("ya >= 0", np.zeros((3, 2)), np.arange(4.0))


def test_entering_leaving_lists_distinct_times():
    table = report.entering_leaving({"S1": [29.5, 30.0, 29.5], "S2": [np.nan, np.nan]},
                                    {"S1": [37.5, np.inf, 36.5]})
    assert table.rows[0] == ("S1", "29.5 or 30", "36.5 or 37.5 (some runs never)")
    assert table.rows[1] == ("S2", "never", "never")


def test_open_loop_spread_of_example41():
    assert report.open_loop_disturbance_spread(Fraction(3), Fraction(1, 5), 5) == Fraction(121, 5)
    assert report.open_loop_disturbance_spread(3, 0.2, 0) == 0
    with pytest.raises(ValueError, match="steps"):
        report.open_loop_disturbance_spread(3, 0.2, -1)


def test_lipschitz_counterexample_breaks_the_paper_tightening_only():
    table = report.lipschitz_counterexample(eps=0.5, lipschitz=2.0)
    paper, ours = table.rows
    assert paper[-1] == "y ⊭ μ" and float(paper[3]) < 0
    assert ours[-1] == "y ⊨ μ" and float(ours[3]) >= 0
    one = report.lipschitz_counterexample(eps=0.5, lipschitz=1.0)
    assert all(row[-1] == "y ⊨ μ" for row in one.rows)  # 1-Lipschitz: the paper's theorem holds
    with pytest.raises(ValueError, match="argument eps: expected a positive precision"):
        report.lipschitz_counterexample(eps=np.inf)
    with pytest.raises(ValueError, match="argument lipschitz"):
        report.lipschitz_counterexample(lipschitz=0.0)


def test_definition42_readings_of_example41():
    table = report.definition42_readings()
    open_loop, feedback = table.rows
    assert open_loop[1].startswith("empty") and "24.2" in open_loop[1]
    assert "2.500127" in feedback[1] and "2.475127" in feedback[2]


def test_sweep_table_rows_match_the_sweep():
    from hierstl.examples import example41_epsilon_sweep

    rows = example41_epsilon_sweep([0.3, 0.5])
    table = report.sweep_table(rows)
    assert table.column("ε") == ("0.300", "0.500")
    assert table.column("r′₀ + ε")[0] == "—"  # ε = 0.3 < 0.4: no relation, no guarantee


def test_inscribed_tube_check_flags_a_polygon_outside_the_ball():
    from hierstl.sets import Polytope

    class Root:
        def __init__(self, r):
            self.r = r

        def at(self, s):
            class Set:
                pieces = (Polytope.box([-self.r, -self.r], [self.r, self.r]),)
            return Set()

    class Tree:
        def __init__(self, r):
            self.root = Root(r)

    exact = [1.0] * 11
    # the square inscribed in the unit ball (half-width cos(π/4)) is exactly the 4-gon error
    # away at the window's end; a coarse input polygon (large e_U) loosens the earlier steps
    inscribed = Tree(np.cos(np.pi / 4))
    table, ok = report.inscribed_tube_check(inscribed, exact, radius=1.0, input_radius=10.0,
                                            vertices=4)
    assert ok and len(table.rows) == 11
    _, bad = report.inscribed_tube_check(Tree(0.9), exact, radius=1.0, input_radius=10.0,
                                         vertices=4)
    assert not bad  # its corners (0.9·√2 > 1) leave the ball


def test_section5_timings_table_has_the_papers_numbers():
    t = report.Section5Timings(construction=0.02, online_step=0.0002, closed_loop=0.1,
                               n_steps=160, n_runs=100)
    table = t.table()
    assert table.column("paper (s)")[:2] == ("2.4692", "0.322")
    assert table.column("paper / here")[:2] == ("123", "1610")


def test_findings_cover_the_claims_of_the_issue():
    table = report.findings()
    text = str(table)
    for value in ("2.500127", "1.975127", "3.400015", "0.427264", "24.2", "10/3", "269/60"):
        assert value in text, value
    verdicts = dict(zip(table.column("claim"), table.column("verdict"), strict=True))
    assert verdicts["Ex. 4.1: hierarchical set 𝕊(Σ′, φᵋ) ⊕ B(ε) ⊋ direct set"].startswith(
        "does not")
    # the relation claims come from the one claims table, hierstl.examples.paper_claims
    from hierstl.examples.paper_claims import example41_report, section5_report

    for claims in (example41_report().claims, section5_report().claims):
        for c in claims:
            assert any(row.endswith(c.claim) for row in verdicts), c.claim
    chapters = {link.text: link.href for link in table.column("chapter")
                if link.href.endswith(".html")}
    assert len(chapters) >= 3
    for text, href in chapters.items():
        assert report.chapter(href.removesuffix(".html")).label == text


@given(st.floats(0.01, 3.0), st.integers(0, 2**16))
def test_perturbations_stay_within_eps_and_reach_it(eps, seed):
    q = np.linspace(0, 1, 20)[:, None] * np.array([[1.0, 2.0]])
    y = report.perturbations_within(q, eps, n=50, seed=seed)
    dist = np.linalg.norm(y - q, axis=-1)
    assert y.shape == (50, 20, 2)
    assert (dist <= eps * (1 + 1e-12)).all()
    assert np.isclose(dist, eps).mean() > 0.3  # about half exactly on the sphere
    for bad in (0.0, np.inf):  # the one check of a precision ε, as everywhere
        with pytest.raises(ValueError, match="argument eps: expected a positive precision"):
            report.perturbations_within(q, bad)


def test_closed_loop_table_reads_each_result():
    from types import SimpleNamespace as NS

    concrete = NS(n_runs=3, max_error=np.array([0.1, 0.4, 0.2]), rho=np.array([0.5, 0.2, 0.3]))
    result = NS(concrete=concrete, all_satisfied=True, precision_kept=True,
                inputs_admissible=False)
    table = report.closed_loop_table({"run": result}, eps=0.6)
    assert table.rows == (("run", "3", "True", "0.200", "0.4000 ≤ 0.6: True", "False"),)


def test_chapters_are_numbered_as_the_toc_lists_them(tmp_path):
    (tmp_path / "_toc.yml").write_text(
        "format: jb-book\nroot: intro\noptions:\n  numbered: true\nchapters:\n"
        "  - file: first  # a comment\n  - file: second\n    sections:\n"
        "      - file: api/a\n      - file: api/b\n  - file: third\n")
    (tmp_path / "api").mkdir()
    (tmp_path / "intro.md").write_text("# The book\n")
    for slug in ("first", "third", "api/a", "api/b"):
        (tmp_path / f"{slug}.md").write_text(f"Intro line\n\n# Title of {slug}\n\ntext\n")
    (tmp_path / "second.ipynb").write_text(
        '{"cells": [{"cell_type": "code", "source": ["# not a title"]},'
        ' {"cell_type": "markdown", "source": ["# Second $\\\\varphi$\\n", "text"]}]}')
    got = [(c.slug, c.number, c.label) for c in report.chapters(tmp_path)]
    assert got == [("intro", "", "The book"), ("first", "1", "chapter 1"),
                   ("second", "2", "chapter 2"), ("api/a", "2.1", "section 2.1"),
                   ("api/b", "2.2", "section 2.2"), ("third", "3", "chapter 3")]
    assert report.chapter("second", tmp_path).title == "Second $\\varphi$"
    assert report.chapter("third", tmp_path).href == "third.html"
    with pytest.raises(TocError, match="'missing' is not in _toc.yml; it lists intro"):
        report.chapter("missing", tmp_path)
    with pytest.raises(LookupError):
        report.chapter("missing", tmp_path)


def test_the_book_toc_numbers_the_chapters():
    assert report.chapter("intro").number == ""
    numbers = [c.number for c in report.chapters() if "." not in c.number and c.number]
    assert numbers == [str(i) for i in range(1, len(numbers) + 1)]


def test_build_timings_are_measured_once_and_read_back(tmp_path, monkeypatch):
    from hierstl.report import timings

    calls = []

    def fake(repeat=5):
        calls.append(repeat)
        return report.Section5Timings(0.01 * len(calls), 1e-4, 0.1, 160, 100)

    monkeypatch.setenv(timings.TIMINGS_ENV, str(tmp_path / "t.json"))
    monkeypatch.setattr(timings, "section5_timings", fake)
    first = report.build_timings()
    assert report.build_timings() == first and len(calls) == 1
    assert "160 steps" in report.includes(first)["online_step"]
    report.clear_build_timings()
    assert report.build_timings().construction == 0.02 and len(calls) == 2
    (tmp_path / "t.json").write_text('{"key": "other", "timings": {}}')
    report.build_timings()
    assert len(calls) == 3  # a measurement of another source or machine is not reused


def test_stlpy_verdict_is_counted_from_the_table(tmp_path):
    assert report.stlpy_verdict(tmp_path) is None
    (tmp_path / "stlpy_table.json").write_text('{"rows": []}')
    assert report.stlpy_verdict(tmp_path) is None  # not a table document
    row = {"scenario": "reach_avoid", "T": 10, "horizon": "stlpy", "status": "ok"}
    rows = [{**row, "w_bar": 0.0, "backend": "ttlt", "success": True},
            {**row, "w_bar": 0.0, "backend": "micp", "success": False},
            {**row, "w_bar": 0.01, "backend": "ttlt", "success": False},
            {**row, "w_bar": 0.01, "backend": "micp", "status": "not applicable"}]
    (tmp_path / "stlpy_table.json").write_text(json.dumps({"columns": ["ttlt", "micp"],
                                                           "rows": rows}))
    verdict = report.stlpy_verdict(tmp_path)
    assert "1 in all" in verdict and verdict.endswith("(from `stlpy_table.json`)")
    at_w, at_0 = verdict.split(" — ")[1].split("; ")
    assert "hierarchy (tTLT) 0" in at_w and "MICP" not in at_w  # not applicable: left out
    assert "hierarchy (tTLT) 1" in at_0 and "full MICP open loop 0" in at_0


def test_headline_box_is_computed(tmp_path, monkeypatch):
    from hierstl.examples import example41_exact
    from hierstl.report import headline

    monkeypatch.setattr(headline, "build_timings",
                        lambda: report.Section5Timings(0.02, 2e-4, 0.1, 160, 100))
    monkeypatch.setattr(headline, "STLPY_RESULTS", tmp_path)
    box = report.headline_results(n_runs=5)
    ex = example41_exact()
    assert f"{float(ex.direct_radius):.6f} (direct)" in box
    assert "5 disturbance realizations" in box and "ratio 123" in box and "ratio 1610" in box
    assert "placeholder" in box and box.startswith(":::{admonition}")
    rows = [{"scenario": "reach_avoid", "T": 10, "horizon": "stlpy", "status": "ok",
             "w_bar": 0.0, "backend": "ttlt", "success": True}]
    (tmp_path / "stlpy_table.json").write_text(json.dumps({"columns": ["ttlt"], "rows": rows}))
    box = report.headline_results(n_runs=5)
    assert "hierarchy (tTLT) 1 (from `stlpy_table.json`)" in box and "placeholder" not in box
