"""Hypothesis strategies for STL formulas and signals (shared by the tests in tests/stl)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    Eventually,
    Interval,
    NormBallFunction,
    Not,
    Or,
    RegionFunction,
    Release,
    TrueFormula,
    Until,
)

N_Y = 2


def box(lo, hi, name=None) -> RegionFunction:
    """Axis-aligned box [lo, hi] as a RegionFunction."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = lo.size
    A = np.vstack([np.eye(n), -np.eye(n)])
    return RegionFunction(A, np.concatenate([hi, -lo]), name=name)


REGIONS = {
    "Ra": box([-2, -2], [2, 2], "Ra"),
    "Rb": box([0, -5], [5, 1], "Rb"),
    "Rc": RegionFunction([[1.0, 1.0], [-1.0, 0.0], [0.0, -2.0]], [3.0, 1.0, 2.0], name="Rc"),
}

small_int = st.integers(-3, 3).map(float)


@st.composite
def affine_atoms(draw) -> Atom:
    a = (draw(small_int), draw(small_int))
    b = draw(st.integers(-6, 6).map(float))
    return Atom(AffineFunction(a, b), negated=draw(st.booleans()), strict=draw(st.booleans()))


@st.composite
def ball_atoms(draw) -> Atom:
    c = (draw(small_int), draw(small_int))
    r = draw(st.integers(0, 6).map(float))
    return Atom(NormBallFunction(c, r), negated=draw(st.booleans()), strict=draw(st.booleans()))


@st.composite
def region_atoms(draw) -> Atom:
    name = draw(st.sampled_from(sorted(REGIONS)))
    neg = draw(st.booleans())
    return Atom(REGIONS[name], negated=neg, name=name, strict=neg)


@st.composite
def intervals(draw, unbounded_left_zero: bool = False, max_end: int = 6) -> Interval:
    a = draw(st.integers(0, max_end - 2))
    kind = draw(st.sampled_from(["closed", "closed", "open", "unbounded"]))
    if kind == "unbounded":
        return Interval(0 if unbounded_left_zero else a, math.inf)
    width = draw(st.integers(0 if kind == "closed" else 1, max_end - a))
    return Interval(a, a + width, kind == "closed")


def formulas(
    atoms=None,
    *,
    negation: bool = False,
    true: bool = False,
    release: bool = True,
    unbounded_left_zero: bool = False,
    max_leaves: int = 7,
    interval_strategy=None,
):
    """Random formulas over ``atoms`` (default: affine atoms in y1, y2)."""
    atoms = atoms if atoms is not None else affine_atoms()
    leaves = st.one_of(atoms, st.just(TrueFormula())) if true else atoms
    iv = interval_strategy if interval_strategy is not None else intervals(unbounded_left_zero)

    def extend(children):
        options = [
            st.tuples(children, children).map(lambda p: And(p)),
            st.tuples(children, children).map(lambda p: Or(p)),
            st.tuples(children, iv).map(lambda p: Eventually(*p)),
            st.tuples(children, iv).map(lambda p: Always(*p)),
            st.tuples(children, children, iv).map(lambda p: Until(*p)),
        ]
        if release:
            options.append(st.tuples(children, children, iv).map(lambda p: Release(*p)))
        if negation:
            options.append(children.map(Not))
            options.append(st.tuples(children, children).map(lambda p: Or((Not(p[0]), p[1]))))
        return st.one_of(options)

    return st.recursive(leaves, extend, max_leaves=max_leaves)


values = st.one_of(st.integers(-5, 5).map(float), st.floats(-10, 10, allow_nan=False))


def signals(min_T: int = 1, max_T: int = 14, batch: int | None = None):
    """Signals of shape (T, 2) (or (batch, T, 2)) with many ties (integer values)."""

    @st.composite
    def build(draw):
        T = draw(st.integers(min_T, max_T))
        shape = (T, N_Y) if batch is None else (batch, T, N_Y)
        return draw(hnp.arrays(float, shape, elements=values))

    return build()


@st.composite
def dyadic_times(draw, T: int) -> np.ndarray:
    """Strictly increasing sample times with exactly representable (dyadic) steps."""
    steps = draw(
        st.lists(st.sampled_from([0.25, 0.5, 0.75, 1.0, 1.5, 2.0]), min_size=T, max_size=T)
    )
    start = draw(st.sampled_from([0.0, 0.5, 3.0]))
    return start + np.concatenate([[0.0], np.cumsum(steps[1:])])


@st.composite
def dyadic_intervals(draw) -> Interval:
    a = draw(st.integers(0, 12)) / 4
    kind = draw(st.sampled_from(["closed", "open", "unbounded"]))
    if kind == "unbounded":
        return Interval(a, math.inf)
    width = draw(st.integers(0 if kind == "closed" else 1, 16)) / 4
    return Interval(a, a + width, kind == "closed")
