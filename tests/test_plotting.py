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
    legend = fig.axes[0].get_legend()
    assert any(t.get_text() == "window of F[0,35] G[0,5] S1" for t in legend.get_texts())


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
    assert "S_phi: r = 3.333333 here, r = 3.3 in the paper" in texts
    # the zoom writes each radius as the legend does
    assert {t.get_text() for t in _zoom.texts} >= {"3.333333", "4.5"}


def test_example41_circles_close_in_radius_both_show():
    # Example 4.1: the direct set (r = 2.500127) and the hierarchical one (r = 2.475127) are
    # 0.6 px apart at the book's size; the one drawn last hid the other
    import io

    from matplotlib.colors import to_rgb
    from matplotlib.image import imread

    fig = plotting.fig_example41({"direct": 2.500127, "abstract": 1.975127,
                                  "hierarchical": 2.475127})
    fig.axes[1].set_visible(False)  # the zoom shows both colours anyway
    for legend in fig.legends:
        legend.set_visible(False)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    buffer.seek(0)
    image = imread(buffer)[..., :3]

    def pixels(colour):
        return int((np.abs(image - np.asarray(to_rgb(colour))).max(axis=2) < 0.1).sum())

    blue, green = pixels("#1f77b4"), pixels("#2ca02c")  # direct, hierarchical
    assert blue > green > 0, (blue, green)  # the direct set shows as a band around the other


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
    message = r"y: non-finite value \(NaN or infinite\) at index \(3, 5, 1\)"
    with pytest.raises(ValueError, match=message):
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


# --------------------------------------------------------------------------------------------
# figures a reader can read (issue 20): width, fonts at the shown size, mathtext, runs above
# the nominal path, unions as one set, zoom insets on small sets
# --------------------------------------------------------------------------------------------


def _square(lo, side):
    lo = np.asarray(lo, float)
    return FakePolytope(lo + side * np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float))


#: a union of two overlapping squares: stacked translucent fills would show a darker overlap
OVERLAPPING = FakeUnion((_square([0, 0], 4.0), _square([2, 2], 4.0)))


@dataclass(frozen=True)
class FakeSetTube:
    label: str
    region: object

    def at(self, k, activation=None):
        return self.region


def _figures(data):
    """One figure of every builder of hierstl.plotting, from synthetic data."""
    times, y, q, u, v, err, regions = data
    box = ([-3.5, -3.5], [3.5, 3.5])

    class Part:
        def robustness(self, path, t):
            out = -np.linalg.norm(path, axis=1)
            out[-3:] = -np.inf
            return out

    @dataclass
    class Curve:
        eps: tuple = (0.5, 1.0)
        designed: tuple = (4.0, 3.0)
        fixed: tuple = (3.5, 2.5)
        size_name: str = "radius"

    @dataclass
    class Growth:
        windows: tuple = (5.0, 10.0)
        reach_seconds: tuple = (0.01, 0.02)
        reach_safe_seconds: tuple = (0.01, 0.015)

    @dataclass
    class Row:
        dims: int
        approach: str
        finished: bool
        time_s: float
        cap_s: float = 10.0
        n_facets: int | None = 10

    tube = FakeSetTube("F[0,5] (S1 >= 0.6)", OVERLAPPING)
    return {
        "fig1": plotting.fig1_workspace(regions, y, q, eps=0.5),
        "fig2": plotting.fig2_components(times, y, q, {"F[0,5] S1": (0.0, 4.0)},
                                         bands={"S1": ([3, 3], [4, 4])},
                                         events={"entering": [1.0, 1.5]}),
        "fig3": plotting.fig3_error(times, err, 0.6, bound=0.4),
        "fig4": plotting.fig4_inputs(times, u, v, box, ([-2.2, -2.2], [2.2, 2.2])),
        "example41": plotting.fig_example41(
            {r"$\mathbb{S}^{\Sigma}_{\varphi}$": 2.500127, r"$\mathbb{S}^{\Sigma'}$": 1.975127},
            {r"$\mathbb{S}^{\Sigma}_{\varphi}$": 10 / 3}),
        "path robustness": plotting.fig_path_robustness(regions, q, times, {"F[0,5] S1": Part()}),
        "initial sets": plotting.fig_initial_sets(regions, {"direct": OVERLAPPING,
                                                            "hierarchical": _square([1, 1], 2)}),
        "tradeoff": plotting.fig_input_set_tradeoff({"A": Curve(), "B": Curve()},
                                                    chosen={"A": (0.5, 3.95)}),
        "tube steps": plotting.fig_tube_steps(regions, [(tube, [0, 1, 2, 3], "orange"),
                                                        (tube, [4, 5], "purple")]),
        "timing": plotting.fig_timing_growth([1, 10], [0.1, 0.2], Growth()),
        "plans": plotting.fig_plans(regions, {"a": q, "b": q[::-1] + 1.0}, start=q[0],
                                    title="plans"),
        "workspace and error": plotting.fig_workspace_and_error(regions, y, q, times, err, 0.6),
        "complexity": plotting.fig_complexity([Row(1, "direct", True, 0.1),
                                               Row(2, "direct", False, 10.0),
                                               Row(1, "hierarchical", True, 0.05)]),
        "branch roots": plotting.fig_branch_roots(regions, {"one": tube, "two": tube,
                                                            "union": tube}, runs={"q": q}),
        "set panels": plotting.fig_set_panels(regions, {"a": {"big": OVERLAPPING},
                                                        "b": {"big": OVERLAPPING,
                                                              "small": _square([3, 3], 0.1)}}),
    }


