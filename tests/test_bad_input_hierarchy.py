"""Bad input to hierstl.hierarchy (initialize, closed_loop).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect


@pytest.fixture(scope="module")
def scenario():
    from hierstl.examples import section5

    sc = section5()
    return sc, sc.controller()


def test_initial_state_outside_the_satisfiable_set(scenario):
    from hierstl.errors import NotSatisfiableError
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    with expect(NotSatisfiableError, "z0 = [10.0, 6.0]", "outside the satisfiable set",
                "k = 0"):
        closed_loop(ctrl, np.array([10.0, 6.0]), 5, eps=sc.eps, formula=sc.formula, n_runs=2)
    with expect(ValueError, "(x0, z0) not in X0", "run 0"):
        closed_loop(ctrl, np.array([2.0, 2.0]), 5, x0=np.array([3.0, 3.0]), eps=sc.eps,
                    formula=sc.formula, n_runs=2)


@pytest.mark.parametrize(
    ("change", "exc", "fragments"),
    [
        ({"n_runs": 0}, ValueError, ("argument n_runs",)),
        ({"disturbances": np.zeros((3, 3))}, ValueError, ("argument disturbances", "length 2")),
        ({"disturbances": "gauss"}, ValueError, ("argument kind", "'gauss'")),
        ({"disturbances": np.ones((5, 2))}, ValueError, ("run 0, step 0", "not in W")),
        ({"seed": -1}, ValueError, ("argument seed",)),
        ({"z0": np.zeros(3)}, ValueError, ("z0", "shape (2,)")),
        ({"check_disturbances": "x"}, ValueError, ("check_disturbances",)),
    ],
)
def test_closed_loop_arguments(scenario, change, exc, fragments):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    args = {"z0": np.array([2.0, 2.0]), "n_steps": 5, "eps": sc.eps, "formula": sc.formula,
            "n_runs": 2}
    args.update(change)
    with expect(exc, *fragments):
        closed_loop(ctrl, **args)


def test_closed_loop_rejects_nan_initial_state(scenario):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    with expect(ValueError, "z0", "non-finite"):
        closed_loop(ctrl, np.array([np.nan, 2.0]), 5, eps=sc.eps, formula=sc.formula, n_runs=2)


def test_closed_loop_rejects_fractional_steps(scenario):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    with expect((ValueError, TypeError), "n_steps"):
        closed_loop(ctrl, np.array([2.0, 2.0]), 2.5, eps=sc.eps, formula=sc.formula, n_runs=2)


@pytest.mark.parametrize(("formula", "eps", "fragment"),
                         [(None, "a", "eps"), ("G[0,5] y1 <= 1", 0.6, "formula")])
def test_initialize_arguments(scenario, formula, eps, fragment):
    from hierstl.hierarchy import initialize

    sc, _ = scenario
    with expect((ValueError, TypeError), fragment):
        initialize(sc.abstract, sc.formula if formula is None else formula, eps)


# ================================================================================================
# hierstl.plotting and hierstl.recording
