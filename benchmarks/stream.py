"""The build's streaming writers at full scale, without the per-scene work.

Usage: python benchmarks/stream.py --dataset OUT/default [--episodes 1000000] [--out DIR]
       [--handback pickle|none]

Replays one built split's per-scene tables (tasks, episodes, demonstrations and the scene
rows) through the writers the build uses (``emtp_bench.io.stream.TableWriter`` with the
build's ``ROW_GROUP_ROWS`` and ``FILE_ROW_GROUPS``), copy after copy with the ids
prefixed ``rNNNNNN-`` so that they stay in id order, until ``--episodes`` episodes are
written. With ``--handback pickle`` (the default) each scene's tables are pickled and
unpickled first, as they come back from a worker process. It prints this process's CPU
seconds, its peak RSS (sampled every 0.2 s) and its RSS at checkpoints (to show whether
memory grows with the rows written), the episodes per CPU-second and the files written (a
table beyond eight row groups becomes a partitioned dataset), then reads the episodes
back with ``pyarrow.dataset`` to count them. This is the main process's share of a build:
the workers' per-scene CPU is measured by benchmarks/build.py.
"""

from __future__ import annotations

import argparse
import pickle
import resource
import tempfile
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
from memory import MemorySampler, cpu_seconds, current_rss

from emtp_bench.io.parquet import read_table
from emtp_bench.io.stream import TableWriter
from emtp_bench.pipeline import build as pipeline_build

ID_COLUMNS = {
    "scenes": ("scene_id",),
    "tasks": ("task_id", "scene_id"),
    "episodes": ("episode_id", "task_id", "scene_id"),
    "demonstrations": ("episode_id",),
}


def per_scene(dataset: Path, split: str) -> list[dict[str, pa.Table]]:
    """The split's tables cut into one dict of tables per scene, in scene-id order."""
    tables = {
        name: read_table(dataset / split / f"{name}.parquet")
        for name in ("tasks", "episodes", "demonstrations")
    }
    scenes = read_table(dataset / "scenes.parquet")
    episode_ids = tables["episodes"].column("episode_id")
    if not tables["demonstrations"].column("episode_id").equals(episode_ids):
        raise SystemExit("demonstrations and episodes do not pair up row by row")
    out = []
    for scene_id in sorted(set(tables["episodes"].column("scene_id").to_pylist())):
        parts = {"scenes": scenes.filter(pc.equal(scenes["scene_id"], scene_id))}
        for name in ("tasks", "episodes"):
            parts[name] = tables[name].filter(pc.equal(tables[name]["scene_id"], scene_id))
        mask = pc.equal(tables["episodes"]["scene_id"], scene_id)
        parts["demonstrations"] = tables["demonstrations"].filter(mask)
        out.append(parts)
    return out


def renamed(table: pa.Table, name: str, prefix: str) -> pa.Table:
    for column in ID_COLUMNS[name]:
        k = table.schema.get_field_index(column)
        values = pc.binary_join_element_wise(prefix, table.column(column), "")
        table = table.set_column(k, table.schema.field(k), values)
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--dataset", type=Path, required=True)
    parser.add_argument("--split", default="train")
    parser.add_argument("--episodes", type=int, default=1_000_000)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument(
        "--handback",
        choices=["pickle", "none"],
        default="pickle",
        help="pickle: each scene's tables go through pickle as from a worker process",
    )
    args = parser.parse_args()
    scenes = per_scene(args.dataset, args.split)
    per_copy = sum(s["episodes"].num_rows for s in scenes)
    copies = -(-args.episodes // per_copy)
    rows_per_group = pipeline_build.ROW_GROUP_ROWS
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out if args.out is not None else Path(tmp)
        sampler = MemorySampler()
        sampler.start()
        cpu0, start = cpu_seconds(resource.RUSAGE_SELF), time.perf_counter()
        checkpoints = []
        writers = {
            name: TableWriter(
                root / f"{name}.parquet",
                scenes[0][name].schema,
                rows_per_group[name],
                pipeline_build.FILE_ROW_GROUPS,
                sort_key=ID_COLUMNS[name][0],
            )
            for name in ID_COLUMNS
        }
        written = 0
        for copy in range(copies):
            prefix = f"r{copy:06d}-"
            for parts in scenes:
                for name, table in parts.items():
                    table = renamed(table, name, prefix)
                    if args.handback == "pickle":
                        table = pickle.loads(pickle.dumps(table))
                    writers[name].write(table)
                written += parts["episodes"].num_rows
            if copy % max(1, copies // 5) == 0 or copy == copies - 1:
                checkpoints.append((written, current_rss()))
        files = {name: writer.close() for name, writer in writers.items()}
        sampler.stop()
        cpu = cpu_seconds(resource.RUSAGE_SELF) - cpu0 - sampler.cpu_seconds
        wall = time.perf_counter() - start
        counted = ds.dataset(root / "episodes.parquet", format="parquet").count_rows()
        size = sum(p.stat().st_size for p in root.rglob("*.parquet") if p.is_file())
    print(f"source        {args.dataset}/{args.split}: {len(scenes)} scenes, {per_copy} episodes")
    print(f"written       {written:,} episodes in {copies} copies ({counted:,} read back)")
    for name, parts in files.items():
        rows = sum(r for _p, r in parts)
        print(f"  {name:<14} {rows:>9,} rows in {len(parts)} file(s)")
    print(f"CPU time      {cpu:.1f} s; wall {wall:.1f} s")
    print(f"episodes/s    {written / cpu:,.0f} per CPU-s (writing only)")
    marks = ", ".join(f"{n:,}: {m:.0f}" for n, m in checkpoints)
    print(f"peak RSS      {sampler.peak_main:.0f} MiB; RSS by episodes written: {marks} MiB")
    print(f"output        {size / 2**20:.1f} MiB")


if __name__ == "__main__":
    main()
