"""Construction: structure, flags, refusals, leak-freedom, and the MILP oracle."""

from __future__ import annotations

import numpy as np
import pytest

from hierstl.sets import Approximation, Polytope
from hierstl.stl import parse
from hierstl.ttlt import (
    BackwardModel,
    OverlapError,
    UnsupportedFormulaError,
    construct,
)

from ._oracle import feasible
from .conftest import A_PAPER, B_PAPER, SMALL_REGIONS, box


def test_small_tree_structure_and_flags(small_tree):
    t = small_tree
    assert t.approximation is Approximation.EXACT
    text = str(t)
    for part in ("∧", "F [0,4] steps", "G [0,2] steps", "F [7,10] steps", "G [0,∞]",
                 "activations 0…4", "EXACT"):
        assert part in text, part
    assert len(t.plan.tasks) == 2
    assert [p.kind for p in t.plan.tasks] == ["FG", "F"]
    assert t.depth() >= 4


def _integrator():
    return BackwardModel(np.eye(2), np.eye(2), box([-1, -1], [1, 1]))


def test_leak_case_is_excluded_by_the_sequenced_construction():
    """F[0,2] A ∧ F[3,5] B: z0 = (2, 0) is in both tubes built separately, not in the
    conjunction's; the MILP oracle confirms no input sequence exists."""
    regions = {"A": box([-0.5, -0.5], [0.5, 0.5]), "B": box([4.5, -0.5], [5.5, 0.5])}
    model = _integrator()
    fa = construct(model, parse("F[0,2] A", predicates=regions))
    fb = construct(model, parse("F[3,5] B", predicates=regions))
    both = construct(model, parse("F[0,2] A & F[3,5] B", predicates=regions))
    z0 = np.array([2.0, 0.0])
    assert fa.satisfiable_set().contains(z0) and fb.satisfiable_set().contains(z0)
    assert not both.satisfiable_set().contains(z0)
    spec = [("eventually", _u(regions["A"]), 0, 2), ("eventually", _u(regions["B"]), 3, 5)]
    assert not feasible(np.eye(2), np.eye(2), None, [-1, -1], [1, 1], z0, 5, spec)
    # and a state of the conjunction's root set is feasible
    z1 = np.array([1.0, 0.0])
    assert both.satisfiable_set().contains(z1)
    assert feasible(np.eye(2), np.eye(2), None, [-1, -1], [1, 1], z1, 5, spec)


def _u(P):
    from hierstl.sets import PolytopeUnion

    return PolytopeUnion((P,), P.dim)


def test_safety_restricts_the_reach_recursion():
    """An obstacle wall: states that could reach S only through O are excluded."""
    regions = {"X": box([0, 0], [6, 4]), "O": box([2.2, -1], [3.8, 3.0]),
               "S": box([4.5, 0.5], [5.5, 1.5])}
    model = _integrator()
    alone = construct(model, parse("F[0,3] S", predicates=regions))
    safe = construct(model, parse("G[0,inf)(X & !O) & F[0,3] S", predicates=regions))
    z0 = np.array([1.5, 1.0])  # 3 steps straight through the wall (too wide to jump)
    assert alone.satisfiable_set().contains(z0)
    assert not safe.satisfiable_set().contains(z0)


def test_overlapping_tasks_refused_and_naive_flagged(small_model):
    regions = SMALL_REGIONS
    phi = parse("F[0,5] S1 & F[3,8] S2", predicates=regions)
    with pytest.raises(OverlapError, match=r"F\[0,5\] S1.*F\[3,8\] S2"):
        construct(small_model, phi)
    t = construct(small_model, phi, overlap="intersect")
    assert t.approximation is Approximation.UNKNOWN
    assert "NONE" in t.guarantee


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("G[0,5] F[0,2] S1", "G over a temporal"),
        ("F[0,5] F[0,2] S1", "F over Eventually"),
        ("F[0,5] S1 | F[6,8] S2", "disjunction of temporal"),
        ("F[0,inf) S1", "unbounded F"),
        ("F[0,5] G[0,inf) S1", "unbounded G"),
        ("(F[0,2] S1) U[0,5] S2", "U with temporal"),
    ],
)
def test_outside_fragment_refused_naming_subformula(small_model, text, fragment):
    phi = parse(text, predicates=SMALL_REGIONS)
    with pytest.raises(UnsupportedFormulaError, match=fragment):
        construct(small_model, phi)


def test_window_without_samples_refused():
    model = BackwardModel(np.eye(2), np.eye(2), box([-1, -1], [1, 1]), sampling_period=1.0)
    phi = parse("F[0.2,0.7] S", predicates={"S": box([0, 0], [1, 1])})
    with pytest.raises(UnsupportedFormulaError, match="selects no sample"):
        construct(model, phi)


def test_until_closed_interval(small_model):
    """ψ₁ U ψ₂ needs ψ₁ at the satisfying step too (Definition 2.1, closed interval)."""
    regions = {"Left": box([0, 0], [3, 1]), "Right": box([2.5, 0], [4, 1])}
    t = construct(_integrator(), parse("Left U[0,3] Right", predicates=regions))
    S = t.satisfiable_set()
    assert S.contains(np.array([0.5, 0.5]))      # walk right inside L into L ∩ R
    assert not S.contains(np.array([3.5, 0.5]))  # in R but not in L at the satisfying step


def _sample_consistent(S, rng, lo, hi, n, h=2e-3):
    pts = []
    dirs = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [-1, 1], [1, -1], [-1, -1]])
    while len(pts) < n:
        z = lo + (hi - lo) * rng.random(2)
        inside = bool(S.contains(z))
        if all(bool(S.contains(z + h * d)) == inside for d in dirs):
            pts.append((z, inside))
    return pts


def test_tubes_against_milp_oracle(small_tree):
    """States inside the root set admit a satisfying input sequence, states outside none."""
    R = SMALL_REGIONS
    S = small_tree.satisfiable_set()
    safe = small_tree.find("X & !O").at(0)
    spec = [("always", safe, 0, 12), ("eventually_always", _u(R["S1"]), 0, 4, 0, 2),
            ("eventually", _u(R["S2"]), 7, 10)]
    rng = np.random.default_rng(3)
    pts = _sample_consistent(S, rng, np.array([0.0, 0.0]), np.array([6.0, 4.0]), 24)
    n_in = sum(1 for _, i in pts if i)
    assert 0 < n_in < len(pts)
    for z, inside in pts:
        ok = feasible(A_PAPER, B_PAPER, None, [-2.2, -2.2], [2.2, 2.2], z, 12, spec)
        assert ok == inside, (z, inside)


def test_task_tube_at_later_step_against_oracle(small_tree):
    """The F S2 task tube at k = 8 (2 steps left in its window, safety on)."""
    R = SMALL_REGIONS
    task = small_tree.plan.tasks[1]
    S = task.tube.at(8)
    safe = small_tree.find("X & !O").at(0)
    spec = [("always", safe, 0, 2), ("eventually", _u(R["S2"]), 0, 2)]
    rng = np.random.default_rng(5)
    for z, inside in _sample_consistent(S, rng, np.array([0.0, 0.0]), np.array([6.0, 4.0]), 16):
        assert feasible(A_PAPER, B_PAPER, None, [-2.2, -2.2], [2.2, 2.2], z, 2, spec) == inside


def test_domain_must_match_output_dimension(small_model):
    with pytest.raises(ValueError, match="domain"):
        construct(small_model, parse("F[0,2] S1", predicates=SMALL_REGIONS),
                  domain=Polytope.box([0], [1]))
