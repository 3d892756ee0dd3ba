"""Concrete and abstract systems of the hierarchy (Eqs. (1) and (3) of Yu & Dimarogonas).

* :class:`ConcreteSystem` — Σ: ``x⁺ = f(x, u, w)``, ``y = h(x)``, ``u ∈ U``, ``w ∈ W`` (Eq. 1),
  sampled at ``τ_k`` (a period, ``τ_k = period·k``, or an explicit increasing array of times).
* :class:`AbstractSystem` — Σ′: ``z⁺ = g(z, v)``, ``q = κ(z)``, ``v ∈ U′`` (Eq. 3). Σ′ may have a
  different (lower) state dimension; only the output space ``R^{n_y}`` is shared.
* :class:`AffineDynamics` — the structured case ``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x``
  with an optional nonlinearity ``p`` and a set ``nonlinearity_bound`` that contains ``p(x)`` for
  every ``x`` (Section V: ``p(x) = 0.1 sin(x) ∈ [−0.1, 0.1]²``). The relation checks of
  :mod:`hierstl.relation` are exact (or sound bounds) exactly when this structure is available.

All maps are *batched*: they act on arrays whose last axis is the state/input/disturbance and
whose leading axes are arbitrary. Simulation is vectorized over runs (many disturbance
realizations at once) and loops over time only.

The module also hosts small helpers on the set types of :mod:`hierstl.sets` (``Polytope``,
``Ball``, ``PolytopeUnion``) used by this layer and the ones above it (support functions,
support points, vertices, membership, sampling). They call the set layer's public API
(``support``, ``contains``, ``vertices``, ``bounds``, ``is_empty``, ``is_bounded``,
``Ball.sample``); objects that merely carry ``A, b`` or ``center, radius`` are converted by
:func:`as_set`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hierstl.sets import Ball, Polytope, PolytopeUnion

__all__ = [
    "AbstractSystem",
    "AbstractTrajectory",
    "AffineDynamics",
    "ConcreteSystem",
    "DISTURBANCE_KINDS",
    "Trajectory",
    "as_set",
    "check_compact_set",
    "is_ball",
    "is_polytope",
    "sample_disturbances",
    "sample_set",
    "set_contains",
    "set_dimension",
    "set_extreme_points",
    "set_max_norm",
    "set_support",
    "set_support_points",
    "validate_disturbances",
]

#: Disturbance models understood by :func:`sample_disturbances`.
DISTURBANCE_KINDS = ("uniform", "extreme", "zero")

SetLike = Any  # a hierstl.sets.Polytope or Ball (or an object with A, b / center, radius)
BatchMap = Callable[..., np.ndarray]


# ----------------------------------------------------------------------------------------------
# array validation
# ----------------------------------------------------------------------------------------------


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


def _matrix(name: str, value: Any, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    try:
        m = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a numeric matrix, got {value!r}") from exc
    if m.ndim == 0 and rows is not None and cols is not None and rows == cols:
        m = float(m) * np.eye(rows)
    if m.ndim == 1 and cols == 1:
        m = m[:, None]
    if m.ndim != 2:
        raise ValueError(f"argument {name}: expected a 2-D matrix, got shape {m.shape}")
    if rows is not None and m.shape[0] != rows:
        raise ValueError(f"argument {name}: expected {rows} rows, got shape {m.shape}")
    if cols is not None and m.shape[1] != cols:
        raise ValueError(f"argument {name}: expected {cols} columns, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"argument {name}: contains NaN or infinite entries")
    return _readonly(m)


def _vector(name: str, value: Any, dim: int | None = None) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a numeric vector, got {value!r}") from exc
    if v.ndim == 0 and dim is not None:
        v = np.full(dim, float(v))
    if v.ndim != 1:
        raise ValueError(f"argument {name}: expected a 1-D vector, got shape {v.shape}")
    if dim is not None and v.shape[0] != dim:
        raise ValueError(f"argument {name}: expected length {dim}, got {v.shape[0]}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"argument {name}: contains NaN or infinite entries")
    return _readonly(v)


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"argument {name}: expected a positive integer, got {value!r}")
    return int(value)


def _batch(name: str, value: Any, dim: int) -> np.ndarray:
    """Validate a batched array whose last axis has length ``dim``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument {name}: expected a numeric array, got {type(value)}") from exc
    if a.ndim == 0 or a.shape[-1] != dim:
        raise ValueError(
            f"argument {name}: expected last axis of length {dim}, got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"argument {name}: non-finite entry at index {tuple(int(i) for i in bad)}")
    return a


def _check_map_output(
    name: str, out: Any, shape: tuple[int, ...], finite: bool = True
) -> np.ndarray:
    try:
        out = np.asarray(out, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} returned {type(out).__name__}, not a numeric array") from exc
    if out.shape != shape:
        raise ValueError(f"{name} returned an array of shape {out.shape}, expected {shape}")
    if finite and not np.all(np.isfinite(out)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(out))[0])
        raise ValueError(f"{name} returned a non-finite value at index {bad}")
    return out


