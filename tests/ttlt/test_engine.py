"""The rules both construction engines share (:class:`hierstl.ttlt.engine.EngineBase`)."""

from __future__ import annotations

import pytest

from hierstl.sets import PolytopeUnion
from hierstl.ttlt._planar_engine import PlanarEngine
from hierstl.ttlt._set_engine import SetBuilder
from hierstl.ttlt.engine import EngineBase

from .conftest import box


@pytest.fixture(params=["sets", "planar"])
def engine(request, small_model):
    if request.param == "sets":
        return SetBuilder(small_model, 16)
    return PlanarEngine(small_model)


def _set(engine, lo, hi):
    return engine.wrap(PolytopeUnion((box(lo, hi),), 2))


def test_none_and_the_empty_set_follow_one_rule_in_both_engines(engine):
    assert isinstance(engine, EngineBase)
    x, y = _set(engine, [0, 0], [2, 2]), _set(engine, [1, 1], [3, 3])
    empty = engine.empty
    # None is "no constraint": the identity of ∩, absorbing for ∪
    assert engine.inter(None, x) is x and engine.inter(x, None) is x and engine.inter(x, x) is x
    assert engine.union(None, x) is None and engine.union(x, None) is None
    # the empty set is the identity of ∪
    assert engine.union(empty, x) is x and engine.union(x, empty) is x
    assert engine.same(x, x) and engine.same(empty, empty)
    assert not engine.same(None, x) and not engine.same(x, None)
    assert not engine.same(empty, x) and not engine.same(x, empty)
    # two proper sets go to the engine's own work
    assert engine.same(x, _set(engine, [0, 0], [2, 2]))
    assert not engine.same(x, y)
    assert engine.same(engine.inter(x, y), _set(engine, [1, 1], [2, 2]))
    assert engine.same(engine.union(x, y), engine.union(y, x))


def test_a_step_is_pre_inter_then_the_fixed_point_test(engine):
    x = _set(engine, [0, 0], [6, 4])
    cand, fixed = engine.step(x, None)  # Pre(ℝⁿ) = ℝⁿ: the step gives X, never a fixed point
    assert cand is x and not fixed
    _, fixed = engine.step(x, x)  # a fixed point exactly when X ∩ Pre(X) is X
    assert fixed is engine.same(engine.pre_inter(x, x), x)
    big = _set(engine, [-50, -50], [50, 50])
    out, fixed = engine.step(big, engine.empty, acc=x, union=True)  # X ∪ (big ∩ Pre(∅)) = X
    assert fixed is False and engine.same(out, x)
    again, fixed = engine.step(big, x, acc=x, union=True)
    assert fixed is engine.same(engine.union(x, engine.pre_inter(big, x)), x)
    assert (again is x) is fixed
