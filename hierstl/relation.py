"""Checks of Definitions 3.1–3.3 and Theorem 3.1 (Yu & Dimarogonas), each with a frozen report.

Every check returns a :class:`CheckReport` (or a :class:`CompositeReport` of several) with a
:class:`Verdict`:

* ``CERTIFIED`` — the property holds; the evidence is a bound computed *exactly* (support
  functions, extreme points, spectral norms) or a *sound upper bound* (said which);
* ``FALSIFIED`` — a concrete witness ``(x, z, v, w)`` violates the property, and it does so when
  re-evaluated through the real callables ``f, h, g, κ, u_v`` (``Witness.confirmed``);
* ``INCONCLUSIVE`` — no proof and no counterexample (a sampling + local-optimization search from
  many seeded starts found none; the best value found is reported).

Exact certification is available when Σ and Σ′ carry :class:`~hierstl.systems.AffineDynamics` and
the interface is an :class:`~hierstl.interface.AffineInterface`. Then, with ``ξ = (x, z)``, all
quantities are affine in ``(ξ, v, w, p)`` where ``p`` stands for ``p(x)`` in its bound:

* the ε-set of Def. 3.1/3.3 is the cylinder ``{ξ : ‖C x − H z‖ ≤ ε}`` — it constrains only the
  *output* error; directions of ``x − P z`` in which it is unbounded are reported;
* the input ``u = R v + [−K, Q + K P] ξ``, the next output error
  ``C x⁺ − H z⁺ = L ξ + N v + C E w + C p + c₀`` and the next ``x⁺ − P z⁺`` are linear images.

A supremum of a linear functional over such a sum of sets is the sum of exact support functions;
the supremum of a Euclidean norm is ``max_{‖d‖=1} Σ_i h_i(d)``. In output dimension 1 this is
exact; in dimension 2 it is bracketed by the attained value of a refined direction search (lower)
and by the farthest vertex of the outer polygon of 4096 support lines, capped by the triangle
inequality (upper) — both are reported, and the label says "exact" when they agree to 1e-9; in
higher dimensions the upper bound is the triangle inequality. ``p(x)`` is treated as a
disturbance ranging over its bound (sound; exact when ``p`` attains its bound independently of the
error, as ``0.1·sin`` does). Anything else (general callables) is searched for counterexamples.

Readings (the paper is ambiguous in two places; every report says which reading it used):

* ``disturbance="ball"`` (default, literal): ``∀w : ‖w‖ ≤ w̄`` as in (6) and Def. 3.3, with
  ``w̄ = max_{w∈W} ‖w‖`` (Assumption 2.1; ``0.2√2`` for the box of Section V). ``"W"``: ``w ∈ W``.
* ``reading="as_written"``: (6) with ``p(x)`` part of ``f``; ``reading="lumped"``: ``p(x)`` and
  ``E w`` lumped into one disturbance ``d`` with ``‖d‖ ≤ w̄′ = ‖E‖ w̄ + sup‖p‖``. Section V's
  ``V = ‖x − z‖`` fails (6) as written (at ``x = z`` the term ``0.1 sin x`` does not vanish) and
  holds lumped; the direct Def. 3.3 check certifies the relation either way.
* Def. 3.1's second bullet quantifies over *arbitrary* past inputs ``u ∈ U``; for an unstable Σ
  this makes every interface inadmissible (see :func:`literal_admissibility_witness`). We certify
  the first bullet over the whole ε-set; together with the one-step relation (ε-set invariant
  under ``u = u_v``) this gives ``u_k ∈ U`` along every closed-loop trajectory, by induction.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from hierstl.interface import (
    AffineInterface,
    Interface,
    check_interface_dims,
    paper_interface,
)
from hierstl.sets import Ball, Polytope
from hierstl.systems import (
    AbstractSystem,
    AffineDynamics,
    ConcreteSystem,
    _batch,
    _matrix,
    _readonly,
    is_ball,
    is_polytope,
    sample_set,
    set_contains,
    set_extreme_points,
    set_max_norm,
    set_support,
    set_support_points,
)

__all__ = [
    "CheckReport",
    "CompositeReport",
    "KFunction",
    "LinearK",
    "NormSimulationFunction",
    "NormSup",
    "Verdict",
    "Witness",
    "check_admissibility",
    "check_relation",
    "check_simulation_function",
    "check_theorem31",
    "example41_systems",
    "literal_admissibility_witness",
    "section5_systems",
]

#: Tolerance of verdicts: a bound ``≤ threshold + TOL·max(1, |threshold|)`` certifies.
TOL = 1e-9
#: Directions on the unit circle used for 2-D norm suprema.
N_CIRCLE = 4096


def _tol(threshold: float) -> float:
    return TOL * max(1.0, abs(threshold))


# ----------------------------------------------------------------------------------------------
# reports
# ----------------------------------------------------------------------------------------------


class Verdict(Enum):
    """Outcome of a check."""

    CERTIFIED = "CERTIFIED"
    FALSIFIED = "FALSIFIED"
    INCONCLUSIVE = "INCONCLUSIVE"

    def __str__(self) -> str:
        return self.value


def combine(verdicts: list[Verdict]) -> Verdict:
    """All certified → CERTIFIED; any falsified → FALSIFIED; else INCONCLUSIVE."""
    if any(v is Verdict.FALSIFIED for v in verdicts):
        return Verdict.FALSIFIED
    if all(v is Verdict.CERTIFIED for v in verdicts):
        return Verdict.CERTIFIED
    return Verdict.INCONCLUSIVE


def _fmt(a: Any) -> str:
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return f"{float(a):.6g}"
    return "[" + ", ".join(f"{float(t):.6g}" for t in a.reshape(-1)) + "]"


@dataclass(frozen=True, eq=False)
class Witness:
    """A concrete counterexample, re-evaluated through the real maps.

    Attributes
    ----------
    x, z, v, w : arrays
        The point (``w`` may be ``None`` where no disturbance enters).
    u : array or None
        ``u_v(v, x, z)``.
    quantity : str
        What was evaluated (e.g. ``"‖h(x⁺) − κ(z⁺)‖"``).
    value, threshold : float
        Its value at the witness and the bound it should respect.
    confirmed : bool
        Re-evaluation through ``f, h, g, κ, u_v`` shows ``value > threshold`` and the point
        satisfies the preconditions (ε-set, ``v ∈ U′``, disturbance bound).
    note : str
    """

    x: np.ndarray
    z: np.ndarray
    v: np.ndarray | None
    w: np.ndarray | None
    u: np.ndarray | None
    quantity: str
    value: float
    threshold: float
    confirmed: bool
    note: str = ""

    def __str__(self) -> str:
        parts = [f"x = {_fmt(self.x)}", f"z = {_fmt(self.z)}"]
        if self.v is not None:
            parts.append(f"v = {_fmt(self.v)}")
        if self.w is not None:
            parts.append(f"w = {_fmt(self.w)}")
        if self.u is not None:
            parts.append(f"u = {_fmt(self.u)}")
        s = (
            f"witness {', '.join(parts)}: {self.quantity} = {self.value:.6g} > {self.threshold:.6g}"
            f" ({'confirmed by re-evaluation' if self.confirmed else 'NOT confirmed'})"
        )
        return s + (f"; {self.note}" if self.note else "")


@dataclass(frozen=True, eq=False)
class CheckReport:
    """Result of one check.

    Attributes
    ----------
    name : str
        Which property (with the paper's definition number).
    verdict : Verdict
    value : float
        The checked worst case: the certifying bound when CERTIFIED, the witness value when
        FALSIFIED, the best value found when INCONCLUSIVE.
    threshold : float
        The bound the worst case must respect (``value ≤ threshold`` means the property holds).
    margin : float
        ``threshold − value``.
    bound_kind : str
        ``"exact"``, ``"sound upper bound"``, ``"attained by witness"``, ``"search"``…
    evidence : str
        How the verdict was reached.
    witness : Witness or None
    lower, upper : float or None
        Attained value and sound upper bound of the supremum, where computed.
    details : tuple of (label, value)
        Extra numbers (e.g. worst-case input per component).
    notes : tuple of str
        Readings used, unconstrained directions, caveats.
    """

    name: str
    verdict: Verdict
    value: float
    threshold: float
    margin: float
    bound_kind: str
    evidence: str
    witness: Witness | None = None
    lower: float | None = None
    upper: float | None = None
    details: tuple[tuple[str, float], ...] = ()
    notes: tuple[str, ...] = ()

    def detail(self, label: str) -> float:
        for k, v in self.details:
            if k == label:
                return v
        raise KeyError(f"no detail {label!r} in report {self.name!r}")

    def __str__(self) -> str:
        lines = [
            f"{self.name}: {self.verdict}  (worst case {self.value:.6g} vs bound "
            f"{self.threshold:.6g}, margin {self.margin:+.6g}; {self.bound_kind})",
            f"  evidence: {self.evidence}",
        ]
        if self.lower is not None and self.upper is not None:
            lines.append(f"  supremum in [{self.lower:.9g}, {self.upper:.9g}]")
        for k, v in self.details:
            lines.append(f"  {k} = {v:.6g}")
        if self.witness is not None:
            lines.append(f"  {self.witness}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class CompositeReport:
    """A conjunction of checks (e.g. the three conditions of Theorem 3.1)."""

    name: str
    verdict: Verdict
    parts: tuple[CheckReport | CompositeReport, ...]
    notes: tuple[str, ...] = ()

    def part(self, prefix: str) -> CheckReport | CompositeReport:
        """The first part whose name starts with ``prefix``."""
        for p in self.parts:
            if p.name.startswith(prefix):
                return p
        raise KeyError(f"no part starting with {prefix!r} in {self.name!r}")

    def __str__(self) -> str:
        lines = [f"{self.name}: {self.verdict}"]
        for p in self.parts:
            lines.extend("  " + ln for ln in str(p).splitlines())
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)


def _composite(name: str, parts: list, notes: tuple[str, ...] = ()) -> CompositeReport:
    return CompositeReport(name, combine([p.verdict for p in parts]), tuple(parts), notes)


# ----------------------------------------------------------------------------------------------
# K-infinity functions and simulation functions
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LinearK:
    """The class-K∞ function ``s ↦ slope·s`` (``slope > 0``); ``LinearK(1.0)`` is the identity."""

    slope: float

    def __post_init__(self) -> None:
        if not (math.isfinite(_real("slope", self.slope)) and self.slope > 0):
            raise ValueError(f"LinearK: slope must be finite and > 0, got {self.slope!r}")

    def __call__(self, s: Any) -> Any:
        return self.slope * np.asarray(s, dtype=float)


@dataclass(frozen=True)
class KFunction:
    """A general class-K∞ function given by a vectorized callable (checked on a grid)."""

    fn: Callable[[np.ndarray], np.ndarray]
    name: str = "α"

    def __call__(self, s: Any) -> Any:
        return np.asarray(self.fn(np.asarray(s, dtype=float)), dtype=float)


KLike = LinearK | KFunction | float | Callable


def as_kinf(obj: Any, name: str) -> LinearK | KFunction:
    """Convert a slope or callable into a K∞ function; clear error if it is not one."""
    if isinstance(obj, LinearK | KFunction):
        k = obj
    elif isinstance(obj, int | float) and not isinstance(obj, bool):
        if not (math.isfinite(obj) and obj > 0):
            raise ValueError(f"argument {name}: a linear K∞ function needs slope > 0, got {obj}")
        return LinearK(float(obj))
    elif callable(obj):
        k = KFunction(obj, name)
    else:
        raise TypeError(f"argument {name}: expected a slope or a K∞ callable, got {obj!r}")
    if isinstance(k, KFunction):
        s = np.concatenate([[0.0], np.logspace(-6, 6, 200)])
        try:
            vals = np.asarray(k(s), dtype=float)
        except Exception as exc:  # re-raised with the argument's name
            raise ValueError(f"argument {name}: evaluating the K∞ function failed: {exc}") from exc
        if vals.shape != s.shape or not np.all(np.isfinite(vals[:-20])):
            raise ValueError(f"argument {name}: must be vectorized, returning one value per input")
        if abs(vals[0]) > 1e-12 or np.any(np.diff(vals[np.isfinite(vals)]) <= 0):
            raise ValueError(f"argument {name}: not of class K∞ (needs f(0) = 0, increasing)")
    return k


@dataclass(frozen=True, eq=False)
class NormSimulationFunction:
    """``V(x, z) = ‖S (x − P z)‖`` (Euclidean), a candidate for Def. 3.2.

    ``S = I, P = I`` is the paper's ``V(x, x′) = ‖x − x′‖``; ``S = M^{1/2}`` gives the weighted
    norm ``‖x − P z‖_M``.
    """

    S: np.ndarray
    P: np.ndarray

    def __post_init__(self) -> None:
        S = _matrix("S", self.S)
        P = _matrix("P", self.P, rows=S.shape[1])
        object.__setattr__(self, "S", S)
        object.__setattr__(self, "P", P)

    @classmethod
    def identity(cls, n: int) -> NormSimulationFunction:
        """``V(x, z) = ‖x − z‖`` on ``R^n``."""
        return cls(np.eye(n), np.eye(n))

    @classmethod
    def weighted(cls, M: Any, P: Any) -> NormSimulationFunction:
        """``V = ‖x − P z‖_M = sqrt((x − Pz)ᵀ M (x − Pz))`` for symmetric ``M ⪰ 0``."""
        M = _matrix("M", M)
        if not np.allclose(M, M.T, atol=1e-10):
            raise ValueError("argument M: must be symmetric")
        lam, U = np.linalg.eigh(M)
        if lam.min() < -1e-10:
            raise ValueError(f"argument M: must be positive semidefinite (eigenvalue {lam.min()})")
        return cls((U * np.sqrt(np.clip(lam, 0, None))) @ U.T, P)

    @property
    def n_x(self) -> int:
        return self.S.shape[1]

    @property
    def n_z(self) -> int:
        return self.P.shape[1]

    def __call__(self, x: Any, z: Any) -> np.ndarray:
        x = _batch("x", x, self.n_x)
        z = _batch("z", z, self.n_z)
        return np.linalg.norm((x - z @ self.P.T) @ self.S.T, axis=-1)


# ----------------------------------------------------------------------------------------------
# the supremum engine: sums of linear images of sets
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Term:
    """``G · S`` for a set ``S`` living in the coordinates of ``slot``.

    kind ``"cyl"``: ``S = {ξ : ‖M ξ‖ ≤ eps}`` (possibly unbounded); ``"set"``: a Polytope/Ball;
    ``"point"``: ``{c}``.
    """

    slot: str
    G: np.ndarray
    kind: str
    S: Any = None
    M: np.ndarray | None = None
    eps: float = 0.0
    c: np.ndarray | None = None
    _cache: dict = field(default_factory=dict)

    def _cyl(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if "Mp" not in self._cache:
            Mp = np.linalg.pinv(self.M)
            null = np.eye(self.M.shape[1]) - Mp @ self.M
            self._cache["Mp"] = Mp
            self._cache["leak"] = self.G @ null
            self._cache["null"] = null
        return self._cache["Mp"], self._cache["leak"], self._cache["null"]

    def unbounded_direction(self) -> np.ndarray | None:
        """A ``ξ`` with ``Mξ = 0`` and ``Gξ ≠ 0`` (then ``G·S`` is unbounded), else None."""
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
        Dt = D @ self.G  # rows: Gᵀ d
        if self.kind == "point":
            return Dt @ self.c
        if self.kind == "set":
            return set_support(self.S, Dt)
        Mp, _, _ = self._cyl()
        return self.eps * np.linalg.norm(Dt @ Mp, axis=1)

    def argmax(self, D: np.ndarray) -> np.ndarray:
        Dt = D @ self.G
        if self.kind == "point":
            return np.broadcast_to(self.c, (D.shape[0], self.c.shape[0])).copy()
        if self.kind == "set":
            return set_support_points(self.S, Dt)
        Mp, _, _ = self._cyl()
        lam = Dt @ Mp  # λ with c = Mᵀλ, λ ∈ range(M)
        nrm = np.linalg.norm(lam, axis=1, keepdims=True)
        unit = np.divide(lam, nrm, out=np.zeros_like(lam), where=nrm > 0)
        return self.eps * unit @ Mp.T

    def max_norm(self) -> float:
        """Sound upper bound on ``max ‖G s‖`` (exact except for an off-centre ball)."""
        if self.kind == "point":
            return float(np.linalg.norm(self.G @ self.c))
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
    """

    lower: float
    upper: float
    points: dict
    method: str
    unbounded: tuple[str, np.ndarray] | None = None

    @property
    def exact(self) -> bool:
        return self.upper - self.lower <= TOL * max(1.0, abs(self.upper))


def _sum_points(terms: list[_Term], d: np.ndarray) -> tuple[np.ndarray, dict]:
    pts: dict[str, np.ndarray] = {}
    total = np.zeros(terms[0].G.shape[0])
    for t in terms:
        s = t.argmax(d[None, :])[0]
        pts[t.slot] = pts.get(t.slot, 0.0) + s if t.kind != "point" else pts.get(t.slot, s)
        total = total + t.G @ s
    return total, pts


def _h(terms: list[_Term], D: np.ndarray) -> np.ndarray:
    return sum(t.support(D) for t in terms)


def max_linear(terms: list[_Term], a: np.ndarray) -> tuple[float, dict]:
    """Exact ``sup a·Σ G_i s_i`` and an attaining point (slots → elements); ``inf`` if unbounded."""
    for t in terms:
        xi = t.unbounded_direction()
        if xi is not None and abs(float(a @ (t.G @ xi))) > 1e-12 * max(1.0, np.linalg.norm(a)):
            return math.inf, {t.slot: xi * np.sign(a @ (t.G @ xi))}
    val = float(_h(terms, a[None, :])[0])
    _, pts = _sum_points(terms, a)
    return val, pts


def max_norm(terms: list[_Term], seed: int = 0) -> NormSup:
    """Bracket ``sup ‖Σ_i G_i s_i‖`` over the product of the terms' sets (see module docstring)."""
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


# ----------------------------------------------------------------------------------------------
# affine structure of a (Σ, Σ′, u_v) triple
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _AffinePair:
    """Matrices of the error dynamics in ``ξ = (x, z)`` (see module docstring)."""

    con: AffineDynamics
    abs_: AffineDynamics
    itf: AffineInterface

    @property
    def nx(self) -> int:
        return self.con.n_x

    @property
    def nz(self) -> int:
        return self.abs_.n_x

    def out_err(self) -> np.ndarray:
        """``O = [C, −H]``: output error ``O ξ``."""
        return np.hstack([self.con.C, -self.abs_.C])

    def input_map(self) -> np.ndarray:
        return self.itf.stacked()[1]

    def next_state_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``x⁺ = X ξ + BR v + E w + c + p``, ``z⁺ = Z ξ + G v + c′``: returns ``X, Z, BR``."""
        A, B = self.con.A, self.con.B
        L = self.input_map()
        X = np.hstack([A, np.zeros((self.nx, self.nz))]) + B @ L
        Z = np.hstack([np.zeros((self.nz, self.nx)), self.abs_.A])
        return X, Z, B @ self.itf.R

    def next_output_error(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``L, N, CE, c₀`` with ``C x⁺ − H z⁺ = L ξ + N v + CE w + C p + c₀``."""
        C, H = self.con.C, self.abs_.C
        X, Z, BR = self.next_state_maps()
        return (C @ X - H @ Z, C @ BR - H @ self.abs_.B, C @ self.con.E,
                C @ self.con.c - H @ self.abs_.c)

    def next_v_coords(self, V: NormSimulationFunction):
        """``S(x⁺ − P_V z⁺) = S(Lv ξ + Nv v + E w + cv + p)``; returns ``Lv, Nv, cv``."""
        X, Z, BR = self.next_state_maps()
        P = V.P
        return X - P @ Z, BR - P @ self.abs_.B, self.con.c - P @ self.abs_.c

    def split(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return xi[: self.nx], xi[self.nx:]

    def p_bound(self) -> Any:
        return self.con.nonlinearity_bound


def _affine_pair(concrete, abstract, interface) -> _AffinePair | None:
    if (
        concrete.affine is not None
        and abstract.affine is not None
        and isinstance(interface, AffineInterface)
    ):
        return _AffinePair(concrete.affine, abstract.affine, interface)
    return None


def _unconstrained_note(pair: _AffinePair) -> str | None:
    """Directions of ``x − P z`` left free by the ε-set ``‖C x − H z‖ ≤ ε`` (None if none)."""
    O = pair.out_err()
    null = np.eye(O.shape[1]) - np.linalg.pinv(O) @ O
    T = np.hstack([np.eye(pair.nx), -pair.itf.P])
    img = T @ null
    if np.linalg.norm(img) <= 1e-10:
        return None
    u, s, _ = np.linalg.svd(img)
    r = int(np.sum(s > 1e-10 * max(1.0, s[0])))
    dirs = "; ".join(_fmt(u[:, i]) for i in range(r))
    return (
        f"the ε-set ‖h(x) − κ(z)‖ ≤ ε constrains only the output error: x − Pz is unconstrained "
        f"in {r} direction(s) {dirs}"
    )


# ----------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------


def _real(name: str, value: Any) -> float:
    """``float(value)`` with an error naming the argument (booleans are refused)."""
    if isinstance(value, bool):
        raise TypeError(f"argument {name}: expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a number, got {value!r}") from exc


def _check_eps(epsilon: Any) -> float:
    e = _real("epsilon", epsilon)
    if not (math.isfinite(e) and e > 0):
        raise ValueError(f"argument epsilon: the precision must be finite and > 0, got {epsilon!r}")
    return e


def _check_triple(concrete: Any, abstract: Any, interface: Any) -> None:
    if not isinstance(concrete, ConcreteSystem):
        raise TypeError(f"argument concrete: expected a ConcreteSystem, got {type(concrete)}")
    if not isinstance(abstract, AbstractSystem):
        raise TypeError(f"argument abstract: expected an AbstractSystem, got {type(abstract)}")
    check_interface_dims(interface, concrete, abstract)


def _w_bar(concrete: ConcreteSystem, w_bar: Any) -> float:
    exact = concrete.w_bar
    if w_bar is None:
        return exact
    wb = _real("w_bar", w_bar)
    if not (math.isfinite(wb) and wb > 0):
        raise ValueError(f"argument w_bar: must be finite and > 0, got {w_bar!r}")
    if wb < exact - _tol(exact):
        raise ValueError(
            f"argument w_bar: {wb} violates Assumption 2.1, since max_(w∈W) ‖w‖ = {exact:.6g}"
        )
    return wb


def _disturbance_set(concrete: ConcreteSystem, disturbance: str, wb: float) -> Any:
    if disturbance == "ball":
        return Ball(np.zeros(concrete.n_w), wb)
    if disturbance == "W":
        return concrete.W
    raise ValueError(f"argument disturbance: expected 'ball' or 'W', got {disturbance!r}")


def _reading_note(disturbance: str, wb: float) -> str:
    if disturbance == "ball":
        return f"disturbances: all w with ‖w‖ ≤ w̄ = {wb:.6g} (literal reading of (6)/Def. 3.3)"
    return "disturbances: w ∈ W (the set the closed loop sees)"


# ----------------------------------------------------------------------------------------------
# generic counterexample search (sampling + local optimization from seeded starts)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Layout:
    n_x: int
    n_z: int
    n_v: int
    n_w: int

    @property
    def size(self) -> int:
        return self.n_x + self.n_z + self.n_v + self.n_w

    def split(self, th: np.ndarray):
        a, b, c = self.n_x, self.n_x + self.n_z, self.n_x + self.n_z + self.n_v
        return th[..., :a], th[..., a:b], th[..., b:c], th[..., c:]


def _unit_facets(U: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` of a polytope with unit-norm rows, so that ``b_i − a_i·u`` is the Euclidean
    distance of ``u`` to facet ``i`` (the set layer stores rows normalized; duck-typed
    ``A, b`` objects are normalized here)."""
    A = np.asarray(U.A, dtype=float)
    b = np.asarray(U.b, dtype=float).reshape(-1)
    nrm = np.linalg.norm(A, axis=1)
    return A / nrm[:, None], b / nrm


def _set_constraint(S: Any, pts: np.ndarray) -> np.ndarray:
    """Constraint values ``≥ 0`` iff inside (batched over leading axis)."""
    if is_ball(S):
        c = np.asarray(S.center, dtype=float)
        return (float(S.radius) ** 2 - np.sum((pts - c) ** 2, axis=-1))[..., None]
    A, b = _unit_facets(S)
    return b - pts @ A.T


def _search(
    objective: Callable[[np.ndarray], np.ndarray],
    constraints: Callable[[np.ndarray], np.ndarray],
    sampler: Callable[[np.random.Generator, int], np.ndarray],
    *,
    n_samples: int = 4000,
    n_starts: int = 12,
    seed: int = 0,
) -> tuple[float, np.ndarray | None]:
    """Maximize ``objective(θ)`` s.t. ``constraints(θ) ≥ 0`` (both batched): best feasible point."""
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


def _sampler(lay: _Layout, eps: float | None, Vset: Any, Wset: Any, scale: float = 10.0):
    """Seeded candidates: z at several scales, x near z when dimensions agree."""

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


# ----------------------------------------------------------------------------------------------
# evaluation through the real maps (witness confirmation)
# ----------------------------------------------------------------------------------------------


def _out_err(concrete: ConcreteSystem, abstract: AbstractSystem, x, z) -> np.ndarray:
    return np.linalg.norm(concrete.output(x) - abstract.output(z), axis=-1)


def _u_violation(U: Any, u: np.ndarray) -> np.ndarray:
    """Distance-like violation of ``u ∈ U`` (> 0 outside)."""
    return -np.min(_set_constraint(U, u), axis=-1) if is_polytope(U) else (
        np.linalg.norm(u - np.asarray(U.center, dtype=float), axis=-1) - float(U.radius)
    )


def _witness(
    concrete, abstract, interface, x, z, v, w, quantity: str, value_fn, threshold: float,
    eps: float | None, Vset: Any, Wset: Any, note: str = "",
) -> Witness:
    x, z = np.asarray(x, float), np.asarray(z, float)
    v = None if v is None else np.asarray(v, float)
    w = None if w is None else np.asarray(w, float)
    u = None if v is None else interface(v, x, z)
    value = float(value_fn(x, z, v, w, u))
    pre = True
    if eps is not None:
        pre &= float(_out_err(concrete, abstract, x, z)) <= eps + _tol(eps)
    if v is not None and Vset is not None:
        pre &= bool(set_contains(Vset, v, 1e-9))
    if w is not None and Wset is not None:
        pre &= bool(set_contains(Wset, w, 1e-9))
    ok = pre and value > threshold + _tol(threshold)
    return Witness(x, z, v, w, u, quantity, value, threshold, bool(ok), note)


# ----------------------------------------------------------------------------------------------
# Definition 3.1: admissibility
# ----------------------------------------------------------------------------------------------


def check_admissibility(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    epsilon: float,
    *,
    n_starts: int = 12,
    seed: int = 0,
) -> CheckReport:
    """Def. 3.1 (first bullet): ``u_v(v, x, z) ∈ U`` for all ``(x, z)`` with
    ``‖h(x) − κ(z)‖ ≤ ε`` and all ``v ∈ U′`` (= ``abstract.V``).

    Exact for affine pairs: for a polytope ``U`` the supremum of every facet functional is a sum
    of support functions (reported per facet: for a box, the worst-case input per component); for
    a ball ``U`` the worst-case ``‖u − c_U‖`` is bracketed (see :func:`max_norm`). Otherwise a
    counterexample search. See the module docstring for the second bullet.
    """
    _check_triple(concrete, abstract, interface)
    eps = _check_eps(epsilon)
    U, Vs = concrete.U, abstract.V
    name = "admissibility (Def. 3.1)"
    notes = [
        "second bullet read along closed-loop trajectories (u = u_v): follows from this check "
        "plus the one-step relation (ε-set invariant), by induction"
    ]
    pair = _affine_pair(concrete, abstract, interface)

    def viol(x, z, v, w, u):
        return _u_violation(U, u)

    if pair is None:
        return _admissibility_search(concrete, abstract, interface, eps, name, notes, n_starts,
                                     seed)
    un = _unconstrained_note(pair)
    if un:
        notes.append(un)
    R, L = interface.stacked()
    terms = [_Term("xi", L, "cyl", M=pair.out_err(), eps=eps), _Term("v", R, "set", S=Vs)]
    details: list[tuple[str, float]] = []
    for i in range(concrete.n_u):
        e_i = np.eye(concrete.n_u)[i]
        sup_i = max(max_linear(terms, e_i)[0], max_linear(terms, -e_i)[0])
        details.append((f"worst-case |u_{i + 1}|", sup_i))
    if is_polytope(U):
        A, b = _unit_facets(U)
        worst, worst_pts, worst_i = -math.inf, None, 0
        for i, (a, b_i) in enumerate(zip(A, b, strict=True)):
            val, pts = max_linear(terms, a)
            details.append((f"sup a_{i}·u (a_{i} = {_fmt(a)}, b = {b_i:.6g})", val))
            if val - b_i > worst:
                worst, worst_pts, worst_i = val - b_i, pts, i
        ns = max_norm(terms)
        if math.isfinite(ns.upper):
            details.append(("worst-case ‖u‖ (attained)", ns.lower))
        if not math.isfinite(worst):
            return _unbounded_admissibility(concrete, abstract, interface, pair, worst_pts, eps,
                                            name, notes, viol)
        thr = 0.0
        val = worst
        if val <= thr + _tol(float(np.max(np.abs(b)))):
            return CheckReport(
                name, Verdict.CERTIFIED, val, thr, thr - val, "exact",
                "max over facets of (sup a_i·u − b_i) by support functions of the ε-set and U′",
                details=tuple(details), notes=tuple(notes),
            )
        x, z = pair.split(worst_pts["xi"])
        wit = _witness(concrete, abstract, interface, x, z, worst_pts["v"], None,
                       f"facet {worst_i} violation a·u − b", viol, 0.0, eps, Vs, None)
        return CheckReport(
            name, Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE, val, thr,
            thr - val, "exact", "support-function maximizer of the worst facet", wit,
            details=tuple(details), notes=tuple(notes),
        )
    c = np.asarray(U.center, dtype=float)
    r = float(U.radius)
    ns = max_norm([*terms, _Term("c", np.eye(concrete.n_u), "point", c=-c)])
    if ns.unbounded is not None:
        return _unbounded_admissibility(concrete, abstract, interface, pair,
                                        {ns.unbounded[0]: ns.unbounded[1]}, eps, name, notes, viol)
    details.append(("worst-case ‖u − c_U‖ (attained)", ns.lower))
    details.append(("worst-case ‖u − c_U‖ (upper bound)", ns.upper))
    kind = "exact" if ns.exact else "bracketed (sound upper bound)"
    if ns.upper <= r + _tol(r):
        return CheckReport(name, Verdict.CERTIFIED, ns.upper, r, r - ns.upper, kind, ns.method,
                           lower=ns.lower, upper=ns.upper, details=tuple(details),
                           notes=tuple(notes))
    x, z = pair.split(ns.points["xi"])

    def dist(x, z, v, w, u):
        return np.linalg.norm(u - c)

    wit = _witness(concrete, abstract, interface, x, z, ns.points["v"], None, "‖u − c_U‖", dist,
                   r, eps, Vs, None)
    verdict = Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE
    return CheckReport(name, verdict, ns.lower if wit.confirmed else ns.upper, r,
                       r - (ns.lower if wit.confirmed else ns.upper), kind, ns.method, wit,
                       ns.lower, ns.upper, tuple(details), tuple(notes))


def _unbounded_report(name: str, pair: _AffinePair, xi0: np.ndarray,
                      witness_at: Callable[[np.ndarray, np.ndarray], Witness], threshold: float,
                      evidence: str, notes) -> CheckReport:
    """The supremum is infinite along the ε-set direction ``ξ₀``: walk out (``2^k ξ₀``,
    ``k < 80``) until ``witness_at(x, z)`` is confirmed by re-evaluation."""
    for k in range(80):
        x, z = pair.split((2.0**k) * xi0)
        wit = witness_at(x, z)
        if wit.confirmed:
            break
    return CheckReport(name, Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE,
                       math.inf, threshold, -math.inf, "exact (unbounded)", evidence, wit,
                       notes=tuple(notes))


def _unbounded_admissibility(concrete, abstract, interface, pair, pts, eps, name, notes, viol):
    v0 = _center_point(abstract.V)

    def witness_at(x, z):
        return _witness(concrete, abstract, interface, x, z, v0, None, "a·u − b (U violation)",
                        viol, 0.0, eps, abstract.V, None,
                        "the ε-set is unbounded in a direction that moves u")

    return _unbounded_report(name, pair, pts["xi"], witness_at, 0.0,
                             "u_v is unbounded over the ε-set", notes)


def _admissibility_search(concrete, abstract, interface, eps, name, notes, n_starts, seed):
    lay = _Layout(concrete.n_x, abstract.n_z, abstract.n_v, 0)
    U, Vs = concrete.U, abstract.V

    def obj(th):
        x, z, v, _ = lay.split(th)
        return _u_violation(U, interface(v, x, z))

    def cons(th):
        x, z, v, _ = lay.split(th)
        e = eps**2 - np.sum((concrete.output(x) - abstract.output(z)) ** 2, axis=-1)
        return np.concatenate([e[..., None], _set_constraint(Vs, v)], axis=-1)

    best, th = _search(obj, cons, _sampler(lay, eps, Vs, None), n_starts=n_starts, seed=seed)
    return _search_report(concrete, abstract, interface, name, best, th, lay, 0.0,
                          "U violation (distance outside U)",
                          lambda x, z, v, w, u: _u_violation(U, u), eps, Vs, None, notes)


def _search_report(concrete, abstract, interface, name, best, th, lay, thr, quantity, value_fn,
                   eps, Vs, Ws, notes):
    notes = [*notes, "no exploitable affine structure: counterexample search only"]
    if th is not None and best > thr + _tol(thr):
        x, z, v, w = lay.split(th)
        wit = _witness(concrete, abstract, interface, x, z, v if lay.n_v else None,
                       w if lay.n_w else None, quantity, value_fn, thr, eps, Vs, Ws)
        if wit.confirmed:
            return CheckReport(name, Verdict.FALSIFIED, wit.value, thr, thr - wit.value,
                               "attained by witness", "sampling + SLSQP from seeded starts", wit,
                               notes=tuple(notes))
    return CheckReport(name, Verdict.INCONCLUSIVE, best, thr, thr - best, "search (lower bound)",
                       "sampling + SLSQP from seeded starts found no violation",
                       notes=tuple(notes))


# ----------------------------------------------------------------------------------------------
# Definition 3.3: the relation, checked directly
# ----------------------------------------------------------------------------------------------


def check_relation(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    epsilon: float,
    *,
    disturbance: str = "ball",
    w_bar: float | None = None,
    n_starts: int = 12,
    seed: int = 0,
) -> CompositeReport:
    """Def. 3.3 directly, with the interface supplying the ``u`` of item (ii).

    Parts: (i) every ``x₀`` has a ``z₀`` with ``‖h(x₀) − κ(z₀)‖ ≤ ε``; (ii-a) ``u_v ∈ U`` over the
    ε-set (:func:`check_admissibility`); (ii-b) ``sup ‖h(f(x, u_v, w)) − κ(g(z, v))‖ ≤ ε`` over the
    ε-set, ``U′`` and the disturbances (``‖w‖ ≤ w̄`` or ``w ∈ W``). A FALSIFIED (ii-b) refutes
    this interface as the witness of Def. 3.3 (ii); another ``u ∈ U`` might still exist.
    """
    _check_triple(concrete, abstract, interface)
    eps = _check_eps(epsilon)
    wb = _w_bar(concrete, w_bar)
    Ws = _disturbance_set(concrete, disturbance, wb)
    notes = (_reading_note(disturbance, wb),)
    parts = [
        _relation_item_i(concrete, abstract, eps),
        check_admissibility(concrete, abstract, interface, eps, n_starts=n_starts, seed=seed),
        _relation_item_ii(concrete, abstract, interface, eps, Ws, notes, n_starts, seed),
    ]
    return _composite(f"relation Σ′ ⪯ Σ with ε = {eps:g} (Def. 3.3, u = u_v)", parts, notes)


def _relation_item_i(concrete, abstract, eps) -> CheckReport:
    name = "Def. 3.3 (i): ∀x₀ ∃z₀ with ‖h(x₀) − κ(z₀)‖ ≤ ε"
    if concrete.affine is not None and abstract.affine is not None:
        C, H = concrete.affine.C, abstract.affine.C
        res = C - H @ (np.linalg.pinv(H) @ C)
        gap = float(np.linalg.norm(res, 2))
        if gap <= 1e-10 * max(1.0, float(np.linalg.norm(C))):
            return CheckReport(name, Verdict.CERTIFIED, 0.0, eps, eps, "exact",
                               "range(C) ⊆ range(H): z₀ = H⁺ C x₀ gives zero output error")
        _, _, vt = np.linalg.svd(res)
        x0 = vt[0] * (2 * eps / gap)
        z0 = np.linalg.pinv(H) @ C @ x0
        err = float(np.linalg.norm(res @ x0))
        wit = Witness(x0, z0, None, None, None, "min_z ‖h(x₀) − κ(z)‖", err, eps, err > eps,
                      "z₀ = H⁺ C x₀ is the least-squares minimizer")
        return CheckReport(name, Verdict.FALSIFIED, err, eps, eps - err, "exact",
                           "range(C) ⊄ range(H)", wit)
    if abstract.affine is not None:
        H = abstract.affine.C
        if np.linalg.matrix_rank(H) == H.shape[0]:
            return CheckReport(name, Verdict.CERTIFIED, 0.0, eps, eps, "exact",
                               "κ(z) = H z with H of full row rank: z₀ = H⁺ h(x₀) gives "
                               "κ(z₀) = h(x₀) for any output map h")
    return CheckReport(name, Verdict.INCONCLUSIVE, math.nan, eps, math.nan, "not checked",
                       "non-affine output maps: item (i) needs a global search over z₀",
                       notes=("the paper assumes it without loss of generality",))


def _relation_item_ii(concrete, abstract, interface, eps, Ws, notes, n_starts, seed):
    name = "Def. 3.3 (ii): sup ‖h(x⁺) − κ(z⁺)‖ ≤ ε"
    Vs = abstract.V
    quantity = "‖h(x⁺) − κ(z⁺)‖"

    def nxt(x, z, v, w, u):
        return np.linalg.norm(
            concrete.output(concrete.step(x, u, w)) - abstract.output(abstract.step(z, v)),
            axis=-1,
        )

    lay = _Layout(concrete.n_x, abstract.n_z, abstract.n_v, concrete.n_w)

    def obj(th):
        x, z, v, w = lay.split(th)
        return nxt(x, z, v, w, interface(v, x, z))

    def cons(th):
        x, z, v, w = lay.split(th)
        e = eps**2 - np.sum((concrete.output(x) - abstract.output(z)) ** 2, axis=-1)
        return np.concatenate([e[..., None], _set_constraint(Vs, v), _set_constraint(Ws, w)],
                              axis=-1)

    pair = _affine_pair(concrete, abstract, interface)
    if pair is None:
        best, th = _search(obj, cons, _sampler(lay, eps, Vs, Ws), n_starts=n_starts, seed=seed)
        return _search_report(concrete, abstract, interface, name, best, th, lay, eps, quantity,
                              nxt, eps, Vs, Ws, notes)
    L, N, CE, c0 = pair.next_output_error()
    terms = [
        _Term("xi", L, "cyl", M=pair.out_err(), eps=eps),
        _Term("v", N, "set", S=Vs),
        _Term("w", CE, "set", S=Ws),
        _Term("c", np.eye(L.shape[0]), "point", c=c0),
    ]
    nonlin = pair.p_bound() is not None
    if nonlin:
        terms.append(_Term("p", concrete.affine.C, "set", S=pair.p_bound()))
    extra_notes = list(notes)
    un = _unconstrained_note(pair)
    if un:
        extra_notes.append(un)
    ns = max_norm(terms, seed)
    if ns.unbounded is not None:
        v0, w0 = _center_point(Vs), _zero_or_center(Ws)

        def witness_at(x, z):
            return _witness(concrete, abstract, interface, x, z, v0, w0, quantity, nxt, eps, eps,
                            Vs, Ws, "the ε-set is unbounded in a direction that moves the error")

        return _unbounded_report(name, pair, ns.unbounded[1], witness_at, eps,
                                 "next output error unbounded over the ε-set", extra_notes)
    if nonlin:
        extra_notes.append("p(x) bounded by its set and treated as an independent disturbance "
                           "(sound upper bound; exact if p attains its bound for every error)")
    kind = "exact" if ns.exact else "bracketed (sound upper bound)"
    if nonlin:
        kind = "sound upper bound"
    if ns.upper <= eps + _tol(eps):
        lower = ns.lower
        if nonlin:  # what the real p attains: search started near the bound's maximizer
            lower, _ = _search(obj, cons, _sampler(lay, eps, Vs, Ws), n_samples=2000,
                               n_starts=max(4, n_starts // 2), seed=seed)
            extra_notes.append(f"largest error attained with the real p(x) (search): {lower:.6g}")
        return CheckReport(name, Verdict.CERTIFIED, ns.upper, eps, eps - ns.upper, kind,
                           ns.method, lower=lower, upper=ns.upper, notes=tuple(extra_notes))
    x, z = pair.split(ns.points["xi"])
    wit = _witness(concrete, abstract, interface, x, z, ns.points["v"], ns.points["w"], quantity,
                   nxt, eps, eps, Vs, Ws)
    if not wit.confirmed:  # nonlinearity: the bound's maximizer is not realizable; search
        best, th = _search(obj, cons, _sampler(lay, eps, Vs, Ws), n_starts=n_starts, seed=seed)
        rep = _search_report(concrete, abstract, interface, name, best, th, lay, eps, quantity,
                             nxt, eps, Vs, Ws, extra_notes)
        return CheckReport(rep.name, rep.verdict, rep.value, eps, rep.margin, rep.bound_kind,
                           rep.evidence + f"; the sound upper bound {ns.upper:.6g} exceeds ε",
                           rep.witness, rep.value, ns.upper, notes=rep.notes)
    return CheckReport(name, Verdict.FALSIFIED, wit.value, eps, eps - wit.value, kind, ns.method,
                       wit, ns.lower, ns.upper, notes=tuple(extra_notes))


def _center_point(S: Any) -> np.ndarray:
    """A point of ``S``: the centre of a ball, the mean of a polytope's vertices."""
    if is_ball(S):
        return np.asarray(S.center, dtype=float)
    return set_extreme_points(S).mean(axis=0)


def _zero_or_center(S: Any) -> np.ndarray:
    """``0`` if it lies in ``S`` (the neutral disturbance), else :func:`_center_point`."""
    zero = np.zeros(S.dim)
    return zero if bool(set_contains(S, zero)) else _center_point(S)


# ----------------------------------------------------------------------------------------------
# Definition 3.2: robust simulation function
# ----------------------------------------------------------------------------------------------


def _k_ratio_check(k: LinearK | KFunction, ratio: float, upper: bool) -> tuple[bool, float, str]:
    """Does ``k(s) ≥ ratio·s`` (upper) / ``k(s) ≤ ratio·s`` (lower) hold for all ``s ≥ 0``?"""
    if isinstance(k, LinearK):
        ok = k.slope >= ratio - _tol(ratio) if upper else k.slope <= ratio + _tol(ratio)
        return ok, 1.0, "exact (linear K∞ function)"
    s = np.logspace(-6, 6, 2001)
    gap = k(s) - ratio * s if upper else ratio * s - k(s)
    i = int(np.argmin(gap))
    return bool(gap[i] >= -_tol(ratio * s[i])), float(s[i]), "checked on 2001 values of s"


def _spectral_ratio(num: np.ndarray, den: np.ndarray) -> tuple[float, np.ndarray | None]:
    """``sup ‖num ξ‖ / ‖den ξ‖`` (∞ with a kernel witness when ker den ⊄ ker num)."""
    denp = np.linalg.pinv(den)
    null = np.eye(den.shape[1]) - denp @ den
    leak = num @ null
    if np.linalg.norm(leak) > 1e-10 * max(1.0, float(np.linalg.norm(num))):
        _, _, vt = np.linalg.svd(leak)
        xi = null @ vt[0]
        return math.inf, xi / np.linalg.norm(xi)
    G = num @ denp
    if not np.any(G):
        return 0.0, None
    _, s, vt = np.linalg.svd(G)
    xi = denp @ vt[0]
    return float(s[0]), xi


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
    """
    _check_triple(concrete, abstract, interface)
    al, au, sg = (as_kinf(alpha_lower, "alpha_lower"), as_kinf(alpha_upper, "alpha_upper"),
                  as_kinf(sigma, "sigma"))
    g = _real("gamma", gamma)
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
    wb = _w_bar(concrete, w_bar)
    pair = _affine_pair(concrete, abstract, interface)
    lump = reading == "lumped"
    if lump and pair is None:
        raise ValueError("argument reading: 'lumped' needs affine dynamics (AffineDynamics) for "
                         "Σ and Σ′ and an AffineInterface")
    notes = [_reading_note(disturbance, wb), f"reading of (6): {reading}"]
    if lump:
        pb = pair.p_bound()
        sup_p = set_max_norm(pb) if pb is not None else 0.0
        wbl = float(np.linalg.norm(pair.con.E, 2)) * wb + sup_p
        notes.append(f"lumped disturbance d = Ew + p(x), w̄′ = ‖E‖·w̄ + sup‖p‖ = "
                     f"{np.linalg.norm(pair.con.E, 2):.6g}·{wb:.6g} + {sup_p:.6g} = {wbl:.6g}")
    parts = [
        _check_ineq5(concrete, abstract, V, al, au, pair, n_starts, seed),
        _check_ineq6(concrete, abstract, interface, V, sg, g, pair, disturbance, wb, lump,
                     n_starts, seed),
    ]
    return _composite("robust simulation function (Def. 3.2)", parts, tuple(notes))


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
        err0 = float(_out_err(concrete, abstract, x, z))
        scale = s / err0 if err0 > 0 else s / max(float(V(x, z)), 1e-300)
        x, z = x * scale, z * scale
        err, val = float(_out_err(concrete, abstract, x, z)), float(V(x, z))
        if not ok_u:
            q, lhs, rhs = "V − ᾱ(‖h − κ‖)", val, float(au(err))
        else:
            q, lhs, rhs = "α̲(‖h − κ‖) − V", float(al(err)), val
        wit = Witness(x, z, None, None, None, q, lhs - rhs, 0.0, lhs - rhs > _tol(rhs))
        return CheckReport(name, Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE,
                           lhs - rhs, 0.0, rhs - lhs, "exact", "SVD of the two linear maps", wit,
                           details=details)
    lay = _Layout(concrete.n_x, abstract.n_z, 0, 0)

    def obj(th):
        x, z, _, _ = lay.split(th)
        e = _out_err(concrete, abstract, x, z)
        vv = np.asarray(V(x, z), dtype=float)
        return np.maximum(vv - au(e), al(e) - vv)

    best, th = _search(obj, lambda th: np.zeros((th.shape[0], 1)), _sampler(lay, None, None, None),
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
    Ws = _disturbance_set(concrete, disturbance, wb)
    Vs = abstract.V
    norm_v = isinstance(V, NormSimulationFunction)

    def lhs_minus_rhs(x, z, v, w, u):
        xn = concrete.step(x, u, w)
        zn = abstract.step(z, v)
        return V(xn, zn) - rate * V(x, z) - sg(np.linalg.norm(w, axis=-1))

    if pair is None or not norm_v:
        lay = _Layout(concrete.n_x, abstract.n_z, abstract.n_v, concrete.n_w)

        def obj(th):
            x, z, v, w = lay.split(th)
            return lhs_minus_rhs(x, z, v, w, interface(v, x, z))

        def cons(th):
            _, _, v, w = lay.split(th)
            return np.concatenate([_set_constraint(Vs, v), _set_constraint(Ws, w)], axis=-1)

        best, th = _search(obj, cons, _sampler(lay, None, Vs, Ws), n_starts=n_starts, seed=seed)
        return _search_report(concrete, abstract, interface, name, best, th, lay, 0.0,
                              "V⁺ − (1−γ)V − σ(‖w‖)", lhs_minus_rhs, None, Vs, Ws, [])
    S = V.S
    T = S @ np.hstack([np.eye(V.n_x), -V.P])
    Lv, Nv, cv = pair.next_v_coords(V)
    E = pair.con.E
    nx = pair.nx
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
        s = np.linspace(0, wb if not lump else _lumped_wbar(pair, wb), 2001)[1:]
        ok_b = bool(np.all(gain * s <= sg(s) + TOL))
        how_b = "σ checked on 2000 values of s ≤ w̄"
    # (c) offsets at V = 0: S(Nv v + cv [+ p(x)]) must vanish
    off_terms = [_Term("v", S @ Nv, "set", S=Vs), _Term("c", S, "point", c=cv)]
    off = max_norm(off_terms, seed)
    details.append(("sup ‖S(N v + c)‖ over U′ (offset at V = 0)", off.lower))
    p_off = 0.0
    p_x = None
    if not lump and pb is not None:
        p_off, p_x = _search_p_on_level_zero(pair, V, seed)
        details.append(("sup ‖S p(x)‖ found on {V = 0}", p_off))
    fail_a = rho > rate + _tol(rate)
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
    # build a confirmed witness: (x, z, v, w, why)
    zero_w = np.zeros(concrete.n_w)
    v_mid = _center_point(Vs)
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
        wit = _witness(concrete, abstract, interface, x0, z0, v0, w0,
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


def _lumped_wbar(pair: _AffinePair, wb: float) -> float:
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


def _search_p_on_level_zero(pair: _AffinePair, V: NormSimulationFunction, seed: int):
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


# ----------------------------------------------------------------------------------------------
# Theorem 3.1
# ----------------------------------------------------------------------------------------------


def check_theorem31(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    V: NormSimulationFunction | Callable,
    alpha_lower: KLike,
    alpha_upper: KLike,
    sigma: KLike,
    gamma: float,
    epsilon: float,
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
    """
    _check_triple(concrete, abstract, interface)
    eps = _check_eps(epsilon)
    rsf = check_simulation_function(concrete, abstract, interface, V, alpha_lower, alpha_upper,
                                    sigma, gamma, reading=reading, disturbance=disturbance,
                                    w_bar=w_bar, n_starts=n_starts, seed=seed)
    al, au, sg = (as_kinf(alpha_lower, "alpha_lower"), as_kinf(alpha_upper, "alpha_upper"),
                  as_kinf(sigma, "sigma"))
    wb = _w_bar(concrete, w_bar)
    if reading == "lumped":
        wb = _lumped_wbar(_affine_pair(concrete, abstract, interface), wb)
    a_eps, A_eps, s_w = float(al(eps)), float(au(eps)), float(sg(wb))
    cond_i = CheckReport(
        "(i) w̄ < σ⁻¹(α̲(ε)), i.e. σ(w̄) < α̲(ε)",
        Verdict.CERTIFIED if s_w < a_eps else Verdict.FALSIFIED, s_w, a_eps, a_eps - s_w,
        "exact (scalar)", f"σ(w̄) = σ({wb:.6g}) = {s_w:.6g}, α̲(ε) = {a_eps:.6g}",
    )
    adm = check_admissibility(concrete, abstract, interface, eps, n_starts=n_starts, seed=seed)
    lo = 1.0 - (a_eps - s_w) / A_eps
    g = float(gamma)
    ok3 = lo <= g + TOL and g <= 1.0 + TOL
    cond_iii = CheckReport(
        "(iii) inequality (7): 1 − (α̲(ε) − σ(w̄))/ᾱ(ε) ≤ γ ≤ 1",
        Verdict.CERTIFIED if ok3 else Verdict.FALSIFIED, lo, g, g - lo, "exact (scalar)",
        f"lower end {lo:.6g}, γ = {g:.6g}",
    )
    notes = (f"w̄ used: {wb:.6g} ({reading} reading)",)
    return _composite(f"Theorem 3.1 with ε = {eps:g}", [rsf, cond_i, adm, cond_iii], notes)


# ----------------------------------------------------------------------------------------------
# literal reading of Def. 3.1 (second bullet)
# ----------------------------------------------------------------------------------------------


def literal_admissibility_witness(
    concrete: ConcreteSystem, abstract: AbstractSystem, interface: Interface, epsilon: float,
) -> Witness:
    """A one-step counterexample to the *literal* second bullet of Def. 3.1.

    Start at ``x₀ = z₀ = 0`` (in ``X₀``), apply an arbitrary ``u₀ ∈ U`` (the extreme point of
    ``U`` farthest from 0), ``v₀`` = the centre of ``U′`` and ``w₀ = 0`` (or the centre of ``W``);
    then check ``u_v(v₁, x₁, z₁) ∈ U`` for the centre ``v₁`` of ``U′``. Returns the witness
    (``confirmed`` says whether it violates).
    """
    _check_triple(concrete, abstract, interface)
    eps = _check_eps(epsilon)
    U = concrete.U
    n_u = concrete.n_u
    if is_ball(U):
        d = np.zeros(n_u)
        d[0] = 1.0
        u0 = set_support_points(U, d[None, :])[0]
    else:
        Vt = set_extreme_points(U)
        u0 = Vt[int(np.argmax(np.linalg.norm(Vt, axis=1)))]
    v0 = _center_point(abstract.V)
    w0 = _zero_or_center(concrete.W)
    x0 = np.zeros(concrete.n_x)
    z0 = np.zeros(abstract.n_z)
    x1 = concrete.step(x0, u0, w0)
    z1 = abstract.step(z0, v0)
    u1 = interface(v0, x1, z1)
    val = float(_u_violation(U, u1))
    return Witness(x1, z1, v0, None, u1, "distance of u₁ outside U", val, 0.0,
                   val > TOL and float(_out_err(concrete, abstract, x0, z0)) <= eps,
                   f"after x₀ = z₀ = 0, u₀ = {_fmt(u0)} ∈ U, v₀ = {_fmt(v0)}, w₀ = {_fmt(w0)}")


# ----------------------------------------------------------------------------------------------
# the paper's two examples (systems only; reports in hierstl.design)
# ----------------------------------------------------------------------------------------------


def example41_systems(
    K: Any = 2.5, u_prime_radius: float = 3.95
) -> tuple[ConcreteSystem, AbstractSystem, AffineInterface]:
    """Example 4.1: ``x⁺ = 3x + u + w`` in ``R²``, ``U = {‖u‖ ≤ 5.2}``, ``W = {‖w‖ ≤ 0.2}``,
    ``Σ′: z⁺ = 3z + v``, ``U′ = {‖v‖ ≤ 3.95}``, ``u = v − 2.5(x − z)``, ``τ_k = k``."""
    I2 = np.eye(2)
    con = ConcreteSystem.from_affine(AffineDynamics(A=3 * I2, B=I2), Ball(np.zeros(2), 5.2),
                                     Ball(np.zeros(2), 0.2), 1.0)
    abs_ = AbstractSystem.from_affine(AffineDynamics(A=3 * I2, B=I2),
                                      Ball(np.zeros(2), float(u_prime_radius)), 1.0)
    return con, abs_, paper_interface(K, 2)


#: Section V's drift matrix and the paper's interface gain.
SECTION5_A = _readonly(np.array([[1.0, 0.01], [0.0, 1.0]]))
SECTION5_K = _readonly(np.array([[2.0, 0.01], [0.01, 2.0]]))


def _section5_p(x: np.ndarray) -> np.ndarray:
    return 0.1 * np.sin(x)


def section5_systems(
    K: Any = None, u_prime_half_width: float = 2.2
) -> tuple[ConcreteSystem, AbstractSystem, AffineInterface]:
    """Section V: ``x⁺ = [[1, .01], [0, 1]] x + 0.5 u + 0.1 sin(x) + w``, ``U = [−3.5, 3.5]²``,
    ``W = [−0.2, 0.2]²``, ``τ = 0.5 s``; ``Σ′₁: z⁺ = A z + 0.5 v``, ``U′ = [−2.2, 2.2]²``,
    ``u = v − [[2, .01], [.01, 2]](x − z)``."""
    B = 0.5 * np.eye(2)
    dyn = AffineDynamics(A=SECTION5_A, B=B, nonlinearity=_section5_p,
                         nonlinearity_bound=Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    con = ConcreteSystem.from_affine(dyn, Polytope.box([-3.5, -3.5], [3.5, 3.5]),
                                     Polytope.box([-0.2, -0.2], [0.2, 0.2]), 0.5)
    h = float(u_prime_half_width)
    abs_ = AbstractSystem.from_affine(AffineDynamics(A=SECTION5_A, B=B),
                                      Polytope.box([-h, -h], [h, h]), 0.5)
    return con, abs_, paper_interface(SECTION5_K if K is None else K)
