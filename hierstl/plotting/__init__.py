"""Figures of the paper (Figs. 1–4 of Section V) from plain arrays and sets.

Every function takes plain NumPy arrays (and set-like regions), validates their shapes with an
error naming the argument, draws with matplotlib and returns the :class:`~matplotlib.figure.Figure`
(or the axes it was given). No library-internal state is read: the functions work on the output
of any closed loop. Figures are created as :class:`DisplayFigure` (a
:class:`matplotlib.figure.Figure` made directly, not through ``pyplot``), so they are safe under
the ``Agg`` backend, never open windows and are not kept alive by a global figure manager; and
they render as PNG in Jupyter whatever the kernel's matplotlib backend (a bare ``Figure`` shows
only its ``<Figure size …>`` text there unless ``pyplot``'s inline backend happens to be active).

Style follows the paper: the concrete outputs **y** of all realizations as light blue lines, the
abstract output **q** as a red line, bounds of input sets as dashed lines (``U`` blue, ``U′``
black), the workspace ``X`` as an outline, obstacles grey and targets green.

Shapes (``B`` realizations, ``T`` samples):

* ``times``: ``(T,)`` seconds, strictly increasing;
* ``y``: ``(B, T, 2)`` or ``(T, 2)`` (one realization); ``q``: ``(T, 2)``;
* ``err``: ``(B, T)``; ``u``: ``(B, T-1, 2)``; ``v``: ``(T-1, 2)``.
"""

from .base import (
    ABSTRACT_COLOR,
    CONCRETE_COLOR,
    FONT_PT,
    PAGE_WIDTH,
    DisplayFigure,
    duration_text,
    new_figure,
    plot_tube,
    plot_workspace,
    region_outlines,
    region_style,
    save_figure,
    tightened_regions,
)
from .chapters import (
    fig_branch_roots,
    fig_complexity,
    fig_initial_sets,
    fig_input_set_tradeoff,
    fig_path_robustness,
    fig_plans,
    fig_timing_growth,
    fig_tube_steps,
    fig_workspace_and_error,
)
from .overlays import LayerOpacity, blend, fill_set, plot_runs, union_boundary, zoom_inset
from .panels import fig_set_panels, label_plane_axes, pretty_label
from .paper import fig1_workspace, fig2_components, fig3_error, fig4_inputs, fig_example41
from .readability import layout_problems, readability_problems, shown_texts

__all__ = [
    "ABSTRACT_COLOR",
    "CONCRETE_COLOR",
    "DisplayFigure",
    "FONT_PT",
    "LayerOpacity",
    "PAGE_WIDTH",
    "blend",
    "duration_text",
    "fig1_workspace",
    "fig2_components",
    "fig3_error",
    "fig4_inputs",
    "fig_branch_roots",
    "fig_complexity",
    "fig_example41",
    "fig_initial_sets",
    "fig_input_set_tradeoff",
    "fig_path_robustness",
    "fig_plans",
    "fig_set_panels",
    "fig_timing_growth",
    "fig_tube_steps",
    "fig_workspace_and_error",
    "fill_set",
    "label_plane_axes",
    "layout_problems",
    "new_figure",
    "plot_runs",
    "plot_tube",
    "plot_workspace",
    "pretty_label",
    "readability_problems",
    "region_outlines",
    "region_style",
    "save_figure",
    "shown_texts",
    "tightened_regions",
    "union_boundary",
    "zoom_inset",
]
