"""Bad input across the public API: every entry point a user calls fails with a clear error.

The project standard: bad input raises an exception of a documented type whose message names the
problem (argument, position, subformula, time step) — never a traceback from deep inside numpy,
never a silent wrong answer. Each test asserts the exception type and the fragments the message
must contain (plain substrings, not regular expressions), and :func:`expect` also checks that no
raw numpy/cvxpy message leaks through.
"""

from __future__ import annotations

import io
import re
from contextlib import contextmanager

import numpy as np
import pytest

from hierstl import cli, plotting
from hierstl.design import DesignProblem, design_interface, design_min_epsilon, max_input_set
from hierstl.examples import section5_systems
from hierstl.interface import (
    AffineInterface,
    ControlInterface,
    check_interface_dims,
    paper_interface,
    simulate_closed_loop,
)
from hierstl.recording import record_run
from hierstl.relation import (
    LinearK,
    NormSimulationFunction,
    check_admissibility,
    check_relation,
    check_simulation_function,
    check_theorem31,
    literal_admissibility_witness,
)
from hierstl.sets import Ball, Polytope, PolytopeUnion
from hierstl.sets.reach import Predecessor, backward_reachable_tube, controlled_predecessor
from hierstl.stl import (
    AffineFunction,
    Atom,
    CallableFunction,
    Interval,
    NormBallFunction,
    ParseError,
    RegionFunction,
    parse,
    window_indices,
)
from hierstl.systems import (
    AbstractSystem,
    AffineDynamics,
    ConcreteSystem,
    sample_disturbances,
    set_contains,
    set_support,
    validate_disturbances,
)

#: Fragments of messages that come from inside numpy / cvxpy / Python, not from hierstl.
LEAKS = (
    "gufunc signature",
    "could not convert string to float",
    "operands could not be broadcast",
    "objects cannot be broadcast",
    "Problem data contains NaN",
    "has no attribute",
    "must be real number, not",
    "expected non-negative integer",
    "index out of bounds",
)


#: Marker fragment of errors raised inside a *user's* callable: the message names the callable and
#: may quote what the user's code raised, so the leak check does not apply.
FAILED = "failed on inputs"


@contextmanager
def expect(exc_type, *fragments: str):
    """Expect ``exc_type`` whose message contains every fragment and no raw library message
    (unless the error is a user callable's own failure, which the message names and quotes)."""
    with pytest.raises(exc_type) as info:
        yield info
    msg = str(info.value)
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} missing from message: {msg!r}"
    if FAILED not in fragments:
        for leak in LEAKS:
            assert leak not in msg, f"library-internal message leaked: {msg!r}"


BOX = Polytope.box([-1.0, -1.0], [1.0, 1.0])
BOX3 = Polytope.box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
W = Polytope.box([-0.1, -0.1], [0.1, 0.1])
HALF_PLANE = Polytope(np.array([[1.0, 0.0]]), np.array([1.0]))


def _f(x, u, w):
    return x + u + w


def _h(x):
    return x


@pytest.fixture(scope="module")
def sigma():
    """Σ, Σ′ and the paper's interface of Section V."""
    return section5_systems()


@pytest.fixture(scope="module")
def concrete():
    return ConcreteSystem(_f, _h, BOX, W, 2, 2, 2, 2)


# ================================================================================================
# hierstl.stl
# ================================================================================================


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("G[0,2 y1 <= 3", 7, "close the interval"),
        ("y1 <= ", 7, "end of input"),
        ("G[3,2] y1 <= 3", 2, "right end must be >= left end"),
        ("G[-1,2] y1 <= 3", 2, "left end must be finite and >= 0"),
        ("O", 1, "unknown predicate name 'O'"),
        ("y0 <= 1", 1, "numbered from 1"),
        ("y1*y2 <= 1", 3, "nonlinear term"),
        ("y1/0 <= 1", 3, "division by zero"),
        ("y1 ≤ 1", 4, "unexpected character"),
        ("y1 <= 1 )", 9, "found ')'"),
        ("y1 <= 1 U y2 <= 1 U y1 >= 0", 19, "ambiguous"),
        ("F[0, 1e400] y1 <= 1", 6, "too large"),
        ("y1 <= 1e400", 7, "too large"),
    ],
)
def test_parse_error_names_the_column(text, column, fragment):
    with expect(ParseError, fragment, f"column {column}") as info:
        parse(text)
    assert info.value.column == column
    assert info.value.text == text


def test_parse_bad_arguments():
    with expect(TypeError, "parse", "text must be a str"):
        parse(3)
    with expect(TypeError, "predicates['O']"):
        parse("O", predicates={"O": 3})
    with expect(ValueError, "predicates['O']", "b must have shape (2,)"):
        parse("O", predicates={"O": (np.eye(2), np.ones(3))})
    with expect(ValueError, "predicates['O']", "non-finite"):
        parse("O", predicates={"O": (np.eye(2), np.array([1.0, np.nan]))})
    with expect(ValueError, "predicates", "reserved"):
        parse("G", predicates={"G": (np.eye(2), np.ones(2))})


PHI = parse("G[0,2] y1 <= 3 & F[0,4] y2 >= 1")
Y = np.zeros((6, 2))


