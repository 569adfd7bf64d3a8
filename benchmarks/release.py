"""Release export and private scoring speed.

Usage: python benchmarks/release.py --dataset out/default [--split test_unseen]

Writes a public release of the build and its answer key into a temporary directory, then
scores the expert's plans (renamed to the public ids) on the public split with the key and
on the full split, and prints each stage's wall time, CPU seconds and the peak memory.
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import pandas as pd

from emtp_bench.io.parquet import read_table
from emtp_bench.records.episode import DemonstrationRow
from emtp_bench.release.export import release
from emtp_bench.scoring.score import score


def timed(label: str, fn):
    wall, cpu = time.perf_counter(), time.process_time()
    result = fn()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"{label:<28} wall {wall:6.2f} s  cpu {cpu:6.2f} s")
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, required=True)
    parser.add_argument("--split", default="test_unseen")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        report = timed(
            "release", lambda: release(args.dataset, root / "public", root / "answers.parquet")
        )
        key = pd.read_parquet(report.answers)
        rename = dict(zip(key["source_episode_id"], key["episode_id"], strict=True))
        full, public = root / "full.jsonl", root / "public.jsonl"
        demos = read_table(args.dataset / args.split / "demonstrations.parquet", DemonstrationRow)
        with open(full, "w") as a, open(public, "w") as b:
            for row in demos.to_pylist():
                line = {"episode_id": row["episode_id"], "actions": row["actions"]}
                a.write(json.dumps(line) + "\n")
                b.write(json.dumps({**line, "episode_id": rename[row["episode_id"]]}) + "\n")
        s_full = timed("score full split", lambda: score(args.dataset / args.split, full))
        s_pub = timed(
            "score public split + key",
            lambda: score(report.out / args.split, public, answers=report.answers),
        )
        same = {
            k: v for k, v in s_full.scores.items() if k not in ("provenance", "missing_episodes")
        }
        other = {
            k: v for k, v in s_pub.scores.items() if k not in ("provenance", "missing_episodes")
        }
        print(f"episodes {len(rename)} withheld; public scores equal full scores: {same == other}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory {peak:.0f} MB")


if __name__ == "__main__":
    main()
