"""Handing freed memory back to the operating system in long-running processes.

A build's processes allocate and free many short-lived buffers (a scene's tables, their
pickled messages, row groups being written). glibc's allocator keeps freed heap memory
for reuse, and after a while the gaps between live blocks hold hundreds of MiB that count
as resident: replaying the default build's train split through the writers 91 times
(116k episodes) left 426 MiB RSS, 313 MiB when freed memory was handed back after each
scene. :func:`release_free_memory` hands it back (``malloc_trim``, about a millisecond
on a heap of a few hundred MiB), with Arrow's pool's unused memory; :class:`Releaser`
does it once every ``every`` calls. Where glibc is not the allocator it releases Arrow's
memory only.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools


@functools.lru_cache(maxsize=1)
def _malloc_trim():
    """glibc's ``malloc_trim``, or None where the C library has none."""
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name).malloc_trim if name else None
    except (OSError, AttributeError):
        return None


def release_free_memory() -> None:
    """Return the heap's free memory (glibc) and Arrow's unused pool memory to the OS."""
    trim = _malloc_trim()
    if trim is not None:
        trim(0)
    import pyarrow as pa

    pa.default_memory_pool().release_unused()


class Releaser:
    """Calls :func:`release_free_memory` on every ``every``-th :meth:`tick`."""

    def __init__(self, every: int):
        if every < 1:
            raise ValueError("every must be at least 1")
        self.every = every
        self.ticks = 0

    def tick(self) -> None:
        self.ticks += 1
        if self.ticks % self.every == 0:
            release_free_memory()
