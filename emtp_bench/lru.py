"""Least-recently-used memos, filled a key or a batch at a time."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable, Sequence
from typing import TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


def lookup_batch(
    memo: OrderedDict[K, V],
    keys: Sequence[K],
    compute: Callable[[list[K]], Iterable[V]],
    limit: int,
) -> tuple[list[V], int]:
    """The values of ``keys`` in order, and how many distinct keys were computed.

    The distinct keys missing from ``memo`` are computed in one call of ``compute`` (given
    them in first-seen order, it returns their values in that order); keys found are marked
    as used last. Afterwards ``memo`` holds the new values and at most ``limit`` entries,
    the least recently used forgotten first.
    """
    missing = [key for key in dict.fromkeys(keys) if key not in memo]
    fresh = dict(zip(missing, compute(missing), strict=True)) if missing else {}
    out = []
    for key in keys:
        if key in fresh:
            out.append(fresh[key])
        else:
            out.append(memo[key])
            memo.move_to_end(key)
    memo.update(fresh)
    while len(memo) > limit:
        memo.popitem(last=False)
    return out, len(missing)


def lookup(memo: OrderedDict[K, V], key: K, compute: Callable[[K], V], limit: int) -> V:
    """The value of ``key``: found (and marked as used last) or computed and kept, with at
    most ``limit`` entries kept, the least recently used forgotten first."""
    if key in memo:
        memo.move_to_end(key)
        return memo[key]
    value = memo[key] = compute(key)
    if len(memo) > limit:
        memo.popitem(last=False)
    return value