@pytest.mark.parametrize(
    ("signal", "times", "exc", "fragments"),
    [
        (np.zeros((6, 1)), None, ValueError, ("atom y2 >= 1", "2 output components")),
        (np.zeros((2, 3, 6, 2)), None, ValueError, ("signal must have shape",)),
        (np.zeros((0, 2)), None, ValueError, ("no samples",)),
        (np.array([["a", "b"]]), None, ValueError, ("real numeric array",)),
        (np.where(np.arange(12).reshape(6, 2) == 7, np.nan, 0.0), None, ValueError,
         ("non-finite", "time step 3", "component y2")),
        (np.full((6, 2), np.inf), None, ValueError, ("non-finite", "time step 0")),
        (Y, [0, 1, 1, 2, 3, 4], ValueError, ("strictly increasing", "times[1]", "times[2]")),
        (Y, [0, 1, 3, 2, 4, 5], ValueError, ("strictly increasing", "times[2]")),
        (Y, [0, 1, 2], ValueError, ("times must have shape (6,)",)),
        (Y, [0, 1, np.nan, 3, 4, 5], ValueError, ("times", "non-finite", "time step 2")),
    ],
)
def test_robustness_rejects_bad_signals_and_times(signal, times, exc, fragments):
    with expect(exc, *fragments):
        PHI.robustness(signal, times)
    with expect(exc, *fragments):
        PHI.satisfied(signal, times)


@pytest.mark.parametrize(
    ("eps", "exc", "fragment"),
    [(-1.0, ValueError, "eps must be finite and >= 0"), (np.nan, ValueError, "eps is NaN"),
     (np.inf, ValueError, "finite"), ("a", TypeError, "eps must be a real number"),
     (None, TypeError, "eps must be a real number")],
)
def test_tighten_rejects_bad_eps(eps, exc, fragment):
    with expect(exc, "tighten", fragment):
        PHI.tighten(eps)


def test_tighten_needs_a_lipschitz_constant():
    with expect(ValueError, "tighten", "unknown Lipschitz constant"):
        Atom(CallableFunction(lambda y: y[..., 0])).tighten(0.1)


def test_formula_and_predicate_constructors():
    with expect(ValueError, "interval right end must be >= left end"):
        Interval(3, 1)
    with expect(ValueError, "NaN"):
        Interval(np.nan, 1)
    with expect(TypeError, "Atom", "predicate function"):
        Atom(3)
    with expect(ValueError, "Atom margin is NaN"):
        Atom(AffineFunction([1.0, 0.0], 0.0), margin=np.nan)
    with expect(ValueError, "coefficient vector a", "position 0"):
        AffineFunction([np.nan, 1.0], 0.0)
    with expect(ValueError, "region", "row 0 of A is zero"):
        RegionFunction(np.zeros((1, 2)), np.ones(1))
    with expect(ValueError, "NormBallFunction radius must be finite"):
        NormBallFunction([0.0, 0.0], np.nan)
    with expect(ValueError, "lipschitz must be >= 0"):
        CallableFunction(lambda y: y[..., 0], lipschitz=-1)


def test_predicate_functions_that_misbehave_are_named():
    bad_shape = Atom(CallableFunction(lambda y: y, lipschitz=1.0, name="bad"))
    with expect(ValueError, "atom bad", "returned shape"):
        bad_shape.robustness(np.zeros((3, 2)))
    nan = Atom(CallableFunction(lambda y: y[..., 0] * np.nan, lipschitz=1.0, name="nan"))
    with expect(ValueError, "atom nan", "non-finite"):
        nan.robustness(np.zeros((3, 2)))


@pytest.mark.parametrize("T", [-1, 0, 2.5, True])
def test_window_indices_rejects_bad_lengths(T):
    with expect(ValueError, "window_indices", "T must be a positive integer"):
        window_indices(Interval(0, 2), T=T)


# ================================================================================================
# hierstl.sets
# ================================================================================================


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


def test_ball_rejects_a_matrix_centre():
    with expect(ValueError, "Ball", "center"):
        Ball(np.eye(2), 1.0)


def test_ball_contains_rejects_nan():
    with expect(ValueError, "contains", "NaN"):
        Ball([0.0, 0.0], 1.0).contains(np.array([np.nan, 0.0]))


def test_sample_rejects_a_fractional_count():
    with expect((ValueError, TypeError), "sample", "n"):
        BOX.sample(2.5, 0)


@pytest.mark.parametrize(
    ("kwargs", "fragments"),
    [
        ({"A": np.eye(3)}, ("Pre", "B", "3")),
        ({"B": np.eye(3)}, ("Pre", "B", "(3, 3)")),
        ({"W": BOX3}, ("Pre", "W has dimension 3")),
        ({"W": W, "E": np.eye(3)}, ("Pre", "E")),
        ({"c": np.zeros(3)}, ("Pre", "c must have shape (2,)")),
        ({"target": BOX3}, ("Pre", "target has dimension 3")),
        ({"A": np.array([[np.nan, 0.0], [0.0, 1.0]])}, ("Pre", "A", "non-finite")),
        ({"U": "U"}, ("Pre", "U must be a Polytope or Ball")),
    ],
)
def test_controlled_predecessor_mismatched_dimensions(kwargs, fragments):
    args = {"target": BOX, "A": np.eye(2), "B": np.eye(2), "U": BOX}
    args.update(kwargs)
    with expect((ValueError, TypeError), *fragments):
        controlled_predecessor(**args)


