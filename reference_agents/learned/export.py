"""``emtp-agents learn export``: sub-goal training samples from a split's demonstrations.

Each expert demonstration is cut into sub-goal windows (:mod:`.subgoals`) and re-executed in
the learnable sub-goal environment; before every window each acting agent gives one sample
(:mod:`.samples`): its observation, its next sub-goal (relative to where it stands now,
clipped to 4 cells), the task's receptacle, and the path distance (low-level steps over
(cell, heading) states, with the simulator's rules) from its pose to the nearest
interaction pose of every object type present. Samples go to ``shard-NNNNN.npz`` files of
at most ``shard_size`` samples (written atomically, one in memory at a time) and
``manifest.json`` lists the shards with counts and sha256, the episodes with their
re-execution (steps, success, the expert's L), and the source split's manifest sha256.
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emtp_bench import EmtpError
from emtp_bench.io.atomic import atomic_write_bytes, atomic_write_text
from emtp_bench.io.manifest import sha256_file
from emtp_bench.learnable import make_learnable_env
from emtp_bench.learnable.spaces import N_TYPES
from emtp_bench.learnable.vocab import TYPE_IDS
from emtp_bench.nav import UNREACHABLE
from emtp_bench.nav.paths import field_cache
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.scoring.split import SplitData, split_manifest_sha256
from emtp_bench.sim.subgoal import FIRST_INTERACTION, REACH, SubgoalParallelEnv
from emtp_bench.sim.world import moved_anchors
from reference_agents.learned.samples import FIELDS, NO_SUBGOAL, SETTINGS, empty_block
from reference_agents.learned.subgoals import Subgoal, egocentric, windows

MANIFEST = "manifest.json"
FORMAT = "emtp-learn-samples/1"


@dataclass(frozen=True)
class ExportSummary:
    out: Path
    episodes: int
    samples: int
    shards: int
    seconds: float
    reached: int  # episodes whose re-executed sub-goals reach the goal

    @property
    def samples_per_second(self) -> float:
        return self.samples / self.seconds if self.seconds > 0 else 0.0


def subgoal_index(current: tuple[int, int, int], sub: Subgoal, types: tuple[str, ...]):
    """(index, dx + 4, dy + 4, rot, stop) of a sub-goal for an agent at ``current``."""
    if sub.kind == "stop":
        return 0, -1, -1, -1, 1
    if sub.kind == "act":
        channel = TYPE_IDS[types[sub.target]] - 1
        return FIRST_INTERACTION + sub.interaction * N_TYPES + channel, -1, -1, -1, 1
    dx, dy, rot = egocentric(current, sub.pose)
    dx, dy = max(-REACH, min(REACH, dx)), max(-REACH, min(REACH, dy))
    return SubgoalParallelEnv.move_index(dx, dy, rot), dx + REACH, dy + REACH, rot, 0


def _next_interactions(wins, world) -> list[list[tuple[int, int, int]]]:
    """Per window and agent, (kind + 1, object type id, receptacle type id) of the agent's
    next interaction from that window on (zeros when none is left)."""
    n = len(wins[0].subgoals) if wins else 0
    out = [[(0, 0, 0)] * n for _ in wins]
    held = [0] * n  # type id each agent will carry when that interaction comes
    upcoming: list[tuple[int, int, int]] = [(0, 0, 0)] * n
    for w in range(len(wins) - 1, -1, -1):
        for a, sub in enumerate(wins[w].subgoals):
            if sub is not None and sub.kind == "act":
                target = TYPE_IDS[world.types[sub.target]]
                upcoming[a] = (sub.interaction + 1, target, 0)
            out[w][a] = upcoming[a]
    # fill the carried object of put/process interactions walking forwards
    for w, win in enumerate(wins):
        for a, sub in enumerate(win.subgoals):
            kind, target, _ = out[w][a]
            if kind > 1:
                out[w][a] = (kind, held[a], target)
            if sub is not None and sub.kind == "act":
                held[a] = TYPE_IDS[world.types[sub.target]] if sub.interaction == 0 else 0
    return out


class _Shards:
    """Samples buffered up to one shard, then written as ``shard-NNNNN.npz``."""

    def __init__(self, out: Path, shard_size: int):
        self.out = out
        self.size = shard_size
        self.block = empty_block(shard_size)
        self.fill = 0
        self.written: list[dict] = []

    def add(self, values: dict) -> None:
        for key, value in values.items():
            self.block[key][self.fill] = value
        self.fill += 1
        if self.fill == self.size:
            self.flush()

    def flush(self) -> None:
        if not self.fill:
            return
        name = f"shard-{len(self.written):05d}.npz"
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **{k: v[: self.fill] for k, v in self.block.items()})
        atomic_write_bytes(self.out / name, buffer.getvalue())
        self.written.append(
            {"file": name, "samples": self.fill, "sha256": sha256_file(self.out / name)}
        )
        self.fill = 0


def _distances(env, fields, memo: dict) -> tuple[dict[int, np.ndarray], list[int]]:
    """Per type channel present, its distance field now; and the channels present. ``memo``
    keys each type's field on where its instances rest (anchors), for one episode."""
    world, state = env.world, env.world_state
    moved = moved_anchors(state)
    out = {}
    for otype, ks in world.indices_of_type.items():
        key = (otype, tuple((k, moved[k]) for k in ks if k in moved))
        if key not in memo:
            poses = sorted(set().union(*(world.poses_now(state, k) for k in ks)))
            memo[key] = fields.field(poses) if poses else None
        if memo[key] is not None:
            out[TYPE_IDS[otype] - 1] = memo[key]
    return out, sorted(out)


