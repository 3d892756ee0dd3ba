"""The Section V scenario carries the paper's data and our fixed layout."""

from __future__ import annotations

import numpy as np

from hierstl.examples import section5
from hierstl.examples.section5 import LAYOUT
from hierstl.sets import Approximation


def test_paper_data():
    sc = section5()
    c, a = sc.concrete, sc.abstract
    assert np.allclose(c.affine.A, [[1, 0.01], [0, 1]]) and np.allclose(c.affine.B, 0.5 * np.eye(2))
    assert np.allclose(a.affine.A, c.affine.A) and np.allclose(a.affine.B, c.affine.B)
    assert np.allclose(c.U.bounds()[1], 3.5) and np.allclose(c.W.bounds()[1], 0.2)
    assert np.allclose(a.V.bounds()[1], 2.2)
    assert sc.eps == 0.6 and float(c.sampling_period) == 0.5 and sc.n_steps == 160
    assert np.allclose(sc.interface.K, [[2, 0.01], [0.01, 2]])
    x = np.array([[0.3, -1.2]])
    assert np.allclose(c.affine.p(x), 0.1 * np.sin(x))
    assert sc.text == "G[0,inf)(X & !O) & F[0,35] G[0,5] S1 & F[50,75] S2"


def test_layout_is_fixed_and_consistent():
    sc = section5()
    assert LAYOUT["X"] == ((0.0, 0.0), (20.0, 12.0))
    X, O = sc.regions["X"], sc.regions["O"]
    for name in ("O", "S1", "S2"):
        assert sc.regions[name].is_subset(X)
    for name in ("S1", "S2"):
        assert sc.regions[name].intersect(O).is_empty()
    tree = sc.initialize()
    assert tree.approximation is Approximation.EXACT
    assert tree.satisfiable_set().contains(sc.z0)
