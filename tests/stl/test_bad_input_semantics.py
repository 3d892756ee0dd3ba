"""Bad input to hierstl.stl.semantics (robustness of formulas and atoms, windows).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.stl import (
    Atom,
    CallableFunction,
    Interval,
    parse,
    window_indices,
)

PHI = parse("G[0,2] y1 <= 3 & F[0,4] y2 >= 1")
Y = np.zeros((6, 2))


@pytest.mark.parametrize(
    ("signal", "times", "exc", "fragments"),
    [
        (np.zeros((6, 1)), None, ValueError, ("atom y2 >= 1", "2 output components")),
        (np.zeros((2, 3, 6, 2)), None, ValueError, ("signal must have shape",)),
        (np.zeros((0, 2)), None, ValueError, ("no samples",)),
        (np.array([["a", "b"]]), None, ValueError, ("real numeric array",)),
        (np.where(np.arange(12).reshape(6, 2) == 7, np.nan, 0.0), None, ValueError,
         ("non-finite", "time step 3", "component y2")),
        (np.full((6, 2), np.inf), None, ValueError, ("non-finite", "time step 0")),
        (Y, [0, 1, 1, 2, 3, 4], ValueError, ("strictly increasing", "times[1]", "times[2]")),
        (Y, [0, 1, 3, 2, 4, 5], ValueError, ("strictly increasing", "times[2]")),
        (Y, [0, 1, 2], ValueError, ("times must have shape (6,)",)),
        (Y, [0, 1, np.nan, 3, 4, 5], ValueError, ("times", "non-finite", "time step 2")),
    ],
)
def test_robustness_rejects_bad_signals_and_times(signal, times, exc, fragments):
    with expect(exc, *fragments):
        PHI.robustness(signal, times)
    with expect(exc, *fragments):
        PHI.satisfied(signal, times)


def test_predicate_functions_that_misbehave_are_named():
    bad_shape = Atom(CallableFunction(lambda y: y, lipschitz=1.0, name="bad"))
    with expect(ValueError, "atom bad", "returned shape"):
        bad_shape.robustness(np.zeros((3, 2)))
    nan = Atom(CallableFunction(lambda y: y[..., 0] * np.nan, lipschitz=1.0, name="nan"))
    with expect(ValueError, "atom nan", "non-finite"):
        nan.robustness(np.zeros((3, 2)))


@pytest.mark.parametrize("T", [-1, 0, 2.5, True])
def test_window_indices_rejects_bad_lengths(T):
    with expect(ValueError, "window_indices", "T must be a positive integer"):
        window_indices(Interval(0, 2), T=T)
