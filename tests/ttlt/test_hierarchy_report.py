"""The vectorized closed-loop report of :mod:`hierstl.hierarchy` against direct oracles.

(Tests ``hierstl.hierarchy``; kept here because tests/test_hierarchy.py has another owner.)
``event_times`` is compared with a per-realization scan written from its definition, and the
membership used by the report with :func:`hierstl.systems.set_contains`.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hierstl.hierarchy import _membership, event_times
from hierstl.sets import Ball, Polytope, PolytopeUnion
from hierstl.systems import set_contains

BOX = Polytope.box([0, 0], [1, 1])


def _scan(row: list[bool], times: np.ndarray) -> tuple[float, float]:
    """enter/leave of one trace, from the definition (maximal runs, first longest)."""
    runs, k, T = [], 0, len(row)
    while k < T:
        if row[k]:
            j = k
            while j < T and row[j]:
                j += 1
            runs.append((k, j))
            k = j
        else:
            k += 1
    if not runs:
        return np.nan, np.nan
    best = max(runs, key=lambda r: (r[1] - r[0], -r[0]))
    return float(times[runs[0][0]]), (float(times[best[1]]) if best[1] < T else np.nan)


@given(hnp.arrays(bool, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=12)))
def test_event_times_match_the_definition(inside):
    B, T = inside.shape
    y = np.where(inside[..., None], 0.5, 3.0) * np.ones((B, T, 2))
    times = 0.5 * np.arange(T) + 1.0
    enter, leave = event_times(y, times, {"S": BOX})
    for r in range(B):
        e, lv = _scan(inside[r].tolist(), times)
        assert np.array_equal([enter["S"][r], leave["S"][r]], [e, lv], equal_nan=True), r


def test_event_times_without_regions_or_visits():
    y = np.full((3, 5, 2), 7.0)
    enter, leave = event_times(y, np.arange(5.0), {"S": BOX})
    assert np.isnan(enter["S"]).all() and np.isnan(leave["S"]).all()
    assert event_times(y, np.arange(5.0), {}) == ({}, {})


def test_event_times_bad_shapes_are_named():
    with pytest.raises(ValueError, match="y must have shape"):
        event_times(np.zeros((4, 2)), np.arange(4.0), {"S": BOX})
    with pytest.raises(ValueError, match="times must have shape"):
        event_times(np.zeros((1, 4, 2)), np.arange(3.0), {"S": BOX})
    with pytest.raises(ValueError, match="expected shape"):
        event_times(np.zeros((1, 4, 3)), np.arange(4.0), {"S": BOX})


SETS = {
    "box": BOX,
    "triangle": Polytope.from_vertices([[0, 0], [2, 0], [0, 1.5]]),
    "ball": Ball([0.5, 0.2], 0.7),
    "union": PolytopeUnion((Polytope.box([0, 0], [0.5, 0.5]),
                            Polytope.box([0.4, 0.4], [1.2, 1.0])), 2),
}


@given(st.sampled_from(sorted(SETS)), st.sampled_from([0.0, 1e-9, 0.05]),
       hnp.arrays(float, st.tuples(st.integers(1, 30), st.just(2)),
                  elements=st.floats(-1.0, 2.0, allow_nan=False)))
def test_membership_is_set_contains(name, tol, pts):
    S = SETS[name]
    # points exactly on a facet are decided by rounding either way: compare off the boundary
    want = np.asarray(set_contains(S, pts, tol))
    got = _membership(S, pts, tol)
    near = np.asarray(set_contains(S, pts, tol + 1e-12)) != np.asarray(
        set_contains(S, pts, max(tol - 1e-12, 0.0)))
    assert np.array_equal(got[~near], want[~near])
    assert got.shape == want.shape


def test_membership_keeps_leading_shape():
    pts = np.random.default_rng(0).uniform(-1, 2, (3, 4, 2))
    got = _membership(BOX, pts, 0.0)
    assert got.shape == (3, 4)
    assert np.array_equal(got, np.asarray(set_contains(BOX, pts.reshape(-1, 2), 0.0)).reshape(3, 4))
