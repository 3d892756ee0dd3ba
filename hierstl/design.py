"""Interface design for affine pairs (an SDP per call), and bounds for a fixed interface.

Setting. Σ: ``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x``; Σ′: ``z⁺ = F z + G v + c′``,
``q = H z``; interface ``u = R v − K (x − P z)`` with the matching conditions
``A P = P F``, ``B R = P G``, ``C P = H`` (checked; ``Q = 0`` because admissibility must hold for
every ``z`` and ``Q z`` would be unbounded). Then ``e = x − P z`` obeys
``e⁺ = (A − B K) e + d`` with ``d = E w + p(x) + (c − P c′)`` and ``y − q = C e``.

Design (one convex problem per call, cvxpy + Clarabel). The output ε-ball ``{‖C e‖ ≤ ε}`` leaves
``e`` free in ``ker C`` (an abstraction of lower state dimension always has such directions);
design is possible only if ``C A`` vanishes on ``ker C`` (checked), and then ``K N = 0`` for a
basis ``N`` of ``ker C`` is imposed, so that neither the next output error nor ``u`` sees them:

* robust invariance of the ε-set ``{‖C e‖ ≤ ε}``, sufficient form
  ``ε ‖C (A − B K) C⁺‖₂ + d̄ ≤ ε`` with ``d̄ = sup ‖C d‖`` (an LMI in ``K``: spectral norm);
* admissibility over the ε-set and ``U′ = c_v + s·(unit box or ball)``: for a polytope ``U``,
  ``a_i·R c_v + s·h_unit(Rᵀ a_i) + ε ‖(K C⁺)ᵀ a_i‖ ≤ b_i`` (exact support functions); for a ball
  ``U`` the triangle inequality (sound);
* :class:`DesignProblem` maximizes ``s`` for a given ε (ε is a ``cp.Parameter``: trade-off curves
  re-solve one compiled problem); :func:`design_min_epsilon` minimizes ε (jointly convex after
  the substitution ``K̃ = ε K``).

The simulation function is ``V(x, z) = ‖C (x − P z)‖ = ‖x − P z‖_{CᵀC}`` with ``α̲ = ᾱ = id``,
``γ = 1 − ‖C(A − BK)C⁺‖``, ``σ`` = identity on the lumped disturbance. A weighted
``‖x − P z‖_M`` cannot do better through inequality (7) of Theorem 3.1: with ``κ`` the condition
number of ``M^{1/2}`` and ``ρ`` the contraction rate in that norm, ``κ ρ ≥ ‖A − BK‖``.
The checker of :mod:`hierstl.relation` then certifies each design exactly. The paper-claim
reports of Example 4.1 and Section V built on these designs are in
:mod:`hierstl.examples.paper_claims`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from hierstl._docstrings import docstring_entries
from hierstl._html import html_table, html_title
from hierstl._validation import as_matrix, as_vector, positive_precision
from hierstl.errors import NotStabilizableError
from hierstl.interface import AffineInterface
from hierstl.relation.affine_pair import AffinePair
from hierstl.relation.functions import NormSimulationFunction
from hierstl.relation.readings import check_triple, disturbance_set, resolve_w_bar
from hierstl.relation.supremum import Term, max_linear, max_norm
from hierstl.relation.witness import unit_facets
from hierstl.sets import Ball, Polytope
from hierstl.sets.queries import is_polytope
from hierstl.systems import AbstractSystem, ConcreteSystem

__all__ = [
    "DesignProblem",
    "FixedInterfaceBound",
    "InterfaceDesign",
    "design_interface",
    "design_min_epsilon",
    "lqr_gain",
    "max_input_set",
    "min_epsilon_for_interface",
    "placed_gain",
    "unreachable_unstable_mode",
]

_SOLVER = cp.CLARABEL


# ----------------------------------------------------------------------------------------------
# matching conditions and the error dynamics
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _ErrorModel:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    Cp: np.ndarray
    P: np.ndarray
    R: np.ndarray
    N: np.ndarray  # basis of ker C (K N = 0 is imposed so that u_v ignores the free directions)
    dbar: float
    dbar_method: str


def _error_model(
    concrete: ConcreteSystem, abstract: AbstractSystem, R: Any, P: Any, disturbance: str,
    w_bar: Any,
) -> _ErrorModel:
    if not isinstance(concrete, ConcreteSystem) or concrete.affine is None:
        raise ValueError("argument concrete: design needs Σ built with ConcreteSystem.from_affine")
    if not isinstance(abstract, AbstractSystem) or abstract.affine is None:
        raise ValueError("argument abstract: design needs Σ′ built with AbstractSystem.from_affine")
    con, ab = concrete.affine, abstract.affine
    nx, nz = con.n_x, ab.n_x
    if con.n_y != ab.n_y:
        raise ValueError(f"arguments concrete/abstract: output dimensions differ ({con.n_y} vs "
                         f"{ab.n_y})")
    if P is None:
        if nx != nz:
            raise ValueError(f"argument P: required when n_x = {nx} ≠ n_z = {nz}")
        P = np.eye(nx)
    P = as_matrix(P, "argument P", rows=nx, cols=nz)
    if R is None:
        R = np.linalg.lstsq(con.B, P @ ab.B, rcond=None)[0]
    R = as_matrix(R, "argument R", rows=con.n_u, cols=ab.n_u)
    scale = max(1.0, float(np.linalg.norm(con.A)), float(np.linalg.norm(con.B)))
    for label, lhs, rhs in (
        ("A P = P F", con.A @ P, P @ ab.A),
        ("B R = P G", con.B @ R, P @ ab.B),
        ("C P = H", con.C @ P, ab.C),
    ):
        if np.linalg.norm(lhs - rhs) > 1e-9 * scale:
            raise ValueError(
                f"matching condition {label} fails (residual {np.linalg.norm(lhs - rhs):.3g}); "
                "with Q = 0 the error x − Pz would depend on z or v"
            )
    C = con.C
    _, sv, vt = np.linalg.svd(C)
    rank = int(np.sum(sv > 1e-10 * max(1.0, sv[0] if sv.size else 1.0)))
    N = vt[rank:].T  # basis of ker C: directions of e = x − Pz the output ε-ball leaves free
    if N.shape[1] and np.linalg.norm(C @ con.A @ N) > 1e-9 * scale:
        raise ValueError(
            "argument concrete: the output ε-ball of Def. 3.3 leaves e = x − Pz unconstrained in "
            "ker C, and C A does not vanish on ker C, so those free directions drive the next "
            "output error: no one-step ε-invariance is possible (an admissible u_v cannot cancel "
            "an unbounded term)"
        )
    wb = resolve_w_bar(concrete, w_bar)
    Ws = disturbance_set(concrete, disturbance, wb)
    terms = [Term("w", C @ con.E, "set", S=Ws),
             Term("c", C, "point", c=con.c - P @ ab.c)]
    if con.nonlinearity_bound is not None:
        terms.append(Term("p", C, "set", S=con.nonlinearity_bound))
    ns = max_norm(terms)
    return _ErrorModel(con.A, con.B, C, np.linalg.pinv(C), P, R, N, ns.upper,
                       ("exact" if ns.exact else "upper bound") + " sup ‖C(Ew + p + c − Pc′)‖")


def _unit_shape_norm(R: np.ndarray, kind: str) -> float:
    """``max ‖R v‖`` over the unit box / ball (exact: vertices / spectral norm)."""
    if kind == "ball":
        return float(np.linalg.norm(R, 2))
    n = R.shape[1]
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * n)).reshape(n, -1).T
    return float(np.max(np.linalg.norm(corners @ R.T, axis=1)))


def _unit_support(R: np.ndarray, a: np.ndarray, kind: str) -> float:
    """``h_unit(Rᵀ a)``: 1-norm (box) or 2-norm (ball)."""
    g = R.T @ a
    return float(np.sum(np.abs(g)) if kind == "box" else np.linalg.norm(g))


def _input_set(center: np.ndarray, s: float, kind: str) -> Any:
    if kind == "ball":
        return Ball(center, s)
    return Polytope.box(center - s, center + s)


def _center(center: Any, n_v: int) -> np.ndarray:
    """The centre ``c_v`` of ``U′`` (default 0), validated: finite, shape ``(n_v,)``."""
    if center is None:
        return np.zeros(n_v)
    return as_vector(center, "argument center", n_v, repeat_scalar=True)


def _check_kind(kind: str) -> str:
    if kind not in ("box", "ball"):
        raise ValueError(f"argument kind: expected 'box' or 'ball', got {kind!r}")
    return kind


def _gain_constraints(m: _ErrorModel, U: Any, center: np.ndarray, gain: cp.Variable,
                      gain_scale: Any = 1.0, s: Any = 0.0, kind: str = "box") -> list:
    """The constraints both SDPs share, with ``εK = gain_scale·gain``: ``K N = 0`` on ``ker C``
    and ``u_v ∈ U`` over the ε-set and ``U′ = c_v + s·(unit box or ball)`` (exact support
    functions for a polytope ``U``, the triangle inequality for a ball)."""
    cons = [gain @ m.N == 0] if m.N.shape[1] else []
    Rc = m.R @ center
    if is_polytope(U):
        for a, b in zip(*unit_facets(U), strict=True):
            cons.append(a @ Rc + s * _unit_support(m.R, a, kind)
                        + gain_scale * cp.norm((gain @ m.Cp).T @ a) <= b)
    else:
        cU = np.asarray(U.center, dtype=float)
        cons.append(float(np.linalg.norm(Rc - cU)) + s * _unit_shape_norm(m.R, kind)
                    + gain_scale * cp.sigma_max(gain @ m.Cp) <= float(U.radius))
    return cons


def _timed_solve(problem: cp.Problem, variable: cp.Variable) -> float | None:
    """Solve ``problem``; the seconds it took, or None if it found no value of ``variable``."""
    t0 = time.perf_counter()
    problem.solve(solver=_SOLVER)
    dt = time.perf_counter() - t0
    solved = problem.status in ("optimal", "optimal_inaccurate") and variable.value is not None
    return dt if solved else None


def _solved(variable: cp.Variable) -> np.ndarray:
    """The value the last solve gave ``variable`` (after :func:`_timed_solve` succeeded)."""
    value = variable.value
    if value is None:
        raise RuntimeError(f"the solver left variable {variable.name()} without a value")
    return np.asarray(value)


# ----------------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class InterfaceDesign:
    """A designed interface ``u = R v − K (x − P z)`` with its ε and ``U′``.

    Parameters
    ----------
    interface : AffineInterface
    eps : float
        The precision ε the design certifies (the output error stays in ``{‖C e‖ ≤ ε}``).
    U_prime : Polytope or Ball
        ``c_v + size·(unit box or ball)``.
    size : float
        Half-width (box) or radius (ball) of ``U′``.
    V : NormSimulationFunction
        ``‖C (x − P z)‖``.
    gamma : float
        ``1 − ‖C (A − B K) C⁺‖`` (the largest γ for which (6) holds with this V, lumped reading).
    dbar : float
        ``sup ‖C d‖`` used for the invariance constraint.
    objective : str
    status : str
    solve_seconds : float
    """

    interface: AffineInterface
    eps: float
    U_prime: Any
    size: float
    V: NormSimulationFunction
    gamma: float
    dbar: float
    objective: str
    status: str
    solve_seconds: float

    @property
    def K(self) -> np.ndarray:
        """The error-feedback gain of the designed interface."""
        return self.interface.K

    def _repr_html_(self) -> str:
        rows = [("ε", self.eps), ("U′ size", self.size), ("U′", type(self.U_prime).__name__),
                ("K", np.array2string(self.K, precision=5)), ("γ", self.gamma),
                ("d̄", self.dbar), ("status", self.status),
                ("solve time (ms, this machine)", self.solve_seconds * 1e3)]
        return (html_title(f"interface design ({self.objective})")
                + html_table(("quantity", "value"), rows))

    def __str__(self) -> str:
        return (
            f"design ({self.objective}): ε = {self.eps:.6g}, U′ size = {self.size:.6g}, "
            f"K = {np.array2string(self.K, precision=5)}, γ = {self.gamma:.6g}, "
            f"d̄ = {self.dbar:.6g} [{self.status}, {self.solve_seconds * 1e3:.1f} ms]"
        )


class DesignProblem:
    """The parametrized SDP "largest ``U′`` at precision ε" for one pair, compiled once.

    Parameters
    ----------
    concrete : ConcreteSystem
        Σ, built ``from_affine``.
    abstract : AbstractSystem
        Σ′, built ``from_affine``.
    kind : {"box", "ball"}
        Shape of ``U′`` (``c_v + s·[−1, 1]^{n_v}`` or ``c_v + s·B``).
    center : array, optional
        ``c_v`` (default 0).
    R, P : arrays, optional
        Interface matrices (defaults: ``P = I``, ``R`` from ``B R = P G``).
    disturbance : {"ball", "W"}
        The disturbance reading.
    w_bar : float, optional
        ``w̄`` (default ``max_{w∈W} ‖w‖``).

    Notes
    -----
    ``solve(ε)`` only changes parameter values, so a trade-off curve over ε re-uses the compiled
    problem (DPP).

    Raises
    ------
    ValueError
        If the pair is not affine, a matching condition fails, ``C A`` does not vanish on
        ``ker C``, or an argument is bad (named).
    """

    def __init__(
        self, concrete: ConcreteSystem, abstract: AbstractSystem, *, kind: str = "box",
        center: Any = None, R: Any = None, P: Any = None, disturbance: str = "ball",
        w_bar: Any = None,
    ) -> None:
        self.kind = _check_kind(kind)
        self.concrete, self.abstract = concrete, abstract
        m = _error_model(concrete, abstract, R, P, disturbance, w_bar)
        self.model = m
        self.center = _center(center, abstract.n_v)
        n_u, n_x = m.B.shape[1], m.A.shape[0]
        self.K = cp.Variable((n_u, n_x), name="K")
        self.s = cp.Variable(name="s")
        self.eps = cp.Parameter(nonneg=True, name="epsilon")
        self.theta = cp.Parameter(name="1 - dbar/epsilon")
        cons = [cp.sigma_max(m.C @ (m.A - m.B @ self.K) @ m.Cp) <= self.theta, self.s >= 0,
                *_gain_constraints(m, concrete.U, self.center, self.K, self.eps, self.s, self.kind)]
        self.problem = cp.Problem(cp.Maximize(self.s), cons)
        assert self.problem.is_dpp()

    def solve(self, eps: float) -> InterfaceDesign:
        """Largest ``U′`` at precision ``eps``; ValueError if no interface achieves it.

        Parameters
        ----------
        eps : float
            ε > 0.

        Returns
        -------
        InterfaceDesign

        Raises
        ------
        ValueError
            If ε < d̄ or no interface achieves ε with a non-empty ``U′``.
        """
        eps = positive_precision(eps)
        m = self.model
        theta = 1.0 - m.dbar / eps
        if theta < 0:
            raise ValueError(
                f"argument eps: ε = {eps:.6g} < d̄ = {m.dbar:.6g}; even e = 0 is mapped to an "
                "error of size d̄, so no interface keeps the error within ε"
            )
        # tightened by a relative 1e-6 so that the returned K keeps strict slack despite the
        # solver's feasibility tolerance (the exact checker must certify the design)
        self.eps.value, self.theta.value = eps, theta * (1 - 1e-6)
        dt = _timed_solve(self.problem, self.s)
        if dt is None:
            raise ValueError(
                f"argument eps: no interface achieves ε = {eps:.6g} with a non-empty U′ "
                f"(solver status {self.problem.status})"
            )
        # shrink by a relative 1e-6 so the exact checker sees a strict solution
        s = max(0.0, float(_solved(self.s)) * (1 - 1e-6) - 1e-8)
        return _make_design(self.abstract, m, np.array(_solved(self.K)), eps, self.center, s,
                            self.kind, "max U′ at given ε", self.problem.status, dt)


def _make_design(abstract, m: _ErrorModel, K, eps, center, s, kind, objective, status, dt):
    itf = AffineInterface(R=m.R, Q=np.zeros((m.R.shape[0], m.P.shape[1])), K=K, P=m.P,
                          name="designed u_v")
    rate = float(np.linalg.norm(m.C @ (m.A - m.B @ K) @ m.Cp, 2))
    V = NormSimulationFunction(m.C, m.P)
    return InterfaceDesign(itf, eps, _input_set(center, s, kind), s, V, 1.0 - rate, m.dbar,
                           objective, status, dt)


def design_interface(
    concrete: ConcreteSystem, abstract: AbstractSystem, eps: float, *, kind: str = "box",
    center: Any = None, R: Any = None, P: Any = None, disturbance: str = "ball",
    w_bar: Any = None,
) -> InterfaceDesign:
    """Gain ``K`` maximizing ``U′`` at precision ε (one SDP; see :class:`DesignProblem`).

    Parameters
    ----------
    eps : float
        ε > 0.
    concrete, abstract, kind, center, R, P, disturbance, w_bar
        The pair and the design options, as for :class:`DesignProblem`.

    Returns
    -------
    InterfaceDesign

    Raises
    ------
    ValueError
        As :class:`DesignProblem` and :meth:`DesignProblem.solve`.
    """
    return DesignProblem(concrete, abstract, kind=kind, center=center, R=R, P=P,
                         disturbance=disturbance, w_bar=w_bar).solve(eps)


def design_min_epsilon(
    concrete: ConcreteSystem, abstract: AbstractSystem, *, center: Any = None, R: Any = None,
    P: Any = None, disturbance: str = "ball", w_bar: Any = None, kind: str = "box",
) -> InterfaceDesign:
    """Smallest ε for which some ``K`` keeps the ε-set robustly invariant with ``u_v ∈ U`` for
    ``U′ = {c_v}`` (one SDP in ``(K̃ = εK, ε)``). The returned ``U′`` is the single point ``c_v``
    (size 0); call :func:`design_interface` at a larger ε for room in ``U′``.

    Parameters
    ----------
    concrete, abstract, center, R, P, disturbance, w_bar, kind
        The pair and the design options, as for :class:`DesignProblem` (``kind`` only names
        the shape of a later, larger ``U′``; the returned one is a point).

    Returns
    -------
    InterfaceDesign
        With ``size = 0``.

    Raises
    ------
    ValueError
        As :class:`DesignProblem`, or if no interface keeps any ε-set invariant.
    """
    _check_kind(kind)
    m = _error_model(concrete, abstract, R, P, disturbance, w_bar)
    c = _center(center, abstract.n_v)
    n_u, n_x = m.B.shape[1], m.A.shape[0]
    Kt = cp.Variable((n_u, n_x))
    eps = cp.Variable()
    cons = [cp.sigma_max(m.C @ (eps * m.A - m.B @ Kt) @ m.Cp) + m.dbar * (1 + 1e-6) <= eps,
            *_gain_constraints(m, concrete.U, c, Kt)]
    prob = cp.Problem(cp.Minimize(eps), cons)
    dt = _timed_solve(prob, eps)
    if dt is None:
        raise ValueError(f"no interface keeps any ε-set invariant with u_v ∈ U (solver status "
                         f"{prob.status}); the pair cannot be related")
    e = float(_solved(eps)) * (1 + 1e-7) + 1e-12
    K = np.array(_solved(Kt)) / float(_solved(eps))
    return _make_design(abstract, m, K, e, c, 0.0, kind, "min ε", prob.status, dt)


# ----------------------------------------------------------------------------------------------
# fixed interface: largest U′ and smallest ε (exact, via the checker's engine)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FixedInterfaceBound:
    """A number computed for a given interface, with how it was obtained.

    Parameters
    ----------
    value : float
        The number.
    method : str
        How it was computed (exact, bisection, triangle inequality).
    """

    value: float
    method: str

    def __str__(self) -> str:
        return f"{self.value:.9g} ({self.method})"


def max_input_set(
    concrete: ConcreteSystem, abstract: AbstractSystem, interface: AffineInterface,
    eps: float, *, kind: str = "box", center: Any = None,
) -> FixedInterfaceBound:
    """Largest ``s`` such that ``u_v`` is admissible (Def. 3.1) for ``U′ = c_v + s·unit``.

    Exact closed form for a polytope ``U`` (support functions); bisection on the checker's
    bracketed norm supremum for a ball ``U`` (sound: the reported ``s`` is admissible by the
    upper bound).

    Parameters
    ----------
    concrete : ConcreteSystem
        Σ, built ``from_affine``.
    abstract : AbstractSystem
        Σ′, built ``from_affine``.
    interface : AffineInterface
        The fixed u_v.
    eps : float
        ε > 0.
    kind : {"box", "ball"}
        Shape of ``U′``.
    center : array, optional
        ``c_v`` (default 0).

    Returns
    -------
    FixedInterfaceBound
        ``s`` (``-inf`` if inadmissible even for ``U′ = {c_v}``).

    Raises
    ------
    ValueError
        If the triple is not affine or an argument is bad.
    """
    _check_kind(kind)
    check_triple(concrete, abstract, interface)
    eps = positive_precision(eps)
    if concrete.affine is None or abstract.affine is None or not isinstance(interface,
                                                                             AffineInterface):
        raise ValueError("max_input_set needs affine Σ, Σ′ and an AffineInterface")
    R, L = interface.stacked()
    O = np.hstack([concrete.affine.C, -abstract.affine.C])
    n_v = abstract.n_v
    c = _center(center, n_v)
    cyl = Term("xi", L, "cyl", M=O, eps=eps)
    U = concrete.U
    if is_polytope(U):
        best = math.inf
        for a, b in zip(*unit_facets(U), strict=True):
            sup_xi, _ = max_linear([cyl], a)
            hu = _unit_support(R, a, kind)
            room = b - a @ R @ c - sup_xi
            if hu > 0:
                best = min(best, room / hu)
            elif room < 0:
                best = -math.inf
        return FixedInterfaceBound(max(best, -math.inf), "exact: min over facets of "
                                   "(b_i − a_i·R c_v − sup_ε-set a_i·u)/h_unit(Rᵀa_i)")
    cU = np.asarray(U.center, dtype=float)
    r = float(U.radius)
    unit = Ball(np.zeros(n_v), 1.0) if kind == "ball" else _unit_box(n_v)

    def sup_at(s: float) -> float:
        terms = [cyl, Term("v", R * s, "set", S=unit), Term("c", np.eye(R.shape[0]), "point",
                                                            c=R @ c - cU)]
        return max_norm(terms).upper

    if sup_at(0.0) > r:
        return FixedInterfaceBound(-math.inf, "inadmissible even for U′ = {c_v}")
    lo, hi = 0.0, 1.0
    while sup_at(hi) <= r:
        lo, hi = hi, 2 * hi
        if hi > 1e9:
            return FixedInterfaceBound(math.inf, "u_v does not depend on v")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sup_at(mid) <= r else (lo, mid)
    return FixedInterfaceBound(lo, "bisection on the sound upper bound of sup ‖u − c_U‖ "
                               "(60 steps; the value is admissible)")


def _unit_box(n: int) -> Any:
    return Polytope.box(-np.ones(n), np.ones(n))


def min_epsilon_for_interface(
    concrete: ConcreteSystem, abstract: AbstractSystem, interface: AffineInterface, *,
    disturbance: str = "ball", w_bar: Any = None,
) -> tuple[FixedInterfaceBound, FixedInterfaceBound]:
    """Smallest ε whose ε-set is robustly invariant under this interface (Def. 3.3 (ii)).

    Returns ``(exact, triangle)``: bisection on ``sup‖next error‖(ε) ≤ ε`` with the checker's
    sound upper bound (the supremum is convex in ε, so the feasible ε form an interval), and the
    closed form ``d̄ / (1 − ‖L O⁺‖)`` of the triangle inequality. Admissibility is not part of
    this number (see :func:`max_input_set`).

    Parameters
    ----------
    concrete, abstract, interface
        The affine triple with the fixed u_v, as for :func:`max_input_set`.
    disturbance : {"ball", "W"}
        The disturbance reading.
    w_bar : float, optional
        ``w̄`` (default ``max_{w∈W} ‖w‖``).

    Returns
    -------
    exact, triangle : FixedInterfaceBound

    Raises
    ------
    ValueError
        If the triple is not affine or an argument is bad.
    """
    check_triple(concrete, abstract, interface)
    if concrete.affine is None or abstract.affine is None or not isinstance(interface,
                                                                             AffineInterface):
        raise ValueError("min_epsilon_for_interface needs affine Σ, Σ′ and an AffineInterface")
    pair = AffinePair(concrete.affine, abstract.affine, interface)
    wb = resolve_w_bar(concrete, w_bar)
    Ws = disturbance_set(concrete, disturbance, wb)
    L, N, CE, c0 = pair.next_output_error()
    O = pair.out_err()
    fixed = [Term("v", N, "set", S=abstract.V), Term("w", CE, "set", S=Ws),
             Term("c", np.eye(L.shape[0]), "point", c=c0)]
    if pair.p_bound() is not None:
        fixed.append(Term("p", concrete.affine.C, "set", S=pair.p_bound()))
    dbar = max_norm(fixed).upper
    cyl1 = Term("xi", L, "cyl", M=O, eps=1.0)
    if cyl1.unbounded_direction() is not None:
        inf = FixedInterfaceBound(math.inf, "next error unbounded over every ε-set")
        return inf, inf
    rate = cyl1.max_norm()
    tri = FixedInterfaceBound(dbar / (1 - rate) if rate < 1 else math.inf,
                              "triangle inequality d̄/(1 − ‖L O⁺‖)")

    def g(eps: float) -> float:
        return max_norm([Term("xi", L, "cyl", M=O, eps=eps), *fixed]).upper - eps

    hi = max(dbar, 1e-12)
    while g(hi) > 0:
        hi *= 2
        if hi > 1e9:
            return FixedInterfaceBound(math.inf, "no ε-set is invariant"), tri
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if g(mid) <= 0 else (mid, hi)
    return FixedInterfaceBound(hi, "bisection on the sound upper bound (60 steps)"), tri


# ----------------------------------------------------------------------------------------------
# error feedback for an abstraction of the same dimension (z⁺ = A z + B v)
# ----------------------------------------------------------------------------------------------


#: The numpydoc entry of the pair (A, B) of x⁺ = A x + B u (the three functions below).
_pair_documented = docstring_entries({"pair": "A : (n, n) array\n    State matrix.\n"
                                               "B : (n, m) array\n    Input matrix."})


def _state_pair(A: Any, B: Any) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) checked: A square (n, n), B with n rows."""
    A = as_matrix(A, "argument A")
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"argument A: expected a square matrix, got shape {A.shape}")
    return A, as_matrix(B, "argument B", A.shape[0])


