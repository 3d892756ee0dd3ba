"""Example 4.1: exact ball recursion vs the general tTLT, and vs the paper's numbers."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.examples import (
    always_ball_tube,
    ball_predecessor_radius,
    example41,
    example41_exact,
)
from hierstl.sets import Ball
from hierstl.ttlt import construct_concrete

FACETS = 64


def test_exact_radii_and_paper_values():
    ex = example41_exact()
    # independent float recursion (no Fractions) for r_0
    r = 10.0
    for s in range(9, -1, -1):
        r = (r - 0.2 + 5.2) / 3
        r = min(10.0, r) if s >= 5 else r
    assert float(ex.direct_radius) == pytest.approx(r, rel=1e-14)
    assert ex.direct_radius == Fraction(49210, 19683)
    assert ex.abstract_radius == Fraction(1166293, 590490)
    # the paper's values are our tubes two resp. one step before the window's end
    assert ex.paper_steps() == (8, 9)
    # with exact sets the hierarchical initial set is *smaller* than S^Σ_φ (paper: larger)
    assert not ex.hierarchical_larger
    assert ex.hierarchical_radius < ex.direct_radius
    assert "hierarchical larger: False" in ex.report()


@given(st.fractions(0, 20), st.fractions(0, 5), st.fractions(0, 1))
def test_ball_predecessor_closed_form(r, u, w):
    if r < w:  # the target shrinks to nothing: both branches are properties of the recursion
        with pytest.raises(ValueError, match="empty"):
            ball_predecessor_radius(r, 3, u, w)
    else:
        _check_predecessor_radius(r, u, w)


def _check_predecessor_radius(r, u, w):
    rp = ball_predecessor_radius(r, 3, u, w)
    # every point of B_{rp} has an input: u* = -(3x) clipped brings 3x + u* into B_{r - w}
    x = np.array([float(rp), 0.0])
    target = 3 * x
    step = min(float(u), np.linalg.norm(target))
    nxt = target - step * target / max(np.linalg.norm(target), 1e-300)
    assert np.linalg.norm(nxt) <= float(r - w) + 1e-9


def _bound_tube(tube, e_y, e_u, a=5, b=10):
    """Inner-approximation bound of the polygonal tree: e_b = e_Y, e_s = (e_{s+1}+e_U)/3,
    e_s ≤ max(e_Y, ·) inside the window."""
    e = [0.0] * (b + 1)
    e[b] = e_y
    for s in range(b - 1, -1, -1):
        pre = (e[s + 1] + e_u) / 3
        e[s] = max(e_y, pre) if s >= a else pre
    return e


@pytest.mark.parametrize("system", ["abstract", "concrete"])
def test_general_tree_agrees_with_closed_form(system):
    sc = example41()
    ex = example41_exact()
    if system == "abstract":
        tree = sc.initialize(ball_facets=FACETS)
        exact, R, ubar = ex.abstract, 9.5, 3.95
    else:
        tree = construct_concrete(sc.concrete, sc.formula, ball_facets=FACETS)
        exact, R, ubar = ex.concrete, 10.0, 5.2
    bound = _bound_tube(exact, Ball.inner_error(R, FACETS), Ball.inner_error(ubar, FACETS))
    for s in range(11):
        S = tree.root.at(s)
        assert len(S.pieces) == 1
        P = S.pieces[0]
        r_in = float(np.min(np.asarray(P.b)))  # unit rows, centred: inscribed radius
        r_out = float(np.max(np.linalg.norm(P.vertices(), axis=1)))
        r = float(exact.radii[s])
        assert r_out <= r + 1e-9          # sound: inside the exact ball
        assert r_in >= r - bound[s] - 1e-9  # and within the stated bound of it
    assert tree.approximation.is_inner


def test_always_ball_tube_argument_errors():
    with pytest.raises(ValueError, match="window"):
        always_ball_tube(10, (5, 3), 3, 1)
    with pytest.raises(TypeError, match="expected a number"):
        always_ball_tube("ten", (0, 1), 3, 1)


def test_example41_closed_loop_runs():
    sc = example41()
    res = sc.run(n_runs=20, seed=1)
    assert res.all_satisfied and res.precision_kept and res.inputs_admissible
