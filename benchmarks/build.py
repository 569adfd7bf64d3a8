"""Build speed: wall time, CPU seconds, peak memory and episodes per second of a recipe.

Usage: python benchmarks/build.py --recipe recipes/default.yaml [--alfred PATH] [--workers 2]
       [--executor local|dask] [--scheduler ADDRESS] [--per-kind N] [--out DIR]

CPU seconds are those of this process and of its worker processes (user + system), less
the memory sampler's own (printed apart); on a shared machine they are the figure to
compare, as wall time grows with the load. Peak memory is sampled over this process and
all its descendants (local workers, a LocalCluster's worker processes): the peak of their
summed RSS, read every 0.2 s (it counts pages shared after fork once per process, so it
overstates), of their summed PSS (shared pages split between the processes sharing them:
the memory the build really occupies), read every 2 s while RSS rises and every 10 s
otherwise (each reading walks every page table), and the peak RSS of the main process.
``--per-kind N`` builds a slice of a procedural recipe: a copy of it with
``scenes.per_kind: N`` (for example a fraction of recipes/million.yaml). With ``--out`` the build is
kept there (for example to score it with benchmarks/score.py).
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import yaml
from memory import MemorySampler, cpu_seconds

from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe, resolve_recipe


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
        cpu -= cpu_before + sampler.cpu_seconds
        size = sum(p.stat().st_size for p in report.out.rglob("*") if p.is_file())
    episodes = sum(report.episodes.values())
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    scenes = sum(report.scenes.values())
    print(f"recipe        {recipe.name} (executor {args.executor}, workers {args.workers})")
    print(f"scenes        {dict(report.scenes)} ({scenes})")
    print(f"tasks         {dict(report.tasks)}")
    print(f"episodes      {dict(report.episodes)} ({episodes})")
    print(
        f"CPU time      {cpu:.1f} s (this process and its workers; the memory sampler's "
        f"own {sampler.cpu_seconds:.1f} s, {sampler.pss_readings} PSS readings, excluded)"
    )
    print(f"wall time     {wall:.1f} s")
    print(f"episodes/s    {episodes / wall:,.0f} by wall time, {episodes / cpu:,.0f} per CPU-s")
    print(
        f"peak memory   {sampler.peak_pss:.0f} MiB PSS / {sampler.peak_rss:.0f} MiB RSS summed "
        f"over all {sampler.peak_processes} processes; {own:.0f} MiB main process, "
        f"{children:.0f} MiB largest worker"
    )
    others = sampler.peak_pss - sampler.peak_pss_main
    print(
        f"PSS peak      after {sampler.peak_pss_at:.0f} s of {wall:.0f}: main process "
        f"{sampler.peak_pss_main:.0f} MiB, the others {others:.0f} MiB"
    )
    print(f"output        {size / 2**20:.1f} MiB")


if __name__ == "__main__":
    main()
