"""Tests of the complexity-study helpers (hierstl.complexity)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hierstl.complexity import (
    StudyRow,
    complexity_study,
    run_approach,
    study_task,
    tree_size,
)
from hierstl.examples.double_integrator import (
    design_tracking_interface,
    double_integrator,
    single_integrator,
)
from hierstl.ttlt import construct_abstract


def test_study_task_shapes_and_errors():
    for d in (1, 2, 3):
        phi, regions, z0 = study_task(d, "full")
        assert regions["X"].dim == d and z0.shape == (d,)
        assert regions["X"].contains(z0)
    with pytest.raises(ValueError, match="size"):
        study_task(2, "huge")
    with pytest.raises(ValueError, match="dims"):
        study_task(0)


def test_tree_size_counts_distinct_pieces_and_facets():
    phi, _, _ = study_task(1, "small")
    tree = construct_abstract(single_integrator(1, speed=1.0), phi.tighten(0.3))
    size = tree_size(tree)
    # independent count: walk every stored sequence, dedupe by identity
    seen = {}
    for t in tree.tubes():
        for seq in [t.sets] + [s for _, s in t.by_activation]:
            for s in seq:
                if s is not None and not isinstance(s, str):
                    seen[id(s)] = s
    pieces = [p for s in seen.values() for p in getattr(s, "pieces", (s,))]
    assert size.n_sets == len(seen)
    assert size.n_pieces == len(pieces)
    assert size.n_facets == sum(p.A.shape[0] for p in pieces)
    assert size.n_pieces >= size.n_sets > 0


def test_hierarchical_initial_set_matches_the_closed_form():
    """1-D, small task: z⁺ = z + 0.5 v, |v| ≤ 1, φ^ε = G X^ε ∧ F[0,6] S1^ε. From any z₀ in
    X^ε = [ε, 10 − ε] the target S1^ε = [6 + ε, 8 − ε] is at most 6 m away, reachable in 12
    steps of 0.5 m: S = [ε, 10 − ε], volume 10 − 2ε."""
    row = run_approach(1, "hierarchical", "small", cap_s=60, measure_memory=False)
    eps = design_tracking_interface(double_integrator(1), single_integrator(1)).certificate.eps
    assert row.finished and row.eps == pytest.approx(eps)
    assert row.initial_volume == pytest.approx(10 - 2 * eps, abs=1e-7)
    assert math.isnan(row.peak_mib)


def test_direct_initial_set_from_rest_in_one_dimension():
    row = run_approach(1, "direct", "small", cap_s=60)
    assert row.finished and row.n_pieces >= row.n_sets > 0
    assert row.peak_mib > 0
    # positions from rest inside X (10 long); with |u| ≤ 4 every one of them reaches S1 in 6 s
    assert 0 < row.initial_volume <= 10 + 1e-9
    hier = run_approach(1, "hierarchical", "small", cap_s=60, measure_memory=False)
    assert row.initial_volume >= hier.initial_volume  # the abstraction's 1 m/s costs reach


def test_cap_is_reported_as_not_finished():
    row = run_approach(2, "direct", "small", cap_s=0.5, measure_memory=False)
    assert not row.finished and row.note == "did not finish within 0.5 s"
    assert row.n_pieces is None and row.initial_volume is None
    assert row.time_s < 10


def test_sweep_skips_larger_dimensions_after_a_timeout():
    rows = complexity_study(dims=(2, 3), approaches=("direct",), task="small", cap_s=0.5,
                            measure_memory=False)
    assert [r.dims for r in rows] == [2, 3]
    assert all(isinstance(r, StudyRow) and not r.finished for r in rows)
    assert rows[1].note.startswith("not run")
    assert rows[0].as_dict()["approach"] == "direct"


def test_milp_row_and_bad_arguments():
    row = run_approach(1, "milp", "small", cap_s=60, measure_memory=False)
    assert row.finished and "binaries" in row.note and row.n_sets is None
    with pytest.raises(ValueError, match="approach"):
        run_approach(1, "magic")
    with pytest.raises(ValueError, match="cap_s"):
        run_approach(1, "direct", cap_s=-1)
    assert np.isfinite(row.time_s)
