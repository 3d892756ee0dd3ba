"""Tests of hierstl.plotting on synthetic arrays: figures produced, data drawn, files written."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from scipy.spatial import ConvexHull

from hierstl import plotting

B, T = 7, 21


@dataclass(frozen=True)
class FakePolytope:
    """Stands in for hierstl.sets.Polytope: vertices in no particular order."""

    verts: np.ndarray

    def vertices(self) -> np.ndarray:
        return self.verts


@dataclass(frozen=True)
class FakeUnion:
    pieces: tuple


@dataclass(frozen=True)
class FakeBall:
    center: np.ndarray
    radius: float


def shoelace(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.fixture
def data():
    rng = np.random.default_rng(0)
    times = 0.5 * np.arange(T)
    q = np.cumsum(rng.normal(size=(T, 2)), axis=0)
    y = q + 0.3 * rng.normal(size=(B, T, 2))
    v = rng.uniform(-2.2, 2.2, size=(T - 1, 2))
    u = v + rng.uniform(-1, 1, size=(B, T - 1, 2))
    err = np.linalg.norm(y - q, axis=-1)
    regions = {
        "X": np.array([[-10, -10], [10, -10], [10, 10], [-10, 10]], float),
        "O": FakePolytope(np.array([[1, 1], [-1, -1], [1, -1], [-1, 1]], float)),
        "S1": FakeUnion((FakePolytope(np.array([[3, 3], [4, 4], [4, 3], [3, 4]], float)),
                         FakePolytope(np.array([[5, 3], [6, 3], [5.5, 4]], float)))),
        "S2": FakeBall(np.array([-5.0, 5.0]), 1.0),
    }
    return times, y, q, u, v, err, regions


def _collections(ax):
    return [c for c in ax.collections if isinstance(c, LineCollection)]


def test_fig1_draws_every_realization_and_the_regions(data):
    times, y, q, u, v, err, regions = data
    fig = plotting.fig1_workspace(regions, y, q)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert "y_{1,k}" in ax.get_xlabel() and "y_{2,k}" in ax.get_ylabel()
    (lines,) = _collections(ax)
    segs = lines.get_segments()
    assert len(segs) == B
    np.testing.assert_allclose(np.stack(segs), y)
    red = [line for line in ax.lines if line.get_label() == r"$\mathbf{q}$"]
    np.testing.assert_allclose(red[0].get_xydata(), q)
    patches = [p for p in ax.patches if isinstance(p, Polygon)]
    # X, O, two pieces of S1 and the ball S2
    assert len(patches) == 5
    areas = sorted(abs(shoelace(p.get_xy()[:-1])) for p in patches)
    # unordered square of O must be drawn as a square (area 4), not a bow-tie (area 0)
    # (the 128-gon of the unit ball has area 64 sin(2 pi / 128))
    ball = 64 * np.sin(2 * np.pi / 128)
    assert areas == pytest.approx([0.5, 1.0, ball, 4.0, 400.0])


def test_fig2_components_and_windows(data):
    times, y, q, u, v, err, regions = data
    fig = plotting.fig2_components(times, y, q, {"F[0,35] G[0,5] S1": (0.0, 4.0)})
    assert len(fig.axes) == 2
    for i, ax in enumerate(fig.axes):
        (lines,) = _collections(ax)
        segs = np.stack(lines.get_segments())
        np.testing.assert_allclose(segs[..., 0], np.broadcast_to(times, (B, T)))
        np.testing.assert_allclose(segs[..., 1], y[..., i])
        assert f"y_{{{i + 1},k}}" in ax.get_ylabel()
    assert fig.axes[1].get_xlabel() == "time (s)"
    assert any(t.get_text() == "F[0,35] G[0,5] S1" for t in fig.axes[0].get_legend().get_texts())


def test_fig3_error_with_precision_line(data):
    times, y, q, u, v, err, regions = data
    fig = plotting.fig3_error(times, err, 0.6)
    (ax,) = fig.axes
    (lines,) = _collections(ax)
    np.testing.assert_allclose(np.stack(lines.get_segments())[..., 1], err)
    dashed = [line for line in ax.lines if line.get_linestyle() == "--"]
    assert dashed and np.allclose(dashed[0].get_ydata(), 0.6)
    assert "y_k - q_k" in ax.get_ylabel()


def test_fig4_inputs_steps_and_bounds(data):
    times, y, q, u, v, err, regions = data
    box = FakePolytope(np.array([[-3.5, -3.5], [3.5, 3.5], [3.5, -3.5], [-3.5, 3.5]]))
    fig = plotting.fig4_inputs(times, u, v, box, ([-2.2, -2.2], [2.2, 2.2]))
    assert len(fig.axes) == 2
    for i, ax in enumerate(fig.axes):
        (lines,) = _collections(ax)
        segs = np.stack(lines.get_segments())
        assert segs.shape == (B, 2 * (T - 1), 2)
        # zero-order hold: the value on [t_k, t_{k+1}) is u_k
        np.testing.assert_allclose(segs[:, ::2, 1], u[..., i])
        np.testing.assert_allclose(segs[:, ::2, 0], np.broadcast_to(times[:-1], (B, T - 1)))
        bounds = sorted(float(line.get_ydata()[0]) for line in ax.lines
                        if line.get_linestyle() == "--")
        assert bounds == pytest.approx([-3.5, -2.2, 2.2, 3.5])
        assert f"u_{{{i + 1},k}}" in ax.get_ylabel()


def test_example41_circles_have_the_given_radii():
    fig = plotting.fig_example41({"S_phi": 10 / 3, "S'_phi_eps": 4.5}, {"S_phi": 3.3})
    ax, _zoom = fig.axes
    drawn = sorted((line.get_linestyle(), float(np.hypot(*line.get_xydata().T).mean()))
                   for line in ax.lines)
    assert [d[0] for d in drawn] == ["-", "-", "--"]
    assert [d[1] for d in drawn] == pytest.approx([10 / 3, 4.5, 3.3])
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "S_phi: r = 3.33333 here, r = 3.3 in the paper" in texts
    with pytest.raises(ValueError, match=r"paper\['x'\]: expected a radius >= 0"):
        plotting.fig_example41({"a": 1.0}, {"x": -1})


def test_save_figure_writes_png_and_svg(tmp_path, data):
    times, y, q, u, v, err, regions = data
    fig = plotting.fig3_error(times, err, 0.6)
    paths = plotting.save_figure(fig, "fig3", tmp_path / "out")
    assert [p.name for p in paths] == ["fig3.png", "fig3.svg"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    root = ET.parse(paths[1]).getroot()
    assert root.tag.endswith("svg")
    # reproducible: saving again gives the same SVG bytes
    first = paths[1].read_bytes()
    plotting.save_figure(fig, "fig3", tmp_path / "out")
    assert paths[1].read_bytes() == first


@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=3, max_size=25),
       st.randoms(use_true_random=False))
def test_convex_outline_of_unordered_vertices_has_hull_area(points, rnd):
    pts = np.unique(np.round(np.array(points), 6), axis=0)
    try:
        hull = ConvexHull(pts)
    except Exception:  # degenerate (collinear) point sets have no 2-D hull
        return
    verts = pts[hull.vertices].tolist()
    rnd.shuffle(verts)
    (outline,) = plotting.region_outlines(FakePolytope(np.array(verts)))
    assert abs(shoelace(outline)) == pytest.approx(hull.volume, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda d: plotting.fig1_workspace(d[6], d[1][:, :-1], d[2]), "q: has 21 samples"),
        (lambda d: plotting.fig1_workspace(d[6], d[1][..., :1], d[2]), "y: expected shape"),
        (lambda d: plotting.fig2_components(d[0][::-1], d[1], d[2]), "times: not strictly"),
        (lambda d: plotting.fig2_components(d[0], d[1], d[2], {"w": (5, 1)}), "windows['w']"),
        (lambda d: plotting.fig3_error(d[0], d[5], -1.0), "eps: expected a positive"),
        (lambda d: plotting.fig3_error(d[0], -d[5], 0.6), "err: a norm cannot be negative"),
        (lambda d: plotting.fig4_inputs(d[0], d[3], d[4][:-1], (-3, 3), (-2, 2)), "v: has 19"),
        (lambda d: plotting.fig4_inputs(d[0], d[3], d[4], (3, -3), (-2, 2)), "U_bounds: lower"),
        (lambda d: plotting.fig4_inputs(d[0], d[3], d[4], 3.5, (-2, 2)), "U_bounds: expected"),
        (lambda d: plotting.plot_workspace(None, {"O": object()}), "regions['O']: cannot"),
    ],
)
def test_bad_input_names_the_argument(data, call, message):
    with pytest.raises((ValueError, TypeError), match=message.replace("[", r"\[")
                       .replace("(", r"\(")):
        call(data)


def test_non_finite_values_are_reported_with_their_index(data):
    times, y, q, u, v, err, regions = data
    y = y.copy()
    y[3, 5, 1] = np.nan
    with pytest.raises(ValueError, match=r"y: non-finite value at index \(3, 5, 1\)"):
        plotting.fig1_workspace(regions, y, q)


def test_example41_zoom_separates_close_radii():
    """2.500127 and 2.475127 (Example 4.1) are far apart on the zoom panel."""
    fig = plotting.fig_example41({"direct": 2.500127, "hierarchical": 2.475127})
    _, zoom = fig.axes
    xs = sorted(line.get_xdata()[0] for line in zoom.lines)
    assert xs == pytest.approx([2.475127, 2.500127])
    lo, hi = zoom.get_xlim()
    assert (xs[1] - xs[0]) / (hi - lo) > 0.3
    assert {t.get_text() for t in zoom.texts} >= {"2.475127", "2.500127"}


def test_display_figure_renders_png_without_pyplot(data):
    fig = plotting.fig3_error(data[0], data[5], 0.6)
    assert isinstance(fig, plotting.DisplayFigure) and isinstance(fig, Figure)
    assert fig._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tightened_regions_shrink_targets_and_grow_obstacles():
    from hierstl.sets import Polytope

    box = Polytope.box([0.0, 0.0], [4.0, 2.0]) if hasattr(Polytope, "box") else None
    regions = {"X": box, "O": box, "S1": box}
    out = plotting.tightened_regions(regions, 0.5)
    assert set(out) == {"X^ε", "O^ε", "S1^ε"}
    np.testing.assert_allclose(out["X^ε"].vertices().min(axis=0), [0.5, 0.5])
    np.testing.assert_allclose(out["S1^ε"].vertices().max(axis=0), [3.5, 1.5])
    np.testing.assert_allclose(out["O^ε"].vertices().min(axis=0), [-0.5, -0.5])
    assert "S1^ε" not in plotting.tightened_regions({"S1": box}, 1.5)  # empty: left out
    with pytest.raises(TypeError, match=r"regions\['S'\]: expected a polytope"):
        plotting.tightened_regions({"S": np.zeros((3, 2))}, 0.5)
    with pytest.raises(ValueError, match="eps"):
        plotting.tightened_regions(regions, -1)


@given(st.floats(0.05, 1.0))
def test_tube_contains_points_within_eps_of_the_path(eps):
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0]])
    pts = np.array([[1.0, 0.0], [1.0, 0.99 * eps], [3.0 + 0.99 * eps, 1.0], [1.0, 1.01 * eps]])
    d = plotting.base.distance_to_path(pts, path)
    assert (d[:3] <= eps).all() and d[3] > eps


def test_fig1_draws_the_tube_and_the_tightened_regions(data):
    from hierstl.sets import Polytope

    regions = {"X": Polytope.box([-10.0, -10.0], [10.0, 10.0])}
    fig = plotting.fig1_workspace(regions, data[1], data[2], eps=0.6,
                                  tightened=plotting.tightened_regions(regions, 0.6))
    (ax,) = fig.axes
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert r"regions of $\varphi^\varepsilon$ (tightened)" in labels
    assert r"$\varepsilon$-tube around $\mathbf{q}$ ($\varepsilon = 0.6$)" in labels
    dashed = [p for p in ax.patches if isinstance(p, Polygon) and p.get_linestyle() != "solid"]
    np.testing.assert_allclose(dashed[0].get_xy()[:-1].min(axis=0), [-9.4, -9.4])
    with pytest.raises(ValueError, match="eps"):
        plotting.fig1_workspace(regions, data[1], data[2], eps=0)


def test_fig2_draws_bands_and_event_times(data):
    box = FakePolytope(np.array([[1, 2], [3, 2], [3, 5], [1, 5]], float))
    fig = plotting.fig2_components(data[0], data[1], data[2], {"w": (0, 2)},
                                   bands={"S1": box},
                                   events={"S1 entered": [1.0, 1.5, np.nan, 1.0]})
    ax1, ax2 = fig.axes
    # the band of S1 on each axis is its coordinate range: y₁ ∈ [1, 3], y₂ ∈ [2, 5]
    for ax, expected in ((ax1, [1.0, 3.0]), (ax2, [2.0, 5.0])):
        green = pytest.approx((0.172549, 0.627451, 0.172549), abs=1e-5)  # "#2ca02c"
        spans = [[p.get_y(), p.get_y() + p.get_height()] for p in ax.patches
                 if p.get_facecolor()[:3] == green]
        assert spans == [expected]
    vlines = sorted({line.get_xdata()[0] for line in ax2.lines if line.get_linestyle() == ":"})
    assert vlines == [1.0, 1.5]
    assert ax1.get_title() == "dotted lines: S1 entered 1, 1.5 s"


def test_fig3_draws_envelope_and_certified_bound(data):
    fig = plotting.fig3_error(data[0], data[5], 0.6, bound=0.427264)
    (ax,) = fig.axes
    env = [line for line in ax.lines if line.get_label() == "max over runs"]
    np.testing.assert_allclose(env[0].get_ydata(), data[5].max(axis=0))
    dotted = [line for line in ax.lines if line.get_linestyle() == ":"]
    assert dotted and dotted[0].get_ydata()[0] == pytest.approx(0.427264)
    assert "0.427264" in dotted[0].get_label()
    with pytest.raises(ValueError, match="bound"):
        plotting.fig3_error(data[0], data[5], 0.6, bound=-1)


def test_fig4_names_the_bounds_in_a_legend_outside_the_axes(data):
    fig = plotting.fig4_inputs(data[0], data[3], data[4], ([-3.5] * 2, [3.5] * 2),
                               ([-2.2] * 2, [2.2] * 2))
    for ax in fig.axes:
        legend = ax.get_legend()
        labels = [t.get_text() for t in legend.get_texts()]
        assert "bounds of U: [-3.5, 3.5]" in labels and "bounds of U′: [-2.2, 2.2]" in labels
        assert legend.get_bbox_to_anchor().x0 >= ax.get_window_extent().x1 - 1


def test_fig_initial_sets_outlines_every_set(data):
    sq = FakePolytope(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float))
    union = FakeUnion((sq, FakePolytope(np.array([[2, 0], [3, 0], [3, 1], [2, 1]], float))))
    fig = plotting.fig_initial_sets({"X": data[6]["X"]}, {"direct": union,
                                                                   "hierarchical": sq})
    (ax,) = fig.axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["direct", "hierarchical"]
    hatched = [p for p in ax.patches if p.get_hatch() and not p.get_label()]
    assert len(hatched) == 1  # the second set: outline and hatch over the first one's fill
    with pytest.raises(ValueError, match="sets: expected a non-empty mapping"):
        plotting.fig_initial_sets({}, {})


def test_fig_path_robustness_draws_one_curve_per_formula(data):
    times, y, q, u, v, err, regions = data

    class Distance:
        def robustness(self, path, t):
            out = -np.linalg.norm(path, axis=1)
            out[-1] = -np.inf
            return out

    fig = plotting.fig_path_robustness(regions, q, times, {"near 0": Distance()})
    ax0, ax1 = fig.axes
    (curve,) = [line for line in ax1.lines if line.get_label().startswith("near 0")]
    np.testing.assert_allclose(curve.get_ydata()[:-1], -np.linalg.norm(q, axis=1)[:-1])
    assert np.isnan(curve.get_ydata()[-1])  # -inf is not drawn
    with pytest.raises(TypeError, match=r"parts\['x'\]: expected a formula"):
        plotting.fig_path_robustness(regions, q, times, {"x": 3})


@dataclass(frozen=True)
class FakeTube:
    """Stands in for hierstl.ttlt.Tube: a square of side ``size`` at every step."""

    label: str = "F[0,5] S1"
    size: float = 4.0
    asked: list | None = None

    def at(self, k, activation=None):
        if self.asked is not None:
            self.asked.append(k)
        return FakePolytope(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) * self.size)


def test_fig_tube_steps_draws_one_panel_per_step(data):
    regions = data[6]
    asked = []
    fig = plotting.fig_tube_steps(regions, [(FakeTube(asked=asked), [0, 5, 9], "orange"),
                                            (FakeTube(asked=asked), [1], "purple")])
    assert asked == [0, 5, 9, 1]
    assert sum(ax.get_visible() for ax in fig.axes) == 4
    assert [ax.get_title() for ax in fig.axes if ax.get_visible()] == [
        "k = 0", "k = 5", "k = 9", "k = 1"]
    with pytest.raises(ValueError, match="rows"):
        plotting.fig_tube_steps(regions, [])


def test_fig_plans_and_branch_roots(data):
    times, y, q, u, v, err, regions = data
    fig = plotting.fig_plans(regions, {"a": q, "b": q[::-1]}, start=q[0])
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b"]
    with pytest.raises(ValueError, match="plans"):
        plotting.fig_plans(regions, {})

    fig = plotting.fig_branch_roots(regions, {"one": FakeTube(), "two": FakeTube()},
                                    runs={"q": q})
    assert len(fig.axes) == 2 and fig.axes[0].get_title() == "one at k = 0"
    (run,) = [line for line in fig.axes[1].lines if line.get_label() == "q"]
    np.testing.assert_allclose(run.get_xydata(), q)


def test_fig_workspace_and_error_checks_shapes(data):
    times, y, q, u, v, err, regions = data
    fig = plotting.fig_workspace_and_error(regions, y, q, times, err, eps=0.6)
    ax0, ax1 = fig.axes
    np.testing.assert_allclose(ax1.lines[0].get_ydata(), err.max(axis=0))
    with pytest.raises(ValueError, match="err: expected shape"):
        plotting.fig_workspace_and_error(regions, y, q, times, err[:, :-1], eps=0.6)


def test_fig_complexity_marks_capped_runs():
    @dataclass
    class Row:
        dims: int
        approach: str
        finished: bool
        time_s: float
        cap_s: float
        n_facets: int | None

    rows = [Row(1, "direct", True, 0.1, 30, 10), Row(2, "direct", False, 30, 30, None),
            Row(1, "hierarchical", True, 0.01, 60, 4), Row(2, "hierarchical", True, 0.02, 60, 8)]
    fig = plotting.fig_complexity(rows)
    ax0, ax1 = fig.axes
    assert [t.get_text() for t in ax0.texts] == ["> 30 s"]
    assert list(ax0.get_xticks()) == [2, 4]


def test_fig_input_set_tradeoff_and_timing_growth():
    @dataclass
    class Curve:
        eps: np.ndarray
        designed: np.ndarray
        fixed: np.ndarray
        size_name: str = "radius"

    curve = Curve(np.array([0.5, 1.0]), np.array([4.0, 3.0]), np.array([np.nan, 2.5]))
    fig = plotting.fig_input_set_tradeoff({"A": curve}, chosen={"A": (0.5, 3.95)})
    (ax,) = fig.axes
    assert ax.get_ylabel() == "largest $U'$ radius" and len(ax.lines) == 3
    with pytest.raises(ValueError, match="panels"):
        plotting.fig_input_set_tradeoff({}, chosen={})

    @dataclass
    class Growth:
        windows: tuple = (5.0, 10.0)
        reach_seconds: tuple = (0.01, 0.02)
        reach_safe_seconds: tuple = (0.01, 0.015)

    fig = plotting.fig_timing_growth([1, 10], [0.1, 0.2], Growth())
    np.testing.assert_allclose(fig.axes[1].lines[0].get_ydata(), [10.0, 20.0])
    with pytest.raises(ValueError, match="equal 1-D shapes"):
        plotting.fig_timing_growth([1, 10], [0.1], Growth())
