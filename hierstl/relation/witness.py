"""Counterexample search and witness confirmation for the checks of Definitions 3.1–3.3.

Where no affine structure is available (general callables), or where a sound bound exceeds its
threshold, a seeded sampling + local optimization (SLSQP) search looks for a violation. Every
candidate is re-evaluated through the real maps ``f, h, g, κ, u_v`` (:func:`make_witness`) before
a check may say FALSIFIED.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize

from hierstl.sets.queries import (
    is_ball,
    is_polytope,
    sample_set,
    set_contains,
    set_extreme_points,
)
from hierstl.systems import AbstractSystem, ConcreteSystem

from .affine_pair import AffinePair
from .reports import CheckReport, Verdict, Witness, tolerance_of

__all__ = [
    "make_witness",
    "search_max",
]


@dataclass(frozen=True)
class Layout:
    """Parameters
    ----------
    n_x, n_z, n_v, n_w : int
        Dimensions of ``x, z, v, w`` in the search variable ``θ = (x, z, v, w)``.
    """
    n_x: int
    n_z: int
    n_v: int
    n_w: int

    @property
    def size(self) -> int:
        return self.n_x + self.n_z + self.n_v + self.n_w

    def split(self, th: np.ndarray):
        """``θ ↦ (x, z, v, w)`` (batched over leading axes).

        Parameters
        ----------
        th : numpy.ndarray
            ``(…, size)``.

        Returns
        -------
        x, z, v, w : numpy.ndarray
        """
        a, b, c = self.n_x, self.n_x + self.n_z, self.n_x + self.n_z + self.n_v
        return th[..., :a], th[..., a:b], th[..., b:c], th[..., c:]


def unit_facets(U: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` of a polytope with unit-norm rows, so that ``b_i − a_i·u`` is the Euclidean
    distance of ``u`` to facet ``i`` (the set layer stores rows normalized; duck-typed
    ``A, b`` objects are normalized here).

    Parameters
    ----------
    U : Polytope or object with ``A, b``
        The polytope.

    Returns
    -------
    A, b : numpy.ndarray
    """
    A = np.asarray(U.A, dtype=float)
    b = np.asarray(U.b, dtype=float).reshape(-1)
    nrm = np.linalg.norm(A, axis=1)
    return A / nrm[:, None], b / nrm


def set_constraint(S: Any, pts: np.ndarray) -> np.ndarray:
    """Constraint values ``≥ 0`` iff inside (batched over leading axis).

    Parameters
    ----------
    S : Polytope or Ball
        The set.
    pts : numpy.ndarray
        ``(…, n)`` points.

    Returns
    -------
    numpy.ndarray
        ``(…, m)`` constraint values (one for a ball, one per facet for a polytope).
    """
    if is_ball(S):
        c = np.asarray(S.center, dtype=float)
        return (float(S.radius) ** 2 - np.sum((pts - c) ** 2, axis=-1))[..., None]
    A, b = unit_facets(S)
    return b - pts @ A.T


