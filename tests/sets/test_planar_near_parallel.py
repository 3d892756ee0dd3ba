"""Nearly opposite half-planes in 2-D: a thin wedge ``{y ≥ 0, y ≤ δ x, x ≤ 1}``.

Down to the angle the clipping kernel resolves (``ANGLE_TOL``) the wedge is bounded with its
apex at the origin; below it, but not exactly opposite, the set is refused
(``SetPrecisionError``: where the two rows meet is not determined); exactly opposite rows give
a strip, unbounded. Before, a wedge of angle 1e-14 read as unbounded and its vertices were
refused with "the polyhedron is unbounded".
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.errors import ArgumentError, SetPrecisionError
from hierstl.sets import Polytope
from hierstl.sets.tolerance import ANGLE_TOL, slack


def wedge(delta: float) -> Polytope:
    return Polytope(np.array([[0.0, -1.0], [-delta, 1.0], [1.0, 0.0]]), np.array([0.0, 0.0, 1.0]))


@pytest.mark.parametrize("delta", [1e-4, 1e-8, 1e-12, 10 * ANGLE_TOL])
def test_a_thin_wedge_is_bounded_with_its_apex(delta):
    P = wedge(delta)
    assert P.is_bounded()
    V = P.vertices()
    assert np.abs(V).min(axis=0).max() <= slack(1.0)  # the apex (0, 0) is a vertex
    assert np.isclose(V[:, 0].max(), 1.0) and V[:, 1].max() <= delta + slack(1.0)
    assert P.contains([0.5, 0.0]) and not P.contains([-0.1, 0.0])


@pytest.mark.parametrize("delta", [ANGLE_TOL, 1e-15, 1e-300])
def test_below_the_resolvable_angle_the_wedge_is_refused(delta):
    with expect(SetPrecisionError, "opposite to within ANGLE_TOL", "not determined"):
        wedge(delta).vertices()


def test_exactly_opposite_rows_are_a_strip():
    P = wedge(0.0)
    assert not P.is_bounded()
    with expect(ArgumentError, "vertices", "unbounded"):
        P.vertices()
