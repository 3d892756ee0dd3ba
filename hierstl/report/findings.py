"""Every claim of the paper checked in the book, as one table computed at build time
(:func:`findings`); the two readings of Definition 4.2 and the Lipschitz counterexample to
Theorem 4.1 as stated."""

from __future__ import annotations

from fractions import Fraction
from typing import Any, SupportsFloat

from hierstl._validation import number_at_least, positive_precision

from .book_table import Link, Table
from .closed_loops import entering_leaving
from .perturbations import open_loop_disturbance_spread
from .toc import chapter

__all__ = ["definition42_readings", "findings", "lipschitz_counterexample"]

# --------------------------------------------------------------------------------------------
# the findings: every claim of the paper checked in the book
# --------------------------------------------------------------------------------------------


def _f(value: SupportsFloat | None, digits: int = 6) -> str:
    """``value`` with ``digits`` decimals; ``None`` (a radius of an empty set) as "empty"."""
    return "empty" if value is None else f"{float(value):.{digits}f}"


def _chapter_link(slug: str) -> Link:
    """``chapter N`` linked to its page, numbered as ``book/_toc.yml`` numbers it."""
    page = chapter(slug)
    return Link(page.label, page.href)


#: our verdict on a claim of :mod:`hierstl.examples.paper_claims`, in the table's words
_VERDICT_WORDS = {"CERTIFIED": "holds", "FALSIFIED": "fails", "INCONCLUSIVE": "not decided"}


def _claim_rows(report: Any, where: Link) -> list[tuple[Any, ...]]:
    """The rows of one :class:`~hierstl.examples.paper_claims.PaperReport` (the one source of
    the relation claims), prefixed with the example's name."""
    prefix = "Ex. 4.1" if report.title.startswith("Example") else "Sec. V"
    return [(f"{prefix}: {c.claim}", c.paper, c.ours, _VERDICT_WORDS[c.verdict.name], where)
            for c in report.claims]


def _example41_rows() -> list[tuple[Any, ...]]:
    """Example 4.1's radii and the inclusion the paper claims, from the exact tubes."""
    from hierstl.examples import example41_epsilon_sweep, example41_exact
    from hierstl.examples.example41 import PAPER_ABSTRACT, PAPER_CONCRETE

    here = _chapter_link("example41")
    ex = example41_exact()
    end = len(ex.concrete.radii) - 1
    rows: list[tuple[Any, ...]] = []
    for label, paper, ours, step in (
            ("the direct set 𝕊(Σ, φ) is the ball of radius", PAPER_CONCRETE, ex.direct_radius,
             ex.paper_steps()[0]),
            ("the abstract set 𝕊(Σ′, φᵋ) is the ball of radius", PAPER_ABSTRACT,
             ex.abstract_radius, ex.paper_steps()[1])):
        where = ("" if step is None else
                 f": the paper's value is our tube at s = {step}, {end - step} step(s) before "
                 f"the window's end")
        rows.append((f"Ex. 4.1: {label}", f"{paper} ≈ {_f(paper)}", f"{ours} ≈ {_f(ours)}",
                     ("agrees" if ours == paper else "differs" + where), here))
    best = example41_epsilon_sweep([0.5], gain=None)[0]
    tie = best.hierarchical_radius == best.direct_radius
    rows.append(("Ex. 4.1: hierarchical set 𝕊(Σ′, φᵋ) ⊕ B(ε) ⊋ direct set",
                 f"holds ({_f(PAPER_ABSTRACT + ex.eps, 2)} > {_f(PAPER_CONCRETE, 2)})",
                 f"{_f(ex.hierarchical_radius)} vs {_f(ex.direct_radius)}; best gain "
                 f"K = {float(best.gain):g}: {_f(best.hierarchical_radius)} vs "
                 f"{_f(best.direct_radius)}",
                 "holds" if ex.hierarchical_larger else
                 "does not hold (smaller" + ("; a tie at best)" if tie else ")"), here))
    return rows


