"""Build speed: wall time, CPU seconds, peak memory and episodes per second of a recipe.

Usage: python benchmarks/build.py --recipe recipes/default.yaml [--alfred PATH] [--workers 2]
       [--executor local|dask] [--scheduler ADDRESS] [--per-kind N] [--out DIR]

CPU seconds are those of this process and of its worker processes (user + system); on a
shared machine they are the figure to compare, as wall time grows with the load. Peak
memory is sampled every 0.2 s over this process and all its descendants (local workers,
a LocalCluster's worker processes): the peak of their summed RSS (which counts pages
shared after fork once per process, so it overstates) and of their summed PSS (shared
pages split between the processes sharing them: the memory the build really occupies),
and the peak RSS of the main process alone. ``--per-kind N`` builds a slice of a
procedural recipe: a copy of it with ``scenes.per_kind: N`` (for example a fraction of
recipes/million.yaml). With ``--out`` the build is kept there (for example to score it
with benchmarks/score.py).
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import threading
import time
from pathlib import Path

import yaml

from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe, resolve_recipe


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


def sliced_recipe(recipe_path: str, per_kind: int, tmp: Path) -> Path:
    """A copy of a procedural recipe with ``scenes.per_kind: per_kind``."""
    source = resolve_recipe(recipe_path)
    body = yaml.safe_load(source.read_text(encoding="utf-8"))
    body["scenes"]["per_kind"] = per_kind
    body["description"] = f"{body.get('description', '')} (slice: {per_kind} rooms per kind)"
    path = tmp / source.name
    path.write_text(yaml.safe_dump(body, sort_keys=False), encoding="utf-8")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--recipe", required=True)
    parser.add_argument("--alfred", default=None)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--executor", choices=["local", "dask"], default="local")
    parser.add_argument("--scheduler", default=None, help="dask scheduler address")
    parser.add_argument("--per-kind", type=int, default=None, help="build a slice (rooms per kind)")
    parser.add_argument("--out", type=Path, default=None, help="keep the build here")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        recipe_path = args.recipe
        if args.per_kind is not None:
            recipe_path = sliced_recipe(args.recipe, args.per_kind, Path(tmp))
        recipe = load_recipe(recipe_path)
        out = args.out if args.out is not None else Path(tmp) / "out"
        sampler = MemorySampler()
        cpu_before = cpu_seconds(resource.RUSAGE_SELF) + cpu_seconds(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        sampler.start()
        report = build(
            recipe,
            out,
            alfred=args.alfred,
            workers=args.workers,
            executor=args.executor,
            scheduler=args.scheduler,
        )
        sampler.stop()
        wall = time.perf_counter() - start
        cpu = cpu_seconds(resource.RUSAGE_SELF) + cpu_seconds(resource.RUSAGE_CHILDREN)
        cpu -= cpu_before
        size = sum(p.stat().st_size for p in report.out.rglob("*") if p.is_file())
    episodes = sum(report.episodes.values())
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    scenes = sum(report.scenes.values())
    print(f"recipe        {recipe.name} (executor {args.executor}, workers {args.workers})")
    print(f"scenes        {dict(report.scenes)} ({scenes})")
    print(f"tasks         {dict(report.tasks)}")
    print(f"episodes      {dict(report.episodes)} ({episodes})")
    print(f"CPU time      {cpu:.1f} s (this process and its workers)")
    print(f"wall time     {wall:.1f} s")
    print(f"episodes/s    {episodes / wall:,.0f} by wall time, {episodes / cpu:,.0f} per CPU-s")
    print(
        f"peak memory   {sampler.peak_pss:.0f} MiB PSS / {sampler.peak_rss:.0f} MiB RSS summed "
        f"over all {sampler.peak_processes} processes; {own:.0f} MiB main process, "
        f"{children:.0f} MiB largest worker"
    )
    print(f"output        {size / 2**20:.1f} MiB")


if __name__ == "__main__":
    main()
