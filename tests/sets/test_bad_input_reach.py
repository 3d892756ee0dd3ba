"""Bad input to hierstl.sets.reach.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, BOX3, W, expect

from hierstl.sets.affine import AffineDynamics
from hierstl.sets.reach import Predecessor, backward_reachable_tube, controlled_predecessor


@pytest.mark.parametrize(
    ("kwargs", "fragments"),
    [
        ({"A": np.eye(3)}, ("Pre", "B", "3")),
        ({"B": np.eye(3)}, ("Pre", "B", "(3, 3)")),
        ({"W": BOX3}, ("Pre", "W has dimension 3")),
        ({"W": W, "E": np.eye(3)}, ("Pre", "E")),
        ({"c": np.zeros(3)}, ("Pre", "c must have shape (2,)")),
        ({"target": BOX3}, ("Pre", "target has dimension 3")),
        ({"A": np.array([[np.nan, 0.0], [0.0, 1.0]])}, ("Pre", "A", "non-finite")),
        ({"U": "U"}, ("Pre", "U must be a Polytope or Ball")),
    ],
)
def test_controlled_predecessor_mismatched_dimensions(kwargs, fragments):
    args = {"target": BOX, "A": np.eye(2), "B": np.eye(2), "U": BOX}
    args.update(kwargs)
    with expect((ValueError, TypeError), *fragments):
        controlled_predecessor(**args)


def test_controlled_predecessor_names_a_mismatched_input_set():
    with expect(ValueError, "Pre", "U", "dimension 3"):
        controlled_predecessor(BOX, np.eye(2), np.eye(2), BOX3)


def test_backward_reachable_tube_rejects_fractional_steps():
    with expect((ValueError, TypeError), "backward_reachable_tube", "steps"):
        backward_reachable_tube(BOX, 1.5, Predecessor(AffineDynamics(np.eye(2), np.eye(2)), BOX))