def _design_rows(r41: Any, r5: Any) -> list[tuple[Any, ...]]:
    """The largest admissible U′ and the smallest ε for the paper's gains, read from the numbers
    of the two :class:`~hierstl.examples.paper_claims.PaperReport` (computed there, once)."""
    here = _chapter_link("relation")
    largest41 = r41.number("largest U′ radius for the paper's K at ε = 0.5")
    largest = r5.number("largest U′ half-width for the paper's K at ε = 0.6")
    e41 = r41.number("smallest ε for the paper's K (exact)")
    e5 = r5.number("smallest ε for the paper's K (exact)")
    return [
        ("largest admissible U′ for the paper's gain", "3.95 (Ex. 4.1), 2.2 (Sec. V)",
         f"radius {_f(largest41)} (Ex. 4.1), half-width {_f(largest)} (Sec. V)",
         ("the paper's choices are admissible" if largest41 >= 3.95 - 1e-9 and
          largest >= 2.2 else "a choice of the paper is not admissible")
         + ("; Sec. V's is not the largest" if largest > 2.2 + 1e-6 else ""), here),
        ("smallest ε for the paper's gain", "0.5 (Ex. 4.1), 0.6 (Sec. V) chosen",
         f"{_f(e41)} (Ex. 4.1), {_f(e5)} (Sec. V)",
         "the paper's ε are feasible" if e41 <= 0.5 and e5 <= 0.6 else
         "a paper ε is below the smallest", here),
    ]


def _section4_rows() -> list[tuple[Any, ...]]:
    """Definition 4.2 read literally and Theorem 4.1 with a predicate that is not 1-Lipschitz."""
    spread = open_loop_disturbance_spread(Fraction(3), Fraction(1, 5), 5)
    paper_row = lipschitz_counterexample(eps=0.5, lipschitz=2.0).rows[0]
    return [
        ("Def. 4.2 read literally (one input sequence for all w)", "(not discussed)",
         f"disturbance reach at k = 5: {float(spread):g} vs radius 10",
         "direct set empty" if spread > 10 else "not decided here",
         Link("below", "#definition-4-2-two-readings")),
        ("Thm. 4.1: ρ(q; φᵋ) ≥ 0 and ‖y − q‖ ≤ ε give y ⊨ φ", "for any predicate function g",
         f"g(y) = 2y₁, ε = 0.5: q₁ = {paper_row[1]} ⊨ μᵋ, y₁ = {paper_row[2]} gives "
         f"g(y) = {paper_row[3]}",
         "holds for 1-Lipschitz g only" if paper_row[-1] == "y ⊭ μ" else "holds",
         Link("below", "#theorem-4-1-needs-1-lipschitz-predicate-functions")),
    ]


def _section5_rows() -> list[tuple[Any, ...]]:
    """Fig. 2's event times and the 100 closed-loop runs of Section V; the paper's timings."""
    from hierstl.examples import section5

    here = _chapter_link("section5")
    res = section5().run(n_runs=100, disturbances="uniform", seed=0)
    c = res.concrete
    paper_times = {"S1": ("29.5 or 30", "36.5 or 37.5"), "S2": ("68 or 68.5", "—")}
    rows: list[tuple[Any, ...]] = []
    for name, entered, left in entering_leaving(c.enter, c.leave).rows:
        pe, pl = paper_times.get(name, ("—", "—"))
        rows.append((f"Fig. 2: {name} entered / left at (s)", f"{pe} / {pl}",
                     f"{entered} / {left}", "similar (our layout and rule)", here))
    rows.append((f"Sec. V: all {c.n_runs} runs satisfy φ, ‖y − q‖ ≤ 0.6, u ∈ U", "yes",
                 f"{res.all_satisfied}, max ‖y − q‖ = {c.max_error.max():.3f}, "
                 f"{res.inputs_admissible}", "holds" if res.all_satisfied and
                 res.precision_kept and res.inputs_admissible else "FAILS", here))
    rows.append(("timings: construction 2.4692 s, 0.322 s per online step", "Matlab, i7-6600U",
                 "measured once per build (table below, not checked)", "not comparable 1:1",
                 _chapter_link("computation")))
    return rows


def findings() -> Table:
    """Every claim of the paper the book checks: paper's value, ours, verdict, chapter.

    Computed from the public API when called (a few seconds: exact tubes, the relation claims
    and design numbers of :mod:`hierstl.examples.paper_claims` — the one place those are
    computed — and the Section V closed loop with 100 realizations). The chapter column links
    each row to the chapter with the details, numbered from ``book/_toc.yml``
    (:func:`hierstl.report.chapter`).

    Returns
    -------
    Table
        Columns claim, paper, computed here, verdict, chapter.
    """
    from hierstl.examples.paper_claims import example41_report, section5_report

    relation = _chapter_link("relation")
    r41, r5 = example41_report(), section5_report()
    rows = (_example41_rows() + _claim_rows(r41, relation) + _claim_rows(r5, relation)
            + _design_rows(r41, r5) + _section4_rows() + _section5_rows())
    return Table(("claim", "paper", "computed here", "verdict", "chapter"), rows)