def test_controlled_predecessor_names_a_mismatched_input_set():
    with expect(ValueError, "Pre", "U", "dimension 3"):
        controlled_predecessor(BOX, np.eye(2), np.eye(2), BOX3)


def test_backward_reachable_tube_rejects_fractional_steps():
    with expect((ValueError, TypeError), "backward_reachable_tube", "steps"):
        backward_reachable_tube(BOX, 1.5, Predecessor(np.eye(2), np.eye(2), BOX))


# ================================================================================================
# hierstl.systems
# ================================================================================================


@pytest.mark.parametrize(
    ("kwargs", "exc", "fragments"),
    [
        ({"U": BOX3}, ValueError, ("argument U", "dimension 3, expected 2")),
        ({"U": HALF_PLANE}, ValueError,
         ("argument U", "unbounded in direction(s) -e_0, +e_1, -e_1")),
        ({"W": Polytope(np.array([[1.0, 0], [-1, 0]]), np.array([-1.0, -1.0]))}, ValueError,
         ("argument W", "empty")),
        ({"U": PolytopeUnion((BOX,))}, TypeError, ("argument U", "PolytopeUnion")),
        ({"W": "W"}, TypeError, ("argument W", "str")),
        ({"n_x": 0}, ValueError, ("argument n_x", "positive integer")),
        ({"n_u": 2.0}, ValueError, ("argument n_u", "positive integer")),
        ({"f": 3}, TypeError, ("arguments f and h",)),
        ({"f": lambda x, u, w: x[..., :1]}, ValueError, ("f returned", "(2, 1)", "(2, 2)")),
        ({"f": lambda x, u, w: x @ np.ones((3, 3))}, ValueError, ("f", FAILED)),
        ({"h": lambda x: "y"}, TypeError, ("h returned str",)),
        ({"sampling_period": 0}, ValueError, ("argument sampling_period",)),
        ({"sampling_period": np.nan}, ValueError, ("argument sampling_period",)),
        ({"sampling_period": [0, 1, 1, 2]}, ValueError, ("sampling_period", "strictly")),
    ],
)
def test_concrete_system_constructor(kwargs, exc, fragments):
    args = {"f": _f, "h": _h, "U": BOX, "W": W, "n_x": 2, "n_u": 2, "n_w": 2, "n_y": 2}
    args.update(kwargs)
    with expect(exc, *fragments):
        ConcreteSystem(**args)


@pytest.mark.parametrize(
    ("kwargs", "exc", "fragments"),
    [
        ({"V": BOX3}, ValueError, ("argument V", "dimension 3")),
        ({"V": HALF_PLANE}, ValueError, ("argument V", "unbounded")),
        ({"kappa": lambda z: z[..., :1]}, ValueError, ("kappa returned", "(2, 1)")),
        ({"g": lambda z, v: z @ np.ones((3, 3))}, ValueError, ("g", FAILED)),
        ({"n_z": -1}, ValueError, ("argument n_z",)),
    ],
)
def test_abstract_system_constructor(kwargs, exc, fragments):
    args = {"g": lambda z, v: z + v, "kappa": _h, "V": BOX, "n_z": 2, "n_v": 2, "n_y": 2}
    args.update(kwargs)
    with expect(exc, *fragments):
        AbstractSystem(**args)


def test_affine_dynamics_constructor():
    with expect(ValueError, "argument A", "square"):
        AffineDynamics(np.ones((2, 3)), np.eye(2))
    with expect(ValueError, "argument B", "2 rows"):
        AffineDynamics(np.eye(2), np.eye(3))
    with expect(ValueError, "argument A", "NaN"):
        AffineDynamics(np.array([[np.nan, 0.0], [0.0, 1.0]]), np.eye(2))
    with expect(ValueError, "argument C", "2 columns"):
        AffineDynamics(np.eye(2), np.eye(2), C=np.eye(3))
    with expect(ValueError, "argument nonlinearity_bound", "required"):
        AffineDynamics(np.eye(2), np.eye(2), nonlinearity=np.sin)
    with expect(ValueError, "argument nonlinearity_bound", "outside the bound"):
        AffineDynamics(np.eye(2), np.eye(2), nonlinearity=np.sin,
                       nonlinearity_bound=Polytope.box([-0.5, -0.5], [0.5, 0.5]))
    with expect(TypeError, "argument dyn"):
        ConcreteSystem.from_affine("x", BOX, W)
    with expect(ValueError, "argument dyn", "deterministic"):
        AbstractSystem.from_affine(AffineDynamics(np.eye(2), np.eye(2), nonlinearity=np.sin,
                                                  nonlinearity_bound=BOX), BOX)


