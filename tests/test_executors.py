"""emtp_bench.executors: ordered, windowed maps on local processes and on dask."""

from __future__ import annotations

import os

import pytest

from emtp_bench.errors import EmtpError
from emtp_bench.executors import check_executor, open_executor

_STATE: dict = {}


def _square(x: int) -> int:
    return x * x


def _with_state(x: int) -> tuple[int, int]:
    return x, _STATE["offset"] + x


def _set_offset(offset: int) -> None:
    _STATE["offset"] = offset


def _fails_on_three(x: int) -> int:
    if x == 3:
        raise EmtpError("job 3 failed")
    return x


def _pid(_x: int) -> int:
    return os.getpid()


class Counted:
    """An iterable that records how many items were taken from it."""

    def __init__(self, n: int):
        self.n = n
        self.taken = 0

    def __iter__(self):
        for k in range(self.n):
            self.taken += 1
            yield k


CASES = [
    ("local", 1, {}),
    ("local", 2, {}),
    ("dask", 2, {"processes": False}),
]


@pytest.mark.parametrize(("kind", "workers", "extra"), CASES)
def test_ordered_map_with_bounded_window(kind, workers, extra):
    items = Counted(40)
    with open_executor(kind, workers, **extra) as executor:
        results = executor.map(_square, items, window=3)
        first = next(results)
        assert first == 0
        assert items.taken <= 3  # no more than the window was submitted before the first result
        rest = list(results)
    assert [first, *rest] == [k * k for k in range(40)]


@pytest.mark.parametrize(("kind", "workers", "extra"), CASES)
def test_a_job_error_reaches_the_caller(kind, workers, extra):
    with (
        pytest.raises(EmtpError, match="job 3 failed"),
        open_executor(kind, workers, **extra) as executor,
    ):
        list(executor.map(_fails_on_three, range(8)))


def test_dask_worker_processes_run_the_initializer():
    """A LocalCluster of one worker process: the job runs elsewhere, with the state the
    initializer set there (not this process's)."""
    _STATE.clear()
    with open_executor("dask", 1, initializer=_set_offset, initargs=(100,)) as executor:
        assert executor.workers == 1
        assert list(executor.map(_with_state, range(5))) == [(k, 100 + k) for k in range(5)]
        assert set(executor.map(_pid, range(3))) != {os.getpid()}
    assert "offset" not in _STATE


def test_local_pool_runs_the_initializer_in_its_workers():
    with open_executor("local", 2, initializer=_set_offset, initargs=(7,)) as executor:
        assert list(executor.map(_with_state, range(6))) == [(k, 7 + k) for k in range(6)]


def test_bad_executor_options_are_refused():
    with pytest.raises(EmtpError, match="unknown executor 'ray'; known: local, dask"):
        check_executor("ray", None)
    with pytest.raises(EmtpError, match="--scheduler 127.0.0.1:8786 needs --executor dask"):
        check_executor("local", "127.0.0.1:8786")


def test_an_unreachable_scheduler_is_one_error():
    import socket

    with socket.socket() as probe:  # a port nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"127.0.0.1:{port}"
    with (
        pytest.raises(EmtpError, match=f"--scheduler {address}: cannot connect"),
        open_executor("dask", scheduler=address),
    ):
        pass
