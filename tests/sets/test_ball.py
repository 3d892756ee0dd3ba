"""Balls: exact support function, polygonal inner/outer approximations and their error bounds."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.sets import Approximation, Ball, Polytope, controlled_predecessor


def test_validation():
    with pytest.raises(ValueError, match="radius"):
        Ball([0, 0], -1.0)
    with pytest.raises(ValueError, match="center"):
        Ball([np.nan, 0], 1.0)
    with pytest.raises(ValueError, match="ellipsoid"):
        Ball([0, 0], 1.0).affine_image([[1, 0], [0, 2]])
    with pytest.raises(TypeError, match="approximate"):
        Polytope.box([0, 0], [1, 1]).minkowski_sum(Ball([0, 0], 1.0))


@given(
    st.floats(-5, 5),
    st.floats(-5, 5),
    st.floats(0, 4),
    st.floats(-np.pi, np.pi),
    st.floats(0.1, 3),
)
def test_support_is_attained_on_the_sphere(cx, cy, r, theta, scale):
    B = Ball([cx, cy], r)
    d = scale * np.array([np.cos(theta), np.sin(theta)])
    x_star = B.center + r * d / np.linalg.norm(d)
    assert B.support(d) == pytest.approx(float(d @ x_star))
    X = B.sample(200, 1)
    assert np.all(X @ d <= B.support(d) + 1e-9) and np.all(B.contains(X))


@pytest.mark.parametrize("n", [4, 8, 16, 64, 256])
def test_polygon_bracket_and_hausdorff_bound(n):
    B = Ball([1.0, -2.0], 3.0)
    inner, outer = B.inner_polytope(n), B.outer_polytope(n)
    assert inner.approximation is Approximation.INNER
    assert outer.approximation is Approximation.OUTER
    # inner ⊆ B ⊆ outer
    assert np.all(B.contains(np.asarray(inner.vertices())))
    assert np.all(B.support(outer.A) <= outer.b + 1e-12)
    # the stated Hausdorff distances are the computed ones
    assert B.polytope_error(inner) == pytest.approx(Ball.inner_error(3.0, n), rel=1e-9)
    assert B.polytope_error(outer) == pytest.approx(Ball.outer_error(3.0, n), rel=1e-9)
    # and the areas bracket π r²
    assert inner.volume() < B.volume() < outer.volume()


def test_errors_converge():
    errs = [Ball.outer_error(1.0, n) for n in (8, 16, 32, 64, 128)]
    assert all(a > b for a, b in zip(errs, errs[1:], strict=False)) and errs[-1] < 4e-4
    # O(1/n²): doubling n divides the error by about 4
    assert errs[-2] / errs[-1] == pytest.approx(4.0, rel=0.01)


def test_ball_arithmetic():
    a, b = Ball([1, 0], 2.0), Ball([0, 1], 0.5)
    s = a.minkowski_sum(b)
    assert np.allclose(s.center, [1, 1]) and s.radius == 2.5
    d = a.pontryagin_difference(b)
    assert np.allclose(d.center, [1, -1]) and d.radius == 1.5
    assert b.pontryagin_difference(a).is_empty()
    r = a.affine_image(3 * np.array([[0, -1], [1, 0]]), [1, 1])
    assert np.allclose(r.center, [1, 4]) and r.radius == 6.0


def test_higher_dimensional_approximations_have_computed_errors():
    B = Ball(np.zeros(3), 1.0)
    inner, outer = B.inner_polytope(40), B.outer_polytope(40)
    assert np.all(B.contains(np.asarray(inner.vertices())))
    assert np.all(B.support(outer.A) <= outer.b + 1e-12)
    e_in, e_out = B.polytope_error(inner), B.polytope_error(outer)
    assert 0 < e_in < 1 and 0 < e_out < 2


# ---------------------------------------------------------------------------------------------
# Example 4.1: x⁺ = 3x + u + w, U = B(5.2), W = B(0.2): Pre(B_r) = B_{(r − 0.2 + 5.2)/3}
# ---------------------------------------------------------------------------------------------

A3, I2 = 3 * np.eye(2), np.eye(2)


@pytest.mark.parametrize("r", [0.5, 2.5, 10.0])
def test_example_4_1_closed_form(r):
    pre = controlled_predecessor(Ball([0, 0], r), A3, I2, Ball([0, 0], 5.2), Ball([0, 0], 0.2))
    assert isinstance(pre, Ball) and pre.approximation is Approximation.EXACT
    assert pre.radius == pytest.approx((r - 0.2 + 5.2) / 3, rel=1e-14)
    # W larger than the target: empty
    assert controlled_predecessor(
        Ball([0, 0], 0.1), A3, I2, Ball([0, 0], 5.2), Ball([0, 0], 0.2)
    ).is_empty()


@pytest.mark.parametrize("n", [8, 32, 128])
@pytest.mark.parametrize("r", [1.0, 10.0])
def test_example_4_1_polygons_bracket_the_ball(n, r):
    true_r = (r - 0.2 + 5.2) / 3
    c = np.cos(np.pi / n)
    T, U, W = Ball([0, 0], r), Ball([0, 0], 5.2), Ball([0, 0], 0.2)
    inner = controlled_predecessor(
        T.inner_polytope(n), A3, I2, U.inner_polytope(n), W.outer_polytope(n)
    )
    outer = controlled_predecessor(
        T.outer_polytope(n), A3, I2, U.outer_polytope(n), W.inner_polytope(n)
    )
    assert inner.approximation is Approximation.INNER
    assert outer.approximation is Approximation.OUTER
    # inner ⊆ B_true ⊆ outer
    assert np.max(np.linalg.norm(np.asarray(inner.vertices()), axis=1)) <= true_r + 1e-9
    assert np.min(outer.remove_redundancy().b) >= true_r - 1e-9
    # within the stated bounds: inner ⊇ B_{r_lo}, outer ⊆ B_{r_hi}
    r_lo = (r * c - 0.2 / c + 5.2 * c) / 3
    r_hi = (r / c - 0.2 * c + 5.2 / c) / 3
    assert np.min(inner.remove_redundancy().b) >= r_lo - 1e-9
    assert np.max(np.linalg.norm(np.asarray(outer.vertices()), axis=1)) <= r_hi + 1e-9
    bound = (Ball.inner_error(r, n) + Ball.inner_error(5.2, n) + Ball.outer_error(0.2, n)) / 3
    assert true_r - r_lo == pytest.approx(bound, rel=1e-9)


def test_example_4_1_ball_inputs_are_handled_soundly():
    # balls for U and W inside the polytope algorithm: U inscribed (INNER), W exact via support
    pre = controlled_predecessor(
        Ball([0, 0], 1.0).inner_polytope(64), A3, I2, Ball([0, 0], 5.2), Ball([0, 0], 0.2)
    )
    assert pre.approximation is Approximation.INNER
    assert np.max(np.linalg.norm(np.asarray(pre.vertices()), axis=1)) <= 2.0 + 1e-9
