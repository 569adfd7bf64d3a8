"""A stratified subsample of a built split, as a split directory that every command reads.

Usage: python benchmarks/subsample_split.py --split out/paper/test_unseen --episodes 3000
       [--types I,II,III] [--settings easy,hard] [--parts K] [--out DIR]

``--episodes all`` keeps every episode of the chosen types and settings (e.g. the train
split's Easy episodes); ``--parts K`` deals the chosen episodes (in id order) round-robin
into K directories ``DIR-0`` .. ``DIR-(K-1)``, to export them in parallel.

Strata are (setting, task type, mask level); each gets ``round(n * share)`` episodes
(largest remainders make the total exact), drawn without replacement by
``make_rng(0, "subsample", split name)``. The output directory is a sibling of the split
(same build, so scenes, rules and the knowledge base are shared) holding the chosen rows of
``episodes.parquet``, ``demonstrations.parquet`` and ``tasks.parquet``; scoring a
submission on it scores exactly the subsample. Same inputs, byte-identical outputs.
"""

from __future__ import annotations

import argparse
import io
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from emtp_bench.io.atomic import atomic_write_bytes
from emtp_bench.io.parquet import read_table
from emtp_bench.rng import make_rng


def stratified(keys: list[tuple], n: int, rng: np.random.Generator) -> list[int]:
    """Row indices of a proportional stratified sample of ``n`` rows (largest remainders)."""
    strata: dict[tuple, list[int]] = defaultdict(list)
    for row, key in enumerate(keys):
        strata[key].append(row)
    order = sorted(strata)
    exact = np.array([n * len(strata[k]) / len(keys) for k in order])
    counts = np.floor(exact).astype(int)
    for k in np.argsort(-(exact - counts), kind="stable")[: n - counts.sum()]:
        counts[k] += 1
    chosen: list[int] = []
    for key, count in zip(order, counts, strict=True):
        rows = strata[key]
        picks = rng.choice(len(rows), size=min(int(count), len(rows)), replace=False)
        chosen += [rows[int(p)] for p in picks]
    return sorted(chosen)


def _write(table: pa.Table, path: Path) -> None:
    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--split", required=True, type=Path)
    p.add_argument("--episodes", required=True, help="how many, or 'all'")
    p.add_argument("--types", default="I,II,III", help="task types to keep (comma-separated)")
    p.add_argument("--settings", default="easy,hard", help="settings to keep (comma-separated)")
    p.add_argument("--parts", type=int, default=1)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    split = args.split
    episodes = read_table(split / "episodes.parquet")
    keep = pc.and_(
        pc.is_in(episodes["task_type"], pa.array(sorted(set(args.types.split(","))))),
        pc.is_in(episodes["setting"], pa.array(sorted(set(args.settings.split(","))))),
    )
    episodes = episodes.filter(keep)
    n = episodes.num_rows if args.episodes == "all" else int(args.episodes)
    if n > episodes.num_rows:
        raise SystemExit(f"Error: {split} has {episodes.num_rows} such episodes, asked for {n}")
    keys = list(
        zip(
            episodes["setting"].to_pylist(),
            episodes["task_type"].to_pylist(),
            episodes["mask_level"].to_pylist(),
            strict=True,
        )
    )
    rng = make_rng(0, "subsample", split.name)
    rows = stratified(keys, n, rng) if n < episodes.num_rows else list(range(n))
    out = args.out or split.parent / f"{split.name}_sub{args.episodes}"
    demos = read_table(split / "demonstrations.parquet")
    tasks = read_table(split / "tasks.parquet")
    ordered = sorted(rows, key=lambda r: episodes["episode_id"][r].as_py())
    for part in range(args.parts):
        mine = sorted(ordered[part :: args.parts])
        chosen = episodes.take(pa.array(mine, type=pa.int64()))
        where = out if args.parts == 1 else out.with_name(f"{out.name}-{part}")
        where.mkdir(parents=True, exist_ok=True)
        ids = chosen["episode_id"]
        _write(chosen, where / "episodes.parquet")
        _write(demos.filter(pc.is_in(demos["episode_id"], ids)), where / "demonstrations.parquet")
        task_ids = pc.unique(chosen["task_id"])
        _write(tasks.filter(pc.is_in(tasks["task_id"], task_ids)), where / "tasks.parquet")
        print(f"{len(mine)} episodes of {len(task_ids)} tasks -> {where}")
    counts: dict[tuple, int] = defaultdict(int)
    for r in rows:
        counts[keys[r][:2]] += 1
    for key in sorted(counts):
        print(f"  {key[0]} {key[1]}: {counts[key]}")


if __name__ == "__main__":
    main()