@pytest.mark.parametrize(
    ("call", "exc", "fragments"),
    [
        (lambda s: s.simulate(np.zeros(3), 3, np.zeros((3, 2))), ValueError,
         ("argument x0", "length 2", "(3,)")),
        (lambda s: s.simulate(np.array([np.nan, 0]), 3, np.zeros((3, 2))), ValueError,
         ("argument x0", "non-finite", "(0,)")),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((2, 2))), ValueError,
         ("argument inputs", "(3, 2)")),
        (lambda s: s.simulate(np.zeros(2), 3, 2 * np.ones((3, 2))), ValueError,
         ("input u at run 0, step 0", "not in U")),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((3, 2)), np.ones((3, 2))), ValueError,
         ("argument disturbances", "run 0, step 0", "not in W")),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((3, 2)), "gauss"), ValueError,
         ("argument kind", "'gauss'")),
        (lambda s: s.simulate(np.zeros(2), 0, np.zeros((3, 2))), ValueError,
         ("argument n_steps",)),
        (lambda s: s.simulate(np.zeros(2), 3, lambda k, x: np.zeros(3)), ValueError,
         ("input law returned shape (3,) at step 0",)),
        (lambda s: s.simulate(np.zeros(2), 3, lambda k, x: x @ np.ones((3, 3))), ValueError,
         ("input law (step 0)", FAILED)),
        (lambda s: s.simulate(np.zeros(2), 3, np.zeros((3, 2)), seed=-1), ValueError,
         ("argument seed",)),
        (lambda s: s.simulate(np.zeros((4, 2)), 3, np.zeros((3, 3, 2))), ValueError,
         ("argument inputs", "(4, 3, 2)")),
        (lambda s: s.step(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros(2)), ValueError,
         ("arguments x, u, w", "do not broadcast")),
        (lambda s: s.step(np.zeros(3), np.zeros(2), np.zeros(2)), ValueError,
         ("argument x", "length 2")),
    ],
)
def test_simulation_inputs(concrete, call, exc, fragments):
    with expect(exc, *fragments):
        call(concrete)


def test_a_diverging_map_names_the_step():
    blow_up = ConcreteSystem(lambda x, u, w: 1e200 * x + u, _h, BOX, W, 2, 2, 2, 2)
    with np.errstate(over="ignore"), expect(ValueError, "simulation step 1",
                                            "f returned a non-finite value"):
        blow_up.simulate(np.ones(2), 3, np.zeros((3, 2)), "zero")


def test_set_helpers(concrete):
    with expect(ValueError, "argument points", "(..., 2)"):
        set_contains(BOX, np.zeros(3))
    with expect(ValueError, "argument dirs", "(k, 2)"):
        set_support(BOX, np.zeros(3))
    with expect(TypeError, "argument S", "str"):
        set_contains("box", np.zeros(2))
    with expect(ValueError, "argument n_runs"):
        sample_disturbances(W, 0, 3)
    with expect(ValueError, "argument seed"):
        sample_disturbances(W, 2, 3, seed="x")
    with expect(ValueError, "argument disturbances", "length 2"):
        validate_disturbances(W, np.zeros((3, 3)))
    assert bool(set_contains(PolytopeUnion((BOX,)), np.zeros(2)))


# ================================================================================================
# hierstl.interface
# ================================================================================================


def _ci(fn):
    return ControlInterface(fn, 2, 2, 2, 2, name="bad")


@pytest.mark.parametrize(
    ("fn", "args", "exc", "fragments"),
    [
        (lambda v, x, z: v[..., :1], None, ValueError, ("interface bad returned shape (1,)",
                                                         "expected (2,)")),
        (lambda v, x, z: v * np.nan, None, ValueError, ("interface bad", "non-finite")),
        (lambda v, x, z: "u", None, TypeError, ("interface bad returned str",)),
        (lambda v, x, z: v @ np.ones((3, 3)), None, ValueError, ("interface bad", FAILED)),
        (lambda v, x, z: v, (np.zeros(3), np.zeros(2), np.zeros(2)), ValueError,
         ("argument v", "length 2")),
        (lambda v, x, z: v, (np.zeros((3, 2)), np.zeros((4, 2)), np.zeros(2)), ValueError,
         ("arguments v, x, z", "do not broadcast")),
    ],
)
def test_interfaces_returning_wrong_shapes(fn, args, exc, fragments):
    args = args or (np.zeros(2), np.zeros(2), np.zeros(2))
    with expect(exc, *fragments):
        _ci(fn)(*args)


def test_interface_constructors(sigma):
    con, ab, itf = sigma
    with expect(ValueError, "argument P", "2 rows"):
        AffineInterface(np.eye(2), np.zeros((2, 2)), np.eye(2), np.eye(3))
    with expect(ValueError, "argument K", "square gain"):
        paper_interface(np.ones((2, 3)))
    with expect(ValueError, "argument dim"):
        paper_interface(2.0)
    with expect(ValueError, "argument interface", "n_v = 3", "n_v = 2"):
        check_interface_dims(paper_interface(1.0, 3), con, ab)
    with expect(TypeError, "argument interface", "function"):
        check_interface_dims(lambda v, x, z: v, con, ab)


