"""Bad input to hierstl.systems (constructors, AffineDynamics, simulate).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, BOX3, FAILED, HALF_PLANE, W, expect, f_sum, h_identity

from hierstl.sets import Polytope, PolytopeUnion
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem, ConcreteSystem


@pytest.fixture(scope="module")
def concrete():
    return ConcreteSystem(f_sum, h_identity, BOX, W, 2, 2, 2, 2)


@pytest.mark.parametrize(
    ("kwargs", "exc", "fragments"),
    [
        ({"U": BOX3}, ValueError, ("argument U", "dimension 3, expected 2")),
        ({"U": HALF_PLANE}, ValueError,
         ("argument U", "unbounded in direction(s) -e_0, +e_1, -e_1")),
        ({"W": Polytope(np.array([[1.0, 0], [-1, 0]]), np.array([-1.0, -1.0]))}, ValueError,
         ("argument W", "empty")),
        ({"U": PolytopeUnion((BOX,))}, TypeError, ("argument U", "PolytopeUnion")),
        ({"W": "W"}, TypeError, ("argument W", "str")),
        ({"n_x": 0}, ValueError, ("argument n_x", "positive integer")),
        ({"n_u": 2.0}, ValueError, ("argument n_u", "positive integer")),
        ({"f": 3}, TypeError, ("arguments f and h",)),
        ({"f": lambda x, u, w: x[..., :1]}, ValueError, ("f returned", "(2, 1)", "(2, 2)")),
        ({"f": lambda x, u, w: x @ np.ones((3, 3))}, ValueError, ("f", FAILED)),
        ({"h": lambda x: "y"}, TypeError, ("h returned str",)),
        ({"sampling_period": 0}, ValueError, ("argument sampling_period",)),
        ({"sampling_period": np.nan}, ValueError, ("argument sampling_period",)),
        ({"sampling_period": [0, 1, 1, 2]}, ValueError, ("sampling_period", "strictly")),
    ],
)
def test_concrete_system_constructor(kwargs, exc, fragments):
    args = {"f": f_sum, "h": h_identity, "U": BOX, "W": W, "n_x": 2, "n_u": 2, "n_w": 2, "n_y": 2}
    args.update(kwargs)
    with expect(exc, *fragments):
        ConcreteSystem(**args)


@pytest.mark.parametrize(
    ("kwargs", "exc", "fragments"),
    [
        ({"V": BOX3}, ValueError, ("argument V", "dimension 3")),
        ({"V": HALF_PLANE}, ValueError, ("argument V", "unbounded")),
        ({"kappa": lambda z: z[..., :1]}, ValueError, ("kappa returned", "(2, 1)")),
        ({"g": lambda z, v: z @ np.ones((3, 3))}, ValueError, ("g", FAILED)),
        ({"n_z": -1}, ValueError, ("argument n_z",)),
    ],
)
def test_abstract_system_constructor(kwargs, exc, fragments):
    args = {"g": lambda z, v: z + v, "kappa": h_identity, "V": BOX, "n_z": 2, "n_v": 2, "n_y": 2}
    args.update(kwargs)
    with expect(exc, *fragments):
        AbstractSystem(**args)


def test_affine_dynamics_constructor():
    with expect(ValueError, "argument A", "square"):
        AffineDynamics(np.ones((2, 3)), np.eye(2))
    with expect(ValueError, "argument B", "2 rows"):
        AffineDynamics(np.eye(2), np.eye(3))
    with expect(ValueError, "argument A", "NaN"):
        AffineDynamics(np.array([[np.nan, 0.0], [0.0, 1.0]]), np.eye(2))
    with expect(ValueError, "argument C", "2 columns"):
        AffineDynamics(np.eye(2), np.eye(2), C=np.eye(3))
    with expect(ValueError, "argument nonlinearity_bound", "required"):
        AffineDynamics(np.eye(2), np.eye(2), nonlinearity=np.sin)
    with expect(ValueError, "argument nonlinearity_bound", "outside the bound"):
        AffineDynamics(np.eye(2), np.eye(2), nonlinearity=np.sin,
                       nonlinearity_bound=Polytope.box([-0.5, -0.5], [0.5, 0.5]))
    with expect(TypeError, "argument dyn"):
        ConcreteSystem.from_affine("x", BOX, W)
    with expect(ValueError, "argument dyn", "deterministic"):
        AbstractSystem.from_affine(AffineDynamics(np.eye(2), np.eye(2), nonlinearity=np.sin,
                                                  nonlinearity_bound=BOX), BOX)


@pytest.mark.parametrize(
    ("call", "exc", "fragments"),
    [
        (lambda s: s.simulate(np.zeros(3), 3, np.zeros((3, 2))), ValueError,
         ("argument x0", "length 2", "(3,)")),
        (lambda s: s.simulate(np.array([np.nan, 0]), 3, np.zeros((3, 2))), ValueError,
         ("argument x0", "non-finite", "(0,)")),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((2, 2))), ValueError,
         ("argument inputs", "(3, 2)")),
        (lambda s: s.simulate(np.zeros(2), 3, 2 * np.ones((3, 2))), ValueError,
         ("input u at run 0, step 0", "not in U")),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((3, 2)), np.ones((3, 2))), ValueError,
         ("argument disturbances", "run 0, step 0", "not in W")),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((3, 2)), "gauss"), ValueError,
         ("argument kind", "'gauss'")),
        (lambda s: s.simulate(np.zeros(2), 0, np.zeros((3, 2))), ValueError,
         ("argument n_steps",)),
        (lambda s: s.simulate(np.zeros(2), 3, lambda k, x: np.zeros(3)), ValueError,
         ("input law returned shape (3,) at step 0",)),
        (lambda s: s.simulate(np.zeros(2), 3, lambda k, x: x @ np.ones((3, 3))), ValueError,
         ("input law (step 0)", FAILED)),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((3, 2)), seed=-1), ValueError,
         ("argument seed",)),
        (lambda s: s.simulate(np.zeros((4, 2)), 3, np.zeros((3, 3, 2))), ValueError,
         ("argument inputs", "(4, 3, 2)")),
        (lambda s: s.step(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros(2)), ValueError,
         ("arguments x, u, w", "do not broadcast")),
        (lambda s: s.step(np.zeros(3), np.zeros(2), np.zeros(2)), ValueError,
         ("argument x", "length 2")),
    ],
)
def test_simulation_inputs(concrete, call, exc, fragments):
    with expect(exc, *fragments):
        call(concrete)


def test_a_diverging_map_names_the_step():
    blow_up = ConcreteSystem(lambda x, u, w: 1e200 * x + u, h_identity, BOX, W, 2, 2, 2, 2)
    with np.errstate(over="ignore"), expect(ValueError, "simulation step 1",
                                            "f returned a non-finite value"):
        blow_up.simulate(np.ones(2), 3, np.zeros((3, 2)), "zero")