def _broadcast(names: str, *arrays: np.ndarray) -> tuple[int, ...]:
    """Common batch shape of ``arrays`` (last axis excluded); error naming the arguments."""
    try:
        return np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        shapes = ", ".join(str(a.shape[:-1]) for a in arrays)
        raise ValueError(f"arguments {names}: batch shapes {shapes} do not broadcast") from None


def _rng(seed: Any) -> np.random.Generator:
    """``numpy.random.default_rng(seed)`` with an error naming the argument."""
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"argument seed: expected None, a non-negative integer or a numpy Generator, got "
            f"{seed!r}"
        ) from exc


# ----------------------------------------------------------------------------------------------
# helpers on the set types of hierstl.sets (Polytope / Ball / PolytopeUnion)
# ----------------------------------------------------------------------------------------------


def is_ball(S: SetLike) -> bool:
    """Whether ``S`` is a Euclidean ball (a :class:`~hierstl.sets.Ball`, or any object with
    ``center`` and ``radius``)."""
    return isinstance(S, Ball) or (hasattr(S, "center") and hasattr(S, "radius"))


def is_polytope(S: SetLike) -> bool:
    """Whether ``S`` is an H-polytope (a :class:`~hierstl.sets.Polytope`, or any object with
    ``A`` and ``b``)."""
    return isinstance(S, Polytope) or (hasattr(S, "A") and hasattr(S, "b") and not is_ball(S))


def as_set(S: SetLike, name: str = "set", unions: bool = False) -> Polytope | Ball | PolytopeUnion:
    """``S`` as a set of :mod:`hierstl.sets` (duck-typed ``A, b`` / ``center, radius`` objects
    are converted); a clear error naming ``name`` for anything else.

    Parameters
    ----------
    S
        A Polytope or Ball (or, with ``unions=True``, a PolytopeUnion).
    name
        The argument name used in error messages.
    unions
        Whether a :class:`~hierstl.sets.PolytopeUnion` is acceptable.
    """
    if isinstance(S, Polytope | Ball) or (unions and isinstance(S, PolytopeUnion)):
        return S
    try:
        if is_ball(S):
            return Ball(S.center, S.radius)
        if is_polytope(S):
            return Polytope(S.A, S.b)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"argument {name}: {exc}") from exc
    kinds = "Polytope, Ball or PolytopeUnion" if unions else "Polytope or Ball"
    raise TypeError(f"argument {name}: expected a hierstl.sets {kinds}, got {type(S).__name__}")


def set_dimension(S: SetLike, name: str = "set") -> int:
    """Ambient dimension of a Polytope or Ball; clear error for anything else."""
    return as_set(S, name).dim


def check_compact_set(S: SetLike, name: str, dim: int | None = None) -> None:
    """Raise a clear error unless ``S`` is a non-empty compact Polytope/Ball of dimension ``dim``.

    Emptiness and boundedness are decided by the set layer (``is_empty``, ``is_bounded``); an
    unbounded coordinate direction ``±e_i`` is named in the error.
    """
    S = as_set(S, name)
    if dim is not None and S.dim != dim:
        raise ValueError(f"argument {name}: set has dimension {S.dim}, expected {dim}")
    if isinstance(S, Ball):  # the Ball constructor guarantees a finite centre and radius >= 0
        return
    if S.is_empty():
        raise ValueError(f"argument {name}: polytope is empty (not compact non-empty)")
    if not S.is_bounded():
        lo, hi = S.bounds()
        where = [f"{sign}e_{i}" for i in range(S.dim)
                 for sign, bound in (("+", hi[i]), ("-", -lo[i])) if not np.isfinite(bound)]
        direction = f" in direction(s) {', '.join(where)}" if where else ""
        raise ValueError(
            f"argument {name}: polytope is unbounded{direction} (U and W must be compact, Eq. (1))"
        )


def set_extreme_points(S: SetLike) -> np.ndarray:
    """Vertices of a polytope (exact). For a ball there are infinitely many: raises TypeError."""
    S = as_set(S)
    if isinstance(S, Polytope):
        return np.asarray(S.vertices(), dtype=float)
    raise TypeError("a ball has no finite set of extreme points; use set_support_points")


def _directions(S: Polytope | Ball, dirs: Any) -> np.ndarray:
    D = np.atleast_2d(np.asarray(dirs, dtype=float))
    if D.ndim != 2 or D.shape[1] != S.dim:
        raise ValueError(
            f"argument dirs: expected directions of shape (k, {S.dim}), got {np.shape(dirs)}"
        )
    return D


def set_support(S: SetLike, dirs: Any) -> np.ndarray:
    """Exact support function ``h_S(d) = max_{s∈S} d·s`` for a batch of directions ``(k, n)``
    (the set layer's ``support``)."""
    S = as_set(S)
    return np.asarray(S.support(_directions(S, dirs)), dtype=float)


