"""The interface the set types share: one argument check and one numpydoc per query."""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect

from hierstl.sets import Ball, Polytope, PolytopeUnion

SETS = {
    "ball": Ball([0.5, 0.0], 1.0),
    "polytope": Polytope.box([-1.0, -1.0], [1.0, 1.0]),
    "polytope3": Polytope.box([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]).project([0, 1]),
    "union": PolytopeUnion((Polytope.box([-1.0, -1.0], [0.0, 0.0]),
                            Polytope.box([0.0, 0.0], [2.0, 1.0]))),
}


@pytest.mark.parametrize("name", sorted(SETS))
def test_closest_point_keeps_any_batch_shape(name):
    S = SETS[name]
    Y = np.random.default_rng(0).uniform(-3, 3, size=(4, 5, 2))
    X = S.closest_point(Y)
    assert X.shape == Y.shape
    flat = S.closest_point(Y.reshape(-1, 2))
    assert np.allclose(X.reshape(-1, 2), flat)
    assert np.allclose(S.closest_point(Y[0, 0]), flat[0])
    assert np.all(S.contains(X))


@pytest.mark.parametrize("name", sorted(SETS))
def test_every_set_refuses_the_same_bad_points_with_the_same_words(name):
    S = SETS[name]
    with expect(ValueError, "contains: points", "(..., 2)"):
        S.contains(np.zeros(3))
    with expect(ValueError, "contains: points", "NaN"):
        S.contains(np.array([np.nan, 0.0]))
    with expect(ValueError, "support: directions", "(k, 2)"):
        S.support(np.zeros((2, 2, 2)))
    with expect(ValueError, "support: directions", "finite"):
        S.support(np.array([np.inf, 0.0]))
    with expect(ValueError, "closest_point: points", "finite"):
        S.closest_point(np.array([np.inf, 0.0]))
    with expect(ValueError, "closest_point: points", "(..., 2)"):
        S.closest_point(np.zeros((3, 1)))


def test_an_empty_union_checks_its_arguments_too():
    U = PolytopeUnion((), dim=2)
    with expect(ValueError, "contains: points", "NaN"):
        U.contains(np.array([np.nan, 0.0]))
    with expect(ValueError, "support: directions", "(k, 2)"):
        U.support(np.zeros(3))
    assert U.support(np.eye(2)).tolist() == [-np.inf, -np.inf]


@pytest.mark.parametrize("cls", [Ball, Polytope, PolytopeUnion])
@pytest.mark.parametrize("method", ["contains", "support", "closest_point"])
def test_help_shows_the_shared_sections_under_the_own_summary(cls, method):
    doc = getattr(cls, method).__doc__
    first = doc.splitlines()[0]
    assert first and not first.startswith(("Parameters", " "))
    for section in ("Parameters\n----------", "Returns\n-------", "Raises\n------"):
        assert section in doc
