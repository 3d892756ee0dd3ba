"""Shared small models and formulas for the tTLT tests."""

from __future__ import annotations

import numpy as np
import pytest

from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import parse
from hierstl.ttlt import BackwardModel, construct

A_PAPER = np.array([[1.0, 0.01], [0.0, 1.0]])
B_PAPER = 0.5 * np.eye(2)


def box(lo, hi):
    return Polytope.box(lo, hi)


SMALL_REGIONS = {
    "X": box([0, 0], [6, 4]),
    "O": box([2.5, -1], [3.5, 2.5]),
    "S1": box([4.5, 0.5], [5.5, 1.5]),
    "S2": box([0.5, 0.5], [1.5, 1.5]),
}
SMALL_TEXT = "G[0,inf)(X & !O) & F[0,4] G[0,2] S1 & F[7,10] S2"


@pytest.fixture(scope="session")
def small_model() -> BackwardModel:
    """The paper's abstract dynamics with τ = 1 (windows in steps)."""
    return BackwardModel(AffineDynamics(A_PAPER, B_PAPER), box([-2.2, -2.2], [2.2, 2.2]),
                         sampling_period=1.0)


@pytest.fixture(scope="session")
def small_tree(small_model):
    phi = parse(SMALL_TEXT, predicates=SMALL_REGIONS)
    return construct(small_model, phi)
