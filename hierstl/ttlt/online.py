"""Online synthesis on a tTLT (onlineControlSynthesis of [27]; Algorithm 2 lines 1–2).

At step k with state z_k the controller keeps a *progress state* (:class:`Progress`): the index of
the current reach task of the plan (:class:`~hierstl.ttlt.construct.Plan`), and the activation
step k_a of its inner G if it is an F G task that has been activated. Observing z_k it first
updates the progress (an F/U task whose accept set contains z_k inside its window is satisfied and
dropped; an F G task is *activated* on entry and satisfied d steps later), then computes

    U(z_k, k) = {v ∈ U′ : A z_k + B v + c (+ E w + p) ∈ X_{k+1}  ∀w ∈ W}

where X_{k+1} is the set of the active tube at k + 1: the current task's tube (not activated), its
inner G tube (activated), or the safety tube E (all tasks done). X_{k+1} is a union of polytopes,
so U(z_k, k) is a union of polytopes in input space, one per piece: {v : H_j B v ≤ h_j − H_j A z_k
− H_j c − h_{EW}(H_j)} ∩ U′ (exact per piece; the robust tightening uses support functions).

For the tree of a disjunction or of overlapping tasks (:class:`~hierstl.ttlt.construct.
DisjunctionPlan`) the progress also records the branch: :meth:`OnlineSynthesizer.initial_progress`
commits to the branch whose root set z₀ lies deepest in (largest distance to the boundary of a
piece containing it: the branch with the most slack; among equally deep branches, the one whose
first target's goal point is nearest), and every later step follows that branch's plan.

Choice rules (any element of U(z_k, k) may be applied, Algorithm 2 line 2):

* ``"least_norm"`` — the element of least Euclidean norm;
* ``"margin"`` — the element maximizing the distance r of the next state to the boundary of its
  piece of X_{k+1} (max r s.t. H_j(A z + B v + c) + r ≤ h_j, v ∈ U′), "pushed inward";
* ``"goal"`` (default) — the element closest to the input that moves the state a fraction
  ``gain`` of the way (at most ``max_step``) to the current target: the Chebyshev centre of the
  current task's leaf set (after the last task: that task's target, i.e. hold position);
* a callable ``rule(z, k, pieces) -> v`` receiving the feasible pieces as (G, g) arrays.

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

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hierstl.sets import Ball, Polytope, PolytopeUnion

from .construct import DisjunctionPlan, Plan, TaskPlan, explain_unsatisfiable
from .explain import _set_empty as _is_empty_set
from .tree import EMPTY, TTLT

__all__ = [
    "InfeasibleStepError",
    "NotSatisfiableError",
    "OnlineSynthesizer",
    "Progress",
    "StepInfo",
]

TOL = 1e-9
_MAX_MARGIN_SUBSETS = 20000


class NotSatisfiableError(ValueError):
    """The initial state is outside the satisfiable set (root tube at k = 0)."""


class InfeasibleStepError(RuntimeError):
    """The feasible input set U(z_k, k) is empty (names the step and the active subformula)."""

    def __init__(self, message: str, step: int, label: str) -> None:
        super().__init__(message)
        self.step = step
        self.label = label


@dataclass(frozen=True)
class Progress:
    """Which task is current, whether its inner G is activated, and what has happened.

    ``satisfied[i]``/``activated[i]`` are the steps at which task i was satisfied/activated
    (``None`` if not yet). ``branch``: for the tree of a disjunction, the index of the branch
    committed to at k = 0 (the task indices are that branch's).
    """

    task: int
    activation: int | None
    satisfied: tuple[int | None, ...]
    activated: tuple[int | None, ...]
    branch: int | None = None

    @property
    def done(self) -> bool:
        """All reach tasks satisfied."""
        return all(s is not None for s in self.satisfied)


@dataclass(frozen=True)
class StepInfo:
    """What one online step did."""

    k: int
    v: np.ndarray
    active: str
    pieces: int
    feasible_pieces: int
    events: tuple[str, ...] = ()


# ---------------------------------------------------------------------------------------------
# compiled constraint sets
# ---------------------------------------------------------------------------------------------


def _pieces(s: Any) -> tuple[Polytope, ...]:
    if isinstance(s, PolytopeUnion):
        return tuple(p for p in s.pieces if not p.is_empty())
    if isinstance(s, Polytope):
        return () if s.is_empty() else (s,)
    raise TypeError(f"online: unsupported set {type(s).__name__}")


def _depth(s: Any, z: np.ndarray) -> float:
    """How deep z lies in the set s: the largest, over the pieces, of the smallest slack of z in
    the piece's (unit) rows — its distance to the boundary of the deepest piece containing it
    (negative outside every piece; +inf for the whole space, −inf for no set)."""
    if s is None:
        return np.inf
    if s is EMPTY:
        return -np.inf
    best = -np.inf
    for p in _pieces(s):
        if p.is_empty():
            continue
        A, b = np.asarray(p.A, float), np.asarray(p.b, float)
        best = max(best, float(np.min(b - A @ z)) if b.size else np.inf)
    return best


def _input_polytope(U: Any, ball_facets: int) -> Polytope:
    if isinstance(U, Ball):
        return U.inner_polytope(ball_facets)
    return U


@dataclass(frozen=True, eq=False)
class _Membership:
    """Stacked state-space H-representation for batched membership tests."""

    H: np.ndarray  # (p, m, n)
    h: np.ndarray  # (p, m)
    empty: bool
    universe: bool

    @classmethod
    def of(cls, s: Any) -> _Membership:
        if s is None:
            return cls(np.zeros((0, 0, 0)), np.zeros((0, 0)), False, True)
        if s is EMPTY:
            return cls(np.zeros((0, 0, 0)), np.zeros((0, 0)), True, False)
        ps = _pieces(s)
        if not ps:
            return cls(np.zeros((0, 0, 0)), np.zeros((0, 0)), True, False)
        n = ps[0].dim
        m = max(max(p.A.shape[0] for p in ps), 1)
        H = np.zeros((len(ps), m, n))
        h = np.ones((len(ps), m))
        for j, p in enumerate(ps):
            r = p.A.shape[0]
            H[j, :r] = p.A
            h[j, :r] = p.b
        return cls(H, h, False, False)

    def contains(self, z: np.ndarray, tol: float = TOL) -> bool:
        if self.universe:
            return True
        if self.empty:
            return False
        val = self.H @ z - self.h
        return bool(np.any(np.all(val <= tol * (1.0 + np.abs(self.h)), axis=1)))

    def contains_batch(self, Z: np.ndarray, tol: float = TOL) -> np.ndarray:
        Z = np.asarray(Z, float)
        if self.universe:
            return np.ones(Z.shape[0], bool)
        if self.empty:
            return np.zeros(Z.shape[0], bool)
        val = np.einsum("pmn,bn->bpm", self.H, Z) - self.h
        return np.any(np.all(val <= tol * (1.0 + np.abs(self.h)), axis=2), axis=1)


@dataclass(frozen=True, eq=False)
class _InputConstraint:
    """U(z, k) for one target set: per piece j, {v : G_j v ≤ h_j − HA_j z − Hd_j d(z)}.

    Rows ``0…m_t−1`` come from the target piece, the rest are the rows of U′. Padded rows are
    ``0 ≤ 1`` and never used as active constraints.
    """

    G: np.ndarray  # (p, m, nv)
    Gt: np.ndarray  # (p, nv, m)
    HA: np.ndarray  # (p, m, nx)
    H: np.ndarray  # (p, m, nx) target rows in state space (for a state-dependent drift)
    h: np.ndarray  # (p, m)
    weight: np.ndarray  # (p, m): 1 for target rows, 0 for U′ rows and padding
    valid: np.ndarray  # (p, m) bool
    # projection data: subsets of ≤ nv rows (padded to nv by repeating a row with a zero
    # column in Q); the empty subset (v = c) is included as P = I, Q = 0
    proj: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    margin: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    universe: bool = False

    @property
    def n_pieces(self) -> int:
        return self.G.shape[0]

    def rhs(self, z: np.ndarray, drift: np.ndarray | None) -> np.ndarray:
        g = self.h - self.HA @ z
        if drift is not None:
            g = g - self.H @ drift
        return g

    # candidates: (p, K, nv) with a feasibility mask
    def _candidates(self, c: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx, P, Q, ok = self.proj
        gS = g[:, idx]  # (p, S, k)
        V = P @ c + (Q @ gS[..., None])[..., 0]  # (p, S, nv)
        viol = V @ self.Gt - g[:, None, :]  # (p, S, m)
        feas = np.all(viol <= TOL * (1.0 + np.abs(g[:, None, :])), axis=2) & ok
        return V, feas

    def closest(self, c: np.ndarray, g: np.ndarray) -> tuple[np.ndarray | None, int]:
        """Point of the union closest to ``c`` (None if empty) and the number of nonempty pieces."""
        V, feas = self._candidates(c, g)
        if not feas.any():
            return None, 0
        d = np.sum((V - c) ** 2, axis=2)
        d = np.where(feas, d, np.inf)
        flat = int(np.argmin(d))
        j, i = divmod(flat, d.shape[1])
        return V[j, i].copy(), int(np.count_nonzero(feas.any(axis=1)))

    def max_margin(self, g: np.ndarray) -> tuple[np.ndarray | None, float, int]:
        """Maximizer of the margin r over the union (None if empty)."""
        if self.margin is None:
            raise RuntimeError("margin rule unavailable for this set (too many rows; see docs)")
        idx, Minv, ok = self.margin
        gT = g[:, idx]  # (p, T, nv+1)
        sol = (Minv @ gT[..., None])[..., 0]
        v, r = sol[..., :-1], sol[..., -1]
        viol = v @ self.Gt + r[..., None] * self.weight[:, None, :]
        viol = viol - g[:, None, :]
        feas = np.all(viol <= TOL * (1.0 + np.abs(g[:, None, :])), axis=2) & ok & (r >= -TOL)
        if not feas.any():
            return None, -np.inf, 0
        rr = np.where(feas, r, -np.inf)
        flat = int(np.argmax(rr))
        j, i = divmod(flat, rr.shape[1])
        return v[j, i].copy(), float(rr[j, i]), int(np.count_nonzero(feas.any(axis=1)))

    def feasible_union(self, g: np.ndarray) -> PolytopeUnion:
        pieces = []
        nv = self.G.shape[2]
        for j in range(self.G.shape[0]):
            rows = self.valid[j]
            P = Polytope(self.G[j][rows], g[j][rows])
            if not P.is_empty():
                pieces.append(P)
        return PolytopeUnion(tuple(pieces), nv)


def _compile_input(
    target: Any, A: np.ndarray, B: np.ndarray, c: np.ndarray, Upoly: Polytope,
    erosion: Callable[[np.ndarray], np.ndarray] | None, want_margin: bool,
) -> _InputConstraint:
    nv = B.shape[1]
    nx = A.shape[0]
    Gu, gu = np.asarray(Upoly.A), np.asarray(Upoly.b)
    universe = target is None
    if universe:
        ps: tuple[Polytope, ...] = (Polytope.full(nx),)
    elif target is EMPTY:
        ps = ()
    else:
        ps = tuple(p.remove_redundancy() for p in _pieces(target))
    mt = max((p.A.shape[0] for p in ps), default=0)
    m = mt + Gu.shape[0]
    p_n = len(ps)
    G = np.zeros((p_n, m, nv))
    HA = np.zeros((p_n, m, nx))
    H = np.zeros((p_n, m, nx))
    h = np.ones((p_n, m))
    weight = np.zeros((p_n, m))
    valid = np.zeros((p_n, m), bool)
    for j, P in enumerate(ps):
        r = P.A.shape[0]
        Hj = np.asarray(P.A)
        bj = np.asarray(P.b).copy()
        if erosion is not None and r:
            bj = bj - erosion(Hj)
        G[j, :r] = Hj @ B
        HA[j, :r] = Hj @ A
        H[j, :r] = Hj
        h[j, :r] = bj - Hj @ c
        weight[j, :r] = 1.0
        valid[j, :r] = True
        G[j, mt:] = Gu
        h[j, mt:] = gu
        valid[j, mt:] = True
    # rows of G that vanish (target rows independent of v) cannot be active constraints
    gn = np.linalg.norm(G, axis=2)
    active_ok = valid & (gn > 1e-12)
    idx_all: list[np.ndarray] = [np.zeros((1, nv), int)]
    P_all: list[np.ndarray] = [np.broadcast_to(np.eye(nv), (p_n, 1, nv, nv))]
    Q_all: list[np.ndarray] = [np.zeros((p_n, 1, nv, nv))]
    ok_all: list[np.ndarray] = [np.ones((p_n, 1), bool)]
    for k in range(1, nv + 1):
        subsets = np.array(list(itertools.combinations(range(m), k)), dtype=int).reshape(-1, k)
        if subsets.size == 0:
            continue
        GS = G[:, subsets]  # (p, S, k, nv)
        ok = np.all(active_ok[:, subsets], axis=2)
        M = GS @ np.swapaxes(GS, -1, -2)  # (p, S, k, k)
        det = np.linalg.det(M) if k > 1 else M[..., 0, 0]
        scale = np.prod(np.linalg.norm(GS, axis=3) ** 2, axis=2)
        ok &= np.abs(det) > 1e-10 * np.maximum(scale, 1e-300)
        Msafe = np.where(ok[..., None, None], M, np.eye(k))
        Minv = np.linalg.inv(Msafe)
        Q = np.swapaxes(GS, -1, -2) @ Minv  # (p, S, nv, k)
        P = np.eye(nv) - Q @ GS  # (p, S, nv, nv)
        if k < nv:  # pad to nv columns: repeat the first index, zero columns in Q
            pad = nv - k
            subsets = np.concatenate((subsets, np.repeat(subsets[:, :1], pad, axis=1)), axis=1)
            Q = np.concatenate((Q, np.zeros(Q.shape[:-1] + (pad,))), axis=-1)
        idx_all.append(subsets)
        P_all.append(P)
        Q_all.append(Q)
        ok_all.append(ok)
    proj = (np.concatenate(idx_all, axis=0), np.concatenate(P_all, axis=1),
            np.concatenate(Q_all, axis=1), np.concatenate(ok_all, axis=1))
    margin = None
    if want_margin:
        k = nv + 1
        n_sub = 1
        for i in range(k):
            n_sub = n_sub * (m - i) // (i + 1)
        if 0 < n_sub <= _MAX_MARGIN_SUBSETS and m >= k:
            subsets = np.array(list(itertools.combinations(range(m), k)), dtype=int)
            Aug = np.concatenate((G, weight[..., None]), axis=2)  # (p, m, nv+1)
            AS = Aug[:, subsets]  # (p, T, k, k)
            okT = np.all(valid[:, subsets], axis=2)
            det = np.linalg.det(AS)
            okT &= np.abs(det) > 1e-10
            Asafe = np.where(okT[..., None, None], AS, np.eye(k))
            margin = (subsets, np.linalg.inv(Asafe), okT)
    Gt = np.ascontiguousarray(np.swapaxes(G, 1, 2))
    return _InputConstraint(G, Gt, HA, H, h, weight, valid, proj, margin, universe)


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
        ``"goal"``, ``"least_norm"``, ``"margin"`` or a callable (module docstring).
    gain
        Fraction of the way to the target the ``"goal"`` rule asks for per step (0 < gain ≤ 1).
    max_step
        Optional cap on the length of the displacement the ``"goal"`` rule asks for per step
        (a cruise speed, in output units per step).
    drift
        Optional batched ``d(z)`` added to the next state and known at run time (the concrete
        system's nonlinearity p(x) in the direct approach); the tube was built treating it as a
        disturbance, so using its actual value keeps U(z, k) nonempty.
    ball_facets
        Facets of the inscribed polygon replacing a ball input set (as in the construction).
    """

    tree: TTLT
    rule: str | Callable[..., np.ndarray] = "goal"
    gain: float = 0.25
    max_step: float | None = None
    drift: Callable[[np.ndarray], np.ndarray] | None = None
    ball_facets: int = 64
    _cache: dict = field(default_factory=dict, repr=False)
    _member: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        plan = getattr(self.tree, "plan", None)
        if not isinstance(plan, Plan | DisjunctionPlan):
            raise TypeError("OnlineSynthesizer: the tree has no plan (build it with construct)")
        if isinstance(self.rule, str) and self.rule not in ("goal", "least_norm", "margin"):
            raise ValueError(
                f"OnlineSynthesizer: unknown rule {self.rule!r} (goal, least_norm, margin)")
        if not (0 < float(self.gain) <= 1):
            raise ValueError(f"OnlineSynthesizer: gain must be in (0, 1], got {self.gain}")
        if self.max_step is not None and not float(self.max_step) > 0:
            raise ValueError(f"OnlineSynthesizer: max_step must be > 0, got {self.max_step}")
        model = plan.model
        self.plan = plan
        self.A = np.asarray(model.A, float)
        self.B = np.asarray(model.B, float)
        self.c = np.asarray(model.c, float)
        self.Upoly = _input_polytope(model.U, self.ball_facets)
        self.Bpinv = np.linalg.pinv(self.B)
        self._erosion = None
        if model.W is not None or model.nonlinearity_bound is not None:
            from hierstl.sets import Predecessor

            op = Predecessor(model.A, model.B, model.U, model.W, model.E, model.c,
                             None if self.drift is not None else model.nonlinearity_bound,
                             self.ball_facets)
            self._erosion = op._erosion
        self._root = self.tree.root
        self._branches: tuple[OnlineSynthesizer, ...] | None = None
        if isinstance(plan, DisjunctionPlan):  # one synthesizer per branch, same rule
            self._branches = tuple(
                OnlineSynthesizer(b, self.rule, self.gain, self.max_step, self.drift,
                                  self.ball_facets) for b in plan.branches)
            self._goals: tuple[np.ndarray | None, ...] = ()
        else:
            self._goals = tuple(self._goal_of(t) for t in plan.tasks)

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
        best, best_r = None, -np.inf
        leaf = task.accept[0] if task.kind == "U" else task.leaf
        if leaf is None:
            return None
        for p in _pieces(leaf):
            if not p.is_bounded():
                continue
            ball = p.chebyshev_ball()
            if ball.radius > best_r:
                best, best_r = np.asarray(ball.center, float), ball.radius
        return best

    def compiled(self, s: Any) -> _InputConstraint:
        """The compiled input constraint of a target set (cached by identity)."""
        hit = self._cache.get(id(s))
        if hit is not None and hit[0] is s:
            return hit[1]
        want_margin = self.rule == "margin"
        ic = _compile_input(s, self.A, self.B, self.c, self.Upoly, self._erosion, want_margin)
        self._cache[id(s)] = (s, ic)
        return ic

    def membership(self, s: Any) -> _Membership:
        """Compiled membership test of a set (cached by identity)."""
        hit = self._member.get(id(s))
        if hit is not None and hit[0] is s:
            return hit[1]
        mb = _Membership.of(s)
        self._member[id(s)] = (s, mb)
        return mb

    def precompile(self, horizon: int | None = None) -> int:
        """Compile every set the online synthesis may read; returns the number compiled."""
        if self._branches is not None:
            self.membership(self._root.at(0))
            return sum(b.precompile(horizon) for b in self._branches)
        plan = self.plan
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
        """Progress at k = 0 after checking z₀ ∈ root set (raises NotSatisfiableError)."""
        z0 = np.asarray(z0, float).reshape(-1)
        if z0.shape != (self.A.shape[0],):
            raise ValueError(f"initial state must have shape ({self.A.shape[0]},), got "
                             f"{z0.shape}")
        if not np.all(np.isfinite(z0)):
            raise ValueError(f"initial state z0 = {z0.tolist()} has a non-finite entry")
        if not self.membership(self._root.at(0)).contains(z0):
            empty = _is_empty_set(self._root.at(0))
            why = explain_unsatisfiable(
                self.tree, None if empty else z0,
                lambda s, z: bool(self.membership(s).contains(z)))
            raise NotSatisfiableError(
                f"z0 = {z0.tolist()} is outside the satisfiable set of {self._root.label!r} "
                f"(root tube at k = 0{', which is empty' if empty else ''}): {why}"
            )
        if self._branches is not None:  # commit to the branch z0 lies deepest in
            depth = np.array([_depth(b._root.at(0), z0) for b in self._branches])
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
        m = len(self.plan.tasks)
        return Progress(0, None, (None,) * m, (None,) * m)

    def update(self, progress: Progress, z: np.ndarray, k: int) -> tuple[Progress, tuple[str, ...]]:
        """Task progress after observing z_k (satisfy/activate/drop; see module docstring)."""
        sub = self._branch_of(progress)
        if sub is not None:
            progress, events = sub.update(progress, z, k)
            if k == 0:
                plan = self.plan
                what = ("order of the overlapping tasks" if plan.kind == "orders"
                        else "of the disjunction")
                label = (plan.labels[progress.branch] if plan.labels else sub._root.label)
                events = (f"k=0: committed to branch {progress.branch + 1} ({what}), "
                          f"{label!r}", *events)
            return progress, events
        events: list[str] = []
        tasks = self.plan.tasks
        while progress.task < len(tasks):
            i = progress.task
            t = tasks[i]
            if progress.activation is None:
                a, b = t.window
                if not (a <= k <= b) or not self.membership(t.accept[k - a]).contains(z):
                    break
                if t.kind == "FG":
                    act = list(progress.activated)
                    act[i] = k
                    progress = replace(progress, activation=k, activated=tuple(act))
                    events.append(f"k={k}: activated {t.inner.label!r} of {t.label!r}")
                    if t.inner_window[1] != 0:
                        break
                sat = list(progress.satisfied)
                sat[i] = k
                progress = replace(progress, task=i + 1, activation=None, satisfied=tuple(sat))
                events.append(f"k={k}: satisfied {t.label!r}")
            else:
                d = t.inner_window[1]
                if k - progress.activation < d:
                    break
                sat = list(progress.satisfied)
                sat[i] = k
                progress = replace(progress, task=i + 1, activation=None, satisfied=tuple(sat))
                events.append(f"k={k}: satisfied {t.label!r}")
        return progress, tuple(events)

    def active(self, progress: Progress) -> tuple[Any, str]:
        """(the tube object supplying X_{k+1}, its label) for this progress."""
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.active(progress)
        tasks = self.plan.tasks
        if progress.task >= len(tasks):
            return None, "safety"
        t = tasks[progress.task]
        if progress.activation is None:
            return t.tube, t.label
        return t.inner, t.inner.label

    def target_set(self, progress: Progress, k: int) -> tuple[Any, str]:
        """X_{k+1} for the given progress (after the update at k) and its label."""
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.target_set(progress, k)
        tasks = self.plan.tasks
        if progress.task >= len(tasks):
            return self.plan.safety_at(k + 1), "safety"
        t = tasks[progress.task]
        if progress.activation is None:
            return t.tube.at(k + 1), t.label
        return t.inner.at(k + 1 - progress.activation, progress.activation), t.inner.label

    def current_set(self, progress: Progress, k: int) -> Any:
        """The set of the active tube at step k itself (z_k lies in it on a correct run)."""
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.current_set(progress, k)
        tasks = self.plan.tasks
        if progress.task >= len(tasks):
            return self.plan.safety_at(k)
        t = tasks[progress.task]
        if progress.activation is None:
            return t.tube.at(k)
        return t.inner.at(k - progress.activation, progress.activation)

    def feasible_inputs(self, z: Any, k: int, progress: Progress) -> PolytopeUnion:
        """U(z_k, k) as a union of polytopes in input space (for inspection; not the fast path)."""
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.feasible_inputs(z, k, progress)
        z = np.asarray(z, float)
        s, _ = self.target_set(progress, k)
        ic = self.compiled(s)
        return ic.feasible_union(ic.rhs(z, self._drift(z)))

    def _drift(self, z: np.ndarray) -> np.ndarray | None:
        if self.drift is None:
            return None
        return np.asarray(self.drift(z), float)

    def choose(self, z: np.ndarray, k: int, progress: Progress) -> tuple[np.ndarray, str, int, int]:
        """v_k ∈ U(z_k, k) by the rule; raises InfeasibleStepError if U(z_k, k) is empty."""
        sub = self._branch_of(progress)
        if sub is not None:
            return sub.choose(z, k, progress)
        s, label = self.target_set(progress, k)
        if s is EMPTY:
            raise InfeasibleStepError(
                f"step {k}: subformula {label!r} can no longer be satisfied (its window has "
                "closed)", k, label)
        ic = self.compiled(s)
        dr = self._drift(z)
        g = ic.rhs(z, dr)
        rule = self.rule
        if callable(rule):
            v = np.asarray(rule(z, k, ic.feasible_union(g)), float)
            nfeas = -1
        elif rule == "margin" and not ic.universe:
            v, _, nfeas = ic.max_margin(g)
        else:
            if rule == "goal":
                # after the last task: hold at its target
                i = min(progress.task, len(self._goals) - 1)
                goal = self._goals[i] if i >= 0 else None
                if goal is None:
                    c = np.zeros(self.B.shape[1])
                else:
                    drift = self.c if dr is None else self.c + dr
                    step = self.gain * (goal - z)
                    if self.max_step is not None:
                        nrm = float(np.linalg.norm(step))
                        if nrm > self.max_step:
                            step = step * (self.max_step / nrm)
                    z_des = z + step
                    c = self.Bpinv @ (z_des - self.A @ z - drift)
            else:
                c = np.zeros(self.B.shape[1])
            v, nfeas = ic.closest(c, g)
        if v is None:
            raise InfeasibleStepError(
                f"step {k}: the feasible input set U(z_k, k) is empty for subformula {label!r} "
                f"(z_k = {np.asarray(z).tolist()})", k, label)
        return v, label, ic.n_pieces, nfeas

    def step(self, z: Any, k: int, progress: Progress) -> tuple[np.ndarray, Progress, StepInfo]:
        """One online step: update progress with z_k, then choose v_k."""
        z = np.asarray(z, float)
        progress, events = self.update(progress, z, k)
        v, label, npieces, nfeas = self.choose(z, k, progress)
        return v, progress, StepInfo(k, v, label, npieces, nfeas, events)
