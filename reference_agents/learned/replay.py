"""The export's fast path: each demonstration re-executed once, only what a sample needs.

:func:`export_episode_fast` gives the samples of :func:`.export.export_episode` (the
reference: the learnable sub-goal environment, an observation for every agent after
every step) with the same sub-goal execution but

* per world (a scene variant), tables made once for all its episodes
  (:class:`WorldTables`): the reach lists of the sub-goal environment, and the path
  distance from every pose to each object type at the start (one batched search);
* a sub-goal environment (:class:`_ReplayEnv`) that inherits every stepping rule of
  :class:`~emtp_bench.sim.subgoal.SubgoalParallelEnv` and computes no observations;
* the semantic maps merged once per sub-goal step over its low-level states
  (:meth:`~emtp_bench.learnable.semantic_map.AgentMaps.update_many`) and windows packed
  directly (:meth:`~emtp_bench.learnable.semantic_map.AgentMaps.window_bits`);
* distances read per sample as one column of the world's table, re-searched only for
  types with an instance moved (as the reference does);
* samples gathered per episode into arrays (:class:`EpisodeRows`).

``tests/test_learn_export.py`` checks that both paths write the same arrays.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from emtp_bench.learnable.env import ABSENT, resolve, typed_mask
from emtp_bench.learnable.semantic_map import AgentMaps
from emtp_bench.learnable.spaces import N_TYPES
from emtp_bench.learnable.vocab import TYPE_IDS
from emtp_bench.nav import UNREACHABLE
from emtp_bench.nav.paths import field_cache
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.subgoal import FIRST_INTERACTION, SubgoalParallelEnv
from emtp_bench.sim.transition import RESULT_CODES
from emtp_bench.sim.world import World, moved_anchors
from reference_agents.learned.samples import FIELDS, NO_SUBGOAL, SETTINGS
from reference_agents.learned.subgoals import Subgoal, next_interactions, subgoal_index, windows

PER_SAMPLE = (
    "map_bits",
    "mask_bits",
    "held",
    "last_result",
    "subtask",
    "prev_subgoal",
    "subgoal",
    "dx",
    "dy",
    "rot",
    "stop",
    "distance",
    "seen",
    "window",
    "agent",
)
PER_EPISODE = (
    "instruction",
    "receptacle",
    "object_receptacles",
    "episode",
    "n_agents",
    "setting",
    "task_type",
)
assert set(PER_SAMPLE + PER_EPISODE) == set(FIELDS)


class WorldTables:
    """What every episode of one world shares (see the module docstring)."""

    def __init__(self, world: World):
        self.world = world
        reach: list[list[int]] = [[] for _ in range(world.n_states)]
        for k, poses in enumerate(world.poses):  # as EmtpParallelEnv builds it
            for s in poses:
                reach[s].append(k)
        self.reach = reach
        self.fields = field_cache(world.grid)
        self.type_channel = np.array([TYPE_IDS[t] - 1 for t in world.types], dtype=np.int64)
        goal_sets, channels = [], []
        for otype, ks in world.indices_of_type.items():
            poses = sorted(set().union(*(world.poses[k] for k in ks)))
            if poses:
                goal_sets.append(poses)
                channels.append(TYPE_IDS[otype] - 1)
        self.channels = np.array(channels, dtype=np.int64)
        self.distance = _steps(self.fields.fields(goal_sets)) if goal_sets else None


def _steps(fields: list[np.ndarray]) -> np.ndarray:
    """float32 (len(fields), n_states): path steps, -1 where unreachable."""
    table = np.stack(fields).astype(np.float32)
    table[np.stack(fields) >= UNREACHABLE] = -1.0
    return table


class _ReplayEnv(SubgoalParallelEnv):
    """:class:`SubgoalParallelEnv` of one episode over shared :class:`WorldTables`, without
    observations (``_observe`` returns None) and without communication."""

    def __init__(self, episode: EpisodeSpec, tables: WorldTables):  # no super().__init__
        self.render_mode = None
        self.episode = episode
        self.communication = False
        self.world = tables.world
        self.n_objects = len(self.world.object_ids)
        self.n_actions = FIRST_INTERACTION + 5 * self.n_objects
        self.possible_agents = [f"agent_{i}" for i in range(episode.n_agents)]
        self.agents = []
        self._reach = tables.reach
        self._fields = tables.fields
        self.low_level_actions = []
        self.low_step_hook = None
        self.world_state = self.world.initial_state(episode.starts)

    def _observe(self, agent: int):
        return None


class _Distances:
    """Per sample, the path steps from an agent's pose to each object type (the
    reference's ``_distances``): the world's table, with the rows of types whose instances
    have moved searched again (memoised on where they rest)."""

    def __init__(self, tables: WorldTables):
        self.tables = tables
        self.memo: dict = {}
        self._key = None
        self._moved: list[tuple[int, np.ndarray | None]] = []

    def _refresh(self, state) -> None:
        key = (state.parent, state.put_step)
        if self._key is not None and key[0] is self._key[0] and key[1] is self._key[1]:
            return
        self._key = key
        world = self.tables.world
        moved = moved_anchors(state)
        self._moved = []
        if not moved:
            return
        for otype, ks in world.indices_of_type.items():
            if not any(k in moved for k in ks):
                continue
            memo_key = (otype, tuple((k, moved[k]) for k in ks if k in moved))
            if memo_key not in self.memo:
                poses = sorted(set().union(*(world.poses_now(state, k) for k in ks)))
                field = self.tables.fields.field(poses) if poses else None
                self.memo[memo_key] = None if field is None else _steps([field])[0]
            self._moved.append((TYPE_IDS[otype] - 1, self.memo[memo_key]))

    def at(self, state, pose: int) -> np.ndarray:
        self._refresh(state)
        out = np.full(N_TYPES, -1.0, dtype=np.float32)
        tables = self.tables
        if tables.distance is not None:
            out[tables.channels] = tables.distance[:, pose]
        for channel, row in self._moved:
            out[channel] = -1.0 if row is None else row[pose]
        return out


class EpisodeRows:
    """One episode's samples, field by field, made into arrays at the end."""

    def __init__(self):
        self.rows: dict[str, list] = {k: [] for k in PER_SAMPLE}

    def __len__(self) -> int:
        return len(self.rows["agent"])

    def arrays(self, constants: dict) -> dict[str, np.ndarray]:
        n = len(self)
        out = {}
        for key, (dtype, shape, _) in FIELDS.items():
            if key in self.rows:
                values = self.rows[key]
                out[key] = np.asarray(values, dtype=dtype).reshape(n, *shape)
            else:
                value = np.asarray(constants[key], dtype=dtype).reshape(shape)
                out[key] = np.broadcast_to(value, (n, *shape))
        return out


