"""Scene pipeline speed: import of the 120 floor plans with geometry, exact visibility at
4 m, procedural generation, distance fields (wall time, CPU seconds, peak memory).

Usage: python benchmarks/scenes.py --alfred ../shared/alfred [--procedural 200]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.nav import distance_field
from emtp_bench.scenes.geometry import visibility_matrix
from emtp_bench.scenes.procedural import generate_scenes
from emtp_bench.scenes.thor import import_floor_plans


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--alfred", required=True)
    parser.add_argument("--procedural", type=int, default=200)
    args = parser.parse_args()

    start, cpu = time.perf_counter(), time.process_time()
    scenes, _coverage = import_floor_plans(args.alfred, BadInputPolicy("error"))
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    print(f"import: {len(scenes)} floor plans with geometry in {wall:.1f} s ({cpu:.1f} s CPU)")

    start, cpu = time.perf_counter(), time.process_time()
    seen = sum(int(visibility_matrix(s).sum()) for s in scenes)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    print(
        f"visibility: {len(scenes)} floor plans at 4 m in {wall:.1f} s ({cpu:.1f} s CPU), "
        f"{seen:,} (state, instance) pairs seen"
    )

    kb = KnowledgeBase.bundled()
    start = time.perf_counter()
    rooms = generate_scenes(kb, args.procedural, seed=0)
    wall = time.perf_counter() - start
    print(f"procedural: {len(rooms)} rooms in {wall:.1f} s = {len(rooms) / wall:.0f} scenes/s")

    rng = np.random.default_rng(0)
    grids = [s.nav_grid for s in scenes]
    start = time.perf_counter()
    n = 0
    while time.perf_counter() - start < 3.0:
        grid = grids[n % len(grids)]
        distance_field(grid, rng.integers(0, grid.n_states, size=4))
        n += 1
    wall = time.perf_counter() - start
    cells = np.mean([g.n_cells for g in grids])
    print(f"distance fields: {n / wall:,.0f}/s (AI2-THOR floor plans, mean {cells:.0f} cells)")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory: {peak:.0f} MiB")


if __name__ == "__main__":
    main()
