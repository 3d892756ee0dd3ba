"""Construction: structure, flags, refusals, leak-freedom, and the MILP oracle."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from hierstl.errors import OverlapError, UnsupportedFormulaError
from hierstl.sets import Approximation, Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import parse
from hierstl.ttlt import BackwardModel, construct

from ._oracle import feasible
from .conftest import A_PAPER, B_PAPER, SMALL_REGIONS, SMALL_TEXT, box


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
    return BackwardModel(AffineDynamics(np.eye(2), np.eye(2)), box([-1, -1], [1, 1]))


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
    z1 = np.array([0.2, 0.0])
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
        construct(small_model, phi, overlap="refuse")
    from hierstl.errors import NoGuaranteeWarning
    from hierstl.ttlt.online import OnlineSynthesizer

    with pytest.warns(NoGuaranteeWarning, match="guarantees nothing"):
        t = construct(small_model, phi, overlap="intersect")
    assert t.approximation is Approximation.UNKNOWN and not t.guaranteed
    assert not OnlineSynthesizer(t).guaranteed
    assert "NONE" in t.guarantee


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("G[0,5] F[0,2] S1", "G over a temporal"),
        ("F[0,5] (S1 & F[0,2] S2)", "F over And"),
        ("G[0,5] (S1 | F[0,2] S2)", "G over a temporal"),
        ("F[0,inf) S1", "unbounded F"),
        ("F[0,5] G[0,inf) S1", "unbounded G"),
        ("(F[0,2] S1) U[0,5] S2", "U with temporal"),
    ],
)
def test_outside_fragment_refused_naming_subformula(small_model, text, fragment):
    """The sequenced construction alone (overlap="orders") names what it cannot build; the
    default then builds it by the general construction (tests/ttlt/test_general.py)."""
    phi = parse(text, predicates=SMALL_REGIONS)
    with pytest.raises(UnsupportedFormulaError, match=fragment):
        construct(small_model, phi, overlap="orders")


def test_window_without_samples_refused():
    model = BackwardModel(AffineDynamics(np.eye(2), np.eye(2)), box([-1, -1], [1, 1]),
                          sampling_period=1.0)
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


def test_invariant_iteration_cap_raises():
    """A set that shrinks forever under z⁺ = 2z + v, |v| ≤ 0.5 (no finite fixed point)."""
    model = BackwardModel(AffineDynamics(2 * np.eye(2), np.eye(2)), box([-0.5, -0.5], [0.5, 0.5]))
    phi = parse("G[0,inf) X", predicates={"X": box([-1, -1], [1, 1])})
    with pytest.raises(RuntimeError, match="did not converge in 5 iterations"):
        construct(model, phi, invariant_max_iter=5)


def _robust_model():
    from hierstl.sets import Polytope as P

    return BackwardModel(AffineDynamics(A_PAPER, B_PAPER), box([-2.2, -2.2], [2.2, 2.2]),
                         W=box([-0.1, -0.1], [0.1, 0.1]),
                         nonlinearity_bound=P.box([-0.05, -0.05], [0.05, 0.05]),
                         sampling_period=1.0, kind="concrete")


def _one_step_lp(x, pieces, D_support):
    """∃u ∈ U′ and a piece P_j with A x + B u + D ⊆ P_j (exact LP per piece)."""
    for P in pieces:
        H, h = np.asarray(P.A), np.asarray(P.b)
        A_ub = np.vstack((H @ B_PAPER, np.vstack((np.eye(2), -np.eye(2)))))
        b_ub = np.concatenate((h - H @ A_PAPER @ x - D_support(H), 2.2 * np.ones(4)))
        res = linprog([0, 0], A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * 2)
        if res.status == 0:
            return True
    return False


def test_robust_tubes_one_step_lp_oracle():
    """Direct (robust) tree: x ∈ Z_t ⇔ x accepted at t, or x ∈ Safe_t and one LP-certified
    robust step into a piece of Z_{t+1} (the piecewise rule the construction states)."""
    tree = construct(_robust_model(), parse(SMALL_TEXT, predicates=SMALL_REGIONS))
    assert tree.approximation is Approximation.INNER
    safe = tree.plan.tail

    def D_support(H):
        return 0.15 * np.abs(H).sum(axis=1)  # support of [-0.1,0.1]² ⊕ [-0.05,0.05]²

    rng = np.random.default_rng(7)
    task = tree.plan.tasks[1]
    a, _ = task.window
    checked_in = checked_out = 0
    for t in (3, 6, 8, 9):
        Z, Zn = task.tube.at(t), task.tube.at(t + 1)
        acc = task.accept[t - a] if t >= a else None
        for _ in range(40):
            x = rng.uniform([0, 0], [6, 4])
            if not safe.contains(x) or (acc is not None and acc.contains(x)):
                continue
            inside = bool(Z.contains(x))
            lp = _one_step_lp(x, Zn.pieces, D_support)
            if inside:
                assert lp, (t, x)
                checked_in += 1
            elif not lp:
                checked_out += 1
            else:  # within tolerance of the boundary only
                assert min(float(np.max(np.asarray(p.A) @ x - np.asarray(p.b)))
                           for p in Z.pieces) < 1e-6, (t, x)
    assert checked_in > 10 and checked_out > 10


# ---- unsatisfiable specifications: which subformula, which step -------------------------------

_FAR = {"A": box([0, 0], [1, 1]), "B": box([2, 0], [3, 1]), "C": box([20, 0], [21, 1]),
        "X": box([-5, -5], [30, 5])}


def _tree(text):
    return construct(_integrator(), parse(text, predicates=_FAR), engine="sets")


def test_empty_root_names_the_task_pair_and_the_step():
    from hierstl.ttlt import explain_unsatisfiable

    tree = _tree("F[0,2] A & F[3,4] C")  # C is 19 units from A, at most 1 per step
    assert tree.satisfiable_set().is_empty()
    why = explain_unsatisfiable(tree)
    assert "subformula F[0,2] A" in why and "F[3,4] C" in why and "step 2" in why, why
    assert any("empty satisfiable set" in n and "F[0,2] A" in n for n in tree.notes)
    # each task alone is satisfiable: the pair is the culprit
    assert not _tree("F[0,2] A").satisfiable_set().is_empty()
    assert not _tree("F[3,4] C").satisfiable_set().is_empty()


def test_empty_root_names_the_deepest_empty_tube():
    from hierstl.ttlt import explain_unsatisfiable

    tree = _tree("F[0,2] A & F[3,4] B & F[5,6] C")  # A → B fine, B → C impossible
    assert tree.satisfiable_set().is_empty()
    why = explain_unsatisfiable(tree)
    assert why.startswith("subformula F[3,4] B"), why
    assert "F[5,6] C" in why and "step 4" in why and "F[0,2] A is unsatisfiable too" in why, why
    assert not _tree("F[0,2] A & F[3,4] B").satisfiable_set().is_empty()


def test_initial_state_outside_a_nonempty_root_names_the_task():
    from hierstl.errors import NotSatisfiableError
    from hierstl.ttlt.online import OnlineSynthesizer

    tree = _tree("G[0,inf) X & F[0,2] A & F[20,24] C")
    z0 = np.array([10.0, 0.5])  # can reach C in time, not A within 2 steps
    assert not tree.plan.tasks[0].tube.at(0).contains(z0)
    assert tree.plan.tasks[1].tube.at(0).contains(z0)
    with pytest.raises(NotSatisfiableError) as info:
        OnlineSynthesizer(tree).initial_progress(z0)
    msg = str(info.value)
    assert "subformula F[0,2] A" in msg and "k = 0" in msg and "F[20,24] C" in msg, msg
    with pytest.raises(NotSatisfiableError, match="state constraints"):
        OnlineSynthesizer(tree).initial_progress(np.array([-10.0, 0.0]))
