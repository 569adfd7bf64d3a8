"""Replay and environment speed, measured against MiniGrid in the same run.

Usage: python benchmarks/score.py --split out/default/test_unseen [--steps 20000]

Prints, for the expert and a random navigation submission of the split, the agent actions
the scorer validates and replays per second end to end (reading the split included), by
wall time and by CPU time of this process, and the peak memory; then the replay alone
(fast path and the plain transition fold) on the same parsed actions, raw transition
throughput, env steps per second with observations for 3 agents, and
MiniGrid-Empty-8x8-v0 steps per second (needs the ``bench`` extra:
pip install -e ".[bench]"). On a shared machine the CPU figures are the ones to compare.
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from emtp_bench import make_env
from emtp_bench.io.parquet import read_table
from emtp_bench.records.episode import DemonstrationRow
from emtp_bench.scoring.score import score
from emtp_bench.scoring.split import SplitData
from emtp_bench.scoring.submission import parse_actions
from emtp_bench.sim.actions import Action
from emtp_bench.sim.episode import replay, replay_reference
from emtp_bench.sim.transition import transition


def expert_submission(split_dir: Path, out: Path) -> int:
    table = read_table(split_dir / "demonstrations.parquet", DemonstrationRow)
    actions = 0
    with open(out, "w") as handle:
        for row in table.to_pylist():
            handle.write(
                json.dumps({"episode_id": row["episode_id"], "actions": row["actions"]}) + "\n"
            )
            actions += sum(1 for joint in row["actions"] for a in joint if a is not None)
    return actions


def transition_rate(split: SplitData, steps: int) -> float:
    info = next(iter(split.episodes.values()))
    world = split.world_of(info)
    rng = np.random.default_rng(0)
    state = world.initial_state(info.starts)
    joint = [
        tuple(Action(int(c)) for c in rng.integers(0, 4, len(info.starts))) for _ in range(steps)
    ]
    start = time.perf_counter()
    for j in joint:
        state, _ = transition(world, state, j)
    return steps * len(info.starts) / (time.perf_counter() - start)


def env_rate(split: SplitData, steps: int) -> float:
    episode_id = next(iter(split.episodes))
    world = split.world_of(split.episodes[episode_id])
    env = make_env(split.spec(episode_id), communication=True, world=world)
    env.reset(seed=0)  # compiles the visibility tables once, outside the timing
    rng = np.random.default_rng(0)
    done = 0
    start = time.perf_counter()
    while done < steps:
        env.reset(seed=0)
        while env.agents and done < steps:
            env.step({a: int(rng.integers(0, 4)) for a in env.agents})
            done += 1
    return done / (time.perf_counter() - start)


def minigrid_rate(steps: int) -> float | None:
    try:
        import gymnasium
        import minigrid  # noqa: F401  (registers the environments)
    except ImportError:
        return None
    env = gymnasium.make("MiniGrid-Empty-8x8-v0")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps):
        _obs, _r, term, trunc, _ = env.step(int(rng.integers(0, 3)))
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - start)


def random_submission(split: SplitData, out: Path, seed: int = 0) -> int:
    """Navigation-only joint actions up to each episode's max_steps (a long submission)."""
    rng = np.random.default_rng(seed)
    names = ("MoveAhead", "RotateLeft", "RotateRight", "Wait")
    actions = 0
    with open(out, "w") as handle:
        for episode_id, info in sorted(split.episodes.items()):
            codes = rng.integers(0, 4, size=(info.max_steps, info.n_agents))
            steps = [[names[c] for c in row] for row in codes.tolist()]
            actions += codes.size
            handle.write(json.dumps({"episode_id": episode_id, "actions": steps}) + "\n")
    return actions


def timed_score(split_dir: Path, sub: Path, tmp: Path) -> tuple[float, float, dict]:
    """(wall s, CPU s, overall scores) of one end-to-end scoring run."""
    start, cpu = time.perf_counter(), time.process_time()
    report = score(split_dir, sub, tmp / "out")
    return time.perf_counter() - start, time.process_time() - cpu, report.scores["overall"]


def replay_rates(split_dir: Path, sub: Path) -> tuple[float, float, int]:
    """CPU agent actions/s of :func:`replay` and :func:`replay_reference` over the parsed
    lines of ``sub`` (worlds compiled and lines parsed beforehand), and the action count."""
    split = SplitData(split_dir)
    episodes = []
    for line in sub.read_text().splitlines():
        body = json.loads(line)
        info = split.episodes[body["episode_id"]]
        world = split.world_of(info)
        joint, _ = parse_actions(body, world, info.n_agents, info.submission_max_steps)
        episodes.append((world, info, joint))
    actions = sum(1 for _w, _i, joint in episodes for j in joint for a in j if a is not None)
    rates = []
    for fold in (replay, replay_reference):
        cpu = time.process_time()
        for world, info, joint in episodes:
            fold(world, info.starts, joint, info.goal, info.max_steps, info.lenient_goal)
        rates.append(actions / max(time.process_time() - cpu, 1e-9))
    return rates[0], rates[1], actions


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--split", required=True, type=Path)
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    split = SplitData(args.split)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for label, make in (("expert", expert_submission), ("random", None)):
            sub = tmp / f"{label}.jsonl"
            actions = make(args.split, sub) if make else random_submission(split, sub)
            wall, cpu, overall = timed_score(args.split, sub, tmp)
            print(
                f"scorer, {label} submission: {overall['episodes']} episodes, {actions:,} agent "
                f"actions; {cpu:.2f} CPU-s = {actions / cpu:,.0f} agent actions/CPU-s, "
                f"{wall:.2f} s wall = {actions / wall:,.0f}/s (end to end); "
                f"SR {overall['SR']:.3f}; peak RSS {peak_rss_mib():.0f} MiB"
            )
            fast, full, replayed = replay_rates(args.split, sub)
            print(
                f"  replay alone ({replayed:,} actions): fast path {fast:,.0f} agent "
                f"actions/CPU-s, transition fold {full:,.0f} ({fast / full:.1f}x)"
            )
    rate = transition_rate(split, args.steps)
    print(f"transition: {rate:,.0f} agent actions/s (3 agents, navigation)")
    env_steps = env_rate(split, args.steps // 4)
    print(f"env: {env_steps:,.0f} joint steps/s = {3 * env_steps:,.0f} agent steps/s, observations")
    mini = minigrid_rate(args.steps)
    if mini is None:
        print("MiniGrid: not installed (pip install -e '.[bench]')")
    else:
        ratio = 3 * env_steps / mini
        print(
            f"MiniGrid-Empty-8x8-v0: {mini:,.0f} steps/s; agent steps per MiniGrid step {ratio:.2f}"
        )


if __name__ == "__main__":
    main()
