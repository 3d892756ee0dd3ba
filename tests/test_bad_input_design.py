"""Bad input to hierstl.design.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.design import DesignProblem, design_interface, design_min_epsilon, max_input_set
from hierstl.examples import section5_systems


@pytest.fixture(scope="module")
def sigma():
    """Σ, Σ′ and the paper's interface of Section V."""
    return section5_systems()


@pytest.mark.parametrize(
    ("call", "exc", "fragments"),
    [
        (lambda c, a, i: design_interface(c, a, 0.01), ValueError,
         ("argument eps:", "ε = 0.01 < d̄")),
        (lambda c, a, i: design_interface(c, a, 0.6, kind="x"), ValueError, ("argument kind",)),
        (lambda c, a, i: design_interface(c, a, 0.6, center=[0, 0, 0]), ValueError,
         ("argument center", "shape (2,)")),
        (lambda c, a, i: design_interface(c, a, 0.6, center=[np.nan, 0]), ValueError,
         ("argument center", "NaN")),
        (lambda c, a, i: design_min_epsilon(c, a, center=[0, 0, 0]), ValueError,
         ("argument center", "shape (2,)")),
        (lambda c, a, i: design_min_epsilon(c, a, center=[np.nan, 0]), ValueError,
         ("argument center", "NaN")),
        (lambda c, a, i: max_input_set(c, a, i, 0.6, center=[0, 0, 0]), ValueError,
         ("argument center", "shape (2,)")),
        (lambda c, a, i: DesignProblem(c, a).solve(0), ValueError, ("argument eps:",)),
        (lambda c, a, i: design_interface(c, a, 0.6, P=np.eye(3)), ValueError, ("argument P",)),
    ],
)
def test_design_arguments(sigma, call, exc, fragments):
    with expect(exc, *fragments):
        call(*sigma)