class SceneCache:
    """:class:`WorldTables` of the worlds in use (the last ``size``; episodes of a split
    come scene by scene)."""

    def __init__(self, size: int = 8):
        self.size = size
        self._tables: OrderedDict[int, WorldTables] = OrderedDict()

    def tables(self, world: World) -> WorldTables:
        found = self._tables.get(id(world))
        if found is not None and found.world is world:
            self._tables.move_to_end(id(world))
            return found
        made = self._tables[id(world)] = WorldTables(world)
        while len(self._tables) > self.size:
            self._tables.popitem(last=False)
        return made


def export_episode_fast(
    data: SplitData,
    episode_id: str,
    demo: dict,
    task: dict,
    index: int,
    cache: SceneCache,
    instruction: np.ndarray,
) -> tuple[dict[str, np.ndarray], int, int | None]:
    """(samples as arrays, low-level steps, success step or None) of one demonstration,
    equal to :func:`.export.export_episode`'s."""
    info = data.episodes[episode_id]
    world = data.world_of(info)
    tables = cache.tables(world)
    env = _ReplayEnv(data.spec(episode_id), tables)
    wins = windows(world, info.starts, demo["actions"])
    upcoming = next_interactions(wins, world)
    env.reset()
    maps = AgentMaps(world, len(env.possible_agents))
    pending = [env.world_state]
    env.low_step_hook = pending.append
    distances = _Distances(tables)
    channel = tables.type_channel
    names = env.possible_agents
    results: list[str | None] = [None] * len(names)
    previous = [NO_SUBGOAL] * len(names)
    rows = EpisodeRows()
    add = {k: v.append for k, v in rows.rows.items()}
    for w, win in enumerate(wins):
        if not env.agents:
            break
        maps.update_many(pending)
        pending.clear()
        state = env.world_state
        moves = {}
        absent = []
        for a, name in enumerate(names):
            if name not in env.agents:
                continue
            sub = win.subgoals[a] or Subgoal("stop")
            agent = state.agents[a]
            i, j, heading = world.decode(agent.pose)
            move, dx, dy, rot, stop = subgoal_index((i, j, heading // 90), sub, world.types)
            result = results[a]
            seen = np.zeros(N_TYPES, dtype=np.uint8)
            seen[channel[maps.known_objects(a)]] = 1
            add["map_bits"](maps.window_bits(state, a))
            add["mask_bits"](np.packbits(typed_mask(env, channel, "subgoal", a)))
            add["held"](0 if agent.held < 0 else int(channel[agent.held]) + 1)
            add["last_result"](0 if result is None else RESULT_CODES.index(result) + 1)
            add["subtask"](upcoming[w][a])
            add["prev_subgoal"](previous[a])
            add["subgoal"](move)
            add["dx"](dx)
            add["dy"](dy)
            add["rot"](rot)
            add["stop"](stop)
            add["distance"](distances.at(state, agent.pose))
            add["seen"](seen)
            add["window"](w)
            add["agent"](a)
            previous[a] = move
            moves[name], missing = resolve(env, "subgoal", a, move)
            if missing:
                absent.append(a)
        env.step(moves)
        results = list(env._results)
        for a in absent:
            results[a] = ABSENT
    per_object = np.zeros(FIELDS["object_receptacles"][1], dtype=np.int16)
    for n, answer in enumerate(task["object_answers"][: len(per_object)]):
        per_object[n] = TYPE_IDS.get(answer, 0)
    constants = {
        "instruction": instruction,
        "receptacle": TYPE_IDS.get(task["receptacle"], 0),
        "object_receptacles": per_object,
        "episode": index,
        "n_agents": info.n_agents,
        "setting": SETTINGS.index(info.setting),
        "task_type": TASK_TYPES.index(info.task_type) + 1,
    }
    return rows.arrays(constants), env.world_state.step, env.success_step
