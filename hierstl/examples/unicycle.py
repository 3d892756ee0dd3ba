"""A unicycle (nonlinear, n_x = 3) abstracted by a 2-D single integrator (ours).

Concrete system Σ, sampled with period τ (forward Euler in the position, exact in the heading)::

    x = (p, θ) ∈ R² × R,  u = (s, ω) ∈ U = [−s_max, s_max] × [−ω_max, ω_max],
    p⁺ = p + τ s r(θ) + w_p,  θ⁺ = θ + τ ω + w_θ,  r(θ) = (cos θ, sin θ),
    w = (w_p, w_θ) ∈ W = [−w̄_p, w̄_p]² × [−w̄_θ, w̄_θ],
    y = h(x) = p + ℓ r(θ)   (the look-ahead point at distance ℓ > 0 in front of the axle).

Abstract system Σ′: the single integrator z⁺ = z + τ v, q = z, v ∈ U′ = [−c, c]²
(:func:`hierstl.examples.double_integrator.single_integrator`).

Interface (:func:`unicycle_interface`, a :class:`~hierstl.interface.ControlInterface`): with the
gain k, the output error e = y − z and the target y* = z⁺ + (1 − k) e, the input puts the
*nominal* (w = 0) next output exactly on y*. Write δ = y* − y = τ v − k e and
(a, b) = (δ·r(θ), δ·n(θ)), n(θ) = (−sin θ, cos θ); then ::

    τ ω = asin(b / ℓ),   τ s = a + ℓ − √(ℓ² − b²)      (defined iff |b| ≤ ℓ),

because p + τ s r(θ) + ℓ r(θ + τω) = p + (a + ℓ) r(θ) + b n(θ) = y + δ. With the disturbance, ::

    e⁺ = (1 − k) e + w_p + ℓ (r(θ⁺) − r(θ⁺ − w_θ)),   ‖ℓ (r(φ + w_θ) − r(φ))‖ = 2ℓ |sin(w_θ / 2)|:

the error dynamics do not depend on the heading, and the heading disturbance enters as a bounded
term. Nothing in the relation constrains θ, which Definition 3.3 leaves free.

Certificate (:func:`certify_unicycle`, exact, in closed form). Over the ε-set
{‖h(x) − z‖ ≤ ε} (θ arbitrary), v ∈ U′ and w ∈ W:

* sup ‖e⁺‖ = abs(1 − k) ε + w̄ + 2ℓ sin(w̄_θ / 2), w̄ = max_{W} ‖w_p‖ (the three terms align: e, the
  corner of the w_p box and, through the free heading, the heading term), so the relation
  Σ′ ⪯ Σ (Def. 3.3 with u = u_v) holds iff this is ≤ ε;
* Δ = sup ‖δ‖ = τ c√2 + k ε; the interface is defined everywhere on the ε-set iff Δ ≤ ℓ;
* sup abs(s) = Δ / τ (at a = ±Δ, b = 0; on the boundary ‖δ‖ = Δ the only critical points of
  τ s(φ) are φ = 0, π, and the endpoint value ℓ − √(ℓ² − Δ²) ≤ Δ), sup abs(ω) = asin(Δ / ℓ) / τ,
  so the interface is admissible (Def. 3.1, first bullet) iff Δ/τ ≤ s_max and asin(Δ/ℓ)/τ ≤ ω_max.

All three suprema are attained (tests re-simulate the maximizers). Dead-beat k = 1 gives the
smallest ε = w̄ + 2ℓ sin(w̄_θ/2); ε(k) = that / (1 − abs(1 − k)) otherwise.

Task: the Section V workspace, formula, z₀ and choice rule (:func:`hierstl.examples.section5`),
with the certified ε (rounded up to 0.01) in place of the paper's 0.6; x₀ = (z₀ − ℓ r(θ₀), θ₀)
so that h(x₀) = z₀.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._html import html_dataclass_table, html_title
from hierstl._validation import number_at_least, positive_precision
from hierstl.interface import ControlInterface
from hierstl.sets import Polytope
from hierstl.systems import ConcreteSystem

from .double_integrator import single_integrator
from .scenario import ScenarioWithInitialState

__all__ = [
    "Unicycle",
    "UnicycleCertificate",
    "UnicycleScenario",
    "certify_unicycle",
    "unicycle",
    "unicycle_interface",
    "unicycle_scenario",
]

#: Our choices for the book's unicycle (documented, fixed).
UNI_TAU = 0.5
UNI_LOOKAHEAD = 1.2
UNI_S_MAX = 2.0
UNI_OMEGA_MAX = 2.0
UNI_W_POS = 0.05
UNI_W_HEADING = 0.05
UNI_SPEED = 1.0
UNI_GAIN = 1.0


def _heading(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(theta), np.sin(theta)
    return np.stack((c, s), axis=-1), np.stack((-s, c), axis=-1)


@dataclass(frozen=True, eq=False)
class Unicycle(ConcreteSystem):
    """Σ of :func:`unicycle`: a :class:`~hierstl.systems.ConcreteSystem` that also carries the
    look-ahead distance ℓ (the sampling period is τ).

    Parameters
    ----------
    lookahead : float
        ℓ.
    f, h, U, W, n_x, n_u, n_w, n_y, sampling_period, affine
        As for :class:`~hierstl.systems.ConcreteSystem` (set by :func:`unicycle`).
    """

    lookahead: float = 1.0

    @property
    def tau(self) -> float:
        return float(self.sampling_period)


def unicycle(
    tau: float = UNI_TAU, lookahead: float = UNI_LOOKAHEAD, s_max: float = UNI_S_MAX,
    omega_max: float = UNI_OMEGA_MAX, w_pos: float = UNI_W_POS,
    w_heading: float = UNI_W_HEADING,
) -> Unicycle:
    """Σ: the sampled unicycle with the look-ahead output (module docstring).

    Parameters
    ----------
    tau : float
        Sampling period τ (s).
    lookahead : float
        ℓ, distance of the output point ahead of the axle.
    s_max, omega_max : float
        U = [−s_max, s_max] × [−omega_max, omega_max] (speed, turn rate).
    w_pos, w_heading : float
        W = [−w_pos, w_pos]² × [−w_heading, w_heading].

    Returns
    -------
    Unicycle

    Raises
    ------
    ValueError
        If a parameter is not a positive number.
    """
    tau = number_at_least(tau, "argument tau", 0.0, strict=True)
    ell = number_at_least(lookahead, "argument lookahead", 0.0, strict=True)
    s_max = number_at_least(s_max, "argument s_max", 0.0, strict=True)
    omega_max = number_at_least(omega_max, "argument omega_max", 0.0, strict=True)
    w_pos = number_at_least(w_pos, "argument w_pos", 0.0, strict=True)
    w_heading = number_at_least(w_heading, "argument w_heading", 0.0, strict=True)
    if w_heading >= math.pi:
        raise ValueError(f"argument w_heading: expected < π, got {w_heading!r}")

    def f(x: np.ndarray, u: np.ndarray, w: np.ndarray) -> np.ndarray:
        lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1], w.shape[:-1])
        x = np.broadcast_to(x, (*lead, 3))
        r, _ = _heading(x[..., 2])
        out = np.empty((*lead, 3))
        out[..., :2] = x[..., :2] + tau * u[..., :1] * r + w[..., :2]
        out[..., 2] = x[..., 2] + tau * u[..., 1] + w[..., 2]
        return out

    def h(x: np.ndarray) -> np.ndarray:
        r, _ = _heading(x[..., 2])
        return x[..., :2] + ell * r

    U = Polytope.box([-s_max, -omega_max], [s_max, omega_max])
    W = Polytope.box([-w_pos, -w_pos, -w_heading], [w_pos, w_pos, w_heading])
    return Unicycle(f=f, h=h, U=U, W=W, n_x=3, n_u=2, n_w=3, n_y=2, sampling_period=tau,
                    lookahead=ell)


def _check_unicycle(concrete: Any, who: str) -> Unicycle:
    if not isinstance(concrete, Unicycle):
        raise ValueError(f"{who}: expects the system built by hierstl.examples.unicycle(), got "
                         f"{type(concrete).__name__}")
    return concrete


def unicycle_interface(concrete: ConcreteSystem, gain: float = UNI_GAIN) -> ControlInterface:
    """The look-ahead inversion u_v(v, x, z) with error gain k = ``gain`` (module docstring).

    Outside the set where it is defined (abs(b) > ℓ: the target is out of reach in one step, which
    the certificate excludes on the ε-set) b is clipped to ±ℓ (a quarter turn); the inputs may
    then leave U, which the simulation reports.

    Parameters
    ----------
    concrete : Unicycle
        Σ (supplies τ and ℓ).
    gain : float
        k.

    Returns
    -------
    ControlInterface

    Raises
    ------
    ValueError
        If ``concrete`` is not a unicycle or ``gain`` is not a positive number.
    """
    pr = _check_unicycle(concrete, "unicycle_interface")
    k = number_at_least(gain, "argument gain", 0.0, strict=True)
    if k >= 2:
        raise ValueError(f"argument gain: expected 0 < k < 2 (|1 − k| < 1), got {gain!r}")
    tau, ell = pr.tau, pr.lookahead

    def fn(v: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        r, n = _heading(x[..., 2])
        y = x[..., :2] + ell * r
        delta = tau * v - k * (y - z)
        a = np.sum(delta * r, axis=-1)
        b = np.clip(np.sum(delta * n, axis=-1), -ell, ell)
        omega = np.arcsin(b / ell) / tau
        s = (a + ell - np.sqrt(ell * ell - b * b)) / tau
        return np.stack((s, omega), axis=-1)

    return ControlInterface(fn, n_v=2, n_x=3, n_z=2, n_u=2,
                            name=f"unicycle look-ahead inversion (k = {k:g})")


@dataclass(frozen=True, eq=False)
class UnicycleCertificate:
    """Exact suprema over the ε-set, U′ and W (module docstring).

    Parameters
    ----------
    eps : float
        The precision ε certified (or refuted).
    gain : float
        k.
    next_error : float
        sup ‖h(x⁺) − z⁺‖ = abs(1 − k) ε + w̄ + 2ℓ sin(w̄_θ / 2).
    heading_term : float
        2ℓ sin(w̄_θ / 2), the bounded term of the heading disturbance.
    delta : float
        Δ = sup ‖δ‖ = τ·max_{U′}‖v‖ + k ε.
    defined : bool
        Δ ≤ ℓ: the interface is defined on the whole ε-set.
    speed_sup, turn_sup : float
        sup abs(s) = Δ / τ and sup abs(ω) = asin(Δ / ℓ) / τ (nan if not defined).
    s_max, omega_max : float
        The bounds of U.
    relation : bool
        next_error ≤ ε (Def. 3.3 (ii) with u = u_v).
    admissible : bool
        defined and both input suprema within U (Def. 3.1, first bullet).
    min_eps : float
        The smallest ε with next_error ≤ ε for this gain: (w̄ + heading_term) / (1 − abs(1 − k)).
    """

    eps: float
    gain: float
    next_error: float
    heading_term: float
    delta: float
    defined: bool
    speed_sup: float
    turn_sup: float
    s_max: float
    omega_max: float
    relation: bool
    admissible: bool
    min_eps: float

    @property
    def certified(self) -> bool:
        """Both the relation and admissibility hold: Theorem 4.2's hypotheses for this pair."""
        return self.relation and self.admissible

    @property
    def input_margin(self) -> float:
        """min(s_max − sup abs(s), ω_max − sup abs(ω)); ≥ 0 iff admissible (−inf if undefined)."""
        if not self.defined:
            return -math.inf
        return min(self.s_max - self.speed_sup, self.omega_max - self.turn_sup)

    def __str__(self) -> str:
        rel = "holds" if self.relation else "FAILS"
        adm = "admissible" if self.admissible else "NOT admissible"
        inputs = (f"sup|s| = {self.speed_sup:.4g} <= {self.s_max:g}, sup|omega| = "
                  f"{self.turn_sup:.4g} <= {self.omega_max:g}" if self.defined else
                  f"interface undefined on the eps-set (Delta = {self.delta:.4g} > l)")
        return (f"unicycle certificate (exact): eps = {self.eps:.6g}, k = {self.gain:g}: "
                f"sup ||e+|| = {self.next_error:.6g} ({rel}; smallest eps {self.min_eps:.6g}); "
                f"inputs {adm} ({inputs})")

    def _repr_html_(self) -> str:
        return html_title("unicycle certificate (exact)") + html_dataclass_table(self)