def search_max(
    objective: Callable[[np.ndarray], np.ndarray],
    constraints: Callable[[np.ndarray], np.ndarray],
    sampler: Callable[[np.random.Generator, int], np.ndarray],
    *,
    n_samples: int = 4000,
    n_starts: int = 12,
    seed: int = 0,
) -> tuple[float, np.ndarray | None]:
    """Maximize ``objective(θ)`` s.t. ``constraints(θ) ≥ 0`` (both batched): best feasible point.

    Parameters
    ----------
    objective, constraints : callable
        Batched over a leading axis of ``θ``.
    sampler : callable
        ``sampler(rng, n)`` → ``(n, dim θ)`` candidates.
    n_samples : int
        Number of sampled candidates.
    n_starts : int
        Number of local optimizations (half from the best samples, half fresh).
    seed : int
        Seed of the sampling.

    Returns
    -------
    value : float
        The best feasible value (``-inf`` if none).
    theta : numpy.ndarray or None
        Where it is attained.
    """
    rng = np.random.default_rng(seed)
    cand = sampler(rng, n_samples)
    with np.errstate(all="ignore"):
        vals = objective(cand)
        feas = np.all(constraints(cand) >= -1e-9, axis=-1) & np.isfinite(vals)
    best_v, best_t = -math.inf, None
    if np.any(feas):
        i = int(np.argmax(np.where(feas, vals, -np.inf)))
        best_v, best_t = float(vals[i]), cand[i]
    order = np.argsort(np.where(np.isfinite(vals), vals, -np.inf))[::-1]
    starts = list(cand[order[: n_starts // 2]]) + list(sampler(rng, n_starts - n_starts // 2))
    for s in starts:
        try:
            with np.errstate(all="ignore"):
                res = minimize(
                    lambda t: -float(objective(t[None, :])[0]), s, method="SLSQP",
                    constraints=[{"type": "ineq", "fun": lambda t: constraints(t[None, :])[0]}],
                    options={"maxiter": 200, "ftol": 1e-12},
                )
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - defensive
            continue
        t = res.x
        with np.errstate(all="ignore"):
            v = float(objective(t[None, :])[0])
            ok = bool(np.all(constraints(t[None, :])[0] >= -1e-9))
        if ok and math.isfinite(v) and v > best_v:
            best_v, best_t = v, t
    return best_v, best_t


def make_sampler(lay: Layout, eps: float | None, Vset: Any, Wset: Any, scale: float = 10.0):
    """Seeded candidates: z at several scales, x near z when dimensions agree.

    Parameters
    ----------
    lay : Layout
        The search variable's layout.
    eps : float or None
        Radius of the offset of ``x`` from ``z`` (1 if None).
    Vset, Wset : set or None
        Where ``v`` and ``w`` are sampled (half uniform, half extreme).
    scale : float
        Largest scale of ``z``.

    Returns
    -------
    callable
        ``sample(rng, n) -> (n, lay.size)``.
    """

    def sample(rng: np.random.Generator, n: int) -> np.ndarray:
        sc = scale * np.array([0.01, 0.1, 1.0, 10.0])[rng.integers(0, 4, n)][:, None]
        z = rng.standard_normal((n, lay.n_z)) * sc
        if lay.n_x == lay.n_z:
            rad = eps if eps is not None else 1.0
            dx = rng.standard_normal((n, lay.n_x))
            dx *= (rad * rng.random(n) / np.linalg.norm(dx, axis=1))[:, None]
            x = z + dx
        else:
            x = rng.standard_normal((n, lay.n_x)) * sc
        parts = [x, z]
        for S, k in ((Vset, lay.n_v), (Wset, lay.n_w)):
            if k == 0:
                continue
            half = n // 2
            pts = np.vstack([sample_set(S, half, rng, "uniform"),
                             sample_set(S, n - half, rng, "extreme")])
            parts.append(pts[rng.permutation(n)])
        return np.hstack(parts)

    return sample


def output_error(concrete: ConcreteSystem, abstract: AbstractSystem, x, z) -> np.ndarray:
    """``‖h(x) − κ(z)‖`` (batched).

    Parameters
    ----------
    concrete : ConcreteSystem
        Σ.
    abstract : AbstractSystem
        Σ′.
    x, z : array_like
        States.

    Returns
    -------
    numpy.ndarray
    """
    return np.linalg.norm(concrete.output(x) - abstract.output(z), axis=-1)


def input_violation(U: Any, u: np.ndarray) -> np.ndarray:
    """Distance-like violation of ``u ∈ U`` (> 0 outside).

    Parameters
    ----------
    U : Polytope or Ball
        The input set.
    u : numpy.ndarray
        ``(…, n_u)`` inputs.

    Returns
    -------
    numpy.ndarray
        ``(…)`` violations.
    """
    return -np.min(set_constraint(U, u), axis=-1) if is_polytope(U) else (
        np.linalg.norm(u - np.asarray(U.center, dtype=float), axis=-1) - float(U.radius)
    )


def make_witness(
    concrete, abstract, interface, x, z, v, w, quantity: str, value_fn, threshold: float,
    eps: float | None, Vset: Any, Wset: Any, note: str = "",
) -> Witness:
    """A witness evaluated through the real maps (``confirmed`` when it violates).

    Parameters
    ----------
    concrete, abstract, interface
        Σ, Σ′ and u_v.
    x, z, v, w : array_like or None
        The candidate (``v``/``w`` None where they do not enter).
    quantity : str
        What ``value_fn`` evaluates.
    value_fn : callable
        ``value_fn(x, z, v, w, u)``.
    threshold : float
        The bound the value must exceed to violate.
    eps : float or None
        The ε-set the point must lie in (None: no precondition).
    Vset, Wset : set or None
        The sets ``v`` and ``w`` must lie in.
    note : str
        Shown with the witness.

    Returns
    -------
    Witness
    """
    x, z = np.asarray(x, float), np.asarray(z, float)
    v = None if v is None else np.asarray(v, float)
    w = None if w is None else np.asarray(w, float)
    u = None if v is None else interface(v, x, z)
    value = float(value_fn(x, z, v, w, u))
    pre = True
    if eps is not None:
        pre &= float(output_error(concrete, abstract, x, z)) <= eps + tolerance_of(eps)
    if v is not None and Vset is not None:
        pre &= bool(set_contains(Vset, v, 1e-9))
    if w is not None and Wset is not None:
        pre &= bool(set_contains(Wset, w, 1e-9))
    ok = pre and value > threshold + tolerance_of(threshold)
    return Witness(x, z, v, w, u, quantity, value, threshold, bool(ok), note)


def unbounded_report(name: str, pair: AffinePair, xi0: np.ndarray,
                      witness_at: Callable[[np.ndarray, np.ndarray], Witness], threshold: float,
                      evidence: str, notes) -> CheckReport:
    """The supremum is infinite along the ε-set direction ``ξ₀``: walk out (``2^k ξ₀``,
    ``k < 80``) until ``witness_at(x, z)`` is confirmed by re-evaluation.

    Parameters
    ----------
    name : str
        The report's name.
    pair : AffinePair
        The triple (splits ``ξ``).
    xi0 : numpy.ndarray
        The unbounded direction.
    witness_at : callable
        ``witness_at(x, z) -> Witness``.
    threshold : float
        The bound of the check.
    evidence : str
        How the unboundedness was found.
    notes : list of str
        Notes of the report.

    Returns
    -------
    CheckReport
    """
    for k in range(80):
        x, z = pair.split((2.0**k) * xi0)
        wit = witness_at(x, z)
        if wit.confirmed:
            break
    return CheckReport(name, Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE,
                       math.inf, threshold, -math.inf, "exact (unbounded)", evidence, wit,
                       notes=tuple(notes))


def search_report(concrete, abstract, interface, name, best, th, lay, thr, quantity, value_fn,
                   eps, Vs, Ws, notes):
    """The report of a counterexample search: FALSIFIED with a confirmed witness, else
    INCONCLUSIVE with the best value found.

    Parameters
    ----------
    concrete, abstract, interface
        Σ, Σ′ and u_v.
    name : str
        The report's name.
    best : float
        The best value found.
    th : numpy.ndarray or None
        Where it was attained.
    lay : Layout
        The search variable's layout.
    thr : float
        The bound of the check.
    quantity : str
        What was evaluated.
    value_fn : callable
        ``value_fn(x, z, v, w, u)``.
    eps : float or None
        The ε-set of the preconditions.
    Vs, Ws : set or None
        The sets of ``v`` and ``w``.
    notes : list of str
        Notes of the report.

    Returns
    -------
    CheckReport
    """
    notes = [*notes, "no exploitable affine structure: counterexample search only"]
    if th is not None and best > thr + tolerance_of(thr):
        x, z, v, w = lay.split(th)
        wit = make_witness(concrete, abstract, interface, x, z, v if lay.n_v else None,
                       w if lay.n_w else None, quantity, value_fn, thr, eps, Vs, Ws)
        if wit.confirmed:
            return CheckReport(name, Verdict.FALSIFIED, wit.value, thr, thr - wit.value,
                               "attained by witness", "sampling + SLSQP from seeded starts", wit,
                               notes=tuple(notes))
    return CheckReport(name, Verdict.INCONCLUSIVE, best, thr, thr - best, "search (lower bound)",
                       "sampling + SLSQP from seeded starts found no violation",
                       notes=tuple(notes))


def center_point(S: Any) -> np.ndarray:
    """A point of ``S``: the centre of a ball, the mean of a polytope's vertices.

    Parameters
    ----------
    S : Polytope or Ball
        A bounded set.

    Returns
    -------
    numpy.ndarray
    """
    if is_ball(S):
        return np.asarray(S.center, dtype=float)
    return set_extreme_points(S).mean(axis=0)


def zero_or_center(S: Any) -> np.ndarray:
    """``0`` if it lies in ``S`` (the neutral disturbance), else :func:`center_point`.

    Parameters
    ----------
    S : Polytope or Ball
        A bounded set.

    Returns
    -------
    numpy.ndarray
    """
    zero = np.zeros(S.dim)
    return zero if bool(set_contains(S, zero)) else center_point(S)
