"""The coordinate limit (``sets.tolerance.MAX_COORDINATE``) on every set a method returns.

Before, it was checked on construction only: ``Polytope.box(...).translate([1e12, 0])`` returned
a set whose ``contains`` answered wrongly (at 1e12 the rounding of double precision exceeds the
membership slack), and ``affine_image``, ``minkowski_sum`` and ``preimage`` passed it too.
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, expect

from hierstl.errors import SetPrecisionError
from hierstl.sets import Ball, Polytope, PolytopeUnion
from hierstl.sets.tolerance import MAX_COORDINATE

FAR = 1e5 * MAX_COORDINATE

CASES = [
    ("translate", lambda: BOX.translate([FAR, 0.0])),
    ("affine_image", lambda: BOX.affine_image(FAR * np.eye(2))),
    ("affine_image", lambda: BOX.affine_image(np.eye(2), [0.0, FAR])),
    ("preimage", lambda: BOX.preimage(np.eye(2) / FAR)),
    ("minkowski_sum", lambda: BOX.minkowski_sum(Polytope.box([0.0, 0.0],
                                                             [MAX_COORDINATE] * 2))),
    ("translate", lambda: PolytopeUnion.of([BOX]).translate([0.0, FAR])),
    ("Ball", lambda: Ball([0.0, 0.0], 1.0).translate([FAR, 0.0])),
    ("Ball", lambda: Ball([MAX_COORDINATE, 0.0], 1.0)),
]


@pytest.mark.parametrize(("what", "build"), CASES, ids=[f"{c[0]}-{i}" for i, c in
                                                         enumerate(CASES)])
def test_a_result_beyond_the_coordinate_limit_is_refused(what, build):
    with expect(SetPrecisionError, what, "MAX_COORDINATE"):
        build()


def test_results_within_the_limit_answer_right():
    moved = BOX.translate([0.5 * MAX_COORDINATE, 0.0])
    assert moved.contains([0.5 * MAX_COORDINATE, 0.0])
    assert not moved.contains([0.5 * MAX_COORDINATE + 2.0, 0.0])
    assert BOX.minkowski_sum(BOX).contains([2.0, 2.0])
