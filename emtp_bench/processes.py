"""Worker pools that leave Ctrl-C to their parent.

A terminal's Ctrl-C sends SIGINT to every process of the foreground group, workers
included. Workers started by :func:`worker_pool` ignore it from their first instruction:
the parent ignores SIGINT while it starts them, and an ignored disposition is inherited
across fork and exec. The parent also blocks SIGINT meanwhile, so a Ctrl-C during the start
is held pending (Linux keeps blocked signals even when ignored) and delivered once its
handler is back. Only the parent sees ``KeyboardInterrupt``; it then terminates the pool,
so no worker prints a traceback or outlives it.

Limits: while the workers are being started (a few milliseconds per worker), a Ctrl-C
taken by another thread of the parent (pyarrow's thread pool does not block SIGINT) meets
the ignored disposition and is lost; and pyarrow itself occasionally swallows a SIGINT that
arrives while it reads a file (about 1 in 40 in a loop of reads here). Pressing Ctrl-C
again works.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import threading
from collections.abc import Callable, Iterator
from multiprocessing.pool import Pool
from typing import Any


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """For the duration, processes started inherit an ignored SIGINT and a Ctrl-C to
    this process waits; it is delivered on leaving. A no-op outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


@contextlib.contextmanager
def worker_pool(
    workers: int,
    method: str = "fork",
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
) -> Iterator[Pool]:
    """A ``multiprocessing`` pool of ``workers`` processes (start ``method``) whose
    workers ignore SIGINT. On leaving normally it is closed and joined; on any exception
    (Ctrl-C included) its workers are terminated before the exception propagates."""
    context = multiprocessing.get_context(method)
    if method != "fork":
        # started now, outside the window below: starting it unblocks SIGINT on its way
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
    pool = None
    try:
        with interrupts_deferred():  # a Ctrl-C meanwhile arrives on leaving this block
            pool = context.Pool(workers, initializer=initializer, initargs=initargs)
        yield pool
    except BaseException:
        if pool is not None:
            pool.terminate()
            pool.join()
        raise
    pool.close()
    pool.join()
