"""Bad input to hierstl.sets polytopes (and the set constructors).

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, BOX3, HALF_PLANE, expect

from hierstl.sets import Ball, Polytope, PolytopeUnion


@pytest.mark.parametrize(
    ("build", "fragments"),
    [
        (lambda: Polytope(np.ones(2), np.ones(2)), ("Polytope", "A must have shape (m, n)")),
        (lambda: Polytope(np.eye(2), np.ones(3)), ("Polytope", "b must have shape (2,)")),
        (lambda: Polytope(np.eye(2), np.array([1.0, np.nan])), ("Polytope", "b is NaN", "1")),
        (lambda: Polytope(np.array([[np.nan, 0.0], [0.0, 1.0]]), np.ones(2)),
         ("Polytope", "non-finite", "row 0")),
        (lambda: Polytope.box([1, 0], [0, 1]), ("box", "lo[0]", "hi[0]")),
        (lambda: Polytope.box([0, 0], [1, 1, 1]), ("box", "equal-length")),
        (lambda: Polytope.box([np.nan, 0], [1, 1]), ("box", "NaN")),
        (lambda: Polytope.from_vertices([1, 2, 3]), ("from_vertices", "shape (p, n)")),
        (lambda: Polytope.from_vertices([[0, 0], [1, np.nan], [0, 1]]),
         ("from_vertices", "point 1")),
        (lambda: Ball([0, 0], -1), ("Ball", "radius", ">= 0")),
        (lambda: Ball([np.nan, 0], 1), ("Ball", "center")),
        (lambda: Ball([0, 0], np.inf), ("Ball", "radius")),
    ],
)
def test_set_constructors_reject_bad_data(build, fragments):
    with expect((ValueError, TypeError), *fragments):
        build()


def test_unbounded_polyhedra_refuse_vertex_operations():
    with expect(ValueError, "vertices", "unbounded"):
        HALF_PLANE.vertices()
    with expect(ValueError, "sample", "unbounded"):
        HALF_PLANE.sample(3)


def test_set_queries_with_wrong_dimensions():
    with expect(ValueError, "contains", "(..., 2)"):
        BOX.contains(np.zeros(3))
    with expect(ValueError, "contains", "NaN"):
        BOX.contains(np.array([np.nan, 0.0]))
    with expect(ValueError, "support", "(k, 2)"):
        BOX.support(np.zeros(3))
    with expect(ValueError, "intersect", "dimension mismatch"):
        BOX.intersect(BOX3)
    with expect(ValueError, "PolytopeUnion", "piece 1"):
        PolytopeUnion((BOX, BOX3))


def test_sample_rejects_a_fractional_count():
    with expect((ValueError, TypeError), "sample", "n"):
        BOX.sample(2.5, 0)
