"""The same-dimension abstraction of an stlpy ``LinearSystem``: design, MILP plan, closed loop.

Σ: x⁺ = A x + B u + w, w ∈ W = [−w̄, w̄]^n, y = C x + D u (stlpy's own A, B, C, D).
Σ′: z⁺ = A z + B v (the same A, B, deterministic), z₀ = x₀. Interface u = v − K (x − z) with K
the gain of least ε among discrete LQR gains and near-dead-beat placements of (A, B)
(:func:`hierstl.design.lqr_gain`, :func:`hierstl.design.placed_gain`; w̄ = 0: LQR, Q = R = I).
The error
e = x − z obeys e⁺ = (A − B K) e + w, e₀ = 0, so every e_k lies in the minimal robust
positively invariant set F_∞ = ⊕_{j≥0} (A − B K)^j W. What is used is an **outer**
approximation of F_∞ (sound for every bound below, which must hold for all e it contains):
:func:`hierstl.examples.double_integrator.certify_tracking` sums the first 200 terms of the
series exactly (support functions of the box W) and bounds the tail, per direction. From it:

* the state bounds: X′ = [x_min + ē, x_max − ē] for k ≥ 1 (Pontryagin difference X ⊖ E of a
  box by the error box ē; the plan keeps 1e-7 more, so that re-simulated plans stay inside, and
  drops that margin only when there is no plan with it);
* the input bounds: U′ = [u_min + k̄, u_max − k̄] with k̄_j = sup |(K e)_j| (U ⊖ K E), and
  certify_tracking re-checks u = v − K e ∈ U exactly over U′'s vertices and the error set;
* ε = sup ‖(C − D K) e‖ over the output rows the predicates read (y − ŷ = (C − D K) e with
  ŷ = C z + D v): predicates on inputs are tightened through K. φ^ε is ``tighten(ε)``.

The plan: φ^ε on Σ′ by the MILP encoding of :mod:`hierstl.milp` (Remark 4.1), over
ξ_k = (z_k, v_k), k = 0 … T (v_T is stlpy's last input, read by y_T when D ≠ 0), with
ŷ_k = [C D] ξ_k, the robustness of φ^ε required ≥ 1e-6 (≥ 0 if that is infeasible), no
objective (any such plan). With w̄ = 0, E = {0}, ε = 0 and no tightening: Σ′ is Σ.

Why certify_tracking and not the one-step checks of :mod:`hierstl.relation` (Def. 3.3 with the
ε-ball, Thm 3.1 with V = ‖S e‖): those need an ε-set that the error map maps into itself in one
step, i.e. a norm in which A − B K contracts with the output ball inside it; for stlpy's double
integrator the first block row of A − B K is [I I] whatever K, so ‖A − B K‖₂ ≥ √2 and (as the
module docstring of :mod:`hierstl.design` shows for weighted norms) no ε passes. The error set
here is reached over several steps; certify_tracking bounds it over all of them (exact up to
the stated tail), with the input check u ∈ U of Def. 3.1 done over the same set.

Why this is a guarantee: x_k = z_k + e_k with e_k in the error set, so x_k ∈ X, u_k ∈ U and
‖y_k − ŷ_k‖ ≤ ε for every disturbance in W; ρ^{φ^ε}(ŷ) ≥ 0 then gives ρ^φ(y) ≥ 0 (Section IV).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import highspy
import numpy as np

from hierstl import stl
from hierstl.design import lqr_gain, placed_gain
from hierstl.errors import MilpInfeasibleError
from hierstl.examples.double_integrator import certify_tracking
from hierstl.interface import AffineInterface
from hierstl.milp.encoding import ModelBuilder, RobustnessEncoding, state_bounds, subformula_text
from hierstl.milp.highs_model import highs_model
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.simulation import sample_disturbances
from hierstl.systems import AbstractSystem, ConcreteSystem

from ._stlpy_formula import from_stlpy

__all__ = ["DesignChoice", "SameDimensionPlan", "design_same_dimension", "plan_same_dimension",
           "run_same_dimension", "solve_model", "trajectory_model"]

#: Half-width of U′ when the user set no control bounds (a restriction of Σ′: sound).
DEFAULT_INPUT_BOX = 100.0
#: Extra shrink of the tightened state bounds (plans re-simulated from rounded inputs).
STATE_MARGIN = 1e-7
#: Required robustness of φ^ε in the plan (then 0 when that is infeasible: equality atoms).
PLAN_MARGIN = 1e-6


def _vec(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a, float), precision=4, suppress_small=True,
                           max_line_width=200)


@dataclass(frozen=True, eq=False)
class DesignChoice:
    """What :class:`~hierstl.interop.stlpy.HierarchicalSolver` chose, and why.

    Attributes
    ----------
    abstraction : str
        ``"same dimension"`` (Σ′: z⁺ = A z + B v) or ``"single integrator"`` (the 2-D Σ′).
    reason : str
        Why this abstraction.
    w_bar : float
        The disturbance bound of the design, W = [−w̄, w̄]^n.
    eps : float
        The certified ε (output error bound).
    certified : bool
        Whether the error bounds and u ∈ U are certified (False: ``note`` says why).
    K : (m, n) array
        Error-feedback gain (u = v − K (x − z)); empty for the 2-D abstraction.
    error_bound : (n,) array
        sup |e_i| over the error set (outer approximation of the minimal RPI set).
    v_min, v_max : (m,) arrays
        U′, the abstract input bounds (U ⊖ K E).
    x_min, x_max : (n,) arrays
        The state bounds the plan keeps for k ≥ 1 (X ⊖ E).
    note : str
        The certificate's details or why there is none.
    planner : str
        Who planned φ^ε on the same-dimension Σ′ (the tTLT where n_z ≤ 3, else the MILP) and
        why; empty before a plan.
    """

    abstraction: str
    reason: str
    w_bar: float
    eps: float
    certified: bool
    K: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    error_bound: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v_min: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v_max: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_min: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_max: np.ndarray = field(default_factory=lambda: np.zeros(0))
    note: str = ""
    planner: str = ""

    def __str__(self) -> str:
        lines = [f"abstraction: {self.abstraction} ({self.reason})",
                 f"  w_bar = {self.w_bar:g}, eps = {self.eps:.6g}, certified: "
                 f"{'yes' if self.certified else 'no'}"]
        if self.K.size:
            lines += [f"  K = {_vec(self.K).replace(chr(10), '')}",
                      f"  error bound |e| <= {_vec(self.error_bound)}",
                      f"  U' = [{_vec(self.v_min)}, {_vec(self.v_max)}]",
                      f"  X' = [{_vec(self.x_min)}, {_vec(self.x_max)}] (k >= 1)"]
        if self.planner:
            lines.append(f"  planned by {self.planner}")
        if self.note:
            lines.append(f"  {self.note}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"DesignChoice(\n{self}\n)"


def _certify(A: np.ndarray, B: np.ndarray, K: np.ndarray, M: np.ndarray, U: Polytope,
             V: Polytope, w_bar: float) -> Any:
    n, m = B.shape
    W = Polytope.box(-w_bar * np.ones(n), w_bar * np.ones(n))
    concrete = ConcreteSystem.from_affine(AffineDynamics(A, B, C=M), U, W, 1.0)
    abstract = AbstractSystem.from_affine(AffineDynamics(A, B, C=M), V, 1.0)
    itf = AffineInterface(np.eye(m), np.zeros((m, n)), K, np.eye(n), name="u = v - K(x - z)")
    return certify_tracking(concrete, abstract, itf)


def read_rows(spec: Any) -> tuple[int, ...]:
    """The components of stlpy's signal y that some predicate of ``spec`` reads.

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        Linear predicates only.

    Returns
    -------
    tuple of int
    """
    from stlpy.STL import LinearPredicate, STLTree

    rows: set[int] = set()
    stack = [spec]
    while stack:
        f = stack.pop()
        if isinstance(f, STLTree):
            stack.extend(f.subformula_list)
        elif isinstance(f, LinearPredicate):
            rows.update(int(i) for i in np.flatnonzero(np.asarray(f.a, float).reshape(-1)))
    return tuple(sorted(rows))


#: Input weights r of the LQR screen (Q = I, R = r I): the design keeps the least ε.
LQR_INPUT_WEIGHTS = (10.0, 1.0, 0.1, 0.01)
#: Radii of the near-dead-beat eigenvalue placements screened with them.
PLACED_RADII = (0.01, 0.1)


def _probe(A: np.ndarray, B: np.ndarray, K: np.ndarray, M_y: np.ndarray, U: Polytope,
           w_bar: float) -> tuple[Any, np.ndarray, np.ndarray, float]:
    """The error set's bounds for gain K: (certificate, ē per state, k̄ per input, ε)."""
    n, m = B.shape
    probe = _certify(A, B, K, np.vstack([np.eye(n), K, M_y]), U,
                     Polytope.box(np.zeros(m), np.zeros(m)), w_bar)
    bound = probe.eps_per_output
    eps = math.ceil(float(np.sqrt(np.sum(bound[n + m:] ** 2))) * 1e6) / 1e6
    return probe, bound[:n], bound[n:n + m], eps


