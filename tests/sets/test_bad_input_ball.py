"""Bad input to hierstl.sets.ball.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
from bad_input_support import expect

from hierstl.sets import Ball


def test_ball_rejects_a_matrix_centre():
    with expect(ValueError, "Ball", "center"):
        Ball(np.eye(2), 1.0)


def test_ball_contains_rejects_nan():
    with expect(ValueError, "contains", "NaN"):
        Ball([0.0, 0.0], 1.0).contains(np.array([np.nan, 0.0]))
