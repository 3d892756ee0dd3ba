"""Fast smoke checks of the public API of hierstl.sets (details in the other test modules)."""

import numpy as np

from hierstl.sets import Approximation, Ball, Polytope, PolytopeUnion, controlled_predecessor


def test_box_vertices_and_membership():
    P = Polytope.box([0, 0], [1, 2])
    assert np.allclose(P.vertices(), [[0, 0], [1, 0], [1, 2], [0, 2]])
    assert P.contains([0.5, 1.0]) and not P.contains([1.5, 1.0])
    assert P.volume() == 2.0


def test_pre_of_ball_example_4_1():
    pre = controlled_predecessor(
        Ball([0, 0], 1.0), 3 * np.eye(2), np.eye(2), Ball([0, 0], 5.2), Ball([0, 0], 0.2)
    )
    assert isinstance(pre, Ball) and abs(pre.radius - (1.0 - 0.2 + 5.2) / 3) < 1e-12


def test_union_of_two_boxes_contains():
    U = PolytopeUnion((Polytope.box([0, 0], [1, 1]), Polytope.box([2, 0], [3, 1])))
    assert U.contains([2.5, 0.5]) and not U.contains([1.5, 0.5])
    assert U.approximation is Approximation.EXACT
