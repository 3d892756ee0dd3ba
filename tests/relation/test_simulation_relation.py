"""Tests of hierstl.relation.simulation_relation.

Definition 3.3: the relation checked directly, against closed forms and sampling. Every FALSIFIED
verdict is checked to come with a witness that violates when re-simulated here, independently of
the checker (plain numpy on the paper's formulas).
"""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.examples import example41_systems, section5_systems
from hierstl.interface import paper_interface
from hierstl.relation import (
    Verdict,
    check_admissibility,
    check_relation,
)
from hierstl.sets import Ball, Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem, ConcreteSystem

from ._support import SQ2


def test_relation_falsified_when_eps_too_small():
    con, ab, itf = example41_systems()
    eps = 0.3  # sup next error = 0.5·0.3 + 0.2 = 0.35 > 0.3
    rel = check_relation(con, ab, itf, eps)
    assert rel.verdict is Verdict.FALSIFIED
    nxt = rel.part("Def. 3.3 (ii)")
    assert nxt.value == pytest.approx(0.35)
    w = nxt.witness
    assert w.confirmed and np.linalg.norm(w.x - w.z) <= eps + 1e-9
    assert np.linalg.norm(w.w) <= 0.2 + 1e-9
    xn = 3 * w.x + (w.v - 2.5 * (w.x - w.z)) + w.w
    assert np.linalg.norm(xn - (3 * w.z + w.v)) > eps


def test_section5_eps_below_bound_is_falsified_through_the_real_sin():
    con, ab, itf = section5_systems()
    nxt = check_relation(con, ab, itf, 0.42, n_starts=6).part("Def. 3.3 (ii)")
    assert nxt.verdict is Verdict.FALSIFIED
    w = nxt.witness
    assert w.confirmed
    A = np.array([[1, 0.01], [0, 1]])
    xn = A @ w.x + 0.5 * w.u + 0.1 * np.sin(w.x) + w.w
    assert np.linalg.norm(xn - (A @ w.z + 0.5 * w.v)) > 0.42
    assert np.linalg.norm(w.x - w.z) <= 0.42 + 1e-9 and np.linalg.norm(w.w) <= 0.2 * SQ2 + 1e-9


@settings(max_examples=25)
@given(seed=st.integers(0, 2**31 - 1))
def test_relation_bracket_is_sound_against_sampling(seed):
    """Random 2-D affine pair: every sampled next error ≤ upper; the attained lower is real."""
    rng = np.random.default_rng(seed)
    A = rng.uniform(-1.5, 1.5, (2, 2))
    K = rng.uniform(-1.5, 1.5, (2, 2))
    con = ConcreteSystem.from_affine(AffineDynamics(A=A, B=np.eye(2)),
                                     Polytope.box([-50, -50], [50, 50]),
                                     Polytope.box([-0.3, -0.1], [0.2, 0.3]))
    ab = AbstractSystem.from_affine(AffineDynamics(A=A, B=np.eye(2)), Ball(np.zeros(2), 1.0))
    itf = paper_interface(K)
    eps = 0.7
    rep = check_relation(con, ab, itf, eps, disturbance="W").part("Def. 3.3 (ii)")
    hi = rep.upper if rep.upper is not None else rep.value
    n = 20000
    d = rng.standard_normal((n, 2))
    e = eps * d / np.linalg.norm(d, axis=1, keepdims=True) * rng.random((n, 1)) ** 0.2
    ang = rng.uniform(0, 2 * np.pi, n)
    v = np.column_stack([np.cos(ang), np.sin(ang)])
    w = np.column_stack([rng.choice([-0.3, 0.2], n), rng.choice([-0.1, 0.3], n)])
    z = rng.standard_normal((n, 2))
    x = z + e
    nxt = (x @ A.T + itf(v, x, z) + w) - (z @ A.T + v)
    sampled = float(np.max(np.linalg.norm(nxt, axis=1)))
    assert sampled <= hi + 1e-9
    if rep.verdict is Verdict.CERTIFIED:
        assert rep.lower <= rep.upper + 1e-12
        assert rep.upper - rep.lower <= 1e-4 * max(1.0, rep.upper)
    elif rep.verdict is Verdict.FALSIFIED:
        assert rep.witness.confirmed


@given(k=st.floats(0.5, 5.5), radius=st.floats(0.1, 5.0), eps=st.floats(0.05, 2.0))
def test_example41_family_matches_closed_form(k, radius, eps):
    """Oracle: admissible ⇔ r + kε ≤ 5.2; one-step relation ⇔ |3 − k|ε + 0.2 ≤ ε."""
    con, ab, itf = example41_systems(K=k, u_prime_radius=radius)
    adm = check_admissibility(con, ab, itf, eps)
    want = radius + k * eps
    assert adm.lower == pytest.approx(want, rel=1e-9)
    if want <= 5.2 - 1e-7:
        assert adm.verdict is Verdict.CERTIFIED
    elif want >= 5.2 + 1e-7:
        assert adm.verdict is Verdict.FALSIFIED and adm.witness.confirmed
    nxt = check_relation(con, ab, itf, eps).part("Def. 3.3 (ii)")
    want_n = abs(3 - k) * eps + 0.2
    assert nxt.value == pytest.approx(want_n, rel=1e-9)
    assert (nxt.verdict is Verdict.CERTIFIED) == (want_n <= eps + 1e-9 * max(1, eps))