def design_same_dimension(sys: Any, spec: Any, bounds: dict[str, np.ndarray], w_bar: float,
                          reason: str) -> DesignChoice:
    """K, the error set's bounds, ε, U′ and X′ for stlpy's ``LinearSystem`` (module docstring).

    K is the gain of least ε among the LQR gains (Q = I, R = r I, r in
    :data:`LQR_INPUT_WEIGHTS`) and the near-dead-beat placements (:data:`PLACED_RADII`) whose
    U ⊖ K E and X ⊖ E are non-empty.

    Parameters
    ----------
    sys : stlpy.systems.LinearSystem
        The system (stabilizable).
    spec : stlpy.STL.STLFormula
        The specification (its predicates say which outputs ε bounds).
    bounds : dict
        ``u_min``, ``u_max``, ``x_min``, ``x_max`` as set by the user (any may be missing).
    w_bar : float
        W = [−w̄, w̄]^n.
    reason : str
        Why this abstraction was chosen (recorded).

    Returns
    -------
    DesignChoice

    Raises
    ------
    NotStabilizableError
        (A, B) is not stabilizable.
    """
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    C, D = np.asarray(sys.C, float), np.asarray(sys.D, float)
    n, m = B.shape
    u_lo = bounds.get("u_min", -DEFAULT_INPUT_BOX * np.ones(m))
    u_hi = bounds.get("u_max", DEFAULT_INPUT_BOX * np.ones(m))
    x_lo = bounds.get("x_min", -np.inf * np.ones(n))
    x_hi = bounds.get("x_max", np.inf * np.ones(n))
    rows = list(read_rows(spec))
    U = Polytope.box(u_lo, u_hi)
    if w_bar == 0:
        return DesignChoice("same dimension", reason, 0.0, 0.0, True, lqr_gain(A, B),
                            np.zeros(n), u_lo, u_hi, x_lo, x_hi,
                            "w_bar = 0: the error is 0, Σ′ is Σ (K = LQR, Q = I, R = I)")
    best = None
    gains: list[tuple[str, np.ndarray | None]] = [
        (f"LQR (Q = I, R = {r:g} I)", lqr_gain(A, B, input_weight=r)) for r in LQR_INPUT_WEIGHTS]
    gains += [(f"eigenvalues of A - B K placed near {p:g}", placed_gain(A, B, p))
              for p in PLACED_RADII]
    for r, K in gains:
        if K is None:
            continue
        M_y = (C - D @ K)[rows] if rows else np.zeros((1, n))
        probe, e_bar, k_bar, eps = _probe(A, B, K, M_y, U, w_bar)
        empty = bool(np.any(u_lo + k_bar > u_hi - k_bar) or np.any(x_lo + e_bar > x_hi - e_bar))
        key = (empty, eps)
        if best is None or key < best[0]:
            best = (key, r, K, M_y, probe, e_bar, k_bar, eps)
    assert best is not None
    (empty, _), r, K, M_y, probe, e_bar, k_bar, eps = best
    v_lo, v_hi = u_lo + k_bar, u_hi - k_bar
    xt_lo, xt_hi = x_lo + e_bar, x_hi - e_bar
    base = (f"K: {r}, least eps of {len(gains)} candidates; error set: outer approximation "
            f"of the minimal RPI set of e+ = (A - B K) e + w (certify_tracking: "
            f"{probe.n_terms} terms + tail {probe.tail_bound:.2g}, spectral radius "
            f"{probe.spectral_radius:.4g})")
    if empty:
        which = ("U ⊖ K E is empty (the input bounds cannot absorb K e)" if np.any(v_lo > v_hi)
                 else "X ⊖ E is empty (the state bounds cannot absorb the error)")
        return DesignChoice("same dimension", reason, w_bar, eps, False, K, e_bar, v_lo, v_hi,
                            xt_lo, xt_hi, f"no certificate at w_bar = {w_bar:g}: {which}; "
                            + base)
    cert = _certify(A, B, K, M_y, U, Polytope.box(v_lo, v_hi), w_bar)
    ok = bool(cert.admissible)
    note = base + ("; u = v - K e in U certified over U' and the error set" if ok else
                   f"; u in U NOT certified (worst facet values {_vec(cert.worst_facet_values)}"
                   f" > {_vec(cert.facet_offsets)})")
    return DesignChoice("same dimension", reason, w_bar, eps, ok, K, e_bar, v_lo, v_hi, xt_lo,
                        xt_hi, note)


