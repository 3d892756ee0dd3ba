"""Controlled predecessors, backward reachable tubes and maximal controlled invariant sets.

Dynamics ``x⁺ = A x + B u + E w + c (+ p(x))`` (the record
:class:`~hierstl.sets.affine.AffineDynamics`) with ``u ∈ U`` (polytope or ball), ``w ∈ W``
(polytope or ball, ``None`` meaning ``W = {0}``) and an optional bounded nonlinearity
``p(x) ∈ P`` for all ``x`` (Section V: ``0.1·sin(x) ∈ [−0.1, 0.1]²``). The operator
:class:`Predecessor` holds the dynamics and the sets once (``Predecessor(dyn, U,
W)``); :func:`backward_reachable_tube` and :func:`maximal_controlled_invariant` take it.

The robust controlled predecessor is

    Pre(S) = {x : ∃u ∈ U, ∀w ∈ W : A x + B u + E w + c ∈ S}.

Algorithm (polytope ``S``, exact): ``S' = S ⊖ (E W)`` row by row (``b_i − h_W(Eᵀ a_i)``, exact
for polytopic and ball ``W``), then ``Pre(S) = {x : A x + c ∈ S' ⊕ (−B U)}``, the preimage of an
H-representation, exact for every ``A`` (a singular ``A`` gives an unbounded cylinder). In 2-D
the Minkowski sum is the closed-form edge merge and, for invertible ``A``, vertices are mapped
along, so no optimization problem is solved. ``method="lifted"`` instead projects the lifted set
``{(x, u) : A x + B u + c ∈ S', u ∈ U}`` onto ``x`` (same set, used as a cross-check).

Soundness flags (see :mod:`.approximation`):

* a ball ``U`` is replaced by its inscribed polygon (INNER, monotone in ``U``);
* the nonlinearity is treated as an extra disturbance: ``W' = E W ⊕ P``. Since ``p(x)`` is a fixed
  function of the state, not an adversary, the result is an INNER approximation of the true Pre;
* unions: for ``W = {0}`` (and no nonlinearity) ``Pre(⋃Sᵢ) = ⋃ Pre(Sᵢ)`` exactly. Otherwise ``⊖``
  does not distribute over ``∪``: a convex union is merged first (exact); a nonconvex one uses
  :meth:`PolytopeUnion.pontryagin_difference` (INNER).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, overload

import numpy as np

from hierstl._validation import integer_at_least
from hierstl.errors import ArgumentError, ArgumentTypeError, ConvergenceError

from . import _polytope_construction as construction
from .affine import AffineDynamics, AffineRecordView
from .approximation import Approximation, combine, flip
from .ball import Ball
from .polytope import Polytope
from .tolerance import ORTHOGONAL_RTOL, slack
from .union import PolytopeUnion

__all__ = [
    "Predecessor",
    "backward_reachable_tube",
    "controlled_predecessor",
    "maximal_controlled_invariant",
]

SetLike = Polytope | PolytopeUnion



def _scaled_orthogonal(M: np.ndarray) -> float | None:
    if M.shape[0] != M.shape[1]:
        return None
    s = np.linalg.svd(M, compute_uv=False)
    if s[0] - s[-1] <= ORTHOGONAL_RTOL * max(1.0, s[0]):
        return float(s[0])
    return None


@dataclass(frozen=True, eq=False)
class Predecessor(AffineRecordView):
    """The operator ``S ↦ Pre(S)`` for fixed dynamics and sets (precomputes ``−B U``, ``E W``).

    The dynamics are the one affine record (:class:`~hierstl.sets.affine.AffineDynamics`,
    validated there); the operator adds the sets.

    Parameters
    ----------
    dynamics : AffineDynamics
        ``x⁺ = A x + B u + E w + c + p(x)``: ``A, B, E, c`` and, if the record has a
        nonlinearity ``p``, its bound (its output map ``C`` plays no part).
    U : Polytope or Ball
        Input set of dimension ``m``.
    W : Polytope, Ball or None
        Disturbance set of dimension ``l`` (the columns of ``E``), or ``None`` for ``W = {0}``.
    nonlinearity_bound : Polytope or None
        A polytope ``P ⊂ ℝⁿ`` with ``p(x) ∈ P`` for every ``x``, for dynamics whose ``p`` is known
        only by this bound; default: the record's own bound (giving both is refused).
    ball_facets : int
        Number of facets of the inscribed polygon replacing a ball ``U``.

    Raises
    ------
    TypeError
        If ``dynamics`` is not an :class:`~hierstl.sets.affine.AffineDynamics`, or ``U`` or
        ``W`` is not a Polytope or Ball.
    ValueError
        If a dimension disagrees, ``W`` is empty, or the nonlinearity bound is given twice or is
        not a nonempty bounded polytope of the state dimension.
    """

    dynamics: AffineDynamics
    U: Polytope | Ball
    W: Polytope | Ball | None = None
    nonlinearity_bound: Polytope | None = None
    ball_facets: int = 64
    _pre: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        dyn = self.dynamics
        if not isinstance(dyn, AffineDynamics):
            raise ArgumentTypeError(
                f"Pre: dynamics must be an AffineDynamics, got {type(dyn).__name__}")
        n = dyn.n_x
        if not isinstance(self.U, Polytope | Ball):
            raise ArgumentTypeError(
                f"Pre: U must be a Polytope or Ball, got {type(self.U).__name__}"
            )
        m = self.U.dim
        if dyn.n_u != m:
            raise ArgumentError(
                f"Pre: U has dimension {m} but B has shape {dyn.B.shape} ({dyn.n_u} inputs)"
            )
        if self.W is not None:
            if not isinstance(self.W, Polytope | Ball):
                raise ArgumentTypeError(
                    f"Pre: W must be a Polytope, Ball or None, got {type(self.W).__name__}"
                )
            if self.W.dim != dyn.n_w:
                raise ArgumentError(f"Pre: W has dimension {self.W.dim} but E has {dyn.n_w} "
                                    f"columns (the state has {n}); give E")
        P = self.nonlinearity_bound
        if dyn.nonlinearity_bound is not None:
            if P is not None:
                raise ValueError("Pre: nonlinearity_bound given twice (the dynamics carry one)")
            P = dyn.nonlinearity_bound
            object.__setattr__(self, "nonlinearity_bound", P)
        if P is not None:
            if not isinstance(P, Polytope) or P.dim != n:
                raise ArgumentError(f"Pre: nonlinearity_bound must be a Polytope of dimension {n}")
            if not P.is_bounded() or P.is_empty():
                raise ArgumentError("Pre: nonlinearity_bound must be a nonempty bounded polytope")

        # input set as a polytope, and its image −B U
        flags: list[Approximation] = []
        if isinstance(self.U, Ball):
            Upoly = self.U.inner_polytope(self.ball_facets)
        else:
            Upoly = self.U
        flags.append(Upoly.approximation)
        negBU = Upoly.affine_image(-dyn.B) if not Upoly.is_empty() else None
        # disturbance: flipped flags, plus INNER for the nonlinearity treatment
        disturbed = False
        if self.W is not None:
            wz = (
                isinstance(self.W, Polytope)
                and self.W.is_bounded()
                and np.allclose(self.W.vertices(), 0.0)
            )
            disturbed = not wz
            flags.append(flip(self.W.approximation))
            if isinstance(self.W, Polytope) and self.W.is_empty():
                raise ArgumentError("Pre: W is empty (then ∀w is vacuous); use W=None for W = {0}")
        if P is not None:
            disturbed = True
            flags.append(combine(flip(P.approximation), Approximation.INNER))
        self._pre.update(n=n, negBU=negBU, flag=combine(flags), disturbed=disturbed)

    @property
    def dim(self) -> int:
        """State dimension."""
        return int(self._pre["n"])

    @property
    def approximation(self) -> Approximation:
        """Flag contributed by the operator itself (U, W, nonlinearity), not by the target."""
        return self._pre["flag"]

    # -- disturbance handling ----------------------------------------------------------------------

    @property
    def is_disturbed(self) -> bool:
        """Whether a disturbance or a nonlinearity erodes the target (``W ≠ {0}`` or ``p``)."""
        return bool(self._pre["disturbed"])

    def erosion(self, rows: np.ndarray) -> np.ndarray:
        """The support ``h_{EW ⊕ P}(a_i)`` of the disturbance (and nonlinearity bound) in the
        direction of each row: ``S ⊖ (E W ⊕ P)`` has offsets ``b_i − h_{EW ⊕ P}(a_i)`` (exact).

        Parameters
        ----------
        rows : numpy.ndarray
            Directions ``a_i``, shape ``(k, n)``.

        Returns
        -------
        numpy.ndarray
            ``(k,)`` support values (zeros without disturbance).
        """
        h = np.zeros(rows.shape[0])
        if self.W is not None and rows.shape[0]:
            h += np.asarray(self.W.support(rows @ self.E), dtype=float)
        if self.nonlinearity_bound is not None and rows.shape[0]:
            h += np.asarray(self.nonlinearity_bound.support(rows), dtype=float)
        return h

    def _disturbance_polytope(self) -> Polytope:
        """``E W ⊕ P`` as a polytope (a ball ``W`` is circumscribed: OUTER, i.e. sound here)."""
        n = self.dim
        D = Polytope.point(np.zeros(n))
        if self.W is not None:
            W = self.W
            if isinstance(W, Ball):
                if W.dim == n and _scaled_orthogonal(self.E) is not None:
                    W = W.affine_image(self.E).outer_polytope(self.ball_facets)
                    D = W
                else:
                    D = W.outer_polytope(max(self.ball_facets, 2 * W.dim)).affine_image(self.E)
            else:
                D = W.affine_image(self.E)
        if self.nonlinearity_bound is not None:
            D = D.minkowski_sum(self.nonlinearity_bound)
        return D

    @overload
    def erode(self, S: Polytope, union_method: str = "auto") -> Polytope: ...

    @overload
    def erode(self, S: PolytopeUnion, union_method: str = "auto") -> PolytopeUnion: ...

    @overload
    def erode(self, S: SetLike, union_method: str = "auto") -> SetLike: ...

    def erode(self, S: SetLike, union_method: str = "auto") -> SetLike:
        """``{y : y + E w + p ∈ S ∀w ∈ W, p ∈ P}`` (exact for polytopes; unions see module doc).

        Parameters
        ----------
        S : Polytope or PolytopeUnion
            The set to erode.
        union_method : str
            Passed to :meth:`PolytopeUnion.pontryagin_difference` for nonconvex unions.

        Returns
        -------
        Polytope or PolytopeUnion
        """
        if not self._pre["disturbed"]:
            return S
        if isinstance(S, Polytope):
            if S.is_empty():
                return S
            return construction.from_rows(Polytope, S.A, S.b - self.erosion(S.A), S.approximation)
        pieces = [p for p in S.pieces if not p.is_empty()]
        if len(pieces) <= 1:
            return PolytopeUnion(tuple(self.erode(p) for p in pieces), S.dim, S.approximation)
        D = self._disturbance_polytope()
        if isinstance(self.W, Ball):
            D = D.with_approximation(combine(D.approximation, Approximation.OUTER))
        res = S.pontryagin_difference(D, method=union_method)
        return res

    # -- the operator ------------------------------------------------------------------------------

    @overload
    def __call__(self, target: Polytope, method: str = "auto",
                 union_method: str = "auto") -> Polytope: ...

    @overload
    def __call__(self, target: PolytopeUnion, method: str = "auto",
                 union_method: str = "auto") -> PolytopeUnion: ...

    @overload
    def __call__(self, target: Ball, method: str = "auto",
                 union_method: str = "auto") -> Ball | Polytope: ...

    @overload
    def __call__(self, target: SetLike, method: str = "auto",
                 union_method: str = "auto") -> SetLike: ...

    @overload
    def __call__(self, target: SetLike | Ball, method: str = "auto",
                 union_method: str = "auto") -> SetLike | Ball: ...

    def __call__(
        self, target: SetLike | Ball, method: str = "auto", union_method: str = "auto"
    ) -> SetLike | Ball:
        """``Pre(target)``; see the module docstring for algorithms and flags.

        Parameters
        ----------
        target
            Polytope, union, or Ball (a ball target is supported in closed form when ``A``, ``B``,
            ``E`` are square scaled orthogonal matrices and ``U``, ``W`` are balls).
        method
            ``"auto"`` (Minkowski sum + preimage) or ``"lifted"`` (projection of the lifted set).
        union_method
            Passed to :meth:`PolytopeUnion.pontryagin_difference` for nonconvex unions with
            disturbances.

        Returns
        -------
        Polytope, PolytopeUnion or Ball
            ``Pre(target)`` with its :class:`Approximation` flag.

        Raises
        ------
        ValueError
            If ``method`` is unknown or the target has another dimension.
        TypeError
            If the target is of an unsupported type (or a Ball without the closed form).
        """
        if method not in ("auto", "lifted"):
            raise ArgumentError(f"Pre: unknown method {method!r}")
        if target.dim != self.dim:
            raise ArgumentError(f"Pre: target has dimension {target.dim}, the state has {self.dim}")
        if isinstance(target, Ball):
            return self._ball_pre(target)
        if not isinstance(target, Polytope | PolytopeUnion):
            raise ArgumentTypeError(f"Pre: unsupported target {type(target).__name__}")
        eroded = self.erode(target, union_method)
        base = combine(eroded.approximation, self.approximation)
        if isinstance(eroded, PolytopeUnion):
            pieces = [self._pre_polytope(p, method) for p in eroded.pieces]
            pieces = [p for p in pieces if not p.is_empty()]
            return PolytopeUnion(tuple(pieces), self.dim, base)
        return self._pre_polytope(eroded, method).with_approximation(base)

    def _pre_polytope(self, S: Polytope, method: str) -> Polytope:
        n = self.dim
        negBU = self._pre["negBU"]
        if negBU is None or S.is_empty():
            return Polytope.empty(n, S.approximation)
        if method == "lifted":
            Up = self.U.inner_polytope(self.ball_facets) if isinstance(self.U, Ball) else self.U
            Al = np.vstack(
                (
                    np.hstack((S.A @ self.A, S.A @ self.B)),
                    np.hstack((np.zeros((Up.n_constraints, n)), Up.A)),
                )
            )
            bl = np.concatenate((S.b - S.A @ self.c, Up.b))
            lifted = construction.from_rows(Polytope, Al, bl)
            return lifted.project(range(n))
        T = S.minkowski_sum(negBU)
        return T.preimage(self.A, self.c)

    def _ball_pre(self, target: Ball) -> Ball | Polytope:
        if self.nonlinearity_bound is not None or not isinstance(self.U, Ball):
            raise ArgumentTypeError(
                "Pre: a Ball target needs a Ball U and no nonlinearity; "
                "approximate the target by a polytope otherwise"
            )
        a = _scaled_orthogonal(self.A)
        b = _scaled_orthogonal(self.B)
        if a is None or b is None or a == 0.0:
            raise ArgumentTypeError(
                "Pre: a Ball target needs A and B to be invertible scaled orthogonal "
                "matrices (then Pre of a ball is a ball)"
            )
        r = target.radius
        shift = self.c + self.B @ self.U.center
        flag = combine(target.approximation, self.U.approximation)
        if self.W is not None:
            if not isinstance(self.W, Ball):
                raise ArgumentTypeError("Pre: a Ball target needs W to be a Ball or None")
            e = _scaled_orthogonal(self.E)
            if e is None:
                raise ArgumentTypeError(
                    "Pre: a Ball target needs E to be a scaled orthogonal matrix"
                )
            r -= e * self.W.radius
            shift = shift + self.E @ self.W.center
            flag = combine(flag, flip(self.W.approximation))
        if r < -slack(target.radius):
            return Polytope.empty(self.dim, flag)
        R = (max(r, 0.0) + b * self.U.radius) / a
        center = np.linalg.solve(self.A, target.center - shift)
        return Ball(center, R, flag)


def controlled_predecessor(
    target: SetLike | Ball,
    A: Any,
    B: Any,
    U: Polytope | Ball,
    W: Polytope | Ball | None = None,
    E: Any = None,
    c: Any = None,
    *,
    nonlinearity_bound: Polytope | None = None,
    method: str = "auto",
    union_method: str = "auto",
    ball_facets: int = 64,
) -> SetLike | Ball:
    """Robust controlled predecessor ``Pre(target)`` (see the module docstring).

    Parameters
    ----------
    target
        A :class:`Polytope`, :class:`PolytopeUnion` or (closed form) :class:`Ball`.
    A, B, E, c
        The matrices of :class:`~hierstl.sets.affine.AffineDynamics` (``E`` default identity,
        ``c`` default 0), validated by that record.
    U, W, nonlinearity_bound, ball_facets
        See :class:`Predecessor`.
    method, union_method
        See :meth:`Predecessor.__call__`.

    Returns
    -------
    Polytope, PolytopeUnion or Ball
        The predecessor, with its :class:`Approximation` flag.
    """
    try:
        dynamics = AffineDynamics(A, B, E, c)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"Pre: {exc}") from None
    op = Predecessor(dynamics, U, W, nonlinearity_bound, ball_facets)
    return op(target, method=method, union_method=union_method)


def _as_union(S: SetLike) -> PolytopeUnion:
    return S if isinstance(S, PolytopeUnion) else PolytopeUnion((S,), S.dim)


def _restrict(S: SetLike, constraint: SetLike | None) -> SetLike:
    if constraint is None:
        return S
    return S.intersect(constraint)


def _operator(pre: Any, who: str) -> Predecessor:
    if isinstance(pre, Predecessor):
        return pre
    if isinstance(pre, AffineDynamics):
        raise ArgumentTypeError(f"{who}: give the operator, Predecessor(dynamics, U, W), "
                        "not the bare dynamics (the sets U and W belong to it)")
    raise ArgumentTypeError(f"{who}: pre must be a Predecessor, got {type(pre).__name__}")


def backward_reachable_tube(
    target: SetLike,
    steps: int,
    pre: Predecessor,
    *,
    constraint: SetLike | None = None,
    within: bool = False,
    simplify: bool = True,
    union_method: str = "auto",
    detect_fixpoint: bool = True,
    max_pieces: int | None = None,
) -> tuple[SetLike, ...]:
    """Backward reachable tube ``(Z₀, …, Z_steps)``.

    ``Z₀ = target ∩ constraint`` and ``Z_j = constraint ∩ Pre(Z_{j−1})``: the states from which
    the target can be reached (robustly) in exactly ``j`` steps while staying in the constraint.
    With ``within=True``: ``Z_j = Z₀ ∪ (constraint ∩ Pre(Z_{j−1}))`` (reach within ``j`` steps, the
    recursion of an eventually operator).

    Parameters
    ----------
    target
        Polytope or union.
    steps
        Number of backward steps (≥ 0).
    pre
        The operator (dynamics, ``U``, ``W``): :class:`Predecessor`
        (``Predecessor(dynamics, U, W)``).
    constraint
        State constraint (polytope or union), or ``None``.
    within
        Accumulate the target (see above).
    simplify
        Simplify unions after every step (exact; keeps piece counts down).
    union_method
        See :meth:`PolytopeUnion.pontryagin_difference` (only used with disturbances).
    detect_fixpoint
        If ``Z_j = Z_{j−1}`` as sets (mutual containment), every later set equals ``Z_j`` because
        each step is a function of the set alone; the remaining entries then repeat ``Z_j``.
        (Not used with ``union_method="pieces"``, whose result depends on the representation.)
    max_pieces
        If given, a union with more pieces keeps only its ``max_pieces`` largest (by volume)
        after simplification: a sound INNER approximation, flagged as such. Exact unions can need
        a number of pieces growing with ``j`` (a drifting target sweeps a nonconvex region).

    Returns
    -------
    tuple
        ``steps + 1`` sets; ``tube[j]`` is ``j`` steps before the target.

    Raises
    ------
    TypeError
        If ``target`` is not a Polytope or union, ``pre`` not a Predecessor, or ``steps`` not
        an integer.
    ValueError
        If ``steps < 0`` or dimensions differ.
    """
    steps, pre = _tube_arguments(target, steps, pre, constraint)
    Z0 = _restrict(target, constraint)
    if isinstance(Z0, PolytopeUnion) and simplify:
        Z0 = Z0.simplify()
    tube: list[SetLike] = [Z0]
    Z = Z0
    can_stop = detect_fixpoint and not (pre.is_disturbed and union_method == "pieces")
    for _ in range(steps):
        Zn = _restrict(pre(Z, union_method=union_method), constraint)
        if within:
            Zn = _as_union(Z0).union(Zn)
        Zn = _tidy(Zn, simplify, max_pieces)
        if can_stop and _same_set(Zn, Z):
            tube.extend([Zn] * (steps + 1 - len(tube)))
            break
        tube.append(Zn)
        Z = Zn
    return tuple(tube)


def _tube_arguments(target: Any, steps: Any, pre: Any, constraint: Any) -> tuple[int, Predecessor]:
    """The checked ``steps`` and operator of :func:`backward_reachable_tube`."""
    steps = integer_at_least(steps, "backward_reachable_tube: steps", 0)
    if not isinstance(target, Polytope | PolytopeUnion):
        raise ArgumentTypeError(
            "backward_reachable_tube: target must be a Polytope or PolytopeUnion"
        )
    if constraint is not None and constraint.dim != target.dim:
        raise ArgumentError("backward_reachable_tube: constraint and target dimensions differ")
    pre = _operator(pre, "backward_reachable_tube")
    if pre.dim != target.dim:
        raise ArgumentError(f"backward_reachable_tube: target has dimension {target.dim}, the "
                         f"state has {pre.dim}")
    return steps, pre


def _tidy(Z: SetLike, simplify: bool, max_pieces: int | None) -> SetLike:
    """A tube entry after the step: simplified, and truncated to ``max_pieces`` (INNER)."""
    if isinstance(Z, PolytopeUnion) and simplify:
        Z = Z.simplify()
    if max_pieces is not None and isinstance(Z, PolytopeUnion) and len(Z) > max_pieces:
        Z = _truncate(Z, int(max_pieces))
    return Z


def _truncate(Z: PolytopeUnion, k: int) -> PolytopeUnion:
    """Keep the ``k`` largest pieces: a subset of ``Z``, flagged INNER."""
    order = np.argsort([-p.volume() for p in Z.pieces], kind="stable")[:k]
    flag = combine(Z.approximation, Approximation.INNER)
    return PolytopeUnion(tuple(Z.pieces[i] for i in sorted(order)), Z.dim, flag)


def _same_set(X: SetLike, Y: SetLike) -> bool:
    """Set equality to tolerance, with cheap rejections first."""
    if X.is_empty() or Y.is_empty():
        return X.is_empty() and Y.is_empty()
    if not (X.is_bounded() and Y.is_bounded()):
        return False
    (lx, hx), (ly, hy) = X.bounds(), Y.bounds()
    tol = slack(float(np.max(np.abs(np.concatenate((lx, hx, ly, hy))))))
    if np.max(np.abs(lx - ly)) > tol or np.max(np.abs(hx - hy)) > tol:
        return False
    return X.is_subset(Y) and Y.is_subset(X)


def _relaxed(S: SetLike, tol: float) -> SetLike:
    def relax(P: Polytope) -> Polytope:
        return Polytope.from_normalized(P.A, P.b + tol, P.approximation, check=False)

    if isinstance(S, Polytope):
        return relax(S)
    return PolytopeUnion(tuple(relax(p) for p in S.pieces), S.dim, S.approximation)


def _gap(Z: SetLike, Zn: SetLike) -> float:
    """Largest amount by which ``Z`` sticks out of ``Zn``'s facets (0 if nested)."""
    if isinstance(Z, Polytope) and isinstance(Zn, Polytope):
        if Z.is_empty():
            return 0.0
        if Zn.is_empty():
            return np.inf
        return float(max(0.0, np.max(np.asarray(Z.support(Zn.A)) - Zn.b)))
    return np.nan


