"""The unicycle under a single-integrator abstraction: exact certificate, attained suprema, the
generic relation checker as an independent witness, and the closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq

from hierstl.examples.double_integrator import double_integrator, single_integrator
from hierstl.examples.unicycle import (
    certify_unicycle,
    unicycle,
    unicycle_interface,
    unicycle_scenario,
)
from hierstl.relation import Verdict, check_relation


@pytest.fixture(scope="module")
def scen():
    return unicycle_scenario()


@pytest.fixture(scope="module", params=[1.0, 0.6])
def pair(request):
    """(Σ, Σ′, u_v, k, ε) at the smallest certified ε of gain k (rounded up)."""
    k = request.param
    con, ab = unicycle(), single_integrator(2, 0.5, 1.0)
    eps = math.ceil(certify_unicycle(con, ab, 1.0, k).min_eps * 1000) / 1000
    return con, ab, unicycle_interface(con, k), k, eps


def _next_error(con, ab, itf, x, z, v, w):
    u = itf(v, x, z)
    return np.linalg.norm(con.output(con.step(x, u, w)) - ab.output(ab.step(z, v)), axis=-1), u


def test_nominal_step_is_exact(pair):
    """With w = 0 the next error is exactly (1 − k) e: the inversion is exact."""
    con, ab, itf, k, eps = pair
    rng = np.random.default_rng(1)
    th = rng.uniform(-np.pi, np.pi, 500)
    e = rng.uniform(-1, 1, (500, 2))
    e *= eps * rng.uniform(0, 1, (500, 1)) / np.linalg.norm(e, axis=1, keepdims=True)
    z = rng.uniform(0, 10, (500, 2))
    r = np.stack((np.cos(th), np.sin(th)), axis=1)
    x = np.column_stack((z + e - con.lookahead * r, th))
    v = rng.uniform(-1, 1, (500, 2))
    u = itf(v, x, z)
    e_next = con.output(con.step(x, u, np.zeros((500, 3)))) - ab.output(ab.step(z, v))
    assert np.allclose(e_next, (1 - k) * e, atol=1e-12)


@given(st.floats(-np.pi, np.pi), st.floats(0, 1), st.floats(-np.pi, np.pi),
       st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
       st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)))
def test_certificate_is_sound(th, rad, ang, v, w):
    """Every state of the ε-set, v ∈ U′ and w ∈ W stay within the certified bounds."""
    con, ab = unicycle(), single_integrator(2, 0.5, 1.0)
    k = 1.0
    cert = certify_unicycle(con, ab, 0.14, k)
    e = 0.14 * rad * np.array([np.cos(ang), np.sin(ang)])
    z = np.array([5.0, 5.0])
    x = np.array([*(z + e - con.lookahead * np.array([np.cos(th), np.sin(th)])), th])
    wv = np.array(w) * np.array([0.05, 0.05, 0.05])
    nxt, u = _next_error(con, ab, unicycle_interface(con, k), x, z, np.array(v), wv)
    assert nxt <= cert.next_error + 1e-12
    assert abs(u[0]) <= cert.speed_sup + 1e-12 and abs(u[1]) <= cert.turn_sup + 1e-12


def test_suprema_are_attained(pair):
    """The closed-form suprema are reached by constructed states (so they are exact)."""
    con, ab, itf, k, eps = pair
    cert = certify_unicycle(con, ab, eps, k)
    ell, tau = con.lookahead, con.tau
    z = np.array([3.0, 4.0])
    d = np.array([1.0, 1.0]) / math.sqrt(2)  # the corner direction of U′ and of the w_p box
    # inputs: δ = τ v − k e of norm Δ along d, heading along d (|s| max) or across it (|ω| max)
    v = np.array([1.0, 1.0])
    e = -eps * d
    for th, which in ((math.atan2(d[1], d[0]), 0), (math.atan2(d[1], d[0]) - math.pi / 2, 1)):
        x = np.array([*(z + e - ell * np.array([math.cos(th), math.sin(th)])), th])
        u = itf(v, x, z)
        target = cert.speed_sup if which == 0 else cert.turn_sup
        assert abs(u[which]) == pytest.approx(target, rel=1e-12)
    # next error: e, the corner of the w_p box and the heading term all along d
    w = np.array([0.05, 0.05, 0.05])
    e = eps * d * (1.0 if k <= 1 else -1.0)
    phi_target = math.atan2(d[1], d[0]) - math.pi / 2 - w[2] / 2  # n(φ + w_θ/2) = d

    def heading_after(th: float) -> float:
        x = np.array([*(z + e - ell * np.array([math.cos(th), math.sin(th)])), th])
        return th + tau * itf(np.zeros(2), x, z)[1] - phi_target

    th = brentq(heading_after, phi_target - 1.5, phi_target + 1.5, xtol=1e-15)
    x = np.array([*(z + e - ell * np.array([math.cos(th), math.sin(th)])), th])
    nxt, _ = _next_error(con, ab, itf, x, z, np.zeros(2), w)
    assert nxt == pytest.approx(cert.next_error, rel=1e-9)


def test_generic_checker_agrees(pair):
    """The counterexample search of check_relation finds the certified worst case: no
    violation at the certified ε, a confirmed witness just below the smallest ε."""
    con, ab, itf, k, eps = pair
    cert = certify_unicycle(con, ab, eps, k)
    assert cert.certified
    ok = check_relation(con, ab, itf, eps, disturbance="W", n_starts=6)
    assert ok.verdict is not Verdict.FALSIFIED
    assert ok.parts[0].verdict is Verdict.CERTIFIED  # z₀ = h(x₀)
    worst = ok.parts[2].value
    assert worst <= cert.next_error + 1e-9 and worst >= cert.next_error - 1e-3
    low = 0.95 * cert.min_eps
    assert not certify_unicycle(con, ab, low, k).relation
    bad = check_relation(con, ab, itf, low, disturbance="W", n_starts=6)
    assert bad.parts[2].verdict is Verdict.FALSIFIED and bad.parts[2].witness.confirmed


def test_inadmissible_and_undefined_are_reported():
    con = unicycle(s_max=1.0)
    ab = single_integrator(2, 0.5, 1.0)
    cert = certify_unicycle(con, ab, 0.14)
    assert cert.relation and not cert.admissible and cert.input_margin < 0
    short = unicycle(lookahead=0.5)  # Δ = τ√2 + ε > ℓ: the target can be out of reach
    c2 = certify_unicycle(short, ab, 0.14)
    assert not c2.defined and not c2.admissible and "undefined" in str(c2)


@pytest.mark.parametrize("kind", ["uniform", "extreme"])
def test_closed_loop_satisfies_phi(scen, kind):
    res = scen.run(100, disturbances=kind, seed=3)
    assert res.all_satisfied and res.precision_kept and res.inputs_admissible
    assert float(res.concrete.max_error.max()) <= scen.certificate.next_error + 1e-9
    assert float(res.concrete.rho.min()) > 0


def test_bad_inputs():
    ab = single_integrator(2, 0.5, 1.0)
    with pytest.raises(ValueError, match="unicycle"):
        unicycle_interface(double_integrator(2))
    with pytest.raises(ValueError, match="gain"):
        unicycle_interface(unicycle(), gain=2.5)
    with pytest.raises(ValueError, match="single integrator"):
        certify_unicycle(unicycle(), single_integrator(2, 0.25, 1.0), 0.2)
    with pytest.raises(ValueError, match="w_heading"):
        unicycle(w_heading=4.0)
    with pytest.raises(ValueError, match="eps"):
        certify_unicycle(unicycle(), ab, -1.0)


def test_certificate_renders_every_field_as_html(scen):
    import dataclasses

    cert = scen.certificate
    markup = cert._repr_html_()
    assert markup.count("<tr>") == len(dataclasses.fields(cert)) + 1  # header + one per field
    assert f"{cert.next_error:.6g}" in markup and f"{cert.min_eps:.6g}" in markup