# --------------------------------------------------------------------------------------------
# Definition 4.2, Theorem 4.1 and the Section V timings
# --------------------------------------------------------------------------------------------


def definition42_readings() -> Table:
    """Example 4.1's direct and hierarchical initial sets under both readings of Definition 4.2.

    *Open loop* (∃ an input sequence, ∀ disturbance sequences): after ``k`` steps of
    ``x⁺ = 3x + u + w`` the disturbance alone spreads ``x_k`` over a ball of radius
    ``w̄·Σ_{j<k} 3^j`` around the nominal state, whatever the inputs; at ``k = 5`` that radius
    (24.2) exceeds the radius 10 of the predicate's ball, so no input sequence keeps ``x_5`` in
    it and the direct set is empty. *Feedback* (∃ a causal policy): the exact ball recursion of
    :func:`hierstl.examples.example41_exact`.
    """
    from hierstl.examples import example41_epsilon_sweep, example41_exact

    ex = example41_exact()
    spread = open_loop_disturbance_spread(Fraction(3), Fraction(1, 5), 5)
    best = example41_epsilon_sweep([0.5], gain=None)[0]
    open_direct = "empty" if spread > 10 else "not empty"
    rows = [
        ("open loop: ∃ u₀u₁…, ∀ w", f"{open_direct} (spread at k = 5: {float(spread):g} > 10)",
         f"ball of radius {_f(ex.hierarchical_radius)}",
         "holds trivially (a set contains the empty set)"),
        ("feedback: ∃ policy u_k = π_k(x₀…x_k), ∀ w", f"ball of radius {_f(ex.direct_radius)}",
         f"{_f(ex.hierarchical_radius)} (paper's gain), {_f(best.hierarchical_radius)} (best "
         f"gain K = {float(best.gain):g})",
         "never strict: the hierarchical controller is itself such a policy"),
    ]
    return Table(("reading of Def. 4.2", "direct 𝕊(Σ, φ)", "hierarchical 𝕊(Σ′, φᵋ) ⊕ B(ε)",
                  "hierarchical ⊇ direct"), rows)


def lipschitz_counterexample(eps: float = 0.5, lipschitz: float = 2.0) -> Table:
    """Theorem 4.1 with a predicate that is not 1-Lipschitz: ``g(y) = L·y₁ ≥ 0``.

    The paper's tightening ``g(q) ≥ ε`` lets ``q₁ = ε/L``; an output ``y₁ = q₁ − ε`` within ε of
    ``q`` then has ``g(y) = ε − Lε < 0`` for ``L > 1``. Tightening by ``Lε`` (what
    :meth:`hierstl.stl.Formula.tighten` does) restores the theorem.

    Parameters
    ----------
    eps : float, default 0.5
        The precision ε.
    lipschitz : float, default 2.0
        The Lipschitz constant L of the predicate.

    Returns
    -------
    Table
        One row per tightening (the paper's ``ε``, hierstl's ``Lε``): q₁, y₁, g(y), verdict.

    Raises
    ------
    ValueError
        If ``eps`` (:func:`hierstl._validation.positive_precision`) or ``lipschitz`` is not a
        finite positive number.
    """
    eps = positive_precision(eps)
    lipschitz = number_at_least(lipschitz, "argument lipschitz", 0.0, strict=True)
    rows = []
    for name, margin in (("paper: g(q) ≥ ε", eps), ("hierstl: g(q) ≥ Lε", lipschitz * eps)):
        q1 = margin / lipschitz
        y1 = q1 - eps
        rows.append((name, f"{q1:g}", f"{y1:g}", f"{lipschitz * y1:g}",
                     "y ⊨ μ" if lipschitz * y1 >= 0 else "y ⊭ μ"))
    return Table(("tightening", "q₁ (on the boundary)", "y₁ = q₁ − ε", "g(y)", "verdict"),
                 rows, title=f"g(y) = {lipschitz:g}·y₁ ≥ 0, ε = {eps:g}")
