"""Online synthesis on a tTLT (onlineControlSynthesis of [27]; Algorithm 2 lines 1–2).

At step k with state z_k the controller keeps a *progress state* (:class:`Progress`): the index of
the current reach task of the plan (:class:`~hierstl.ttlt.plan.Plan`), and the activation
step k_a of its inner G if it is an F G task that has been activated. Observing z_k it first
updates the progress (an F/U task whose accept set contains z_k inside its window is satisfied and
dropped; an F G task is *activated* on entry and satisfied d steps later), then computes

    U(z_k, k) = {v ∈ U′ : A z_k + B v + c (+ E w + p) ∈ X_{k+1}  ∀w ∈ W}

where X_{k+1} is the set of the active tube at k + 1: the current task's tube (not activated), its
inner G tube (activated), or the safety tube E (all tasks done). X_{k+1} is a union of polytopes,
so U(z_k, k) is a union of polytopes in input space, one per piece: {v : H_j B v ≤ h_j − H_j A z_k
− H_j c − h_{EW}(H_j)} ∩ U′ (exact per piece; the robust tightening uses support functions).

For the tree of a disjunction or of overlapping tasks (:class:`~hierstl.ttlt.plan.
DisjunctionPlan`) the progress also records the branch: :meth:`OnlineSynthesizer.initial_progress`
commits to the branch whose root set z₀ lies deepest in (largest distance to the boundary of a
piece containing it: the branch with the most slack; among equally deep branches, the one whose
first target's goal point is nearest), and every later step follows that branch's plan.

Choice rules: any element of U(z_k, k) may be applied (Algorithm 2 line 2); which one is the
``rule`` of :class:`OnlineSynthesizer` (documented there, with ``gain`` and ``max_step``).

Speed: every distinct tube set is compiled once (stacked, padded H-representations mapped to input
space, and for every subset S of at most n_v rows the affine map g ↦ argmin{‖v − c‖ : G_S v = g_S}
and, for the margin rule, the inverse of every (n_v + 1)-row system). A step is then a few batched
NumPy operations: closest points by active-set enumeration (exact for convex pieces: the
projection is the feasible candidate of least distance), margin points by vertex enumeration of
the (v, r) linear program. No optimization problem is built or solved online.

Tolerance: a constraint counts as satisfied when violated by at most ``tol·(1 + |g|)`` (default
1e-9). States on tube boundaries (the least-norm rule hugs them) are therefore accepted within
that tolerance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hierstl._memo import IdentityMemo
from hierstl.errors import InfeasibleStepError, NotSatisfiableError
from hierstl.sets import PolytopeUnion

from ._compiled import (
    TOL,
    InputConstraint,
    MembershipTest,
    as_input_polytope,
    compile_input,
    membership_depth,
    set_pieces,
)
from .explain import explain_unsatisfiable, is_empty_set
from .plan import DisjunctionPlan, ModePlan, Plan, TaskPlan
from .tree import TTLT, empty_set

__all__ = [
    "DEFAULT_MARGIN_FRACTION",
    "OnlineSynthesizer",
    "Progress",
    "StepInfo",
]

#: Default ``margin`` of the choice rules as a fraction of the tree's ε.
DEFAULT_MARGIN_FRACTION = 0.01



@dataclass(frozen=True)
class Progress:
    """Which task is current, whether its inner G is activated, and what has happened.

    ``satisfied[i]``/``activated[i]`` are the steps at which task i was satisfied/activated
    (``None`` if not yet). ``branch``: for the tree of a disjunction, the index of the branch
    committed to at k = 0 (the task indices are that branch's). ``mode``/``next_mode``: for the
    tree of the general construction, the pending obligations (node, activation step) at the
    current step and the ones the last choice committed to for the next step.

    Attributes
    ----------
    task : int
        The current task's index.
    activation : int or None
        The step at which its inner G was activated.
    satisfied : tuple of int or None
        The step at which each task was satisfied.
    activated : tuple of int or None
        The step at which each task's inner G was activated.
    branch : int, optional
        The branch committed to (tree of a disjunction).
    mode : frozenset, optional
        The pending obligations at the current step (general construction).
    next_mode : frozenset, optional
        The pending obligations the last choice committed to.
    """

    task: int
    activation: int | None
    satisfied: tuple[int | None, ...]
    activated: tuple[int | None, ...]
    branch: int | None = None
    mode: frozenset | None = None
    next_mode: frozenset | None = None

    @property
    def done(self) -> bool:
        """All reach tasks satisfied (general construction: nothing but safety pending)."""
        return all(s is not None for s in self.satisfied)


@dataclass(frozen=True)
class StepInfo:
    """What one online step did.

    Attributes
    ----------
    k : int
        The step.
    v : numpy.ndarray
        The chosen abstract input.
    active : str
        The label of the tube that supplied X_{k+1}.
    pieces : int
        Its number of convex pieces.
    feasible_pieces : int
        The pieces with a feasible input.
    events : tuple of str
        What happened (tasks satisfied, activated, branch committed).
    """

    k: int
    v: np.ndarray
    active: str
    pieces: int
    feasible_pieces: int
    events: tuple[str, ...] = ()



# ---------------------------------------------------------------------------------------------
# the synthesizer
# ---------------------------------------------------------------------------------------------


@dataclass(eq=False)
class OnlineSynthesizer:
    """Online synthesis on a constructed tTLT (see the module docstring).

    Parameters
    ----------
    tree
        A tree from :func:`hierstl.ttlt.construct` (it carries its :class:`Plan`).
    rule
        Which element of U(z_k, k) to apply:

        * ``"goal"`` (default): the feasible input closest to the one that moves the state by
          ``gain`` · (g − z_k), capped at length ``max_step``, where g is the current target's
          goal point (the Chebyshev centre of the current task's leaf set; after the last task,
          that task's target, i.e. hold position);
        * ``"least_norm"``: the feasible input of least Euclidean norm (it hugs tube
          boundaries; ``margin`` keeps it inside);
        * ``"margin"``: the feasible input that maximizes the distance of the next state to the
          boundary of its piece of X_{k+1} (pushed inward);
        * a callable ``rule(z, k, pieces) -> v``, given the feasible pieces as (G, g) arrays
          ({v : G v ≤ g} per piece), returning the input.
    gain
        The fraction of the distance to the goal point that the ``"goal"`` rule asks to cover
        in one step, 0 < gain ≤ 1 (1: go there at once; unused by the other rules).
    max_step
        The longest displacement of the state per step that the ``"goal"`` rule asks for, in
        output units (a cruise speed; ``None``: no cap; unused by the other rules).
    drift
        Optional batched ``d(z)`` added to the next state and known at run time (the concrete
        system's nonlinearity p(x) in the direct approach); the tube was built treating it as a
        disturbance, so using its actual value keeps U(z, k) nonempty.
    ball_facets
        Facets of the inscribed polygon replacing a ball input set (as in the construction).
    margin
        Distance the ``goal`` and ``least_norm`` rules keep inside the next tube set when they
        can (each piece shrunk by it; if nothing is left the unshrunk set is used). Default
        (``None``): 1 % of the tree's ε when it has one (:func:`hierstl.hierarchy.initialize`
        records it), else 0. It makes ρ^{φ^ε}(q) > 0 strictly instead of running on the
        tightened boundary.
    """

    tree: TTLT
    rule: str | Callable[..., np.ndarray] = "goal"
    gain: float = 0.25
    max_step: float | None = None
    drift: Callable[[np.ndarray], np.ndarray] | None = None
    ball_facets: int = 64
    margin: float | None = None
    _cache: dict = field(default_factory=dict, repr=False)
    _member: IdentityMemo = field(default_factory=IdentityMemo, repr=False)

    def __post_init__(self) -> None:
        plan = getattr(self.tree, "plan", None)
        if not isinstance(plan, Plan | DisjunctionPlan | ModePlan):
            raise TypeError("OnlineSynthesizer: the tree has no plan (build it with construct)")
        if isinstance(self.rule, str) and self.rule not in ("goal", "least_norm", "margin"):
            raise ValueError(
                f"OnlineSynthesizer: unknown rule {self.rule!r} (goal, least_norm, margin)")
        if not (0 < float(self.gain) <= 1):
            raise ValueError(f"OnlineSynthesizer: gain must be in (0, 1], got {self.gain}")
        if self.max_step is not None and not float(self.max_step) > 0:
            raise ValueError(f"OnlineSynthesizer: max_step must be > 0, got {self.max_step}")
        if self.margin is None:
            eps = getattr(self.tree, "eps", None)
            self.margin = DEFAULT_MARGIN_FRACTION * float(eps) if eps else 0.0
        if not (np.isfinite(float(self.margin)) and float(self.margin) >= 0):
            raise ValueError(f"OnlineSynthesizer: margin must be >= 0, got {self.margin}")
        self.margin = float(self.margin)
        self._margin = self.margin
        model = plan.model
        self.plan = plan
        self.A = np.asarray(model.A, float)
        self.B = np.asarray(model.B, float)
        self.c = np.asarray(model.c, float)
        self.Upoly = as_input_polytope(model.U, self.ball_facets)
        self.Bpinv = np.linalg.pinv(self.B)
        self._erosion = None
        if model.W is not None or model.nonlinearity_bound is not None:
            op = model.predecessor(self.ball_facets, with_nonlinearity=self.drift is None)
            self._erosion = op.erosion
        self._root = self.tree.root
        self._branches: tuple[OnlineSynthesizer, ...] | None = None
        if isinstance(plan, DisjunctionPlan):  # one synthesizer per branch, same rule
            self._branches = tuple(
                OnlineSynthesizer(b, self.rule, self.gain, self.max_step, self.drift,
                                  self.ball_facets, self.margin) for b in plan.branches)
            self._goals: tuple[np.ndarray | None, ...] = ()
        elif isinstance(plan, ModePlan):
            self._goals = tuple(_goal_point(g) for g in plan.goals)
        else:
            self._goals = tuple(self._goal_of(t) for t in plan.tasks)

    @property
    def guaranteed(self) -> bool:
        """Whether this synthesis guarantees φ from every root state: the tree is EXACT or
        INNER (an OUTER/UNKNOWN tree claims nothing; U(z_k, k) may then become empty)."""
        return self.tree.guaranteed

    def _branch_of(self, progress: Progress) -> OnlineSynthesizer | None:
        """The branch synthesizer a disjunction's progress is committed to (else ``None``)."""
        if self._branches is None:
            return None
        if progress.branch is None:
            raise ValueError("OnlineSynthesizer: this tree is a disjunction; start from "
                             "initial_progress(z0), which commits to a branch")
        return self._branches[progress.branch]

    # -- helpers ---------------------------------------------------------------------------
    @staticmethod
    def _goal_of(task: TaskPlan) -> np.ndarray | None:
        """The goal point of a reach task: that of its accept set (U) or its leaf."""
        return _goal_point(task.accept[0] if task.kind == "U" else task.leaf)

    def compiled(self, s: Any, margin: float = 0.0) -> InputConstraint:
        """The compiled input constraint of a target set, each piece shrunk by ``margin``
        (cached by identity).

        Parameters
        ----------
        s : PolytopeUnion
            A tube set.
        margin : float, default 0.0
            How far each piece is shrunk (the ``"margin"`` rule's inner sets).

        Returns
        -------
        InputConstraint
        """
        key = (id(s), margin)
        hit = self._cache.get(key)
        if hit is not None and hit[0] is s:
            return hit[1]
        want_margin = self.rule == "margin" and margin == 0.0
        erosion = self._erosion
        if margin > 0:
            base = self._erosion

            def erosion(H: np.ndarray) -> np.ndarray:
                e = margin * np.linalg.norm(H, axis=1)
                return e if base is None else e + base(H)
        ic = compile_input(s, self.A, self.B, self.c, self.Upoly, erosion, want_margin)
        self._cache[key] = (s, ic)
        return ic

    def membership(self, s: Any) -> MembershipTest:
        """Compiled membership test of a set (cached by identity).

        Parameters
        ----------
        s : PolytopeUnion
            A tube set.

        Returns
        -------
        MembershipTest
        """
        return self._member.get(s, MembershipTest.of)

    def precompile(self) -> int:
        """Compile every set the online synthesis may read; returns the number compiled."""
        if self._branches is not None:
            self.membership(self._root.at(0))
            return sum(b.precompile() for b in self._branches)
        if isinstance(self.plan, ModePlan):
            n0 = len(self._cache)
            for s in self.plan.tubes.values():
                self.compiled(s)
            for alts in self.plan.alternatives.values():
                for Y, _ in alts:
                    self.membership(Y)
            self.membership(self._root.at(0))
            return len(self._cache) - n0
        plan = self._task_plan()
        sets: list[Any] = list(plan.safety.sets) + [plan.tail]
        for t in plan.tasks:
            sets.extend(t.tube.sets)
            if t.inner is not None:
                for _, seq in t.inner.by_activation:
                    sets.extend(seq)
        n0 = len(self._cache)
        for s in sets:
            self.compiled(s)
        for t in plan.tasks:
            for s in t.accept:
                self.membership(s)
        self.membership(self._root.at(0))
        return len(self._cache) - n0

    # -- progress ---------------------------------------------------------------------------
    def initial_progress(self, z0: Any) -> Progress:
        """Progress at k = 0 after checking z₀ ∈ root set.

        Parameters
        ----------
        z0 : array_like
            The initial abstract state.

        Returns
        -------
        Progress

        Raises
        ------
        ValueError
            If ``z0`` has the wrong shape or a non-finite entry.
        NotSatisfiableError
            If ``z0`` is outside the root set (says why).
        """
        z0 = np.asarray(z0, float).reshape(-1)
        if z0.shape != (self.A.shape[0],):
            raise ValueError(f"initial state must have shape ({self.A.shape[0]},), got "
                             f"{z0.shape}")
        if not np.all(np.isfinite(z0)):
            raise ValueError(f"initial state z0 = {z0.tolist()} has a non-finite entry")
        if not self.membership(self._root.at(0)).contains(z0):
            empty = is_empty_set(self._root.at(0))
            why = explain_unsatisfiable(
                self.tree, None if empty else z0,
                lambda s, z: bool(self.membership(s).contains(z)))
            raise NotSatisfiableError(
                f"z0 = {z0.tolist()} is outside the satisfiable set of {self._root.label!r} "
                f"(root tube at k = 0{', which is empty' if empty else ''}): {why}"
            )
        if self._branches is not None:  # commit to the branch z0 lies deepest in
            depth = np.array([membership_depth(b._root.at(0), z0) for b in self._branches])
            tie = depth >= depth.max() - TOL * (1.0 + float(np.abs(z0).max()))
            # ties (z0 equally deep, e.g. in the same piece of the safe set): the branch whose
            # first target is nearest (its goal point), then the first
            dist = np.array([np.linalg.norm(b._goals[0] - z0) if b._goals and b._goals[0]
                             is not None else np.inf for b in self._branches])
            i = int(np.argmin(np.where(tie, dist, np.inf))) if np.isfinite(dist[tie]).any() \
                else int(np.argmax(depth))
            if depth[i] < -TOL * (1.0 + float(np.abs(z0).max())):
                raise NotSatisfiableError(  # pragma: no cover - the root is the branches' union
                    f"z0 = {z0.tolist()} is in the union of the branch roots but in none of them")
            return replace(self._branches[i].initial_progress(z0), branch=i)
        if isinstance(self.plan, ModePlan):
            return Progress(0, None, (), (), mode=self.plan.root_mode)
        m = len(self._task_plan().tasks)
        return Progress(0, None, (None,) * m, (None,) * m)

    def update(self, progress: Progress, z: np.ndarray, k: int) -> tuple[Progress, tuple[str, ...]]:
        """Task progress after observing z_k (satisfy/activate/drop; see module docstring).

        Parameters
        ----------
        progress : Progress
            The progress before step ``k``.
        z : numpy.ndarray
            The state ``z_k``.
        k : int
            The step.

        Returns
        -------
        (Progress, tuple of str)
            The new progress and what happened (events).
        """
        sub = self._branch_of(progress)
        if sub is not None:
            progress, events = sub.update(progress, z, k)
            if k == 0 and isinstance(self.plan, DisjunctionPlan) and progress.branch is not None:
                plan, i = self.plan, progress.branch
                what = ("order of the overlapping tasks" if plan.kind == "orders"
                        else "of the disjunction")
                label = (plan.labels[i] if plan.labels else sub._root.label)
                events = (f"k=0: committed to branch {i + 1} ({what}), {label!r}", *events)
            return progress, events
        if isinstance(self.plan, ModePlan):
            return self._mode_update(progress, k)
        log: list[str] = []
        tasks = self._task_plan().tasks
        while progress.task < len(tasks):
            i = progress.task
            t = tasks[i]
            if progress.activation is None:
                a, b = t.window
                if not (a <= k <= b) or not self.membership(t.accept[k - a]).contains(z):
                    break
                if t.kind == "FG":
                    inner, d = t.inner_g()
                    act = list(progress.activated)
                    act[i] = k
                    progress = replace(progress, activation=k, activated=tuple(act))
                    log.append(f"k={k}: activated {inner.label!r} of {t.label!r}")
                    if d != 0:
                        break
                sat = list(progress.satisfied)
                sat[i] = k
                progress = replace(progress, task=i + 1, activation=None, satisfied=tuple(sat))
                log.append(f"k={k}: satisfied {t.label!r}")
            else:
                if k - progress.activation < t.inner_g()[1]:
                    break
                sat = list(progress.satisfied)
                sat[i] = k
                progress = replace(progress, task=i + 1, activation=None, satisfied=tuple(sat))
                log.append(f"k={k}: satisfied {t.label!r}")
        return progress, tuple(log)

    def active(self, progress: Progress) -> tuple[Any, str]:
        """(the tube object supplying X_{k+1}, its label) for this progress.

        Parameters
        ----------
        progress : Progress
            The current progress.

        Returns
        -------
        (object, str)
        """
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.active(progress)
        if isinstance(self.plan, ModePlan):
            return None, self._mode_label(progress.mode)
        tasks = self._task_plan().tasks
        if progress.task >= len(tasks):
            return None, "safety"
        t = tasks[progress.task]
        if progress.activation is None:
            return t.tube, t.label
        inner = t.inner_g()[0]
        return inner, inner.label

    def target_set(self, progress: Progress, k: int) -> tuple[Any, str]:
        """X_{k+1} for the given progress (after the update at k) and its label.

        Parameters
        ----------
        progress : Progress
            The progress after the update at ``k``.
        k : int
            The step.

        Returns
        -------
        (PolytopeUnion, str)
        """
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.target_set(progress, k)
        if isinstance(self.plan, ModePlan):
            q = progress.next_mode if progress.next_mode is not None else self._mode_of(progress)
            return self.plan.tube_at(k + 1, q), self._mode_label(q)
        plan = self._task_plan()
        if progress.task >= len(plan.tasks):
            return plan.safety_at(k + 1), "safety"
        t = plan.tasks[progress.task]
        if progress.activation is None:
            return t.tube.at(k + 1), t.label
        inner = t.inner_g()[0]
        return inner.at(k + 1 - progress.activation, progress.activation), inner.label

    def current_set(self, progress: Progress, k: int) -> Any:
        """The set of the active tube at step k itself (z_k lies in it on a correct run).

        Parameters
        ----------
        progress : Progress
            The current progress.
        k : int
            The step.

        Returns
        -------
        PolytopeUnion
        """
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.current_set(progress, k)
        if isinstance(self.plan, ModePlan):
            return self.plan.tube_at(k, self._mode_of(progress))
        plan = self._task_plan()
        if progress.task >= len(plan.tasks):
            return plan.safety_at(k)
        t = plan.tasks[progress.task]
        if progress.activation is None:
            return t.tube.at(k)
        return t.inner_g()[0].at(k - progress.activation, progress.activation)

    def feasible_inputs(self, z: Any, k: int, progress: Progress) -> PolytopeUnion:
        """U(z_k, k) as a union of polytopes in input space (for inspection; not the fast path).

        Parameters
        ----------
        z : array_like
            The state ``z_k``.
        k : int
            The step.
        progress : Progress
            The progress after the update at ``k``.

        Returns
        -------
        PolytopeUnion
        """
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.feasible_inputs(z, k, progress)
        z = np.asarray(z, float)
        if isinstance(self.plan, ModePlan) and progress.next_mode is None:
            progress = replace(progress, next_mode=self._mode_choice(z, k, progress)[1])
        s, _ = self.target_set(progress, k)
        ic = self.compiled(s)
        return ic.feasible_union(ic.rhs(z, self._drift(z)))

    def _drift(self, z: np.ndarray) -> np.ndarray | None:
        if self.drift is None:
            return None
        return np.asarray(self.drift(z), float)

    def choose(self, z: np.ndarray, k: int, progress: Progress) -> tuple[np.ndarray, str, int, int]:
        """v_k ∈ U(z_k, k) by the rule.

        Parameters
        ----------
        z : numpy.ndarray
            The state ``z_k``.
        k : int
            The step.
        progress : Progress
            The progress after the update at ``k``.

        Returns
        -------
        (numpy.ndarray, str, int, int)
            ``v_k``, the label of the active tube, its number of pieces and of feasible pieces.

        Raises
        ------
        InfeasibleStepError
            If U(z_k, k) is empty.
        """
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.choose(z, k, progress)
        if isinstance(self.plan, ModePlan):
            vm, _, label, npieces, nfeas = self._mode_choice(np.asarray(z, float), k, progress)
            return vm, label, npieces, nfeas
        s, label = self.target_set(progress, k)
        if s is not None and not s.pieces:  # outside the stored steps, or emptied
            raise InfeasibleStepError(
                f"step {k}: subformula {label!r} can no longer be satisfied (its window has "
                "closed)", k, label)
        goal = None
        if self.rule == "goal":
            i = min(progress.task, len(self._goals) - 1)  # after the last task: hold there
            goal = self._goals[i] if i >= 0 else None
        v, ic, nfeas = self._pick(s, z, k, goal)
        if v is None:
            raise InfeasibleStepError(
                f"step {k}: the feasible input set U(z_k, k) is empty for subformula {label!r} "
                f"(z_k = {np.asarray(z).tolist()})", k, label)
        return v, label, ic.n_pieces, nfeas

    def _desired(self, z: np.ndarray, goal: np.ndarray | None,
                 dr: np.ndarray | None) -> np.ndarray:
        """The input the ``goal`` rule asks for (zero: least norm)."""
        if goal is None:
            return np.zeros(self.B.shape[1])
        drift = self.c if dr is None else self.c + dr
        step = self.gain * (goal - z)
        if self.max_step is not None:
            nrm = float(np.linalg.norm(step))
            if nrm > self.max_step:
                step = step * (self.max_step / nrm)
        return self.Bpinv @ (z + step - self.A @ z - drift)

    def _pick(self, s: Any, z: np.ndarray, k: int,
              goal: np.ndarray | None) -> tuple[np.ndarray | None, InputConstraint, int]:
        """v ∈ U(z, k) for target set ``s`` by the rule (``None`` if empty), keeping the margin
        inside ``s`` when it can."""
        dr = self._drift(z)
        rule = self.rule
        ic = self.compiled(s)
        if callable(rule):
            g = ic.rhs(z, dr)
            return np.asarray(rule(z, k, ic.feasible_union(g)), float), ic, -1
        if rule == "margin" and not ic.universe:
            v, _, nfeas = ic.max_margin(ic.rhs(z, dr))
            return v, ic, nfeas
        c = self._desired(z, goal, dr)
        if self._margin > 0 and not ic.universe:
            icm = self.compiled(s, self._margin)
            v, nfeas = icm.closest(c, icm.rhs(z, dr))
            if v is not None:
                return v, ic, nfeas
        v, nfeas = ic.closest(c, ic.rhs(z, dr))
        return v, ic, nfeas

    def step(self, z: Any, k: int, progress: Progress) -> tuple[np.ndarray, Progress, StepInfo]:
        """One online step: update progress with z_k, then choose v_k.

        Parameters
        ----------
        z : array_like
            The state ``z_k``.
        k : int
            The step.
        progress : Progress
            The progress before step ``k``.

        Returns
        -------
        (numpy.ndarray, Progress, StepInfo)
            ``v_k``, the new progress and what the step did.
        """
        z = np.asarray(z, float)
        progress, events = self.update(progress, z, k)
        if isinstance(self.plan, ModePlan):
            v, q2, label, npieces, nfeas = self._mode_choice(z, k, progress)
            progress = replace(progress, next_mode=q2)
            return v, progress, StepInfo(k, v, label, npieces, nfeas, events)
        v, label, npieces, nfeas = self.choose(z, k, progress)
        return v, progress, StepInfo(k, v, label, npieces, nfeas, events)


    # -- the general construction's plan (modes of pending obligations) --------------------
    def _mode_plan(self) -> ModePlan:
        """The plan of the general construction (this synthesizer's tree was built by it)."""
        if not isinstance(self.plan, ModePlan):
            raise TypeError(f"OnlineSynthesizer: the plan is a {type(self.plan).__name__}, "
                            "not the general construction's")
        return self.plan

    def _task_plan(self) -> Plan:
        """The plan of reach tasks (this synthesizer's tree is a sequenced conjunction)."""
        if not isinstance(self.plan, Plan):
            raise TypeError(f"OnlineSynthesizer: the plan is a {type(self.plan).__name__}, "
                            "not a sequence of reach tasks")
        return self.plan

    def _mode_of(self, progress: Progress) -> frozenset:
        """The pending obligations of ``progress`` (the root mode before the first step)."""
        return progress.mode if progress.mode is not None else self._mode_plan().root_mode

    def _mode_label(self, q: frozenset | None) -> str:
        if not q:
            return "nothing pending"
        return " ∧ ".join(self._mode_plan().labels[i] for i, _ in sorted(q))

    def _mode_goal(self, q: frozenset) -> np.ndarray | None:
        """Goal point: the target of the pending F/U/R obligation with the earliest deadline (else
        of a pending G over a temporal formula: G F T keeps heading for T)."""
        best, best_key = None, None
        plan = self._mode_plan()
        for i, ta in q:
            if self._goals[i] is None or plan.kinds[i] not in ("F", "U", "R", "G"):
                continue
            if plan.kinds[i] == "G" and plan.child_state[i]:
                continue  # a safety constraint: no place to go
            # reach obligations first (earliest deadline), then recurrent G of temporal formulas
            key = (plan.kinds[i] == "G", ta + (plan.windows[i][1] or 0), i)
            if best_key is None or key < best_key:
                best, best_key = self._goals[i], key
        return best

    def _mode_update(self, progress: Progress, k: int) -> tuple[Progress, tuple[str, ...]]:
        q2 = progress.next_mode
        if q2 is None:
            return progress, ()
        q = progress.mode or frozenset()
        plan = self._mode_plan()
        events = tuple(f"k={k}: satisfied {plan.labels[i]!r} (activated at step {ta})"
                       for i, ta in sorted(q - q2) if plan.kinds[i] in ("F", "U", "R"))
        return replace(progress, mode=q2, next_mode=None), events

    def _mode_choice(self, z: np.ndarray, k: int,
                     progress: Progress) -> tuple[np.ndarray, frozenset, str, int, int]:
        """Pick an alternative (Y, q′) of the current mode with z ∈ Y and U(z, k) ≠ ∅ for
        Z(k + 1, q′) — those z meets with the margin first, then fewest obligations left pending
        (so a target is not discharged on its boundary while there is time to go deeper) — and
        v_k in it."""
        plan = self._mode_plan()
        q = self._mode_of(progress)
        alts = sorted(enumerate(plan.alternatives_at(k, q)), key=lambda x: (len(x[1][1]), x[0]))
        admissible = [(Y, q2) for _, (Y, q2) in alts if self.membership(Y).contains(z)]
        if self._margin > 0:  # first the alternatives z meets with the margin (go deeper first)
            deep = [a for a in admissible if membership_depth(a[0], z) >= self._margin]
            admissible = deep + [a for a in admissible if a not in deep]
        for _, q2 in admissible:
            s = plan.tube_at(k + 1, q2)
            if k > plan.horizon and plan.normal(q2) == plan.normal(q) in plan.layers:
                s = self._lower_layer(plan.layers[plan.normal(q)], z)
            if is_empty_set(s):
                continue
            goal = self._mode_goal(q2) if self.rule == "goal" else None
            v, ic, nfeas = self._pick(s, z, k, goal)
            if v is not None:
                return v, q2, self._mode_label(q2), ic.n_pieces, nfeas
        label = self._mode_label(q)
        raise InfeasibleStepError(
            f"step {k}: no alternative of the pending subformulas {label!r} admits an input "
            f"(z_k = {np.asarray(z).tolist()})", k, label)


    def _lower_layer(self, layers: list[Any], z: np.ndarray) -> Any:
        """Waiting on an unbounded reach obligation: the fixpoint layer below z's (z ∈ Zʳ must
        go to Zʳ⁻¹), so the obligation is met in finitely many steps; empty in the first."""
        for r, L in enumerate(layers):
            if self.membership(L).contains(z):
                return layers[r - 1] if r >= 1 else empty_set(len(z))
        return empty_set(len(z))


def _goal_point(s: Any) -> np.ndarray | None:
    """Chebyshev centre of the largest bounded piece of a set (``None`` if none)."""
    if s is None:
        return None
    best, best_r = None, -np.inf
    for p in set_pieces(s):
        if not p.is_bounded():
            continue
        ball = p.chebyshev_ball()
        if ball.radius > best_r:
            best, best_r = np.asarray(ball.center, float), ball.radius
    return best
