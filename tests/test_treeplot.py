"""Tests of hierstl.treeplot: the layout and the drawing follow the tree's structure."""

from __future__ import annotations

import enum
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from hierstl.plotting import PAGE_WIDTH, readability_problems
from hierstl.sets import Approximation, Polytope, PolytopeUnion
from hierstl.treeplot import (
    draw_tree,
    operator_text,
    plot_tubes,
    pretty_label,
    tree_layout,
    varying_tubes,
)
from hierstl.ttlt import TTLT, Operator, OperatorKind, Tube, piece_count

BOX = Polytope.box([0.0, 0.0], [1.0, 1.0])


def _leaf(name: str) -> Tube:
    return Tube(name, (BOX,), Approximation.EXACT, constant=True)


def _operator(kind: Any, kids: list[Tube]) -> Operator:
    temporal = kind in (OperatorKind.UNTIL, OperatorKind.RELEASE, OperatorKind.EVENTUALLY,
                        OperatorKind.ALWAYS)
    return Operator(kind, tuple(kids), interval=(0, 4) if temporal else None,
                    time_interval=(0.0, 2.0) if temporal else None)


@st.composite
def tubes(draw: st.DrawFn, depth: int = 0) -> Tube:
    """Random tTLTs of Definition 2.3 (tubes and operators alternating, any operator kind)."""
    name = f"t{draw(st.integers(0, 10**6))}"
    if depth >= 3 or draw(st.booleans()):
        return _leaf(name)
    kind = draw(st.sampled_from(list(OperatorKind)))
    if kind in (OperatorKind.UNTIL, OperatorKind.RELEASE):
        n = 2
    elif kind in (OperatorKind.EVENTUALLY, OperatorKind.ALWAYS):
        n = 1
    else:
        n = draw(st.integers(1, 3))
    kids = [draw(tubes(depth + 1)) for _ in range(n)]
    steps = draw(st.integers(1, 4))
    return Tube(name, (BOX,) * steps, Approximation.EXACT, child=_operator(kind, kids))


def _tree(root: Tube) -> TTLT:
    return TTLT(root=root, system="abstract", guarantee="test", sampling_period=0.5, horizon=4)


def _paths(tube: Tube, path: str = "0") -> dict[str, object]:
    """Independent traversal: path id -> node object."""
    out: dict[str, object] = {path: tube}
    if tube.child is not None:
        op_path = f"{path}.0"
        out[op_path] = tube.child
        for i, c in enumerate(tube.child.children):
            out.update(_paths(c, f"{op_path}.{i}"))
    return out


def _children(obj: object) -> tuple[object, ...]:
    if isinstance(obj, Tube):
        return () if obj.child is None else (obj.child,)
    return tuple(obj.children)  # type: ignore[attr-defined]


@settings(max_examples=40, deadline=None)
@given(tubes())
def test_every_node_once_and_edges_are_the_parent_child_links(root: Tube) -> None:
    tree = _tree(root)
    layout = tree_layout(tree)
    expected = _paths(root)
    ids = [n.id for n in layout.nodes]
    assert len(ids) == len(set(ids)) == len(expected)
    assert set(ids) == set(expected)
    assert all(n.node is expected[n.id] for n in layout.nodes)
    n_tubes = sum(1 for _ in tree.tubes())
    n_ops = sum(1 for n in layout.nodes if n.kind == "operator")
    assert n_tubes + n_ops == len(layout.nodes)
    # edges: exactly the parent/child links, each child once
    assert len(layout.edges) == len(layout.nodes) - 1
    for parent, child in layout.edges:
        assert any(expected[child] is c for c in _children(expected[parent]))
    links = {(p, f"{p}.{i}") for p, obj in expected.items() for i in range(len(_children(obj)))}
    assert set(layout.edges) == links
    # tubes and operators alternate
    kinds = {n.id: n.kind for n in layout.nodes}
    assert all(kinds[p] != kinds[c] for p, c in layout.edges)
    assert kinds["0"] == "tube"


@settings(max_examples=40, deadline=None)
@given(tubes())
def test_layout_is_tidy(root: Tube) -> None:
    layout = tree_layout(_tree(root))
    by_id = {n.id: n for n in layout.nodes}
    kids: dict[str, list[float]] = {}
    for p, c in layout.edges:
        kids.setdefault(p, []).append(by_id[c].x)
    for n in layout.nodes:
        assert n.y == -n.depth
        if n.id in kids:
            assert n.x == pytest.approx(0.5 * (min(kids[n.id]) + max(kids[n.id])))
    leaves = [n.x for n in layout.nodes if n.id not in kids]
    assert sorted(leaves) == list(range(len(leaves)))  # one slot per leaf
    spots = [(n.x, n.depth) for n in layout.nodes]
    assert len(spots) == len(set(spots))  # no two nodes on top of each other


