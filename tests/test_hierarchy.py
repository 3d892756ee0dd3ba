"""Algorithms 1–2 and the closed loop on Section V (our layout) and its error paths.

The vectorized closed-loop report is checked against direct oracles: ``event_times`` against a
per-realization scan written from its definition, its membership against a per-point test.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hierstl.errors import NotSatisfiableError
from hierstl.examples import section5
from hierstl.hierarchy import (
    HierarchicalController,
    closed_loop,
    event_times,
    hierarchical_initial_set,
    hierarchical_step,
    initialize,
)
from hierstl.sets import Approximation, Ball, Polytope, PolytopeUnion
from hierstl.sets.queries import set_contains


@pytest.fixture(scope="module")
def scen():
    return section5()


@pytest.fixture(scope="module")
def ctrl(scen):
    return scen.controller()


@pytest.mark.parametrize("kind", ["uniform", "extreme"])
def test_section5_all_realizations_satisfy(scen, ctrl, kind):
    res = scen.run(n_runs=100, disturbances=kind, seed=11, controller=ctrl)
    c = res.concrete
    assert c.n_runs == 100 and c.y.shape == (100, 161, 2)
    assert res.abstract.rho_eps >= -1e-9          # ρ^{φ^ε}(q) ≥ 0 up to the online tolerance
    assert res.abstract.v_in_V
    assert np.all(c.rho >= 0), c.rho.min()         # every y satisfies φ
    assert np.all(c.max_error <= scen.eps)         # ‖y_k − q_k‖ ≤ 0.6 ∀k
    assert np.all(c.u_in_U)                        # u_k ∈ U ∀k
    assert res.all_satisfied and res.precision_kept and res.inputs_admissible
    # the robustness really is recomputed from y: perturbing y changes it
    assert not np.allclose(c.rho, c.rho[0])
    # the abstract state lies in the active tube at every step
    z = res.abstract.z
    assert all(bool(S is None or S.contains(z[k])) for k, S in enumerate(res.abstract.tube_sets))


def test_extreme_disturbances_are_vertices_of_W(scen, ctrl):
    res = scen.run(n_runs=5, disturbances="extreme", seed=2, controller=ctrl)
    assert np.allclose(np.abs(res.concrete.w), 0.2)


def test_event_times_match_the_fig2_layout(scen, ctrl):
    res = scen.run(n_runs=100, seed=4, controller=ctrl)
    e1, e2 = res.concrete.enter["S1"], res.concrete.enter["S2"]
    l1 = res.concrete.leave["S1"]
    assert np.all((29.0 <= e1) & (e1 <= 31.0))
    assert np.all(l1 - e1 >= 5.0)
    assert np.all((66.0 <= e2) & (e2 <= 69.0))


def test_algorithm2_step_agrees_with_closed_loop(scen, ctrl):
    w = np.zeros((3, scen.n_steps, 2))
    w[1] = 0.2
    w[2, :, 0] = -0.2
    res = closed_loop(ctrl, scen.z0, scen.n_steps, disturbances=w, eps=scen.eps,
                      formula=scen.formula)
    x = np.broadcast_to(scen.z0, (3, 2)).copy()
    z = scen.z0.copy()
    pr = ctrl.synthesizer.initial_progress(z)
    for k in range(20):
        st = hierarchical_step(ctrl, x, z, k, pr, w[:, k])
        assert np.allclose(st.v, res.abstract.v[k])
        assert np.allclose(st.u, res.concrete.u[:, k])
        x, z, pr = st.x_next, st.z_next, st.progress
        assert np.allclose(x, res.concrete.x[:, k + 1])


def test_errors(scen, ctrl):
    with pytest.raises(NotSatisfiableError):
        closed_loop(ctrl, [10.0, 6.0], 10, eps=scen.eps, formula=scen.formula)  # in O
    w = np.zeros((2, 10, 2))
    w[1, 7] = [0.5, 0.0]
    with pytest.raises(ValueError, match="run 1, step 7"):
        closed_loop(ctrl, scen.z0, 10, disturbances=w, eps=scen.eps, formula=scen.formula)
    res = closed_loop(ctrl, scen.z0, 10, disturbances=w, eps=scen.eps, formula=scen.formula,
                      check_disturbances="flag")
    assert res.concrete.w_in_W.tolist() == [True, False]
    assert res.concrete.first_w_violation.tolist() == [-1, 7]
    assert "guarantee void" in res.summary()
    with pytest.raises(ValueError, match="not in X0 for run 0"):
        closed_loop(ctrl, scen.z0, 10, x0=scen.z0 + 0.7, n_runs=1, eps=scen.eps,
                    formula=scen.formula)
    with pytest.raises(ValueError, match="initialize: argument eps: expected a positive precision"):
        initialize(scen.abstract, scen.formula, 0.0)


def test_controller_refuses_concrete_tree(scen):
    from hierstl.ttlt import construct_concrete

    tree = construct_concrete(scen.concrete, scen.formula)
    with pytest.raises(ValueError, match="abstract"):
        HierarchicalController(tree, scen.concrete, scen.abstract, scen.interface)


def test_hierarchical_initial_set(scen, ctrl):
    H = hierarchical_initial_set(ctrl.tree, scen.eps, ball_facets=32)
    assert H.approximation is Approximation.INNER
    S = ctrl.tree.satisfiable_set()
    rng = np.random.default_rng(0)
    pts = rng.uniform([0, 0], [20, 12], (400, 2))
    inH = np.asarray(H.contains(pts))
    # every point of H is within ε of the abstract satisfiable set
    d = np.array([min(np.linalg.norm(p.closest_point(x[None])[0] - x) for p in S.pieces)
                  for x in pts[inH]])
    assert np.all(d <= scen.eps + 1e-9)


def test_event_times_visits():
    S = Polytope.box([0, 0], [1, 1])
    y = np.full((2, 8, 2), 5.0)
    y[0, 2] = 0.5          # short visit
    y[0, 4:7] = 0.5        # longest visit 4..6, leaves at 7
    y[1, 3:] = 0.5         # ends inside
    e, lv = event_times(y, np.arange(8) * 0.5, {"S": S})
    assert e["S"].tolist() == [1.0, 1.5]
    assert lv["S"][0] == 3.5 and np.isnan(lv["S"][1])


# ---- the report: event times and membership against oracles -----------------------------------

BOX = Polytope.box([0, 0], [1, 1])


def _scan(row: list[bool], times: np.ndarray) -> tuple[float, float]:
    """enter/leave of one trace, from the definition (maximal runs, first longest)."""
    runs, k, T = [], 0, len(row)
    while k < T:
        if row[k]:
            j = k
            while j < T and row[j]:
                j += 1
            runs.append((k, j))
            k = j
        else:
            k += 1
    if not runs:
        return np.nan, np.nan
    best = max(runs, key=lambda r: (r[1] - r[0], -r[0]))
    return float(times[runs[0][0]]), (float(times[best[1]]) if best[1] < T else np.nan)


@given(hnp.arrays(bool, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=12)))
def test_event_times_match_the_definition(inside):
    B, T = inside.shape
    y = np.where(inside[..., None], 0.5, 3.0) * np.ones((B, T, 2))
    times = 0.5 * np.arange(T) + 1.0
    enter, leave = event_times(y, times, {"S": BOX})
    for r in range(B):
        e, lv = _scan(inside[r].tolist(), times)
        assert np.array_equal([enter["S"][r], leave["S"][r]], [e, lv], equal_nan=True), r


def test_event_times_without_regions_or_visits():
    y = np.full((3, 5, 2), 7.0)
    enter, leave = event_times(y, np.arange(5.0), {"S": BOX})
    assert np.isnan(enter["S"]).all() and np.isnan(leave["S"]).all()
    assert event_times(y, np.arange(5.0), {}) == ({}, {})


def test_event_times_bad_shapes_are_named():
    with pytest.raises(ValueError, match="y must have shape"):
        event_times(np.zeros((4, 2)), np.arange(4.0), {"S": BOX})
    with pytest.raises(ValueError, match="times must have shape"):
        event_times(np.zeros((1, 4, 2)), np.arange(3.0), {"S": BOX})
    with pytest.raises(ValueError, match="expected shape"):
        event_times(np.zeros((1, 4, 3)), np.arange(4.0), {"S": BOX})


SETS = {
    "box": BOX,
    "triangle": Polytope.from_vertices([[0, 0], [2, 0], [0, 1.5]]),
    "ball": Ball([0.5, 0.2], 0.7),
    "union": PolytopeUnion((Polytope.box([0, 0], [0.5, 0.5]),
                            Polytope.box([0.4, 0.4], [1.2, 1.0])), 2),
}


def _contains_oracle(S, p, tol):
    """Membership of one point from the definition: Euclidean facet violation / distance ≤ tol."""
    pieces = S.pieces if isinstance(S, PolytopeUnion) else (S,)
    for q in pieces:
        if isinstance(q, Ball):
            d = np.sqrt(sum((pi - ci) ** 2 for pi, ci in zip(p, q.center.tolist(), strict=True)))
            if d <= q.radius + tol:
                return True
        elif all(sum(a * pi for a, pi in zip(row, p, strict=True)) <= bi + tol
                 for row, bi in zip(q.A.tolist(), q.b.tolist(), strict=True)):
            return True
    return False


@given(st.sampled_from(sorted(SETS)), st.sampled_from([0.0, 1e-9, 0.05]),
       hnp.arrays(float, st.tuples(st.integers(1, 30), st.just(2)),
                  elements=st.floats(-1.0, 2.0, allow_nan=False)))
def test_report_membership_matches_the_definition(name, tol, pts):
    """The report's membership (set_contains with a numeric tol, columnwise) per point."""
    S = SETS[name]
    got = np.asarray(set_contains(S, pts, tol))
    # points within rounding of a facet are decided either way: compare off the boundary
    near = np.asarray(set_contains(S, pts, tol + 1e-12)) != np.asarray(
        set_contains(S, pts, max(tol - 1e-12, 0.0)))
    want = np.array([_contains_oracle(S, p.tolist(), tol) for p in pts])
    assert got.shape == want.shape
    assert np.array_equal(got[~near], want[~near])


def test_report_membership_keeps_leading_shape():
    pts = np.random.default_rng(0).uniform(-1, 2, (3, 4, 2))
    got = set_contains(BOX, pts, 0.0)
    assert got.shape == (3, 4)
    assert np.array_equal(got, np.asarray(set_contains(BOX, pts.reshape(-1, 2), 0.0)).reshape(3, 4))


def test_closed_loop_result_renders_as_an_html_table(scen, ctrl):
    res = scen.run(n_runs=5, disturbances="uniform", seed=2, controller=ctrl)
    markup = res._repr_html_()
    assert markup.count("<table") == 1 and markup.count("<tr>") == markup.count("</tr>")
    assert f"{float(res.concrete.max_error.max()):.6g}" in markup
    assert f"{res.abstract.rho_eps:.6g}" in markup
    for name in res.concrete.enter:
        assert f"region {name}: enter / leave (s)" in markup
