"""N-D vertex enumeration is refused up front above a size estimate (the upper bound theorem).

Before, a 16-D box's ``vertices()`` ran qhull for minutes, uninterruptible, with no refusal.
"""

from __future__ import annotations

import numpy as np
from bad_input_support import expect

from hierstl.errors import SetTooLargeError
from hierstl.sets import Polytope
from hierstl.sets.memory import MAX_VERTEX_BOUND, guard_vertices, vertex_bound


def test_a_16d_box_vertices_are_refused_at_once():
    box = Polytope.box(-np.ones(16), np.ones(16))
    with expect(SetTooLargeError, "vertices", "16-D", "32 facets", "MAX_VERTEX_BOUND"):
        box.vertices()


def test_the_bound_is_the_upper_bound_theorem():
    # the cyclic polytope's dual: C(m - ceil(n/2), floor(n/2)) + C(m - floor(n/2) - 1,
    # ceil(n/2) - 1); a simplex (m = n + 1) has n + 1 vertices, an n-gon n
    assert vertex_bound(4, 3) == 4
    assert vertex_bound(7, 2) == 7
    assert vertex_bound(6, 3) == 8  # attained by the cube
    assert vertex_bound(32, 16) > 2**16


def test_below_the_estimate_and_in_low_dimension_nothing_is_refused():
    assert len(Polytope.box(-np.ones(8), np.ones(8)).vertices()) == 2**8
    guard_vertices("vertices", 10**4, 6)  # up to 6-D: cheap for any facet count
    m = 20
    assert vertex_bound(m, 9) <= MAX_VERTEX_BOUND
    guard_vertices("vertices", m, 9)
