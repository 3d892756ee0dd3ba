"""Approximation flags: combination rules and the require guard."""

import itertools

import pytest

from hierstl.sets import Approximation, combine, flip, require

E, I, O, X = (Approximation.EXACT, Approximation.INNER, Approximation.OUTER, Approximation.UNKNOWN)


def test_combine_table():
    assert combine() is E and combine(E, E) is E
    assert combine(E, I) is I and combine(I, I, E) is I
    assert combine(O, E) is O
    assert combine(I, O) is X and combine(X, E) is X
    assert combine([I, E], O) is X


def test_combine_is_commutative_and_associative():
    for a, b, c in itertools.product((E, I, O, X), repeat=3):
        assert combine(a, b) is combine(b, a)
        assert combine(combine(a, b), c) is combine(a, combine(b, c))


def test_flip_and_guarantees():
    assert flip(I) is O and flip(O) is I and flip(E) is E and flip(X) is X
    assert I.is_inner and not I.is_outer and E.is_inner and E.is_outer
    assert not X.is_inner and not X.is_outer
    require(E, I)
    with pytest.raises(ValueError, match="flagged OUTER"):
        require(O, I, "tube")
    with pytest.raises(TypeError):
        combine(E, "exact")