@dataclass(frozen=True, eq=False)
class SameDimensionPlan:
    """The plan of φ^ε on Σ′: z (T+1, n), v (T+1, m), the MILP's robustness and seconds."""

    z: np.ndarray
    v: np.ndarray
    milp_robustness: float
    seconds: float
    status: str


def _highs_of(bld: ModelBuilder, time_limit: float) -> highspy.Highs:
    return highs_model(bld, {"time_limit": float(time_limit), "random_seed": 0, "threads": 1,
                             "mip_feasibility_tolerance": 1e-9,
                             "primal_feasibility_tolerance": 1e-9})


def _model(A: np.ndarray, B: np.ndarray, G: np.ndarray, formula: stl.Formula, x0: np.ndarray,
           T: int, design: DesignChoice, margin: float | None
           ) -> tuple[ModelBuilder, np.ndarray, Any]:
    """The MILP over ξ_k = (z_k, v_k): dynamics, U′, X′ (k ≥ 1, shrunk by
    :data:`STATE_MARGIN` when ``margin`` > 0) and ρ^{φ^ε} ≥ ``margin`` (None: maximize ρ)."""
    n, m = B.shape
    V = Polytope.box(design.v_min, design.v_max)
    H = np.vstack([np.eye(n), -np.eye(n)])
    shrink = STATE_MARGIN if margin is not None and margin > 0 else 0.0
    h = np.concatenate([design.x_max, -design.x_min]) - shrink
    keep = np.isfinite(h)
    implied = [(1, T, H[keep], h[keep], "state bounds X ⊖ E")] if keep.any() else []
    zlo, zhi = state_bounds((A, B, np.zeros(n)), V, implied, [(0, x0, x0)], T, formula)
    zlo[1:] = np.maximum(zlo[1:], design.x_min + shrink)
    zhi[1:] = np.minimum(zhi[1:], design.x_max - shrink)
    steps = [(A, B, np.zeros(n))] * T
    vlo, vhi = np.tile(design.v_min, (T + 1, 1)), np.tile(design.v_max, (T + 1, 1))
    return trajectory_model(steps, G, formula, (zlo, zhi), (vlo, vhi), margin)