def test_every_figure_is_readable_at_the_size_the_book_shows_it(data):
    # at most the column width (or its text is scaled down), every text >= 9 pt at that size,
    # and no TeX-like fragment outside $…$
    for name, fig in _figures(data).items():
        assert plotting.readability_problems(fig) == [], name


def test_readability_problems_finds_small_text_wide_figures_and_raw_tex():
    fig = plotting.new_figure((4.0, 3.0))
    ax = fig.add_subplot()
    ax.set_title("small", fontsize=7)
    ax.set_xlabel(r"$\mathbb{S}^{\Sigma}_{\varphi}$ typeset")
    ax.set_ylabel("S^Σ_φ (raw)")
    problems = plotting.readability_problems(fig)
    assert any(p.startswith("'small': 7.3 pt") for p in problems)
    assert "'S^Σ_φ (raw)': TeX-like fragment outside $…$" in problems
    assert not any("typeset" in p for p in problems)
    wide = plotting.new_figure((14.0, 3.0))
    wide.add_subplot().set_title("10 pt, but the figure is scaled to half", fontsize=10)
    sizes = {t.text: t.points for t in plotting.shown_texts(wide)}
    assert sizes["10 pt, but the figure is scaled to half"] < 5.5
    assert plotting.readability_problems(plotting.new_figure((3, 2))) == []


def _door_puzzle_regions():
    from hierstl.sets import Polytope

    boxes = {"X": ((0, 0), (20, 12)), "Goal": ((16, 1), (18, 3)),
             "D1": ((12.5, 0), (13.5, 4)), "D2": ((14.5, 0), (15.5, 4))}
    return {k: Polytope.box(lo, hi) for k, (lo, hi) in boxes.items()}


def test_readability_problems_finds_labels_that_hide_each_other():
    fig = plotting.new_figure((3.0, 2.0))
    ax = fig.add_subplot()
    ax.set_xlim(0, 20)
    ax.set_ylim(0, 12)
    ax.annotate("D1", (13, 2), ha="center", va="center", fontsize=10)
    ax.annotate("D2", (14, 2), ha="center", va="center", fontsize=10)
    ax.annotate("far", (3, 10), ha="center", va="center", fontsize=10)
    ax.set(xlabel="$x$", ylabel="$y$")
    assert plotting.readability_problems(fig) == ["'D1' and 'D2': labels overlap"]


