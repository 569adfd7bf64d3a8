"""The dask worker plugin of :mod:`emtp_bench.executors` (imported only with dask)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin


class Initializer(WorkerPlugin):
    """Runs ``initializer(*initargs)`` once in every worker, also in those that join
    the cluster later."""

    def __init__(self, initializer: Callable[..., Any], initargs: tuple):
        self.initializer = initializer
        self.initargs = initargs

    def setup(self, worker) -> None:
        self.initializer(*self.initargs)