def set_support_points(S: SetLike, dirs: Any) -> np.ndarray:
    """A maximizer ``s ∈ S`` of ``d·s`` for each direction (``(k, n)`` → ``(k, n)``): a vertex of
    a polytope, ``c + r d/‖d‖`` for a ball (``c`` for ``d = 0``)."""
    S = as_set(S)
    D = _directions(S, dirs)
    if isinstance(S, Ball):
        nrm = np.linalg.norm(D, axis=1, keepdims=True)
        unit = np.divide(D, nrm, out=np.zeros_like(D), where=nrm > 0)
        return S.center + S.radius * unit
    V = S.vertices()
    return V[np.argmax(D @ V.T, axis=1)]


def set_max_norm(S: SetLike) -> float:
    """Exact ``max_{s∈S} ‖s‖`` (Euclidean): ``‖c‖ + r`` for a ball, max over vertices otherwise."""
    S = as_set(S)
    if isinstance(S, Ball):
        return float(np.linalg.norm(S.center) + S.radius)
    return float(np.max(np.linalg.norm(S.vertices(), axis=1)))


def set_contains(S: SetLike, points: Any, tol: float | None = None) -> np.ndarray:
    """Batched membership ``(…, n)`` → ``(…)`` in a Polytope, Ball or PolytopeUnion.

    ``tol=None`` (default): the set layer's ``contains`` with its single tolerance policy
    (:mod:`hierstl.sets.tolerance`). A number ``tol`` instead allows an absolute violation ``tol``
    of the Euclidean distance to each facet (rows of a polytope are unit-norm) or to the sphere.
    """
    S = as_set(S, "S", unions=True)
    P = np.asarray(points, dtype=float)
    if P.ndim == 0 or P.shape[-1] != S.dim:
        raise ValueError(f"argument points: expected shape (..., {S.dim}), got {P.shape}")
    if tol is None:
        return np.asarray(S.contains(P))
    pieces = S.pieces if isinstance(S, PolytopeUnion) else (S,)
    if S.dim > _SMALL_DIM:
        inside = np.zeros(P.shape[:-1], dtype=bool)
        for piece in pieces:
            if isinstance(piece, Ball):
                inside |= np.linalg.norm(P - piece.center, axis=-1) <= piece.radius + tol
            elif not piece.is_empty():
                inside |= np.all(P @ piece.A.T <= piece.b + tol, axis=-1)
        return inside
    # small dimension: facet by facet on contiguous coordinate columns (no BLAS matmul, see
    # _SMALL_DIM)
    cols = [np.ascontiguousarray(c) for c in P.reshape(-1, S.dim).T]
    flat = np.zeros(cols[0].shape[0], dtype=bool)
    for piece in pieces:
        if isinstance(piece, Ball):
            d2 = _sum_of_columns([(c - x) ** 2 for c, x in zip(cols, piece.center.tolist(),
                                                               strict=True)])
            flat |= np.sqrt(d2) <= piece.radius + tol
        elif not piece.is_empty():
            flat |= _inside_halfspaces(cols, piece.A, piece.b + tol)
    return flat.reshape(P.shape[:-1])


#: Up to this dimension, batched affine maps of points are written as multiply-adds over the
#: coordinate columns: the ``(N, n) @ (n, m)`` product goes to multithreaded OpenBLAS, which on a
#: busy 2-core machine is 10–100× slower for N ~ 10⁵ than the columnwise loop.
_SMALL_DIM = 8


def _sum_of_columns(terms: list[np.ndarray]) -> np.ndarray:
    out = terms[0].copy() if len(terms) == 1 else terms[0] + terms[1]
    for t in terms[2:]:
        out += t
    return out