def trajectory_model(steps: list[tuple[np.ndarray, np.ndarray, np.ndarray]], G: np.ndarray,
                     formula: stl.Formula, z_box: tuple[np.ndarray, np.ndarray],
                     v_box: tuple[np.ndarray, np.ndarray], margin: float | None
                     ) -> tuple[ModelBuilder, np.ndarray, Any]:
    """The MILP "z_{k+1} = A_k z_k + B_k v_k + c_k, (z, v) in their boxes, ρ^φ(G ξ) ≥ margin"
    over ξ_k = (z_k, v_k), k = 0 … T (``margin=None``: maximize ρ instead).

    Parameters
    ----------
    steps : list of (A_k, B_k, c_k)
        The T steps' dynamics (time-varying allowed).
    G : (p, n + m) array
        Output map ŷ_k = G ξ_k.
    formula : Formula
        PNF formula over ŷ (steps as times).
    z_box, v_box : (lo, hi) of (T+1, n) and (T+1, m) arrays
        Column bounds (finite: they give the big-M constants); z_0 fixed by lo = hi.
    margin : float or None
        Required robustness, or None to maximize it.

    Returns
    -------
    (builder, ξ columns (T+1, n+m), root column or ±inf)

    Raises
    ------
    MilpInfeasibleError
        A window selects no sample.
    """
    T = len(steps)
    n, m = z_box[0].shape[1], v_box[0].shape[1]
    bld = ModelBuilder()
    z = bld.cols((T + 1) * n, z_box[0].reshape(-1), z_box[1].reshape(-1)).reshape(T + 1, n)
    v = bld.cols((T + 1) * m, v_box[0].reshape(-1), v_box[1].reshape(-1)).reshape(T + 1, m)
    for k, (Ak, Bk, ck) in enumerate(steps):
        bld.rows(np.hstack([np.eye(n), -Ak, -Bk]), np.concatenate([z[k + 1], z[k], v[k]]), ck,
                 ck)
    xi = np.hstack([z, v])
    enc = RobustnessEncoding(bld, xi, (np.hstack(z_box[:1] + v_box[:1]),
                                       np.hstack(z_box[1:] + v_box[1:])), G, period=1.0,
                             horizon=T, hold=False, norm_sides=32)
    root = enc.encode(formula, 0)
    if root == -math.inf:
        text = subformula_text(formula)
        raise MilpInfeasibleError(f"'{text}' is unsatisfiable on any trajectory (a window "
                                  "selects no sample)", text, "certified", -math.inf, -math.inf)
    if root != math.inf:
        if margin is None:
            bld.cost[int(root)] = -1.0
        else:
            bld.row([int(root)], [1.0], margin, np.inf)
    return bld, xi, root


