"""Algorithms 1 and 2 of the paper and the hierarchical closed loop.

* :func:`initialize` — Algorithm 1: φ^ε from φ, then the tTLT of φ^ε on the abstract system Σ′.
* :func:`hierarchical_step` — Algorithm 2, one round: U(z_k, k) from the tree, v_k ∈ U(z_k, k),
  z_{k+1} = g(z_k, v_k), u_k = u_v(v_k, x_k, z_k), x_{k+1} = f(x_k, u_k, w_k) — batched over
  any number of concrete realizations sharing one abstract trajectory.
* :func:`closed_loop` — the abstract trajectory once (it does not depend on the disturbance),
  then every concrete realization, vectorized over realizations, with the per-realization report
  of Section V: ρ^φ(y), max_k ‖y_k − q_k‖, u_k ∈ U ∀k, entering/leaving times of target regions,
  and for the abstract run ρ^{φ^ε}(q).

Theorem 4.1/4.2 is what makes the concrete runs satisfy φ: ρ^{φ^ε}(q) ≥ 0 and
‖y_k − q_k‖ ≤ ε ∀k imply ρ^φ(y) ≥ 0. The report checks both sides independently; it does not
assume the theorem.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hierstl._html import html_notes, html_table, html_title
from hierstl._validation import (
    as_float_array,
    as_vector,
    check_finite,
    check_memory,
    integer_at_least,
    positive_precision,
)
from hierstl.errors import ArgumentError, ArgumentTypeError, NotSatisfiableError
from hierstl.interface import AffineInterface
from hierstl.sets import Approximation, Ball, PolytopeUnion, combine
from hierstl.sets.queries import set_contains
from hierstl.simulation import (
    input_provider,
    sample_disturbances,
    simulate_steps,
    validate_disturbances,
)
from hierstl.stl import Formula
from hierstl.systems import AbstractSystem
from hierstl.ttlt import TTLT, construct_abstract, explain_unsatisfiable
from hierstl.ttlt.explain import contains_point, is_empty_set
from hierstl.ttlt.online import OnlineSynthesizer, Progress, StepInfo

__all__ = [
    "AbstractRun",
    "ClosedLoopResult",
    "ConcreteRuns",
    "HierarchicalController",
    "HierarchicalStep",
    "closed_loop",
    "event_times",
    "hierarchical_initial_set",
    "hierarchical_step",
    "initialize",
]


def initialize(abstract: Any, formula: Any, eps: float, *, z0: Any = None,
               **construct_kw: Any) -> TTLT:
    """Algorithm 1: obtain φ^ε from φ (``formula.tighten(eps)``), build T_{φ^ε} on Σ′.

    Algorithm 1 says "infeasible" when the initial state is outside the root set: an empty root
    set, or ``z0`` (if given) outside it, raises :class:`~hierstl.errors.NotSatisfiableError`
    naming the subformula and the step.

    Parameters
    ----------
    abstract
        The abstract system Σ′ (:class:`hierstl.systems.AbstractSystem`, affine).
    formula
        φ (PNF or convertible).
    eps
        The precision ε > 0 of the robust approximate simulation relation.
    z0
        Optional initial abstract state to check against the root set at k = 0.
    **construct_kw
        Passed to :func:`hierstl.ttlt.construct` (``domain``, ``ball_facets``, …).

    Returns
    -------
    TTLT
        T_{φ^ε}, with ``eps`` recorded (the online choice rules keep a margin of a fraction of
        it inside the tubes).

    Raises
    ------
    NotSatisfiableError
        The root set is empty, or ``z0`` lies outside it.
    """
    eps = _checked_eps(eps, "initialize")
    if not isinstance(abstract, AbstractSystem):
        raise ArgumentTypeError(f"initialize: argument abstract must be an AbstractSystem, got "
                                f"{type(abstract).__name__}")
    if not isinstance(formula, Formula):
        raise ArgumentTypeError(
            f"initialize: argument formula must be an STL Formula (hierstl.stl.parse "
                        f"a text first), got {type(formula).__name__} {formula!r}")
    tree = replace(construct_abstract(abstract, formula.tighten(eps), **construct_kw), eps=eps)
    root = tree.root.at(0)
    if is_empty_set(root):
        raise NotSatisfiableError(
            f"initialize: infeasible (Algorithm 1): the satisfiable set of {tree.root.label!r} "
            f"is empty: {explain_unsatisfiable(tree)}")
    if z0 is not None:
        z = as_vector(z0, "initialize: argument z0", tree.plan.model.n_x)
        if not contains_point(root, z):
            raise NotSatisfiableError(
                f"initialize: infeasible (Algorithm 1): z0 = {z.tolist()} is outside the "
                f"satisfiable set of {tree.root.label!r}: {explain_unsatisfiable(tree, z)}")
    return tree


def hierarchical_initial_set(tree: TTLT, eps: float, ball_facets: int = 64) -> PolytopeUnion:
    """{x₀ : ∃z₀ ∈ S^{Σ′}_{φ^ε}, ‖h(x₀) − κ(z₀)‖ ≤ ε} for identity output maps: S ⊕ B_ε.

    The ball is replaced by its inscribed ``ball_facets``-gon, so the result is flagged INNER
    (Hausdorff error ε(1 − cos(π/n)) in 2-D); each piece of S is summed separately (exact for
    unions: (⋃ Sᵢ) ⊕ B = ⋃ (Sᵢ ⊕ B)).

    Raises
    ------
    ValueError
        If the tree was not built on an abstract system with κ = identity.

    Parameters
    ----------
    tree : TTLT
        T_{φ^ε} on Σ′.
    eps : float
        ε > 0.
    ball_facets : int
        Facets of the polygon replacing B_ε.

    Returns
    -------
    PolytopeUnion
        Flagged INNER (or worse, from the tree's flag).
    """
    plan = tree.plan
    C = np.asarray(plan.model.C)
    if tree.system != "abstract" or C.shape[0] != C.shape[1] or not np.allclose(C, np.eye(len(C))):
        raise ArgumentError("hierarchical_initial_set: needs the tree of Σ′ with κ = identity "
                         "(then h = identity is assumed for Σ as well)")
    eps = _checked_eps(eps, "hierarchical_initial_set")
    S = tree.satisfiable_set()
    ball = Ball(np.zeros(C.shape[0]), eps).inner_polytope(ball_facets)
    pieces = S.pieces if isinstance(S, PolytopeUnion) else (S,)
    out = [p.minkowski_sum(ball) for p in pieces if not p.is_empty()]
    flag = combine(S.approximation, Approximation.INNER)
    return PolytopeUnion(tuple(q.with_approximation(flag) for q in out), C.shape[0], flag)


@dataclass(eq=False)
class HierarchicalController:
    """Everything Algorithm 2 needs: T_{φ^ε}, Σ, Σ′, u_v and the online choice rule.

    Parameters
    ----------
    tree
        T_{φ^ε} from :func:`initialize`.
    concrete, abstract
        Σ and Σ′.
    interface
        The admissible control interface u_v (batched callable ``u_v(v, x, z)``).
    rule, gain, max_step
        Choice rule of :class:`~hierstl.ttlt.online.OnlineSynthesizer`.
    """

    tree: TTLT
    concrete: Any
    abstract: Any
    interface: Any
    rule: Any = "goal"
    gain: float = 0.25
    max_step: float | None = None
    synthesizer: OnlineSynthesizer = field(init=False)

    def __post_init__(self) -> None:
        if self.tree.system != "abstract":
            raise ArgumentError("HierarchicalController: the tree must be built on the abstract "
                             "system (initialize)")
        self.synthesizer = OnlineSynthesizer(self.tree, rule=self.rule, gain=self.gain,
                                             max_step=self.max_step)
        self._stacked: tuple[np.ndarray, np.ndarray] | None = (
            self.interface.stacked() if isinstance(self.interface, AffineInterface) else None)

    def u_v(self, v: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Batched interface; the affine case is evaluated as u = R v + L [x; z].

        Parameters
        ----------
        v : numpy.ndarray
            Abstract input ``(n_v,)``.
        x : numpy.ndarray
            Concrete states ``(B, n_x)``.
        z : numpy.ndarray
            Abstract state ``(n_z,)``.

        Returns
        -------
        numpy.ndarray
            ``(B, n_u)``.
        """
        if self._stacked is not None:
            R, L = self._stacked
            nx = x.shape[-1]
            return v @ R.T + x @ L[:, :nx].T + z @ L[:, nx:].T
        return np.asarray(self.interface(np.broadcast_to(v, x.shape[:-1] + v.shape[-1:]), x,
                                         np.broadcast_to(z, x.shape[:-1] + z.shape[-1:])))


@dataclass(frozen=True)
class HierarchicalStep:
    """Output of one round of Algorithm 2.

    Parameters
    ----------
    v : numpy.ndarray
        v_k ∈ U(z_k, k).
    z_next : numpy.ndarray
        z_{k+1}.
    u : numpy.ndarray
        u_k = u_v(v_k, x_k, z_k) per realization.
    x_next : numpy.ndarray
        x_{k+1} per realization.
    progress : Progress
        Task progress after the step.
    info : StepInfo
        The synthesizer's record of the step.
    """

    v: np.ndarray
    z_next: np.ndarray
    u: np.ndarray
    x_next: np.ndarray
    progress: Progress
    info: StepInfo


def hierarchical_step(
    ctrl: HierarchicalController, x: Any, z: Any, k: int, progress: Progress, w: Any
) -> HierarchicalStep:
    """Algorithm 2 (hierarchicalControlSynthesis), one round, batched over realizations.

    Parameters
    ----------
    ctrl
        The controller.
    x
        Concrete state(s) x_k, shape (n_x,) or (B, n_x).
    z
        Abstract state z_k, shape (n_z,).
    k
        Time step.
    progress
        Task progress before observing z_k.
    w
        Disturbance(s) w_k, shape (n_w,) or (B, n_w) (line 5: "implement u_k, obtain x_{k+1}").

    Returns
    -------
    HierarchicalStep
    """
    z = np.asarray(z, float)
    v, progress, info = ctrl.synthesizer.step(z, k, progress)  # lines 1–2
    z_next = np.asarray(ctrl.abstract.step(z, v), float)  # line 3
    x = np.asarray(x, float)
    u = ctrl.u_v(v, x, z)  # line 4
    x_next = np.asarray(ctrl.concrete.step(x, u, np.asarray(w, float)), float)  # line 5
    return HierarchicalStep(v, z_next, u, x_next, progress, info)


# ---------------------------------------------------------------------------------------------
# closed loop
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AbstractRun:
    """The abstract trajectory: z (T+1, n_z), q, v (T, n_v), events, ρ^{φ^ε}(q, 0).

    ``active[k]`` labels the tube that supplied X_{k+1} at step k; ``tube_sets[k]`` is the set
    of the active tube at step k itself (z_k lies in it), for k = 0…T.

    Parameters
    ----------
    times : (T+1,) array
    z, q : arrays
        States and outputs (T+1 samples).
    v : (T, n_v) array
        Inputs.
    active : tuple of str
        Label of the active tube per step.
    events : tuple of str
        The synthesizer's log.
    progress : Progress
        Final task progress.
    rho_eps : float
        ρ^{φ^ε}(q, 0).
    v_in_V : bool
        v_k ∈ U′ for all k.
    tube_sets : tuple
        The active tube's set per step.
    """

    times: np.ndarray
    z: np.ndarray
    q: np.ndarray
    v: np.ndarray
    active: tuple[str, ...]
    events: tuple[str, ...]
    progress: Progress
    rho_eps: float
    v_in_V: bool
    tube_sets: tuple[Any, ...] = ()


@dataclass(frozen=True, eq=False)
class ConcreteRuns:
    """B concrete realizations and their per-realization report.

    ``enter[name]``/``leave[name]``: time (s) of the first sample with y_k in the region and of
    the first sample after it outside (NaN if none). ``w_in_W[r]`` is False for a run whose
    disturbance left W (then the guarantee does not apply to it; ``first_w_violation`` gives
    the step).

    Parameters
    ----------
    x, y, u, w : arrays
        States, outputs, inputs, disturbances (B realizations).
    rho : (B,) array
        ρ^φ(y, 0).
    max_error : (B,) array
        max_k ‖y_k − q_k‖.
    error : (B, T+1) array
        ‖y_k − q_k‖.
    u_in_U : (B,) bool array
        u_k ∈ U for all k.
    first_u_violation : (B,) int array
        First step with u_k ∉ U (−1: none).
    w_in_W : (B,) bool array
        The disturbance stayed in W.
    first_w_violation : (B,) int array
        First step with w_k ∉ W (−1: none).
    enter, leave : dict
        Region name → times (s).
    """

    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    w: np.ndarray
    rho: np.ndarray
    max_error: np.ndarray
    error: np.ndarray
    u_in_U: np.ndarray
    first_u_violation: np.ndarray
    w_in_W: np.ndarray
    first_w_violation: np.ndarray
    enter: dict[str, np.ndarray]
    leave: dict[str, np.ndarray]

    @property
    def n_runs(self) -> int:
        """Number of realizations."""
        return self.x.shape[0]


@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """Abstract run + concrete realizations + what was checked.

    Parameters
    ----------
    abstract : AbstractRun
    concrete : ConcreteRuns
    eps : float
        ε.
    formula : Formula
        φ.
    formula_eps : Formula
        φ^ε.
    """

    abstract: AbstractRun
    concrete: ConcreteRuns
    eps: float
    formula: Any
    formula_eps: Any

    @property
    def all_satisfied(self) -> bool:
        """Every realization has ρ^φ(y) ≥ 0."""
        return bool(np.all(self.concrete.rho >= 0))

    @property
    def precision_kept(self) -> bool:
        """max_k ‖y_k − q_k‖ ≤ ε for every realization."""
        return bool(np.all(self.concrete.max_error <= self.eps))

    @property
    def inputs_admissible(self) -> bool:
        """u_k ∈ U for every k and realization."""
        return bool(np.all(self.concrete.u_in_U))

    def summary(self) -> str:
        """A few lines with the numbers of the report.

        Returns
        -------
        str
        """
        c = self.concrete
        lines = [
            f"abstract run: rho^(phi^eps)(q) = {self.abstract.rho_eps:.4g}, "
            f"v in U' for all k: {self.abstract.v_in_V}",
            f"{c.n_runs} concrete runs: min rho^phi(y) = {c.rho.min():.4g} "
            f"(all >= 0: {self.all_satisfied}); max_k ||y_k - q_k|| <= {c.max_error.max():.4g} "
            f"(eps = {self.eps:g}); u_k in U for all k: {self.inputs_admissible}",
        ]
        if not np.all(c.w_in_W):
            bad = np.flatnonzero(~c.w_in_W)
            lines.append(f"disturbance outside W in runs {bad.tolist()[:10]} (steps "
                         f"{c.first_w_violation[bad].tolist()[:10]}): guarantee void there")
        for name in c.enter:
            e, lv = c.enter[name], c.leave[name]
            lines.append(f"region {name}: enter at {_span_text(e)} s, leave at {_span_text(lv)} s")
        lines += [f"event: {e}" for e in self.abstract.events]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        c = self.concrete
        rows: list[tuple[str, Any]] = [
            ("ρ^(φ^ε)(q), abstract run", self.abstract.rho_eps),
            ("v_k ∈ U′ for all k", self.abstract.v_in_V),
            ("concrete runs", c.n_runs),
            ("min ρ^φ(y)", float(c.rho.min())),
            ("all runs satisfy φ", self.all_satisfied),
            ("max_k ‖y_k − q_k‖", float(c.max_error.max())),
            ("ε", self.eps),
            ("precision kept", self.precision_kept),
            ("u_k ∈ U for all k and runs", self.inputs_admissible),
        ]
        if not np.all(c.w_in_W):
            rows.append(("runs with w ∉ W (guarantee void)", np.flatnonzero(~c.w_in_W).tolist()))
        for name in c.enter:
            rows.append((f"region {name}: enter / leave (s)",
                         f"{_span_text(c.enter[name])} / {_span_text(c.leave[name])}"))
        return (html_title("hierarchical closed loop (Algorithm 2)")
                + html_table(("quantity", "value"), rows) + html_notes(self.abstract.events))


def _span_text(t: np.ndarray) -> str:
    t = t[np.isfinite(t)]
    if t.size == 0:
        return "never"
    vals = np.unique(t)
    if vals.size <= 4:
        return "/".join(f"{x:g}" for x in vals)
    return f"{vals.min():g}–{vals.max():g}"


def _visits(inside: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First sample of the first visit, first sample after the first longest visit (T if the
    trace ends inside; −1 for both without a visit), per row of a (B, T) bool array."""
    B, T = inside.shape
    d = np.diff(inside.astype(np.int8), axis=1, prepend=0, append=0)  # (B, T + 1)
    r_start, c_start = np.nonzero(d == 1)  # row-major: visits in order within each row
    r_stop, c_stop = np.nonzero(d == -1)  # k-th stop of a row closes its k-th start
    first = np.full(B, -1)
    after = np.full(B, -1)
    if r_start.size:
        length = c_stop - c_start
        order = np.lexsort((c_start, -length, r_start))  # by row, longest first, then earliest
        rows, at = np.unique(r_start[order], return_index=True)
        after[rows] = c_stop[order[at]]
        rows, at = np.unique(r_start, return_index=True)
        first[rows] = c_start[at]
    return first, after, np.any(inside, axis=1)


def event_times(
    y: np.ndarray, times: np.ndarray, regions: dict[str, Any]
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Entering and leaving times per region and realization (NaN when they do not happen).

    A *visit* is a maximal run of consecutive samples with y_k in the region. ``enter`` is the
    time of the first sample of the first visit; ``leave`` is the time of the first sample after
    the longest visit (the first longest one; NaN if the trace ends inside). Short visits
    caused by the disturbance near a boundary thus do not count as "leaving". Vectorized over
    realizations and time (no loop over realizations).

    Parameters
    ----------
    y
        Outputs (B, T, n_y).
    times
        Sample times (T,).
    regions
        name → set accepted by :func:`hierstl.sets.queries.set_contains` (membership with
        tolerance 0).

    Returns
    -------
    enter, leave : dict of str to (B,) array
        Times in seconds (NaN: does not happen).

    Raises
    ------
    ValueError
        If ``y`` or ``times`` has the wrong shape.
    """
    y = np.asarray(y, dtype=float)
    if y.ndim != 3:
        raise ArgumentError(f"event_times: y must have shape (B, T, n_y), got {y.shape}")
    B, T, _ = y.shape
    times = np.asarray(times, dtype=float).reshape(-1)
    if times.shape != (T,):
        raise ArgumentError(f"event_times: times must have shape ({T},) to match y, got "
                         f"{times.shape}")
    padded = np.append(times, np.nan)  # index T: the trace ends inside
    enter: dict[str, np.ndarray] = {}
    leave: dict[str, np.ndarray] = {}
    for name, S in regions.items():
        first, after, visited = _visits(set_contains(S, y, 0.0))
        enter[name] = np.where(visited, padded[first], np.nan)
        leave[name] = np.where(visited, padded[after], np.nan)
    return enter, leave


def closed_loop(
    ctrl: HierarchicalController,
    z0: Any,
    n_steps: int,
    *,
    x0: Any = None,
    n_runs: int = 100,
    disturbances: Any = "uniform",
    seed: Any = 0,
    eps: float,
    formula: Any,
    regions: dict[str, Any] | None = None,
    check_disturbances: str = "raise",
) -> ClosedLoopResult:
    """Run Algorithm 2 for ``n_steps`` steps: abstract once, concrete batched.

    Parameters
    ----------
    ctrl
        The controller (tree, systems, interface, rule).
    z0
        Initial abstract state (must lie in the satisfiable set S^{Σ′}_{φ^ε}).
    n_steps
        Number of inputs; trajectories have ``n_steps + 1`` samples.
    x0
        Initial concrete state(s), (n_x,) or (B, n_x); default κ(z0) when n_x = n_z (identity
        output maps), else required. Each must satisfy ‖h(x₀) − κ(z₀)‖ ≤ ε (X₀).
    n_runs
        Number of realizations when ``disturbances`` is a model name.
    disturbances
        ``"uniform"``, ``"extreme"`` (random vertices of W), ``"zero"``, or an array
        (B, n_steps, n_w) / (n_steps, n_w) of user disturbances.
    seed
        Seed of the disturbance model.
    eps
        ε (for the X₀ check and the precision report).
    formula
        φ (untightened); ρ^φ(y) is reported for it and ρ^{φ^ε}(q) for ``formula.tighten(eps)``.
    regions
        name → output-space set whose entering/leaving times are reported.
    check_disturbances
        ``"raise"``: user disturbances outside W raise (naming run and step); ``"flag"``: they
        are reported in ``w_in_W``/``first_w_violation``.

    Raises
    ------
    NotSatisfiableError
        z0 outside the satisfiable set.
    InfeasibleStepError
        U(z_k, k) empty at some step (names the step and subformula).
    ValueError
        (x0, z0) ∉ X₀, bad shapes, disturbances outside W (``check_disturbances="raise"``).

    Returns
    -------
    ClosedLoopResult
    """
    eps, n_steps, z0 = _closed_loop_arguments(ctrl, z0, n_steps, eps, formula,
                                              check_disturbances)
    _check_runs(ctrl, x0, n_runs, n_steps, disturbances, regions)
    conc = ctrl.concrete
    arun, f_eps = _abstract_run(ctrl, z0, n_steps, eps, formula)
    w, w_ok = _closed_loop_disturbances(conc, disturbances, check_disturbances, n_runs, n_steps,
                                        seed)
    x0a = _initial_states(ctrl, x0, z0, w.shape[0], eps)
    runs = _concrete_runs(ctrl, arun, x0a, w, w_ok, formula, regions)
    return ClosedLoopResult(arun, runs, eps, formula, f_eps)


def _checked_eps(eps: Any, where: str) -> float:
    """ε through :func:`hierstl._validation.positive_precision`, the message naming ``where``."""
    try:
        return positive_precision(eps)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"{where}: {exc}") from None


def _closed_loop_arguments(ctrl: HierarchicalController, z0: Any, n_steps: Any, eps: Any,
                           formula: Any, check_disturbances: Any) -> tuple[float, int, np.ndarray]:
    """The checked ``eps``, ``n_steps`` and ``z0`` of :func:`closed_loop`."""
    if not all(hasattr(ctrl, a) for a in ("abstract", "concrete", "synthesizer", "u_v")):
        raise ArgumentTypeError(f"closed_loop: argument ctrl must be a HierarchicalController "
                                f"(or a controller with its attributes), got "
                                f"{type(ctrl).__name__}")
    if not isinstance(check_disturbances, str) or check_disturbances not in ("raise", "flag"):
        raise ArgumentError(f"closed_loop: argument check_disturbances must be 'raise' or "
                            f"'flag', got {check_disturbances!r}")
    eps = _checked_eps(eps, "closed_loop")
    if not isinstance(formula, Formula):
        raise ArgumentTypeError(f"closed_loop: argument formula must be an STL Formula, got "
                                f"{type(formula).__name__}")
    n_steps = integer_at_least(n_steps, "closed_loop: argument n_steps", 1)
    z0 = as_vector(z0, "closed_loop: argument z0", ctrl.abstract.n_z)
    return eps, n_steps, z0


def _check_runs(ctrl: HierarchicalController, x0: Any, n_runs: Any, n_steps: int,
                disturbances: Any, regions: Any) -> None:
    """Refuse bad ``x0``, ``n_runs``, ``disturbances`` and ``regions`` of :func:`closed_loop`,
    and a number of runs whose arrays would not fit in memory, before anything runs."""
    conc = ctrl.concrete
    if x0 is not None:
        x = as_float_array(x0, "closed_loop: argument x0")
        if x.ndim not in (1, 2) or x.shape[-1] != conc.n_x:
            raise ArgumentError(f"closed_loop: argument x0 must have shape ({conc.n_x},) or "
                                f"(B, {conc.n_x}), got {x.shape}")
        check_finite(x, "closed_loop: argument x0")
    if isinstance(disturbances, str):
        runs = integer_at_least(n_runs, "closed_loop: argument n_runs", 1)
    else:
        w = as_float_array(disturbances, "closed_loop: argument disturbances")
        if w.ndim not in (2, 3):
            raise ArgumentError(f"closed_loop: argument disturbances must have shape "
                                f"(n_steps, n_w) or (B, n_steps, n_w), got {w.shape}")
        runs = w.shape[0] if w.ndim == 3 else 1
    per_run = (n_steps + 1) * (2 * conc.n_x + conc.n_u + conc.n_w + 2 * conc.n_y + 4)
    check_memory(8.0 * runs * per_run, "closed_loop: arguments n_runs and n_steps",
                 f"{runs} runs of {n_steps} steps")
    if regions is not None and not isinstance(regions, dict):
        raise ArgumentTypeError(f"closed_loop: argument regions must be a dict name -> set, got "
                                f"{type(regions).__name__}")


def _abstract_run(ctrl: HierarchicalController, z0: np.ndarray, n_steps: int, eps: float,
                  formula: Formula) -> tuple[AbstractRun, Formula]:
    """The abstract run of Algorithm 2 (once): online synthesis on the tree, and φ^ε."""
    syn, abst = ctrl.synthesizer, ctrl.abstract
    progress = syn.initial_progress(z0)
    z = np.empty((n_steps + 1, abst.n_z))
    v = np.empty((n_steps, abst.n_v))
    z[0] = z0
    active: list[str] = []
    events: list[str] = []
    tube_sets: list[Any] = []
    for k in range(n_steps):
        vk, progress, info = syn.step(z[k], k, progress)
        tube_sets.append(syn.current_set(progress, k))
        v[k] = vk
        z[k + 1] = abst.g(z[k], vk)
        active.append(info.active)
        events.extend(info.events)
    progress, ev = syn.update(progress, z[n_steps], n_steps)
    tube_sets.append(syn.current_set(progress, n_steps))
    events.extend(ev)
    times = np.asarray(abst.times(n_steps), float)
    q = np.asarray(abst.kappa(z), float)
    f_eps = formula.tighten(eps)
    rho_eps = float(np.asarray(f_eps.robustness(q, times))[0])
    v_in_V = bool(np.all(set_contains(abst.V, v, 1e-9)))
    return AbstractRun(times, z, q, v, tuple(active), tuple(events), progress, rho_eps, v_in_V,
                       tuple(tube_sets)), f_eps


def _closed_loop_disturbances(conc: Any, disturbances: Any, check_disturbances: str, n_runs: int,
                              n_steps: int, seed: Any) -> tuple[np.ndarray, np.ndarray]:
    """The disturbances ``w`` (B, n_steps, n_w) of the concrete runs and which lie in W."""
    if isinstance(disturbances, str):
        w = sample_disturbances(conc.W, n_runs, n_steps, disturbances, seed)
        return w, np.ones(w.shape[:2], bool)
    w_raw = np.asarray(disturbances, float)
    if w_raw.ndim == 2:
        w_raw = np.broadcast_to(w_raw, (1, *w_raw.shape))
    if check_disturbances == "raise":
        w = validate_disturbances(conc.W, w_raw, w_raw.shape[0], n_steps)[:, :n_steps]
        return w, np.ones(w.shape[:2], bool)
    if w_raw.ndim != 3 or w_raw.shape[1] < n_steps or w_raw.shape[2] != conc.n_w:
        raise ArgumentError(f"closed_loop: disturbances must have shape (B, {n_steps}, "
                         f"{conc.n_w}), got {w_raw.shape}")
    w = w_raw[:, :n_steps]
    return w, set_contains(conc.W, w, 1e-9)


def _initial_states(ctrl: HierarchicalController, x0: Any, z0: np.ndarray, B: int,
                    eps: float) -> np.ndarray:
    """The (B, n_x) initial concrete states, checked to lie in X₀."""
    conc, abst = ctrl.concrete, ctrl.abstract
    if x0 is None:
        if conc.n_x != abst.n_z:
            raise ArgumentError("closed_loop: x0 is required when n_x != n_z")
        x0a = np.broadcast_to(z0, (B, conc.n_x)).copy()
    else:
        x0a = np.asarray(x0, float)
        x0a = np.broadcast_to(x0a, (B, conc.n_x)).copy() if x0a.ndim == 1 else x0a
        if x0a.shape != (B, conc.n_x):
            raise ArgumentError(f"closed_loop: argument x0 must have shape ({conc.n_x},) or "
                                f"({B}, {conc.n_x}), got {x0a.shape}")
    e0 = np.linalg.norm(conc.h(x0a) - abst.kappa(z0), axis=-1)
    if np.any(e0 > eps + 1e-12):
        r = int(np.argmax(e0 > eps + 1e-12))
        raise ArgumentError(f"closed_loop: (x0, z0) not in X0 for run {r}: ||h(x0) - kappa(z0)|| = "
                         f"{e0[r]:.4g} > eps = {eps:g}")
    return x0a


def _concrete_runs(ctrl: HierarchicalController, arun: AbstractRun, x0a: np.ndarray,
                   w: np.ndarray, w_ok: np.ndarray, formula: Formula,
                   regions: dict[str, Any] | None) -> ConcreteRuns:
    """Every concrete realization through ``u_k = u_v(v_k, x_k, z_k)`` (batched), and what is
    checked of it."""
    conc = ctrl.concrete
    z, v, q, times = arun.z, arun.v, arun.q, arun.times
    B, n_steps = w.shape[0], v.shape[0]

    def law(k: int, xk: np.ndarray) -> np.ndarray:  # line 4 of Algorithm 2, batched
        return ctrl.u_v(v[k], xk, z[k])

    x, u, _ = simulate_steps(conc.step, input_provider("u_v", law, conc.n_u, B, n_steps), x0a,
                             n_steps, conc.n_u, conc.U, ("input u", "U", "record"), w)
    y = np.asarray(conc.h(x), float)
    rho = np.asarray(formula.robustness(y, times), float)[:, 0]
    err = np.linalg.norm(y - q[None], axis=-1)
    u_ok = set_contains(conc.U, u, 1e-9)
    first_u = np.where(u_ok.all(axis=1), -1, np.argmax(~u_ok, axis=1))
    first_w = np.where(w_ok.all(axis=1), -1, np.argmax(~w_ok, axis=1))
    enter, leave = event_times(y, times, regions or {})
    return ConcreteRuns(x, y, u, w, rho, err.max(axis=1), err, np.all(u_ok, axis=1), first_u,
                        np.all(w_ok, axis=1), first_w, enter, leave)
