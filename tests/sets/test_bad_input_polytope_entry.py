"""Every bad argument of a :class:`~hierstl.sets.Polytope` constructor or method, in one list.

Each case is refused with a :class:`~hierstl.errors.HierstlError` subclass (an
``ArgumentError``/``ArgumentTypeError``/``ArgumentTooLargeError``, which also subclass
``ValueError``/``TypeError``/``MemoryError``) whose message names the argument — never a bare
builtin from inside NumPy (``Polytope.empty(0)`` was an ``IndexError``, a complex ``A`` was
silently truncated to its real part).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, expect

from hierstl.errors import (
    ArgumentError,
    ArgumentTooLargeError,
    ArgumentTypeError,
    HierstlError,
)
from hierstl.sets import Polytope

BAD_ARRAYS = {
    "None": (None, ArgumentTypeError, "None"),
    "string": ("abc", ArgumentTypeError, "numeric"),
    "complex": (np.array([1 + 1j, 2.0]), ArgumentTypeError, "complex"),
    "ragged": ([[1.0], [1.0, 2.0]], ArgumentTypeError, "numeric"),
    "object": (object(), ArgumentTypeError, "numeric"),
}

#: (label, call, exception, fragments the message must contain).
CASES = [
    *[(f"Polytope(A={k})", lambda v=v: Polytope(v, np.ones(2)), e, ("Polytope: A", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    *[(f"Polytope(b={k})", lambda v=v: Polytope(np.eye(2), v), e, ("Polytope: b", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    *[(f"box(lo={k})", lambda v=v: Polytope.box(v, [1.0, 1.0]), e, ("box", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    *[(f"from_vertices({k})", lambda v=v: Polytope.from_vertices(v), e, ("from_vertices", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    *[(f"contains({k})", lambda v=v: BOX.contains(v), e, ("contains", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    *[(f"translate({k})", lambda v=v: BOX.translate(v), e, ("translate", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    *[(f"affine_image({k})", lambda v=v: BOX.affine_image(v), e, ("affine_image", f))
      for k, (v, e, f) in BAD_ARRAYS.items()],
    ("Polytope(complex A)", lambda: Polytope(np.eye(2) * (1 + 1j), np.ones(2)),
     ArgumentTypeError, ("Polytope: A", "complex")),
    ("Polytope(A of shape (2, 0))", lambda: Polytope(np.zeros((2, 0)), np.ones(2)),
     ArgumentError, ("Polytope: A", "n >= 1")),
    ("Polytope(A=nan)", lambda: Polytope(np.array([[np.nan, 0.0], [0.0, 1.0]]), np.ones(2)),
     ArgumentError, ("Polytope: A", "non-finite")),
    ("Polytope(approximation=1)", lambda: Polytope(np.eye(2), np.ones(2), 1),
     ArgumentTypeError, ("approximation",)),
    ("empty(0)", lambda: Polytope.empty(0), ArgumentError, ("empty: argument dim", "positive")),
    ("empty(-3)", lambda: Polytope.empty(-3), ArgumentError, ("empty: argument dim",)),
    ("empty(2.5)", lambda: Polytope.empty(2.5), ArgumentError, ("empty: argument dim",)),
    ("empty(None)", lambda: Polytope.empty(None), ArgumentError, ("empty: argument dim",)),
    ("empty(10**12)", lambda: Polytope.empty(10**12), ArgumentTooLargeError,
     ("empty: argument dim", "TiB")),
    ("full(2**63)", lambda: Polytope.full(2**63), ArgumentTooLargeError, ("full: argument dim",)),
    ("full(0)", lambda: Polytope.full(0), ArgumentError, ("full: argument dim",)),
    ("full(-1)", lambda: Polytope.full(-1), ArgumentError, ("full: argument dim",)),
    ("full('abc')", lambda: Polytope.full("abc"), ArgumentError, ("full: argument dim",)),
    ("full(True)", lambda: Polytope.full(True), ArgumentError, ("full: argument dim",)),
    ("full(2, approximation='x')", lambda: Polytope.full(2, "x"), ArgumentTypeError,
     ("approximation",)),
    ("point(2-D array)", lambda: Polytope.point(np.zeros((2, 2))), ArgumentError,
     ("point: x", "(n,)")),
    ("point([])", lambda: Polytope.point([]), ArgumentError, ("point: x",)),
    ("box([], [])", lambda: Polytope.box([], []), ArgumentError, ("box",)),
    ("box(lo > hi)", lambda: Polytope.box([1.0, 0.0], [0.0, 1.0]), ArgumentError, ("lo[0]",)),
    ("support(no directions)", lambda: BOX.support(np.zeros((0, 2))), ArgumentError,
     ("support", "at least one direction")),
    ("support(nan)", lambda: BOX.support([np.nan, 0.0]), ArgumentError, ("support",)),
    ("closest_point(3 coordinates)", lambda: BOX.closest_point(np.zeros(3)), ArgumentError,
     ("closest_point: points", "(..., 2)")),
    ("translate([1, 2, 3])", lambda: BOX.translate([1.0, 2.0, 3.0]), ArgumentError,
     ("translate",)),
    ("affine_image(3x3 map)", lambda: BOX.affine_image(np.eye(3)), ArgumentError,
     ("affine_image",)),
    ("affine_image(c of length 3)", lambda: BOX.affine_image(np.eye(2), [1.0, 2.0, 3.0]),
     ArgumentError, ("affine_image",)),
    ("affine_image(M of shape (0, 2))", lambda: BOX.affine_image(np.zeros((0, 2))),
     ArgumentError, ("affine_image: M", "one row")),
    ("preimage(M of shape (2, 0))", lambda: BOX.preimage(np.zeros((2, 0))), ArgumentError,
     ("preimage: M", "one column")),
    ("preimage(c of length 3)", lambda: BOX.preimage(np.eye(2), [1.0, 2.0, 3.0]),
     ArgumentError, ("preimage",)),
    ("intersect(None)", lambda: BOX.intersect(None), ArgumentTypeError, ("intersect",)),
    ("minkowski_sum('abc')", lambda: BOX.minkowski_sum("abc"), ArgumentTypeError,
     ("minkowski_sum",)),
    ("minkowski_sum(3-D box)", lambda: BOX.minkowski_sum(Polytope.box([0] * 3, [1] * 3)),
     ArgumentError, ("minkowski_sum", "dimension")),
    ("pontryagin_difference(None)", lambda: BOX.pontryagin_difference(None),
     ArgumentTypeError, ("pontryagin_difference",)),
    ("is_subset(None)", lambda: BOX.is_subset(None), ArgumentTypeError, ("is_subset",)),
    ("difference(array)", lambda: BOX.difference(np.zeros(2)), ArgumentTypeError,
     ("difference",)),
    ("equals(None)", lambda: BOX.equals(None), ArgumentTypeError, ("is_subset",)),
    ("convex_hull(None)", lambda: BOX.convex_hull(None), ArgumentTypeError, ("convex_hull",)),
    ("project(None)", lambda: BOX.project(None), ArgumentTypeError, ("project: dims",)),
    ("project('ab')", lambda: BOX.project("ab"), ArgumentTypeError, ("project: dims",)),
    ("project(0-d array)", lambda: BOX.project(np.array(0.0)), ArgumentTypeError,
     ("project: dims",)),
    ("project([5])", lambda: BOX.project([5]), ArgumentError, ("project: dims",)),
    ("project([0, 0])", lambda: BOX.project([0, 0]), ArgumentError, ("project: dims",)),
    ("project([nan])", lambda: BOX.project([np.nan]), ArgumentError, ("project: dims",)),
    ("project([])", lambda: BOX.project([]), ArgumentError, ("project: dims",)),
    ("sample(2.5)", lambda: BOX.sample(2.5), ArgumentError, ("sample: n",)),
    ("sample(-1)", lambda: BOX.sample(-1), ArgumentError, ("sample: n",)),
    ("sample(10**12)", lambda: BOX.sample(10**12), ArgumentTooLargeError,
     ("sample: argument n", "TiB")),
    ("sample(rng='x')", lambda: BOX.sample(3, "x"), ArgumentError, ("seed",)),
    ("with_approximation(None)", lambda: BOX.with_approximation(None), ArgumentTypeError,
     ("approximation",)),
]


@pytest.mark.parametrize(("label", "call", "exc", "fragments"), CASES,
                         ids=[c[0] for c in CASES])
def test_every_bad_argument_is_a_named_refusal(label, call, exc, fragments):
    assert issubclass(exc, HierstlError)
    with expect(exc, *fragments):
        call()
