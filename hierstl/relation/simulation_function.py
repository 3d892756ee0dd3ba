"""Definition 3.2: robust simulation functions, inequalities (5) and (6).

Readings (the paper is ambiguous; every report says which reading it used):
``reading="as_written"``: (6) with ``p(x)`` part of ``f``; ``reading="lumped"``: ``p(x)`` and
``E w`` lumped into one disturbance ``d`` with ``‖d‖ ≤ w̄′ = ‖E‖ w̄ + sup‖p‖``. Section V's
``V = ‖x − z‖`` fails (6) as written (at ``x = z`` the term ``0.1 sin x`` does not vanish) and
holds lumped; the direct Def. 3.3 check certifies the relation either way.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import minimize

from hierstl._validation import real_number
from hierstl.interface import Interface
from hierstl.sets.queries import (
    is_ball,
    set_max_norm,
)
from hierstl.systems import AbstractSystem, ConcreteSystem

from .affine_pair import AffinePair, affine_pair
from .functions import KFunction, KLike, LinearK, NormSimulationFunction, certificate_functions
from .readings import (
    check_triple,
    disturbance_set,
    document_parameters,
    reading_note,
    resolve_w_bar,
)
from .reports import TOL, CheckReport, CompositeReport, Verdict, Witness, composite, tolerance_of
from .supremum import Term, max_norm
from .witness import (
    Layout,
    center_point,
    make_sampler,
    make_witness,
    output_error,
    search_max,
    search_report,
    set_constraint,
)

__all__ = [
    "check_simulation_function",
]


def _k_ratio_check(k: LinearK | KFunction, ratio: float, upper: bool) -> tuple[bool, float, str]:
    """Does ``k(s) ≥ ratio·s`` (upper) / ``k(s) ≤ ratio·s`` (lower) hold for all ``s ≥ 0``?"""
    if isinstance(k, LinearK):
        slack = tolerance_of(ratio)
        ok = k.slope >= ratio - slack if upper else k.slope <= ratio + slack
        return ok, 1.0, "exact (linear K∞ function)"
    s = np.logspace(-6, 6, 2001)
    gap = k(s) - ratio * s if upper else ratio * s - k(s)
    i = int(np.argmin(gap))
    return bool(gap[i] >= -tolerance_of(ratio * s[i])), float(s[i]), "checked on 2001 values of s"


def _spectral_ratio(num: np.ndarray, den: np.ndarray) -> tuple[float, np.ndarray]:
    """``sup ‖num ξ‖ / ‖den ξ‖`` and a ξ attaining it (∞ with a kernel witness when
    ker den ⊄ ker num; for ``num den⁺ = 0`` every ξ attains 0)."""
    denp = np.linalg.pinv(den)
    null = np.eye(den.shape[1]) - denp @ den
    leak = num @ null
    if np.linalg.norm(leak) > 1e-10 * max(1.0, float(np.linalg.norm(num))):
        _, _, vt = np.linalg.svd(leak)
        xi = null @ vt[0]
        return math.inf, xi / np.linalg.norm(xi)
    G = num @ denp
    _, s, vt = np.linalg.svd(G)
    xi = denp @ vt[0]
    return (float(s[0]) if np.any(G) else 0.0), xi


@document_parameters
def check_simulation_function(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    V: NormSimulationFunction | Callable,
    alpha_lower: KLike,
    alpha_upper: KLike,
    sigma: KLike,
    gamma: float,
    *,
    reading: str = "as_written",
    disturbance: str = "ball",
    w_bar: float | None = None,
    n_starts: int = 12,
    seed: int = 0,
) -> CompositeReport:
    """Def. 3.2: is ``V`` a robust simulation function with ``α̲, ᾱ, σ, γ``?

    (5): ``α̲(‖h(x) − κ(z)‖) ≤ V(x, z) ≤ ᾱ(‖h(x) − κ(z)‖)`` for all ``x, z``;
    (6): ``V(x⁺, z⁺) − V(x, z) ≤ −γ V(x, z) + σ(‖w‖)`` for all ``x, z``, ``v ∈ U′`` and
    disturbances. With ``reading="lumped"`` the disturbance of (6) is ``d = E w + p(x)`` with
    ``‖d‖ ≤ w̄′ = ‖E‖ w̄ + sup‖p‖`` (``p`` removed from the dynamics).

    Exact for a :class:`NormSimulationFunction` on an affine pair with linear ``α̲, ᾱ, σ``: (6)
    then splits, exactly, into a rate condition ``‖S L_V (S T)⁺‖ ≤ 1 − γ``, a gain condition
    ``‖S E‖ ≤ σ′`` and vanishing offsets at ``V = 0``; the last one is where ``p(x)`` breaks (6)
    as written (searched on ``{V = 0}``).

    Parameters
    ----------
    {triple}
    {certificate}
    {reading}
    {disturbances}
    {search}

    Returns
    -------
    CompositeReport
        Parts (5) and (6).

    Raises
    ------
    TypeError, ValueError
        For a bad argument (the message names it), or the lumped reading without affine data.
    """
    check_triple(concrete, abstract, interface)
    al, au, sg = certificate_functions(alpha_lower, alpha_upper, sigma)
    g = _check_arguments(concrete, abstract, V, gamma, reading, disturbance)
    wb = resolve_w_bar(concrete, w_bar)
    pair, lump = affine_pair(concrete, abstract, interface), reading == "lumped"
    if lump and pair is None:
        raise ValueError("argument reading: 'lumped' needs affine dynamics (AffineDynamics) for "
                         "Σ and Σ′ and an AffineInterface")
    notes = [reading_note(disturbance, wb), f"reading of (6): {reading}",
             *([_lumped_note(pair, wb)] if lump and pair is not None else [])]
    parts = [
        _check_ineq5(concrete, abstract, V, al, au, pair, n_starts, seed),
        _check_ineq6(concrete, abstract, interface, V, sg, g, pair, disturbance, wb, lump,
                     n_starts, seed),
    ]
    return composite("robust simulation function (Def. 3.2)", parts, tuple(notes))


def _check_arguments(concrete: ConcreteSystem, abstract: AbstractSystem, V: Any, gamma: Any,
                     reading: Any, disturbance: Any) -> float:
    """The checks of :func:`check_simulation_function`'s ``V``, ``gamma``, ``reading`` and
    ``disturbance``; returns γ."""
    g = real_number(gamma, "argument gamma")
    if not (math.isfinite(g) and g > 0):
        raise ValueError(f"argument gamma: Def. 3.2 needs a constant γ > 0, got {gamma!r}")
    if reading not in ("as_written", "lumped"):
        raise ValueError(f"argument reading: expected 'as_written' or 'lumped', got {reading!r}")
    if reading == "lumped" and disturbance != "ball":
        raise ValueError("argument disturbance: the lumped reading bounds d = Ew + p(x) by the "
                         "ball ‖d‖ ≤ w̄′; use disturbance='ball'")
    if isinstance(V, NormSimulationFunction):
        if (V.n_x, V.n_z) != (concrete.n_x, abstract.n_z):
            raise ValueError(f"argument V: acts on (n_x, n_z) = {(V.n_x, V.n_z)}, the pair has "
                             f"{(concrete.n_x, abstract.n_z)}")
    elif not callable(V):
        raise TypeError("argument V: expected a NormSimulationFunction or a callable V(x, z)")
    return g


def _check_ineq5(concrete, abstract, V, al, au, pair, n_starts, seed) -> CheckReport:
    name = "(5) α̲(‖h(x) − κ(z)‖) ≤ V(x, z) ≤ ᾱ(‖h(x) − κ(z)‖)"
    if isinstance(V, NormSimulationFunction) and concrete.affine is not None and \
            abstract.affine is not None:
        O = np.hstack([concrete.affine.C, -abstract.affine.C])
        T = V.S @ np.hstack([np.eye(V.n_x), -V.P])
        nx = concrete.n_x
        up, xi_u = _spectral_ratio(T, O)   # sup V / err
        lo_inv, xi_l = _spectral_ratio(O, T)  # sup err / V
        details = (("sup V/‖h − κ‖", up), ("inf V/‖h − κ‖", 0.0 if lo_inv == math.inf else
                                           (math.inf if lo_inv == 0 else 1.0 / lo_inv)))
        ok_u, s_u, how_u = (False, 1.0, "exact") if up == math.inf else _k_ratio_check(au, up, True)
        m = 0.0 if lo_inv == math.inf else (math.inf if lo_inv == 0 else 1.0 / lo_inv)
        ok_l, s_l, how_l = (False, 1.0, "exact") if m == 0.0 else (
            (True, 1.0, "exact") if m == math.inf else _k_ratio_check(al, m, False))
        exact = how_u.startswith("exact") and how_l.startswith("exact")
        if ok_u and ok_l:
            return CheckReport(name, Verdict.CERTIFIED if exact else Verdict.INCONCLUSIVE,
                               0.0, 0.0, 0.0, "exact" if exact else how_u,
                               "V and the output error are norms of linear maps of (x, z): "
                               "ratio bounds by SVD", details=details)
        xi = xi_u if not ok_u else xi_l
        s = s_u if not ok_u else s_l
        x, z = xi[:nx], xi[nx:]
        err0 = float(output_error(concrete, abstract, x, z))
        scale = s / err0 if err0 > 0 else s / max(float(V(x, z)), 1e-300)
        x, z = x * scale, z * scale
        err, val = float(output_error(concrete, abstract, x, z)), float(V(x, z))
        if not ok_u:
            q, lhs, rhs = "V − ᾱ(‖h − κ‖)", val, float(au(err))
        else:
            q, lhs, rhs = "α̲(‖h − κ‖) − V", float(al(err)), val
        wit = Witness(x, z, None, None, None, q, lhs - rhs, 0.0, lhs - rhs > tolerance_of(rhs))
        return CheckReport(name, Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE,
                           lhs - rhs, 0.0, rhs - lhs, "exact", "SVD of the two linear maps", wit,
                           details=details)
    lay = Layout(concrete.n_x, abstract.n_z, 0, 0)

    def obj(th):
        x, z, _, _ = lay.split(th)
        e = output_error(concrete, abstract, x, z)
        vv = np.asarray(V(x, z), dtype=float)
        return np.maximum(vv - au(e), al(e) - vv)

    best, th = search_max(obj, lambda th: np.zeros((th.shape[0], 1)),
                          make_sampler(lay, None, None, None),
                       n_starts=n_starts, seed=seed)
    if th is not None and best > TOL:
        x, z, _, _ = lay.split(th)
        wit = Witness(x, z, None, None, None, "max(V − ᾱ(e), α̲(e) − V)", best, 0.0, True)
        return CheckReport(name, Verdict.FALSIFIED, best, 0.0, -best, "attained by witness",
                           "sampling + local optimization", wit)
    return CheckReport(name, Verdict.INCONCLUSIVE, best, 0.0, -best, "search",
                       "no violation found by sampling + local optimization")


def _check_ineq6(concrete, abstract, interface, V, sg, gamma, pair, disturbance, wb, lump,
                 n_starts, seed) -> CheckReport:
    name = "(6) V(x⁺, z⁺) − V(x, z) ≤ −γ V(x, z) + σ(‖w‖)"
    rate = 1.0 - gamma
    Ws = disturbance_set(concrete, disturbance, wb)
    Vs = abstract.V
    norm_v = isinstance(V, NormSimulationFunction)

    def lhs_minus_rhs(x, z, v, w, u):
        xn = concrete.step(x, u, w)
        zn = abstract.step(z, v)
        return V(xn, zn) - rate * V(x, z) - sg(np.linalg.norm(w, axis=-1))

    if pair is None or not norm_v:
        return _ineq6_search(concrete, abstract, interface, name, lhs_minus_rhs, Ws, n_starts,
                             seed)
    S = V.S
    T = S @ np.hstack([np.eye(V.n_x), -V.P])
    Lv, Nv, cv = pair.next_v_coords(V)
    E = pair.con.E
    pb = pair.p_bound()
    details: list[tuple[str, float]] = []
    # (a) rate: ‖S Lv ξ‖ ≤ (1−γ) ‖T ξ‖
    rho, xi_r = _spectral_ratio(S @ Lv, T)
    details.append(("rate sup ‖S(x⁺ − P z⁺)‖_lin / V", rho))
    # (b) disturbance gain
    gain = float(np.linalg.norm(S, 2)) if lump else float(np.linalg.norm(S @ E, 2))
    details.append(("disturbance gain ‖S E‖" if not lump else "disturbance gain ‖S‖", gain))
    ok_b, s_b, how_b = _k_ratio_check(sg, gain, True) if gain > 0 else (True, 1.0, "exact")
    if not isinstance(sg, LinearK) and gain > 0:
        s = np.linspace(0, wb if not lump else lumped_w_bar(pair, wb), 2001)[1:]
        ok_b = bool(np.all(gain * s <= sg(s) + TOL))
        how_b = "σ checked on 2000 values of s ≤ w̄"
    # (c) offsets at V = 0: S(Nv v + cv [+ p(x)]) must vanish
    off_terms = [Term("v", S @ Nv, "set", S=Vs), Term("c", S, "point", c=cv)]
    off = max_norm(off_terms, seed)
    details.append(("sup ‖S(N v + c)‖ over U′ (offset at V = 0)", off.lower))
    p_off = 0.0
    p_x = None
    if not lump and pb is not None:
        p_off, p_x = _search_p_on_level_zero(pair, V, seed)
        details.append(("sup ‖S p(x)‖ found on {V = 0}", p_off))
    fail_a = rho > rate + tolerance_of(rate)
    fail_c = off.lower > TOL or (not lump and pb is not None and p_off > TOL)
    notes = []
    if not lump and pb is not None and fail_c and off.lower <= TOL:
        notes.append("p(x) does not vanish where V = 0, so (6) fails for every γ, σ at w = 0; "
                     "lump p(x) into the disturbance (reading='lumped') or check Def. 3.3 "
                     "directly")
    if not (fail_a or fail_c or not ok_b):
        p_zero = lump or pb is None or set_max_norm(pb) == 0.0
        exact = isinstance(sg, LinearK) and p_zero
        if exact:
            return CheckReport(name, Verdict.CERTIFIED, rho, rate, rate - rho, "exact",
                               "rate ‖S L (S T)⁺‖ ≤ 1 − γ, gain ‖S E‖ ≤ σ′, zero offsets "
                               "(necessary and sufficient for norm-type V)",
                               details=tuple(details), notes=tuple(notes))
        return CheckReport(name, Verdict.INCONCLUSIVE, rho, rate, rate - rho, how_b,
                           "rate and gain conditions hold; p(x) offsets or a nonlinear σ only "
                           "sampled", details=tuple(details), notes=tuple(notes))
    return _ineq6_falsified(concrete, abstract, interface, V, pair, name, lhs_minus_rhs, Ws,
                            sg, wb, lump, (rho, rate, xi_r, gain, ok_b, off, p_off, p_x,
                                           fail_a, fail_c), details, notes)


def _ineq6_search(concrete, abstract, interface, name, lhs_minus_rhs, Ws, n_starts,
                  seed) -> CheckReport:
    """(6) by counterexample search (no affine pair or no norm-type ``V``)."""
    Vs = abstract.V
    lay = Layout(concrete.n_x, abstract.n_z, abstract.n_v, concrete.n_w)

    def obj(th):
        x, z, v, w = lay.split(th)
        return lhs_minus_rhs(x, z, v, w, interface(v, x, z))

    def cons(th):
        _, _, v, w = lay.split(th)
        return np.concatenate([set_constraint(Vs, v), set_constraint(Ws, w)], axis=-1)

    best, th = search_max(obj, cons, make_sampler(lay, None, Vs, Ws), n_starts=n_starts,
                          seed=seed)
    return search_report(concrete, abstract, interface, name, best, th, lay, 0.0,
                          "V⁺ − (1−γ)V − σ(‖w‖)", lhs_minus_rhs, None, Vs, Ws, [])


def _ineq6_falsified(concrete, abstract, interface, V, pair, name, lhs_minus_rhs, Ws, sg, wb,
                     lump, found, details, notes) -> CheckReport:
    """(6) when a necessary condition of the exact test fails: a confirmed witness if one of
    the candidates violates (6) through the real maps, else the report of the failed bound."""
    rho, rate, xi_r, gain, ok_b, off, p_off, p_x, fail_a, fail_c = found
    S, E, nx, Vs = V.S, pair.con.E, pair.nx, abstract.V
    # build a confirmed witness: (x, z, v, w, why)
    zero_w = np.zeros(concrete.n_w)
    v_mid = center_point(Vs)
    cands: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]] = []
    if fail_c:
        if p_x is not None and p_off > TOL:
            z0 = np.linalg.lstsq(V.P, p_x, rcond=None)[0]
            cands.append((V.P @ z0, z0, v_mid, zero_w,
                          "at V(x, z) = 0 the nonlinearity p(x) ≠ 0 makes V⁺ > 0 = σ(0)"))
        if off.lower > TOL:
            cands.append((np.zeros(nx), np.zeros(pair.nz), off.points["v"], zero_w,
                          "at V = 0 the abstract input/drift is not cancelled by the interface"))
    if fail_a:
        for k in range(0, 60, 3):
            xi = xi_r * 10.0 ** (k / 3)
            cands.append((xi[:nx], xi[nx:], v_mid, zero_w,
                          "contraction rate of V exceeds 1 − γ"))
    if not ok_b and not lump:
        wdir = np.linalg.svd(S @ E)[2][0]
        for sgn in (1.0, -1.0):
            w0 = sgn * _ray_length(Ws, sgn * wdir) * wdir
            cands.append((np.zeros(nx), np.zeros(pair.nz), v_mid, w0,
                          "disturbance gain ‖S E‖ exceeds σ"))
    for x0, z0, v0, w0, why in cands:
        wit = make_witness(concrete, abstract, interface, x0, z0, v0, w0,
                       "V⁺ − (1−γ)V − σ(‖w‖)", lhs_minus_rhs, 0.0, None, Vs, Ws, why)
        if wit.confirmed:
            return CheckReport(name, Verdict.FALSIFIED, wit.value, 0.0, -wit.value, "exact",
                               "necessary conditions of (6) for norm-type V", wit,
                               details=tuple(details), notes=tuple(notes))
    if lump and not ok_b:
        return CheckReport(name, Verdict.FALSIFIED, gain, sg(1.0) if isinstance(sg, LinearK)
                           else math.nan, math.nan, "exact",
                           "gain of the lumped disturbance d exceeds σ (witness: d along the top "
                           "singular vector of S; d is not a point of Σ's own (w, x))",
                           details=tuple(details), notes=tuple(notes))
    return CheckReport(name, Verdict.INCONCLUSIVE, rho, rate, rate - rho, "exact bound, "
                       "no confirmed witness", "a necessary condition fails but no witness was "
                       "confirmed by re-evaluation", details=tuple(details), notes=tuple(notes))




def _lumped_note(pair: AffinePair, wb: float) -> str:
    """The report's note on the lumped disturbance and its bound ``w̄′``."""
    pb = pair.p_bound()
    sup_p = set_max_norm(pb) if pb is not None else 0.0
    return (f"lumped disturbance d = Ew + p(x), w̄′ = ‖E‖·w̄ + sup‖p‖ = "
            f"{np.linalg.norm(pair.con.E, 2):.6g}·{wb:.6g} + {sup_p:.6g} = "
            f"{lumped_w_bar(pair, wb):.6g}")


