"""hierstl.report: tables, timing helpers, build information and the recomputations of the book."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl import report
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
    table = Table(("a", "b"), [("<b>x</b>", Link("chapter", "04_example41.html"))])
    html = table._repr_html_()
    assert "&lt;b&gt;x&lt;/b&gt;" in html and "<b>x</b>" not in html
    assert '<a href="04_example41.html">chapter</a>' in html
    assert "chapter" in str(table)
    assert table.column("b") == (Link("chapter", "04_example41.html"),)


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
