"""Atoms and state formulas as sets: membership agrees with the robustness sign."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.errors import UnsupportedFormulaError
from hierstl.sets import Approximation, Ball, Polytope
from hierstl.stl import AffineFunction, Atom, CallableFunction, NormBallFunction, parse
from hierstl.ttlt import atom_set, lift, state_formula_set

DOMAIN = Polytope.box([-5, -5], [5, 5])
O = Polytope.box([-1, -2], [2, 1])

coef = st.floats(-3, 3, allow_nan=False)


def _agree(ls, value, pts, band):
    inside = np.asarray(ls.set.contains(pts)) if ls.set is not None else np.ones(len(pts), bool)
    v = value(pts)
    far = np.abs(v) > band
    return np.all(inside[far] == (v[far] >= 0))


@given(coef, coef, coef, st.booleans(), st.floats(0, 1))
def test_affine_atom_exact(a1, a2, b, neg, margin):
    atom = Atom(AffineFunction((a1, a2), b), negated=neg, margin=margin)
    ls = atom_set(atom, 2, DOMAIN)
    assert ls.approximation is Approximation.EXACT
    pts = np.random.default_rng(0).uniform(-5, 5, (200, 2))
    assert _agree(ls, atom.value, pts, 1e-9)


@given(st.booleans(), st.floats(0, 0.8))
def test_region_atom_exact_in_domain(neg, margin):
    phi = parse("!O" if neg else "O", predicates={"O": O}).tighten(margin)
    ls = state_formula_set(phi, 2, DOMAIN)
    assert ls.approximation is Approximation.EXACT
    pts = np.random.default_rng(1).uniform(-5, 5, (400, 2))
    assert _agree(ls, phi.value, pts, 1e-9)


@given(st.floats(0.5, 4), st.booleans())
def test_ball_atoms_are_inner_with_stated_bound(r, neg):
    atom = Atom(NormBallFunction((0.5, -0.5), r), negated=neg)
    ls = atom_set(atom, 2, DOMAIN, ball_facets=32)
    assert ls.approximation is Approximation.INNER
    err = (Ball.outer_error if neg else Ball.inner_error)(r, 32)
    assert any(f"{err:.3g}" in n for n in ls.notes)
    pts = np.random.default_rng(2).uniform(-5, 5, (600, 2))
    inside = np.asarray(ls.set.contains(pts))
    v = atom.value(pts)
    assert np.all(v[inside] >= -1e-9)            # sound: the polygon satisfies the atom
    assert np.all(inside[v >= err + 1e-9])      # and misses at most the stated band


def test_state_formula_combinations():
    phi = parse("(A | B) & !O", predicates={"A": Polytope.box([-4, -4], [0, 0]),
                                            "B": Polytope.box([0, 0], [4, 4]), "O": O})
    ls = state_formula_set(phi, 2, DOMAIN)
    pts = np.random.default_rng(3).uniform(-5, 5, (500, 2))
    v = phi.robustness(pts[:, None, :])[:, 0]
    inside = np.asarray(ls.set.contains(pts))
    far = np.abs(v) > 1e-9
    assert np.all(inside[far] == (v[far] >= 0))


def test_refusals_name_the_atom():
    with pytest.raises(UnsupportedFormulaError, match="no set representation"):
        atom_set(Atom(CallableFunction(lambda y: y[..., 0], lipschitz=1.0, name="q")), 2)
    with pytest.raises(UnsupportedFormulaError, match="needs a bounded domain"):
        state_formula_set(parse("!O", predicates={"O": O}), 2, None)
    with pytest.raises(UnsupportedFormulaError, match="not a state formula"):
        state_formula_set(parse("F[0,1] O", predicates={"O": O}), 2, DOMAIN)


def test_lift_through_output_map():
    S = Polytope.box([0], [1])
    from hierstl.sets import PolytopeUnion

    C = np.array([[1.0, 1.0]])
    L = lift(PolytopeUnion((S,), 1), C)
    pts = np.random.default_rng(4).uniform(-2, 2, (300, 2))
    assert np.array_equal(np.asarray(L.contains(pts)), (pts.sum(1) >= 0) & (pts.sum(1) <= 1))
    assert lift(None, C) is None