def lumped_w_bar(pair: AffinePair, wb: float) -> float:
    """``w̄′ = ‖E‖ w̄ + sup‖p‖`` of the lumped reading.

    Parameters
    ----------
    pair : AffinePair
        The triple.
    wb : float
        ``w̄``.

    Returns
    -------
    float
    """
    pb = pair.p_bound()
    return float(np.linalg.norm(pair.con.E, 2)) * wb + (set_max_norm(pb) if pb is not None else 0)


def _ray_length(S: Any, d: np.ndarray) -> float:
    """Largest ``t ≥ 0`` with ``t d ∈ S`` (S contains 0)."""
    if is_ball(S):
        c = np.asarray(S.center, dtype=float)
        r = float(S.radius)
        a, b, cc = d @ d, -2 * d @ c, c @ c - r * r
        disc = b * b - 4 * a * cc
        return max(0.0, (-b + math.sqrt(max(disc, 0.0))) / (2 * a))
    A = np.asarray(S.A, dtype=float)
    b = np.asarray(S.b, dtype=float)
    ad = A @ d
    pos = ad > 1e-15
    return float(np.min(b[pos] / ad[pos])) if np.any(pos) else 1.0


def _search_p_on_level_zero(pair: AffinePair, V: NormSimulationFunction, seed: int):
    """Max ``‖S p(x)‖`` over states ``x = P z`` (where ``V(x, z) = 0``): sampling + refine."""
    rng = np.random.default_rng(seed)
    nz = pair.nz
    S, P = V.S, V.P
    p = pair.con.p
    scales = np.array([0.3, 1.0, 3.0, 10.0, 100.0])
    Z = rng.standard_normal((4000, nz)) * scales[rng.integers(0, 5, 4000)][:, None]
    X = Z @ P.T
    vals = np.linalg.norm(p(X) @ S.T, axis=1)
    i = int(np.argmax(vals))
    best_v, best_x = float(vals[i]), X[i]
    res = minimize(lambda zz: -float(np.linalg.norm(S @ p((P @ zz)[None, :])[0])), Z[i],
                   method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14})
    if -res.fun > best_v:
        best_v, best_x = -float(res.fun), P @ res.x
    return best_v, best_x
