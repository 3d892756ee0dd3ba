"""A double integrator (position and velocity) abstracted by a single integrator (ours).

Concrete system Σ (d axes, n_x = 2d; the book uses d = 2, the complexity study d = 1, 2, 3)::

    x = (p, ṗ) ∈ R^{2d},  x⁺ = A x + B u + w,  y = p,
    A = [[I, τI], [0, I]],  B = [[τ²/2 I], [τ I]]   (exact zero-order-hold discretization),
    u ∈ U = [−a_max, a_max]^d (acceleration),  w ∈ W = [−w_p, w_p]^d × [−w_v, w_v]^d.

Abstract system Σ′: the single integrator z⁺ = z + τ v, q = z, v ∈ U′ = [−s, s]^d (velocity).

Interface (an :class:`~hierstl.interface.AffineInterface` with Q = 0)::

    u = R v − K (x − P z),  P = [[I], [0]]  (z is embedded as a position at rest),

so the tracking error e = x − P z = (p − z, ṗ) obeys
``e⁺ = (A − B K) e + (B R − τ P) v + w`` and y − q = [I 0] e. The abstract input v enters the
error like a disturbance (B R = τ P has no solution: the abstraction commands velocities the
double integrator can only reach through its acceleration).

Relation. The paper's Definition 3.3 quantifies over the output ε-set {‖p − z‖ ≤ ε}, which
leaves the velocity ṗ free; no bounded input keeps the error from an arbitrary velocity, so the
literal relation fails for this pair (the checker of :mod:`hierstl.relation` says so, with a
witness, and :mod:`hierstl.design` refuses it because C A does not vanish on ker C). What holds,
and what :func:`certify_tracking` certifies exactly, is the relation on the *reachable error
set*: for every initial error e₀ in a box S₀ (default e₀ = 0: x₀ = (z₀, 0), at rest on the
abstract state), every abstract input sequence in U′ and every disturbance sequence in W,

    e_k ∈ A_K^k S₀ ⊕ ⊕_{i<k} A_K^i D,  D = (B R − τ P) U′ ⊕ W,

so for every output direction c, ``c·e_k ≤ max_j h_{S₀}((A_K^j)ᵀc) + Σ_{i≥0} h_D((A_K^i)ᵀc)``
(support functions of polytopes = maxima over vertices; the series is summed to N terms plus a
geometric tail bound). This bounds ‖y_k − q_k‖ ≤ ε (per axis exactly; the Euclidean norm
``sqrt(Σ_i ε_i²)`` is exact because the error set is a product over the axes for a decoupled
design, and a sound bound otherwise) and u_k ∈ U for all k — the two facts Theorem 4.2 uses.
Hence the guarantee of Theorem 4.2 holds from (x₀, z₀) with x₀ − P z₀ ∈ S₀.

Design (:func:`design_tracking_interface`): K from per-axis discrete LQR over a grid of weights,
R = r·I over a grid, keeping the pair with the smallest certified ε among the admissible ones
(the certificate is then recomputed on the full system).

Task: the Section V workspace and formula of :func:`hierstl.examples.section5` (reused), with the
certified ε in place of the paper's 0.6.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import solve_discrete_are

from hierstl._html import html_dataclass_table, html_title
from hierstl._validation import number_at_least
from hierstl.interface import AffineInterface
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem, ConcreteSystem

from .scenario import ScenarioWithInitialState

__all__ = [
    "AxisDesign",
    "DoubleIntegratorScenario",
    "TrackingCertificate",
    "TrackingDesign",
    "certify_tracking",
    "design_tracking_interface",
    "double_integrator",
    "double_integrator_scenario",
    "screen_axis_designs",
    "single_integrator",
]


# ----------------------------------------------------------------------------------------------
# systems
# ----------------------------------------------------------------------------------------------
def _dims(d: Any) -> int:
    if not (isinstance(d, (int, np.integer)) and 1 <= int(d) <= 6):
        raise ValueError(f"argument dims: expected an int in 1…6 (number of axes), got {d!r}")
    return int(d)


def double_integrator(
    dims: int = 2, tau: float = 0.5, a_max: float = 4.0, w_pos: float = 0.01,
    w_vel: float = 0.02,
) -> ConcreteSystem:
    """Σ: the exact ZOH discretization of p̈ = u in ``dims`` axes, plus a box disturbance.

    Parameters
    ----------
    dims : int
        Number of axes d (n_x = 2d, n_u = n_y = d).
    tau : float
        Sampling period τ (s); the book uses 0.5 s, the same grid as Section V.
    a_max : float
        U = [−a_max, a_max]^d.
    w_pos, w_vel : float
        W = [−w_pos, w_pos]^d × [−w_vel, w_vel]^d (additive on position and velocity).

    Returns
    -------
    ConcreteSystem
    """
    d = _dims(dims)
    tau = number_at_least(tau, "argument tau", 0.0, strict=True)
    a_max = number_at_least(a_max, "argument a_max", 0.0, strict=True)
    w_pos = number_at_least(w_pos, "argument w_pos", 0.0, strict=True)
    w_vel = number_at_least(w_vel, "argument w_vel", 0.0, strict=True)
    I, Z = np.eye(d), np.zeros((d, d))
    A = np.block([[I, tau * I], [Z, I]])
    B = np.vstack([0.5 * tau**2 * I, tau * I])
    C = np.hstack([I, Z])
    dyn = AffineDynamics(A, B, C=C)
    U = Polytope.box(-a_max * np.ones(d), a_max * np.ones(d))
    wb = np.concatenate([w_pos * np.ones(d), w_vel * np.ones(d)])
    return ConcreteSystem.from_affine(dyn, U, Polytope.box(-wb, wb), tau)


def single_integrator(dims: int = 2, tau: float = 0.5, speed: float = 1.0) -> AbstractSystem:
    """Σ′: z⁺ = z + τ v, q = z, v ∈ U′ = [−speed, speed]^d.

    Parameters
    ----------
    dims : int
        Number of axes d.
    tau : float
        Sampling period τ (s).
    speed : float
        Half-width of U′.

    Returns
    -------
    AbstractSystem

    Raises
    ------
    ValueError
        If a parameter is not a positive number.
    """
    d = _dims(dims)
    tau = number_at_least(tau, "argument tau", 0.0, strict=True)
    speed = number_at_least(speed, "argument speed", 0.0, strict=True)
    dyn = AffineDynamics(np.eye(d), tau * np.eye(d))
    return AbstractSystem.from_affine(dyn, Polytope.box(-speed * np.ones(d),
                                                        speed * np.ones(d)), tau)


# ----------------------------------------------------------------------------------------------
# certificate
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class TrackingCertificate:
    """Exact bounds of the tracking error and the input over all closed-loop runs.

    Parameters
    ----------
    eps : float
        Certified bound of sup_k ‖y_k − q_k‖ (Euclidean) over every abstract input sequence in
        U′, disturbance sequence in W and initial error in S₀.
    eps_per_output : (n_y,) array
        Certified bound of sup_k abs(y_{k,i} − q_{k,i}) per output component (exact up to the tail).
    worst_facet_values : (m,) array
        Worst-case a_j·u over the same runs, per facet a_j·u ≤ b_j of U.
    facet_offsets : (m,) array
        b_j.
    admissible : bool
        All worst-case facet values ≤ b_j (then u_k ∈ U for every k).
    spectral_radius : float
        Of A − B K (< 1 required).
    n_terms : int
        Terms of the series summed explicitly.
    tail_bound : float
        Sound bound on the neglected tail (already added to eps and to the facet values).
    initial_error : (n_x,) array
        Half-widths of the initial error box S₀ = {abs(e₀) ≤ initial_error} (0: at rest on z₀).
    product_exact : bool
        Whether the Euclidean eps is exact (the error set is a product over output axes).
    """

    eps: float
    eps_per_output: np.ndarray
    worst_facet_values: np.ndarray
    facet_offsets: np.ndarray
    admissible: bool
    spectral_radius: float
    n_terms: int
    tail_bound: float
    initial_error: np.ndarray
    product_exact: bool

    @property
    def input_margin(self) -> float:
        """min_j (b_j − worst a_j·u); ≥ 0 iff admissible."""
        return float(np.min(self.facet_offsets - self.worst_facet_values))

    def __str__(self) -> str:
        kind = "exact" if self.product_exact else "sound upper bound"
        return (
            f"tracking certificate: sup_k ||y_k - q_k|| <= {self.eps:.6g} ({kind}; per output "
            f"{np.array2string(self.eps_per_output, precision=4)}), inputs "
            f"{'admissible' if self.admissible else 'NOT admissible'} (margin "
            f"{self.input_margin:.4g}), rho(A-BK) = {self.spectral_radius:.4g}, "
            f"{self.n_terms} terms + tail {self.tail_bound:.2e}"
        )

    def _repr_html_(self) -> str:
        return html_title("tracking certificate") + html_dataclass_table(self)


def _vertices(S: Any, what: str) -> np.ndarray:
    if not isinstance(S, Polytope):
        raise ValueError(f"{what} must be a Polytope (vertices are needed), got "
                         f"{type(S).__name__}")
    return np.asarray(S.vertices(), dtype=float)


def certify_tracking(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: AffineInterface,
    initial_error: Any = 0.0,
    n_terms: int = 200,
) -> TrackingCertificate:
    """Certify sup_k ‖y_k − q_k‖ and u_k ∈ U over all runs (module docstring).

    Parameters
    ----------
    concrete, abstract
        Affine Σ (``E`` any, ``c`` any, no nonlinearity) and affine Σ′ with polytope U′.
    interface
        ``AffineInterface`` with Q = 0 satisfying the matching conditions A P = P F (and
        C P = H), so that the error e = x − P z has autonomous dynamics.
    initial_error
        Scalar or (n_x,) half-widths of the initial error box S₀ (default 0).
    n_terms
        Terms N of the series summed explicitly (the rest is bounded).

    Raises
    ------
    ValueError
        Missing affine structure, nonzero Q, unmatched P, unstable A − B K, non-polytopic sets.

    Returns
    -------
    TrackingCertificate
    """
    con, ab = _check_tracking_inputs(concrete, abstract, interface, n_terms)
    A, B, E, c, C = con.A, con.B, con.E, con.c, con.C
    P, R, K, G, c2 = interface.P, interface.R, interface.K, ab.B, ab.c
    n = A.shape[0]
    e0 = np.broadcast_to(np.asarray(initial_error, dtype=float), (n,)).copy()
    if np.any(~np.isfinite(e0)) or np.any(e0 < 0):
        raise ValueError("certify_tracking: initial_error must be finite half-widths >= 0")
    AK = A - B @ K
    rho = _schur_radius(AK)
    Vv = _vertices(abstract.V, "U' (abstract.V)")
    Vw = _vertices(concrete.W, "W (concrete.W)")
    Dv = Vv @ (B @ R - P @ G).T
    Dw = Vw @ E.T
    D = (Dv[:, None, :] + Dw[None, :, :]).reshape(-1, n) + (c - P @ c2)
    d_max = float(np.max(np.linalg.norm(D, axis=1)))
    N = n_terms
    pows, norms, tail_sum = _error_powers(AK, N)

    def sup_linear(dirs: np.ndarray) -> np.ndarray:
        """max over the reachable error union of dirs·e, for each row of dirs (m, n)."""
        rows = np.einsum("ikn,mk->imn", pows[:N], dirs)  # (A^i)ᵀ c  → (N, m, n)
        hD = np.max(rows @ D.T, axis=-1)  # (N, m)
        series = np.maximum(hD, 0.0).sum(axis=0)
        h0 = np.abs(rows) @ e0  # support of the box S₀, per i
        init = np.max(h0, axis=0)
        if np.any(e0 > 0):  # the initial term decays; bound its tail by the first N terms
            init = np.maximum(init, np.linalg.norm(dirs, axis=1) * np.linalg.norm(e0)
                              * norms[N:].max())
        return series + init + np.linalg.norm(dirs, axis=1) * d_max * tail_sum

    ny = C.shape[0]
    out_dirs = np.vstack([C, -C])
    s = sup_linear(out_dirs)
    eps_i = np.maximum(s[:ny], s[ny:])
    eps = float(np.sqrt(np.sum(eps_i**2)))
    # u = R v − K e; facets a·u ≤ b of U
    if not isinstance(concrete.U, Polytope):
        raise ValueError("certify_tracking: U must be a Polytope")
    HU, hU = np.asarray(concrete.U.A), np.asarray(concrete.U.b)
    hv = np.max((HU @ R) @ Vv.T, axis=1)
    he = sup_linear(-(HU @ K))
    worst = hv + he
    # product structure: every output axis couples to its own block only
    product = _is_product(AK, B @ R - P @ G, E, C)
    return TrackingCertificate(
        eps=eps, eps_per_output=eps_i, worst_facet_values=worst, facet_offsets=hU,
        admissible=bool(np.all(worst <= hU)), spectral_radius=rho, n_terms=N,
        tail_bound=d_max * tail_sum, initial_error=e0, product_exact=product,
    )


def _check_tracking_inputs(concrete: ConcreteSystem, abstract: AbstractSystem, interface: Any,
                           n_terms: Any) -> tuple[AffineDynamics, AffineDynamics]:
    """The structure :func:`certify_tracking` needs: affine Σ and Σ′ without nonlinearity, an
    affine interface with Q = 0 and the matching conditions, enough terms; the two affine
    records."""
    con, ab = concrete.affine, abstract.affine
    if con is None or ab is None:
        raise ValueError("certify_tracking: concrete and abstract must be affine (from_affine)")
    if con.nonlinearity is not None:
        raise ValueError("certify_tracking: the concrete system has a nonlinearity; this "
                         "certificate covers linear systems only")
    if not isinstance(interface, AffineInterface):
        raise ValueError("certify_tracking: interface must be an AffineInterface")
    A, C, P = con.A, con.C, interface.P
    if np.any(interface.Q != 0):
        raise ValueError("certify_tracking: interface Q must be 0 (u would grow with z)")
    if not np.allclose(A @ P, P @ ab.A, atol=1e-12):
        raise ValueError("certify_tracking: A P != P F — the error e = x − P z would depend "
                         "on z (choose P with A P = P F)")
    if not np.allclose(C @ P, ab.C, atol=1e-12):
        raise ValueError("certify_tracking: C P != H — the output error is not C e")
    if not (isinstance(n_terms, int) and n_terms >= 10):
        raise ValueError(f"certify_tracking: n_terms must be an int >= 10, got {n_terms!r}")
    return con, ab


def _schur_radius(AK: np.ndarray) -> float:
    """The spectral radius of ``A − B K``, refused unless < 1."""
    rho = float(np.max(np.abs(np.linalg.eigvals(AK))))
    if rho >= 1:
        raise ValueError(f"certify_tracking: A − B K is not Schur stable (spectral radius "
                         f"{rho:.4g})")
    return rho


def _error_powers(AK: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray, float]:
    """``A_K^i`` for i < 2N, their spectral norms and a bound ``≥ Σ_{i≥N} ‖A_K^i‖``."""
    n = AK.shape[0]
    # powers A_K^i, i < 2N
    pows = np.empty((2 * N, n, n))
    M = np.eye(n)
    for i in range(2 * N):
        pows[i] = M
        M = AK @ M
    norms = np.linalg.norm(pows, ord=2, axis=(1, 2))
    if norms[N] >= 1:
        raise ValueError(f"certify_tracking: ||A_K^N|| = {norms[N]:.3g} >= 1 with N = {N}; "
                         "increase n_terms")
    return pows, norms, float(norms[N:].sum() / (1.0 - norms[N]))  # ≥ Σ_{i≥N} ||A_K^i||


def _is_product(AK: np.ndarray, G: np.ndarray, E: np.ndarray, C: np.ndarray) -> bool:
    """Whether the error coordinates split into blocks, one per output, that do not interact
    (then the reachable error set is a product and the Euclidean bound is attained)."""
    n = AK.shape[0]
    link = (np.abs(AK) > 0) | (np.abs(AK.T) > 0)
    adj = link.copy()
    for M in (G, E):
        shared = (np.abs(M) > 0).astype(int)
        adj |= (shared @ shared.T) > 0  # coordinates driven by a common input
    # connected components
    comp = -np.ones(n, dtype=int)
    for s in range(n):
        if comp[s] >= 0:
            continue
        stack, comp[s] = [s], s
        while stack:
            i = stack.pop()
            for j in np.flatnonzero(adj[i]):
                if comp[j] < 0:
                    comp[j] = s
                    stack.append(int(j))
    owners = [set(comp[np.flatnonzero(np.abs(row) > 0)]) for row in C]
    if any(len(o) != 1 for o in owners):
        return False
    flat = [next(iter(o)) for o in owners]
    return len(set(flat)) == len(flat)


# ----------------------------------------------------------------------------------------------
# design
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class TrackingDesign:
    """The designed interface and its certificate.

    Parameters
    ----------
    interface : AffineInterface
        The designed u_v.
    certificate : TrackingCertificate
        Its certificate on the full system.
    lqr_weights : tuple of float
        The per-axis LQR weights of the winner.
    feedforward : float
        ``r`` of ``R = r·I``.
    candidates : int
        Number of admissible candidates compared.
    """

    interface: AffineInterface
    certificate: TrackingCertificate
    lqr_weights: tuple[float, float]
    feedforward: float
    candidates: int


def _axis_lqr(A1: np.ndarray, B1: np.ndarray, qp: float, qv: float) -> np.ndarray:
    X = solve_discrete_are(A1, B1, np.diag([qp, qv]), np.array([[1.0]]))
    return np.linalg.solve(1.0 + B1.T @ X @ B1, B1.T @ X @ A1)[0]


@dataclass(frozen=True)
class AxisDesign:
    """The best one-axis tracking design of a grid screen (:func:`screen_axis_designs`).

    Parameters
    ----------
    eps : float
        Its certified ε on the one-axis pair.
    k : tuple of float
        The feedback gain ``(k_p, k_v)`` of the axis (LQR with weights ``(q_p, q_v)``, R = 1).
    r : float
        The feedforward gain.
    weights : tuple of float
        The LQR weights ``(q_p, q_v)`` that gave ``k``.
    candidates : int
        How many candidates the screen certified.
    """

    eps: float
    k: tuple[float, float]
    r: float
    weights: tuple[float, float]
    candidates: int


def screen_axis_designs(
    concrete: ConcreteSystem, abstract: AbstractSystem, weights: tuple[float, ...],
    feedforward: tuple[float, ...],
) -> AxisDesign | None:
    """The admissible one-axis design with the smallest certified ε, over a grid.

    For every pair of LQR weights ``(q_p, q_v)`` (the LQR of the axis's own ``A``, ``B``, with
    R = 1) and every feedforward gain ``r``, the interface ``u = r v − k (x − (z, 0))`` is
    certified on the one-axis pair (:func:`certify_tracking`). Per-axis screening is how both
    :func:`design_tracking_interface` and the stlpy solver's design choose K and R.

    Parameters
    ----------
    concrete : ConcreteSystem
        One axis of the double integrator (2 states, 1 input; affine).
    abstract : AbstractSystem
        One axis of the single integrator.
    weights : tuple of float
        LQR weight candidates (each of q_p and q_v ranges over them).
    feedforward : tuple of float
        Feedforward candidates ``r``.

    Returns
    -------
    AxisDesign or None
        The best admissible candidate (ties: the first in grid order), or ``None``.
    """
    if concrete.affine is None:
        raise ValueError("screen_axis_designs: concrete must be affine (from_affine)")
    A1, B1 = concrete.affine.A, concrete.affine.B
    best = None
    for qp, qv in itertools.product(weights, weights):
        k = _axis_lqr(A1, B1, qp, qv)
        for r in feedforward:
            itf = AffineInterface(np.array([[r]]), np.zeros((1, 1)), k[None, :],
                                  np.array([[1.0], [0.0]]))
            cert = certify_tracking(concrete, abstract, itf, n_terms=60)
            if cert.admissible and (best is None or cert.eps < best[0]):
                best = (cert.eps, (float(k[0]), float(k[1])), float(r), (qp, qv))
    count = len(weights) ** 2 * len(feedforward)
    return None if best is None else AxisDesign(*best, count)


def design_tracking_interface(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    *,
    weights: tuple[float, ...] = (0.1, 1.0, 10.0, 100.0),
    feedforward: tuple[float, ...] = tuple(np.linspace(0.0, 4.0, 17)),
    initial_error: Any = 0.0,
) -> TrackingDesign:
    """K (per-axis LQR) and R = r·I minimizing the certified ε among admissible designs.

    The search is per axis on the 2-state error system (cheap); the winner is re-certified on
    the full system with :func:`certify_tracking`. Raises ``ValueError`` if no candidate is
    admissible (then reduce U′ or the disturbance).

    Parameters
    ----------
    concrete : ConcreteSystem
        The double integrator.
    abstract : AbstractSystem
        The single integrator.
    weights : tuple of float
        LQR weight candidates.
    feedforward : tuple of float
        Feedforward candidates ``r``.
    initial_error : float or array
        Half-widths of the initial error box.

    Returns
    -------
    TrackingDesign

    Raises
    ------
    ValueError
        If no candidate is admissible.
    """
    con = concrete.affine
    d = concrete.n_u
    if con is None or concrete.n_x != 2 * d or abstract.n_z != d:
        raise ValueError("design_tracking_interface: expects double_integrator(d) and "
                         "single_integrator(d)")
    tau = float(concrete.sampling_period)
    I, Z = np.eye(d), np.zeros((d, d))
    P = np.vstack([I, Z])
    # per-axis screening with the 1-axis systems (same τ, same bounds on that axis)
    lo_u, hi_u = concrete.U.bounds()
    lo_w, hi_w = concrete.W.bounds()
    lo_v, hi_v = abstract.V.bounds()
    c1 = double_integrator(1, tau, float(hi_u[0]), float(hi_w[0]), float(hi_w[d]))
    a1 = single_integrator(1, tau, float(hi_v[0]))
    best = screen_axis_designs(c1, a1, tuple(weights), tuple(feedforward))
    if best is None:
        raise ValueError("design_tracking_interface: no admissible design in the grid; reduce "
                         "U' (speed) or W, or enlarge U")
    K = np.kron(np.asarray(best.k)[None, :], I)
    itf = AffineInterface(best.r * I, np.zeros((d, d)), K, P, name="double-integrator tracking")
    cert = certify_tracking(concrete, abstract, itf, initial_error=initial_error)
    return TrackingDesign(itf, cert, best.weights, best.r, best.candidates)


# ----------------------------------------------------------------------------------------------
# the Section V-like task on the double integrator
# ----------------------------------------------------------------------------------------------
#: Our choices for the book's double integrator (documented, fixed).
DI_TAU = 0.5
DI_A_MAX = 4.0
DI_W_POS = 0.01
DI_W_VEL = 0.02
DI_SPEED = 1.0


@dataclass(frozen=True, eq=False)
class DoubleIntegratorScenario(ScenarioWithInitialState):
    """The Section V task on the 4-D double integrator (see the module docstring).

    Parameters
    ----------
    scenario : hierstl.examples.Scenario
        Σ (double integrator), Σ′ (single integrator), the designed interface, ε (the certified
        bound rounded up to 0.01), the Section V formula and regions, z₀ = (2, 2) and the
        Section V choice rule. ``scenario.run(..., x0=x0)`` runs Algorithm 2.
    design : TrackingDesign
        The interface design and its certificate.
    x0 : (4,) array
        x₀ = (z₀, 0): at rest on the abstract initial state (e₀ = 0 ∈ S₀).
    """

    design: TrackingDesign


def double_integrator_scenario(speed: float = DI_SPEED) -> DoubleIntegratorScenario:
    """The double integrator with the Section V workspace and task (module docstring).

    Parameters
    ----------
    speed : float
        Half-width of U′ (the abstract speed bound).

    Returns
    -------
    DoubleIntegratorScenario
    """
    from hierstl.examples.section5 import on_section5_task

    concrete = double_integrator(2, DI_TAU, DI_A_MAX, DI_W_POS, DI_W_VEL)
    abstract = single_integrator(2, DI_TAU, speed)
    design = design_tracking_interface(concrete, abstract)
    if not design.certificate.admissible:  # pragma: no cover - design only returns admissible
        raise RuntimeError("double_integrator_scenario: design not admissible")
    eps = math.ceil(design.certificate.eps * 100.0) / 100.0
    scenario = on_section5_task(
        "double_integrator", concrete, abstract, design.interface, eps,
        "ours: 4-D double integrator (τ = 0.5 s, |u_i| <= 4, |w_p| <= 0.01, |w_v| <= 0.02),"
        f" single-integrator abstraction with U' = [-{speed:g}, {speed:g}]^2, LQR + "
        f"feed-forward interface, certified eps = {design.certificate.eps:.4f}",
    )
    x0 = np.concatenate([scenario.z0, np.zeros(2)])
    return DoubleIntegratorScenario(scenario=scenario, x0=x0, design=design)
