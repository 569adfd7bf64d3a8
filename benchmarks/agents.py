"""Time the reference agents: episodes per second of each agent, the slowest and the
fastest, and the wall time of running every listed agent on a split.

Each agent runs in this process (``--workers 1``, the default) or in worker processes on the
split's episodes (the first ``--limit`` by id when given); the instruction parser and the
map priors are warmed up first, so the figures are steady-state rates.

Usage (from the repository root): python -m benchmarks.agents
    [--split /tmp/bd/default/test_unseen] [--agents dtd-dta,random] [--limit K] [--workers N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from emtp_bench.policy import SplitEpisodes
from reference_agents.registry import LISTED
from reference_agents.runner import run_split


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--split", default="/tmp/bd/default/test_unseen")
    parser.add_argument("--agents", default=",".join(LISTED))
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    names = [n.strip() for n in args.agents.split(",") if n.strip()]
    episodes = SplitEpisodes(args.split)
    ids = episodes.episode_ids[: args.limit] if args.limit else episodes.episode_ids
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        # warm-up: parser, knowledge base and one world per scene
        scenes = {}
        for episode_id in ids:
            scenes.setdefault(episodes.split.episodes[episode_id].scene_id, episode_id)
        warm_ids = list(scenes.values())
        run_split(
            args.split, "dtd-dta", Path(tmp) / "warm.jsonl", episode_ids=warm_ids, progress=False
        )
        warm = time.perf_counter() - start
        rates = []
        for name in names:
            summary = run_split(
                args.split,
                name,
                Path(tmp) / f"{name}.jsonl",
                workers=args.workers,
                episode_ids=ids,
                progress=False,
            )
            rates.append((summary.episodes_per_second, summary.seconds, name))
            rate = summary.episodes_per_second
            print(f"{name:<26} {rate:7.1f} episodes/s  {summary.seconds:6.1f} s")
    rates.sort()
    total = sum(seconds for _, seconds, _ in rates)
    slow, fast = rates[0], rates[-1]
    print()
    print(f"episodes per agent: {len(ids)}; workers: {args.workers}; warm-up {warm:.1f} s")
    print(f"slowest: {slow[2]} at {slow[0]:.1f} episodes/s ({slow[1]:.1f} s)")
    print(f"fastest: {fast[2]} at {fast[0]:.1f} episodes/s ({fast[1]:.1f} s)")
    print(f"every agent ({len(rates)}): {total:.0f} s = {total / 60:.1f} min")


if __name__ == "__main__":
    main()
