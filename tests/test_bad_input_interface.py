"""Bad input to hierstl.interface.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import FAILED, expect

from hierstl.examples import section5_systems
from hierstl.interface import (
    AffineInterface,
    ControlInterface,
    check_interface_dims,
    paper_interface,
    simulate_closed_loop,
)


@pytest.fixture(scope="module")
def sigma():
    """Σ, Σ′ and the paper's interface of Section V."""
    return section5_systems()


def _ci(fn):
    return ControlInterface(fn, 2, 2, 2, 2, name="bad")


@pytest.mark.parametrize(
    ("fn", "args", "exc", "fragments"),
    [
        (lambda v, x, z: v[..., :1], None, ValueError, ("interface bad returned shape (1,)",
                                                         "expected (2,)")),
        (lambda v, x, z: v * np.nan, None, ValueError, ("interface bad", "non-finite")),
        (lambda v, x, z: "u", None, TypeError, ("interface bad returned str",)),
        (lambda v, x, z: v @ np.ones((3, 3)), None, ValueError, ("interface bad", FAILED)),
        (lambda v, x, z: v, (np.zeros(3), np.zeros(2), np.zeros(2)), ValueError,
         ("argument v", "length 2")),
        (lambda v, x, z: v, (np.zeros((3, 2)), np.zeros((4, 2)), np.zeros(2)), ValueError,
         ("arguments v, x, z", "do not broadcast")),
    ],
)
def test_interfaces_returning_wrong_shapes(fn, args, exc, fragments):
    args = args or (np.zeros(2), np.zeros(2), np.zeros(2))
    with expect(exc, *fragments):
        _ci(fn)(*args)


def test_interface_constructors(sigma):
    con, ab, itf = sigma
    with expect(ValueError, "argument P", "2 rows"):
        AffineInterface(np.eye(2), np.zeros((2, 2)), np.eye(2), np.eye(3))
    with expect(ValueError, "argument K", "square gain"):
        paper_interface(np.ones((2, 3)))
    with expect(ValueError, "argument dim"):
        paper_interface(2.0)
    with expect(ValueError, "argument interface", "n_v = 3", "n_v = 2"):
        check_interface_dims(paper_interface(1.0, 3), con, ab)
    with expect(TypeError, "argument interface", "function"):
        check_interface_dims(lambda v, x, z: v, con, ab)


@pytest.mark.parametrize(
    ("change", "exc", "fragments"),
    [
        ({"v": lambda k, z: z}, TypeError, ("argument v", "array")),
        ({"v": np.zeros((3, 3))}, ValueError, ("argument v", "length 2")),
        ({"v": np.zeros(2)}, ValueError, ("argument v", "(T, 2)")),
        ({"v": np.full((3, 2), np.nan)}, ValueError, ("argument v", "non-finite")),
        ({"x0": np.zeros(3)}, ValueError, ("argument x0", "length 2")),
        ({"x0": np.zeros((3, 2)), "z0": np.zeros((4, 2))}, ValueError, ("argument z0", "4 runs")),
        ({"interface": _ci(lambda v, x, z: v[..., :1])}, ValueError,
         ("step 0", "interface bad returned shape")),
        ({"v": 5 * np.ones((3, 2))}, ValueError, ("abstract input v at run 0, step 0",)),
    ],
)
def test_simulate_closed_loop_inputs(sigma, change, exc, fragments):
    con, ab, itf = sigma
    args = {"interface": itf, "x0": np.zeros(2), "z0": np.zeros(2), "v": np.zeros((3, 2))}
    args.update(change)
    with expect(exc, *fragments):
        simulate_closed_loop(con, ab, args["interface"], args["x0"], args["z0"], args["v"])


# ================================================================================================
# hierstl.relation
