"""Theorem 3.1: sufficient conditions for Σ′ ⪯_S^{(ε, w̄)} Σ.

V a robust simulation function (Def. 3.2), (i) ``w̄ < σ⁻¹(α̲(ε))``, (ii) ``u_v`` admissible
(Def. 3.1), (iii) inequality (7): ``1 − (α̲(ε) − σ(w̄))/ᾱ(ε) ≤ γ ≤ 1``.
"""

from __future__ import annotations

from collections.abc import Callable

from hierstl.interface import Interface
from hierstl.systems import AbstractSystem, ConcreteSystem

from .admissibility import check_admissibility
from .affine_pair import affine_pair
from .functions import KLike, NormSimulationFunction, certificate_functions
from .readings import check_triple_and_eps, document_parameters, resolve_w_bar
from .reports import TOL, CheckReport, CompositeReport, Verdict, composite
from .simulation_function import check_simulation_function, lumped_w_bar

__all__ = ["check_theorem31"]


@document_parameters
def check_theorem31(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    V: NormSimulationFunction | Callable,
    alpha_lower: KLike,
    alpha_upper: KLike,
    sigma: KLike,
    gamma: float,
    eps: float,
    *,
    reading: str = "as_written",
    disturbance: str = "ball",
    w_bar: float | None = None,
    n_starts: int = 12,
    seed: int = 0,
) -> CompositeReport:
    """Theorem 3.1: V a robust simulation function (Def. 3.2), (i) ``w̄ < σ⁻¹(α̲(ε))``,
    (ii) ``u_v`` admissible, (iii) ``1 − (α̲(ε) − σ(w̄))/ᾱ(ε) ≤ γ ≤ 1`` (inequality (7)).

    In the lumped reading, ``w̄`` is replaced by ``w̄′ = ‖E‖ w̄ + sup‖p‖``. All parts CERTIFIED
    ⇒ ``Σ′ ⪯_S^{(ε, w̄)} Σ`` by the theorem.

    Parameters
    ----------
    {triple}
    {certificate}
    {eps}
    {reading}
    {disturbances}
    {search}

    Returns
    -------
    CompositeReport
        Def. 3.2, (i), (ii) and (iii).

    {raises}
    """
    eps = check_triple_and_eps(concrete, abstract, interface, eps)
    rsf = check_simulation_function(concrete, abstract, interface, V, alpha_lower, alpha_upper,
                                    sigma, gamma, reading=reading, disturbance=disturbance,
                                    w_bar=w_bar, n_starts=n_starts, seed=seed)
    al, au, sg = certificate_functions(alpha_lower, alpha_upper, sigma)
    wb = resolve_w_bar(concrete, w_bar)
    pair = affine_pair(concrete, abstract, interface)
    if reading == "lumped" and pair is not None:  # without it, check_simulation_function refused
        wb = lumped_w_bar(pair, wb)
    cond_i, cond_iii = _scalar_conditions(al, au, sg, eps, wb, gamma)
    adm = check_admissibility(concrete, abstract, interface, eps, n_starts=n_starts, seed=seed)
    notes = (f"w̄ used: {wb:.6g} ({reading} reading)",)
    return composite(f"Theorem 3.1 with ε = {eps:g}", [rsf, cond_i, adm, cond_iii], notes)


def _scalar_conditions(al, au, sg, eps: float, wb: float, gamma: float
                       ) -> tuple[CheckReport, CheckReport]:
    """Theorem 3.1 (i) ``σ(w̄) < α̲(ε)`` and (iii) inequality (7), both scalar and exact."""
    a_eps, A_eps, s_w = float(al(eps)), float(au(eps)), float(sg(wb))
    cond_i = CheckReport(
        "(i) w̄ < σ⁻¹(α̲(ε)), i.e. σ(w̄) < α̲(ε)",
        Verdict.CERTIFIED if s_w < a_eps else Verdict.FALSIFIED, s_w, a_eps, a_eps - s_w,
        "exact (scalar)", f"σ(w̄) = σ({wb:.6g}) = {s_w:.6g}, α̲(ε) = {a_eps:.6g}",
    )
    lo = 1.0 - (a_eps - s_w) / A_eps
    g = float(gamma)
    ok3 = lo <= g + TOL and g <= 1.0 + TOL
    cond_iii = CheckReport(
        "(iii) inequality (7): 1 − (α̲(ε) − σ(w̄))/ᾱ(ε) ≤ γ ≤ 1",
        Verdict.CERTIFIED if ok3 else Verdict.FALSIFIED, lo, g, g - lo, "exact (scalar)",
        f"lower end {lo:.6g}, γ = {g:.6g}",
    )
    return cond_i, cond_iii
