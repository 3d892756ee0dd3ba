"""Pictures of a tube-based temporal logic tree (Definition 2.3): the tree and its tubes.

* :func:`tree_layout` — the nodes of a tTLT (tube and operator nodes, Definition 2.3) with their
  parent/child edges and positions of a tidy top-down layout (leaves side by side in depth-first
  order, every parent centred over its children);
* :func:`draw_tree` — that layout drawn with matplotlib: tube nodes as boxes labelled with their
  subformula (and how their sets are stored), operator nodes as circles labelled with the
  operator and its window;
* :func:`plot_tubes` — the time-varying tubes as small multiples: one row per tube, one panel
  per step, the set drawn over the workspace.

The tree is walked generically: a tube node is anything with a ``label`` and a ``child`` (an
operator node or ``None``), an operator node anything with a ``kind`` (an enum whose value is
the symbol) and ``children``. New operator kinds therefore render without changes here. Figures
are made with :class:`matplotlib.figure.Figure` directly (no ``pyplot``), like
:mod:`hierstl.plotting`.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, FancyBboxPatch, Polygon

from hierstl.plotting import DisplayFigure, region_outlines
from hierstl.plotting.base import FONT_PT, PAGE_WIDTH
from hierstl.plotting.panels import (
    draw_sets_panel,
    label_plane_axes,
    pretty_label,
    tube_set_at,
    workspace_limits,
)

__all__ = [
    "TreeLayout",
    "TreeNode",
    "draw_set",
    "draw_tree",
    "operator_text",
    "plot_tubes",
    "pretty_label",
    "tube_storage_text",
    "tree_layout",
    "varying_tubes",
]

#: Face colours of tube nodes by the approximation flag of their sets.
APPROXIMATION_COLORS = {"EXACT": "#dcefd9", "INNER": "#fde9c8", "OUTER": "#f6d2d2"}
_OPERATOR_COLOR = "#d9e4f5"
_TUBE_FILL = "#f7b267"

def _interval_text(a: Any, b: Any) -> str:
    if b is None or b == float("inf"):
        return f"[{a:g},∞)"
    return f"[{a:g},{b:g}]"


def operator_text(op: Any) -> str:
    """The operator symbol with its window as written (time units), e.g. ``F[0,35]``.

    Works for any operator node with a ``kind`` enum (its value is the symbol); the window is
    taken from ``time_interval`` (time units) or else ``interval`` (steps, marked ``k``).

    Parameters
    ----------
    op : Operator
        An operator node.

    Returns
    -------
    str
    """
    kind = getattr(op, "kind", None)
    symbol = str(getattr(kind, "value", kind))
    ti = getattr(op, "time_interval", None)
    if ti is not None:
        return symbol + _interval_text(*ti)
    iv = getattr(op, "interval", None)
    if iv is not None:
        return symbol + _interval_text(*iv) + " k"
    return symbol


def _approximation_name(tube: Any) -> str:
    flag = getattr(tube, "approximation", None)
    return str(getattr(flag, "name", flag))


def tube_storage_text(tube: Any) -> str:
    """How a tube's sets are stored, in a few words: constant, k = a…b, or s = a…b per
    activation; followed by the approximation flag.

    Parameters
    ----------
    tube : Tube
        A tube node.

    Returns
    -------
    str
    """
    flag = _approximation_name(tube)
    if getattr(tube, "constant", False):
        return f"constant · {flag}"
    steps = getattr(tube, "steps", None)
    base = "k" if getattr(tube, "time_base", "absolute") == "absolute" else "s"
    span = "" if steps is None or len(steps) == 0 else f"{base} = {steps[0]}…{steps[-1]}"
    if getattr(tube, "by_activation", ()):
        span += " per activation"
    return f"{span} · {flag}" if span else flag


@dataclass(frozen=True)
class TreeNode:
    """One node of a tTLT in a layout.

    Attributes
    ----------
    id
        The path from the root: ``"0"`` for the root, ``"0.1"`` for the second child of the
        root's child, … (unique; tubes and operators alternate along a path).
    kind
        ``"tube"`` or ``"operator"``.
    text
        The label drawn in the node (subformula, or operator with its window).
    detail
        Second line of a tube node (storage and approximation flag); empty for operators.
    parent
        The parent's ``id`` (``None`` for the root).
    depth
        Distance from the root (the root has depth 0; tubes at even, operators at odd depths).
    x, y
        Position of the centre (x: leaf slots; y = −depth).
    node
        The :class:`~hierstl.ttlt.Tube` or :class:`~hierstl.ttlt.Operator` object.
    """

    id: str
    kind: str
    text: str
    detail: str
    parent: str | None
    depth: int
    x: float
    y: float
    node: Any


@dataclass(frozen=True)
class TreeLayout:
    """Nodes (depth first, root first) and edges ``(parent id, child id)`` of a tTLT."""

    nodes: tuple[TreeNode, ...]
    edges: tuple[tuple[str, str], ...]

    @property
    def width(self) -> int:
        """Number of leaf slots (columns)."""
        return 1 + int(max(n.x for n in self.nodes))

    @property
    def depth(self) -> int:
        """Number of node levels (tube and operator levels together)."""
        return 1 + max(n.depth for n in self.nodes)

    def node(self, node_id: str) -> TreeNode:
        """The node with this id (KeyError naming the ids otherwise)."""
        for n in self.nodes:
            if n.id == node_id:
                return n
        raise KeyError(f"no node {node_id!r}; ids: {[n.id for n in self.nodes]}")


def _root_of(tree: Any) -> Any:
    root = getattr(tree, "root", None)
    if root is None:
        raise TypeError(f"expected a tTLT (an object with a root tube), got {type(tree).__name__}")
    return root


def tree_layout(tree: Any, *, wrap: int = 24) -> TreeLayout:
    """Nodes, edges and positions of a tTLT (module docstring).

    Parameters
    ----------
    tree
        A :class:`~hierstl.ttlt.TTLT` (anything with a ``root`` tube node).
    wrap
        Tube labels are wrapped to lines of at most this many characters.

    Returns
    -------
    TreeLayout

    Raises
    ------
    TypeError
        If ``tree`` has no root tube, or a node is neither a tube (``label``, ``child``) nor an
        operator (``kind``, ``children``).
    ValueError
        If ``wrap`` < 8.
    """
    if isinstance(wrap, bool) or not isinstance(wrap, int) or wrap < 8:
        raise ValueError(f"tree_layout: wrap must be an int >= 8, got {wrap!r}")
    root = _root_of(tree)
    records: list[dict[str, Any]] = []
    edges: list[tuple[str, str]] = []
    next_slot = [0]

    def visit(obj: Any, node_id: str, parent: str | None, depth: int, want: str) -> float:
        if want == "tube":
            if not hasattr(obj, "label") or not hasattr(obj, "child"):
                raise TypeError(f"tree_layout: node {node_id} should be a tube node (label, "
                                f"child), got {type(obj).__name__}")
            kids = [] if obj.child is None else [obj.child]
            text = "\n".join(textwrap.wrap(pretty_label(str(obj.label)), wrap)) or "(tube)"
            detail = tube_storage_text(obj)
            child_kind = "operator"
        else:
            if not hasattr(obj, "kind") or not hasattr(obj, "children"):
                raise TypeError(f"tree_layout: node {node_id} should be an operator node (kind, "
                                f"children), got {type(obj).__name__}")
            kids = list(obj.children)
            text, detail = operator_text(obj), ""
            child_kind = "tube"
        index = len(records)
        records.append({"id": node_id, "kind": want, "text": text, "detail": detail,
                        "parent": parent, "depth": depth, "node": obj})
        if parent is not None:
            edges.append((parent, node_id))
        if kids:
            xs = [visit(c, f"{node_id}.{i}", node_id, depth + 1, child_kind)
                  for i, c in enumerate(kids)]
            x = 0.5 * (min(xs) + max(xs))
        else:
            x = float(next_slot[0])
            next_slot[0] += 1
        records[index]["x"] = x
        return x

    visit(root, "0", None, 0, "tube")
    nodes = tuple(TreeNode(r["id"], r["kind"], r["text"], r["detail"], r["parent"], r["depth"],
                           r["x"], -float(r["depth"]), r["node"]) for r in records)
    return TreeLayout(nodes, tuple(edges))


def draw_tree(
    tree: Any,
    ax: Axes | None = None,
    *,
    wrap: int | None = None,
    fontsize: float = FONT_PT,
    column_width: float | None = None,
    level_height: float | None = None,
) -> Figure | Axes:
    """Draw a tTLT: tube nodes as boxes, operator nodes as circles, edges parent → child.

    A tube box shows the subformula (logical symbols, wrapped) and, below it, how its sets are
    stored (``constant``, ``k = a…b``, ``s = a…b per activation``) and their approximation flag;
    the box colour is that flag (:data:`APPROXIMATION_COLORS`). An operator circle shows the
    operator and its window in time units. Every artist carries ``gid = "node:<id>"`` or
    ``"edge:<parent>-><child>"`` (ids of :func:`tree_layout`). A new figure is at most the
    page width: a wide tree gets narrower columns, labels wrapped to fit them and levels as
    tall as the longest label, so that the text keeps ``fontsize`` on the page.

    Parameters
    ----------
    tree
        A :class:`~hierstl.ttlt.TTLT`.
    ax
        Axes to draw on; a new figure sized to the tree is made if ``None``.
    wrap, fontsize
        Label wrapping (characters; default: what fits a column) and font size.
    column_width, level_height
        Figure inches per leaf column and per node level (used when ``ax`` is ``None``;
        default: the page width shared by the columns, at most 1.7 in, and the height of the
        tallest label).

    Returns
    -------
    matplotlib.figure.Figure or matplotlib.axes.Axes
        The new figure, or ``ax`` if it was given.
    """
    width = tree_layout(tree).width
    column = column_width or min(1.7, PAGE_WIDTH / width)
    chars = max(8, int(0.88 * column / (0.62 * fontsize / 72.0)))
    layout = tree_layout(tree, wrap=wrap or chars)
    texts = {n.id: _node_text(n, chars) for n in layout.nodes}
    line = 1.3 * fontsize / 72.0  # inches per text line
    # inches per level: an operator level fits its circle, a tube level its tallest label
    heights = [level_height or max(0.55, 0.15 + line * max(texts[n.id].count("\n") + 1
                                                          for n in layout.nodes if n.depth == d))
               for d in range(layout.depth)]
    fig = None
    if ax is None:
        fig = DisplayFigure(figsize=(max(4.0, column * layout.width), max(2.5, sum(heights) + 0.3)),
                            layout="constrained")
        ax = fig.add_subplot()
    _draw_layout(ax, layout, texts, fontsize, heights)
    return fig if fig is not None else ax


def _node_text(node: TreeNode, chars: int) -> str:
    """What a node shows: an operator its text, a tube its label and its storage (wrapped)."""
    if node.kind != "tube":
        return node.text
    detail = node.detail
    if len(detail) > chars:
        detail = "\n".join(textwrap.wrap(detail, chars))
    return f"{node.text}\n{detail}"


def _draw_layout(ax: Axes, layout: TreeLayout, texts: Mapping[str, str], fontsize: float,
                 heights: Sequence[float]) -> None:
    """The nodes and edges of ``layout`` on ``ax``; level ``d`` is ``heights[d]`` inches tall
    (y in inches from the top, so the boxes fit their labels)."""
    centres = np.cumsum(heights) - 0.5 * np.asarray(heights)
    pos = {n.id: (n.x, -float(centres[n.depth])) for n in layout.nodes}
    for parent, child in layout.edges:
        (x0, y0), (x1, y1) = pos[parent], pos[child]
        ax.plot([x0, x1], [y0, y1], color="0.45", lw=1.0, zorder=1, gid=f"edge:{parent}->{child}")
    line = 1.3 * fontsize / 72.0
    for n in layout.nodes:
        x, y = pos[n.id]
        if n.kind == "tube":
            face = APPROXIMATION_COLORS.get(_approximation_name(n.node), "white")
            h = (texts[n.id].count("\n") + 1) * line + 0.1
            ax.add_patch(FancyBboxPatch((x - 0.46, y - h / 2), 0.92, h,
                                        boxstyle="round,pad=0.0,rounding_size=0.06",
                                        facecolor=face, edgecolor="0.3", lw=0.8, zorder=2,
                                        gid=f"node:{n.id}"))
            ax.text(x, y, texts[n.id], ha="center", va="center", fontsize=fontsize, zorder=3,
                    gid=f"node:{n.id}", linespacing=1.15)
        else:
            ax.add_patch(Ellipse((x, y), 0.4, min(0.4, 0.8 * heights[n.depth]),
                                 facecolor=_OPERATOR_COLOR, edgecolor="0.3", lw=0.8, zorder=2,
                                 gid=f"node:{n.id}"))
            ax.text(x, y, texts[n.id], ha="center", va="center", fontsize=fontsize,
                    zorder=3, gid=f"node:{n.id}", fontweight="bold")
    ax.set_xlim(-0.55, layout.width - 0.45)
    ax.set_ylim(-float(np.sum(heights)), 0.0)
    ax.set_axis_off()


# --------------------------------------------------------------------------------------------
# small multiples of the tubes
# --------------------------------------------------------------------------------------------


def varying_tubes(tree: Any) -> tuple[Any, ...]:
    """The tube nodes whose set changes with the step (not ``constant``), depth first.

    Parameters
    ----------
    tree : TTLT
        The tree.

    Returns
    -------
    tuple of Tube
    """
    tubes = getattr(tree, "tubes", None)
    if tubes is None:
        raise TypeError(f"expected a tTLT with tubes(), got {type(tree).__name__}")
    return tuple(t for t in tubes() if not getattr(t, "constant", False))


def _even_steps(tube: Any, n: int) -> tuple[int, ...]:
    steps = tube.steps
    picks = np.unique(np.round(np.linspace(steps[0], steps[-1], n)).astype(int))
    return tuple(int(k) for k in picks)


def _steps_for(tube: Any, steps: Any) -> tuple[int, ...]:
    if isinstance(steps, Mapping):
        if tube.label not in steps:
            return ()
        steps = steps[tube.label]
    if isinstance(steps, bool):
        raise TypeError("plot_tubes: steps must be an int, a sequence of ints or a mapping")
    if isinstance(steps, int | np.integer):
        if steps < 1:
            raise ValueError(f"plot_tubes: steps must be >= 1 panels per tube, got {steps}")
        return _even_steps(tube, int(steps))
    if not isinstance(steps, Sequence) or not all(isinstance(k, int | np.integer) and
                                                  not isinstance(k, bool) for k in steps):
        raise TypeError(f"plot_tubes: steps must be an int, a sequence of ints or a mapping "
                        f"label -> sequence, got {steps!r}")
    return tuple(int(k) for k in steps)


def draw_set(ax: Axes, region: Any, what: str = "set", **style: Any) -> int:
    """Fill the convex pieces of a 2-D set; returns the number of pieces drawn.

    Opaque by default (overlapping pieces of a union do not show darker) and at ``zorder`` 1.5:
    under the obstacles and the translucent targets of :func:`hierstl.plotting.plot_workspace`.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    region : Polytope or PolytopeUnion
        The set (anything :func:`hierstl.plotting.region_outlines` accepts).
    what : str
        Name used in error messages.
    **style
        Keyword arguments of :class:`matplotlib.patches.Polygon`.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        If the set is not 2-D.
    """
    outlines = region_outlines(region, what)
    style = {"facecolor": _TUBE_FILL, "edgecolor": "none", "zorder": 1.5, **style}
    for outline in outlines:
        if outline.shape[1] != 2:
            raise ValueError(f"{what}: only 2-D sets can be drawn, got dimension "
                             f"{outline.shape[1]}")
        ax.add_patch(Polygon(outline, closed=True, **style))
    return len(outlines)


def plot_tubes(
    tree: Any,
    steps: Any = 5,
    *,
    tubes: Sequence[Any] | None = None,
    regions: Mapping[str, Any] | None = None,
    activation: int | None = None,
    panel_size: float | None = None,
    row_height: float = 0.7,
    color: str = _TUBE_FILL,
) -> Figure:
    """The tubes over time as small multiples: a row per tube, a panel per step.

    Each row is titled with its tube's subformula; each set is drawn as one merged fill with
    the outline of its union, and a panel whose set is small in the workspace (a tightened
    target, say) gets a zoom inset on it.

    Parameters
    ----------
    tree
        A :class:`~hierstl.ttlt.TTLT` whose tubes live in the plane.
    steps
        An int n: n panels per tube at evenly spaced stored steps of *that* tube; a sequence of
        steps used for every row; or a mapping ``label -> steps``. Absolute tubes read the step
        as k, relative ones as s (steps after activation).
    tubes
        The tube nodes to show (default :func:`varying_tubes`: those not constant).
    regions
        Optional workspace ``name -> region`` drawn under every panel
        (:func:`hierstl.plotting.plot_workspace`).
    activation
        Activation step for tubes stored per activation (default: their first).
    panel_size, row_height
        Inches per panel (width; default: the page width shared by the columns), and the
        height of a row as a fraction of it.
    color
        Fill colour of the tube sets.

    Returns
    -------
    matplotlib.figure.Figure
        ``axes`` of the figure are in row-major order (zoom insets are children of their
        panel); panel titles say the step and the number of convex pieces (or "empty"
        outside the stored range).

    Raises
    ------
    ValueError
        No tube to draw, a ``steps`` label that names none of them, a tube that is not 2-D, a
        panel size that is not positive.
    TypeError
        Malformed ``steps``.
    """
    for name, value in (("panel_size", panel_size), ("row_height", row_height)):
        if value is None and name == "panel_size":
            continue
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
            raise ValueError(f"plot_tubes: {name} must be a number > 0, got {value!r}")
    keep = _tube_rows(tree, steps, tubes)
    ncols = max(len(s) for _, s in keep)
    panel = panel_size or (PAGE_WIDTH - 0.5) / ncols
    # 0.25 in for the coordinate names under the last row (label_plane_axes)
    fig = DisplayFigure(figsize=(panel * ncols + 0.5,
                                 (panel * row_height + 0.5) * len(keep) + 0.25),
                        layout="constrained")
    limits = workspace_limits(regions) if regions else None
    rows = np.atleast_1d(fig.subfigures(len(keep), 1, squeeze=False)).reshape(-1)
    for r, (subfig, (tube, ks)) in enumerate(zip(rows, keep, strict=True)):
        act = activation
        if act is None and getattr(tube, "by_activation", None):
            act = tube.activations[0]
        subfig.suptitle(pretty_label(tube.label), fontsize=FONT_PT)
        axes = subfig.subplots(1, ncols, squeeze=False)[0]
        for c, ax in enumerate(axes):
            if c >= len(ks):
                ax.set_axis_off()
                continue
            _tube_panel(ax, tube, ks[c], act, regions or {}, limits, color)
            ax.tick_params(labelsize=FONT_PT, labelleft=c == 0, labelbottom=r == len(keep) - 1)
    return label_plane_axes(fig)


def _tube_rows(tree: Any, steps: Any, tubes: Sequence[Any] | None) -> list[tuple[Any, tuple]]:
    """The ``(tube, steps)`` rows of :func:`plot_tubes` (its errors)."""
    rows = list(varying_tubes(tree) if tubes is None else tubes)
    if not rows:
        raise ValueError("plot_tubes: the tree has no time-varying tube to draw (all constant)")
    if isinstance(steps, Mapping):
        unknown = sorted(set(steps) - {t.label for t in rows})
        if unknown:
            raise ValueError(f"plot_tubes: steps names no drawable tube {unknown}; tubes: "
                             f"{[t.label for t in rows]}")
    per_row = [_steps_for(t, steps) for t in rows]
    keep = [(t, s) for t, s in zip(rows, per_row, strict=True) if s]
    if not keep:
        raise ValueError("plot_tubes: no step selected for any tube")
    return keep


def _tube_panel(ax: Axes, tube: Any, k: int, activation: int | None,
                regions: Mapping[str, Any], limits: Any, color: str) -> None:
    """One panel of :func:`plot_tubes`: the tube's set at ``k`` over the workspace."""
    base = "k" if tube.time_base == "absolute" else "s"
    region, kind = tube_set_at(tube, k, activation)
    if kind == "set":
        for outline in region_outlines(region, f"tube {tube.label!r} at {base} = {k}"):
            if outline.shape[1] != 2:
                raise ValueError(f"tube {tube.label!r} at {base} = {k}: only 2-D sets can be "
                                 f"drawn, got dimension {outline.shape[1]}")
        n = len(region_outlines(region))
        title = f"{n} piece{'s' if n != 1 else ''}"
    else:
        title = kind
        if kind == "whole space":
            ax.set_facecolor("#fbe3c8")
    draw_sets_panel(ax, regions, [(None, region, color)], limits=limits, labels=False)
    ax.set_title(f"{base} = {k}: {title}", fontsize=FONT_PT)
