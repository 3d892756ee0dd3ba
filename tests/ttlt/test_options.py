"""Issue 17 item 3: the construction's options are one frozen record, and both engines offer
the operations of one Protocol."""

from __future__ import annotations

import dataclasses

import pytest

from hierstl.stl import parse
from hierstl.ttlt import ConstructionOptions, construct
from hierstl.ttlt._planar_engine import PlanarEngine
from hierstl.ttlt._set_engine import SetBuilder
from hierstl.ttlt.engine import ConstructionEngine

from .conftest import SMALL_REGIONS


def test_both_engines_implement_the_protocol(small_model):
    for engine in (SetBuilder(small_model, 16), PlanarEngine(small_model)):
        assert isinstance(engine, ConstructionEngine), type(engine).__name__
        assert engine.dropped_degenerate == 0 and engine.n_pre == 0
    assert not isinstance(object(), ConstructionEngine)


def test_options_are_one_frozen_record(small_model):
    opts = ConstructionOptions(max_tubes=50)
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.max_tubes = 1  # type: ignore[misc]
    checked = ConstructionOptions(ball_facets=16, max_horizon=7).checked(2, 2)
    assert checked.ball_facets == 16 and checked.max_horizon == 7
    for bad, match in ((dict(overlap="x"), "overlap must be"),
                       (dict(engine="gpu"), "engine must be"),
                       (dict(ball_facets=2), "ball_facets must be an integer >= 4"),
                       (dict(max_branches=True), "max_branches must be an integer >= 1")):
        with pytest.raises(ValueError, match=match):
            ConstructionOptions(**bad).checked(2, 2)


def test_keyword_arguments_of_construct_still_work(small_model):
    phi = parse("F[0,4] S1", predicates=SMALL_REGIONS)
    a = construct(small_model, phi, ball_facets=16, overlap="auto", invariant_max_iter=50,
                  engine="sets", max_branches=4, max_tubes=500, max_horizon=10)
    b = construct(small_model, phi, ball_facets=16, engine="sets")
    assert a.root.at(0).equals(b.root.at(0))