def test_workspace_labels_of_close_regions_do_not_overlap():
    # the DoorPuzzle layout: two thin doors 2 apart next to the goal; at the centres their
    # labels overlapped (D2 with D1 and with Goal)
    fig = plotting.new_figure((2.6, 1.6))
    ax = fig.add_subplot()
    plotting.plot_workspace(ax, _door_puzzle_regions())
    ax.set_xlim(0, 20)
    ax.set_ylim(0, 12)
    assert [p for p in plotting.readability_problems(fig) if "overlap" in p] == []
    texts = {t.get_text(): t for t in ax.texts}
    assert set(texts) == {"Goal", "D1", "D2"}
    assert texts["D2"].xyann != (0.0, 0.0)  # moved off its door's centre


def test_the_nominal_path_is_drawn_over_the_disturbed_runs(data):
    # q under a translucent layer of runs showed mauve where its legend showed red
    times, y, q, u, v, err, regions = data
    figs = _figures(data)
    for name in ("fig1", "workspace and error", "fig2", "fig4"):
        checked = 0
        for ax in figs[name].axes:
            runs = [c for c in _collections(ax) if len(c.get_segments()) == B]
            nominal = [line for line in ax.lines if line.get_color() == plotting.ABSTRACT_COLOR
                       and len(line.get_xydata()) > 2]
            if runs and nominal:
                checked += 1
                assert max(c.get_zorder() for c in runs) < min(n.get_zorder() for n in nominal)
        assert checked >= 1, name
        assert not [p for p in plotting.readability_problems(figs[name]) if "shows as" in p]


def _set_patches(ax, region):
    """The patches drawn for the pieces of ``region`` (same vertices)."""
    pieces = [plotting.base.convex_order(p.vertices()) for p in region.pieces]
    out = []
    for patch in ax.patches:
        xy = patch.get_xy()[:-1]
        if any(xy.shape == p.shape and np.allclose(xy, p) for p in pieces):
            out.append(patch)
    return out


def _outline_length(ax):
    return sum(float(np.linalg.norm(s[1] - s[0])) for c in _collections(ax)
               for s in c.get_segments() if len(s) == 2)


def test_union_pieces_are_one_merged_fill_with_the_outline_of_the_union(data):
    figs = _figures(data)
    # the initial-sets figure also outlines its second set, a square of side 2
    axes = {figs["initial sets"].axes[0]: 24.0 + 8.0, figs["branch roots"].axes[0]: 24.0,
            figs["tube steps"].axes[0]: 24.0, figs["set panels"].axes[0]: 24.0}
    for ax, perimeter in axes.items():
        patches = _set_patches(ax, OVERLAPPING)
        filled = [p for p in patches if p.get_fill() and p.get_facecolor()[3] > 0]
        assert filled, ax.get_title()
        # opaque pieces of one colour: the overlap does not show darker (no stacked alphas)
        assert all(p.get_facecolor()[3] == 1.0 and p.get_alpha() in (None, 1.0)
                   for p in filled), ax.get_title()
        # the union's outline (perimeter 4·4·2 − 2·2 overlap sides = 24), no inner edges
        assert _outline_length(ax) == pytest.approx(perimeter, abs=1e-5), ax.get_title()


def test_union_boundary_leaves_out_shared_and_inner_edges():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)

    def length(outlines):
        return sum(np.linalg.norm(s[1] - s[0]) for s in plotting.union_boundary(outlines))

    assert length([sq]) == pytest.approx(4.0)
    assert length([sq, sq + [1, 0]]) == pytest.approx(6.0)  # touching: the shared edge goes
    assert length([sq, sq + [3, 0]]) == pytest.approx(8.0)  # apart: both perimeters
    assert length([sq * 3, sq + [1, 1]]) == pytest.approx(12.0)  # nested: the outer one
    assert length([sq[::-1], (sq + [0.5, 0.5])]) == pytest.approx(6.0, abs=1e-6)  # clockwise


