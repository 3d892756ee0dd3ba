"""stlpy systems → hierstl systems, the stlpy-double-integrator interface design, the scenarios.

System conversion (:func:`system_from_stlpy`)
----------------------------------------------
* ``LinearSystem(A, B, C, D)`` (``DoubleIntegrator(d)``: A = [[I, I], [0, I]], B = [[0], [I]],
  dt = 1, y = [x; u]) → ``ConcreteSystem.from_affine`` with x⁺ = A x + B u + w (E = I) and the
  output rows ``outputs`` of C (rows with D ≠ 0 read the input and are refused: hierstl's
  output map is y = C x);
* ``Unicycle(dt)`` (forward Euler, y = x) → the :class:`~hierstl.examples.unicycle.Unicycle` of
  hierstl with stlpy's dt and the same Euler step plus w, and the look-ahead output
  p + ℓ r(θ) the closed-form certificate of :mod:`hierstl.examples.unicycle` needs.

Interface design for the stlpy double integrator (:func:`design_stlpy_tracking`)
---------------------------------------------------------------------------------
``hierstl.examples.double_integrator.design_tracking_interface`` screens designs on the *ZOH*
double integrator (B = [τ²/2; τ]); stlpy's has B = [0; 1] (the input reaches the position one
step later). We therefore screen per axis on stlpy's own 1-axis system — K from discrete LQR
over a grid of weights, R = r·I over a grid — keep the admissible design (|u| within U over all
runs) of least certified ε, and re-certify it on the full system with
:func:`~hierstl.examples.double_integrator.certify_tracking` (exact error bound over every
abstract input sequence in U′ and disturbance in W). Designs are cached per (U, W, U′).

Why ε ≈ √2 · speed: v may jump from −s to s between steps, the position answers two steps
after an input, so the per-axis error is at least about s whatever the interface; the
Euclidean ε over two axes is √2 times the per-axis bound (the error set is a product).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl.examples.double_integrator import (
    AxisDesign,
    TrackingCertificate,
    certify_tracking,
    screen_axis_designs,
)
from hierstl.examples.unicycle import Unicycle
from hierstl.interface import AffineInterface
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.systems import AbstractSystem, ConcreteSystem

__all__ = ["StlpyTrackingDesign", "design_stlpy_tracking", "system_from_stlpy"]


def _box(lo: Any, hi: Any, what: str) -> Polytope:
    lo, hi = np.asarray(lo, float).reshape(-1), np.asarray(hi, float).reshape(-1)
    if lo.shape != hi.shape or np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)) or np.any(
            hi < lo):
        raise ValueError(f"{what}: expected finite bounds lo <= hi of one shape, got {lo}, {hi}")
    return Polytope.box(lo, hi)


def _as_set(S: Any, dim: int, what: str) -> Polytope:
    if isinstance(S, Polytope):
        if S.dim != dim:
            raise ValueError(f"system_from_stlpy: {what} must have dimension {dim}, got {S.dim}")
        return S
    if S is None:
        raise ValueError(f"system_from_stlpy: {what} is required (stlpy systems carry no bounds)")
    w = float(S)
    if not (math.isfinite(w) and w >= 0):
        raise ValueError(f"system_from_stlpy: {what} as a number must be finite and >= 0 (the "
                         f"half-width of a box), got {S!r}")
    return Polytope.box(-w * np.ones(dim), w * np.ones(dim))


def system_from_stlpy(
    sys: Any, U: Any = None, W: Any = 0.0, *, outputs: Any = None, lookahead: float = 0.5,
) -> ConcreteSystem:
    """The :class:`~hierstl.systems.ConcreteSystem` Σ of an stlpy system plus a disturbance.

    Parameters
    ----------
    sys : stlpy.systems.LinearSystem or stlpy.systems.Unicycle
        stlpy's model (``DoubleIntegrator(d)`` is a ``LinearSystem``).
    U : Polytope or (lo, hi)
        The input set (stlpy's examples give it as ``u_min, u_max``). Required.
    W : Polytope or float
        The disturbance set, or w̄ ≥ 0 for the box W = [−w̄, w̄]^{n_x} (w̄ = 0: stlpy's
        deterministic model). The disturbance is additive on the state: x⁺ = f(x, u) + w.
    outputs : sequence of int, optional
        LinearSystem: the rows of stlpy's y = C x + D u kept as hierstl's y = C[outputs] x
        (default: every row with D = 0). Unicycle: ignored.
    lookahead : float
        Unicycle only: ℓ of the look-ahead output y = p + ℓ r(θ) (> 0).

    Raises
    ------
    ValueError
        Unsupported system, missing U, output rows that read the input, bad sets.
    """
    from stlpy.systems import LinearSystem
    from stlpy.systems import Unicycle as StlpyUnicycle

    if isinstance(U, tuple) and len(U) == 2:
        U = _box(U[0], U[1], "system_from_stlpy: U")
    if isinstance(sys, LinearSystem):
        A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
        C, D = np.asarray(sys.C, float), np.asarray(sys.D, float)
        free = [i for i in range(C.shape[0]) if not np.any(D[i])]
        rows = free if outputs is None else [int(i) for i in outputs]
        bad = [i for i in rows if not 0 <= i < C.shape[0] or np.any(D[i])]
        if bad or not rows:
            raise ValueError(f"system_from_stlpy: output rows {bad or rows} read the input "
                             f"(D ≠ 0) or do not exist; hierstl's output is y = C x (rows with "
                             f"D = 0: {free})")
        U = _as_set(U, B.shape[1], "U")
        W = _as_set(W, A.shape[0], "W")
        dyn = AffineDynamics(A, B, C=C[rows])
        return ConcreteSystem.from_affine(dyn, U, W, 1.0)
    if isinstance(sys, StlpyUnicycle):
        return _unicycle(float(sys.dt), _as_set(U, 2, "U"), _as_set(W, 3, "W"), lookahead)
    raise ValueError(f"system_from_stlpy: unsupported stlpy system {type(sys).__name__} "
                     "(LinearSystem, DoubleIntegrator or Unicycle)")


def _unicycle(dt: float, U: Polytope, W: Polytope, lookahead: float) -> Unicycle:
    ell = float(lookahead)
    if not (math.isfinite(ell) and ell > 0):
        raise ValueError(f"system_from_stlpy: lookahead must be finite and > 0, got {lookahead!r}")

    def f(x: np.ndarray, u: np.ndarray, w: np.ndarray) -> np.ndarray:
        lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1], w.shape[:-1])
        x = np.broadcast_to(x, (*lead, 3))
        u = np.broadcast_to(u, (*lead, 2))
        out = np.empty((*lead, 3))
        out[..., 0] = x[..., 0] + dt * u[..., 0] * np.cos(x[..., 2])
        out[..., 1] = x[..., 1] + dt * u[..., 0] * np.sin(x[..., 2])
        out[..., 2] = x[..., 2] + dt * u[..., 1]
        return out + w

    def h(x: np.ndarray) -> np.ndarray:
        return x[..., :2] + ell * np.stack((np.cos(x[..., 2]), np.sin(x[..., 2])), axis=-1)

    return Unicycle(f=f, h=h, U=U, W=W, n_x=3, n_u=2, n_w=3, n_y=2, sampling_period=dt,
                    lookahead=ell)


# ----------------------------------------------------------------------------------------------
# interface design on stlpy's double integrator
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class StlpyTrackingDesign:
    """The designed interface, its certificate (on the full Σ, Σ′) and the design data."""

    interface: AffineInterface
    certificate: TrackingCertificate
    lqr_weights: tuple[float, float]
    feedforward: float
    candidates: int


WEIGHTS = (0.01, 1.0, 100.0)
FEEDFORWARD = tuple(np.round(np.linspace(0.0, 1.2, 13), 10))


@functools.lru_cache(maxsize=64)
def _axis_design(a_lo: float, a_hi: float, w: tuple[float, float], speed: float
                 ) -> AxisDesign | None:
    A1 = np.array([[1.0, 1.0], [0.0, 1.0]])
    B1 = np.array([[0.0], [1.0]])
    c1 = ConcreteSystem.from_affine(
        AffineDynamics(A1, B1, C=np.array([[1.0, 0.0]])), Polytope.box([a_lo], [a_hi]),
        Polytope.box([-w[0], -w[1]], [w[0], w[1]]), 1.0)
    a1 = AbstractSystem.from_affine(AffineDynamics(np.eye(1), np.eye(1)),
                                    Polytope.box([-speed], [speed]), 1.0)
    return screen_axis_designs(c1, a1, WEIGHTS, FEEDFORWARD)


def design_stlpy_tracking(concrete: ConcreteSystem, abstract: AbstractSystem
                          ) -> StlpyTrackingDesign:
    """K, R for stlpy's ``DoubleIntegrator(d)`` tracking a single integrator (module docstring).

    Raises
    ------
    ValueError
        Not stlpy's double integrator and a single integrator with dt = 1, non-box sets, or no
        admissible design (then reduce U′ or W).
    """
    con, ab = concrete.affine, abstract.affine
    d = concrete.n_u
    I, Z = np.eye(d), np.zeros((d, d))
    if (con is None or ab is None or concrete.n_x != 2 * d
            or not np.allclose(con.A, np.block([[I, I], [Z, I]]))
            or not np.allclose(con.B, np.vstack([Z, I])) or abstract.n_z != d
            or not np.allclose(ab.A, I) or not np.allclose(ab.B, I)):
        raise ValueError("design_stlpy_tracking: expects stlpy's DoubleIntegrator(d) (dt = 1) "
                         "and the single integrator z+ = z + v")
    lo_u, hi_u = concrete.U.bounds()
    lo_w, hi_w = concrete.W.bounds()
    lo_v, hi_v = abstract.V.bounds()
    if np.ptp(hi_v) > 0 or np.ptp(hi_u) > 0 or np.ptp(hi_w[:d]) > 0 or np.ptp(hi_w[d:]) > 0:
        raise ValueError("design_stlpy_tracking: expects the same bounds on every axis")
    found = _axis_design(float(lo_u[0]), float(hi_u[0]), (float(hi_w[0]), float(hi_w[d])),
                         float(hi_v[0]))
    if found is None:
        raise ValueError(
            f"design_stlpy_tracking: no admissible design: U' = [-{hi_v[0]:g}, {hi_v[0]:g}]^{d} "
            f"is too fast for |u| <= {hi_u[0]:g} (reduce the speed of the abstraction)")
    K = np.kron(np.asarray(found.k)[None, :], I)
    itf = AffineInterface(found.r * I, np.zeros((d, d)), K, np.vstack([I, Z]),
                          name="stlpy double-integrator tracking")
    cert = certify_tracking(concrete, abstract, itf)
    return StlpyTrackingDesign(itf, cert, found.weights, found.r, found.candidates)
