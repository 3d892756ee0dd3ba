"""The general construction (every PNF formula, Lemma 2.1): the shapes of issue 12 on Σ′₁ of
Section V with ε = 0.6, and random PNF formulas — checked against an independent MILP oracle
(tests/ttlt/_stl_milp.py) and by closed-loop runs whose robustness the STL layer computes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from hierstl.errors import NotSatisfiableError, TreeTooLargeError
from hierstl.examples.section5 import EPS, K, section5_systems
from hierstl.hierarchy import HierarchicalController, closed_loop, initialize
from hierstl.interface import paper_interface
from hierstl.sets import Approximation
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import Always, And, Atom, Eventually, Interval, Or, Release, Until, parse
from hierstl.ttlt import ModePlan, construct
from hierstl.ttlt.online import OnlineSynthesizer, membership_depth

from ._shapes import SHAPES, Z0, regions
from ._stl_milp import satisfiable
from .conftest import A_PAPER, B_PAPER, SMALL_REGIONS

V_LO, V_HI = [-2.2, -2.2], [2.2, 2.2]


@pytest.fixture(scope="module")
def sigma():
    return section5_systems()


@pytest.fixture(scope="module")
def shape_trees(sigma):
    _, abstract, _ = sigma
    R = regions()
    out = {}
    for name, text in SHAPES.items():
        phi = parse(text, predicates=R)
        out[name] = (phi, initialize(abstract, phi, EPS))
    return out


def _samples(tree, rng, n_in, n_out, box_lo=(0.6, 0.6), box_hi=(19.4, 11.4), slack=0.05):
    """States at least ``slack`` inside / outside the root set (by the piece depth)."""
    root = tree.root.at(0)
    inside, outside = [], []
    for _ in range(4000):
        z = rng.uniform(box_lo, box_hi)
        d = membership_depth(root, z)
        if d > slack and len(inside) < n_in:
            inside.append(z)
        elif d < -slack and len(outside) < n_out:
            outside.append(z)
        if len(inside) == n_in and len(outside) == n_out:
            break
    return inside, outside


@pytest.mark.parametrize("name", list(SHAPES))
def test_shape_builds_exact_with_z0_inside(shape_trees, name):
    phi, tree = shape_trees[name]
    assert tree.approximation is Approximation.EXACT, tree.guarantee
    assert "EXACT" in tree.guarantee or "exact" in tree.guarantee
    assert tree.root.at(0).contains(np.array(Z0[name]))
    assert tree.eps == EPS


@pytest.mark.parametrize("name", list(SHAPES))
def test_shape_root_equals_the_oracle(shape_trees, name, sigma):
    """EXACT: z ∈ root ⇔ the MILP oracle finds an input sequence satisfying φ^ε."""
    _, abstract, _ = sigma
    phi, tree = shape_trees[name]
    phi_eps = phi.tighten(EPS)
    inside, outside = _samples(tree, np.random.default_rng(12), 2, 2)
    if not outside:  # no workspace conjunct: the root reaches beyond X
        outside = _samples(tree, np.random.default_rng(12), 0, 2, (-30, -30), (50, 40))[1]
    assert inside and outside
    A, B = np.asarray(abstract.affine.A), np.asarray(abstract.affine.B)
    for z in inside:
        assert satisfiable(phi_eps, A, B, None, V_LO, V_HI, z, period=0.5), (name, z)
    for z in outside:
        assert not satisfiable(phi_eps, A, B, None, V_LO, V_HI, z, period=0.5), (name, z)


@pytest.mark.parametrize("name", list(SHAPES))
def test_shape_closed_loop_satisfies(shape_trees, name, sigma):
    """From z0 (a root state) Algorithm 2 satisfies φ^ε on Σ′₁ and φ on Σ₁ with disturbances
    at the vertices of W (ρ by the STL layer)."""
    concrete, abstract, _ = sigma
    phi, tree = shape_trees[name]
    ctrl = HierarchicalController(tree, concrete, abstract, paper_interface(K), rule="goal",
                                  gain=1.0, max_step=0.25)
    n = int(round(phi.horizon / 0.5))
    res = closed_loop(ctrl, np.array(Z0[name]), n, eps=EPS, formula=phi, n_runs=8,
                      disturbances="extreme", seed=3)
    assert res.abstract.rho_eps >= -1e-9
    assert np.all(res.concrete.rho > 0)


def test_shape_tree_is_a_tTLT(shape_trees):
    """Definition 2.3: tubes and operators alternate, leaves are tubes."""
    for _, tree in shape_trees.values():
        for tube in tree.tubes():
            if tube.child is not None:
                assert all(hasattr(c, "sets") for c in tube.child.children)


def test_initialize_raises_when_infeasible(sigma):
    _, abstract, _ = sigma
    R = regions()
    far = parse("F[0,1] Goal", predicates=R)
    with pytest.raises(NotSatisfiableError, match="z0 = \\[2.0, 10.0\\].*F\\[0,1\\]"):
        initialize(abstract, far, EPS, z0=(2.0, 10.0))
    tiny = parse("F[0,5] (T1 & T2)", predicates=R)  # disjoint targets: empty root
    with pytest.raises(NotSatisfiableError, match="satisfiable set .* is empty"):
        initialize(abstract, tiny, EPS)


def test_closed_loop_names_itself_for_bad_eps(shape_trees, sigma):
    concrete, abstract, _ = sigma
    phi, tree = shape_trees["reach_avoid"]
    ctrl = HierarchicalController(tree, concrete, abstract, paper_interface(K))
    with pytest.raises(ValueError, match="closed_loop: argument eps"):
        closed_loop(ctrl, np.array(Z0["reach_avoid"]), 5, eps=-0.1, formula=phi)


def test_blowup_is_refused_naming_the_subformula(small_model):
    phi = parse("G[0,8] F[0,4] (S1 | G[0,3] S2)", predicates=SMALL_REGIONS)
    with pytest.raises(TreeTooLargeError,
                       match=r"subformula .* needs (more than )?\d+ tubes .* max_tubes = 20;"):
        construct(small_model, phi, max_tubes=20)
    n_tubes = len(construct(small_model, phi, max_tubes=5000).plan.tubes)
    with pytest.raises(TreeTooLargeError, match=f"needs {n_tubes} tubes"):
        construct(small_model, phi, max_tubes=n_tubes - 1)


def test_subsets_not_orders(small_model):
    """n overlapping F tasks: completion subsets (≤ 2ⁿ modes per step), exact."""
    R = dict(SMALL_REGIONS)
    text = " & ".join(f"F[0,9] {n}" for n in ("S1", "S2", "O"))
    tree = construct(small_model, parse(text, predicates=R), overlap="subsets")
    assert isinstance(tree.plan, ModePlan)
    per_step: dict[int, int] = {}
    for t, _ in tree.plan.tubes:
        per_step[t] = per_step.get(t, 0) + 1
    assert max(per_step.values()) <= 2**3


# -- random PNF formulas ------------------------------------------------------------------------
ATOMS = {n: Atom(parse(n, predicates=SMALL_REGIONS).function, name=n) for n in ("S1", "S2", "O")}
NOT_O = parse("!O", predicates=SMALL_REGIONS)


def _iv(draw):
    a = draw(st.integers(0, 2))
    return Interval(a, a + draw(st.integers(0, 2)))


@st.composite
def pnf(draw, depth=3):
    if depth == 0 or draw(st.integers(0, 3)) == 0:
        return draw(st.sampled_from([ATOMS["S1"], ATOMS["S2"], NOT_O]))
    op = draw(st.sampled_from(["and", "or", "F", "G", "U", "R"]))
    if op in ("and", "or"):
        kids = (draw(pnf(depth - 1)), draw(pnf(depth - 1)))
        return And(kids) if op == "and" else Or(kids)
    if op in ("F", "G"):
        return (Eventually if op == "F" else Always)(draw(pnf(depth - 1)), _iv(draw))
    return (Until if op == "U" else Release)(draw(pnf(depth - 1)), draw(pnf(depth - 1)),
                                             _iv(draw))


X_ATOM = parse("X", predicates=SMALL_REGIONS)


def general_tree(model, f):
    """φ = G[0,H] X ∧ f (H its horizon) and its general construction (the example is
    discarded when the tree is too large)."""
    H = max(int(f.horizon), 1)
    phi = And((Always(X_ATOM, Interval(0, H)), f))
    try:
        return phi, H, construct(model, phi, overlap="subsets", max_tubes=4000)
    except TreeTooLargeError:
        assume(False)
        raise


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pnf(), st.integers(0, 2**31 - 1))
def test_random_pnf_formulas_match_the_oracle_and_run(small_model, f, seed):
    phi, H, tree = general_tree(small_model, f)
    assert tree.approximation in (Approximation.EXACT, Approximation.INNER)
    rng = np.random.default_rng(seed)
    inside, outside = _samples(tree, rng, 2, 2, (0.0, 0.0), (6.0, 4.0), 0.05)
    for z in inside:  # EXACT or INNER: z ∈ root ⇒ satisfiable
        assert satisfiable(phi, A_PAPER, B_PAPER, None, V_LO, V_HI, z), (str(phi), z)
    if tree.approximation is Approximation.EXACT:
        for z in outside:
            assert not satisfiable(phi, A_PAPER, B_PAPER, None, V_LO, V_HI, z), (str(phi), z)
    if inside:  # the closed loop from a root state satisfies φ (robustness by the STL layer)
        syn = OnlineSynthesizer(tree, rule="least_norm")
        z = inside[0]
        prog = syn.initial_progress(z)
        traj = [z]
        for k in range(H + 1):
            v, prog, _ = syn.step(traj[-1], k, prog)
            traj.append(A_PAPER @ traj[-1] + B_PAPER @ v)
        rho = float(phi.robustness(np.array(traj))[0])
        assert rho >= -1e-7, (str(phi), rho)


def test_until_left_operand_holds_while_pending(small_model):
    """ψ₁ U ψ₂ overlapping another task: ψ₁ must hold at every step while the until is pending
    (a wall O across the workspace blocks the straight route to S1)."""
    R = dict(SMALL_REGIONS)
    R["O"] = _wall()
    phi = parse("G[0,4] X & (!O U[0,4] S1) & F[0,4] S1", predicates=R)
    free = parse("G[0,4] X & F[0,4] S1", predicates=R)
    z0 = np.array([1.0, 1.0])
    for f, expect in ((phi, False), (free, True)):
        tree = construct(small_model, f, overlap="subsets")
        assert bool(tree.root.at(0).contains(z0)) is expect
        assert satisfiable(f, A_PAPER, B_PAPER, None, V_LO, V_HI, z0) is expect


def _wall():
    from hierstl.sets import Polytope

    return Polytope.box([2.0, -1.0], [4.0, 5.0])  # thicker than one step can jump


# -- unbounded F / U: backward-reachability fixpoint -------------------------------------------
@pytest.mark.parametrize("text, bounded", [
    ("G(X & !O) & F S1", "G[0,12](X & !O) & F[0,12] S1"),
    ("G X & (!O U S1)", "G[0,12] X & (!O U[0,12] S1)"),
])
def test_unbounded_reach_is_the_fixpoint(small_model, text, bounded):
    """The least fixpoint converges (7 iterations here), so from every state it is the same as
    the window [0, 12] — checked by the oracle; the closed loop reaches the target (the online
    synthesis descends the fixpoint layers instead of waiting forever)."""
    phi = parse(text, predicates=SMALL_REGIONS)
    tree = construct(small_model, phi)
    assert isinstance(tree.plan, ModePlan) and tree.approximation is Approximation.EXACT
    assert any("fixpoint after" in n for n in tree.notes)
    psi = parse(bounded, predicates=SMALL_REGIONS)
    inside, outside = _samples(tree, np.random.default_rng(5), 3, 3, (0, 0), (6, 4))
    for z in inside:
        assert satisfiable(psi, A_PAPER, B_PAPER, None, V_LO, V_HI, z)
    for z in outside:
        assert not satisfiable(psi, A_PAPER, B_PAPER, None, V_LO, V_HI, z)
    syn = OnlineSynthesizer(tree, rule="least_norm")
    z = inside[0]
    prog = syn.initial_progress(z)
    traj = [z]
    for k in range(20):
        v, prog, _ = syn.step(traj[-1], k, prog)
        traj.append(A_PAPER @ traj[-1] + B_PAPER @ v)
    assert float(psi.robustness(np.array(traj))[0]) >= -1e-7


def test_unbounded_reach_that_never_settles_raises(small_model):
    from hierstl.errors import ConvergenceError
    from hierstl.sets import Polytope
    from hierstl.ttlt import BackwardModel

    contracting = BackwardModel(AffineDynamics(0.5 * np.eye(2), B_PAPER), Polytope.box(V_LO, V_HI))
    with pytest.raises(ConvergenceError, match=r"subformula F\[0,inf\) S1.*30 iterations"):
        construct(contracting, parse("F S1", predicates=SMALL_REGIONS), invariant_max_iter=30,
                  engine="sets")


def test_robust_tree_on_sigma_is_inner(sigma):
    """On the concrete Σ₁ (disturbance W, nonlinearity as disturbance) the general
    construction is sound, flagged INNER (Pre of a union taken piece by piece)."""
    from hierstl.ttlt import construct_concrete

    concrete, _, _ = sigma
    phi = parse(SHAPES["recurrence"], predicates=regions())
    tree = construct_concrete(concrete, phi)
    assert isinstance(tree.plan, ModePlan)
    assert tree.approximation is Approximation.INNER and tree.guaranteed
    assert "INNER" in tree.guarantee
    assert tree.root.at(0).contains(np.array(Z0["recurrence"]))


def test_rewrites_are_applied_before_building(small_model):
    """F F adds its windows (exact rewrite): same tree as the added window, built by the fast
    sequenced construction; F over a ∨ of temporal formulas becomes branches."""
    nested = construct(small_model, parse("F[0,5] F[0,2] S1", predicates=SMALL_REGIONS))
    flat = construct(small_model, parse("F[0,7] S1", predicates=SMALL_REGIONS))
    assert type(nested.plan).__name__ == "Plan"
    assert nested.root.label == flat.root.label
    rng = np.random.default_rng(0)
    for z in rng.uniform((0, 0), (6, 4), size=(20, 2)):
        assert bool(nested.root.at(0).contains(z)) == bool(flat.root.at(0).contains(z))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pnf(depth=2), st.integers(0, 2**31 - 1))
def test_random_pnf_formulas_robust_closed_loop(f, seed):
    """Robust tree (disturbance box W): INNER; from a root state the closed loop with
    disturbances at random vertices of W satisfies φ (the nominal oracle agrees it is
    satisfiable)."""
    from hierstl.sets import Polytope
    from hierstl.ttlt import BackwardModel

    W = Polytope.box([-0.05, -0.05], [0.05, 0.05])
    model = BackwardModel(AffineDynamics(A_PAPER, B_PAPER, np.eye(2)), Polytope.box(V_LO, V_HI), W,
                          sampling_period=1.0, kind="concrete")
    H = max(int(f.horizon), 1)
    phi = And((Always(X_ATOM, Interval(0, H)), f))
    try:
        tree = construct(model, phi, max_tubes=4000)
    except TreeTooLargeError:
        assume(False)
    assert tree.approximation is Approximation.INNER
    rng = np.random.default_rng(seed)
    inside, _ = _samples(tree, rng, 1, 0, (0.0, 0.0), (6.0, 4.0), 0.05)
    assume(inside)
    z = inside[0]
    assert satisfiable(phi, A_PAPER, B_PAPER, None, V_LO, V_HI, z), (str(phi), z)
    syn = OnlineSynthesizer(tree, rule="least_norm")
    prog = syn.initial_progress(z)
    traj = [z]
    corners = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    for k in range(H + 1):
        v, prog, _ = syn.step(traj[-1], k, prog)
        traj.append(A_PAPER @ traj[-1] + B_PAPER @ v + corners[rng.integers(4)])
    assert float(phi.robustness(np.array(traj))[0]) >= -1e-7, str(phi)