@_pair_documented
def unreachable_unstable_mode(A: Any, B: Any) -> tuple[complex, np.ndarray] | None:
    """An eigenvalue λ of A with ``|λ| ≥ 1`` that no input reaches (the PBH test), or None.

    ``(A, B)`` is stabilizable exactly when ``rank [A − λI, B] = n`` for every eigenvalue with
    ``|λ| ≥ 1``; a failing λ is returned with a left eigenvector ``p`` (``pᴴ A = λ pᴴ``,
    ``pᴴ B = 0``) naming the mode.

    Parameters
    ----------
    {pair}

    Returns
    -------
    tuple or None
        ``(λ, p)`` of an unstable mode the input cannot move, or None when (A, B) is
        stabilizable.
    """
    A, B = _state_pair(A, B)
    n = A.shape[0]
    lam, left = np.linalg.eig(A.T)
    scale = max(1.0, float(np.abs(A).max()), float(np.abs(B).max()))
    for i in np.flatnonzero(np.abs(lam) >= 1 - 1e-12):
        M = np.hstack([A - lam[i] * np.eye(n), B])
        if np.linalg.matrix_rank(M, tol=1e-9 * scale) < n:
            return complex(lam[i]), left[:, i]
    return None


@_pair_documented
def lqr_gain(A: Any, B: Any, state_weight: float = 1.0, input_weight: float = 1.0
             ) -> np.ndarray:
    """The discrete LQR gain K (u = −K x) of ``x⁺ = A x + B u`` with ``Q = q I``, ``R = r I``.

    Parameters
    ----------
    {pair}
    state_weight : float
        q > 0.
    input_weight : float
        r > 0.

    Returns
    -------
    (m, n) array
        K with ``A − B K`` Schur stable (spectral radius < 1).

    Raises
    ------
    NotStabilizableError
        (A, B) is not stabilizable (names the unstable mode no input reaches).
    """
    from scipy.linalg import solve_discrete_are

    A, B = _state_pair(A, B)
    n = A.shape[0]
    q = positive_precision(state_weight, "state_weight")
    r = positive_precision(input_weight, "input_weight")
    mode = unreachable_unstable_mode(A, B)
    if mode is not None:
        lam, p = mode
        raise NotStabilizableError(
            f"(A, B) is not stabilizable: the mode with eigenvalue {lam:.6g} (|λ| = "
            f"{abs(lam):.6g} >= 1, left eigenvector {np.round(p, 6).tolist()}) is not moved by "
            "any input (rank [A − λI, B] < n), so no feedback keeps the error bounded")
    m = B.shape[1]
    X = solve_discrete_are(A, B, q * np.eye(n), r * np.eye(m))
    K = np.linalg.solve(r * np.eye(m) + B.T @ X @ B, B.T @ X @ A)
    radius = float(np.max(np.abs(np.linalg.eigvals(A - B @ K))))
    if not radius < 1:
        raise NotStabilizableError(f"the LQR gain leaves A − B K with spectral radius "
                                   f"{radius:.6g} >= 1 (numerically not stabilizable)")
    return K


@_pair_documented
def placed_gain(A: Any, B: Any, radius: float = 0.01) -> np.ndarray | None:
    """A gain K placing the eigenvalues of ``A − B K`` at distinct reals near ``radius``
    (close to dead-beat: small error sets, larger gains), or None when (A, B) is not
    controllable enough for :func:`scipy.signal.place_poles`.

    Parameters
    ----------
    {pair}
    radius : float
        The placed eigenvalues are ``radius·(1 + i/n)``, i = 0 … n−1 (in (0, 1)).

    Returns
    -------
    (m, n) array or None
    """
    from scipy.signal import place_poles

    A, B = _state_pair(A, B)
    n = A.shape[0]
    r = positive_precision(radius, "radius")
    poles = r * (1 + np.arange(n) / n)
    try:
        K = np.asarray(place_poles(A, B, poles).gain_matrix, float)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not float(np.max(np.abs(np.linalg.eigvals(A - B @ K)))) < 1:
        return None
    return K