@pytest.mark.parametrize(
    ("change", "exc", "fragments"),
    [
        ({"v": lambda k, z: z}, TypeError, ("argument v", "array")),
        ({"v": np.zeros((3, 3))}, ValueError, ("argument v", "length 2")),
        ({"v": np.zeros(2)}, ValueError, ("argument v", "(T, 2)")),
        ({"v": np.full((3, 2), np.nan)}, ValueError, ("argument v", "non-finite")),
        ({"x0": np.zeros(3)}, ValueError, ("argument x0", "length 2")),
        ({"x0": np.zeros((3, 2)), "z0": np.zeros((4, 2))}, ValueError, ("argument z0", "4 runs")),
        ({"interface": _ci(lambda v, x, z: v[..., :1])}, ValueError,
         ("step 0", "interface bad returned shape")),
        ({"v": 5 * np.ones((3, 2))}, ValueError, ("abstract input v at run 0, step 0",)),
    ],
)
def test_simulate_closed_loop_inputs(sigma, change, exc, fragments):
    con, ab, itf = sigma
    args = {"interface": itf, "x0": np.zeros(2), "z0": np.zeros(2), "v": np.zeros((3, 2))}
    args.update(change)
    with expect(exc, *fragments):
        simulate_closed_loop(con, ab, args["interface"], args["x0"], args["z0"], args["v"])


# ================================================================================================
# hierstl.relation
# ================================================================================================

V_ID = NormSimulationFunction.identity(2)


def _checks(con, ab, itf, eps):
    return [
        lambda: check_relation(con, ab, itf, eps),
        lambda: check_admissibility(con, ab, itf, eps),
        lambda: check_theorem31(con, ab, itf, V_ID, 1, 1, 1, 0.5, eps),
        lambda: literal_admissibility_witness(con, ab, itf, eps),
        lambda: max_input_set(con, ab, itf, eps),
        lambda: design_interface(con, ab, eps),
    ]


@pytest.mark.parametrize("eps", [0, -1.0, np.nan, np.inf])
def test_relation_checks_reject_nonpositive_epsilon(sigma, eps):
    for check in _checks(*sigma, eps):
        with expect(ValueError, "argument eps:", "positive precision"):
            check()


@pytest.mark.parametrize("eps", ["a", None, True])
def test_relation_checks_reject_non_numeric_epsilon(sigma, eps):
    for check in _checks(*sigma, eps):
        with expect(TypeError, "argument eps:", "number"):
            check()


@pytest.mark.parametrize(
    ("kwargs", "exc", "fragments"),
    [
        ({"gamma": "a"}, TypeError, ("argument gamma", "number")),
        ({"gamma": np.nan}, ValueError, ("argument gamma",)),
        ({"gamma": -0.5}, ValueError, ("argument gamma", "γ > 0")),
        ({"alpha_lower": -1}, ValueError, ("argument alpha_lower", "slope > 0")),
        ({"sigma": lambda s: -s}, ValueError, ("argument sigma", "K∞")),
        ({"reading": "x"}, ValueError, ("argument reading", "'x'")),
        ({"disturbance": "x"}, ValueError, ("argument disturbance", "'x'")),
        ({"w_bar": "a"}, TypeError, ("argument w_bar", "number")),
        ({"w_bar": 0.01}, ValueError, ("argument w_bar", "Assumption 2.1")),
        ({"V": NormSimulationFunction(np.eye(3), np.eye(3))}, ValueError, ("argument V",)),
    ],
)
def test_simulation_function_arguments(sigma, kwargs, exc, fragments):
    con, ab, itf = sigma
    args = {"V": V_ID, "alpha_lower": 1, "alpha_upper": 1, "sigma": 1, "gamma": 0.5}
    args.update(kwargs)
    with expect(exc, *fragments):
        check_simulation_function(con, ab, itf, **args)


def test_relation_value_types():
    with expect(ValueError, "argument P", "2 rows"):
        NormSimulationFunction(np.eye(2), np.eye(3))
    with expect(ValueError, "LinearK", "slope"):
        LinearK(0)
    with expect(TypeError, "argument slope", "number"):
        LinearK("a")
    with expect(TypeError, "argument concrete", "ConcreteSystem"):
        check_relation("con", None, None, 0.5)


# ================================================================================================
# hierstl.design
# ================================================================================================


@pytest.mark.parametrize(
    ("call", "exc", "fragments"),
    [
        (lambda c, a, i: design_interface(c, a, 0.01), ValueError,
         ("argument eps:", "ε = 0.01 < d̄")),
        (lambda c, a, i: design_interface(c, a, 0.6, kind="x"), ValueError, ("argument kind",)),
        (lambda c, a, i: design_interface(c, a, 0.6, center=[0, 0, 0]), ValueError,
         ("argument center", "length 2")),
        (lambda c, a, i: design_interface(c, a, 0.6, center=[np.nan, 0]), ValueError,
         ("argument center", "NaN")),
        (lambda c, a, i: design_min_epsilon(c, a, center=[0, 0, 0]), ValueError,
         ("argument center", "length 2")),
        (lambda c, a, i: design_min_epsilon(c, a, center=[np.nan, 0]), ValueError,
         ("argument center", "NaN")),
        (lambda c, a, i: max_input_set(c, a, i, 0.6, center=[0, 0, 0]), ValueError,
         ("argument center", "length 2")),
        (lambda c, a, i: DesignProblem(c, a).solve(0), ValueError, ("argument eps:",)),
        (lambda c, a, i: design_interface(c, a, 0.6, P=np.eye(3)), ValueError, ("argument P",)),
    ],
)
def test_design_arguments(sigma, call, exc, fragments):
    with expect(exc, *fragments):
        call(*sigma)


