"""The private planar engine gives the same tubes as the set-layer builder."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.sets import Approximation
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import parse
from hierstl.ttlt import BackwardModel, construct

from .conftest import A_PAPER, B_PAPER, SMALL_REGIONS, SMALL_TEXT, box


def _same(a, b):
    """a (set layer) and b (planar) agree up to lower-dimensional parts: b ⊆ a, and every
    piece of a with interior lies in b."""
    if a is None or b is None:
        return a is b
    if not b.is_subset(a):
        return False
    return all(p.is_subset(b) for p in a.pieces if p.volume() > 1e-9)


def _compare(t1, t2):
    assert t2.approximation in (Approximation.EXACT, Approximation.INNER)
    if t2.approximation is Approximation.EXACT:
        assert t1.approximation is Approximation.EXACT
    for p, q in zip(t1.plan.tasks, t2.plan.tasks, strict=True):
        for k in p.tube.steps:
            assert _same(p.tube.at(k), q.tube.at(k)), (p.label, k)
        for x, y in zip(p.accept, q.accept, strict=True):
            assert _same(x, y)
        if p.inner is not None:
            for (ka, s1), (kb, s2) in zip(p.inner.by_activation, q.inner.by_activation,
                                          strict=True):
                assert ka == kb and all(_same(x, y) for x, y in zip(s1, s2, strict=True))
    assert _same(t1.plan.tail, t2.plan.tail)


def test_engines_agree_on_the_small_scenario(small_model):
    phi = parse(SMALL_TEXT, predicates=SMALL_REGIONS)
    _compare(construct(small_model, phi, engine="sets"),
             construct(small_model, phi, engine="planar"))


def test_engines_agree_on_section5():
    from hierstl.examples import section5

    sc = section5()
    m = BackwardModel.from_abstract(sc.abstract)
    fe = sc.formula.tighten(sc.eps)
    a, b = construct(m, fe, engine="sets"), construct(m, fe, engine="planar")
    assert a.approximation is Approximation.EXACT
    _compare(a, b)


# about 0.1 s per example: half the profile's count (dev: 100, the default ci profile: 30)
ENGINE_EXAMPLES = max(10, settings.default.max_examples // 2)


@settings(max_examples=ENGINE_EXAMPLES, deadline=None)
@given(st.floats(1.0, 3.5), st.floats(0.5, 2.5), st.integers(2, 5))
def test_engines_agree_on_random_layouts(ox, oy, deadline):
    regions = {"X": box([0, 0], [6, 4]), "O": box([ox, oy], [ox + 1.2, oy + 1.0]),
               "S": box([4.8, 0.4], [5.6, 1.2])}
    model = BackwardModel(AffineDynamics(A_PAPER, B_PAPER), box([-1, -1], [1, 1]))
    phi = parse(f"G[0,inf)(X & !O) & F[0,{deadline}] G[0,1] S", predicates=regions)
    _compare(construct(model, phi, engine="sets"), construct(model, phi, engine="planar"))


def test_engine_argument_checked(small_model):
    phi = parse("F[0,2] S1", predicates=SMALL_REGIONS)
    with pytest.raises(ValueError, match="engine must be"):
        construct(small_model, phi, engine="gpu")
    robust = BackwardModel(AffineDynamics(np.eye(2), np.eye(2)), box([-1, -1], [1, 1]),
                           W=box([-0.1, -0.1], [0.1, 0.1]), kind="concrete")
    with pytest.raises(ValueError, match="planar engine needs"):
        construct(robust, phi, engine="planar")


def test_planar_engine_flags_dropped_lower_dimensional_pieces(small_model):
    """An obstacle touching the workspace boundary leaves a segment of ¬O inside X."""
    regions = dict(SMALL_REGIONS, O=box([2.5, 0], [3.5, 2.5]))
    phi = parse(SMALL_TEXT, predicates=regions)
    exact = construct(small_model, phi, engine="sets")
    fast = construct(small_model, phi, engine="planar")
    assert exact.approximation is Approximation.EXACT
    assert fast.approximation is Approximation.INNER
    assert any("without interior dropped" in n for n in fast.notes)
    assert fast.satisfiable_set().is_subset(exact.satisfiable_set())


def test_engines_agree_on_section5_at_every_step():
    """Every tube of the Section V tree (root, tasks, the inner G for every activation, the
    safety tube, conjunct and leaf tubes), every stored step, and every accept set: the
    planar-engine set and the set-layer set contain each other and have the same area."""
    from hierstl.examples import section5

    sc = section5()
    m = BackwardModel.from_abstract(sc.abstract)
    fe = sc.formula.tighten(sc.eps)
    ref, fast = construct(m, fe, engine="sets"), construct(m, fe, engine="planar")
    assert ref.approximation is fast.approximation is Approximation.EXACT
    pairs = []
    tubes_ref, tubes_fast = list(ref.tubes()), list(fast.tubes())
    assert [t.label for t in tubes_ref] == [t.label for t in tubes_fast]
    for t1, t2 in [*zip(tubes_ref, tubes_fast, strict=True), (ref.plan.safety, fast.plan.safety)]:
        assert t1.steps == t2.steps and t1.activations == t2.activations, t1.label
        for act in (None, *t1.activations):
            s1, s2 = t1.sequence(act), t2.sequence(act)
            assert len(s1) == len(s2), (t1.label, act)
            pairs += [(x, y, (t1.label, act, k))
                      for k, (x, y) in enumerate(zip(s1, s2, strict=True))]
    for p1, p2 in zip(ref.plan.tasks, fast.plan.tasks, strict=True):
        pairs += [(x, y, (p1.label, "accept", k))
                  for k, (x, y) in enumerate(zip(p1.accept, p2.accept, strict=True))]
    pairs.append((ref.plan.tail, fast.plan.tail, "tail"))
    done: dict[tuple[int, int], bool] = {}
    for x, y, where in pairs:
        if (id(x), id(y)) in done:
            continue
        done[(id(x), id(y))] = True
        if x is None or y is None:
            assert x is y, where
            continue
        assert y.is_subset(x), where
        assert x.is_subset(y), where
        ax, ay = x.volume(), y.volume()
        assert abs(ax - ay) <= 1e-7 * max(1.0, ax), (where, ax, ay)
    assert len(done) >= 35  # the distinct sets of the growth phases are all compared


def test_lower_dimensional_intersections_are_kept():
    """Pre(Z_1) touches the obstacle's top face: the segment Pre(Z_1) ∩ {y ≥ 3.2} of Z_1 has
    no interior, but its predecessor does. Dropping it (as the first planar engine did) lost a
    full-dimensional part of Z_0; keeping segments and points makes the engines agree exactly
    (the example hypothesis found for test_engines_agree_on_random_layouts)."""
    regions = {"X": box([0, 0], [6, 4]), "O": box([2.0, 2.2], [3.2, 3.2]),
               "S": box([4.8, 0.4], [5.6, 1.2])}
    model = BackwardModel(AffineDynamics(A_PAPER, B_PAPER), box([-1, -1], [1, 1]))
    phi = parse("G[0,inf)(X & !O) & F[0,5] G[0,1] S", predicates=regions)
    ref, fast = construct(model, phi, engine="sets"), construct(model, phi, engine="planar")
    assert fast.approximation is ref.approximation is Approximation.EXACT
    z1 = fast.plan.tasks[0].tube.at(1)
    assert any(p.volume() == 0.0 for p in z1.pieces)  # the segment is a piece of Z_1
    for k in ref.plan.tasks[0].tube.steps:
        a, b = ref.plan.tasks[0].tube.at(k), fast.plan.tasks[0].tube.at(k)
        assert a.is_subset(b) and b.is_subset(a), k
        assert abs(a.volume() - b.volume()) <= 1e-9 * max(1.0, a.volume()), k


def test_planar_pieces_pass_the_checks_their_conversion_skips():
    """The engine converts its pieces with ``Polytope.from_normalized(..., check=False)``: every
    piece of every Section V tube must pass the skipped checks (finite, unit rows) and its cached
    vertices must be the vertices of its rows (each on two rows, all inside)."""
    from hierstl.examples import section5
    from hierstl.sets import Polytope

    sc = section5()
    tree = construct(BackwardModel.from_abstract(sc.abstract), sc.formula.tighten(sc.eps),
                     engine="planar")
    seen: set[int] = set()
    for t in [*tree.tubes(), tree.plan.safety]:
        for act in (None, *t.activations):
            for s in t.sequence(act):
                for p in ([] if s is None else s.pieces):
                    if id(p) in seen:
                        continue
                    seen.add(id(p))
                    A, b, V = np.asarray(p.A), np.asarray(p.b), np.asarray(p.vertices())
                    Polytope.from_normalized(A, b, p.approximation, V, check=True)  # no raise
                    assert np.all(np.isfinite(V))
                    slack = b[None, :] - V @ A.T
                    assert slack.min() >= -1e-9 * max(1.0, np.abs(b).max())
                    assert np.all((np.abs(slack) <= 1e-7 * max(1.0, np.abs(b).max()))
                                  .sum(axis=1) >= 2)
    assert len(seen) >= 30