def solve_model(bld: ModelBuilder, xi: np.ndarray, root: Any, time_limit: float
                ) -> tuple[str, np.ndarray | None, float]:
    """HiGHS on the model of :func:`trajectory_model`.

    Parameters
    ----------
    bld : ModelBuilder
        The model.
    xi : (T+1, n+m) array
        Its ξ columns.
    root : int or float
        The root robustness column (or ±inf).
    time_limit : float
        Seconds.

    Returns
    -------
    (HiGHS status, ξ values or None when no feasible point, root robustness)
    """
    h = _highs_of(bld, time_limit)
    h.run()
    status = h.modelStatusToString(h.getModelStatus())
    if h.getInfo().primal_solution_status != 2:  # no feasible point
        return status, None, -math.inf
    sol = np.asarray(h.getSolution().col_value)
    r = math.inf if root == math.inf else float(sol[int(root)])
    return status, sol[xi], r


def _solve(A: np.ndarray, B: np.ndarray, G: np.ndarray, formula: stl.Formula, x0: np.ndarray,
           T: int, design: DesignChoice, margin: float, time_limit: float
           ) -> tuple[str, np.ndarray | None, float]:
    return solve_model(*_model(A, B, G, formula, x0, T, design, margin), time_limit)


def _diagnose(A: np.ndarray, B: np.ndarray, G: np.ndarray, phi: stl.Formula,
              formula: stl.Formula, x0: np.ndarray, T: int, design: DesignChoice,
              time_limit: float) -> str:
    """Which top-level conjuncts of φ^ε have no plan on their own, and why no margin: the
    largest robustness of φ (and of each such conjunct of φ) on Σ′ within U′ and X′, an upper
    bound from HiGHS, against the ε the disturbance needs (error path only)."""
    conj = list(formula.children) if isinstance(formula, stl.And) else [formula]
    plain = list(phi.children) if isinstance(phi, stl.And) else [phi]
    found, least = [], math.inf
    for i, c in enumerate(conj if len(conj) > 1 else []):
        try:
            status, sol, _ = _solve(A, B, G, c, x0, T, design, 0.0, time_limit)
        except MilpInfeasibleError:
            sol, status = None, "Infeasible"
        if sol is None and status == "Infeasible":
            alone = ""
            if len(plain) == len(conj):
                r = _best_robustness(A, B, G, plain[i], x0, T, design,
                                     min(time_limit, BOUND_TIME_LIMITS[1]))
                least = min(least, r)
                alone = f" (its robustness on Σ′ is at most {_at_most(r)})"
            found.append(f"'{subformula_text(c)}'{alone}")
    if least < design.eps:
        why = (f"; why no margin: φ^ε asks {design.eps:g} at every atom, more than the "
               f"robustness {least + 0.0:.4g} that conjunct of φ can reach on Σ′ within U′, X′")
    else:
        bound = _best_robustness(A, B, G, phi, x0, T, design,
                                 min(time_limit, BOUND_TIME_LIMITS[0]))
        why = (f"; why no margin: the robustness of φ itself on Σ′ within U′, X′ and T = {T} is "
               f"at most {_at_most(bound)} (HiGHS' bound), and φ^ε asks {design.eps:g} at "
               "every atom")
    if len(conj) == 1:
        return why
    if not found:
        return ("; every top-level conjunct has a plan on its own, only their conjunction has "
                "not" + why)
    return "; no plan even for the conjunct(s) " + ", ".join(found) + " alone" + why


