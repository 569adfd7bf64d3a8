"""emtp_bench.heap: freed memory handed back to the OS, every so many calls."""

from __future__ import annotations

import os

import pytest

from emtp_bench import heap


def _rss_mib() -> float:
    with open("/proc/self/status", encoding="ascii") as status:
        line = next(line for line in status if line.startswith("VmRSS:"))
    return int(line.split()[1]) / 1024


def test_release_free_memory_hands_freed_heap_memory_back():
    """Freed heap blocks below a live one stay resident until released."""
    if heap._malloc_trim() is None or not os.path.exists("/proc/self/status"):
        pytest.skip("needs glibc's malloc_trim and /proc (Linux)")
    blocks = [bytearray(2048) for _ in range(100_000)]  # about 200 MiB on the heap
    pinned = bytearray(2048)  # a live block above them keeps the heap from shrinking
    del blocks
    freed = _rss_mib()
    heap.release_free_memory()
    assert freed - _rss_mib() > 100, "the freed blocks stayed resident"
    assert len(pinned) == 2048


def test_releaser_releases_on_every_nth_tick(monkeypatch):
    calls = []
    monkeypatch.setattr(heap, "release_free_memory", lambda: calls.append(1))
    releaser = heap.Releaser(3)
    for _ in range(10):
        releaser.tick()
    assert len(calls) == 3 and releaser.ticks == 10


def test_releaser_refuses_a_period_below_one():
    with pytest.raises(ValueError, match="at least 1"):
        heap.Releaser(0)
