"""Every bad argument of :func:`~hierstl.hierarchy.initialize` and
:func:`~hierstl.hierarchy.closed_loop`, in one list.

Each is refused up front with a :class:`~hierstl.errors.HierstlError` subclass naming the
argument: ``closed_loop(ctrl=None)`` was an ``AttributeError``, a wrong-shape ``x0`` a NumPy
broadcast error, a complex ``z0`` was truncated to its real part, ``n_runs=10**9`` a 2.3 TiB
NumPy ``MemoryError`` after the abstract run.
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.errors import (
    ArgumentError,
    ArgumentTooLargeError,
    ArgumentTypeError,
    HierstlError,
)


@pytest.fixture(scope="module")
def scenario():
    from hierstl.examples import section5

    sc = section5()
    return sc, sc.controller()


#: closed_loop: (changed argument, value, exception, fragments of the message).
CLOSED_LOOP = [
    ("ctrl", None, ArgumentTypeError, ("argument ctrl", "HierarchicalController")),
    ("ctrl", "abc", ArgumentTypeError, ("argument ctrl",)),
    ("z0", None, ArgumentTypeError, ("argument z0", "None")),
    ("z0", "abc", ArgumentTypeError, ("argument z0",)),
    ("z0", np.array([1 + 1j, 2.0]), ArgumentTypeError, ("argument z0", "complex")),
    ("z0", np.zeros(0), ArgumentError, ("argument z0", "shape (2,)")),
    ("z0", np.zeros((2, 2)), ArgumentError, ("argument z0", "shape (2,)")),
    ("z0", np.array([np.inf, 2.0]), ArgumentError, ("argument z0", "non-finite")),
    ("x0", np.zeros(3), ArgumentError, ("argument x0", "(2,)")),
    ("x0", np.zeros(0), ArgumentError, ("argument x0",)),
    ("x0", np.zeros((5, 2)), ArgumentError, ("argument x0", "(2, 2)")),
    ("x0", np.array([np.nan, 2.0]), ArgumentError, ("argument x0", "non-finite")),
    ("x0", np.array([2 + 1j, 2.0]), ArgumentTypeError, ("argument x0", "complex")),
    ("x0", "abc", ArgumentTypeError, ("argument x0",)),
    ("n_steps", None, ArgumentError, ("argument n_steps",)),
    ("n_steps", 2.5, ArgumentError, ("argument n_steps",)),
    ("n_steps", 0, ArgumentError, ("argument n_steps",)),
    ("n_steps", np.zeros(2), ArgumentError, ("argument n_steps",)),
    ("n_steps", 10**9, ArgumentTooLargeError, ("n_runs and n_steps", "GiB")),
    ("n_runs", 0, ArgumentError, ("argument n_runs",)),
    ("n_runs", -5, ArgumentError, ("argument n_runs",)),
    ("n_runs", None, ArgumentError, ("argument n_runs",)),
    ("n_runs", "abc", ArgumentError, ("argument n_runs",)),
    ("n_runs", 10**9, ArgumentTooLargeError, ("arguments n_runs", "GiB")),
    ("eps", None, ArgumentTypeError, ("eps",)),
    ("eps", -1.0, ArgumentError, ("eps",)),
    ("eps", np.nan, ArgumentError, ("eps",)),
    ("eps", 1 + 1j, ArgumentTypeError, ("eps",)),
    ("formula", None, ArgumentTypeError, ("argument formula",)),
    ("formula", "G[0,5] y1 <= 1", ArgumentTypeError, ("argument formula",)),
    ("disturbances", None, ArgumentTypeError, ("argument disturbances",)),
    ("disturbances", True, ArgumentError, ("argument disturbances",)),
    ("disturbances", np.zeros((2, 5, 3)), ArgumentError, ("argument disturbances",)),
    ("disturbances", np.array([1j, 0.0]), ArgumentTypeError, ("argument disturbances",
                                                               "complex")),
    ("disturbances", "gauss", ArgumentError, ("argument kind", "'gauss'")),
    ("regions", "abc", ArgumentTypeError, ("argument regions",)),
    ("regions", np.zeros(2), ArgumentTypeError, ("argument regions",)),
    ("check_disturbances", None, ArgumentError, ("argument check_disturbances",)),
    ("check_disturbances", np.zeros(2), ArgumentError, ("argument check_disturbances",)),
    ("seed", -1, ArgumentError, ("argument seed",)),
    ("seed", "abc", ArgumentError, ("argument seed",)),
]


@pytest.mark.parametrize(("name", "value", "exc", "fragments"), CLOSED_LOOP,
                         ids=[f"{c[0]}={c[1]!r}"[:40] for c in CLOSED_LOOP])
def test_closed_loop_refuses_every_bad_argument(scenario, name, value, exc, fragments):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    args = {"ctrl": ctrl, "z0": np.array([2.0, 2.0]), "n_steps": 5, "eps": sc.eps,
            "formula": sc.formula, "n_runs": 2}
    args[name] = value
    assert issubclass(exc, HierstlError)
    with expect(exc, *fragments):
        closed_loop(**args)


#: initialize: (changed argument, value, exception, fragments of the message).
INITIALIZE = [
    ("abstract", None, ArgumentTypeError, ("argument abstract", "AbstractSystem")),
    ("abstract", np.zeros(2), ArgumentTypeError, ("argument abstract",)),
    ("formula", None, ArgumentTypeError, ("argument formula",)),
    ("formula", "G[0,5] y1 <= 1", ArgumentTypeError, ("argument formula", "parse")),
    ("eps", None, ArgumentTypeError, ("eps",)),
    ("eps", 0.0, ArgumentError, ("eps",)),
    ("eps", np.inf, ArgumentError, ("eps",)),
    ("z0", "abc", ArgumentTypeError, ("argument z0",)),
    ("z0", np.zeros(3), ArgumentError, ("argument z0", "shape (2,)")),
    ("z0", np.array([np.nan, 1.0]), ArgumentError, ("argument z0", "non-finite")),
    ("z0", np.array([2.0 + 1j, 2.0]), ArgumentTypeError, ("argument z0", "complex")),
    ("bogus", 1, ArgumentTypeError, ("unknown option 'bogus'", "max_tubes")),
    ("max_tubes", -1, ArgumentError, ("max_tubes",)),
    ("engine", "fast", ArgumentError, ("engine",)),
]


@pytest.mark.parametrize(("name", "value", "exc", "fragments"), INITIALIZE,
                         ids=[f"{c[0]}={c[1]!r}"[:40] for c in INITIALIZE])
def test_initialize_refuses_every_bad_argument(scenario, name, value, exc, fragments):
    from hierstl.hierarchy import initialize

    sc, _ = scenario
    args = {"abstract": sc.abstract, "formula": sc.formula, "eps": sc.eps}
    args[name] = value
    assert issubclass(exc, HierstlError)
    with expect(exc, *fragments):
        initialize(**args)