def test_small_sets_get_a_zoom_inset_and_large_ones_do_not(data):
    regions = {"X": _square([0, 0], 20.0)}
    tiny = FakeSetTube("F[0,5] S1", _square([17, 2], 0.3))
    large = FakeSetTube("F[0,5] S1", _square([2, 2], 10.0))
    fig = plotting.fig_tube_steps(regions, [(tiny, [0], "orange"), (large, [0], "purple")])
    small_ax, large_ax = fig.axes
    (inset,) = small_ax.child_axes
    assert not large_ax.child_axes
    (x0, x1), (y0, y1) = inset.get_xlim(), inset.get_ylim()
    assert x0 <= 17 and x1 >= 17.3 and y0 <= 2 and y1 >= 2.3  # the set is in the inset
    assert x1 - x0 < 0.2 * 20  # and large in it
    assert _set_patches(inset, FakeUnion((tiny.region,)))


def test_fig_path_robustness_legend_says_which_part_goes_infinite(data):
    times, y, q, u, v, err, regions = data

    class Reach:
        def robustness(self, path, t):
            out = np.full(len(t), -1.0)
            out[-4:] = -np.inf
            return out

    class Finite:
        def robustness(self, path, t):
            return np.full(len(t), -9.3)

    fig = plotting.fig_path_robustness(regions, q, times, {"F[50,75] S2": Reach(),
                                                           "F[0,35] G[0,5] S1": Finite()})
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts == [f"F[50,75] S2; −∞ from {times[-4]:g} s (▼)", "F[0,35] G[0,5] S1"]
    ax1 = fig.axes[1]
    markers = [line for line in ax1.lines if line.get_marker() == "v"]
    assert len(markers) == 1 and len(markers[0].get_xdata()) == 4


def test_example41_legend_calls_only_the_computed_circles_exact():
    fig = plotting.fig_example41({"A": 2.5, "B": 1.9}, {"A": 10 / 3})
    legend = fig.legends[0]
    entries = dict(zip([t.get_text() for t in legend.get_texts()],
                       [h.get_linestyle() for h in legend.legend_handles], strict=True))
    assert entries["dashed: stated in the paper"] == "--"
    assert entries["solid: computed here (exact)"] == "-"
    assert [text for text in entries if "exact" in text] == ["solid: computed here (exact)"]


# --------------------------------------------------------------------------------------------
# what hides data or misleads (readability.layout_problems), each on the figure it was seen in
# --------------------------------------------------------------------------------------------


def _section5_layout():
    from hierstl.sets import Polytope

    boxes = {"X": ((0, 0), (20, 12)), "O": ((8, 4), (12, 8)), "S1": ((16.75, 1.25), (18.25, 2.75)),
             "S2": ((6.5, 9), (8.5, 11))}
    return {k: Polytope.box(lo, hi) for k, (lo, hi) in boxes.items()}


def test_zoom_insets_do_not_cover_the_workspace():
    # Section V at the deadline: the tube is the small tightened S1 (lower right); the inset
    # went to the opposite corner, over S2 and the obstacle
    from hierstl.sets import Polytope

    regions = _section5_layout()
    small = FakeSetTube("F[0,35] (S1 >= 0.6)", Polytope.box((17.35, 1.85), (17.65, 2.15)))
    fig = plotting.fig_tube_steps(regions, [(small, [0, 1], "orange")])
    assert all(ax.child_axes for ax in fig.axes if ax.get_visible())
    problems = plotting.readability_problems(fig)
    assert not [p for p in problems if "inset" in p], problems
    assert not [p for p in problems if "axis label" in p], problems


def test_layout_problems_finds_an_inset_over_lines():
    fig = plotting.new_figure((4.0, 3.0))
    ax = fig.add_subplot(xlabel="$x$", ylabel="$y$")
    ax.plot([0, 10], [0, 10], color="k")
    ax.inset_axes([0.3, 0.3, 0.4, 0.4])
    assert [p for p in plotting.layout_problems(fig) if "zoom inset" in p]


