"""Bad input to hierstl.stl.syntax and predicates (tightening, constructors).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.stl import (
    AffineFunction,
    Atom,
    CallableFunction,
    Interval,
    NormBallFunction,
    RegionFunction,
    parse,
)

PHI = parse("G[0,2] y1 <= 3 & F[0,4] y2 >= 1")
Y = np.zeros((6, 2))


@pytest.mark.parametrize(
    ("eps", "exc", "fragment"),
    [(-1.0, ValueError, "eps: expected a finite number >= 0"),
     (np.nan, ValueError, "eps: expected a finite number >= 0, got nan"),
     (np.inf, ValueError, "finite"), ("a", TypeError, "eps: expected a number"),
     (None, TypeError, "eps: expected a number")],
)
def test_tighten_rejects_bad_eps(eps, exc, fragment):
    with expect(exc, "tighten", fragment):
        PHI.tighten(eps)


def test_tighten_needs_a_lipschitz_constant():
    with expect(ValueError, "tighten", "unknown Lipschitz constant"):
        Atom(CallableFunction(lambda y: y[..., 0])).tighten(0.1)


def test_formula_and_predicate_constructors():
    with expect(ValueError, "interval right end must be >= left end"):
        Interval(3, 1)
    with expect(ValueError, "NaN"):
        Interval(np.nan, 1)
    with expect(TypeError, "Atom", "predicate function"):
        Atom(3)
    with expect(ValueError, "Atom margin is NaN"):
        Atom(AffineFunction([1.0, 0.0], 0.0), margin=np.nan)
    with expect(ValueError, "coefficient vector a", "position 0"):
        AffineFunction([np.nan, 1.0], 0.0)
    with expect(ValueError, "region", "row 0 of A is zero"):
        RegionFunction(np.zeros((1, 2)), np.ones(1))
    with expect(ValueError, "NormBallFunction radius must be finite"):
        NormBallFunction([0.0, 0.0], np.nan)
    with expect(ValueError, "lipschitz must be >= 0"):
        CallableFunction(lambda y: y[..., 0], lipschitz=-1)
