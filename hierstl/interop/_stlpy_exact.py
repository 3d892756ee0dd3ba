"""The nominal trajectory that stlpy's floating-point robustness evaluates as planned.

A plan with ρ = 0 in exact arithmetic (equality atoms "a·y = b", or chains of tight inequalities
such as towers_of_hanoi's rings stacked at heights 0.05, 0.15 with gap 0.1) may evaluate to
ρ ≈ −3e-17 in stlpy's ``spec.robustness``: ``0.05 + 0.1 != 0.15`` in binary floating point.
:func:`exact_nominal` moves the nominal arrays by single ulps (``numpy.nextafter``) until
stlpy's own robustness of them is ≥ 0, each move on the component of (x_t, u_t) that the
atom attaining ρ reads most, in the direction that raises that atom, kept only when neither ρ
nor the number of atoms in (−1e-9, 0) gets worse and every bound still holds. x₀ is never moved.

What this costs, stated on the result: the returned arrays satisfy x_{k+1} = A x_k + B u_k only
up to ``residual`` (at most :data:`MAX_RESIDUAL` = 1e-12, else the repair is refused), far below
the feasibility tolerance (1e-9 here, 1e-6 Gurobi's default) to which stlpy's own MICP solvers
return their solver's states. The returned ρ is stlpy's exact value of the returned arrays;
nothing is rounded in the verdict. Only ρ ∈ [−:data:`MAX_DEFICIT`, 0) is repaired: a larger
deficit is no rounding effect and is returned unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["MAX_DEFICIT", "MAX_RESIDUAL", "ExactNominal", "exact_nominal"]

#: Largest deficit −ρ treated as floating-point rounding.
MAX_DEFICIT = 1e-9
#: Largest dynamics residual max |x_{k+1} − A x_k − B u_k| the moves may leave.
MAX_RESIDUAL = 1e-12
#: At most this many ulp moves are tried.
MAX_MOVES = 400


@dataclass(frozen=True, eq=False)
class ExactNominal:
    """The nominal arrays after the ulp moves: x (T+1, n), u (T+1, m), stlpy's ρ of them, the
    number of moves, the robustness before and the dynamics residual."""

    x: np.ndarray
    u: np.ndarray
    rho: float
    moves: int
    rho_before: float
    residual: float

    def describe(self) -> str:
        """One sentence for the solver's message (empty when nothing was moved)."""
        if self.moves == 0:
            return ""
        return (f"stlpy's floating-point robustness of the plan was {self.rho_before:.3g} "
                f"(tight atoms: rounding); {self.moves} single-ulp moves give {self.rho:.3g}, "
                f"dynamics residual {self.residual:.2g} (<= {MAX_RESIDUAL:g})")


def _leaves(spec: Any) -> tuple[np.ndarray, np.ndarray]:
    from stlpy.STL import LinearPredicate, STLTree

    rows, offs, stack, seen = [], [], [spec], set()
    while stack:
        f = stack.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
        if isinstance(f, STLTree):
            stack.extend(f.subformula_list)
        elif isinstance(f, LinearPredicate):
            rows.append(np.asarray(f.a, float).reshape(-1))
            offs.append(float(np.asarray(f.b, float).reshape(-1)[0]))
    return np.array(rows), np.array(offs)


def _rho(spec: Any, G: np.ndarray, xi: np.ndarray) -> float:
    return float(np.asarray(spec.robustness((xi @ G.T).T, 0)).reshape(-1)[0])


def _key(spec: Any, G: np.ndarray, leaves: tuple[np.ndarray, np.ndarray], xi: np.ndarray
         ) -> tuple[float, int]:
    vals = leaves[0] @ (xi @ G.T).T - leaves[1][:, None]
    return _rho(spec, G, xi), -int(np.sum((vals < 0) & (vals > -MAX_DEFICIT)))


def exact_nominal(spec: Any, sys: Any, x: np.ndarray, u: np.ndarray,
                  bounds: dict[str, np.ndarray]) -> ExactNominal:
    """Ulp moves of the nominal (x, u) until stlpy's robustness is ≥ 0 (module docstring).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        Linear predicates.
    sys : stlpy.systems.LinearSystem
        A, B, C, D.
    x : (T+1, n) array
        The nominal states (x₀ first).
    u : (T+1, m) array
        The nominal inputs (u_T read by y_T).
    bounds : dict
        ``u_min``, ``u_max``, ``x_min``, ``x_max`` (any may be missing); kept exactly.

    Returns
    -------
    ExactNominal
        The given arrays (``moves`` 0) when ρ ≥ 0 already, ρ < −MAX_DEFICIT, or no sequence of
        moves within :data:`MAX_MOVES` and :data:`MAX_RESIDUAL` reaches ρ ≥ 0.
    """
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    G = np.hstack([np.asarray(sys.C, float), np.asarray(sys.D, float)])
    n = A.shape[0]
    inf = np.inf
    lo = np.concatenate([bounds.get("x_min", -inf * np.ones(n)),
                         bounds.get("u_min", -inf * np.ones(B.shape[1]))])
    hi = np.concatenate([bounds.get("x_max", inf * np.ones(n)),
                         bounds.get("u_max", inf * np.ones(B.shape[1]))])
    xi = np.hstack([x, u]).astype(float)
    xi[1:] = np.where(np.abs(xi[1:] - lo) < MAX_RESIDUAL, np.maximum(xi[1:], lo), xi[1:])
    xi[1:] = np.where(np.abs(xi[1:] - hi) < MAX_RESIDUAL, np.minimum(xi[1:], hi), xi[1:])
    leaves = _leaves(spec)
    before = _rho(spec, G, np.hstack([x, u]))
    unchanged = ExactNominal(x, u, before, 0, before, 0.0)
    if before >= 0 or before < -MAX_DEFICIT or leaves[0].size == 0:
        return unchanged
    key, moves, tried = _key(spec, G, leaves, xi), 0, 0
    direction: dict[tuple[int, int], float] = {}  # a component moves one way only
    while key[0] < 0 and tried < MAX_MOVES:
        vals = leaves[0] @ (xi @ G.T).T - leaves[1][:, None]
        improved = False
        for leaf, t in np.argwhere(np.abs(vals - key[0]) <= 0.01 * abs(key[0])):
            weight = leaves[0][leaf] @ G
            if t == 0:
                weight[:n] = 0.0  # x₀ is given
            for j in np.argsort(-np.abs(weight))[:int(np.count_nonzero(weight))]:
                step = float(np.sign(weight[j]))
                trial = xi.copy()
                trial[t, j] = np.nextafter(trial[t, j], step * inf)
                if (direction.get((int(t), int(j)), step) != step
                        or not lo[j] <= trial[t, j] <= hi[j]):
                    continue
                tried += 1
                new = _key(spec, G, leaves, trial)
                if new >= key and _residual(A, B, trial, n) <= MAX_RESIDUAL:
                    xi, key, moves, improved = trial, new, moves + 1, True
                    direction[(int(t), int(j))] = step
                    break
            if improved or tried >= MAX_MOVES:
                break
        if not improved:
            break
    if key[0] < 0:
        return unchanged
    return ExactNominal(xi[:, :n], xi[:, n:], key[0], moves, before, _residual(A, B, xi, n))


def _residual(A: np.ndarray, B: np.ndarray, xi: np.ndarray, n: int) -> float:
    x, u = xi[:, :n], xi[:, n:]
    return float(np.max(np.abs(x[1:] - x[:-1] @ A.T - u[:-1] @ B.T), initial=0.0))
