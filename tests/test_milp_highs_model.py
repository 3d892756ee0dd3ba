"""hierstl.milp.highs_model: a ModelBuilder's model in HiGHS."""

from __future__ import annotations

import numpy as np
import pytest

from hierstl.milp.encoding import ModelBuilder
from hierstl.milp.highs_model import highs_model


def _small() -> ModelBuilder:
    """max x + y, x integer in [0, 3], y in [0, inf), x + 2 y <= 2.5, y <= 0.6 + x / 10."""
    bld = ModelBuilder()
    x = int(bld.cols(1, [0.0], [3.0], integer=True)[0])
    y = int(bld.cols(1, [0.0], [np.inf])[0])
    bld.cost[x] = bld.cost[y] = -1.0
    bld.row([x, y], [1.0, 2.0], -np.inf, 2.5)
    bld.row([x, y], [-0.1, 1.0], -np.inf, 0.6)
    return bld


def test_the_model_solves_to_its_integer_optimum() -> None:
    h = highs_model(_small(), {"time_limit": 10.0, "threads": 1})
    h.run()
    assert h.modelStatusToString(h.getModelStatus()) == "Optimal"
    x, y = h.getSolution().col_value
    assert x == pytest.approx(2.0) and y == pytest.approx(0.25)  # x = 1: 1.7 < 2.25


def test_a_refused_option_is_named() -> None:
    with pytest.raises(RuntimeError, match="refused option no_such_option"):
        highs_model(_small(), {"no_such_option": 1})
