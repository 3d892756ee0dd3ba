"""PolytopeUnion: simplification, containment, volume and the union Pontryagin difference."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from hierstl.sets import Approximation, Ball, Polytope, PolytopeUnion
from hierstl.sets.tolerance import slack

from .strategies import polygons, rng_of, seeds

L_OVERLAP = PolytopeUnion((Polytope.box([0, 0], [2, 1]), Polytope.box([0, 0], [1, 2])))
L_SPLIT = PolytopeUnion((Polytope.box([0, 0], [2, 1]), Polytope.box([0, 1], [1, 2])))


def box_r(r: float) -> Polytope:
    return Polytope.box([-r, -r], [r, r])


def test_validation():
    with pytest.raises(ValueError, match="needs dim"):
        PolytopeUnion(())
    with pytest.raises(ValueError, match="piece 1"):
        PolytopeUnion((box_r(1), Polytope.box([0, 0, 0], [1, 1, 1])))
    with pytest.raises(TypeError, match="piece 0"):
        PolytopeUnion((Ball([0, 0], 1.0),))
    assert PolytopeUnion((), dim=2).is_empty()


@given(st.lists(polygons(), min_size=1, max_size=5), seeds())
def test_simplify_keeps_point_set(pieces, seed):
    rng = rng_of(seed)
    # add a piece contained in another and a duplicate, to give simplify something to do
    extra = [pieces[0].pontryagin_difference(box_r(0.01)), pieces[-1]]
    U = PolytopeUnion(tuple(pieces) + tuple(p for p in extra if not p.is_empty()))
    S = U.simplify()
    assert len(S) <= len(pieces)
    X = rng.uniform(-6, 6, (1500, 2))
    assert np.array_equal(S.contains(X), U.contains(X))
    assert S.volume() == pytest.approx(U.volume(), rel=1e-7, abs=1e-9)


def test_simplify_merges_convex_pairs_only():
    halves = PolytopeUnion((Polytope.box([0, 0], [1, 1]), Polytope.box([1, 0], [2, 1])))
    S = halves.simplify()
    assert len(S) == 1 and S.pieces[0].equals(Polytope.box([0, 0], [2, 1]))
    assert len(L_OVERLAP.simplify()) == 2  # an L is not convex
    tri = PolytopeUnion(
        (
            Polytope.from_vertices([[0, 0], [1, 0], [0, 1]]),
            Polytope.from_vertices([[1, 0], [1, 1], [0, 1]]),
        )
    )
    assert len(tri.simplify()) == 1 and tri.is_convex()


def test_volume_and_subset():
    assert L_OVERLAP.volume() == pytest.approx(3.0)
    assert L_SPLIT.volume() == pytest.approx(3.0)
    assert L_OVERLAP.equals(L_SPLIT)
    # a box covered by two pieces but by neither alone
    B = Polytope.box([0.2, 0.2], [0.8, 1.8])
    two = PolytopeUnion((Polytope.box([0, 0], [1, 1]), Polytope.box([0, 1], [1, 2])))
    assert not any(B.is_subset(p) for p in two.pieces) and B.is_subset(two)
    assert not Polytope.box([0.2, 0.2], [1.2, 1.8]).is_subset(two)
    # a segment covered by two pieces (lower-dimensional containment)
    seg = Polytope.from_vertices([[0.5, 0.1], [0.5, 1.9]])
    assert seg.is_subset(two)
    assert not Polytope.from_vertices([[0.5, 0.1], [1.5, 1.9]]).is_subset(two)


@given(st.lists(polygons(), min_size=1, max_size=4), polygons(), seeds())
def test_difference_of_unions(pieces, Q, seed):
    U = PolytopeUnion(tuple(pieces))
    D = U.difference(Q)
    X = rng_of(seed).uniform(-6, 6, (800, 2))
    inU, inQ, inD = U.contains(X), Q.contains(X), D.contains(X)
    assert np.all(inD <= inU) and np.all(inD[inU & ~inQ])


def test_union_pontryagin_convex_union_is_exact():
    halves = PolytopeUnion((Polytope.box([0, 0], [1, 1]), Polytope.box([1, 0], [2, 1])))
    R = halves.pontryagin_difference(box_r(0.2))
    assert R.approximation is Approximation.EXACT
    assert R.equals(Polytope.box([0.2, 0.2], [1.8, 0.8]))
    # piecewise would lose the middle: ⊖ does not distribute over ∪
    piecewise = halves.pontryagin_difference(box_r(0.6), method="pieces")
    assert piecewise.is_empty() and not halves.pontryagin_difference(box_r(0.4)).is_empty()


def test_union_pontryagin_nonconvex_l_shape():
    r = 0.2
    truth = PolytopeUnion(
        (Polytope.box([r, r], [2 - r, 1 - r]), Polytope.box([r, r], [1 - r, 2 - r]))
    )
    comp = L_SPLIT.pontryagin_difference(box_r(r))
    pieces = L_SPLIT.pontryagin_difference(box_r(r), method="pieces")
    assert comp.approximation is Approximation.INNER
    assert pieces.approximation is Approximation.INNER
    assert comp.equals(truth)  # the complement construction is tight here
    assert pieces.is_subset(truth) and pieces.volume() < truth.volume() - 0.1


@given(st.lists(polygons(scale=3.0), min_size=2, max_size=4), st.floats(0.05, 0.6), seeds())
def test_union_pontryagin_is_sound(pieces, r, seed):
    U = PolytopeUnion(tuple(pieces))
    Q = Ball([0.0, 0.0], r).inner_polytope(6).with_approximation(Approximation.EXACT)
    R = U.pontryagin_difference(Q)
    assert R.approximation.is_inner
    assume(not R.is_empty())
    # (U ⊖ Q) ⊕ Q ⊆ U, checked by union containment and by sampling; INNER means inside, up to
    # the documented slack of the tolerance policy (U relaxed by slack(b), no more)
    U_relaxed = PolytopeUnion(tuple(Polytope(p.A, p.b + slack(p.b)) for p in U.pieces), 2)
    assert R.minkowski_sum(Q).is_subset(U_relaxed, strict=True)
    X = R.sample(30, rng_of(seed))
    Y = (X[:, None, :] + Q.sample(20, rng_of(seed + 1))[None]).reshape(-1, 2)
    assert np.all(U.contains(Y))
    # and it contains the piecewise inner approximation (up to 1e-6: slivers of the complement
    # are kept, which can shave a tolerance-thin strip)
    lo = U.pontryagin_difference(Q, method="pieces")
    assert lo.is_subset(PolytopeUnion(tuple(Polytope(p.A, p.b + 1e-6) for p in R.pieces), 2))


# A union of float32 pieces (a polygon split in two, a notch cut out): the complement method
# kept a sliver of H ⊖ Q that lay inside the grown complement (its intersection with it was
# thinner than the interior test), and (U ⊖ Q) ⊕ Q left U by 0.06.
NOTCHED = [
    [[-1.8387413024902344, -2.376136541366577], [-0.6394860744476318, -1.503880262374878],
     [-0.6394860744476318, 0.1932404637336731], [-2.2837510108947754, -0.7548903822898865]],
    [[-0.6394860744476318, -0.591751217842102], [0.6145898699760437, -0.591751217842102],
     [2.837932586669922, 1.0253562927246094], [1.200779676437378, 1.254391074180603],
     [-0.6394860744476318, 0.1932404637336731]],
    [[-0.6394860744476318, -1.503880262374878], [-0.21034333109855652, -1.19175124168396],
     [-0.6394860744476318, -1.19175124168396]],
    [[-0.039486076682806015, -1.067481279373169], [0.6145898699760437, -0.591751217842102],
     [-0.039486076682806015, -0.591751217842102]],
    [[-2.2837510108947754, -0.7548903822898865], [1.200779676437378, 1.254391074180603],
     [-0.6854137182235718, 1.518266201019287], [-2.7673254013061523, 1.006852626800537]],
]


def test_union_pontryagin_complement_is_inside_on_a_notched_union():
    U = PolytopeUnion(tuple(Polytope.from_vertices(v) for v in NOTCHED))
    Q = Ball([0.0, 0.0], 0.28964044927082055).inner_polytope(6).with_approximation(
        Approximation.EXACT)
    R = U.pontryagin_difference(Q, method="complement")
    assert R.approximation is Approximation.INNER and not R.is_empty()
    U_relaxed = PolytopeUnion(tuple(Polytope(p.A, p.b + slack(p.b)) for p in U.pieces), 2)
    assert R.minkowski_sum(Q).is_subset(U_relaxed, strict=True)
    rng = rng_of(0)
    for piece in R.pieces:  # and by sampling each piece's sum with Q
        S = piece.minkowski_sum(Q)
        assert np.all(U.contains(S.sample(500, rng)))


@given(st.lists(polygons(), min_size=1, max_size=3), seeds())
def test_closest_point_of_union(pieces, seed):
    U = PolytopeUnion(tuple(pieces))
    Y = rng_of(seed).uniform(-8, 8, (10, 2))
    X = U.closest_point(Y)
    best = np.min([np.linalg.norm(p.closest_point(Y) - Y, axis=1) for p in pieces], axis=0)
    assert np.allclose(np.linalg.norm(X - Y, axis=1), best) and np.all(U.contains(X))


def test_piecewise_maps():
    U = L_SPLIT
    assert U.translate([1.0, 1.0]).contains([2.5, 1.5])
    assert U.affine_image(2 * np.eye(2)).volume() == pytest.approx(12.0)
    assert U.preimage(2 * np.eye(2)).volume() == pytest.approx(0.75)
    assert U.project([0]).simplify().pieces[0].equals(Polytope.box([0], [2]))
    assert U.minkowski_sum(box_r(0.5)).contains([2.4, 1.4])
    assert U.bounding_box().equals(Polytope.box([0, 0], [2, 2]))
    assert U.convex_hull().volume() == pytest.approx(3.5)
