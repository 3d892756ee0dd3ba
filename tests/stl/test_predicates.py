"""Predicate functions: values, Lipschitz constants, region geometry (polytope as oracle)."""

from __future__ import annotations

import numpy as np
import polytope
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hierstl.stl import (
    AffineFunction,
    Atom,
    CallableFunction,
    NormBallFunction,
    RegionFunction,
)

from .strategies import box

points = hnp.arrays(float, (50, 2), elements=st.floats(-20, 20))


@st.composite
def polytopes(draw):
    """Random bounded polytopes: a box intersected with random halfspaces."""
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    m = int(rng.integers(0, 5))
    A = np.vstack([np.eye(2), -np.eye(2), rng.normal(size=(m, 2)) * rng.uniform(0.1, 10)])
    b = np.concatenate(
        [rng.uniform(1, 6, 4), rng.uniform(0.5, 5, m) * np.linalg.norm(A[4:], axis=1)]
    )
    return A, b


@given(polytopes(), points)
def test_region_membership_matches_polytope_library(Ab, y):
    A, b = Ab
    g = RegionFunction(A, b)(y)
    p = polytope.Polytope(A, b)
    inside = np.array([p.contains(pt[:, None], abs_tol=0)[0] for pt in y])
    clear = np.abs(g) > 1e-9
    np.testing.assert_array_equal((g >= 0)[clear], inside[clear])


@given(polytopes())
def test_region_maximum_is_chebyshev_radius(Ab):
    A, b = Ab
    p = polytope.Polytope(A, b)
    r, center = polytope.cheby_ball(p)
    g = RegionFunction(A, b)
    assert g(np.asarray(center).reshape(1, 2))[0] == pytest.approx(r, abs=1e-7)
    samples = np.random.default_rng(0).uniform(-8, 8, size=(2000, 2))
    assert g(samples).max() <= r + 1e-9


@given(points)
def test_box_region_inside_is_distance_to_complement(y):
    lo, hi = np.array([-1.0, 2.0]), np.array([4.0, 3.0])
    g = box(lo, hi)(y)
    dist_in = np.minimum(y - lo, hi - y).min(axis=1)
    np.testing.assert_allclose(g, dist_in, atol=1e-12)  # also = -max violation outside
    neg = Atom(box(lo, hi), negated=True).robustness(y[:, None, :])[:, 0]
    np.testing.assert_allclose(neg, np.maximum(lo - y, y - hi).max(axis=1), atol=1e-12)


FUNCTIONS = [
    AffineFunction((2.0, -1.0), 3.0),
    AffineFunction((0.5,), -1.0),
    AffineFunction((), 2.0),
    NormBallFunction((1.0, 2.0), 3.0),
    NormBallFunction(None, 10.0),
    box([-1, -1], [11, 11]),
    RegionFunction([[1.0, 2.0], [-3.0, 1.0], [0.0, -1.0]], [2.0, 1.0, 5.0]),
    CallableFunction(lambda y: np.sin(y[..., 0]), lipschitz=1.0),
]


@pytest.mark.parametrize("fn", FUNCTIONS, ids=lambda f: type(f).__name__)
@given(points, points)
def test_lipschitz_constants_hold(fn, y, z):
    gap = np.abs(fn(y) - fn(z))
    assert np.all(gap <= fn.lipschitz * np.linalg.norm(y - z, axis=1) + 1e-9)


def test_lipschitz_constants_are_tight():
    rng = np.random.default_rng(0)
    for fn in FUNCTIONS[:2] + FUNCTIONS[3:7]:
        y = rng.uniform(-5, 5, size=(4000, 2))
        z = y + rng.normal(size=y.shape) * 1e-3
        ratio = np.abs(fn(y) - fn(z)) / np.linalg.norm(y - z, axis=1)
        assert ratio.max() >= 0.9 * fn.lipschitz