@settings(max_examples=15, deadline=None)
@given(tubes())
def test_drawing_has_one_label_per_node_and_one_line_per_edge(root: Tube) -> None:
    tree = _tree(root)
    layout = tree_layout(tree)
    fig = Figure()
    ax = fig.add_subplot()
    assert draw_tree(tree, ax) is ax
    text_gids = [t.get_gid() for t in ax.texts]
    assert sorted(text_gids) == sorted(f"node:{n.id}" for n in layout.nodes)
    line_gids = {ln.get_gid() for ln in ax.lines}
    assert line_gids == {f"edge:{p}->{c}" for p, c in layout.edges}
    assert len(ax.lines) == len(layout.edges)
    for t in ax.texts:
        node = layout.node(t.get_gid().removeprefix("node:"))
        assert node.text in t.get_text()


def test_section5_like_tree_labels_operators_and_windows() -> None:
    s1, x = _leaf("S1 >= 0.6"), _leaf("X >= 0.6")
    g = Tube("G[0,5] (S1 >= 0.6)", (BOX,) * 3, Approximation.EXACT, time_base="relative",
             child=Operator(OperatorKind.ALWAYS, (s1,), (0, 10), (0.0, 5.0)),
             by_activation=((0, (BOX,) * 3), (1, (BOX,) * 3)))
    f = Tube("F[0,35] G[0,5] (S1 >= 0.6)", (BOX,) * 5, Approximation.INNER,
             child=Operator(OperatorKind.EVENTUALLY, (g,), (0, 70), (0.0, 35.0)))
    safe = Tube("G[0,inf) X", (BOX,), Approximation.EXACT, constant=True,
                child=Operator(OperatorKind.ALWAYS, (x,), (0, None), (0.0, float("inf"))))
    root = Tube("phi", (BOX,) * 5, Approximation.INNER,
                child=Operator(OperatorKind.AND, (safe, f)))
    layout = tree_layout(_tree(root))
    texts = {n.id: n.text for n in layout.nodes}
    assert texts["0.0"] == "∧"
    assert texts["0.0.0.0"] == "G[0,∞)"
    assert texts["0.0.1.0"] == "F[0,35]"
    assert texts["0.0.1.0.0.0"] == "G[0,5]"
    details = {n.id: n.detail for n in layout.nodes}
    assert details["0.0.1"] == "k = 0…4 · INNER"
    assert details["0.0.1.0.0"] == "s = 0…2 per activation · EXACT"
    assert details["0.0.0"] == "constant · EXACT"
    assert texts["0.0.1.0.0.0.0"] == "S1 ≥ 0.6"


class _NewKind(enum.Enum):
    WEAK_UNTIL = "W"


def test_an_operator_kind_unknown_to_treeplot_renders_by_its_symbol() -> None:
    op = Operator(_NewKind.WEAK_UNTIL, (_leaf("a"), _leaf("b")), interval=(0, 6),
                  time_interval=(0.0, 3.0))
    assert operator_text(op) == "W[0,3]"
    root = Tube("a W[0,3] b", (BOX,) * 2, Approximation.EXACT, child=op)
    fig = draw_tree(_tree(root))
    assert isinstance(fig, Figure)
    assert "W[0,3]" in [t.get_text() for t in fig.axes[0].texts]
    assert operator_text(Operator(_NewKind.WEAK_UNTIL, (_leaf("a"),), interval=(1, 4))) == \
        "W[1,4] k"


def test_pretty_label_and_bad_input() -> None:
    assert pretty_label("G[0,inf) (X >= 0.6 & !O | S <= 1)") == "G[0,∞) (X ≥ 0.6 ∧ ¬O ∨ S ≤ 1)"
    with pytest.raises(TypeError, match="tTLT"):
        draw_tree(42)
    with pytest.raises(ValueError, match="wrap"):
        tree_layout(_tree(_leaf("a")), wrap=3)
    bad = Tube("a", (BOX,), Approximation.EXACT, child=Operator(OperatorKind.AND, ("x",)))
    with pytest.raises(TypeError, match="tube node"):
        tree_layout(_tree(bad))


def _varying_tree() -> TTLT:
    shrinking = tuple(Polytope.box([0.0, 0.0], [4.0 - k, 4.0 - k]) for k in range(4))
    union = PolytopeUnion((BOX, Polytope.box([2.0, 2.0], [3.0, 3.0])), 2, Approximation.EXACT)
    inner = Tube("inner", (union, BOX), Approximation.EXACT, time_base="relative",
                 child=Operator(OperatorKind.ALWAYS, (_leaf("S"),), (0, 1), (0.0, 0.5)))
    task = Tube("task", shrinking, Approximation.EXACT,
                child=Operator(OperatorKind.EVENTUALLY, (inner,), (0, 3), (0.0, 1.5)))
    return _tree(task)


