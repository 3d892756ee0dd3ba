"""The operations both construction engines offer (:class:`ConstructionEngine`).

The sequenced and the general construction run their backward recursions through an engine:
the set-layer one (:class:`~hierstl.ttlt._set_engine.SetBuilder`, every operation through
:mod:`hierstl.sets`) or the planar one (:class:`~hierstl.ttlt._planar_engine.PlanarEngine`,
compiled kernels on raw arrays for deterministic 2-D models). Engine sets are opaque: they enter
through :meth:`~ConstructionEngine.wrap` and leave, as set-layer objects, through
:meth:`~ConstructionEngine.out`; ``None`` stands for "no constraint". What the two engines do
alike — the rules of ``None`` and of the empty set, and a backward step as X ∩ Pre(Z) ∪ acc
compared with Z — is :class:`EngineBase`, which both derive from.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Protocol, runtime_checkable

from hierstl._docstrings import docstring_entries
from hierstl.sets import Approximation

__all__ = ["ConstructionEngine", "EngineBase"]

#: The parameter entries the protocol and the shared implementation document alike.
_ENTRIES = {
    "pair": "a, b : object\n    Engine sets (``None``: the whole space).",
    "pre": "X : object\n    The constraint (``None``: the whole space).\n"
           "Z : object\n    The target of the predecessor.",
    "step": "X : object\n    The constraint (``None``: the whole space).\n"
            "Z : object\n    The previous set of the recursion.\n"
            "acc : object, optional\n    What the step accumulates with ``union``.\n"
            "union : bool, default False\n    Join ``acc`` (the recursion of an eventually).",
}
_shared_entries = docstring_entries(_ENTRIES)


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
        """A set-layer set (or ``None``) as an engine set.

        Parameters
        ----------
        s : PolytopeUnion, Polytope or None
            The set (``None``: the whole space).

        Returns
        -------
        object
            The engine's set.
        """
        ...

    def out(self, s: Any) -> Any:
        """An engine set as a set-layer set (``None`` stays ``None``).

        Parameters
        ----------
        s : object
            An engine set.

        Returns
        -------
        PolytopeUnion or None
        """
        ...

    @_shared_entries
    def inter(self, a: Any, b: Any) -> Any:
        """a ∩ b (``None`` is the identity).

        Parameters
        ----------
        {pair}

        Returns
        -------
        object
        """
        ...

    @_shared_entries
    def step(self, X: Any, Z: Any, acc: Any = None, union: bool = False) -> tuple[Any, bool]:
        """One backward step X ∩ Pre(Z) (∪ ``acc`` when ``union``) and whether it equals Z.

        Parameters
        ----------
        {step}

        Returns
        -------
        (object, bool)
        """
        ...

    @_shared_entries
    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z).

        Parameters
        ----------
        {pre}

        Returns
        -------
        object
        """
        ...

    @_shared_entries
    def same(self, a: Any, b: Any) -> bool:
        """Whether two engine sets are the same point set.

        Parameters
        ----------
        {pair}

        Returns
        -------
        bool
        """
        ...


class EngineBase(ABC):
    """The operations both engines share: ``None`` (no constraint) and the empty set are
    handled here, once; an engine supplies the work on two proper sets (``_meet``, ``_join``,
    ``_equal``) and :meth:`pre_inter`."""

    empty: Any
    n_equal_checks: int

    @_shared_entries
    @abstractmethod
    def pre_inter(self, X: Any, Z: Any) -> Any:
        """X ∩ Pre(Z) (``None``: the whole space).

        Parameters
        ----------
        {pre}

        Returns
        -------
        object
        """

    @abstractmethod
    def _meet(self, a: Any, b: Any) -> Any:
        """a ∩ b for two distinct engine sets (neither ``None``)."""

    @abstractmethod
    def _join(self, a: Any, b: Any) -> Any:
        """a ∪ b for two nonempty engine sets."""

    @abstractmethod
    def _equal(self, a: Any, b: Any) -> bool:
        """Whether two nonempty engine sets are the same point set (sufficient test)."""

    @_shared_entries
    def inter(self, a: Any, b: Any) -> Any:
        """a ∩ b (``None`` is the identity).

        Parameters
        ----------
        {pair}

        Returns
        -------
        object
        """
        if a is None:
            return b
        if b is None or a is b:
            return a
        return self._meet(a, b)

    @_shared_entries
    def union(self, a: Any, b: Any) -> Any:
        """a ∪ b (``None``, the whole space, absorbs; the empty set is the identity).

        Parameters
        ----------
        {pair}

        Returns
        -------
        object
        """
        if a is None or b is None:
            return None
        if a.is_empty():
            return b
        if b.is_empty():
            return a
        return self._join(a, b)

    @_shared_entries
    def same(self, a: Any, b: Any) -> bool:
        """Whether two engine sets are the same point set (a sufficient test when both are
        nonempty: a False answer for equal sets costs time, never correctness).

        Parameters
        ----------
        {pair}

        Returns
        -------
        bool
        """
        if a is b:
            return True
        if a is None or b is None:
            return False
        self.n_equal_checks += 1
        empty_a, empty_b = a.is_empty(), b.is_empty()
        if empty_a or empty_b:
            return empty_a and empty_b
        return self._equal(a, b)

    @_shared_entries
    def step(self, X: Any, Z: Any, acc: Any = None, union: bool = False) -> tuple[Any, bool]:
        """One backward step of every recursion: cand = X ∩ Pre(Z), ∪ acc if ``union``;
        (Z, True) if cand equals Z (fixed point: the earlier object is reused), else
        (cand, False).

        Parameters
        ----------
        {step}

        Returns
        -------
        (object, bool)
        """
        cand = self.pre_inter(X, Z)
        if union:
            cand = self.union(acc, cand)
        if Z is not None and self.same(cand, Z):
            return Z, True
        return cand, False
