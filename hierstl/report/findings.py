"""Every claim of the paper checked in the book, as one table computed at build time
(:func:`findings`); the two readings of Definition 4.2 and the Lipschitz counterexample to
Theorem 4.1 as stated."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np

from .chapters import entering_leaving, open_loop_disturbance_spread
from .table import Link, Table

# --------------------------------------------------------------------------------------------
# the findings: every claim of the paper checked in the book
# --------------------------------------------------------------------------------------------


def _f(value: float, digits: int = 6) -> str:
    return f"{float(value):.{digits}f}"


def findings() -> Table:
    """Every claim of the paper the book checks: paper's value, ours, verdict, chapter.

    Computed from the public API when called (a few seconds: exact tubes, relation checks, the
    Section V closed loop with 100 realizations).
    """
    from hierstl.design import max_input_set, min_epsilon_for_interface
    from hierstl.examples import (
        example41_epsilon_sweep,
        example41_exact,
        example41_systems,
        section5,
        section5_systems,
    )
    from hierstl.examples.example41 import PAPER_ABSTRACT, PAPER_CONCRETE
    from hierstl.relation import (
        NormSimulationFunction,
        check_relation,
        check_simulation_function,
        literal_admissibility_witness,
    )

    ch3, ch4 = Link("relation", "relation.html"), Link("Example 4.1", "example41.html")
    ch5, ch6 = Link("Section V", "section5.html"), Link("computation", "computation.html")
    fi = Link("below", "#definition-4-2-two-readings")
    rows: list[tuple[Any, ...]] = []

    ex = example41_exact()
    end = len(ex.concrete.radii) - 1
    for label, paper, ours, step in (
            ("Ex. 4.1: S^Σ_φ is the ball of radius", PAPER_CONCRETE, ex.direct_radius,
             ex.paper_steps()[0]),
            ("Ex. 4.1: S^Σ′_φ^ε is the ball of radius", PAPER_ABSTRACT, ex.abstract_radius,
             ex.paper_steps()[1])):
        where = ("" if step is None else
                 f": the paper's value is our tube at s = {step}, {end - step} step(s) before "
                 f"the window's end")
        rows.append((label, f"{paper} ≈ {_f(paper)}", f"{ours} ≈ {_f(ours)}",
                     ("agrees" if ours == paper else "differs" + where), ch4))
    best = example41_epsilon_sweep([0.5], gain=None)[0]
    paper_hier = PAPER_ABSTRACT + ex.eps
    tie = best.hierarchical_radius == best.direct_radius
    rows.append(("Ex. 4.1: hierarchical set S^Σ′ ⊕ B_ε ⊋ direct set",
                 f"holds ({_f(paper_hier, 2)} > {_f(PAPER_CONCRETE, 2)})",
                 f"{_f(ex.hierarchical_radius)} vs {_f(ex.direct_radius)}; best gain "
                 f"K = {float(best.gain):g}: {_f(best.hierarchical_radius)} vs "
                 f"{_f(best.direct_radius)}",
                 "holds" if ex.hierarchical_larger else
                 "does not hold (smaller" + ("; a tie at best)" if tie else ")"), ch4))

    con, ab, itf = example41_systems()
    rel = check_relation(con, ab, itf, eps=0.5)
    adm = rel.part("admissibility")
    margin = 5.2 - adm.upper
    rows.append(("Ex. 4.1: U′ = B(3.95) is admissible (‖u‖ ≤ 5.2)", "yes",
                 f"worst ‖u‖ = {_f(adm.upper)} ({adm.bound_kind}); relation {rel.verdict.name}",
                 ("holds" + (", with zero margin" if abs(margin) < 1e-9 else
                             f", margin {margin:.6f}")) if margin > -1e-9 else "fails", ch3))
    lit = literal_admissibility_witness(con, ab, itf, eps=0.5)
    rows.append(("Def. 3.1, second bullet read literally (any past u ∈ U)", "(implied)",
                 f"u₁ = {np.round(lit.u, 6).tolist()} leaves U by {_f(lit.value)}",
                 ("fails (confirmed witness); the book certifies the first bullet" if
                  lit.confirmed else "no confirmed counterexample"), ch3))

    con5, ab5, itf5 = section5_systems()
    rel5 = check_relation(con5, ab5, itf5, eps=0.6)
    adm5, nxt5 = rel5.part("admissibility"), rel5.part("Def. 3.3 (ii)")
    worst_u = max(adm5.detail("worst-case |u_1|"), adm5.detail("worst-case |u_2|"))
    rows.append(("Sec. V: U′ = [−2.2, 2.2]² is admissible (|u_i| ≤ 3.5)", "yes",
                 f"worst |u_i| = {_f(worst_u)}", "holds" if worst_u <= 3.5 else "fails", ch3))
    largest = max_input_set(con5, ab5, itf5, 0.6, kind="box").value
    largest41 = max_input_set(con, ab, itf, 0.5, kind="ball").value
    rows.append(("largest admissible U′ for the paper's gain", "3.95 (Ex. 4.1), 2.2 (Sec. V)",
                 f"radius {_f(largest41)} (Ex. 4.1), half-width {_f(largest)} (Sec. V)",
                 ("the paper's choices are admissible" if largest41 >= 3.95 - 1e-9 and
                  largest >= 2.2 else "a choice of the paper is not admissible")
                 + ("; Sec. V's is not the largest" if largest > 2.2 + 1e-6 else ""), ch3))
    e41 = min_epsilon_for_interface(con, ab, itf)[0].value
    e5 = min_epsilon_for_interface(con5, ab5, itf5)[0].value
    rows.append(("smallest ε for the paper's gain", "0.5 (Ex. 4.1), 0.6 (Sec. V) chosen",
                 f"{_f(e41)} (Ex. 4.1), {_f(e5)} (Sec. V)",
                 "the paper's ε are feasible" if e41 <= 0.5 and e5 <= 0.6 else
                 "a paper ε is below the smallest", ch3))
    rows.append(("Sec. V: relation at ε = 0.6 (next error ≤ ε)", "holds",
                 f"sup next error ≤ {_f(nxt5.value)} ({nxt5.bound_kind}); attained "
                 f"{_f(nxt5.lower)}", "holds" if nxt5.value <= 0.6 else "fails", ch3))
    V = NormSimulationFunction.identity(2)
    as_written = check_simulation_function(con5, ab5, itf5, V, alpha_lower=1.0, alpha_upper=1.0,
                                           sigma=1.0, gamma=0.995)
    wit = as_written.part("(6)").witness
    rows.append(("Sec. V: V = ‖x − z‖ is a robust simulation function (ineq. (6))", "(implied)",
                 f"at x = z, w = 0: V⁺ − (1 − γ)V − σ(0) = {_f(wit.value)} > 0 (confirmed: "
                 f"{wit.confirmed})",
                 ("fails for every V: (5) forces V(x, x) = 0, the next error is 0.1·sin x ≠ 0"
                  if wit.confirmed and as_written.verdict.name == "FALSIFIED" else
                  as_written.verdict.name), ch3))
    spread = open_loop_disturbance_spread(Fraction(3), Fraction(1, 5), 5)
    rows.append(("Def. 4.2 read literally (one input sequence for all w)", "(not discussed)",
                 f"disturbance reach at k = 5: {float(spread):g} vs radius 10",
                 "direct set empty" if spread > 10 else "not decided here", fi))
    paper_row = lipschitz_counterexample(eps=0.5, lipschitz=2.0).rows[0]
    rows.append(("Thm. 4.1: ρ^φ^ε(q) ≥ 0 and ‖y − q‖ ≤ ε give y ⊨ φ", "for any g_μ",
                 f"g(y) = 2y₁, ε = 0.5: q₁ = {paper_row[1]} ⊨ μ^ε, y₁ = {paper_row[2]} gives "
                 f"g(y) = {paper_row[3]}",
                 "holds for 1-Lipschitz g_μ only" if paper_row[-1] == "y ⊭ μ" else "holds",
                 Link("below", "#theorem-4-1-needs-1-lipschitz-predicate-functions")))

    sc = section5()
    res = sc.run(n_runs=100, disturbances="uniform", seed=0)
    c = res.concrete
    times = entering_leaving(c.enter, c.leave)
    paper_times = {"S1": ("29.5 or 30", "36.5 or 37.5"), "S2": ("68 or 68.5", "—")}
    for name, entered, left in times.rows:
        pe, pl = paper_times.get(name, ("—", "—"))
        rows.append((f"Fig. 2: {name} entered / left at (s)", f"{pe} / {pl}",
                     f"{entered} / {left}", "similar (our layout and rule)", ch5))
    rows.append(("Sec. V: all 100 runs satisfy φ, ‖y − q‖ ≤ 0.6, u ∈ U", "yes",
                 f"{res.all_satisfied}, max ‖y − q‖ = {c.max_error.max():.3f}, "
                 f"{res.inputs_admissible}", "holds" if res.all_satisfied and
                 res.precision_kept and res.inputs_admissible else "FAILS", ch5))
    rows.append(("timings: construction 2.4692 s, 0.322 s per online step", "Matlab, i7-6600U",
                 "measured at build time (table below, not checked)", "not comparable 1:1",
                 ch6))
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
    return Table(("reading of Def. 4.2", "direct S^Σ_φ", "hierarchical S^Σ′_φ^ε ⊕ B_ε",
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
        If ``eps`` or ``lipschitz`` is not positive.
    """
    if eps <= 0 or lipschitz <= 0:
        raise ValueError(f"eps, lipschitz: expected > 0, got {eps!r}, {lipschitz!r}")
    rows = []
    for name, margin in (("paper: g(q) ≥ ε", eps), ("hierstl: g(q) ≥ Lε", lipschitz * eps)):
        q1 = margin / lipschitz
        y1 = q1 - eps
        rows.append((name, f"{q1:g}", f"{y1:g}", f"{lipschitz * y1:g}",
                     "y ⊨ μ" if lipschitz * y1 >= 0 else "y ⊭ μ"))
    return Table(("tightening", "q₁ (on the boundary)", "y₁ = q₁ − ε", "g(y)", "verdict"),
                 rows, title=f"g(y) = {lipschitz:g}·y₁ ≥ 0, ε = {eps:g}")