def _invariant_result(S: SetLike, Zn: SetLike, pre: Predecessor) -> SetLike:
    """The converged iterate with its flag (see :func:`maximal_controlled_invariant`)."""
    if Zn.is_empty():
        return Zn.with_approximation(combine(S.approximation, pre.approximation))
    exact_op = pre.approximation is Approximation.EXACT
    if Zn.is_subset(pre(Zn)):
        own = Approximation.EXACT if exact_op else Approximation.INNER
    else:
        own = Approximation.OUTER if exact_op else Approximation.UNKNOWN
    return Zn.with_approximation(combine(S.approximation, own))


def maximal_controlled_invariant(
    S: SetLike,
    pre: Predecessor,
    *,
    max_iter: int = 500,
    tol: float = 0.0,
    return_iterations: bool = False,
) -> SetLike | tuple[SetLike, int]:
    """Largest (robust) controlled invariant subset of ``S`` by ``Z ← S ∩ Pre(Z)`` from ``Z = S``.

    The iterates decrease. The iteration stops when ``Z_k ⊆ Z_{k+1}`` with the facets of
    ``Z_{k+1}`` pushed out by ``tol`` (plus the layer tolerance) — together with
    ``Z_{k+1} ⊆ Z_k`` (by construction) this is containment both ways. The result is then checked
    for invariance, ``Z ⊆ Pre(Z)``:

    * invariant and an exact Pre operator → EXACT (it is controlled invariant and contains every
      controlled invariant subset of ``S``);
    * invariant, inner Pre operator (ball ``U``, nonlinearity, nonconvex union with ``W``) →
      INNER (robustly controlled invariant for the true system);
    * not verified invariant (stopped at ``tol``) → OUTER for an exact operator, else UNKNOWN.

    Parameters
    ----------
    S
        The constraint set (Polytope or union).
    pre
        The operator (dynamics, ``U``, ``W``): :class:`Predecessor`
        (``Predecessor(dynamics, U, W)``).
    max_iter
        Iteration cap.
    tol
        Facet slack of the stopping test (≥ 0).
    return_iterations
        Also return the number of iterations.

    Returns
    -------
    Polytope or PolytopeUnion, or (set, int)
        The invariant set with its flag (and the iteration count).

    Raises
    ------
    TypeError
        If ``S`` is not a Polytope or union, or ``pre`` not a Predecessor.
    ValueError
        If ``tol < 0``.
    ConvergenceError
        After ``max_iter`` iterations without convergence (the message gives the last gap).
    """
    if not isinstance(S, Polytope | PolytopeUnion):
        raise ArgumentTypeError(
            "maximal_controlled_invariant: S must be a Polytope or PolytopeUnion"
        )
    if tol < 0:
        raise ArgumentError(f"maximal_controlled_invariant: tol must be >= 0, got {tol}")
    pre = _operator(pre, "maximal_controlled_invariant")
    Z: SetLike = S
    gap = np.nan
    for k in range(1, int(max_iter) + 1):
        Zn = S.intersect(pre(Z))
        if isinstance(Zn, PolytopeUnion):
            Zn = Zn.simplify()
        elif not Zn.is_empty():
            Zn = Zn.remove_redundancy()
        if Zn.is_empty() or Z.is_subset(_relaxed(Zn, tol)):
            out = _invariant_result(S, Zn, pre)
            return (out, k) if return_iterations else out
        gap = _gap(Z, Zn)
        Z = Zn
    raise ConvergenceError(
        f"maximal_controlled_invariant: no convergence after {max_iter} iterations "
        f"(last facet gap {gap:.3g}; raise max_iter or tol)"
    )
