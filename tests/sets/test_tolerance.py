"""The tolerance policy is scale-correct or refuses (issue 18, items 8 and 9): never a wrong EXACT.

Each case reproduces a report: before the policy was made a distance (``ATOL + 1e-12·|b|``)
with a coordinate range, the slack grew with ``|b|`` (1000 units near 1e12), 3-D qhull errors
escaped raw, and three half-planes 1e-12 apart in angle were called unbounded.
"""

import numpy as np
import pytest

from hierstl.errors import HierstlError, SetPrecisionError
from hierstl.sets import Polytope
from hierstl.sets.tolerance import MAX_COORDINATE, slack


def test_coordinates_beyond_the_range_are_refused_not_answered():
    """Near 1e12 the box had volume 0, equalled a box 100 units away and contained a point 500
    units outside; in 3-D a raw QhullError escaped. Now each is a clear refusal."""
    for dim in (2, 3):
        with pytest.raises(SetPrecisionError, match="MAX_COORDINATE"):
            Polytope.box([1e12] * dim, [1e12 + 1] * dim)
    with pytest.raises(SetPrecisionError, match="rescale"):
        Polytope(np.eye(2), [1e12, 1.0])
    with pytest.raises(SetPrecisionError):
        Polytope.from_vertices([[0.0, 0.0], [1e12, 0.0], [0.0, 1.0]])
    assert issubclass(SetPrecisionError, HierstlError) and issubclass(SetPrecisionError,
                                                                       ValueError)


@pytest.mark.parametrize("dim", [2, 3])
def test_large_coordinates_within_the_range_keep_unit_features(dim):
    """A unit box at the edge of the range keeps its volume, is not equal to a shifted copy and
    rejects a point 1e-4 outside (at 1e6 the old slack, 1e-3, accepted it)."""
    c = 0.9 * MAX_COORDINATE
    P = Polytope.box([c] * dim, [c + 1.0] * dim)
    assert P.volume() == pytest.approx(1.0, abs=1e-6)
    assert not P.equals(Polytope.box([c + 0.01] * dim, [c + 1.01] * dim))
    inside = np.full(dim, c + 0.5)
    outside = inside.copy()
    outside[0] = c + 1.0 + 1e-4
    assert P.contains(inside) and not P.contains(outside)
    assert slack(c) < 1e-4


def test_a_box_at_1e6_rejects_a_point_1e_4_outside():
    P = Polytope.box([1e6, 1e6], [1e6 + 1, 1e6 + 1])
    assert not P.contains([1e6 + 1 + 1e-4, 1e6 + 0.5])
    assert P.contains([1e6 + 1 + 1e-12, 1e6 + 0.5])  # rounding is still absorbed


def test_three_half_planes_one_picoradian_apart_bound_their_triangle():
    """A triangle of width 2 and height 1e-12: its two top normals are 2e-12 apart, each
    1e-12 from antiparallel to the bottom one. It was called unbounded (volume inf) and
    contained a point 1000 units away (the relaxed rows of a thin set reach far)."""
    e = 1e-12
    T = Polytope(np.array([[0.0, -1.0], [-e, 1.0], [e, 1.0]]), np.array([0.0, e, e]))
    assert T.is_bounded()
    assert T.volume() <= 1e-11
    assert not T.contains([-1000.0, 0.0]) and not T.contains([-1.5, 0.0])
    assert T.contains([0.0, 0.0]) and T.contains([0.999, 0.0])
    V = T.vertices()
    assert np.allclose(np.sort(V[:, 0]), [-1.0, 1.0]) and np.allclose(V[:, 1], 0.0, atol=1e-11)


def test_membership_of_a_thin_polygon_is_euclidean():
    """A sliver 1e-8 high: a point 0.05 beyond its tip satisfies every row to the slack (the
    rows are 1e-8 from parallel) but is 0.05 away, so it is outside."""
    h = 1e-8
    T = Polytope.from_vertices([[-1.0, 0.0], [1.0, 0.0], [0.0, h]])
    assert np.all(T.A @ [1.05, 0.0] <= T.b + slack(T.b))  # the relaxed rows accept it
    assert not T.contains([1.05, 0.0])
    assert T.contains([1.0, 0.0]) and T.contains([0.0, 0.5 * h])