def export_episode(data: SplitData, episode_id: str, demo: dict, task: dict, index: int, sink):
    """Re-execute one demonstration in sub-goal windows, giving its samples to ``sink``;
    returns (low-level steps, success step or None)."""
    info = data.episodes[episode_id]
    env = make_learnable_env(data, episode_id, communication=False, action_space="subgoal")
    world = env.world
    wins = windows(world, info.starts, demo["actions"])
    upcoming = _next_interactions(wins, world)
    fields = field_cache(world.grid)
    receptacle = TYPE_IDS.get(task["receptacle"], 0)
    per_object = np.zeros(FIELDS["object_receptacles"][1], dtype=np.int16)
    for n, answer in enumerate(task["object_answers"][: len(per_object)]):
        per_object[n] = TYPE_IDS.get(answer, 0)
    observations, _ = env.reset()
    previous = [NO_SUBGOAL] * len(env.possible_agents)
    memo: dict = {}
    for w, win in enumerate(wins):
        if not env.agents:
            break
        dist, present = _distances(env, fields, memo)
        actions = {}
        for a, name in enumerate(env.possible_agents):
            if name not in env.agents:
                continue
            sub = win.subgoals[a] or Subgoal("stop")
            i, j, heading = world.decode(env.world_state.agents[a].pose)
            move, dx, dy, rot, stop = subgoal_index((i, j, heading // 90), sub, world.types)
            actions[name] = move
            obs = observations[name]
            pose = env.world_state.agents[a].pose
            distance = np.full(N_TYPES, -1.0, dtype=np.float32)
            for c in present:
                value = dist[c][pose]
                if value < UNREACHABLE:
                    distance[c] = value
            seen = np.zeros(N_TYPES, dtype=np.uint8)
            seen[env._type_channel[list(env.maps.known[a])]] = 1
            sink(
                {
                    "map_bits": np.packbits(obs["map"].ravel()),
                    "mask_bits": np.packbits(obs["action_mask"]),
                    "instruction": obs["instruction"],
                    "held": obs["held"],
                    "last_result": obs["last_result"],
                    "subtask": upcoming[w][a],
                    "prev_subgoal": previous[a],
                    "subgoal": move,
                    "dx": dx,
                    "dy": dy,
                    "rot": rot,
                    "stop": stop,
                    "receptacle": receptacle,
                    "object_receptacles": per_object,
                    "distance": distance,
                    "seen": seen,
                    "episode": index,
                    "window": w,
                    "agent": a,
                    "n_agents": info.n_agents,
                    "setting": SETTINGS.index(info.setting),
                    "task_type": TASK_TYPES.index(info.task_type) + 1,
                }
            )
            previous[a] = move
        observations, *_ = env.step(actions)
    return env.world_state.step, env.success_step


def export_split(
    split_dir: Path | str,
    out: Path | str,
    shard_size: int = 2048,
    limit: int | None = None,
    progress: bool = True,
) -> ExportSummary:
    """Export every demonstration of ``split_dir`` (the first ``limit``) into ``out``."""
    from emtp_bench.io.parquet import read_table
    from emtp_bench.records.episode import DemonstrationRow
    from emtp_bench.records.task import TaskRow
    from reference_agents.runner import _progress_bar

    if shard_size < 1:
        raise EmtpError(f"--shard-size must be at least 1, got {shard_size}")
    data = SplitData(split_dir)
    if data.public:
        raise EmtpError(f"{data.path} is a public split: it ships no demonstrations to export")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("shard-*.npz"):
        old.unlink()
    demos = {
        r["episode_id"]: r
        for r in read_table(data.path / "demonstrations.parquet", DemonstrationRow).to_pylist()
    }
    tasks = {r["task_id"]: r for r in read_table(data.path / "tasks.parquet", TaskRow).to_pylist()}
    ids = sorted(demos)[:limit] if limit is not None else sorted(demos)
    shards = _Shards(out, shard_size)
    episodes = []
    total = 0

    def sink(values: dict) -> None:
        nonlocal total
        shards.add(values)
        total += 1

    start = time.perf_counter()
    with _progress_bar(progress, "export", len(ids)) as advance:
        for index, episode_id in enumerate(ids):
            info = data.episodes[episode_id]
            before = total
            steps, success = export_episode(
                data, episode_id, demos[episode_id], tasks[info.task_id], index, sink
            )
            episodes.append(
                {
                    "episode_id": episode_id,
                    "setting": info.setting,
                    "task_type": info.task_type,
                    "samples": total - before,
                    "steps": steps,
                    "success_step": success,
                    "expert_steps": info.expert_steps,
                }
            )
            advance(1)
    shards.flush()
    seconds = time.perf_counter() - start
    manifest = {
        "format": FORMAT,
        "split": str(data.path),
        "split_manifest_sha256": split_manifest_sha256(data.path),
        "samples": total,
        "fields": {
            k: {"dtype": d, "shape": list(s), "doc": doc} for k, (d, s, doc) in FIELDS.items()
        },
        "shards": shards.written,
        "episodes": episodes,
    }
    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    reached = sum(
        1
        for e in episodes
        if e["success_step"] is not None and e["success_step"] <= e["expert_steps"]
    )
    return ExportSummary(out, len(ids), total, len(shards.written), seconds, reached)
