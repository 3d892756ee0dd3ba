"""The operations both construction engines offer (:class:`ConstructionEngine`).

The sequenced and the general construction run their backward recursions through an engine:
the set-layer one (:class:`~hierstl.ttlt._set_engine.SetBuilder`, every operation through
:mod:`hierstl.sets`) or the planar one (:class:`~hierstl.ttlt._planar_engine.PlanarEngine`,
compiled kernels on raw arrays for deterministic 2-D models). Engine sets are opaque: they enter
through :meth:`~ConstructionEngine.wrap` and leave, as set-layer objects, through
:meth:`~ConstructionEngine.out`; ``None`` stands for "no constraint".
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from hierstl.sets import Approximation

__all__ = ["ConstructionEngine"]


@runtime_checkable
class ConstructionEngine(Protocol):
    """What a construction engine offers (both engines implement it, tested).

    Attributes
    ----------
    empty : object
        The engine's empty set.
    flags : list of Approximation
        Flags of the operations performed so far (combined into the tree's flag).
    n_pre : int
        Predecessor computations performed (for the tree's notes).
    n_equal_checks : int
        Set-equality checks performed (for the tree's notes).
    dropped_degenerate : int
        Pieces without interior the engine dropped (measure zero; the tree is then INNER).
    """

    empty: Any
    flags: list[Approximation]
    n_pre: int
    n_equal_checks: int
    dropped_degenerate: int

    def wrap(self, s: Any) -> Any:
        """A set-layer set (or ``None``) as an engine set."""
        ...

    def out(self, s: Any) -> Any:
        """An engine set as a set-layer set (``None`` stays ``None``)."""
        ...

    def inter(self, a: Any, b: Any) -> Any:
        """a ∩ b (``None`` is the identity)."""
        ...

    def step(self, X: Any, Z: Any, acc: Any = None, union: bool = False) -> tuple[Any, bool]:
        """One backward step X ∩ Pre(Z) (∪ ``acc`` when ``union``) and whether it equals Z."""
        ...

    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z)."""
        ...

    def same(self, a: Any, b: Any) -> bool:
        """Whether two engine sets are the same point set."""
        ...