def test_values():
    y = np.array([[1.0, 5.0], [0.0, 0.0]])
    np.testing.assert_allclose(AffineFunction((2.0, -1.0), 3.0)(y), [0.0, 3.0])
    np.testing.assert_allclose(AffineFunction((1.0,), 0.0)(y), [1.0, 0.0])
    np.testing.assert_allclose(NormBallFunction((1.0, 2.0), 3.0)(y), [0.0, 3 - np.sqrt(5)])
    np.testing.assert_allclose(NormBallFunction(None, 10.0)(y), [10 - np.sqrt(26), 10.0])
    assert AffineFunction((3.0, 4.0), 0.0).lipschitz == 5.0
    assert AffineFunction((), 1.0)(np.zeros((3, 7))).tolist() == [1.0, 1.0, 1.0]
    assert NormBallFunction(None, 1.0)(np.zeros((2, 4, 3))).shape == (2, 4)


def test_region_accepts_column_b_and_reports_normalised_rows():
    g = RegionFunction([[3.0, 4.0]], [[10.0]])
    An, bn = g.normalized
    np.testing.assert_allclose(An, [[0.6, 0.8]])
    np.testing.assert_allclose(bn, [2.0])
    assert g == RegionFunction([[3.0, 4.0]], [10.0], name="other")


@pytest.mark.parametrize(
    ("make", "exc", "match"),
    [
        (
            lambda: RegionFunction([[1.0, 0.0], [0.0, 0.0]], [1.0, 1.0]),
            ValueError,
            "row 1 of A is zero",
        ),
        (lambda: RegionFunction([[1.0, 0.0]], [1.0, 2.0]), ValueError, r"b must have shape \(1,\)"),
        (
            lambda: RegionFunction([[np.nan, 0.0]], [1.0], name="O"),
            ValueError,
            "region 'O': A has a non-finite entry at",
        ),
        (lambda: RegionFunction(np.zeros((0, 2)), np.zeros(0)), ValueError, "m, n_y >= 1"),
        (
            lambda: AffineFunction((1.0, np.inf), 0.0),
            ValueError,
            "non-finite entry inf at position 1",
        ),
        (lambda: AffineFunction((1.0,), np.nan), ValueError, "offset b must be finite"),
        (lambda: NormBallFunction((0.0,), np.inf), ValueError, "radius must be finite"),
        (lambda: CallableFunction(3), TypeError, "fn must be callable"),
        (lambda: CallableFunction(abs, lipschitz=-1.0), ValueError, "lipschitz must be >= 0"),
        (lambda: CallableFunction(abs, dimension=0), ValueError, "positive int"),
    ],
)
def test_construction_errors(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_dimension_checks():
    with pytest.raises(ValueError, match="needs exactly 2 output components"):
        box([0, 0], [1, 1])(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="needs at least 2 output components"):
        AffineFunction((1.0, 1.0), 0.0)(np.zeros((3, 1)))
    with pytest.raises(ValueError, match="needs exactly 3 output components"):
        NormBallFunction((0.0, 0.0, 0.0), 1.0).check_dimension(2)
    with pytest.raises(ValueError, match="returned a non-finite value"):
        CallableFunction(lambda y: np.full(y.shape[:-1], np.nan))(np.zeros((2, 1)))


@given(st.integers(1, 10), st.integers(1, 9), st.tuples(st.integers(1, 4), st.integers(1, 5)),
       st.integers(0, 2**31 - 1))
def test_region_columnwise_evaluation_is_the_matrix_formula(n_y, m, lead, seed):
    """min_i (b̂_i − Â_i·y), written columnwise for n_y ≤ 8, equals the matrix product to 1e-12
    (both branches, any leading shape)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, n_y)) + 0.1
    b = rng.uniform(-1, 3, m)
    g = RegionFunction(A, b)
    y = rng.uniform(-5, 5, (*lead, n_y))
    An, bn = g.normalized
    want = np.min(bn - y.reshape(-1, n_y) @ An.T, axis=1).reshape(lead)
    got = g(y)
    assert got.shape == lead
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