def _at_most(bound: float) -> str:
    text = f"{bound + 0.0:.4g}"
    if abs(bound) <= 1e-9:
        text += (" — no margin at all (as with equality atoms, regions of zero width, whose "
                 "robustness is at most 0), so no ε > 0 fits")
    return text


#: Seconds of the maximizations in the diagnosis, of φ and of each conjunct (a bound cut by
#: the limit stays an upper bound, only looser).
BOUND_TIME_LIMITS = (15.0, 2.0)


def _best_robustness(A: np.ndarray, B: np.ndarray, G: np.ndarray, formula: stl.Formula,
                     x0: np.ndarray, T: int, design: DesignChoice, time_limit: float) -> float:
    """An upper bound on ρ^formula over the plans on Σ′ within U′ and X′ (HiGHS' dual bound
    of the maximization; −inf when there is no plan at all)."""
    try:
        bld, _, root = _model(A, B, G, formula, x0, T, design, None)
    except MilpInfeasibleError:
        return -math.inf
    if root in (math.inf, -math.inf):
        return float(root)
    h = _highs_of(bld, time_limit)
    h.run()
    if h.modelStatusToString(h.getModelStatus()) == "Infeasible":
        return -math.inf
    return -float(h.getInfo().mip_dual_bound)


def _snap(v: np.ndarray) -> np.ndarray:
    """Inputs within 1e-8 of a multiple of 2⁻²⁰ moved onto it (HiGHS' tolerance noise); the
    plan keeps whichever of these and the solver's own inputs scores better."""
    grid = np.round(v * 2.0**20) / 2.0**20
    return np.where(np.abs(grid - v) < 1e-8, grid, v)