def _inside_halfspaces(cols: list[np.ndarray], A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``all_i A_i · p <= b_i`` for the points given by their coordinate columns."""
    ok = np.ones(cols[0].shape[0], dtype=bool)
    tmp = np.empty(cols[0].shape[0])
    term = np.empty(cols[0].shape[0])
    for a, bi in zip(A.tolist(), b.tolist(), strict=True):
        np.multiply(cols[0], a[0], out=tmp)
        for c, aj in zip(cols[1:], a[1:], strict=True):
            np.multiply(c, aj, out=term)
            tmp += term
        ok &= tmp <= bi
    return ok


def sample_set(S: SetLike, n: int, rng: np.random.Generator, kind: str = "uniform") -> np.ndarray:
    """``n`` points of ``S`` (``(n, dim)``): uniform in ``S`` or at random extreme points.

    ``kind="uniform"``: exact uniform sampling for boxes (uniform in the bounds) and balls
    (``Ball.sample``), rejection sampling in the bounding box for other polytopes
    (``Polytope.sample``, batches sized by the acceptance ratio).
    ``kind="extreme"``: a uniformly chosen vertex of a polytope, a uniform point on the sphere of
    a ball.
    """
    S = as_set(S)
    dim = S.dim
    if kind == "extreme":
        if isinstance(S, Ball):
            g = rng.standard_normal((n, dim))
            g /= np.linalg.norm(g, axis=1, keepdims=True)
            return S.center + S.radius * g
        V = S.vertices()
        return V[rng.integers(0, V.shape[0], size=n)]
    if kind != "uniform":
        raise ValueError(f"argument kind: expected 'uniform' or 'extreme', got {kind!r}")
    if isinstance(S, Ball):
        return S.sample(n, rng)
    lo, hi = S.bounds()
    if Polytope.box(lo, hi).is_subset(S):  # S is the box [lo, hi]
        return lo + (hi - lo) * rng.random((n, dim))
    # the set layer sizes its rejection batches by the acceptance ratio (volume / box volume),
    # so thin polytopes are sampled too; it refuses ratios below 1e-6 with a clear error
    return S.sample(n, rng)


# ----------------------------------------------------------------------------------------------
# disturbance models
# ----------------------------------------------------------------------------------------------


def sample_disturbances(
    W: SetLike, n_runs: int, n_steps: int, kind: str = "uniform", seed: Any = None
) -> np.ndarray:
    """Seeded disturbance realizations, shape ``(n_runs, n_steps, n_w)``.

    Parameters
    ----------
    W : Polytope or Ball
        The disturbance set of Eq. (1).
    n_runs, n_steps : int
        Number of realizations and their length.
    kind : {"uniform", "extreme", "zero"}
        Uniform in ``W``; i.i.d. random extreme points (vertices; points on the sphere of a ball);
        or ``w = 0`` (which must lie in ``W``).
    seed : int, numpy Generator or None
        Passed to :func:`numpy.random.default_rng`.
    """
    n_runs = _positive_int("n_runs", n_runs)
    n_steps = _positive_int("n_steps", n_steps)
    dim = set_dimension(W, "W")
    if kind == "zero":
        if not bool(set_contains(W, np.zeros(dim))):
            raise ValueError("disturbance model 'zero': w = 0 is not in W")
        return np.zeros((n_runs, n_steps, dim))
    if kind not in DISTURBANCE_KINDS:
        raise ValueError(f"argument kind: expected one of {DISTURBANCE_KINDS}, got {kind!r}")
    return sample_set(W, n_runs * n_steps, _rng(seed), kind).reshape(n_runs, n_steps, dim)


def validate_disturbances(
    W: SetLike, w: Any, n_runs: int | None = None, n_steps: int | None = None,
    tol: float | None = None,
) -> np.ndarray:
    """Check a user disturbance sequence lies in ``W``; return it as ``(runs, steps, n_w)``.

    A 2-D array ``(steps, n_w)`` is broadcast to every run. The error for a point outside ``W``
    names the run and the time step.
    """
    dim = set_dimension(W, "W")
    a = _batch("disturbances", w, dim)
    if a.ndim == 2:
        a = np.broadcast_to(a, (n_runs or 1, *a.shape))
    if a.ndim != 3:
        raise ValueError(
            f"argument disturbances: expected shape (steps, {dim}) or (runs, steps, {dim}), "
            f"got {a.shape}"
        )
    if n_steps is not None and a.shape[1] < n_steps:
        raise ValueError(
            f"argument disturbances: {a.shape[1]} steps supplied, {n_steps} needed"
        )
    if n_runs is not None and a.shape[0] != n_runs:
        raise ValueError(f"argument disturbances: {a.shape[0]} runs supplied, {n_runs} needed")
    inside = set_contains(W, a, tol)
    if not np.all(inside):
        r, k = (int(i) for i in np.argwhere(~inside)[0])
        raise ValueError(
            f"argument disturbances: w at run {r}, step {k} = {a[r, k].tolist()} is not in W"
        )
    return a


# ----------------------------------------------------------------------------------------------
# sampling times
# ----------------------------------------------------------------------------------------------


def _check_sampling(value: Any) -> float | np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        if not np.isfinite(a) or a <= 0:
            raise ValueError(f"argument sampling_period: expected a positive number, got {value!r}")
        return float(a)
    if a.ndim != 1 or a.size < 2 or a[0] != 0.0 or np.any(np.diff(a) <= 0) or not np.all(
        np.isfinite(a)
    ):
        raise ValueError(
            "argument sampling_period: a times array must be 1-D, start at τ_0 = 0 and be strictly "
            "increasing (τ(k) < τ(k+1))"
        )
    return _readonly(a)


def _times(sampling: float | np.ndarray, n_steps: int) -> np.ndarray:
    if isinstance(sampling, float):
        return sampling * np.arange(n_steps + 1, dtype=float)
    if n_steps + 1 > sampling.shape[0]:
        raise ValueError(
            f"times array has {sampling.shape[0]} samples, {n_steps + 1} needed for {n_steps} steps"
        )
    return np.array(sampling[: n_steps + 1])


# ----------------------------------------------------------------------------------------------
# affine dynamics
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AffineDynamics:
    """``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x`` (the structured case of Eq. (1)/(3)).

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    E : (n, l) array, optional
        Disturbance matrix, default identity (``l = n``). Irrelevant for an abstract system.
    c : (n,) array, optional
        Constant drift, default 0.
    C : (n_y, n) array, optional
        Output matrix, default identity.
    nonlinearity : callable, optional
        Batched ``p(x)``: ``(…, n)`` → ``(…, n)``.
    nonlinearity_bound : Polytope or Ball, optional
        A compact set containing ``p(x)`` for every ``x`` (required with ``nonlinearity``). It is
        probed on seeded random states at construction (a sanity check, not a proof).
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray | None = None
    c: np.ndarray | None = None
    C: np.ndarray | None = None
    nonlinearity: BatchMap | None = None
    nonlinearity_bound: SetLike | None = None

    def __post_init__(self) -> None:
        A = _matrix("A", self.A)
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"argument A: expected a square matrix, got shape {A.shape}")
        B = _matrix("B", self.B, rows=n)
        E = _readonly(np.eye(n)) if self.E is None else _matrix("E", self.E, rows=n)
        c = _readonly(np.zeros(n)) if self.c is None else _vector("c", self.c, n)
        C = _readonly(np.eye(n)) if self.C is None else _matrix("C", self.C, cols=n)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "C", C)
        if self.nonlinearity is not None:
            if not callable(self.nonlinearity):
                raise TypeError("argument nonlinearity: expected a callable p(x)")
            if self.nonlinearity_bound is None:
                raise ValueError(
                    "argument nonlinearity_bound: required with a nonlinearity (a compact set "
                    "containing p(x) for all x)"
                )
            bound = as_set(self.nonlinearity_bound, "nonlinearity_bound")
            object.__setattr__(self, "nonlinearity_bound", bound)
            check_compact_set(bound, "nonlinearity_bound", n)
            rng = np.random.default_rng(0)
            probe = rng.standard_normal((256, n)) * np.array([1.0, 10.0, 100.0, 1000.0]).repeat(
                64
            )[:, None]
            out = _check_map_output("nonlinearity p(x)", self.nonlinearity(probe), probe.shape)
            inside = set_contains(self.nonlinearity_bound, out)
            if not np.all(inside):
                i = int(np.argmin(inside))
                raise ValueError(
                    f"argument nonlinearity_bound: p(x) = {out[i].tolist()} at probe x = "
                    f"{probe[i].tolist()} lies outside the bound"
                )
        elif self.nonlinearity_bound is not None:
            raise ValueError("argument nonlinearity_bound: given without a nonlinearity")

    @property
    def n_x(self) -> int:
        return self.A.shape[0]

    @property
    def n_u(self) -> int:
        return self.B.shape[1]

    @property
    def n_w(self) -> int:
        return self.E.shape[1]

    @property
    def n_y(self) -> int:
        return self.C.shape[0]

    def p(self, x: np.ndarray) -> np.ndarray:
        """The nonlinearity ``p(x)`` (zeros if none), batched."""
        if self.nonlinearity is None:
            return np.zeros_like(x)
        return np.asarray(self.nonlinearity(x), dtype=float)

    def step(self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """``A x + B u + E w + c + p(x)`` (batched; ``w = None`` means 0)."""
        out = x @ self.A.T + u @ self.B.T + self.c + self.p(x)
        if w is not None:
            out = out + w @ self.E.T
        return out

    def output(self, x: np.ndarray) -> np.ndarray:
        """``C x`` (batched)."""
        return x @ self.C.T


# ----------------------------------------------------------------------------------------------
# trajectories
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Batched trajectories of Σ: ``x (R, T+1, n_x)``, ``y (R, T+1, n_y)``, ``u (R, T, n_u)``,
    ``w (R, T, n_w)`` at ``times (T+1,)``; ``input_in_U (R, T)`` records ``u_k ∈ U``."""

    times: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    w: np.ndarray
    input_in_U: np.ndarray

    @property
    def n_runs(self) -> int:
        return self.x.shape[0]

    @property
    def n_steps(self) -> int:
        return self.u.shape[1]


@dataclass(frozen=True, eq=False)
class AbstractTrajectory:
    """Batched trajectories of Σ′: ``z (R, T+1, n_z)``, ``q (R, T+1, n_y)``, ``v (R, T, n_v)``."""

    times: np.ndarray
    z: np.ndarray
    q: np.ndarray
    v: np.ndarray
    input_in_V: np.ndarray

    @property
    def n_runs(self) -> int:
        return self.z.shape[0]

    @property
    def n_steps(self) -> int:
        return self.v.shape[1]


def _initial_batch(name: str, x0: Any, dim: int, n_runs: int | None) -> np.ndarray:
    x0 = _batch(name, x0, dim)
    if x0.ndim == 1:
        x0 = np.broadcast_to(x0, (n_runs or 1, dim))
    if x0.ndim != 2:
        raise ValueError(
            f"argument {name}: expected shape ({dim},) or (runs, {dim}), got {x0.shape}"
        )
    if n_runs is not None and x0.shape[0] != n_runs:
        raise ValueError(f"argument {name}: {x0.shape[0]} runs given, n_runs = {n_runs}")
    return np.array(x0)


def _input_provider(
    name: str, inputs: Any, dim: int, n_runs: int, n_steps: int
) -> Callable[[int, np.ndarray], np.ndarray]:
    """Turn an input array or a law ``law(k, state)`` into a per-step batched provider."""
    if callable(inputs):
        def law(k: int, s: np.ndarray) -> np.ndarray:
            raw = _call_map(f"input law (step {k})", lambda st: inputs(k, st), s)
            try:
                out = np.asarray(raw, dtype=float)
            except (TypeError, ValueError) as exc:
                raise TypeError(
                    f"input law returned {type(raw).__name__} at step {k}, not a numeric array"
                ) from exc
            if out.shape == (dim,):
                out = np.broadcast_to(out, (n_runs, dim))
            if out.shape != (n_runs, dim):
                raise ValueError(
                    f"input law returned shape {out.shape} at step {k}, expected ({n_runs}, {dim})"
                )
            if not np.all(np.isfinite(out)):
                raise ValueError(f"input law returned a non-finite input at step {k}")
            return out

        return law
    a = _batch(name, inputs, dim)
    if a.ndim == 2:
        a = np.broadcast_to(a, (n_runs, *a.shape))
    if a.ndim != 3 or a.shape[0] != n_runs or a.shape[1] < n_steps:
        raise ValueError(
            f"argument {name}: expected shape ({n_steps}, {dim}) or ({n_runs}, {n_steps}, {dim}), "
            f"got {np.shape(inputs)}"
        )
    return lambda k, s: a[:, k]


def _runs_of(*arrays: Any, batched_ndim: tuple[int, ...]) -> int | None:
    for a, nd in zip(arrays, batched_ndim, strict=True):
        if a is None or callable(a) or isinstance(a, str):
            continue
        s = np.shape(a)
        if len(s) == nd:
            return int(s[0])
    return None


def _check_policy(on_input_violation: str) -> None:
    if on_input_violation not in ("raise", "record"):
        raise ValueError(
            f"argument on_input_violation: expected 'raise' or 'record', got {on_input_violation!r}"
        )


def _run(
    step: Callable[..., np.ndarray],
    provider: Callable[[int, np.ndarray], np.ndarray],
    s0: np.ndarray,
    n_steps: int,
    n_in: int,
    input_set: SetLike,
    violation: tuple[str, str, str],
    w: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The time loop shared by both systems (vectorized over runs): states ``(R, T+1, n)``,
    inputs ``(R, T, n_in)`` and ``input ∈ set`` flags ``(R, T)``.

    ``violation = (what, set_name, policy)``: with policy ``"raise"`` an input outside the set
    raises naming run and step; ``w`` (``(R, T, n_w)``) is passed to ``step`` when given.
    """
    what, set_name, policy = violation
    runs = s0.shape[0]
    states = np.empty((runs, n_steps + 1, s0.shape[1]))
    inputs = np.empty((runs, n_steps, n_in))
    ok = np.empty((runs, n_steps), dtype=bool)
    states[:, 0] = s0
    for k in range(n_steps):
        u = provider(k, states[:, k])
        ok[:, k] = set_contains(input_set, u)
        if policy == "raise" and not np.all(ok[:, k]):
            r = int(np.argmin(ok[:, k]))
            raise ValueError(
                f"{what} at run {r}, step {k} = {u[r].tolist()} is not in {set_name} "
                "(pass on_input_violation='record' to keep simulating and record it)"
            )
        inputs[:, k] = u
        args = (states[:, k], u) if w is None else (states[:, k], u, w[:, k])
        states[:, k + 1] = _at_step(k, step, *args)
    return states, inputs, ok


# ----------------------------------------------------------------------------------------------
# concrete and abstract systems
# ----------------------------------------------------------------------------------------------


def _at_step(k: int, step: Callable[..., np.ndarray], *args: np.ndarray) -> np.ndarray:
    """One simulation step; a map failure names the time step."""
    try:
        return step(*args)
    except ValueError as exc:
        raise ValueError(f"simulation step {k}: {exc}") from exc


def _call_map(name: str, fn: BatchMap, *args: np.ndarray) -> Any:
    """``fn(*args)``; an exception inside the user's map is re-raised naming the map."""
    try:
        return fn(*args)
    except Exception as exc:  # re-raised with the name of the map
        shapes = ", ".join(str(a.shape) for a in args)
        raise ValueError(f"{name} failed on inputs of shape {shapes}: {exc}") from exc


def _probe_map(name: str, fn: BatchMap, args: tuple[np.ndarray, ...], out_dim: int) -> None:
    out = _call_map(name, fn, *args)
    _check_map_output(name, out, (*args[0].shape[:-1], out_dim), finite=False)


@dataclass(frozen=True, eq=False)
class ConcreteSystem:
    """Σ of Eq. (1): ``x_{k+1} = f(x_k, u_k, w_k)``, ``y_k = h(x_k)``, ``u ∈ U``, ``w ∈ W``.

    Parameters
    ----------
    f : callable
        Batched ``f(x, u, w)`` with shapes ``(…, n_x), (…, n_u), (…, n_w)`` → ``(…, n_x)``.
    h : callable
        Batched output map ``(…, n_x)`` → ``(…, n_y)``.
    U, W : Polytope or Ball
        Compact input and disturbance sets (checked).
    n_x, n_u, n_w, n_y : int
    sampling_period : float or array
        ``τ_k = sampling_period·k``, or an explicit strictly increasing times array with τ_0 = 0.
    affine : AffineDynamics, optional
        The structured form of ``f``, ``h`` (set by :meth:`from_affine`); enables exact checks.
    """

    f: BatchMap
    h: BatchMap
    U: SetLike
    W: SetLike
    n_x: int
    n_u: int
    n_w: int
    n_y: int
    sampling_period: float | np.ndarray = 1.0
    affine: AffineDynamics | None = field(default=None)

    def __post_init__(self) -> None:
        for nm in ("n_x", "n_u", "n_w", "n_y"):
            object.__setattr__(self, nm, _positive_int(nm, getattr(self, nm)))
        if not callable(self.f) or not callable(self.h):
            raise TypeError("arguments f and h: expected batched callables")
        for nm, dim in (("U", self.n_u), ("W", self.n_w)):
            object.__setattr__(self, nm, as_set(getattr(self, nm), nm))
            check_compact_set(getattr(self, nm), nm, dim)
        object.__setattr__(self, "sampling_period", _check_sampling(self.sampling_period))
        if self.affine is not None:
            a = self.affine
            if (a.n_x, a.n_u, a.n_w, a.n_y) != (self.n_x, self.n_u, self.n_w, self.n_y):
                raise ValueError("argument affine: dimensions disagree with n_x, n_u, n_w, n_y")
        probe = (np.zeros((2, self.n_x)), np.zeros((2, self.n_u)), np.zeros((2, self.n_w)))
        _probe_map("f", self.f, probe, self.n_x)
        _probe_map("h", self.h, probe[:1], self.n_y)

    @classmethod
    def from_affine(
        cls, dyn: AffineDynamics, U: SetLike, W: SetLike, sampling_period: float | Any = 1.0
    ) -> ConcreteSystem:
        """Σ from :class:`AffineDynamics` (``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x``)."""
        if not isinstance(dyn, AffineDynamics):
            raise TypeError("argument dyn: expected an AffineDynamics")
        return cls(
            f=dyn.step, h=dyn.output, U=U, W=W, n_x=dyn.n_x, n_u=dyn.n_u, n_w=dyn.n_w,
            n_y=dyn.n_y, sampling_period=sampling_period, affine=dyn,
        )

    @property
    def w_bar(self) -> float:
        """Smallest ``w̄`` of Assumption 2.1: ``max_{w∈W} ‖w‖`` (Euclidean, exact).

        For a box ``[−a, a]^n`` this is the corner radius ``a√n`` (Section V: ``0.2√2``).
        """
        return set_max_norm(self.W)

    def times(self, n_steps: int) -> np.ndarray:
        """Sampling instants ``τ_0, …, τ_{n_steps}``."""
        return _times(self.sampling_period, _positive_int("n_steps", n_steps))

    def step(self, x: Any, u: Any, w: Any) -> np.ndarray:
        """One batched step ``f(x, u, w)`` with validated shapes."""
        x = _batch("x", x, self.n_x)
        u = _batch("u", u, self.n_u)
        w = _batch("w", w, self.n_w)
        shape = _broadcast("x, u, w", x, u, w)
        return _check_map_output("f", _call_map("f", self.f, x, u, w), (*shape, self.n_x))

    def output(self, x: Any) -> np.ndarray:
        """Batched ``h(x)``."""
        x = _batch("x", x, self.n_x)
        return _check_map_output("h", _call_map("h", self.h, x), (*x.shape[:-1], self.n_y))

    def simulate(
        self,
        x0: Any,
        n_steps: int,
        inputs: Any,
        disturbances: Any = "uniform",
        *,
        n_runs: int | None = None,
        seed: Any = None,
        on_input_violation: str = "raise",
    ) -> Trajectory:
        """Batched simulation of many disturbance realizations (vectorized over runs).

        Parameters
        ----------
        x0 : (n_x,) or (R, n_x)
        n_steps : int
        inputs : array (T, n_u) / (R, T, n_u), or callable ``law(k, x_k) -> (R, n_u)``
            Open-loop inputs or a closed-loop, batched per-step law.
        disturbances : {"uniform", "extreme", "zero"} or array (T, n_w) / (R, T, n_w)
            A disturbance model (see :func:`sample_disturbances`) or a user sequence, validated to
            lie in ``W`` (the error names run and step).
        n_runs : int, optional
            Number of runs when nothing else fixes it (default 1).
        seed : int or Generator, optional
            Seed of the disturbance model.
        on_input_violation : {"raise", "record"}
            What to do when some ``u_k ∉ U``: raise an error naming run and step, or record it in
            ``Trajectory.input_in_U``.
        """
        n_steps = _positive_int("n_steps", n_steps)
        _check_policy(on_input_violation)
        runs = n_runs or _runs_of(x0, inputs, disturbances, batched_ndim=(2, 3, 3)) or 1
        x = _initial_batch("x0", x0, self.n_x, runs)
        if isinstance(disturbances, str):
            w = sample_disturbances(self.W, runs, n_steps, disturbances, seed)
        else:
            w = validate_disturbances(self.W, disturbances, runs, n_steps)
        provider = _input_provider("inputs", inputs, self.n_u, runs, n_steps)
        xs, us, ok = _run(self.step, provider, x, n_steps, self.n_u, self.U,
                          ("input u", "U", on_input_violation), w)
        return Trajectory(
            times=self.times(n_steps), x=xs, y=self.output(xs), u=us,
            w=np.array(w[:, :n_steps]), input_in_U=ok,
        )


@dataclass(frozen=True, eq=False)
class AbstractSystem:
    """Σ′ of Eq. (3): ``z_{k+1} = g(z_k, v_k)``, ``q_k = κ(z_k)``, ``v ∈ U′`` (here ``V``).

    Parameters
    ----------
    g : callable
        Batched ``g(z, v)``: ``(…, n_z), (…, n_v)`` → ``(…, n_z)``.
    kappa : callable
        Batched output map ``(…, n_z)`` → ``(…, n_y)``.
    V : Polytope or Ball
        The abstract input set ``U′`` (compact, non-empty). Also available as :attr:`input_set`.
    n_z, n_v, n_y : int
    sampling_period : float or array
    affine : AffineDynamics, optional
        Structured form (``E``/``nonlinearity`` must be absent: Σ′ is deterministic).
    """

    g: BatchMap
    kappa: BatchMap
    V: SetLike
    n_z: int
    n_v: int
    n_y: int
    sampling_period: float | np.ndarray = 1.0
    affine: AffineDynamics | None = field(default=None)

    def __post_init__(self) -> None:
        for nm in ("n_z", "n_v", "n_y"):
            object.__setattr__(self, nm, _positive_int(nm, getattr(self, nm)))
        if not callable(self.g) or not callable(self.kappa):
            raise TypeError("arguments g and kappa: expected batched callables")
        object.__setattr__(self, "V", as_set(self.V, "V (the abstract input set U')"))
        check_compact_set(self.V, "V (the abstract input set U')", self.n_v)
        object.__setattr__(self, "sampling_period", _check_sampling(self.sampling_period))
        if self.affine is not None:
            a = self.affine
            if (a.n_x, a.n_u, a.n_y) != (self.n_z, self.n_v, self.n_y):
                raise ValueError("argument affine: dimensions disagree with n_z, n_v, n_y")
            if a.nonlinearity is not None:
                raise ValueError("argument affine: an abstract system has no nonlinearity here")
        probe = (np.zeros((2, self.n_z)), np.zeros((2, self.n_v)))
        _probe_map("g", self.g, probe, self.n_z)
        _probe_map("kappa", self.kappa, probe[:1], self.n_y)

    @classmethod
    def from_affine(
        cls, dyn: AffineDynamics, V: SetLike, sampling_period: float | Any = 1.0
    ) -> AbstractSystem:
        """Σ′ from :class:`AffineDynamics` ``z⁺ = A z + B v + c``, ``q = C z`` (``E`` ignored)."""
        if not isinstance(dyn, AffineDynamics):
            raise TypeError("argument dyn: expected an AffineDynamics")
        if dyn.nonlinearity is not None:
            raise ValueError("argument dyn: the abstract system must be deterministic and affine")

        def g(z: np.ndarray, v: np.ndarray) -> np.ndarray:
            return dyn.step(z, v)

        return cls(
            g=g, kappa=dyn.output, V=V, n_z=dyn.n_x, n_v=dyn.n_u, n_y=dyn.n_y,
            sampling_period=sampling_period, affine=dyn,
        )

    @property
    def input_set(self) -> SetLike:
        """``U′`` (same object as :attr:`V`)."""
        return self.V

    def times(self, n_steps: int) -> np.ndarray:
        return _times(self.sampling_period, _positive_int("n_steps", n_steps))

    def step(self, z: Any, v: Any) -> np.ndarray:
        z = _batch("z", z, self.n_z)
        v = _batch("v", v, self.n_v)
        shape = _broadcast("z, v", z, v)
        return _check_map_output("g", _call_map("g", self.g, z, v), (*shape, self.n_z))

    def output(self, z: Any) -> np.ndarray:
        z = _batch("z", z, self.n_z)
        return _check_map_output(
            "kappa", _call_map("kappa", self.kappa, z), (*z.shape[:-1], self.n_y)
        )

    def simulate(
        self, z0: Any, n_steps: int, inputs: Any, *, n_runs: int | None = None,
        on_input_violation: str = "raise",
    ) -> AbstractTrajectory:
        """Batched deterministic simulation; ``inputs`` an array or a law ``law(k, z_k)``."""
        n_steps = _positive_int("n_steps", n_steps)
        _check_policy(on_input_violation)
        runs = n_runs or _runs_of(z0, inputs, batched_ndim=(2, 3)) or 1
        z = _initial_batch("z0", z0, self.n_z, runs)
        provider = _input_provider("inputs", inputs, self.n_v, runs, n_steps)
        zs, vs, ok = _run(self.step, provider, z, n_steps, self.n_v, self.V,
                          ("abstract input v", "U'", on_input_violation))
        return AbstractTrajectory(
            times=self.times(n_steps), z=zs, q=self.output(zs), v=vs, input_in_V=ok
        )
