"""Tests of hierstl.interface: u_v(v, x, z), the paper's interface and the closed loop."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.examples import example41_systems, section5_systems
from hierstl.interface import (
    AffineInterface,
    ControlInterface,
    check_interface_dims,
    paper_interface,
    simulate_closed_loop,
)


def test_affine_interface_formula():
    rng = np.random.default_rng(0)
    R, Q, K, P = (rng.standard_normal(s) for s in ((2, 1), (2, 1), (2, 3), (3, 1)))
    itf = AffineInterface(R, Q, K, P)
    v, x, z = rng.standard_normal((5, 1)), rng.standard_normal((5, 3)), rng.standard_normal((5, 1))
    want = np.array([R @ v[i] + Q @ z[i] - K @ (x[i] - P @ z[i]) for i in range(5)])
    np.testing.assert_allclose(itf(v, x, z), want)
    Rs, L = itf.stacked()
    np.testing.assert_allclose(itf(v, x, z), v @ Rs.T + np.hstack([x, z]) @ L.T)
    assert (itf.n_v, itf.n_x, itf.n_z, itf.n_u) == (1, 3, 1, 2)


def test_paper_interface():
    itf = paper_interface(2.5, 2)
    np.testing.assert_allclose(itf([1.0, 0.0], [1.0, 1.0], [0.0, 0.0]), [-1.5, -2.5])
    # broadcasting one v against a batch of states
    out = itf(np.zeros(2), np.ones((4, 2)), np.zeros((4, 2)))
    assert out.shape == (4, 2)
    with pytest.raises(ValueError, match="argument dim"):
        paper_interface(2.5)
    with pytest.raises(ValueError, match="square gain"):
        paper_interface(np.ones((2, 3)))
    with pytest.raises(ValueError, match="argument x must have a last axis of length 2"):
        itf(np.zeros(2), np.zeros(3), np.zeros(2))


def test_control_interface_validates_output():
    bad = ControlInterface(lambda v, x, z: v[..., :1], 2, 2, 2, 2, name="bad")
    with pytest.raises(ValueError, match="interface bad returned shape"):
        bad(np.zeros(2), np.zeros(2), np.zeros(2))
    nan = ControlInterface(lambda v, x, z: v * np.nan, 2, 2, 2, 2)
    with pytest.raises(ValueError, match="non-finite"):
        nan(np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="do not broadcast"):
        paper_interface(1.0, 2)(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros(2))


def test_interface_dimension_mismatch_is_named():
    con, ab, _ = example41_systems()
    with pytest.raises(ValueError, match="argument interface: n_v = 3 .* needs n_v = 2"):
        check_interface_dims(paper_interface(1.0, 3), con, ab)
    with pytest.raises(TypeError, match="argument interface"):
        check_interface_dims(lambda v, x, z: v, con, ab)


@given(seed=st.integers(0, 2**31 - 1))
def test_example41_closed_loop_keeps_error_and_inputs(seed):
    """Oracle: e⁺ = 0.5 e + w, so ‖e_k‖ ≤ 0.5 for ‖e_0‖ ≤ 0.5, and ‖u‖ ≤ 3.95 + 2.5·0.5."""
    con, ab, itf = example41_systems()
    rng = np.random.default_rng(seed)
    n, T = 20, 10
    ang = rng.uniform(0, 2 * np.pi, (n, T))
    v = 3.95 * np.stack([np.cos(ang), np.sin(ang)], -1)
    z0 = rng.standard_normal((n, 2))
    d = rng.standard_normal((n, 2))
    x0 = z0 + 0.5 * d / np.linalg.norm(d, axis=1, keepdims=True)
    cl = simulate_closed_loop(con, ab, itf, x0, z0, v, "extreme", seed=seed)
    assert cl.output_error.shape == (n, T + 1)
    assert cl.max_output_error <= 0.5 + 1e-9
    assert np.all(np.linalg.norm(cl.concrete.u, axis=-1) <= 5.2 + 1e-9)
    e = cl.concrete.x - cl.abstract.z
    np.testing.assert_allclose(e[:, 1:], 0.5 * e[:, :-1] + cl.concrete.w, atol=1e-7)


def test_section5_closed_loop_inputs_stay_in_U():
    con, ab, itf = section5_systems()
    rng = np.random.default_rng(5)
    v = rng.choice([-2.2, 2.2], size=(50, 30, 2))
    cl = simulate_closed_loop(con, ab, itf, np.full((50, 2), 0.3), np.zeros((50, 2)), v,
                              "extreme", seed=5)
    assert cl.max_output_error <= 0.6
    assert np.all(np.abs(cl.concrete.u) <= 3.5)
