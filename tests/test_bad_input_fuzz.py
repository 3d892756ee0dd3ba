"""Fuzzing the public API with bad arguments: every refusal is a HierstlError naming the argument.

Hypothesis draws a bad value (``None``, strings, booleans, objects, complex, NaN or infinite
arrays, arrays of random shapes, ragged lists, huge and negative integers — huge ones above the
memory estimates, not valid sizes that merely take long) for one argument of a
:class:`~hierstl.sets.Polytope` constructor or method, of :func:`~hierstl.hierarchy.initialize`
or of :func:`~hierstl.hierarchy.closed_loop`, the others staying valid. The call may succeed (a
value that happens to be valid) or raise; when it raises, the exception must be a
:class:`~hierstl.errors.HierstlError` — an argument error whose message names the argument, or
the refusal of a valid value by the problem (an ``eps`` so large that nothing is satisfiable:
``NotSatisfiableError``) — never a bare
``TypeError``/``IndexError``/``AttributeError`` from inside NumPy. Bounded (``max_examples``, no
deadline): a few seconds.
"""

from __future__ import annotations

import functools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hierstl.errors import (
    ArgumentError,
    ArgumentTooLargeError,
    ArgumentTypeError,
    HierstlError,
)
from hierstl.sets import Polytope

FUZZ = settings(max_examples=150, deadline=None, derandomize=True)

SHAPES = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)
BAD = st.one_of(
    st.none(), st.booleans(), st.text(max_size=5), st.just(object()), st.complex_numbers(),
    st.integers(-3, 40), st.sampled_from([-(10**12), 10**9, 10**12, 2**63, 2**200]),
    st.floats(),
    hnp.arrays(np.float64, SHAPES, elements=st.floats(allow_nan=True, allow_infinity=True)),
    hnp.arrays(np.complex128, SHAPES),
    hnp.arrays(np.int64, SHAPES, elements=st.integers(-5, 5)),
    st.lists(st.lists(st.floats(-2, 2), max_size=3), max_size=3),  # ragged
    st.sampled_from(["uniform", "zero", (1, 2), {"a": 1}, [np.nan], [1j, 2]]),
)

BOX = Polytope.box([-1.0, -1.0], [1.0, 1.0])
#: The refusals of a bad argument: their message must name it.
ARGUMENT_ERRORS = (ArgumentError, ArgumentTypeError, ArgumentTooLargeError)

#: name → (call with the bad value, the fragments one of which the message must contain).
POLYTOPE = {
    "Polytope(A)": (lambda v: Polytope(v, np.ones(2)), ("Polytope", "A")),
    "Polytope(b)": (lambda v: Polytope(np.eye(2), v), ("Polytope", "b")),
    "box(lo)": (lambda v: Polytope.box(v, [1.0, 1.0]), ("box",)),
    "box(hi)": (lambda v: Polytope.box([0.0, 0.0], v), ("box",)),
    "from_vertices(V)": (lambda v: Polytope.from_vertices(v), ("from_vertices",)),
    "point(x)": (lambda v: Polytope.point(v), ("point",)),
    "full(dim)": (lambda v: Polytope.full(v), ("full", "dim")),
    "empty(dim)": (lambda v: Polytope.empty(v), ("empty", "dim")),
    "contains(points)": (lambda v: BOX.contains(v), ("contains",)),
    "support(directions)": (lambda v: BOX.support(v), ("support",)),
    "closest_point(points)": (lambda v: BOX.closest_point(v), ("closest_point",)),
    "translate(t)": (lambda v: BOX.translate(v), ("translate",)),
    "affine_image(M)": (lambda v: BOX.affine_image(v), ("affine_image",)),
    "affine_image(c)": (lambda v: BOX.affine_image(np.eye(2), v), ("affine_image",)),
    "preimage(M)": (lambda v: BOX.preimage(v), ("preimage",)),
    "intersect(other)": (lambda v: BOX.intersect(v), ("intersect",)),
    "minkowski_sum(other)": (lambda v: BOX.minkowski_sum(v), ("minkowski_sum",)),
    "pontryagin_difference(other)": (lambda v: BOX.pontryagin_difference(v),
                                     ("pontryagin_difference",)),
    "is_subset(other)": (lambda v: BOX.is_subset(v), ("is_subset",)),
    "difference(other)": (lambda v: BOX.difference(v), ("difference",)),
    "project(dims)": (lambda v: BOX.project(v), ("project",)),
    "sample(n)": (lambda v: BOX.sample(v), ("sample",)),
    "sample(rng)": (lambda v: BOX.sample(2, v), ("sample", "seed")),
    "with_approximation": (lambda v: BOX.with_approximation(v), ("approximation",)),
}


def _refused_by_name(call, value, fragments) -> None:
    try:
        call(value)
    except ARGUMENT_ERRORS as exc:
        msg = str(exc)
        assert any(f in msg for f in fragments), f"{fragments} not named in {msg!r}"
    except HierstlError:  # a valid value the problem refuses (eps so large nothing is left)
        pass
    except Exception as exc:
        raise AssertionError(f"bare {type(exc).__name__} for {value!r}: {exc}") from exc


@FUZZ
@given(st.sampled_from(sorted(POLYTOPE)), BAD)
def test_polytope_entry_points_refuse_by_name(entry, value):
    call, fragments = POLYTOPE[entry]
    _refused_by_name(call, value, fragments)


@functools.cache
def _scenario():
    from hierstl.examples import section5

    sc = section5()
    return sc, sc.controller()


CLOSED_LOOP_ARGS = ("ctrl", "z0", "n_steps", "x0", "n_runs", "disturbances", "seed", "eps",
                    "formula", "regions", "check_disturbances")


@settings(max_examples=80, deadline=None, derandomize=True)
@given(st.sampled_from(CLOSED_LOOP_ARGS), BAD)
def test_closed_loop_refuses_by_name(name, value):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = _scenario()
    args = {"ctrl": ctrl, "z0": np.array([2.0, 2.0]), "n_steps": 3, "eps": sc.eps,
            "formula": sc.formula, "n_runs": 2}
    args[name] = value
    fragments = (name, "kind") if name == "disturbances" else (name,)
    _refused_by_name(lambda _: closed_loop(**args), value, fragments)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.sampled_from(("abstract", "formula", "eps", "z0")), BAD)
def test_initialize_refuses_by_name(name, value):
    from hierstl.hierarchy import initialize

    sc, _ = _scenario()
    args = {"abstract": sc.abstract, "formula": sc.formula, "eps": sc.eps}
    args[name] = value
    _refused_by_name(lambda _: initialize(**args), value, (name,))
