"""The set-layer engine of the backward recursions (every operation through :mod:`hierstl.sets`).

One backward step of every recursion of :mod:`hierstl.ttlt.conjunction` is X ∩ Pre(Z) (∪ an
accept set); this engine memoizes Pre and ∩ by object identity. The planar engine
(:mod:`hierstl.ttlt._planar_engine`) offers the same operations on raw arrays.
"""

from __future__ import annotations

from typing import Any

from hierstl._memo import IdentityMemo
from hierstl.sets import (
    Approximation,
    Polytope,
    PolytopeUnion,
)

from .engine import EngineBase
from .model import BackwardModel


class SetBuilder(EngineBase):
    """Set operations with memoization by object identity (no rebuild of equal inputs)."""

    def __init__(self, model: BackwardModel, ball_facets: int) -> None:
        self.model = model
        self.n = model.n_x
        self.pre_op = model.predecessor(ball_facets)
        self.empty = PolytopeUnion((), self.n)
        self._pre: IdentityMemo[Any, Any] = IdentityMemo()
        self._int: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self.flags: list[Approximation] = [self.pre_op.approximation]
        if model.robust:
            # Pre of a nonconvex union under disturbance is taken piecewise/inner
            self.flags.append(Approximation.INNER)
        self.n_pre = 0
        self.n_equal_checks = 0
        self.dropped_degenerate = 0  # (the planar engine drops pieces without interior)

    @staticmethod
    def wrap(s: Any) -> Any:
        """Input conversion (identity: this builder works on set-layer objects)."""
        return s

    @staticmethod
    def out(s: Any) -> Any:
        """Output conversion (identity)."""
        return s

    @staticmethod
    def as_union(s: Any, n: int) -> PolytopeUnion:
        if isinstance(s, Polytope):
            return PolytopeUnion((s,) if not s.is_empty() else (), n, s.approximation)
        return s

    def pre(self, Z: Any) -> Any:
        if Z is None:
            return None  # every state has an input keeping it in ℝⁿ
        return self._pre.get(Z, self._predecessor)

    def _predecessor(self, Z: Any) -> Any:
        if Z.is_empty():
            return self.empty
        self.n_pre += 1
        # piecewise for unions under disturbance: ⋃ Pre(P_i) (inner), the same rule the
        # online synthesis uses, so that U(x, k) is nonempty wherever the tube says so
        R = self.as_union(self.pre_op(Z, union_method="pieces"), self.n)
        return R.simplify() if len(R.pieces) > 1 else R

    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z) (``None``: the whole space)."""
        return self.inter(X, self.pre(Z))

    def _meet(self, a: Any, b: Any) -> Any:
        key = (id(a), id(b))
        hit = self._int.get(key)
        if hit is not None and hit[0] is a and hit[1] is b:
            return hit[2]
        if a.is_empty() or b.is_empty():
            r = self.empty
        else:
            r = self.as_union(a.intersect(b), self.n)
            if len(r.pieces) > 1:
                r = r.simplify()
        self._int[key] = (a, b, r)
        return r

    def _join(self, a: Any, b: Any) -> Any:
        return PolytopeUnion.of((a, b), self.n).simplify()

    def _equal(self, a: Any, b: Any) -> bool:
        return self.covers(a, b) and self.covers(b, a)

    @staticmethod
    def covers(a: PolytopeUnion, b: PolytopeUnion) -> bool:
        """Sufficient test for b ⊆ a: every piece of b lies in one piece of a.

        Used only to detect fixed points (then the earlier object is reused): a False answer
        for equal sets costs time, never correctness.
        """
        return all(any(p.is_subset(q) for q in a.pieces) for p in b.pieces)

