"""Bad input to hierstl.relation (and the ε of the design calls that share its check).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.design import design_interface, max_input_set
from hierstl.examples import section5_systems
from hierstl.relation import (
    LinearK,
    NormSimulationFunction,
    check_admissibility,
    check_relation,
    check_simulation_function,
    check_theorem31,
    literal_admissibility_witness,
)


@pytest.fixture(scope="module")
def sigma():
    """Σ, Σ′ and the paper's interface of Section V."""
    return section5_systems()


V_ID = NormSimulationFunction.identity(2)


def _checks(con, ab, itf, eps):
    return [
        lambda: check_relation(con, ab, itf, eps),
        lambda: check_admissibility(con, ab, itf, eps),
        lambda: check_theorem31(con, ab, itf, V_ID, 1, 1, 1, 0.5, eps),
        lambda: literal_admissibility_witness(con, ab, itf, eps),
        lambda: max_input_set(con, ab, itf, eps),
        lambda: design_interface(con, ab, eps),
    ]


@pytest.mark.parametrize("eps", [0, -1.0, np.nan, np.inf])
def test_relation_checks_reject_nonpositive_epsilon(sigma, eps):
    for check in _checks(*sigma, eps):
        with expect(ValueError, "argument eps:", "positive precision"):
            check()


@pytest.mark.parametrize("eps", ["a", None, True])
def test_relation_checks_reject_non_numeric_epsilon(sigma, eps):
    for check in _checks(*sigma, eps):
        with expect(TypeError, "argument eps:", "number"):
            check()


@pytest.mark.parametrize(
    ("kwargs", "exc", "fragments"),
    [
        ({"gamma": "a"}, TypeError, ("argument gamma", "number")),
        ({"gamma": np.nan}, ValueError, ("argument gamma",)),
        ({"gamma": -0.5}, ValueError, ("argument gamma", "γ > 0")),
        ({"alpha_lower": -1}, ValueError, ("argument alpha_lower", "slope > 0")),
        ({"sigma": lambda s: -s}, ValueError, ("argument sigma", "K∞")),
        ({"reading": "x"}, ValueError, ("argument reading", "'x'")),
        ({"disturbance": "x"}, ValueError, ("argument disturbance", "'x'")),
        ({"w_bar": "a"}, TypeError, ("argument w_bar", "number")),
        ({"w_bar": 0.01}, ValueError, ("argument w_bar", "Assumption 2.1")),
        ({"V": NormSimulationFunction(np.eye(3), np.eye(3))}, ValueError, ("argument V",)),
    ],
)
def test_simulation_function_arguments(sigma, kwargs, exc, fragments):
    con, ab, itf = sigma
    args = {"V": V_ID, "alpha_lower": 1, "alpha_upper": 1, "sigma": 1, "gamma": 0.5}
    args.update(kwargs)
    with expect(exc, *fragments):
        check_simulation_function(con, ab, itf, **args)


def test_relation_value_types():
    with expect(ValueError, "argument P", "2 rows"):
        NormSimulationFunction(np.eye(2), np.eye(3))
    with expect(ValueError, "LinearK", "slope"):
        LinearK(0)
    with expect(TypeError, "argument slope", "number"):
        LinearK("a")
    with expect(TypeError, "argument concrete", "ConcreteSystem"):
        check_relation("con", None, None, 0.5)


# ================================================================================================
# hierstl.design
# ================================================================================================
