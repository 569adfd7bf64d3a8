"""Process-tree CPU and memory figures shared by the benchmarks (Linux /proc)."""

from __future__ import annotations

import os
import resource
import threading
import time


def cpu_seconds(who: int) -> float:
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def descendants(root: int) -> list[int]:
    """``root`` and every process below it (from /proc's parent links)."""
    children: dict[int, list[int]] = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            with open(f"/proc/{entry.name}/stat", "rb") as handle:
                stat = handle.read()
        except OSError:
            continue
        ppid = int(stat[stat.rindex(b")") + 2 :].split()[1])
        children.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        out.append(pid)
        todo.extend(children.get(pid, []))
    return out


def _kib(path: str, key: str) -> int:
    try:
        with open(path, encoding="ascii") as handle:
            for line in handle:
                if line.startswith(key):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


class MemorySampler(threading.Thread):
    """Peak summed RSS and PSS (MiB) of this process tree, and the sampler's own CPU.

    RSS (``/proc/PID/statm``, about 0.04 ms a process) is read every ``interval`` s. PSS
    (``smaps_rollup``) walks every page table of a process: about 10 ms for a process of
    800 MiB, charged to this process as system time. So PSS is read only when the summed
    RSS is above its value at the last PSS reading, at most every ``pss_interval`` s, and
    at least every ``pss_every`` s; PSS never exceeds RSS, so a rise in PSS with no rise in
    RSS is bounded by the RSS figure. The process tree is rescanned every
    ``tree_interval`` s. ``cpu_seconds`` is the sampler thread's own CPU (user + system),
    which the benchmarks report apart from the pipeline's. ``peak_pss_at`` is when the PSS
    peak was read (seconds after the sampler started) and ``peak_pss_main`` this process's
    share of it (MiB).
    """

    def __init__(
        self,
        interval: float = 0.2,
        pss_interval: float = 2.0,
        pss_every: float = 10.0,
        tree_interval: float = 1.0,
    ):
        super().__init__(daemon=True)
        self.interval = interval
        self.pss_interval = pss_interval
        self.pss_every = pss_every
        self.tree_interval = tree_interval
        self.peak_rss = self.peak_pss = self.peak_main = 0.0
        self.peak_processes = 0
        self.cpu_seconds = 0.0
        self.pss_readings = 0
        self.peak_pss_at = self.peak_pss_main = 0.0
        self._start = time.monotonic()
        self._halt = threading.Event()
        self._pids: list[int] = []
        self._tree_at = self._pss_at = -float("inf")
        self._rss_at_pss = 0.0

    def run(self) -> None:
        start = time.thread_time()
        while not self._halt.is_set():
            self.sample()
            self._halt.wait(self.interval)
        self.cpu_seconds += time.thread_time() - start

    def sample(self, *, force_pss: bool = False) -> None:
        now = time.monotonic()
        if now - self._tree_at >= self.tree_interval:
            self._pids, self._tree_at = descendants(os.getpid()), now
        pages = {p: _statm_pages(p) for p in self._pids}
        rss = sum(pages.values()) * _PAGE_KIB / 1024
        main = pages.get(os.getpid(), 0) * _PAGE_KIB / 1024
        self.peak_rss = max(self.peak_rss, rss)
        self.peak_main = max(self.peak_main, main)
        self.peak_processes = max(self.peak_processes, len(self._pids))
        since = now - self._pss_at
        rose = rss > self._rss_at_pss and since >= self.pss_interval
        if force_pss or rose or since >= self.pss_every:
            each = {p: _kib(f"/proc/{p}/smaps_rollup", "Pss:") / 1024 for p in self._pids}
            pss = sum(each.values())
            if pss > self.peak_pss:
                self.peak_pss, self.peak_pss_at = pss, now - self._start
                self.peak_pss_main = each.get(os.getpid(), 0.0)
            self._pss_at, self._rss_at_pss = now, rss
            self.pss_readings += 1

    def stop(self) -> None:
        self._halt.set()
        self.join()
        start = time.thread_time()
        self.sample(force_pss=True)
        self.cpu_seconds += time.thread_time() - start


_PAGE_KIB = os.sysconf("SC_PAGE_SIZE") // 1024


def _statm_pages(pid: int) -> int:
    """Resident pages of one process (``/proc/PID/statm``'s second field; 0 if it is gone)."""
    try:
        with open(f"/proc/{pid}/statm", "rb") as handle:
            return int(handle.read().split()[1])
    except (OSError, IndexError, ValueError):
        return 0


def current_rss(pid: int | None = None) -> float:
    """RSS of one process now (MiB)."""
    return _kib(f"/proc/{pid or os.getpid()}/status", "VmRSS:") / 1024
