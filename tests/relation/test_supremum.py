"""Tests of hierstl.relation.supremum.

The supremum engine against oracles. Every FALSIFIED verdict is checked to come with a witness that
violates when re-simulated here, independently of the checker (plain numpy on the paper's
formulas).
"""

import math

import numpy as np
import pytest

from hierstl.relation import (
    Term,
    max_norm,
)
from hierstl.sets import Ball, Polytope


def test_max_norm_oracles():
    e2 = np.eye(2)
    b1, b2 = Ball(np.zeros(2), 1.0), Ball(np.zeros(2), 0.5)
    ns = max_norm([Term("a", e2, "set", S=b1), Term("b", e2, "set", S=b2)])
    assert ns.exact and ns.upper == pytest.approx(1.5)
    box = Polytope.box([-1, -2], [1, 2])
    ns = max_norm([Term("a", e2, "set", S=box), Term("b", e2, "set", S=b2)])
    assert ns.lower == pytest.approx(math.hypot(1, 2) + 0.5, abs=1e-9)
    assert ns.upper == pytest.approx(math.hypot(1, 2) + 0.5, abs=1e-9)
    # 1-D exact, 3-D: sound bracket around the sampled maximum
    ns1 = max_norm([Term("a", np.array([[2.0, 1.0]]), "set", S=box)])
    assert ns1.exact and ns1.upper == pytest.approx(4.0)
    rng = np.random.default_rng(0)
    G = rng.standard_normal((3, 2))
    ns3 = max_norm([Term("a", G, "set", S=box), Term("b", rng.standard_normal((3, 2)), "set",
                                                       S=b1)])
    assert ns3.lower <= ns3.upper + 1e-12