def test_region_labels_do_not_hide_the_tightened_regions(data):
    # Fig. 1 with the regions of phi^eps: "S1" at the centre of S1 hid the dashed S1^eps
    regions = _section5_layout()
    times, y, q, *_ = data
    path = np.linspace([2, 2], [17.5, 2], T)
    fig = plotting.fig1_workspace(regions, path + 0.05 * (y - q), path,
                                  tightened=plotting.tightened_regions(regions, 0.6))
    assert not [p for p in plotting.readability_problems(fig) if "label" in p]


def test_layout_problems_finds_a_label_on_a_path_and_a_legend_on_a_point():
    fig = plotting.new_figure((4.0, 3.0))
    ax = fig.add_subplot(xlabel="$x$", ylabel="$y$")
    ax.plot([0, 10], [5, 5], color="k")
    ax.plot([9.5], [9.5], "o", color="k", label="point")
    ax.text(5, 5, "on the path", ha="center", va="center")
    ax.text(2, 8, "free", ha="center", va="center")
    ax.set(xlim=(0, 10), ylim=(0, 10))
    ax.legend(loc="upper right")
    problems = plotting.layout_problems(fig)
    assert any(p.startswith("label 'on the path'") for p in problems), problems
    assert not any("'free'" in p for p in problems)
    assert any(p.startswith("legend of") for p in problems), problems


def test_layout_problems_finds_a_line_drawn_over_by_others():
    fig = plotting.new_figure((4.0, 3.0))
    ax = fig.add_subplot(xlabel="$x$", ylabel="$y$")
    x = np.linspace(0, 1, 50)
    ax.plot(x, x, color=plotting.ABSTRACT_COLOR, linewidth=2.4, zorder=2, label="q")
    ax.plot(x, x, color=plotting.CONCRETE_COLOR, linewidth=6, alpha=0.6, zorder=3)
    problems = plotting.layout_problems(fig)
    assert len(problems) == 1 and problems[0].startswith("line 'q' shows as #")


def test_layout_problems_finds_identifiers_as_labels_and_unlabelled_axes():
    fig = plotting.new_figure((4.0, 3.0))
    ax = fig.add_subplot()
    ax.bar(["reach_avoid", "narrow passage"], [1, 2])
    ax.set_ylabel("total_seconds (s)")
    problems = plotting.layout_problems(fig)
    assert "'total_seconds (s)': identifier 'total_seconds' as a label (write words)" in problems
    assert "'reach_avoid': identifier 'reach_avoid' as a label (write words)" in problems
    assert "numbered x axes without an axis label" in problems
    assert not any("narrow passage" in p or "numbered y" in p for p in problems)
    math = plotting.new_figure((3.0, 2.0)).add_subplot(xlabel=r"$y_{1,k}$", ylabel="$q_2$")
    assert plotting.layout_problems(math.figure) == []


def test_duration_text_fits_a_small_cell():
    # the stlpy map wrote 1.7e+02 and 0.0078 (ms) in cells a quarter of a panel wide
    cases = {7.8e-6: "7.8 µs", 8.6e-5: "86 µs", 0.0028: "2.8 ms", 0.17: "170 ms", 2.5: "2.5 s"}
    assert {s: plotting.duration_text(s, sep=" ") for s in cases} == cases
    assert plotting.duration_text(0.17) == "170\nms"
    with pytest.raises(ValueError, match="seconds: expected a finite duration"):
        plotting.duration_text(-1.0)


def test_a_backdrop_path_under_the_runs_is_not_reported(data):
    # a wide grey reference under the runs is drawn so on purpose (stlpy's chapter)
    times, y, q, *_ = data
    fig = plotting.new_figure((4.0, 3.0))
    ax = fig.add_subplot(xlabel="$x$", ylabel="$y$")
    runs, path = plotting.plot_runs(ax, y, q, q_color="0.6", q_width=3.0, q_on_top=False)
    assert path.get_zorder() < runs.get_zorder()
    assert not [p for p in plotting.layout_problems(fig) if "shows as" in p]
