"""The double-integrator example: systems, the tracking certificate, the Section V-like task."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete

from hierstl.examples.double_integrator import (
    certify_tracking,
    design_tracking_interface,
    double_integrator,
    double_integrator_scenario,
    single_integrator,
)
from hierstl.interface import AffineInterface, simulate_closed_loop
from hierstl.milp import MilpHierarchicalController, milp_initialize
from hierstl.relation import Verdict, check_relation


@pytest.fixture(scope="module")
def pair():
    c = double_integrator(2)
    a = single_integrator(2, speed=1.0)
    return c, a, design_tracking_interface(c, a)


@pytest.fixture(scope="module")
def scenario():
    return double_integrator_scenario()


@pytest.mark.parametrize("dims", [1, 2, 3])
def test_exact_zoh_discretization(dims):
    tau = 0.25
    sys = double_integrator(dims, tau=tau)
    Ac = np.block([[np.zeros((dims, dims)), np.eye(dims)], [np.zeros((dims, 2 * dims))]])
    Bc = np.vstack([np.zeros((dims, dims)), np.eye(dims)])
    Ad, Bd, *_ = cont2discrete((Ac, Bc, np.eye(2 * dims), np.zeros((2 * dims, dims))), tau)
    np.testing.assert_allclose(sys.affine.A, Ad, atol=1e-12)
    np.testing.assert_allclose(sys.affine.B, Bd, atol=1e-12)
    assert (sys.n_x, sys.n_u, sys.n_y) == (2 * dims, dims, dims)


def _worst_sequence(concrete, abstract, itf, axis, T):
    """Inputs v ∈ U′ and disturbances w ∈ W maximizing (y_T − q_T)_axis: at lag i pick the
    vertices maximizing (A_K^i)ᵀ c · d (the support-function argmax)."""
    A, B = concrete.affine.A, concrete.affine.B
    AK = A - B @ itf.K
    G = B @ itf.R - itf.P @ abstract.affine.B
    Vv, Vw = abstract.V.vertices(), concrete.W.vertices()
    c = concrete.affine.C[axis]
    v = np.empty((T, abstract.n_v))
    w = np.empty((T, concrete.n_w))
    M = np.eye(A.shape[0])
    for i in range(T):
        row = M.T @ c
        v[T - 1 - i] = Vv[np.argmax(Vv @ (G.T @ row))]
        w[T - 1 - i] = Vw[np.argmax(Vw @ row)]
        M = AK @ M
    return v, w


def test_certificate_is_attained_by_a_worst_case_run(pair):
    c, a, design = pair
    cert = design.certificate
    assert cert.admissible and cert.product_exact and cert.spectral_radius < 1
    T = 60
    v, w = _worst_sequence(c, a, design.interface, 0, T)
    run = simulate_closed_loop(c, a, design.interface, np.zeros(4), np.zeros(2), v[None],
                               w[None], n_runs=1)
    err = run.concrete.y[0, -1] - run.abstract.q[0, -1]
    assert err[0] == pytest.approx(cert.eps_per_output[0], rel=1e-9)
    assert np.all(run.concrete.input_in_U)


def test_certificate_bounds_random_extreme_runs(pair):
    c, a, design = pair
    cert = design.certificate
    rng = np.random.default_rng(3)
    n, T = 64, 120
    v = rng.choice([-1.0, 1.0], size=(n, T, 2))
    run = simulate_closed_loop(c, a, design.interface, np.zeros(4), np.zeros(2), v, "extreme",
                               n_runs=n, seed=4)
    assert run.max_output_error <= cert.eps + 1e-12
    assert run.max_output_error >= 0.8 * cert.eps  # bang-bang inputs come close
    u = run.concrete.u
    assert np.max(np.abs(u)) <= 4.0 and np.all(run.concrete.input_in_U)
    worst_u = np.max(cert.worst_facet_values)
    assert np.max(np.abs(u)) <= worst_u + 1e-12


def test_initial_error_box_enlarges_the_bound(pair):
    c, a, design = pair
    base = design.certificate
    cert = certify_tracking(c, a, design.interface, initial_error=[0.05, 0.05, 0.2, 0.2])
    assert cert.eps > base.eps
    rng = np.random.default_rng(0)
    e0 = rng.uniform(-1, 1, (32, 4)) * np.array([0.05, 0.05, 0.2, 0.2])
    v = rng.choice([-1.0, 1.0], size=(32, 80, 2))
    run = simulate_closed_loop(c, a, design.interface, e0, np.zeros((32, 2)), v, "extreme",
                               n_runs=32, seed=1)
    assert run.max_output_error <= cert.eps + 1e-12


def test_literal_definition_33_fails_for_this_pair(pair):
    """The output ε-set leaves the velocity free: the checker refutes Def. 3.3 with a witness
    that really violates (this is why the example certifies the reachable-error relation)."""
    c, a, design = pair
    rep = check_relation(c, a, design.interface, 0.5)
    assert rep.verdict is Verdict.FALSIFIED
    text = str(rep)
    assert "unconstrained" in text and "confirmed" in text


def test_scenario_closed_loop_with_ttlt(scenario):
    sc = scenario.scenario
    bound = scenario.design.certificate.eps
    assert bound <= sc.eps < bound + 0.01
    assert np.allclose(scenario.x0, [2, 2, 0, 0])
    for kind in ("uniform", "extreme"):
        res = scenario.run(100, disturbances=kind, seed=7)
        assert res.all_satisfied and res.precision_kept and res.inputs_admissible
        assert res.concrete.n_runs == 100
        assert res.abstract.rho_eps >= 0


def test_scenario_closed_loop_with_milp(scenario):
    sc = scenario.scenario
    prog = milp_initialize(sc.abstract, sc.formula, sc.eps, terminal="hold",
                           objective="feasibility", input_weight=0.0, initial_set=sc.z0)
    ctrl = MilpHierarchicalController(prog, sc.concrete, sc.abstract, sc.interface)
    res = scenario.run(50, disturbances="extreme", seed=2, controller=ctrl)
    assert res.all_satisfied and res.precision_kept and res.inputs_admissible
    assert res.abstract.rho_eps >= 1e-6 - 1e-8


def test_bad_inputs(pair):
    c, a, design = pair
    with pytest.raises(ValueError, match="dims"):
        double_integrator(0)
    with pytest.raises(ValueError, match="tau"):
        double_integrator(2, tau=-1.0)
    with pytest.raises(ValueError, match="speed"):
        single_integrator(2, speed=0.0)
    zero = AffineInterface(np.eye(2), np.zeros((2, 2)), np.zeros((2, 4)), design.interface.P)
    with pytest.raises(ValueError, match="not Schur stable"):
        certify_tracking(c, a, zero)
    withq = AffineInterface(np.eye(2), np.eye(2), design.interface.K, design.interface.P)
    with pytest.raises(ValueError, match="Q must be 0"):
        certify_tracking(c, a, withq)
    badp = AffineInterface(np.eye(2), np.zeros((2, 2)), design.interface.K,
                           np.vstack([np.eye(2), np.eye(2)]))
    with pytest.raises(ValueError, match="A P != P F"):
        certify_tracking(c, a, badp)
    with pytest.raises(ValueError, match="no admissible design"):
        design_tracking_interface(double_integrator(2, a_max=0.2), a)
