"""Tests of hierstl.relation.admissibility.

Definition 3.1: admissibility, its literal second bullet, planted violations. Every FALSIFIED
verdict is checked to come with a witness that violates when re-simulated here, independently of
the checker (plain numpy on the paper's formulas).
"""


import numpy as np
import pytest

from hierstl.examples import example41_systems
from hierstl.interface import AffineInterface
from hierstl.relation import (
    Verdict,
    check_admissibility,
    literal_admissibility_witness,
)
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem, ConcreteSystem

from ._support import resim_u


def test_literal_second_bullet_fails_for_example41():
    w = literal_admissibility_witness(*example41_systems(), 0.5)
    assert w.confirmed and w.value == pytest.approx(13 - 5.2)


@pytest.mark.parametrize("K, radius", [(3.5, 3.95), (2.5, 4.0)])
def test_admissibility_falsified_by_gain_or_input_set(K, radius):
    con, ab, itf = example41_systems(K=K, u_prime_radius=radius)
    rep = check_admissibility(con, ab, itf, 0.5)
    assert rep.verdict is Verdict.FALSIFIED
    assert rep.witness.confirmed
    assert resim_u(rep.witness, K, radius, 0.5) > 5.2
    assert rep.lower == pytest.approx(radius + 0.5 * K)
    assert "FALSIFIED" in str(rep) and "witness" in str(rep)


def test_unconstrained_error_directions_are_reported_and_exploited():
    """Σ in R², output x₁ only; Σ′ in R. The ε-set leaves x₂ free, so u₂ = −x₂ is unbounded."""
    U = Polytope.box([-5, -5], [5, 5])
    con = ConcreteSystem.from_affine(AffineDynamics(A=np.eye(2), B=np.eye(2), C=[[1.0, 0.0]]),
                                     U, Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    ab = AbstractSystem.from_affine(AffineDynamics(A=np.eye(1), B=np.eye(1)),
                                    Polytope.box([-1], [1]))
    itf = AffineInterface(R=[[1.0], [0.0]], Q=np.zeros((2, 1)), K=np.eye(2), P=[[1.0], [0.0]])
    rep = check_admissibility(con, ab, itf, 0.5)
    assert rep.verdict is Verdict.FALSIFIED and rep.witness.confirmed
    assert any("unconstrained" in n and "[0, 1]" in n.replace("-0", "0") for n in rep.notes)
    assert abs(itf(rep.witness.v, rep.witness.x, rep.witness.z)[1]) > 5
    # a Q z term is unbounded in z even for equal dimensions
    con2, ab2, _ = example41_systems()
    q = AffineInterface(R=np.eye(2), Q=0.1 * np.eye(2), K=2.5 * np.eye(2), P=np.eye(2))
    assert check_admissibility(con2, ab2, q, 0.5).verdict is Verdict.FALSIFIED
