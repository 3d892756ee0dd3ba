"""The paper's claims about Example 4.1 and Section V, each certified or refuted with numbers.

This module is the one place these claims are made: :func:`hierstl.report.findings` (the
book's findings table) takes its relation rows from :func:`example41_report` and
:func:`section5_report` instead of restating them.

Every claim is checked by :mod:`hierstl.relation` (Definitions 3.1–3.3, Theorem 3.1) and
compared with the closed forms and designs of :mod:`hierstl.design`; the prose of each claim is
generated from the computed numbers and the systems' data (nothing typed), so it follows any
change of either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hierstl._html import html_table, html_title
from hierstl._validation import positive_precision
from hierstl.design import (
    design_interface,
    design_min_epsilon,
    max_input_set,
    min_epsilon_for_interface,
)
from hierstl.interface import simulate_closed_loop
from hierstl.relation import (
    CheckReport,
    CompositeReport,
    NormSimulationFunction,
    Verdict,
    check_relation,
    check_simulation_function,
    check_theorem31,
    literal_admissibility_witness,
)
from hierstl.relation.reports import labelled_number
from hierstl.sets.queries import sample_set, set_max_norm

from .example41 import example41_systems
from .section5 import section5_systems

__all__ = ["PaperClaim", "PaperReport", "example41_report", "monte_carlo_closed_loop",
           "section5_report"]


@dataclass(frozen=True)
class PaperClaim:
    """One claim of the paper with our verdict and numbers.

    Parameters
    ----------
    claim : str
        What the paper claims (with the data it claims it for).
    paper : str
        What the paper states.
    ours : str
        What we computed.
    verdict : Verdict
        Our verdict on the claim.
    """

    claim: str
    paper: str
    ours: str
    verdict: Verdict


@dataclass(frozen=True, eq=False)
class PaperReport:
    """Claims of one example, plus the full check reports they rest on.

    Parameters
    ----------
    title : str
        The example.
    claims : tuple of PaperClaim
        The claims, in the paper's order.
    reports : tuple of CheckReport or CompositeReport
        The checks the verdicts rest on.
    numbers : tuple of (str, float)
        Labelled numbers (worst cases, designs, Monte Carlo maxima).
    """

    title: str
    claims: tuple[PaperClaim, ...]
    reports: tuple[CheckReport | CompositeReport, ...]
    numbers: tuple[tuple[str, float], ...]

    def number(self, label: str) -> float:
        """The number with this label.

        Parameters
        ----------
        label : str
            One of the labels of :attr:`numbers`.

        Returns
        -------
        float

        Raises
        ------
        KeyError
            If no number has this label.
        """
        return labelled_number(self.numbers, label, label)

    def __str__(self) -> str:
        lines = [self.title, "=" * len(self.title)]
        for c in self.claims:
            lines.append(f"[{c.verdict}] {c.claim}")
            lines.append(f"    paper: {c.paper}")
            lines.append(f"    ours:  {c.ours}")
        lines.append("numbers:")
        lines.extend(f"  {k}: {v:.9g}" for k, v in self.numbers)
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        claims = html_table(("verdict", "claim", "paper", "ours"),
                            [(c.verdict, c.claim, c.paper, c.ours) for c in self.claims])
        numbers = html_table(("number", "value"), [(k, f"{v:.9g}") for k, v in self.numbers])
        return html_title(self.title) + claims + numbers


def monte_carlo_closed_loop(con, ab, itf, eps, n_runs: int, n_steps: int, seed: int):
    """The claims' Monte Carlo: closed loops from x₀ = z₀ + (ε-boundary offset) with extreme
    v ∈ U′ and extreme w ∈ W (the run behind the reports' "Monte Carlo" numbers).

    Parameters
    ----------
    con, ab, itf
        The concrete system, the abstract system and the interface.
    eps : float
        The precision ε: every x₀ lies on the boundary of the ε-set around its z₀.
    n_runs, n_steps : int
        Number of closed loops and steps of each.
    seed : int
        Seed of the draws (abstract inputs, initial states, disturbances).

    Returns
    -------
    object
        The result of :func:`hierstl.interface.simulate_closed_loop`.

    Raises
    ------
    ValueError
        If ``eps`` is not a finite positive precision.
    """
    eps = positive_precision(eps)
    rng = np.random.default_rng(seed)
    v = sample_set(ab.V, n_runs * n_steps, rng, "extreme").reshape(n_runs, n_steps, ab.n_v)
    z0 = rng.standard_normal((n_runs, ab.n_z))
    d = rng.standard_normal((n_runs, con.n_x))
    x0 = z0 + eps * d / np.linalg.norm(d, axis=1, keepdims=True)
    return simulate_closed_loop(con, ab, itf, x0, z0, v, "extreme", seed=seed,
                                on_input_violation="record")


def _surd(x: float) -> str:
    """``x`` as ``c√2`` when it is a short multiple of √2 (box corners), else 6 digits."""
    c = x / np.sqrt(2.0)
    if abs(c - round(c, 3)) <= 1e-12 * max(1.0, abs(c)):
        return f"{round(c, 3):g}√2"
    return f"{x:.6g}"


def _vec(a) -> str:
    return "(" + ", ".join(f"{float(t):.6g}" for t in np.ravel(a)) + ")"


def _theorem_numbers(thm: CompositeReport) -> str:
    i, iii = thm.check("(i)"), thm.check("(iii)")
    return (f"(i) σ(w̄) = {i.value:.6g} < α̲(ε) = {i.threshold:.6g}; (7): {iii.value:.6g} ≤ "
            f"γ = {iii.threshold:.6g} ≤ 1")


def _design_numbers(con, ab, itf, eps: float, kind: str, size: str):
    """What the designs of :mod:`hierstl.design` say about an example, as labelled numbers,
    and the relation check of the designed interface (with the designed ``U′``).

    ``kind`` is the shape of ``U′`` (``"ball"``, ``"box"``) and ``size`` what its size is
    (``"radius"``, ``"half-width"``); the labels are the same for every example.
    """
    e_min, e_tri = min_epsilon_for_interface(con, ab, itf)
    s_max = max_input_set(con, ab, itf, eps, kind=kind)
    des = design_interface(con, ab, eps, kind=kind)
    ab_des = ab.__class__.from_affine(ab.affine, des.U_prime, ab.sampling_period)
    des_rel = check_relation(con, ab_des, des.interface, eps)
    des_min = design_min_epsilon(con, ab, kind=kind)
    numbers = (
        ("smallest ε for the paper's K (exact)", e_min.value),
        ("smallest ε for the paper's K (triangle)", e_tri.value),
        (f"largest U′ {size} for the paper's K at ε = {eps:g}", s_max.value),
        (f"designed: largest U′ {size} at ε = {eps:g}", des.size),
        (f"designed: K_11 at ε = {eps:g}", float(des.K[0, 0])),
        ("designed: smallest ε (any K)", des_min.eps),
    )
    return numbers, des_rel


def example41_report(seed: int = 0) -> PaperReport:
    """Example 4.1: every claim about (Σ, Σ′, u_v, V, ε, U′) certified or refuted, with numbers.

    Parameters
    ----------
    seed : int
        Seed of the Monte Carlo closed loop.

    Returns
    -------
    PaperReport
    """
    con, ab, itf = example41_systems()
    V = NormSimulationFunction.identity(2)
    eps, gamma = 0.5, 0.5
    gain, r_u, r_v = float(itf.K[0, 0]), float(con.U.radius), float(ab.V.radius)
    rsf = check_simulation_function(con, ab, itf, V, 1.0, 1.0, 1.0, gamma)
    thm = check_theorem31(con, ab, itf, V, 1.0, 1.0, 1.0, gamma, eps)
    rel = check_relation(con, ab, itf, eps)
    adm = rel.check("admissibility")
    nxt = rel.check("Def. 3.3 (ii)")
    lit = literal_admissibility_witness(con, ab, itf, eps)
    designs, des_rel = _design_numbers(con, ab, itf, eps, "ball", "radius")
    cl = monte_carlo_closed_loop(con, ab, itf, eps, 100, 20, seed)
    worst_u = adm.detail("worst-case ‖u − c_U‖ (attained)")
    ineq6 = rsf.check("(6)")
    rate = ineq6.detail("rate sup ‖S(x⁺ − P z⁺)‖_lin / V")
    dist_gain = ineq6.detail("disturbance gain ‖S E‖")
    w_bar = con.w_bar
    claims = (
        PaperClaim(f"V = ‖x − x′‖ is a robust simulation function (α̲ = ᾱ = σ = id, γ = {gamma:g})",
                   "holds",
                   f"(6): contraction rate {rate:.6g} ≤ 1 − γ = {1 - gamma:.6g}, disturbance gain "
                   f"{dist_gain:.6g} ({ineq6.bound_kind})", rsf.verdict),
        PaperClaim(f"items (i)–(iii) of Theorem 3.1 hold for ε = {eps:g}, U′ = {{‖v‖ ≤ {r_v:g}}}",
                   "hold", f"{_theorem_numbers(thm)}; admissible: {adm.verdict}", thm.verdict),
        PaperClaim(f"u_v = v − {gain:g}(x − z) is admissible (Def. 3.1)", f"‖u‖ ≤ {r_u:g}",
                   f"worst-case ‖u‖ = {worst_u:.9g} (closed form r′ + Kε = {r_v:g} + {gain:g}·"
                   f"{eps:g} = {r_v + gain * eps:.9g}), margin {adm.margin:.3g}", adm.verdict),
        PaperClaim(f"Σ′ ⪯ Σ with (ε, w̄) = ({eps:g}, {w_bar:.6g}) (Def. 3.3, checked directly)",
                   "holds",
                   f"worst-case next error {nxt.value:.9g} (closed form ρε + w̄ = {rate:.6g}·{eps:g}"
                   f" + {w_bar:.6g} = {rate * eps + w_bar:.9g}) ≤ ε = {eps:g}", rel.verdict),
        PaperClaim("Def. 3.1, second bullet read literally (arbitrary past u ∈ U), for the "
                   f"affine interface u_v = v − {gain:g}(x − z) of the paper",
                   "(implicitly claimed)",
                   f"{'fails' if lit.confirmed else 'no violation found'}: {lit.quantity} = "
                   f"{lit.value:.6g} after one step ({lit.note}); so does every affine gain "
                   "that keeps the relation, while an interface that saturates u to U meets "
                   "the literal bullet",
                   Verdict.FALSIFIED if lit.confirmed else Verdict.INCONCLUSIVE),
    )
    numbers = (
        ("w̄", w_bar),
        ("worst-case ‖u‖", worst_u),
        ("worst-case next error", nxt.value),
        *designs,
        ("Monte Carlo: max ‖y_k − q_k‖, k ≥ 1 (100 runs × 20 steps)",
         float(np.max(cl.output_error[:, 1:]))),
        ("Monte Carlo: max ‖u‖", float(np.max(np.linalg.norm(cl.concrete.u, axis=-1)))),
    )
    return PaperReport("Example 4.1", claims, (rsf, thm, rel, des_rel), numbers)


def section5_report(seed: int = 0) -> PaperReport:
    """Section V: admissibility, the relation, the (6) pitfall and both readings, with numbers.

    Parameters
    ----------
    seed : int
        Seed of the Monte Carlo closed loop.

    Returns
    -------
    PaperReport
    """
    con, ab, itf = section5_systems()
    V = NormSimulationFunction.identity(2)
    eps, gamma = 0.6, 0.995
    h_v = float(ab.V.bounds()[1][0])
    h_u = float(con.U.bounds()[1][0])
    rel = check_relation(con, ab, itf, eps)
    rel_W = check_relation(con, ab, itf, eps, disturbance="W")
    adm = rel.check("admissibility")
    nxt = rel.check("Def. 3.3 (ii)")
    rsf_w = check_simulation_function(con, ab, itf, V, 1.0, 1.0, 1.0, gamma)
    rsf_l = check_simulation_function(con, ab, itf, V, 1.0, 1.0, 1.0, gamma, reading="lumped")
    thm_l = check_theorem31(con, ab, itf, V, 1.0, 1.0, 1.0, gamma, eps, reading="lumped")
    gamma_lo = thm_l.check("(iii)").value
    designs, des_rel = _design_numbers(con, ab, itf, eps, "box", "half-width")
    cl = monte_carlo_closed_loop(con, ab, itf, eps, 100, 40, seed)
    comp = [adm.detail(f"worst-case |u_{i + 1}|") for i in range(con.n_u)]
    row = float(np.max(np.linalg.norm(itf.K, axis=1)))
    dyn = con.affine
    assert dyn is not None  # section5_systems builds Σ from its AffineDynamics
    rate = float(np.linalg.norm(dyn.A - dyn.B @ itf.K, 2))
    w_bar = con.w_bar
    sup_p = set_max_norm(dyn.nonlinearity_bound)
    wit = rsf_w.check("(6)").witness
    pitfall = (f"fails for every γ, σ: {wit.quantity} = {wit.value:.6g} > 0 at x = z = "
               f"{_vec(wit.x)}, w = {_vec(wit.w)}" if wit is not None else "fails")
    claims = (
        PaperClaim(f"u_v is admissible with U′ = [−{h_v:g}, {h_v:g}]² (ε = {eps:g})",
                   f"u ∈ [−{h_u:g}, {h_u:g}]²",
                   f"worst-case |u_i| = {max(comp):.9g} (closed form h′ + ε·max_i ‖K_i‖ = {h_v:g}"
                   f" + {eps:g}·{row:.6g} = {h_v + eps * row:.9g}), margin "
                   f"{h_u - max(comp):.6g}", adm.verdict),
        PaperClaim(f"Σ′₁ ⪯ Σ₁ with ε = {eps:g} (Def. 3.3, checked directly)", "holds",
                   f"worst-case next error ≤ {nxt.value:.9g} (closed form ‖A − BK‖ε + w̄ + "
                   f"sup‖p‖ = {rate:.6g}·{eps:g} + {w_bar:.6g} + {sup_p:.6g} = "
                   f"{rate * eps + w_bar + sup_p:.9g}); attained with the real p(x): "
                   f"{nxt.lower:.9g}", rel.verdict),
        PaperClaim("V = ‖x − z‖ satisfies (6) with p(x) inside f (as written)", "(implicit)",
                   pitfall, rsf_w.verdict),
        PaperClaim(f"(6) with p(x) lumped into the disturbance (w̄′ = w̄ + sup‖p‖ = "
                   f"{_surd(w_bar + sup_p)})", "(implicit)",
                   f"checked for σ = id and γ = {gamma:g}: {rsf_l.check('(6)').verdict} "
                   f"({rsf_l.check('(6)').bound_kind})", rsf_l.verdict),
        PaperClaim(f"Theorem 3.1, lumped reading (σ = id, α̲ = ᾱ = id, γ = {gamma:g})",
                   "(implicit)", f"{_theorem_numbers(thm_l)}: γ ∈ [{gamma_lo:.6g}, {gamma:g}] "
                   "works", thm_l.verdict),
    )
    numbers = (
        (f"w̄ (Euclidean radius of W = {_surd(w_bar)})", w_bar),
        ("worst-case |u_i|", max(comp)),
        ("worst-case ‖u‖", adm.detail("worst-case ‖u‖ (attained)")),
        ("worst-case next error (‖w‖ ≤ w̄)", nxt.value),
        ("worst-case next error (w ∈ W)", rel_W.check("Def. 3.3 (ii)").value),
        ("smallest γ allowed by (7), lumped", gamma_lo),
        *designs,
        ("Monte Carlo: max ‖y_k − q_k‖, k ≥ 1 (100 runs × 40 steps)",
         float(np.max(cl.output_error[:, 1:]))),
        ("Monte Carlo: max |u_i|", float(np.max(np.abs(cl.concrete.u)))),
    )
    return PaperReport("Section V", claims, (rel, rel_W, rsf_w, rsf_l, thm_l, des_rel), numbers)
