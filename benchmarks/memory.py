"""Process-tree CPU and memory figures shared by the benchmarks (Linux /proc)."""

from __future__ import annotations

import os
import resource
import threading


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
    """Peak summed RSS and PSS (MiB) of this process tree, sampled every ``interval`` s."""

    def __init__(self, interval: float = 0.2):
        super().__init__(daemon=True)
        self.interval = interval
        self.peak_rss = self.peak_pss = self.peak_main = 0.0
        self.peak_processes = 0
        self._halt = threading.Event()

    def run(self) -> None:
        while not self._halt.is_set():
            self.sample()
            self._halt.wait(self.interval)

    def sample(self) -> None:
        pids = descendants(os.getpid())
        rss = sum(_kib(f"/proc/{p}/status", "VmRSS:") for p in pids) / 1024
        pss = sum(_kib(f"/proc/{p}/smaps_rollup", "Pss:") for p in pids) / 1024
        main = _kib(f"/proc/{os.getpid()}/status", "VmRSS:") / 1024
        self.peak_rss = max(self.peak_rss, rss)
        self.peak_pss = max(self.peak_pss, pss)
        self.peak_main = max(self.peak_main, main)
        self.peak_processes = max(self.peak_processes, len(pids))

    def stop(self) -> None:
        self._halt.set()
        self.join()
        self.sample()


def current_rss(pid: int | None = None) -> float:
    """RSS of one process now (MiB)."""
    return _kib(f"/proc/{pid or os.getpid()}/status", "VmRSS:") / 1024
