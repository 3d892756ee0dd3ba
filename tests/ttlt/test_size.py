"""Issue 18 item 6: what is too large is refused before anything is built (horizon cap, tube
estimates), naming the subformula — for overlapping tasks, the tasks — and the number."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

from hierstl.errors import TreeTooLargeError
from hierstl.stl import parse
from hierstl.ttlt import MAX_HORIZON, construct
from hierstl.ttlt.size import horizon_steps, mode_estimate, sequenced_tube_count

from ._limited import run_limited
from .conftest import SMALL_REGIONS
from .test_general import general_tree, pnf

OVERLAPPING = """
from hierstl.examples.section5 import section5
from hierstl.sets import Polytope
from hierstl.stl import parse
from hierstl.errors import TreeTooLargeError
from hierstl.ttlt import construct_abstract
sc = section5()
R = dict(sc.regions)
n = {n}
for i in range(n):
    x, y = 1 + 2 * (i % 8), 1 + 9 * (i // 8)
    R[f"T{{i}}"] = Polytope.box([x, y], [x + 1, y + 1])
text = "G[0,inf)(X & !O) & " + " & ".join(f"F[0,{window}] T{{i}}" for i in range(n))
try:
    construct_abstract(sc.abstract, parse(text, predicates=R))
    print("BUILT")
except TreeTooLargeError as exc:
    print(exc)
"""


def test_a_long_window_is_refused_at_once_by_the_horizon_cap():
    """F[0,1e7] S1 on Section V took 93 s and 1.2 GB (F[0,1e9] never finished)."""
    out = run_limited("""
        from hierstl.examples.section5 import section5
        from hierstl.stl import parse
        from hierstl.errors import TreeTooLargeError
        from hierstl.ttlt import construct_abstract
        sc = section5()
        for text in ("F[0,1e7] S1", "G[0,1e9] S2", "G[0,inf)(X & !O) & F[0,1e9] S1",
                     "G[0,1e300] S1"):
            try:
                construct_abstract(sc.abstract, parse(text, predicates=sc.regions))
                print("BUILT")
            except TreeTooLargeError as exc:
                print(exc)
    """, gib=1.5, timeout=60)
    lines = out.strip().splitlines()
    assert "BUILT" not in out
    assert lines[0].startswith("subformula F[0,10000000] S1: the construction would look "
                               f"20000000 steps ahead (sampling period 0.5), more than "
                               f"max_horizon = {MAX_HORIZON}")
    assert "G[0,1000000000] S2" in lines[1] and "2000000000 steps" in lines[1]
    assert lines[2].startswith("subformula F[0,1000000000] S1")
    assert lines[3].startswith("subformula G[0,1e+300] S1: the construction would look 2e+300 "
                               "steps ahead")


def test_max_horizon_is_an_overridable_option(small_model):
    phi = parse("F[0,6] S1", predicates=SMALL_REGIONS)
    with pytest.raises(TreeTooLargeError, match=r"F\[0,6\] S1: .* 6 steps .* max_horizon = 5;"):
        construct(small_model, phi, max_horizon=5)
    assert construct(small_model, phi, max_horizon=6).root.at(0) is not None
    with pytest.raises(ValueError, match="max_horizon must be an integer >= 1"):
        construct(small_model, phi, max_horizon=0)


@pytest.mark.parametrize("n", [8, 16])
def test_many_overlapping_tasks_are_refused_up_front_naming_them(n):
    """Eight overlapping F tasks were refused after 3.7 s (sixteen after 63 s and 1.1 GB),
    naming G[0,inf)(X & !O) instead of the tasks."""
    out = run_limited(OVERLAPPING.format(n=n, window=80), gib=1.5, timeout=30).strip()
    assert out.startswith("overlapping tasks F[0,80] T0, F[0,80] T1"), out
    assert f"({n} in all)" in out and "G[0,inf)" not in out.split(":")[0]
    count = 2 + 160 * 2**n  # root mode, 2ⁿ completion subsets at steps 1…160 (τ = 0.5), end
    assert f"needs up to {count} tubes" in out
    assert "more than max_tubes = 20000" in out


def test_sequenced_estimate_refuses_before_building(small_model):
    phi = parse("F[0,30] S1 & F[0,30] S2", predicates=SMALL_REGIONS)
    # per branch (completion order): safety 31 + two tasks of 31 steps with 31 accept sets
    count = sequenced_tube_count(30, [((0, 30), None), ((0, 30), None)], 1)
    assert count == 31 + 2 * 62
    assert sequenced_tube_count(30, [((0, 30), None), ((0, 30), None)], 2) == 2 * count
    with pytest.raises(TreeTooLargeError,
                       match=rf"reach tasks F\[0,30\] S1, F\[0,30\] S2: the sequenced "
                             rf"construction needs {count} tubes .* max_tubes = {count - 1};"):
        construct(small_model, phi, overlap="orders", max_tubes=count - 1)
    tree = construct(small_model, phi, overlap="orders", max_tubes=count)
    for b in tree.plan.branches:
        stored = len(b.plan.safety.sets) + sum(len(p.tube.sets) + len(p.accept)
                                               for p in b.plan.tasks)
        assert stored <= count


def test_horizon_names_the_longest_window():
    phi = parse("G[0,inf)(X & !O) & F[0,4] G[0,2] S1 & F[7,10] S2", predicates=SMALL_REGIONS)
    steps, who = horizon_steps(phi, 1.0)
    assert steps == 10 and str(who).startswith("F[7,10]")


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pnf())
def test_mode_estimate_bounds_the_general_construction(small_model, f):
    """The estimate is an upper bound of the (step, mode) tubes actually built."""
    _, _, tree = general_tree(small_model, f)
    steps, _ = horizon_steps(tree.formula, 1.0)
    assert mode_estimate(tree.formula, 1.0, steps).count >= len(tree.plan.tubes)
