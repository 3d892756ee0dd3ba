"""Suprema over sums of linear images of sets (the engine behind the exact checks of
Definitions 3.1 and 3.3).

A :class:`Term` is ``G·S`` for a set ``S`` (a polytope, a ball, a point, or the possibly unbounded
ε-cylinder ``{ξ : ‖M ξ‖ ≤ ε}``). The supremum of a linear functional over a sum of terms is the
sum of exact support functions (:func:`max_linear`); the supremum of a Euclidean norm is
``max_{‖d‖=1} Σ_i h_i(d)`` (:func:`max_norm`). In output dimension 1 this is exact; in dimension 2
it is bracketed by the attained value of a refined direction search (lower) and by the farthest
vertex of the outer polygon of 4096 support lines, capped by the triangle inequality (upper); in
higher dimensions the upper bound is the triangle inequality.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from hierstl.sets.queries import (
    is_polytope,
    set_extreme_points,
    set_support,
    set_support_points,
)

from .reports import TOL

__all__ = [
    "N_CIRCLE",
    "NormSup",
    "Term",
    "max_linear",
    "max_norm",
]


N_CIRCLE = 4096


@dataclass(frozen=True, eq=False)
class Term:
    """``G · S`` for a set ``S`` living in the coordinates of ``slot``.

    kind ``"cyl"``: ``S = {ξ : ‖M ξ‖ ≤ eps}`` (possibly unbounded); ``"set"``: a Polytope/Ball;
    ``"point"``: ``{c}``.

    Parameters
    ----------
    slot : str
        Which variable ``S`` lives in (``"xi"``, ``"v"``, ``"w"``, ``"p"``, ``"c"``); maximizers of
        terms with the same slot are added.
    G : (m, k) array
        The linear map.
    kind : {"cyl", "set", "point"}
        The kind of ``S``.
    S : Polytope or Ball, optional
        The set (kind ``"set"``).
    M : array, optional
        The cylinder's matrix (kind ``"cyl"``).
    eps : float
        The cylinder's radius (kind ``"cyl"``).
    c : array, optional
        The point (kind ``"point"``).
    """

    slot: str
    G: np.ndarray
    kind: str
    S: Any = None
    M: np.ndarray | None = None
    eps: float = 0.0
    c: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False)

    def _matrix(self) -> np.ndarray:
        """M of a cylinder term."""
        if self.M is None:
            raise ValueError(f"Term {self.slot!r}: kind {self.kind!r} has no cylinder matrix M")
        return self.M

    def _point(self) -> np.ndarray:
        """c of a point term."""
        if self.c is None:
            raise ValueError(f"Term {self.slot!r}: kind {self.kind!r} has no point c")
        return self.c

    def _cyl(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if "Mp" not in self._cache:
            M = self._matrix()
            Mp = np.linalg.pinv(M)
            null = np.eye(M.shape[1]) - Mp @ M
            self._cache["Mp"] = Mp
            self._cache["leak"] = self.G @ null
            self._cache["null"] = null
        return self._cache["Mp"], self._cache["leak"], self._cache["null"]

    def unbounded_direction(self) -> np.ndarray | None:
        """A ``ξ`` with ``Mξ = 0`` and ``Gξ ≠ 0`` (then ``G·S`` is unbounded), else None.

        Returns
        -------
        numpy.ndarray or None
            A unit ``ξ`` along which ``G·S`` is unbounded.
        """
        if self.kind != "cyl":
            return None
        _, leak, null = self._cyl()
        scale = max(1.0, float(np.linalg.norm(self.G)))
        if np.linalg.norm(leak) <= 1e-10 * scale:
            return None
        _, _, vt = np.linalg.svd(leak)
        xi = null @ vt[0]
        if np.linalg.norm(self.G @ xi) <= 1e-12 * scale:  # pragma: no cover - numerically odd
            xi = null[:, int(np.argmax(np.linalg.norm(leak, axis=0)))]
        return xi / np.linalg.norm(xi)

    def support(self, D: np.ndarray) -> np.ndarray:
        """Support function of ``G·S`` for a batch of directions.

        Parameters
        ----------
        D : (k, m) array
            Directions.

        Returns
        -------
        numpy.ndarray
            ``(k,)`` values (exact).
        """
        Dt = D @ self.G  # rows: Gᵀ d
        if self.kind == "point":
            return Dt @ self._point()
        if self.kind == "set":
            return set_support(self.S, Dt)
        Mp, _, _ = self._cyl()
        return self.eps * np.linalg.norm(Dt @ Mp, axis=1)

    def argmax(self, D: np.ndarray) -> np.ndarray:
        """Maximizers ``s ∈ S`` of ``d·G s`` for a batch of directions.

        Parameters
        ----------
        D : (k, m) array
            Directions.

        Returns
        -------
        numpy.ndarray
            ``(k, dim S)`` maximizers.
        """
        Dt = D @ self.G
        if self.kind == "point":
            c = self._point()
            return np.broadcast_to(c, (D.shape[0], c.shape[0])).copy()
        if self.kind == "set":
            return set_support_points(self.S, Dt)
        Mp, _, _ = self._cyl()
        lam = Dt @ Mp  # λ with c = Mᵀλ, λ ∈ range(M)
        nrm = np.linalg.norm(lam, axis=1, keepdims=True)
        unit = np.divide(lam, nrm, out=np.zeros_like(lam), where=nrm > 0)
        return self.eps * unit @ Mp.T

    def max_norm(self) -> float:
        """Sound upper bound on ``max ‖G s‖`` (exact except for an off-centre ball).

        Returns
        -------
        float
        """
        if self.kind == "point":
            return float(np.linalg.norm(self.G @ self._point()))
        if self.kind == "cyl":
            Mp, _, _ = self._cyl()
            return self.eps * float(np.linalg.norm(self.G @ Mp, 2))
        if is_polytope(self.S):
            V = set_extreme_points(self.S)
            return float(np.max(np.linalg.norm(V @ self.G.T, axis=1)))
        c = np.asarray(self.S.center, dtype=float)
        return float(np.linalg.norm(self.G @ c) + float(self.S.radius) * np.linalg.norm(self.G, 2))


@dataclass(frozen=True, eq=False)
class NormSup:
    """Bracket of ``sup ‖Σ_i G_i s_i‖`` with a maximizer attaining ``lower``.

    ``points`` maps slot → the attaining element; ``unbounded`` is a slot/direction pair when the
    supremum is infinite.

    Parameters
    ----------
    lower : float
        Attained value (by ``points``).
    upper : float
        Sound upper bound.
    points : dict
        Slot → attaining element.
    method : str
        How the bracket was computed.
    unbounded : tuple of (str, array), optional
        Slot and direction of an infinite supremum.
    """

    lower: float
    upper: float
    points: dict
    method: str
    unbounded: tuple[str, np.ndarray] | None = None

    @property
    def exact(self) -> bool:
        return self.upper - self.lower <= TOL * max(1.0, abs(self.upper))


def _sum_points(terms: list[Term], d: np.ndarray) -> tuple[np.ndarray, dict]:
    pts: dict[str, np.ndarray] = {}
    total = np.zeros(terms[0].G.shape[0])
    for t in terms:
        s = t.argmax(d[None, :])[0]
        if t.kind != "point":
            pts[t.slot] = pts[t.slot] + s if t.slot in pts else s
        else:
            pts.setdefault(t.slot, s)
        total = total + t.G @ s
    return total, pts


def _h(terms: list[Term], D: np.ndarray) -> np.ndarray:
    total = terms[0].support(D)
    for t in terms[1:]:
        total = total + t.support(D)
    return total


def max_linear(terms: list[Term], a: np.ndarray) -> tuple[float, dict]:
    """Exact ``sup a·Σ G_i s_i`` and an attaining point (slots → elements); ``inf`` if unbounded.

    Parameters
    ----------
    terms : list of Term
        The summands.
    a : (m,) array
        The functional.

    Returns
    -------
    value : float
        The supremum (``inf`` if unbounded).
    points : dict
        Slot → attaining element (or the unbounded direction).
    """
    scale = max(1.0, float(np.linalg.norm(a)))
    for t in terms:
        xi = t.unbounded_direction()
        if xi is not None and abs(float(a @ (t.G @ xi))) > 1e-12 * scale:
            return math.inf, {t.slot: xi * np.sign(a @ (t.G @ xi))}
    val = float(_h(terms, a[None, :])[0])
    _, pts = _sum_points(terms, a)
    return val, pts


def max_norm(terms: list[Term], seed: int = 0) -> NormSup:
    """Bracket ``sup ‖Σ_i G_i s_i‖`` over the product of the terms' sets (see module docstring).

    Parameters
    ----------
    terms : list of Term
        The summands.
    seed : int
        Seed of the direction sampling in dimension ≥ 3.

    Returns
    -------
    NormSup
    """
    for t in terms:
        xi = t.unbounded_direction()
        if xi is not None:
            return NormSup(math.inf, math.inf, {}, "unbounded", (t.slot, xi))
    m = terms[0].G.shape[0]
    tri = sum(t.max_norm() for t in terms)
    if m == 1:
        D = np.array([[1.0], [-1.0]])
        H = _h(terms, D)
        j = int(np.argmax(H))
        tot, pts = _sum_points(terms, D[j])
        return NormSup(float(abs(tot[0])), float(H[j]), pts, "exact (1-D: two directions)")
    if m == 2:
        th = np.linspace(0.0, 2 * np.pi, N_CIRCLE, endpoint=False)
        D = np.column_stack([np.cos(th), np.sin(th)])
        H = _h(terms, D)
        H1 = np.roll(H, -1)
        th1 = np.roll(th, -1)
        det = np.sin(2 * np.pi / N_CIRCLE)
        px = (H * np.sin(th1) - H1 * np.sin(th)) / det
        py = (np.cos(th) * H1 - np.cos(th1) * H) / det
        poly = float(np.max(np.hypot(px, py))) + 1e-12 * max(1.0, tri)  # rounding slack
        upper = min(tri, poly)
        j = int(np.argmax(H))
        step = 2 * np.pi / N_CIRCLE

        def neg(t: float) -> float:
            return -float(_h(terms, np.array([[math.cos(t), math.sin(t)]]))[0])

        res = minimize_scalar(neg, bounds=(th[j] - step, th[j] + step), method="bounded",
                              options={"xatol": 1e-12})
        best_t = float(res.x) if -res.fun >= H[j] else float(th[j])
        d = np.array([math.cos(best_t), math.sin(best_t)])
        tot, pts = _sum_points(terms, d)
        lower = float(np.linalg.norm(tot))
        return NormSup(lower, max(upper, lower), pts,
                       "2-D: refined direction search (lower) and outer polygon of "
                       f"{N_CIRCLE} support lines / triangle inequality (upper)")
    rng = np.random.default_rng(seed)
    D = rng.standard_normal((20000, m))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    H = _h(terms, D)
    best_d, best_v = D[int(np.argmax(H))], float(np.max(H))
    for j in np.argsort(H)[-5:]:
        res = minimize(lambda y: -float(_h(terms, (y / np.linalg.norm(y))[None, :])[0]), D[j],
                       method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12})
        if -res.fun > best_v:
            best_v, best_d = -float(res.fun), res.x / np.linalg.norm(res.x)
    tot, pts = _sum_points(terms, best_d)
    lower = float(np.linalg.norm(tot))
    return NormSup(lower, max(tri, lower), pts,
                   f"{m}-D: sampled + refined directions (lower), triangle inequality (upper)")
