"""lookup_batch: one compute call per batch for the missing distinct keys, LRU eviction."""

from __future__ import annotations

from collections import OrderedDict

from emtp_bench.lru import lookup_batch


def test_missing_keys_are_computed_once_in_first_seen_order():
    calls = []

    def square(keys):
        calls.append(list(keys))
        return [k * k for k in keys]

    memo: OrderedDict[int, int] = OrderedDict({2: 4})
    values, computed = lookup_batch(memo, [3, 2, 3, 5], square, limit=10)
    assert values == [9, 4, 9, 25]
    assert computed == 2 and calls == [[3, 5]]
    values, computed = lookup_batch(memo, [5, 2], square, limit=10)
    assert values == [25, 4] and computed == 0 and len(calls) == 1  # no call when all known


def test_the_least_recently_used_are_forgotten_past_the_limit():
    memo: OrderedDict[str, str] = OrderedDict()
    lookup_batch(memo, ["a", "b", "c"], lambda ks: [k.upper() for k in ks], limit=3)
    lookup_batch(memo, ["a"], lambda ks: [k.upper() for k in ks], limit=3)  # a used last
    lookup_batch(memo, ["d"], lambda ks: [k.upper() for k in ks], limit=3)
    assert list(memo) == ["c", "a", "d"]  # b, the least recently used, went first