def plan_same_dimension(sys: Any, spec: Any, x0: np.ndarray, T: int, design: DesignChoice,
                        time_limit: float = 60.0) -> SameDimensionPlan:
    """φ^ε on Σ′ by the MILP (module docstring).

    Parameters
    ----------
    sys : stlpy.systems.LinearSystem
        Σ's matrices.
    spec : stlpy.STL.STLFormula
        φ (linear predicates).
    x0 : (n,) array
        z₀ = x₀.
    T : int
        Horizon (steps).
    design : DesignChoice
        ε, U′, X′.
    time_limit : float
        HiGHS time limit (seconds) of each solve.

    Returns
    -------
    SameDimensionPlan

    Raises
    ------
    MilpInfeasibleError
        No plan (``reason`` "certified": HiGHS proved it; "inconclusive": time limit); the
        message names the subformula (and the conjuncts with no plan on their own).
    """
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    G = np.hstack([np.asarray(sys.C, float), np.asarray(sys.D, float)])
    n = A.shape[0]
    phi = from_stlpy(spec)
    phi_eps = phi.tighten(design.eps) if design.eps > 0 else phi.to_pnf()
    text = subformula_text(phi_eps)
    t0 = time.perf_counter()
    status, xi, r = _solve(A, B, G, phi_eps, x0, T, design, PLAN_MARGIN, time_limit)
    if xi is None and status == "Infeasible":
        status, xi, r = _solve(A, B, G, phi_eps, x0, T, design, 0.0, time_limit)
    if xi is None:
        reason = "certified" if status == "Infeasible" else "inconclusive"
        why = (_diagnose(A, B, G, phi.to_pnf(), phi_eps, x0, T, design, time_limit)
               if reason == "certified" else "")
        raise MilpInfeasibleError(
            f"no plan of φ^ε (ε = {design.eps:g}) on Σ′ = (A, B) from x0 = "
            f"{np.round(x0, 6).tolist()} within T = {T} steps: '{text}' (HiGHS: {status})"
            + why, text, reason, -math.inf, math.nan)
    v_raw = np.clip(xi[:, n:], design.v_min, design.v_max)
    options = [v_raw, _snap(v_raw)]
    candidates = [_simulated(A, B, G, phi_eps, x0, v, design) for v in options]
    quality, z, v = max(candidates, key=lambda c: c[0])
    return SameDimensionPlan(z, v, r, time.perf_counter() - t0, status)


def _simulated(A: np.ndarray, B: np.ndarray, G: np.ndarray, formula: stl.Formula,
               x0: np.ndarray, v: np.ndarray, design: DesignChoice
               ) -> tuple[float, np.ndarray, np.ndarray]:
    """z re-simulated from v, and the worse of ρ^{φ^ε}(ŷ) and the slack of X′ (k ≥ 1)."""
    T, n = v.shape[0] - 1, A.shape[0]
    z = np.empty((T + 1, n))
    z[0] = x0
    for k in range(T):
        z[k + 1] = A @ z[k] + B @ v[k]
    y = np.hstack([z, v]) @ G.T
    rho = float(formula.robustness(y, np.arange(T + 1.0))[0])
    slack = float(min(np.min(z[1:] - design.x_min), np.min(design.x_max - z[1:])))
    return min(rho, slack), z, v


def run_same_dimension(sys: Any, plan: SameDimensionPlan, design: DesignChoice, n_runs: int,
                       w_bar: float, seed: int, disturbances: str
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 2 with the plan: u_k = v_k − K (x_k − z_k) on ``n_runs`` disturbed runs.

    Parameters
    ----------
    sys : stlpy.systems.LinearSystem
        Σ.
    plan : SameDimensionPlan
        z, v.
    design : DesignChoice
        K.
    n_runs : int
        Runs.
    w_bar : float
        W = [−w̄, w̄]^n.
    seed : int
        Seed of the disturbances.
    disturbances : {"uniform", "extreme", "zero"}
        Disturbance model.

    Returns
    -------
    x : (n_runs, T+1, n) array
    u : (n_runs, T+1, m) array
        With u_T (read by y_T when D ≠ 0).
    """
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    n, m = B.shape
    T = plan.z.shape[0] - 1
    W = Polytope.box(-w_bar * np.ones(n), w_bar * np.ones(n))
    w = sample_disturbances(W, n_runs, T, disturbances if w_bar > 0 else "zero", seed)
    x = np.empty((n_runs, T + 1, n))
    u = np.empty((n_runs, T + 1, m))
    x[:, 0] = plan.z[0]
    K = design.K
    for k in range(T + 1):
        u[:, k] = plan.v[k] - (x[:, k] - plan.z[k]) @ K.T
        if k < T:
            x[:, k + 1] = x[:, k] @ A.T + u[:, k] @ B.T + w[:, k]
    return x, u
