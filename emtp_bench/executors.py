"""Where per-item jobs run: local worker processes or a ``dask.distributed`` cluster.

One small interface for every command that fans work out (``--executor local|dask``):

    with open_executor("dask", workers=2, scheduler=None) as executor:
        for result in executor.map(job, items):   # results in the order of ``items``
            ...

:meth:`Executor.map` is an ordered map with a bounded window: at most ``window`` items
(default :attr:`Executor.default_window`, twice the worker count) are submitted and not
yet yielded, so memory holds at most that many results however many items there are,
and the results come back in item order whatever the schedule, so outputs do not depend
on the executor or the number of workers.

- ``local``: ``workers`` processes of :func:`emtp_bench.processes.worker_pool` (they leave
  Ctrl-C to the parent, which terminates them); one worker runs the jobs in this process.
- ``dask``: a ``distributed.Client`` on ``scheduler`` (``HOST:PORT`` or
  ``tcp://HOST:PORT``, a cluster started with ``dask scheduler`` / ``dask worker``), or,
  without an address, a ``LocalCluster`` of ``workers`` single-threaded worker processes
  on this machine. Needs the ``dask`` extra (``pip install 'emtp-bench[dask]'``).

``initializer(*initargs)`` runs once in every worker before its first job (for a dask
cluster through a worker plugin, so workers that join later run it too; in this process
when the jobs run here). Job functions and their items must be picklable by reference
(module-level functions); on a multi-machine cluster every worker needs the same
emtp-bench version installed.
"""

from __future__ import annotations

import contextlib
import logging
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Literal, TypeVar

from emtp_bench.errors import EmtpError
from emtp_bench.processes import interrupts_deferred, worker_pool

J = TypeVar("J")
R = TypeVar("R")

EXECUTORS = ("local", "dask")
ExecutorKind = Literal["local", "dask"]
CONNECT_TIMEOUT_S = 10


class Executor:
    """An ordered, windowed map over jobs; use :func:`open_executor` to get one."""

    #: worker count (threads of the cluster for dask); the default window is twice it
    workers: int = 1

    @property
    def default_window(self) -> int:
        return max(2, 2 * self.workers)

    def map(
        self, fn: Callable[[J], R], items: Iterable[J], window: int | None = None
    ) -> Iterator[R]:
        """``fn(item)`` for each item, yielded in item order, with at most ``window``
        items submitted and not yet yielded."""
        raise NotImplementedError


class InlineExecutor(Executor):
    """Runs each job in this process when its result is asked for."""

    def map(self, fn, items, window=None):
        for item in items:
            yield fn(item)


class PoolExecutor(Executor):
    """Jobs in the processes of a :func:`~emtp_bench.processes.worker_pool`."""

    def __init__(self, pool, workers: int):
        self.pool = pool
        self.workers = workers

    def map(self, fn, items, window=None):
        pending: deque = deque()
        limit = max(1, window or self.default_window)
        for item in items:
            pending.append(self.pool.apply_async(fn, (item,)))
            if len(pending) >= limit:
                yield pending.popleft().get()
        while pending:
            yield pending.popleft().get()


class DaskExecutor(Executor):
    """Jobs as tasks of a ``distributed.Client`` (one task per item)."""

    def __init__(self, client):
        self.client = client
        self.workers = max(1, sum(client.nthreads().values()))
        self._outstanding: set = set()

    def map(self, fn, items, window=None):
        pending: deque = deque()
        limit = max(1, window or self.default_window)
        try:
            for item in items:
                future = self.client.submit(fn, item, pure=False)
                pending.append(future)
                self._outstanding.add(future)
                if len(pending) >= limit:
                    yield self._take(pending)
            while pending:
                yield self._take(pending)
        finally:
            if pending:
                self.client.cancel(list(pending))
            self._outstanding.difference_update(pending)

    def _take(self, pending: deque):
        future = pending.popleft()
        try:
            return future.result()
        finally:
            self._outstanding.discard(future)
            future.release()


def check_executor(kind: str, scheduler: str | None) -> None:
    """Refuse an unknown executor, or ``--scheduler`` without ``--executor dask``."""
    if kind not in EXECUTORS:
        raise EmtpError(f"unknown executor '{kind}'; known: {', '.join(EXECUTORS)}")
    if scheduler is not None and kind != "dask":
        raise EmtpError(f"--scheduler {scheduler} needs --executor dask (got --executor {kind})")


@contextlib.contextmanager
def open_executor(
    kind: ExecutorKind = "local",
    workers: int = 1,
    scheduler: str | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    method: str = "fork",
    processes: bool = True,
) -> Iterator[Executor]:
    """An executor of ``kind`` for the duration of the block; its workers are stopped on
    leaving (terminated on an exception, Ctrl-C included).

    ``workers``: local processes (``local``), or the ``LocalCluster`` size (``dask``
    without ``scheduler``; ignored with one). ``method``: the local pool's start method.
    ``processes``: a ``LocalCluster`` of worker processes (True) or of threads of this
    process (False, cheaper to start; jobs then share this process's memory)."""
    check_executor(kind, scheduler)
    if kind == "local":
        if workers <= 1:
            if initializer is not None:
                initializer(*initargs)
            yield InlineExecutor()
            return
        with worker_pool(workers, method, initializer, initargs) as pool:
            yield PoolExecutor(pool, workers)
        return
    with _dask_client(workers, scheduler, processes) as client:
        if initializer is not None:
            from emtp_bench.dask_plugin import Initializer

            client.register_plugin(Initializer(initializer, initargs), name="emtp-initializer")
        executor = DaskExecutor(client)
        try:
            yield executor
        except BaseException:
            if executor._outstanding:
                client.cancel(list(executor._outstanding))
            raise


@contextlib.contextmanager
def _dask_client(workers: int, scheduler: str | None, processes: bool):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise EmtpError(
            "--executor dask needs dask.distributed: pip install 'emtp-bench[dask]'"
        ) from None
    cluster = None
    try:
        if scheduler is None:
            with interrupts_deferred():  # worker processes inherit an ignored SIGINT
                cluster = LocalCluster(
                    n_workers=max(1, workers),
                    threads_per_worker=1,
                    processes=processes,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
            client = Client(cluster, set_as_default=False)
        else:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                raise EmtpError(
                    f"--scheduler {scheduler}: cannot connect to a dask scheduler there "
                    f"within {CONNECT_TIMEOUT_S} s ({type(exc).__name__}: {exc})"
                ) from None
            if not client.nthreads():
                client.close()
                raise EmtpError(f"--scheduler {scheduler}: the dask scheduler has no worker")
        try:
            yield client
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
