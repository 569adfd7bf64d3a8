"""``emtp-agents learn export``: sub-goal training samples from a split's demonstrations.

Each expert demonstration is cut into sub-goal windows (:mod:`.subgoals`) and re-executed in
the learnable sub-goal environment; before every window each acting agent gives one sample
(:mod:`.samples`): its observation, its next sub-goal (relative to where it stands now,
clipped to 4 cells), the task's receptacle, and the path distance (low-level steps over
(cell, heading) states, with the simulator's rules) from its pose to the nearest
interaction pose of every object type present. Samples go to ``shard-NNNNN.arrow`` files of
at most ``shard_size`` samples (written atomically, one in memory at a time) and
``manifest.json`` lists the shards with counts and sha256, the episodes with their
re-execution (steps, success, the expert's L), and the source split's manifest sha256.

:func:`export_episode` is the definition (the learnable environment as a training loop
sees it); :func:`export_split` runs the fast path of :mod:`.replay`, which writes the same
samples, unless ``reference=True``. With ``workers > 1`` runs of consecutive episodes
(one scene at a time) go to that many processes, at most two per worker ahead of the
writer, and come back in order, so the shards are the same bytes for any number of
workers.
"""

from __future__ import annotations

import collections
import itertools
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emtp_bench import EmtpError
from emtp_bench.io.atomic import atomic_write_text
from emtp_bench.io.manifest import sha256_file
from emtp_bench.learnable import make_learnable_env
from emtp_bench.learnable.spaces import N_TYPES
from emtp_bench.learnable.vocab import TYPE_IDS
from emtp_bench.nav import UNREACHABLE
from emtp_bench.nav.paths import field_cache
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.scoring.split import SplitData, split_manifest_sha256
from emtp_bench.sim.world import moved_anchors
from reference_agents.learned.samples import (
    FIELDS,
    NO_SUBGOAL,
    SETTINGS,
    SHARD_SUFFIX,
    empty_block,
    write_shard,
)
from reference_agents.learned.subgoals import (
    Subgoal,
    next_interactions,
    subgoal_index,
    windows,
)

MANIFEST = "manifest.json"
FORMAT = "emtp-learn-samples/2"
FORMATS = ("emtp-learn-samples/1", FORMAT)  # 1: .npz shards (read, no longer written)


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


