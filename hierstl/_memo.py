"""A memo keyed by object identity: the caches of subformulas and sets (STL evaluation, tTLT).

Formulas and sets are compared by identity, not by value (equal-by-value sets are expensive to
recognise, and a subformula object stands for one place in the tree). Each entry keeps its key
object alive, so that its ``id`` cannot be taken by another object while the memo lives.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

K = TypeVar("K")
V = TypeVar("V")


class IdentityMemo(Generic[K, V]):
    """Values computed once per key object (by identity; the keys are kept alive)."""

    __slots__ = ("_entries",)

    def __init__(self) -> None:
        self._entries: dict[int, tuple[K, V]] = {}

    def get(self, key: K, compute: Callable[[K], V]) -> V:
        """The value of ``key``: the stored one, else ``compute(key)``, stored.

        Parameters
        ----------
        key : object
            The key object (compared by identity).
        compute : callable
            ``compute(key)``, called only when ``key`` has no value yet.

        Returns
        -------
        object
            The value.
        """
        hit = self._entries.get(id(key))
        if hit is not None and hit[0] is key:
            return hit[1]
        value = compute(key)
        self._entries[id(key)] = (key, value)
        return value

    def __len__(self) -> int:
        return len(self._entries)
