"""Bad input to hierstl.ttlt (construction and its refusals).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, BOX3, W, culprit_named, expect

from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import (
    parse,
)

A_PAPER = np.array([[1.0, 0.01], [0.0, 1.0]])
B_PAPER = 0.5 * np.eye(2)
REGIONS = {"X": Polytope.box([0, 0], [30, 4]), "S": Polytope.box([25, 1], [26, 2]),
           "T": Polytope.box([1, 1], [2, 2])}


@pytest.fixture(scope="module")
def model():
    from hierstl.ttlt import BackwardModel

    return BackwardModel(AffineDynamics(A_PAPER, B_PAPER), Polytope.box([-2.2, -2.2], [2.2, 2.2]),
                         sampling_period=1.0)


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("F G[0,3] S", ("subformula F[0,inf) G[0,3] S", "unbounded F")),
        ("T U (F[0,2] S)", ("subformula T U[0,inf) (F[0,2] S)", "unbounded until")),
        ("G F[0,3] S", ("subformula G[0,inf) F[0,3] S", "G_[a,∞) over a temporal formula")),
    ],
)
def test_construct_refuses_formulas_outside_the_fragment(model, text, fragments):
    from hierstl.errors import UnsupportedFormulaError
    from hierstl.ttlt import construct

    with expect(UnsupportedFormulaError, *fragments):
        construct(model, parse(text, predicates=REGIONS))


def test_construct_bad_arguments(model):
    from hierstl.ttlt import construct

    with expect(TypeError, "construct", "formula must be an STL Formula"):
        construct(model, "F[0,3] S")
    with expect(ValueError, "atom y3 >= 1", "3 output components", "n_y = 2"):
        construct(model, parse("F[0,3] y3 >= 1"))
    with expect(ValueError, "construct", "domain"):
        construct(model, parse("F[0,3] S", predicates=REGIONS), domain=BOX3)
    with expect(ValueError, "construct", "engine"):
        construct(model, parse("F[0,3] S", predicates=REGIONS), engine="x")


def test_backward_model_rejects_nan_and_bare_matrices():
    from hierstl.ttlt import BackwardModel

    with expect(ValueError, "argument A", "non-finite"):
        BackwardModel(AffineDynamics(A_PAPER * np.nan, B_PAPER), BOX)
    with expect(TypeError, "BackwardModel", "dynamics must be an AffineDynamics"):
        BackwardModel(A_PAPER, BOX)


def test_construct_names_an_unbounded_atom(model):
    from hierstl.ttlt import construct

    with expect(ValueError, "y1 >= 1", "domain"):
        construct(model, parse("F[0,2] y1 >= 1"))


def test_construct_names_ball_facets(model):
    from hierstl.ttlt import construct

    with expect(ValueError, "ball_facets"):
        construct(model, parse("F[0,2] norm(y - [1, 1]) <= 1"), ball_facets=0)


def test_unsatisfiable_specification_names_subformula_and_step(model):
    from hierstl.ttlt import construct
    from hierstl.ttlt.online import OnlineSynthesizer

    text = "G[0,inf) X & F[0,3] T & F[4,6] S"  # S is 23 units from T, at most 1.1 per step
    with pytest.raises(ValueError) as info:
        tree = construct(model, parse(text, predicates=REGIONS))
        OnlineSynthesizer(tree).initial_progress(np.array([1.5, 1.5]))
    assert culprit_named(str(info.value), text, ("F[4,6] S", "F[0,3] T")), str(info.value)


def test_a_system_without_affine_dynamics_is_refused_with_the_way_to_give_it_one():
    from hierstl.systems import AbstractSystem, ConcreteSystem
    from hierstl.ttlt import BackwardModel, construct_abstract, construct_concrete

    def step(x, u, *w):
        return x + u

    def output(x):
        return x

    abstract = AbstractSystem(step, output, BOX, 2, 2, 2)
    concrete = ConcreteSystem(step, output, BOX, W, 2, 2, 2, 2)
    phi = parse("F[0,3] S", predicates=REGIONS)
    with expect(TypeError, "the abstract system has no affine dynamics",
                "AbstractSystem.from_affine", "z⁺ = A z + B v + c"):
        BackwardModel.from_abstract(abstract)
    with expect(TypeError, "the concrete system has no affine dynamics",
                "ConcreteSystem.from_affine", "x⁺ = A x + B u + E w + c + p(x)"):
        construct_concrete(concrete, phi)
    with expect(TypeError, "AbstractSystem.from_affine"):
        construct_abstract(abstract, phi)