# ================================================================================================
# hierstl.ttlt and hierstl.hierarchy
# ================================================================================================

A_PAPER = np.array([[1.0, 0.01], [0.0, 1.0]])
B_PAPER = 0.5 * np.eye(2)
REGIONS = {"X": Polytope.box([0, 0], [30, 4]), "S": Polytope.box([25, 1], [26, 2]),
           "T": Polytope.box([1, 1], [2, 2])}


@pytest.fixture(scope="module")
def model():
    from hierstl.ttlt import BackwardModel

    return BackwardModel(A_PAPER, B_PAPER, Polytope.box([-2.2, -2.2], [2.2, 2.2]),
                         sampling_period=1.0)


@pytest.fixture(scope="module")
def scenario():
    from hierstl.examples import section5

    sc = section5()
    return sc, sc.controller()


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("F G[0,3] S", ("subformula F[0,inf) G[0,3] S", "unbounded F")),
        ("T U (F[0,2] S)", ("subformula T U[0,inf) (F[0,2] S)", "unbounded until")),
        ("G F[0,3] S", ("subformula G[0,inf) F[0,3] S", "G_[a,∞) over a temporal formula")),
    ],
)
def test_construct_refuses_formulas_outside_the_fragment(model, text, fragments):
    from hierstl.ttlt import UnsupportedFormulaError, construct

    with expect(UnsupportedFormulaError, *fragments):
        construct(model, parse(text, predicates=REGIONS))


def test_construct_bad_arguments(model):
    from hierstl.ttlt import construct

    with expect(TypeError, "construct", "formula must be an STL Formula"):
        construct(model, "F[0,3] S")
    with expect(ValueError, "atom y3 >= 1", "3 output components", "n_y = 2"):
        construct(model, parse("F[0,3] y3 >= 1"))
    with expect(ValueError, "construct", "domain"):
        construct(model, parse("F[0,3] S", predicates=REGIONS), domain=BOX3)
    with expect(ValueError, "construct", "engine"):
        construct(model, parse("F[0,3] S", predicates=REGIONS), engine="x")


def test_backward_model_rejects_nan():
    from hierstl.ttlt import BackwardModel

    with expect(ValueError, "BackwardModel", "A"):
        BackwardModel(A_PAPER * np.nan, B_PAPER, BOX)


def test_construct_names_an_unbounded_atom(model):
    from hierstl.ttlt import construct

    with expect(ValueError, "y1 >= 1", "domain"):
        construct(model, parse("F[0,2] y1 >= 1"))


def test_construct_names_ball_facets(model):
    from hierstl.ttlt import construct

    with expect(ValueError, "ball_facets"):
        construct(model, parse("F[0,2] norm(y - [1, 1]) <= 1"), ball_facets=0)


def test_initial_state_outside_the_satisfiable_set(scenario):
    from hierstl.hierarchy import closed_loop
    from hierstl.ttlt.online import NotSatisfiableError

    sc, ctrl = scenario
    with expect(NotSatisfiableError, "z0 = [10.0, 6.0]", "outside the satisfiable set",
                "k = 0"):
        closed_loop(ctrl, np.array([10.0, 6.0]), 5, eps=sc.eps, formula=sc.formula, n_runs=2)
    with expect(ValueError, "(x0, z0) not in X0", "run 0"):
        closed_loop(ctrl, np.array([2.0, 2.0]), 5, x0=np.array([3.0, 3.0]), eps=sc.eps,
                    formula=sc.formula, n_runs=2)


def _culprit_named(message: str, root: str, subformulas: tuple[str, ...]) -> bool:
    """The message names one of ``subformulas`` and a time step *besides* the root label."""
    rest = message.replace(root, "")
    return any(s in rest for s in subformulas) and re.search(r"\b(step|k)\s*=?\s*\d", rest)


def test_unsatisfiable_specification_names_subformula_and_step(model):
    from hierstl.ttlt import construct
    from hierstl.ttlt.online import OnlineSynthesizer

    text = "G[0,inf) X & F[0,3] T & F[4,6] S"  # S is 23 units from T, at most 1.1 per step
    with pytest.raises(ValueError) as info:
        tree = construct(model, parse(text, predicates=REGIONS))
        OnlineSynthesizer(tree).initial_progress(np.array([1.5, 1.5]))
    assert _culprit_named(str(info.value), text, ("F[4,6] S", "F[0,3] T")), str(info.value)


def test_milp_unsatisfiable_specification_names_subformula_and_step():
    from hierstl.milp import MilpInfeasibleError, StlMilp

    system = AbstractSystem.from_affine(AffineDynamics(np.eye(2), 0.5 * np.eye(2)), BOX, 0.5)
    text = "F[0,2] S & G[0,2] y1 >= -5"
    phi = parse(text, predicates={"S": Polytope.box([10, 10], [11, 11])})
    with pytest.raises(MilpInfeasibleError) as info:
        StlMilp(system, phi).solve([0.0, 0.0])
    assert _culprit_named(str(info.value), "F[0,2] S & G[0,2] (y1 >= -5)", ("F[0,2] S",))


