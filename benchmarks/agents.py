"""Time the reference agents as the suite runs them: every listed agent on each episode of
a split (every ``--every``-th episode by id, or the first ``--limit``), all agents of a
group of episodes of one world in one job.

Prints per agent its CPU milliseconds per episode, then the CPU seconds of the warm-up
(worlds compiled, instructions parsed, map priors built: the per-world work every agent
shares), of the rollouts and of writing and validating the submissions, the CPU seconds of
the worker processes, the peak RSS of this process and of the largest worker, and the
extrapolation to the whole split (rollouts per episode times its episodes, plus the
warm-up per world times its worlds). CPU seconds, not wall time, since other jobs may
share the machine.

Usage (from the repository root): python -m benchmarks.agents
    [--split /tmp/bd/default/test_unseen] [--agents dtd-dta,random]
    [--every K | --every-world K | --limit K] [--workers N] [--out DIR]

``--every K`` samples episodes, nearly each of another world, so each charges the world's
first compilation (its visibility table, in the environment's reset) that the split's
episodes of one world share: the extrapolation then overstates. ``--every-world K`` takes
every episode of every K-th world (worlds in sorted order), so the rollouts share each
world's compilation as the whole split's do; the episodes per world of the sample and of
the split are printed, since the share differs with them.

With ``--out DIR`` the submissions are kept there (``DIR/<agent>.jsonl``), e.g. to compare
their bytes across code changes.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from emtp_bench.policy import SplitEpisodes
from reference_agents import runner
from reference_agents.instruction import parse_instruction
from reference_agents.prior import instances_of, prior_of
from reference_agents.registry import LISTED


def _world_key(episodes: SplitEpisodes, episode_id: str) -> tuple:
    info = episodes.split.episodes[episode_id]
    return (info.scene_id, tuple(sorted(info.removed_objects)), info.scattered)


def _peak_mb(who: int) -> float:
    return resource.getrusage(who).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--split", default="/tmp/bd/default/test_unseen")
    parser.add_argument("--agents", default=",".join(LISTED))
    parser.add_argument("--every", type=int, default=1, help="every K-th episode by id")
    parser.add_argument(
        "--every-world", type=int, default=None, help="every episode of every K-th world"
    )
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", default=None, help="keep the submissions in this directory")
    args = parser.parse_args()
    names = [n.strip() for n in args.agents.split(",") if n.strip()]
    start = time.process_time()
    episodes = SplitEpisodes(args.split)
    all_worlds = {_world_key(episodes, e) for e in episodes.episode_ids}
    if args.every_world:
        chosen = set(sorted(all_worlds)[:: args.every_world])
        every = [e for e in episodes.episode_ids if _world_key(episodes, e) in chosen]
    else:
        every = episodes.episode_ids[:: max(1, args.every)]
    ids = every[: args.limit] if args.limit else every
    worlds = {_world_key(episodes, e) for e in ids}
    if args.workers == 1:  # warm-up in this process: what the agents of a world share
        for episode_id in ids:
            context = episodes.context(episode_id)
            parse_instruction(context.instruction, context.kb)
            prior_of(context.world)
            instances_of(context.world)
    warm = time.process_time() - start
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(args.out) if args.out else Path(tmp)
        runs = [(name, where / f"{name}.jsonl") for name in names]
        start = time.process_time()
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        summaries = runner.run_many(
            args.split, runs, workers=args.workers, episode_ids=ids, progress=False
        )
        main_cpu = time.process_time() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    worker_cpu = (after.ru_utime + after.ru_stime) - (children.ru_utime + children.ru_stime)
    rollouts = sum(s.cpu_seconds for s in summaries)
    n = len(ids)
    for s in sorted(summaries, key=lambda s: -s.cpu_seconds):
        print(f"{s.agent:<26} {1000 * s.cpu_seconds / n:7.1f} CPU-ms/episode")
    print()
    share = f"{len(worlds)} of {len(all_worlds)} worlds"
    total = len(episodes.episode_ids)
    print(f"episodes: {n} of {len(episodes.episode_ids)} ({share})")
    per_world = f"{n / max(1, len(worlds)):.1f} in the sample, {total / len(all_worlds):.1f}"
    print(f"episodes per world: {per_world} in the split")
    print(f"agents: {len(names)}; workers: {args.workers}")
    print(f"warm-up (worlds, parses, priors; in this process): {warm:.1f} CPU-s")
    print(f"rollouts: {rollouts:.1f} CPU-s = {1000 * rollouts / n / len(names):.2f} ms per rollout")
    print(f"this process: {main_cpu:.1f} CPU-s (with one worker: rollouts, writing, validation)")
    print(f"worker processes: {worker_cpu:.1f} CPU-s")
    print(
        f"peak RSS: this process {_peak_mb(resource.RUSAGE_SELF):.0f} MB, "
        f"largest worker {_peak_mb(resource.RUSAGE_CHILDREN):.0f} MB"
    )
    estimate = rollouts / n * total + warm / max(1, len(worlds)) * len(all_worlds)
    print(
        f"extrapolated to the split's {total} episodes: {estimate:.0f} CPU-s "
        f"= {estimate / 60:.1f} CPU-min ({estimate / 120:.1f} min on two idle cores)"
    )


if __name__ == "__main__":
    main()
