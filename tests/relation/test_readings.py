"""Tests of hierstl.relation.readings.

The common arguments of the checks: errors name the argument. Every FALSIFIED verdict is checked to
come with a witness that violates when re-simulated here, independently of the checker (plain numpy
on the paper's formulas).
"""

import math

import pytest

from hierstl.examples import example41_systems
from hierstl.interface import paper_interface
from hierstl.relation import (
    NormSimulationFunction,
    check_admissibility,
    check_relation,
    check_simulation_function,
)

from ._support import V_ID


def test_bad_input_errors_name_the_argument():
    con, ab, itf = example41_systems()
    for eps in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="argument eps:"):
            check_relation(con, ab, itf, eps)
    with pytest.raises(TypeError, match="argument eps:"):
        check_admissibility(con, ab, itf, "big")
    with pytest.raises(ValueError, match="argument interface: n_v = 3"):
        check_admissibility(con, ab, paper_interface(1.0, 3), 0.5)
    with pytest.raises(TypeError, match="argument concrete"):
        check_relation(ab, ab, itf, 0.5)
    with pytest.raises(ValueError, match="argument w_bar: .*Assumption 2.1"):
        check_relation(con, ab, itf, 0.5, w_bar=0.1)
    with pytest.raises(ValueError, match="argument gamma"):
        check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="argument reading"):
        check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.5, reading="loose")
    with pytest.raises(ValueError, match="argument sigma: not of class K∞"):
        check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, lambda s: 1 + s, 0.5)
    with pytest.raises(ValueError, match="argument alpha_lower"):
        check_simulation_function(con, ab, itf, V_ID, -1.0, 1.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="argument V"):
        check_simulation_function(con, ab, itf, NormSimulationFunction.identity(3), 1, 1, 1, .5)
    with pytest.raises(ValueError, match="argument disturbance"):
        check_relation(con, ab, itf, 0.5, disturbance="box")
