"""The ε sweep of Example 4.1: closed forms against the library's checkers and the tree."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.design import max_input_set
from hierstl.examples import example41_epsilon_sweep, example41_exact, example41_systems
from hierstl.interface import paper_interface
from hierstl.relation import Verdict, check_relation
from hierstl.sets import Ball
from hierstl.systems import AbstractSystem


def test_paper_point_matches_exact_sets():
    (row,) = example41_epsilon_sweep([Fraction(1, 2)])
    ex = example41_exact()
    assert row.v_bar == Fraction("3.95")
    assert row.relation_holds and row.theorem31_holds
    assert row.abstract_radius == ex.abstract_radius
    assert row.hierarchical_radius == ex.hierarchical_radius
    assert not row.hierarchical_larger


def test_bad_precision_is_refused():
    with pytest.raises(ValueError, match="eps_values"):
        example41_epsilon_sweep([0.0])
    with pytest.raises(ValueError, match="eps_values"):
        example41_epsilon_sweep([0.1], gain=None)


@given(st.fractions(min_value=Fraction(21, 100), max_value=Fraction(5, 2), max_denominator=200))
def test_best_gain_ties_with_the_direct_set(eps):
    # With K = 2 + w̄/ε the shifted abstract tube r′_s + ε obeys the concrete recursion exactly,
    # so the hierarchical set equals S^Σ_φ: it is never strictly larger in this example.
    (row,) = example41_epsilon_sweep([eps], gain=None)
    assert row.relation_holds
    assert row.hierarchical_radius == row.direct_radius


@given(st.fractions(min_value=Fraction(41, 100), max_value=Fraction(2), max_denominator=200),
       st.fractions(min_value=Fraction(2), max_value=Fraction(3), max_denominator=50))
def test_no_gain_beats_the_direct_set(eps, gain):
    (row,) = example41_epsilon_sweep([eps], gain=gain)
    if row.hierarchical_radius is not None:
        assert row.hierarchical_radius <= row.direct_radius


@pytest.mark.parametrize("eps", [0.3, 0.4, 0.5, 0.8])
def test_closed_form_agrees_with_the_checkers(eps):
    (row,) = example41_epsilon_sweep([eps])
    concrete, abstract, _ = example41_systems()
    itf = paper_interface(float(row.gain), dim=2)
    bound = max_input_set(concrete, abstract, itf, eps, kind="ball")
    assert bound.value == pytest.approx(float(row.v_bar), abs=1e-6)
    ab = AbstractSystem.from_affine(abstract.affine, Ball(np.zeros(2), float(row.v_bar) - 1e-9),
                                    abstract.sampling_period)
    report = check_relation(concrete, ab, itf, eps)
    expected = Verdict.CERTIFIED if row.relation_holds else Verdict.FALSIFIED
    assert report.verdict == expected