def test_small_multiples_one_row_per_varying_tube_and_titles_count_pieces() -> None:
    tree = _varying_tree()
    rows = varying_tubes(tree)
    assert [t.label for t in rows] == ["task", "inner"]
    fig = plot_tubes(tree, steps=[0, 1, 5], regions={"X": Polytope.box([0, 0], [4, 4])})
    axes = np.array(fig.axes).reshape(2, 3)
    for r, tube in enumerate(rows):
        for c, k in enumerate([0, 1, 5]):
            title = axes[r, c].get_title()
            s = tube.at(k)
            if not s.pieces:  # no set stored at this step
                assert title.endswith("empty")
            else:
                n = piece_count(s)
                assert title.endswith(f"{n} piece{'s' if n != 1 else ''}")
                assert len(axes[r, c].patches) >= n
    # an int: that many evenly spaced panels per tube, over each tube's own steps
    fig = plot_tubes(tree, steps=2)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["k = 0: 1 piece", "k = 3: 1 piece", "s = 0: 2 pieces", "s = 1: 1 piece"]


def test_small_multiples_bad_input() -> None:
    with pytest.raises(ValueError, match="no time-varying tube"):
        plot_tubes(_tree(_leaf("a")))
    with pytest.raises(TypeError, match="steps"):
        plot_tubes(_varying_tree(), steps="all")
    with pytest.raises(ValueError, match=">= 1"):
        plot_tubes(_varying_tree(), steps=0)
    with pytest.raises(ValueError, match=r"steps names no drawable tube \['tsak'\]"):
        plot_tubes(_varying_tree(), steps={"tsak": [0]})
    with pytest.raises(ValueError, match="panel_size"):
        plot_tubes(_varying_tree(), panel_size=0)
    cube = Polytope.box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
    tree3 = _tree(Tube("t", (cube, cube), Approximation.EXACT))
    with pytest.raises(ValueError, match="2-D"):
        plot_tubes(tree3, steps=[0])


# figures a reader can read (issue 20)


def _wide_tree() -> TTLT:
    """Six leaves under long labels: wider than the page at the old 1.7 in per column."""
    leaves = [_leaf(f"G[0,5] (S{i} >= 0.6) & F[0,10] (T{i} >= 0.6)") for i in range(6)]
    return _tree(Tube(" | ".join(t.label for t in leaves), (BOX,) * 3, Approximation.EXACT,
                      child=Operator(OperatorKind.OR, tuple(leaves))))


def test_trees_are_drawn_at_most_page_wide_with_readable_text() -> None:
    for tree in (_wide_tree(), _tree(_leaf("a"))):
        fig = draw_tree(tree)
        assert fig.get_size_inches()[0] <= PAGE_WIDTH
        assert readability_problems(fig) == []
    with pytest.raises(ValueError, match="wrap"):
        draw_tree(_wide_tree(), wrap=3)


def test_tube_panels_are_readable_with_a_zoom_inset_on_a_small_set() -> None:
    tiny = Polytope.box([17.0, 2.0], [17.3, 2.3])
    overlapping = PolytopeUnion((Polytope.box([1.0, 1.0], [9.0, 9.0]),
                                 Polytope.box([5.0, 5.0], [13.0, 11.0])), 2, Approximation.EXACT)
    inner = Tube("G[0,5] (S1 >= 0.6)", (tiny,) * 3, Approximation.EXACT, time_base="relative",
                 child=Operator(OperatorKind.ALWAYS, (_leaf("S1 >= 0.6"),), (0, 2), (0.0, 1.0)))
    task = Tube("F[0,35] G[0,5] (S1 >= 0.6)", (overlapping,) * 3 + (tiny,), Approximation.EXACT,
                child=Operator(OperatorKind.EVENTUALLY, (inner,), (0, 3), (0.0, 1.5)))
    regions = {"X": Polytope.box([0.0, 0.0], [20.0, 12.0]),
               "S1": Polytope.box([16.75, 1.25], [18.25, 2.75])}
    fig = plot_tubes(_tree(task), steps={task.label: [0, 3], inner.label: [0, 2]},
                     regions=regions)
    assert readability_problems(fig) == []
    (big, small), (s0, s2) = np.array(fig.axes).reshape(2, 2)
    assert not big.child_axes
    for ax in (small, s0, s2):
        (inset,) = ax.child_axes  # the tightened target is shown large enough to see
        (x0, x1), (y0, y1) = inset.get_xlim(), inset.get_ylim()
        assert x0 <= 17.0 and x1 >= 17.3 and x1 - x0 < 2.0
        assert y0 <= 2.0 and y1 >= 2.3
    # the overlapping pieces: opaque fills (no darker overlap) and no inner edges drawn
    fills = [p for p in big.patches if p.get_fill() and p.get_label() == ""
             and p.get_facecolor()[3] > 0 and p.get_zorder() > 2]
    assert len(fills) == 2 and all(p.get_facecolor()[3] == 1.0 for p in fills)
    outline = [c for c in big.collections if len(c.get_segments()) and c.get_zorder() > 2]
    length = sum(np.linalg.norm(s[1] - s[0]) for c in outline for s in c.get_segments())
    assert length == pytest.approx(2 * (8 + 8) + 2 * (8 + 6) - 2 * (4 + 4), abs=1e-4)
