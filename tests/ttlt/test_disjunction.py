"""Disjunctions of temporal formulas: ∧ distributed over ∨, one tree per branch, the root the
union, the online synthesis committed to a branch at k = 0."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.errors import NotSatisfiableError, UnsupportedFormulaError
from hierstl.hierarchy import HierarchicalController, closed_loop
from hierstl.sets import Approximation, PolytopeUnion
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import parse
from hierstl.systems import AbstractSystem, ConcreteSystem
from hierstl.ttlt import BackwardModel, OperatorKind, construct, explain_unsatisfiable
from hierstl.ttlt.branches import disjunctive_branches
from hierstl.ttlt.online import OnlineSynthesizer
from hierstl.ttlt.options import MAX_BRANCHES
from hierstl.ttlt.plan import DisjunctionPlan

from ._oracle import feasible
from .conftest import A_PAPER, B_PAPER, SMALL_REGIONS, box

# reach S1 (right) early, or S2 (left) later; both under the safety conjunct
TEXT = "G[0,inf)(X & !O) & (F[0,3] S1 | F[5,7] S2)"
BRANCHES = ("G[0,inf)(X & !O) & F[0,3] S1", "G[0,inf)(X & !O) & F[5,7] S2")


def _u(P):
    return PolytopeUnion((P,), P.dim)


@pytest.fixture(scope="module")
def trees(small_model):
    phi = parse(TEXT, predicates=SMALL_REGIONS)
    return construct(small_model, phi), [construct(small_model, parse(b, predicates=SMALL_REGIONS))
                                         for b in BRANCHES]


def test_branches_distribute_and_over_or():
    R = SMALL_REGIONS
    f = parse("(F[0,2] S1 | F[3,4] S2) & (F[5,6] S1 | F[7,8] S2) & G[0,inf) X", predicates=R)
    got = [str(b) for b in disjunctive_branches(f)]
    assert len(got) == 4 and all("G[0,inf) X" in b for b in got)
    # a disjunction of state formulas stays a set union (one branch)
    assert len(disjunctive_branches(parse("F[0,3] (S1 | S2)", predicates=R))) == 1


def test_root_is_the_union_of_the_branch_roots(trees):
    tree, parts = trees
    assert isinstance(tree.plan, DisjunctionPlan)
    assert tree.root.child.kind is OperatorKind.OR and len(tree.root.child.children) == 2
    assert tree.approximation is Approximation.EXACT
    for k in range(tree.horizon + 1):
        union = [t.root.at(k) for t in parts]  # (empty beyond a branch's horizon)
        got = tree.root.at(k)
        for s in union:
            assert s.is_subset(got)
        for p in got.pieces:
            assert any(p.is_subset(s) for s in union)


def _sample(S, rng, n):
    out = []
    while len(out) < n:
        z = np.array([6.0, 4.0]) * rng.random(2)
        h = 2e-3
        inside = bool(S.contains(z))
        if all(bool(S.contains(z + h * d)) == inside
               for d in np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])):
            out.append((z, inside))
    return out


def test_root_against_milp_oracle(trees):
    """z ∈ root ⇔ some branch admits a satisfying input sequence (independent MILP)."""
    tree, _ = trees
    R = SMALL_REGIONS
    safe = tree.plan.branches[0].find("X & !O").at(0)
    specs = ([("always", safe, 0, 9), ("eventually", _u(R["S1"]), 0, 3)],
             [("always", safe, 0, 9), ("eventually", _u(R["S2"]), 5, 7)])
    pts = _sample(tree.satisfiable_set(), np.random.default_rng(11), 24)
    assert 0 < sum(i for _, i in pts) < len(pts)
    for z, inside in pts:
        ok = any(feasible(A_PAPER, B_PAPER, None, [-2.2, -2.2], [2.2, 2.2], z, 9, spec)
                 for spec in specs)
        assert ok == inside, (z, inside)


def test_online_commits_to_a_branch_that_contains_z0(trees):
    tree, parts = trees
    syn = OnlineSynthesizer(tree, rule="least_norm")
    only2 = [z for z, _ in _sample(parts[1].satisfiable_set(), np.random.default_rng(2), 400)
             if parts[1].satisfiable_set().contains(z)
             and not parts[0].satisfiable_set().contains(z)]
    assert only2, "the layout must leave states from which only the second branch works"
    z = only2[0]
    pr = syn.initial_progress(z)
    assert pr.branch == 1
    v, pr2, info = syn.step(z, 0, pr)
    assert pr2.branch == 1 and "committed to branch 2" in info.events[0]
    with pytest.raises(ValueError, match="disjunction"):
        syn.update(pr.__class__(0, None, (None,), (None,)), z, 0)


def test_closed_loop_satisfies_the_disjunction(small_model):
    """Algorithm 2 with the tree of φ^ε: from sampled initial states of either branch, every
    realization satisfies φ and the abstract run satisfies φ^ε."""
    from hierstl.interface import AffineInterface

    eps = 0.01
    phi = parse(TEXT, predicates=SMALL_REGIONS)
    tree = construct(small_model, phi.tighten(eps))
    dyn = AffineDynamics(A_PAPER, B_PAPER)
    abstract = AbstractSystem.from_affine(dyn, box([-2.2, -2.2], [2.2, 2.2]), 1.0)
    concrete = ConcreteSystem.from_affine(dyn, box([-3, -3], [3, 3]),
                                          box([-1e-4, -1e-4], [1e-4, 1e-4]), 1.0)
    itf = AffineInterface(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2))  # u = v
    ctrl = HierarchicalController(tree, concrete, abstract, itf, rule="least_norm")
    first = tree.plan.branches[0].satisfiable_set()
    inside = [z for z, i in _sample(tree.satisfiable_set(), np.random.default_rng(4), 400) if i]
    starts = ([z for z in inside if first.contains(z)][:3]
              + [z for z in inside if not first.contains(z)][:3])
    branches = set()
    for z0 in starts:
        res = closed_loop(ctrl, z0, 9, n_runs=5, eps=eps, formula=phi)
        assert res.abstract.rho_eps >= -1e-9 and res.all_satisfied and res.precision_kept
        branches.add(res.abstract.events[0].split("branch ")[1][0])
    assert branches == {"1", "2"}, branches


def test_robust_disjunction_is_flagged_inner():
    model = BackwardModel(AffineDynamics(A_PAPER, B_PAPER), box([-2.2, -2.2], [2.2, 2.2]),
                          W=box([-0.05, -0.05], [0.05, 0.05]), sampling_period=1.0)
    t = construct(model, parse(TEXT, predicates=SMALL_REGIONS))
    assert t.approximation is Approximation.INNER and "inner approximation" in t.guarantee


def test_unsatisfiable_disjunction_names_every_branch(small_model):
    phi = parse("G[0,inf)(X & !O) & (F[0,1] S1 | F[0,1] S2)", predicates=SMALL_REGIONS)
    tree = construct(small_model, phi)
    z = np.array([3.0, 3.5])  # far from both targets within one step
    assert not tree.satisfiable_set().contains(z)
    why = explain_unsatisfiable(tree, z)
    assert "branch 1" in why and "branch 2" in why and "F[0,1] S1" in why
    with pytest.raises(NotSatisfiableError, match="no branch of the disjunction"):
        OnlineSynthesizer(tree).initial_progress(z)


def test_too_many_branches_are_refused(small_model):
    n = 5  # 2^5 = 32 > MAX_BRANCHES
    text = " & ".join(f"(F[{2 * i},{2 * i}] S1 | F[{2 * i},{2 * i}] S2)" for i in range(n))
    assert 2**n > MAX_BRANCHES
    with pytest.raises(UnsupportedFormulaError, match=f"max_branches = {MAX_BRANCHES}"):
        construct(small_model, parse(text, predicates=SMALL_REGIONS), overlap="orders")
    with pytest.raises(UnsupportedFormulaError, match="max_branches = 4 branches"):
        construct(small_model, parse(text, predicates=SMALL_REGIONS), max_branches=4,
                  overlap="orders")
    # the default falls back to the general construction, which builds it
    tree = construct(small_model, parse(text, predicates=SMALL_REGIONS))
    assert type(tree.plan).__name__ == "ModePlan"
    with pytest.raises(ValueError, match="max_branches must be an integer"):
        construct(small_model, parse(text, predicates=SMALL_REGIONS), max_branches=0)


# -- overlapping reach tasks: one branch per completion order -------------------------------------
ORDER_REGIONS = {"X": box([0, 0], [6, 4]), "A": box([0.2, 0.2], [1.2, 1.2]),
                 "B": box([4.8, 2.8], [5.8, 3.8])}


def test_overlapping_f_tasks_become_orders_exactly(small_model):
    """F[0,6] A ∧ F[1,6] B: both orders, root = union, exact — checked by the MILP oracle,
    which knows nothing of orders."""
    phi = parse("G[0,inf) X & F[0,6] A & F[1,6] B", predicates=ORDER_REGIONS)
    tree = construct(small_model, phi)
    plan = tree.plan
    assert isinstance(plan, DisjunctionPlan) and plan.kind == "orders"
    assert set(plan.labels) == {"F[0,6] A → F[1,6] B", "F[1,6] B → F[0,6] A"}
    assert tree.approximation is Approximation.EXACT
    R = ORDER_REGIONS
    spec = [("always", _u(R["X"]), 0, 6), ("eventually", _u(R["A"]), 0, 6),
            ("eventually", _u(R["B"]), 1, 6)]
    pts = _sample(tree.satisfiable_set(), np.random.default_rng(8), 24)
    assert 0 < sum(i for _, i in pts) < len(pts)
    for z, inside in pts:
        ok = feasible(A_PAPER, B_PAPER, None, [-2.2, -2.2], [2.2, 2.2], z, 6, spec)
        assert ok == inside, (z, inside)
    # each order alone is a proper part: near A the order A → B, near B the order B → A
    near_a, near_b = np.array([1.0, 1.0]), np.array([5.0, 3.0])
    assert OnlineSynthesizer(tree).initial_progress(near_a).branch == 0
    assert OnlineSynthesizer(tree).initial_progress(near_b).branch == 1


def test_orders_closed_loop(small_model):
    from hierstl.interface import AffineInterface

    eps = 0.01
    phi = parse("G[0,inf) X & F[0,6] A & F[1,6] B", predicates=ORDER_REGIONS)
    tree = construct(small_model, phi.tighten(eps))
    dyn = AffineDynamics(A_PAPER, B_PAPER)
    abstract = AbstractSystem.from_affine(dyn, box([-2.2, -2.2], [2.2, 2.2]), 1.0)
    concrete = ConcreteSystem.from_affine(dyn, box([-3, -3], [3, 3]),
                                          box([-1e-4, -1e-4], [1e-4, 1e-4]), 1.0)
    itf = AffineInterface(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2))
    ctrl = HierarchicalController(tree, concrete, abstract, itf, rule="least_norm")
    for z0 in (np.array([1.0, 1.0]), np.array([5.0, 3.0])):
        res = closed_loop(ctrl, z0, 6, n_runs=5, eps=eps, formula=phi)
        assert res.all_satisfied and res.abstract.rho_eps >= -1e-9
        assert "order of the overlapping tasks" in res.abstract.events[0]


def test_overlap_with_fg_is_sound_and_flagged_inner(small_model):
    phi = parse("F[0,3] G[0,1] A & F[1,5] B", predicates=ORDER_REGIONS)
    tree = construct(small_model, phi, overlap="orders")
    assert tree.plan.kind == "orders" and tree.approximation is Approximation.INNER
    assert "interleaving" in tree.guarantee
    R = ORDER_REGIONS
    spec = [("eventually_always", _u(R["A"]), 0, 3, 0, 1), ("eventually", _u(R["B"]), 1, 5)]
    for z, inside in _sample(tree.satisfiable_set(), np.random.default_rng(9), 16):
        if inside:  # sound: every root state admits a satisfying sequence
            assert feasible(A_PAPER, B_PAPER, None, [-2.2, -2.2], [2.2, 2.2], z, 6, spec)


def test_overlaps_that_cannot_be_ordered_are_refused(small_model):
    from hierstl.errors import OverlapError

    R = ORDER_REGIONS
    with pytest.raises(OverlapError, match="an until"):
        construct(small_model, parse("X U[0,4] A & F[2,5] B", predicates=R), overlap="orders")
    four = " & ".join(f"F[0,{3 + i}] {n}" for i, n in enumerate(["A", "B", "A", "B"]))
    with pytest.raises(OverlapError, match="24 orders, more than max_branches = 6"):
        construct(small_model, parse(four, predicates=R), max_branches=6, overlap="orders")
    # the default builds both by completion subsets instead
    assert type(construct(small_model, parse("X U[0,4] A & F[2,5] B", predicates=R)).plan
                ).__name__ == "ModePlan"
    assert type(construct(small_model, parse(four, predicates=R), max_branches=6).plan
                ).__name__ == "ModePlan"
    assert len(construct(small_model, parse(four, predicates=R)).plan.branches) == 24
    with pytest.raises(OverlapError, match="overlap in time"):
        construct(small_model, parse("F[0,4] A & F[2,5] B", predicates=R), overlap="refuse")


def test_commit_goes_to_the_deepest_branch(trees):
    """From states in several branch roots a branch with the most slack is chosen (ties: the
    nearest first target)."""
    from hierstl.ttlt.online import membership_depth

    tree, _ = trees
    syn = OnlineSynthesizer(tree)
    roots = [b.root.at(0) for b in tree.plan.branches]
    both = [z for z, i in _sample(tree.satisfiable_set(), np.random.default_rng(6), 300)
            if i and all(r.contains(z) for r in roots)]
    assert len(both) >= 5
    for z in both[:20]:
        d = [membership_depth(r, z) for r in roots]
        chosen = syn.initial_progress(z).branch
        assert d[chosen] >= max(d) - 1e-8 and max(d) >= 0


_LEAVES = ["F[0,2] y1 >= 0.5", "G[1,3] y2 <= 0.2", "F[1,4] G[0,1] y1 + y2 >= 0",
           "y1 <= 0.7", "y2 >= -0.5 U[0,3] y1 >= 0.1", "G[0,2] (y1 >= 0 | y2 >= 0.3)"]


@st.composite
def and_or_trees(draw, depth: int = 3):
    if depth == 0 or draw(st.integers(0, 2)) == 0:
        return draw(st.sampled_from(_LEAVES))
    op = draw(st.sampled_from([" & ", " | "]))
    parts = [draw(and_or_trees(depth - 1)) for _ in range(draw(st.integers(2, 3)))]
    return "(" + op.join(parts) + ")"


@given(and_or_trees(), st.integers(0, 2**32 - 1))
def test_branches_are_an_equivalent_dnf(text, seed):
    """ρ^φ = max over the branches of ρ^branch on random signals (∧ distributes over ∨ exactly:
    min/max distributivity), whenever the expansion stays within MAX_BRANCHES."""
    f = parse(text)
    try:
        branches = disjunctive_branches(f)
    except UnsupportedFormulaError:
        return
    y = np.random.default_rng(seed).uniform(-1, 1, (4, 8, 2))
    rho = f.robustness(y)
    best = np.max([b.robustness(y) for b in branches], axis=0)
    assert np.allclose(rho, best, atol=1e-12)