def test_milp_bad_arguments():
    from hierstl.milp import MilpError, StlMilp

    system = AbstractSystem.from_affine(AffineDynamics(np.eye(2), 0.5 * np.eye(2)), BOX, 0.5)
    phi = parse("F[0,2] S", predicates={"S": Polytope.box([0.5, 0.5], [1, 1])})
    with expect(MilpError, "argument formula"):
        StlMilp(system, "F S")
    with expect(MilpError, "argument system"):
        StlMilp("system", phi)
    with expect(MilpError, "argument horizon_steps"):
        StlMilp(system, phi, horizon_steps=2.5)
    with expect(MilpError, "argument z0", "(2,)"):
        StlMilp(system, phi).solve([0.0, 0.0, 0.0])
    with expect(MilpError, "z0", "non-finite"):
        StlMilp(system, phi).solve([np.nan, 0.0])


@pytest.mark.parametrize(
    ("change", "exc", "fragments"),
    [
        ({"n_runs": 0}, ValueError, ("argument n_runs",)),
        ({"disturbances": np.zeros((3, 3))}, ValueError, ("argument disturbances", "length 2")),
        ({"disturbances": "gauss"}, ValueError, ("argument kind", "'gauss'")),
        ({"disturbances": np.ones((5, 2))}, ValueError, ("run 0, step 0", "not in W")),
        ({"seed": -1}, ValueError, ("argument seed",)),
        ({"z0": np.zeros(3)}, ValueError, ("z0", "shape (2,)")),
        ({"check_disturbances": "x"}, ValueError, ("check_disturbances",)),
    ],
)
def test_closed_loop_arguments(scenario, change, exc, fragments):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    args = {"z0": np.array([2.0, 2.0]), "n_steps": 5, "eps": sc.eps, "formula": sc.formula,
            "n_runs": 2}
    args.update(change)
    with expect(exc, *fragments):
        closed_loop(ctrl, **args)


def test_closed_loop_rejects_nan_initial_state(scenario):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    with expect(ValueError, "z0", "non-finite"):
        closed_loop(ctrl, np.array([np.nan, 2.0]), 5, eps=sc.eps, formula=sc.formula, n_runs=2)


def test_closed_loop_rejects_fractional_steps(scenario):
    from hierstl.hierarchy import closed_loop

    sc, ctrl = scenario
    with expect((ValueError, TypeError), "n_steps"):
        closed_loop(ctrl, np.array([2.0, 2.0]), 2.5, eps=sc.eps, formula=sc.formula, n_runs=2)


@pytest.mark.parametrize(("formula", "eps", "fragment"),
                         [(None, "a", "eps"), ("G[0,5] y1 <= 1", 0.6, "formula")])
def test_initialize_arguments(scenario, formula, eps, fragment):
    from hierstl.hierarchy import initialize

    sc, _ = scenario
    with expect((ValueError, TypeError), fragment):
        initialize(sc.abstract, sc.formula if formula is None else formula, eps)


# ================================================================================================
# hierstl.plotting and hierstl.recording
# ================================================================================================

T_ = 5
TIMES = 0.5 * np.arange(T_)
YS = np.zeros((3, T_, 2))
QS = np.zeros((T_, 2))
US = np.zeros((3, T_ - 1, 2))
VS = np.zeros((T_ - 1, 2))
ERR = np.zeros((3, T_))
BOUNDS = ((-3.5, -3.5), (3.5, 3.5))


@pytest.mark.parametrize(
    ("call", "exc", "fragments"),
    [
        (lambda: plotting.fig1_workspace({}, np.zeros((3, T_, 3)), QS), ValueError,
         ("y: expected shape (B, T, 2)",)),
        (lambda: plotting.fig1_workspace({}, YS, np.zeros((T_ + 1, 2))), ValueError,
         ("q: has 6 samples, expected 5",)),
        (lambda: plotting.fig1_workspace({"X": 3}, YS, QS), TypeError, ("regions['X']",)),
        (lambda: plotting.fig1_workspace({"X": BOX3}, YS, QS), ValueError,
         ("regions['X']", "2-D")),
        (lambda: plotting.fig2_components(TIMES[:-1], YS, QS, {}), ValueError,
         ("y: has 5 samples, expected 4",)),
        (lambda: plotting.fig2_components(TIMES, YS, QS, {"a": (3, 1)}), ValueError,
         ("windows['a']",)),
        (lambda: plotting.fig3_error(TIMES, np.full((3, T_), np.nan), 0.6), ValueError,
         ("err: non-finite value at index (0, 0)",)),
        (lambda: plotting.fig3_error(TIMES, ERR, "a"), TypeError, ("eps: expected a number",)),
        (lambda: plotting.fig3_error(TIMES, ERR, -0.6), ValueError, ("eps: expected a positive",)),
        (lambda: plotting.fig4_inputs(TIMES, np.zeros((3, T_, 2)), VS, BOUNDS, BOUNDS),
         ValueError, ("u: has 5 samples, expected 4",)),
        (lambda: plotting.fig4_inputs(TIMES, US, np.zeros((T_, 2)), BOUNDS, BOUNDS), ValueError,
         ("v: has 5 samples, expected 4",)),
        (lambda: plotting.fig4_inputs(TIMES, US, VS, 3, BOUNDS), TypeError, ("U_bounds",)),
        (lambda: plotting.fig4_inputs(np.array([0, 1, 1, 2, 3.0]), US, VS, BOUNDS, BOUNDS),
         ValueError, ("times: not strictly increasing at step 2",)),
        (lambda: plotting.fig_example41({"a": "x"}, {}), TypeError, ("computed['a']",)),
        (lambda: plotting.fig_example41({"a": -1.0}, {}), ValueError, ("computed['a']",)),
        (lambda: plotting.save_figure(3, "x", "unused"), TypeError, ("fig",)),
    ],
)
def test_plotting_mismatched_arrays(call, exc, fragments):
    with expect(exc, *fragments):
        call()