def certify_unicycle(concrete: ConcreteSystem, abstract: Any, eps: float,
                     gain: float = UNI_GAIN) -> UnicycleCertificate:
    """The exact certificate of the module docstring for Σ = :func:`unicycle`, Σ′ a single
    integrator z⁺ = z + τ v with a polytope U′, the interface :func:`unicycle_interface`.

    Parameters
    ----------
    concrete : Unicycle
        Σ.
    abstract : AbstractSystem
        Σ′ (a single integrator with a polytope U′).
    eps : float
        ε > 0.
    gain : float
        k.

    Returns
    -------
    UnicycleCertificate

    Raises
    ------
    TypeError
        If ``eps`` is not a number.
    ValueError
        If the pair is not of this form or an argument is bad.
    """
    pr = _check_unicycle(concrete, "certify_unicycle")
    eps = positive_precision(eps)
    k = number_at_least(gain, "argument gain", 0.0, strict=True)
    if k >= 2:
        raise ValueError(f"argument gain: expected 0 < k < 2, got {gain!r}")
    ab = getattr(abstract, "affine", None)
    if (ab is None or abstract.n_z != 2 or not np.allclose(ab.A, np.eye(2))
            or not np.allclose(ab.B, pr.tau * np.eye(2)) or np.any(ab.c != 0)
            or not np.allclose(ab.C, np.eye(2))):
        raise ValueError("certify_unicycle: the abstract system must be the single integrator "
                         "z+ = z + tau v, q = z with the unicycle's tau (single_integrator)")
    if not isinstance(abstract.V, Polytope):
        raise ValueError("certify_unicycle: U' must be a Polytope")
    tau, ell = pr.tau, pr.lookahead
    lo_w, hi_w = concrete.W.bounds()
    w_bar = float(np.hypot(max(-lo_w[0], hi_w[0]), max(-lo_w[1], hi_w[1])))
    w_th = float(max(-lo_w[2], hi_w[2]))
    heading = 2.0 * ell * math.sin(w_th / 2.0)
    v_bar = float(np.max(np.linalg.norm(np.asarray(abstract.V.vertices()), axis=1)))
    nxt = abs(1.0 - k) * eps + w_bar + heading
    delta = tau * v_bar + k * eps
    defined = delta <= ell
    lo_u, hi_u = concrete.U.bounds()
    s_max = float(min(-lo_u[0], hi_u[0]))
    om_max = float(min(-lo_u[1], hi_u[1]))
    speed = delta / tau if defined else math.nan
    turn = math.asin(delta / ell) / tau if defined else math.nan
    admissible = bool(defined and speed <= s_max and turn <= om_max)
    return UnicycleCertificate(
        eps=eps, gain=k, next_error=nxt, heading_term=heading, delta=delta, defined=defined,
        speed_sup=speed, turn_sup=turn, s_max=s_max, omega_max=om_max,
        relation=bool(nxt <= eps * (1 + 1e-12)), admissible=admissible,
        min_eps=(w_bar + heading) / (1.0 - abs(1.0 - k)),
    )


