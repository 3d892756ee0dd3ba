"""The headline results of the book, computed: the box on its first page.

:func:`headline_results` recomputes the four results a reader asks for first — Example 4.1's
satisfiable sets, Section V's closed loop over 100 realizations, the timing ratio to the paper
and the verdict of the stlpy comparison — and writes them as a MyST block with links to the
chapters that show the details. Nothing in it is typed: every number comes from the library
when the book is built (the timings from :func:`hierstl.report.build_timings`, the measurement
every chapter quotes).

The stlpy verdict is the one sentence :func:`hierstl.report.comparison.stlpy_verdict` writes from
the stlpy chapter's checked-in table (the chapter shows the same sentence); without that file the
box says so instead of inventing one.
"""

from __future__ import annotations

from .comparison import stlpy_verdict
from .timings import build_timings
from .toc import chapter

__all__ = ["PAPER_CONSTRUCTION_S", "PAPER_ONLINE_STEP_S", "headline_results"]

#: The paper's Section V timings (Matlab R2018b, i7-6600U), quoted as the paper's.
PAPER_CONSTRUCTION_S = 2.4692
PAPER_ONLINE_STEP_S = 0.322


def _ref(slug: str) -> str:
    """``{doc}`chapter 5 <example41>``` — the chapter named by its number from ``_toc.yml``."""
    return f"{{doc}}`{chapter(slug).label} <{slug}>`"


def headline_results(*, n_runs: int = 100, seed: int = 0) -> str:
    """The headline box of the book's first page, as MyST markdown.

    Parameters
    ----------
    n_runs : int, default 100
        Realizations of the Section V closed loop (the paper's 100).
    seed : int, default 0
        Seed of the disturbances (the one the Section V chapter uses).

    Returns
    -------
    str
        A ``{admonition}`` block: one item per result, each linking to its chapter.
    """
    from hierstl.examples import example41_exact, section5
    from hierstl.examples.example41 import PAPER_ABSTRACT, PAPER_CONCRETE

    ex = example41_exact()
    res = section5().run(n_runs=n_runs, disturbances="uniform", seed=seed)
    c = res.concrete
    timings = build_timings()
    verdict = stlpy_verdict()
    inclusion = ("holds" if ex.hierarchical_larger else
                 "does not hold: the hierarchical set is smaller")
    items = [
        f"**Example 4.1** ({_ref('example41')}): the exact satisfiable sets are balls of radius "
        f"{float(ex.direct_radius):.6f} (direct) and {float(ex.abstract_radius):.6f} (abstract), "
        f"not the paper's {PAPER_CONCRETE} and {PAPER_ABSTRACT}; the claimed inclusion "
        f"{inclusion} (hierarchical radius {float(ex.hierarchical_radius):.6f}).",
        f"**Section V** ({_ref('section5')}): {c.n_runs} disturbance realizations — all satisfy "
        f"$\\varphi$: {res.all_satisfied}; largest $\\|y_k - q_k\\|$ = {c.max_error.max():.3f} "
        f"(ε = {res.eps:g}); $u_k \\in U$ throughout: {res.inputs_admissible}.",
        f"**Cost** ({_ref('computation')}, this build's one measurement): the tTLT construction "
        f"takes {1e3 * timings.construction:.1f} ms here against the paper's "
        f"{PAPER_CONSTRUCTION_S} s (ratio {PAPER_CONSTRUCTION_S / timings.construction:.0f}), "
        f"one online step {1e3 * timings.online_step:.3f} ms against {PAPER_ONLINE_STEP_S} s "
        f"(ratio {PAPER_ONLINE_STEP_S / timings.online_step:.0f}) — different machines and "
        "implementations, not an algorithmic speed-up.",
        f"**stlpy comparison** ({_ref('stlpy_benchmarks')}): "
        + (verdict if verdict is not None else
           "not shown: the comparison is read from a stored run "
           "(`benchmarks/results/stlpy_table.json`, written by `make bench`), and this checkout "
           "has none."),
    ]
    body = "\n".join(f"* {item}" for item in items)
    return (":::{admonition} Headline results\n"
            ":class: tip\n\n" + body + "\n:::\n")
