"""Bad input to hierstl.simulation and the set helpers it uses.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, W, expect, f_sum, h_identity

from hierstl.sets import PolytopeUnion
from hierstl.sets.queries import set_contains, set_support
from hierstl.simulation import sample_disturbances, validate_disturbances
from hierstl.systems import ConcreteSystem


@pytest.fixture(scope="module")
def concrete():
    return ConcreteSystem(f_sum, h_identity, BOX, W, 2, 2, 2, 2)


def test_set_helpers(concrete):
    with expect(ValueError, "argument points", "(..., 2)"):
        set_contains(BOX, np.zeros(3))
    with expect(ValueError, "argument dirs", "(k, 2)"):
        set_support(BOX, np.zeros(3))
    with expect(TypeError, "argument S", "str"):
        set_contains("box", np.zeros(2))
    with expect(ValueError, "argument n_runs"):
        sample_disturbances(W, 0, 3)
    with expect(ValueError, "argument seed"):
        sample_disturbances(W, 2, 3, seed="x")
    with expect(ValueError, "argument disturbances", "length 2"):
        validate_disturbances(W, np.zeros((3, 3)))
    assert bool(set_contains(PolytopeUnion((BOX,)), np.zeros(2)))


# ================================================================================================
# hierstl.interface