def test_save_figure_paths(tmp_path):
    fig = plotting.fig3_error(TIMES, ERR, 0.6)
    (tmp_path / "file").write_text("")
    with expect(NotADirectoryError, "directory", "is not a directory"):
        plotting.save_figure(fig, "x", tmp_path / "file" / "sub")
    with expect(ValueError, "stem", "bare file name"):
        plotting.save_figure(fig, "a/b", tmp_path)


@pytest.mark.parametrize(
    ("change", "exc", "fragments"),
    [
        ({"q": np.zeros((T_ + 1, 2))}, ValueError, ("q: expected shape (5, 2)",)),
        ({"u": np.zeros((3, T_, 2))}, ValueError, ("u: expected shape (3, 4, ·)",)),
        ({"u": np.zeros((2, T_ - 1, 2))}, ValueError, ("u: expected shape (3, 4, ·)",)),
        ({"v": np.zeros((T_, 2))}, ValueError, ("v: expected shape (4, ·)",)),
        ({"errors": np.zeros((2, T_))}, ValueError, ("errors: expected shape (3, 5)",)),
        ({"tubes": [None] * 2}, ValueError, ("tubes: expected one entry per step (5)",)),
        ({"tubes": [3] * T_}, TypeError, ("tubes[0]['tube']",)),
        ({"regions": {"X": 3}}, TypeError, ("regions['X']",)),
        ({"regions": [1, 2]}, TypeError, ("regions: expected a mapping",)),
        ({"times": np.array([0, 1, 1, 2, 3.0])}, ValueError, ("times: not strictly increasing",)),
        ({"eps": -1}, ValueError, ("eps: expected a positive precision",)),
        ({"eps": "a"}, TypeError, ("eps: expected a number",)),
        ({"y": np.full((3, T_, 2), np.nan)}, ValueError, ("y: non-finite value at index",)),
    ],
)
def test_record_run_mismatched_arrays(tmp_path, change, exc, fragments):
    args = {"path": tmp_path / "r.rrd", "times": TIMES, "regions": {"X": BOX}, "q": QS, "y": YS,
            "u": US, "v": VS}
    args.update(change)
    with expect(exc, *fragments):
        record_run(**args)
    assert not (tmp_path / "r.rrd").exists()


def test_record_run_paths(tmp_path):
    with expect(IsADirectoryError, "path", "is a directory"):
        record_run(tmp_path, TIMES, {}, QS, YS, US, VS)
    (tmp_path / "file").write_text("")
    with expect(NotADirectoryError, "path", "is not a directory"):
        record_run(tmp_path / "file" / "r.rrd", TIMES, {}, QS, YS, US, VS)


# ================================================================================================
# hierstl.cli
# ================================================================================================


@pytest.mark.parametrize(
    ("argv", "fragments"),
    [
        (["run", "-n", "0"], ("argument -n/--realizations", "positive integer, got 0")),
        (["run", "-n", "x"], ("argument -n/--realizations", "'x'")),
        (["run", "--seed", "-3"], ("argument --seed", "non-negative integer, got -3")),
        (["figures", "--seed", "1.5"], ("argument --seed", "'1.5'")),
        (["run", "--scenario", "nope"], ("argument --scenario", "invalid choice: 'nope'")),
        (["check", "--scenario", "x"], ("argument --scenario",)),
        (["nope"], ("invalid choice: 'nope'",)),
        ([], ("required: COMMAND",)),
        (["run", "--bogus"], ("unrecognized arguments: --bogus",)),
    ],
)
def test_cli_bad_arguments(capsys, argv, fragments):
    with pytest.raises(SystemExit) as info:
        cli.main(argv, out=io.StringIO(), err=io.StringIO())
    assert info.value.code == 2
    err = capsys.readouterr().err
    for fragment in fragments:
        assert fragment in err, err


def test_cli_output_directories_are_checked_before_any_work(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    for option in ("--figures", "--logs"):
        with pytest.raises(SystemExit) as info:
            cli.main(["figures", option, str(tmp_path / "file")], out=io.StringIO(),
                     err=io.StringIO())
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert f"argument {option}" in err and "is not a directory" in err