@dataclass(frozen=True, eq=False)
class UnicycleScenario(ScenarioWithInitialState):
    """The Section V task on the unicycle.

    Parameters
    ----------
    scenario : hierstl.examples.Scenario
        Σ (unicycle), Σ′ (single integrator), the interface, ε (the smallest certified ε rounded
        up to 0.01), the Section V formula and regions, z₀ = (2, 2), the Section V choice rule.
    certificate : UnicycleCertificate
        At the scenario's ε.
    x0 : (3,) array
        (z₀ − ℓ r(θ₀), θ₀) with θ₀ = 0: h(x₀) = z₀.
    """

    certificate: UnicycleCertificate


def unicycle_scenario(speed: float = UNI_SPEED, gain: float = UNI_GAIN) -> UnicycleScenario:
    """The unicycle with the Section V workspace and task (module docstring).

    Parameters
    ----------
    speed : float
        Cruise speed of the abstract choice rule.
    gain : float
        k of the interface.

    Returns
    -------
    UnicycleScenario
    """
    from hierstl.examples.section5 import on_section5_task

    concrete = unicycle()
    abstract = single_integrator(2, UNI_TAU, speed)
    interface = unicycle_interface(concrete, gain)
    smallest = certify_unicycle(concrete, abstract, 1.0, gain).min_eps
    eps = math.ceil(smallest * 100.0) / 100.0
    cert = certify_unicycle(concrete, abstract, eps, gain)
    if not cert.certified:
        raise ValueError(f"unicycle_scenario: not certified with these parameters: {cert}")
    scenario = on_section5_task(
        "unicycle", concrete, abstract, interface, eps,
        f"ours: unicycle (τ = {UNI_TAU} s, look-ahead ℓ = {UNI_LOOKAHEAD}, |s| <= "
        f"{UNI_S_MAX}, |ω| <= {UNI_OMEGA_MAX}, |w_p| <= {UNI_W_POS}, |w_θ| <= "
        f"{UNI_W_HEADING}), single-integrator abstraction with U' = [-{speed:g}, "
        f"{speed:g}]^2, look-ahead inversion with k = {gain:g}, certified eps = {eps:g}",
    )
    x0 = np.array([scenario.z0[0] - UNI_LOOKAHEAD, scenario.z0[1], 0.0])
    return UnicycleScenario(scenario=scenario, x0=x0, certificate=cert)
