"""Bad input to hierstl.milp.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, culprit_named, expect

from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import (
    parse,
)
from hierstl.systems import AbstractSystem


def test_milp_unsatisfiable_specification_names_subformula_and_step():
    from hierstl.errors import MilpInfeasibleError
    from hierstl.milp import StlMilp

    system = AbstractSystem.from_affine(AffineDynamics(np.eye(2), 0.5 * np.eye(2)), BOX, 0.5)
    text = "F[0,2] S & G[0,2] y1 >= -5"
    phi = parse(text, predicates={"S": Polytope.box([10, 10], [11, 11])})
    with pytest.raises(MilpInfeasibleError) as info:
        StlMilp(system, phi).solve([0.0, 0.0])
    assert culprit_named(str(info.value), "F[0,2] S & G[0,2] (y1 >= -5)", ("F[0,2] S",))


def test_milp_bad_arguments():
    from hierstl.errors import MilpError
    from hierstl.milp import StlMilp

    system = AbstractSystem.from_affine(AffineDynamics(np.eye(2), 0.5 * np.eye(2)), BOX, 0.5)
    phi = parse("F[0,2] S", predicates={"S": Polytope.box([0.5, 0.5], [1, 1])})
    with expect(MilpError, "argument formula"):
        StlMilp(system, "F S")
    with expect(MilpError, "argument system"):
        StlMilp("system", phi)
    with expect(MilpError, "argument horizon_steps"):
        StlMilp(system, phi, horizon_steps=2.5)
    with expect(MilpError, "argument z0", "(2,)"):
        StlMilp(system, phi).solve([0.0, 0.0, 0.0])
    with expect(MilpError, "z0", "non-finite"):
        StlMilp(system, phi).solve([np.nan, 0.0])
