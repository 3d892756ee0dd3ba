"""Tables, timings and build information for the book (and anyone reporting on hierstl).

The notebooks of the book stay thin: what they need more than once, or what is more than a few
lines, lives here, where it is tested.

* :class:`Table` — a small immutable table that renders as an HTML table in Jupyter
  (``_repr_html_``) and as aligned text elsewhere; cells may be :class:`Link` objects.
* Timing helpers: :func:`median_seconds` (median of repeated wall-clock runs), and the machine:
  :func:`cpu_model`, :func:`memory_gib`, :func:`machine_table`.
* The book's own structure and one measurement per build: :func:`chapter` / :func:`chapters`
  (numbers and titles from ``book/_toc.yml``), :func:`build_timings` (the Section V timings,
  measured once per book build and read back by every chapter) with :func:`includes`.
* :func:`headline_results`: the computed box of the book's first page.
* Build information: :func:`package_versions`, :func:`git_commit`, :func:`versions_table`.
* Recomputations the chapters show, one module per concern: the rtamt cross-check of the STL
  chapter (``report.rtamt_peer``: :func:`rtamt_box_formula`, :func:`rtamt_robustness`); the
  polygon tubes of Example 4.1 against the exact balls (``report.polygon_bounds``:
  :func:`inscribed_polygon_bounds`, :func:`inscribed_tube_check`); perturbed signals and the
  disturbance's open-loop spread (``report.perturbations``: :func:`perturbations_within`,
  :func:`open_loop_disturbance_spread`, Definition 4.2 read literally); closed loops run and
  tabulated (``report.closed_loops``: :func:`runs_from_starts`, :func:`closed_loop_table`,
  :func:`entering_leaving` — the times of the paper's Fig. 2 —, :func:`sweep_table`); what the
  tTLT construction builds and what it costs (``report.construction``:
  :func:`construction_support`, :func:`construction_growth`); the Section V timings
  (``report.timings``: :func:`section5_timings`, :func:`abstract_online_run`); and
  :func:`findings` (every claim of the paper checked in the book, in one table).

Nothing here is a typed-in result: every number is computed from the public API when called.
"""

from .book_table import (
    Link,
    Table,
)
from .closed_loops import closed_loop_table, entering_leaving, runs_from_starts, sweep_table
from .construction import ConstructionGrowth, construction_growth, construction_support
from .environment import (
    build_table,
    cpu_model,
    git_commit,
    machine_table,
    median_seconds,
    memory_gib,
    package_versions,
    versions_table,
)
from .findings import (
    definition42_readings,
    findings,
    lipschitz_counterexample,
)
from .headline import headline_results, stlpy_verdict
from .interface_design import (
    InputSetTradeoff,
    design_table,
    input_set_tradeoff,
    relation_monte_carlo,
)
from .perturbations import open_loop_disturbance_spread, perturbations_within
from .polygon_bounds import inscribed_polygon_bounds, inscribed_tube_check
from .rtamt_peer import rtamt_box_formula, rtamt_robustness
from .timings import (
    Section5Timings,
    abstract_online_run,
    build_timings,
    clear_build_timings,
    includes,
    section5_timings,
)
from .toc import Chapter, chapter, chapters

__all__ = [
    "Chapter",
    "ConstructionGrowth",
    "InputSetTradeoff",
    "Link",
    "Section5Timings",
    "Table",
    "abstract_online_run",
    "build_table",
    "build_timings",
    "chapter",
    "chapters",
    "clear_build_timings",
    "closed_loop_table",
    "construction_growth",
    "construction_support",
    "cpu_model",
    "definition42_readings",
    "design_table",
    "entering_leaving",
    "findings",
    "git_commit",
    "headline_results",
    "includes",
    "input_set_tradeoff",
    "inscribed_polygon_bounds",
    "inscribed_tube_check",
    "lipschitz_counterexample",
    "machine_table",
    "median_seconds",
    "memory_gib",
    "open_loop_disturbance_spread",
    "package_versions",
    "perturbations_within",
    "relation_monte_carlo",
    "rtamt_box_formula",
    "rtamt_robustness",
    "runs_from_starts",
    "section5_timings",
    "stlpy_verdict",
    "sweep_table",
    "versions_table",
]
