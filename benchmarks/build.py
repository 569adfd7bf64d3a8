"""Build speed: wall time, CPU seconds, peak memory and episodes per second of a recipe.

Usage: python benchmarks/build.py --recipe recipes/default.yaml [--alfred PATH] [--workers 2]
       [--out DIR]

CPU seconds are those of this process and of its worker processes (user + system); on a
shared machine they are the figure to compare, as wall time grows with the load. With
``--out`` the build is kept there (for example to score it with benchmarks/score.py).
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe


def cpu_seconds(who: int) -> float:
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--recipe", required=True)
    parser.add_argument("--alfred", default=None)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="keep the build here")
    args = parser.parse_args()
    recipe = load_recipe(args.recipe)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out if args.out is not None else Path(tmp)
        cpu_before = cpu_seconds(resource.RUSAGE_SELF) + cpu_seconds(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        report = build(recipe, out, alfred=args.alfred, workers=args.workers)
        wall = time.perf_counter() - start
        cpu = cpu_seconds(resource.RUSAGE_SELF) + cpu_seconds(resource.RUSAGE_CHILDREN)
        cpu -= cpu_before
    episodes = sum(report.episodes.values())
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"recipe        {recipe.name} (workers {args.workers})")
    print(f"tasks         {dict(report.tasks)}")
    print(f"episodes      {dict(report.episodes)}")
    print(f"CPU time      {cpu:.1f} s (this process and its workers)")
    print(f"wall time     {wall:.1f} s")
    print(f"episodes/s    {episodes / wall:,.0f} by wall time, {episodes / cpu:,.0f} per CPU-s")
    print(f"peak memory   {own:.0f} MiB main process, {children:.0f} MiB largest worker")


if __name__ == "__main__":
    main()