class _Shards:
    """Samples buffered up to one shard, then written as ``shard-NNNNN.arrow``."""

    def __init__(self, out: Path, shard_size: int):
        self.out = out
        self.size = shard_size
        self.block = empty_block(shard_size)
        self.fill = 0
        self.written: list[dict] = []

    def add(self, values: dict) -> None:
        """One sample (a value per field)."""
        for key, value in values.items():
            self.block[key][self.fill] = value
        self.fill += 1
        if self.fill == self.size:
            self.flush()

    def extend(self, arrays: dict[str, np.ndarray]) -> None:
        """Samples given as one array per field (the same length each)."""
        n = len(arrays["episode"])
        lo = 0
        while lo < n:
            take = min(n - lo, self.size - self.fill)
            for key, block in self.block.items():
                block[self.fill : self.fill + take] = arrays[key][lo : lo + take]
            self.fill += take
            lo += take
            if self.fill == self.size:
                self.flush()

    def flush(self) -> None:
        if not self.fill:
            return
        name = f"shard-{len(self.written):05d}{SHARD_SUFFIX}"
        write_shard(self.out / name, {k: v[: self.fill] for k, v in self.block.items()})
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
    upcoming = next_interactions(wins, world)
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
            seen[env._type_channel[env.maps.known_objects(a)]] = 1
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
    reference: bool = False,
    workers: int = 1,
) -> ExportSummary:
    """Export every demonstration of ``split_dir`` (the first ``limit``) into ``out``
    (see the module docstring for ``reference`` and ``workers``)."""
    from reference_agents.runner import _progress_bar

    start = time.perf_counter()
    if shard_size < 1:
        raise EmtpError(f"--shard-size must be at least 1, got {shard_size}")
    if workers < 1:
        raise EmtpError(f"--workers must be at least 1, got {workers}")
    job = _Job(split_dir, limit)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for old in [*out.glob("shard-*.npz"), *out.glob(f"shard-*{SHARD_SUFFIX}")]:
        old.unlink()
    shards = _Shards(out, shard_size)
    episodes = []
    total = 0
    with _progress_bar(progress, "export", len(job.ids)) as advance:
        for episode_id, arrays, steps, success in _results(job, reference, workers):
            info = job.data.episodes[episode_id]
            shards.extend(arrays)
            n = len(arrays["episode"])
            total += n
            episodes.append(
                {
                    "episode_id": episode_id,
                    "setting": info.setting,
                    "task_type": info.task_type,
                    "samples": n,
                    "steps": steps,
                    "success_step": success,
                    "expert_steps": info.expert_steps,
                }
            )
            advance(1)
    shards.flush()
    manifest = {
        "format": FORMAT,
        "split": str(job.data.path),
        "split_manifest_sha256": split_manifest_sha256(job.data.path),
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
    seconds = time.perf_counter() - start
    return ExportSummary(out, len(job.ids), total, len(shards.written), seconds, reached)


class _Job:
    """A split's demonstrations and tasks, read once (and inherited by forked workers)."""

    def __init__(self, split_dir: Path | str, limit: int | None):
        from emtp_bench.io.parquet import read_table
        from emtp_bench.learnable.split_env import instructions_of
        from emtp_bench.records.episode import DemonstrationRow
        from emtp_bench.records.task import TaskRow

        self.data = SplitData(split_dir)
        if self.data.public:
            raise EmtpError(
                f"{self.data.path} is a public split: it ships no demonstrations to export"
            )
        path = self.data.path
        demos = read_table(
            path / "demonstrations.parquet", DemonstrationRow, columns=("episode_id", "actions")
        )
        self.demos = {r["episode_id"]: r for r in demos.to_pylist()}
        task_columns = ("task_id", "receptacle", "object_answers")  # what a replay reads
        tasks = read_table(path / "tasks.parquet", TaskRow, columns=task_columns).to_pylist()
        self.tasks = {r["task_id"]: r for r in tasks}
        self.instructions = instructions_of(path)
        ids = sorted(self.demos)
        self.ids = ids[:limit] if limit is not None else ids

    def reference(self, index: int) -> tuple[dict[str, np.ndarray], int, int | None]:
        """Episode ``index`` by :func:`export_episode`, as arrays."""
        episode_id = self.ids[index]
        rows: list[dict] = []
        task = self.tasks[self.data.episodes[episode_id].task_id]
        steps, success = export_episode(
            self.data, episode_id, self.demos[episode_id], task, index, rows.append
        )
        block = empty_block(len(rows))
        for r, values in enumerate(rows):
            for key, value in values.items():
                block[key][r] = value
        return block, steps, success

    def fast(self, index: int, cache) -> tuple[dict[str, np.ndarray], int, int | None]:
        """Episode ``index`` by :func:`.replay.export_episode_fast`."""
        from reference_agents.learned.replay import export_episode_fast

        episode_id = self.ids[index]
        info = self.data.episodes[episode_id]
        return export_episode_fast(
            self.data,
            episode_id,
            self.demos[episode_id],
            self.tasks[info.task_id],
            index,
            cache,
            self.instructions[info.task_id].vector(),
        )

    def runs(self, most: int = 256) -> list[range]:
        """Consecutive episode indices, one scene each and at most ``most`` long."""
        out: list[range] = []
        lo = 0
        for k in range(1, len(self.ids) + 1):
            if (
                k == len(self.ids)
                or k - lo >= most
                or self.data.episodes[self.ids[k]].scene_id
                != self.data.episodes[self.ids[lo]].scene_id
            ):
                out.append(range(lo, k))
                lo = k
        return out


_WORKER_JOB: _Job | None = None


def _run(job: _Job, indices: range, reference: bool) -> list[tuple]:
    from reference_agents.learned.replay import SceneCache

    cache = SceneCache(job.data)
    out = []
    for index in indices:
        arrays, steps, success = job.reference(index) if reference else job.fast(index, cache)
        out.append((job.ids[index], arrays, steps, success))
    return out


def _run_in_worker(args: tuple[range, bool]) -> list[tuple]:
    return _run(_WORKER_JOB, *args)


def _results(job: _Job, reference: bool, workers: int):
    """(episode id, arrays, steps, success step) of every episode, in order."""
    global _WORKER_JOB
    runs = job.runs()
    if workers == 1 or len(runs) < 2:
        for indices in runs:
            yield from _run(job, indices, reference)
        return
    from emtp_bench.processes import worker_pool

    # the first run here: it reads every scene and loads the compiled kernels, which the
    # forked workers then inherit
    yield from _run(job, runs[0], reference)
    _WORKER_JOB = job
    try:
        with worker_pool(min(workers, len(runs) - 1)) as pool:
            todo = iter(runs[1:])
            pending: collections.deque = collections.deque()
            for indices in itertools.islice(todo, 2 * workers):  # at most 2 per worker ahead
                pending.append(pool.apply_async(_run_in_worker, ((indices, reference),)))
            while pending:
                batch = pending.popleft().get()
                following = next(todo, None)
                if following is not None:
                    args = ((following, reference),)
                    pending.append(pool.apply_async(_run_in_worker, args))
                yield from batch
    finally:
        _WORKER_JOB = None
