"""The identity memo of the construction's caches (:mod:`hierstl._memo`)."""

from __future__ import annotations

import gc

from hierstl._memo import IdentityMemo


def test_a_value_is_computed_once_per_object():
    calls: list[object] = []
    memo: IdentityMemo[object, int] = IdentityMemo()

    def compute(key: object) -> int:
        calls.append(key)
        return len(calls)

    a, b = frozenset({1, 2}), frozenset({1, 2})  # equal by value, two objects
    assert a == b and a is not b
    assert memo.get(a, compute) == 1
    assert memo.get(a, compute) == 1
    assert memo.get(b, compute) == 2  # identity, not equality
    assert calls == [a, b] and len(memo) == 2


def test_the_key_is_kept_alive_so_its_id_is_not_reused():
    memo: IdentityMemo[object, str] = IdentityMemo()
    memo.get([1, 2], lambda key: "first")  # the list has no other reference
    gc.collect()
    fresh = [[i] for i in range(1000)]  # would take the freed id if the memo let it go
    assert all(memo.get(x, lambda key: "new") == "new" for x in fresh)
