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

import dataclasses
import itertools
from collections import OrderedDict
from collections.abc import Mapping

import numpy as np

from emtp_bench.learnable.env import ABSENT, resolve
from emtp_bench.learnable.semantic_map import AgentMaps, world_visibility
from emtp_bench.learnable.spaces import N_SUBGOAL, N_TYPES
from emtp_bench.learnable.vocab import TYPE_IDS
from emtp_bench.nav import UNREACHABLE
from emtp_bench.nav.grid import HEADING_STEPS
from emtp_bench.nav.paths import _reverse_bfs, _search_table, field_cache
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.actions import PICKUP, PROCESSING, PUT
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.goals import Goal
from emtp_bench.sim.subgoal import FIRST_INTERACTION, REACH, SubgoalParallelEnv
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


class GridFields:
    """Distance fields of one grid (shared by every world of its scene), kept whole and
    searched by the compiled breadth-first search of :mod:`emtp_bench.nav.paths` (what
    ``FieldCache`` runs): single-goal fields for the sub-goal planner, and per goal set the
    path steps as float32 with -1 where unreachable (:func:`_steps`)."""

    def __init__(self, grid):
        self.grid = grid
        self.cache = field_cache(grid)
        self._table = _search_table(grid, None)
        self.targets: dict[int, np.ndarray] = {}
        self.steps: dict[tuple[int, ...], np.ndarray] = {}
        self.target_states: dict[tuple[int, int], int | None] = {}

    def _search(self, goal_sets: list[tuple[int, ...]]) -> np.ndarray:
        goals = [np.array(g, dtype=np.int64) for g in goal_sets]
        return _reverse_bfs(self._table, self.grid.n_states, goals)

    def field(self, goal_states) -> np.ndarray:
        """``FieldCache.field`` (what the planner asks, a single goal state each time)."""
        if len(goal_states) != 1:
            return self.cache.field(goal_states)
        target = int(goal_states[0])
        found = self.targets.get(target)
        if found is None:
            if not 0 <= target < self.grid.n_states:
                return self.cache.field(goal_states)  # its error
            found = self.targets[target] = self._search([(target,)])[0]
            found.setflags(write=False)
        return found

    def steps_of(self, goal_sets: list[tuple[int, ...]]) -> list[np.ndarray]:
        """Path steps to each goal set (sorted unique states), missing ones in one search."""
        missing = [g for g in dict.fromkeys(goal_sets) if g not in self.steps]
        if missing:
            for goals, row in zip(missing, _steps(list(self._search(missing))), strict=True):
                self.steps[goals] = row
        return [self.steps[g] for g in goal_sets]


def _steps(fields: list[np.ndarray]) -> np.ndarray:
    """float32 (len(fields), n_states): path steps, -1 where unreachable."""
    stacked = np.stack(fields)
    table = stacked.astype(np.float32)
    table[stacked >= UNREACHABLE] = -1.0
    return table


class WorldTables:
    """What every episode of one world shares (see the module docstring)."""

    def __init__(self, world: World, fields: GridFields):
        self.world = world
        self.fields = fields
        self.type_channel = np.array([TYPE_IDS[t] - 1 for t in world.types], dtype=np.int64)
        self.channel_list: list[int] = self.type_channel.tolist()
        goal_sets, channels = [], []
        for otype, ks in world.indices_of_type.items():
            poses = tuple(sorted(set().union(*(world.poses[k] for k in ks))))
            if poses:
                goal_sets.append(poses)
                channels.append(TYPE_IDS[otype] - 1)
        self.channels = np.array(channels, dtype=np.int64)
        #: float32 (n_states, N_TYPES): steps from each pose to each type, -1 for none
        self.by_pose = np.full((world.n_states, N_TYPES), -1.0, dtype=np.float32)
        if goal_sets:
            self.by_pose[:, self.channels] = np.stack(fields.steps_of(goal_sets)).T
        self._reach: list[list[int]] | None = None
        self._kinds: dict[tuple[str, str, bool], tuple[int, ...]] = {}

    @property
    def reach(self) -> list[list[int]]:
        """Per state, the objects whose poses include it in ascending order (the lists
        EmtpParallelEnv builds)."""
        if self._reach is None:
            poses = self.world.poses
            states = np.fromiter(itertools.chain.from_iterable(poses), dtype=np.int64)
            objects = np.repeat(np.arange(len(poses)), [len(p) for p in poses])
            order = np.argsort(states, kind="stable")
            ks = objects[order].tolist()
            bounds = np.searchsorted(states[order], np.arange(self.world.n_states + 1)).tolist()
            self._reach = [ks[lo:hi] for lo, hi in itertools.pairwise(bounds)]
        return self._reach

    def kinds(self, receptacle: int, held: int) -> tuple[int, ...]:
        """Interaction kinds (1 PutObject, 2-4 Heat/Cool/Clean) object ``receptacle`` takes
        for the held object ``held`` (``EmtpParallelEnv._mask``'s rules)."""
        world = self.world
        key = (world.types[receptacle], world.types[held], world.receptacle[receptacle])
        found = self._kinds.get(key)
        if found is None:
            rtype, htype, is_receptacle = key
            out = []
            if is_receptacle and world.rules.accepts(rtype, htype):
                out.append(PUT - PICKUP)
            for code, name in PROCESSING.items():
                if world.rules.performs(name, rtype, htype):
                    out.append(code - PICKUP)
            found = self._kinds[key] = tuple(out)
        return found


class _MemoGoal:
    """A goal whose ``holds`` is remembered while the object facts it reads (parents,
    put steps, process flags) stay the same objects."""

    def __init__(self, goal: Goal):
        self.goal = goal
        self._facts: tuple | None = None
        self._holds = False

    def holds(self, world, state) -> bool:
        facts = (state.parent, state.put_step, state.flag_step, state.flag_source)
        last = self._facts
        if last is None or any(a is not b for a, b in zip(facts, last, strict=True)):
            self._facts = facts
            self._holds = self.goal.holds(world, state)
        return self._holds


class _ReplayEnv(SubgoalParallelEnv):
    """:class:`SubgoalParallelEnv` of one episode over shared :class:`WorldTables`, without
    observations (``_observe`` returns None) and without communication; sub-goal targets
    and their fields are looked up per grid."""

    def __init__(self, episode: EpisodeSpec, tables: WorldTables):  # no super().__init__
        self.render_mode = None
        if episode.goal is not None:
            episode = dataclasses.replace(episode, goal=_MemoGoal(episode.goal))
        self.episode = episode
        self.communication = False
        self.world = tables.world
        self.tables = tables
        self.n_objects = len(self.world.object_ids)
        self.n_actions = FIRST_INTERACTION + 5 * self.n_objects
        self.possible_agents = [f"agent_{i}" for i in range(episode.n_agents)]
        self.agents = []
        self._fields = tables.fields
        self.low_level_actions = []
        self.low_step_hook = None
        self.world_state = self.world.initial_state(episode.starts)
        self._facts: tuple | None = None
        self._moved: Mapping[int, int | None] = {}

    @property
    def _reach(self) -> list[list[int]]:
        return self.tables.reach

    def _observe(self, agent: int):
        return None

    def _moves_and_messages(self, actions, messages):
        """Each active agent's integer move (the replay gives exactly those)."""
        return {name: actions[name] for name in self.agents}, {}

    def _finish_step(self, outbox, done: bool, extra=None) -> None:
        """Success and the agents still acting (``EmtpParallelEnv._finish_step``'s rules:
        an agent ends when the goal holds, when it has stopped, or at ``max_steps``)."""
        if done and self.success_step is None:
            self.success_step = self.world_state.step
        truncated = self.world_state.step >= self.episode.max_steps
        agents = self.world_state.agents
        index = self.possible_agents.index
        self.agents = [
            n for n in self.agents if not (done or truncated or agents[index(n)].stopped)
        ]

    def _target_state(self, agent: int, index: int) -> int | None:
        """``SubgoalParallelEnv._target_state`` (the state a move sub-goal aims at, None
        off the grid), remembered per (pose, move) of the grid."""
        pose = self.world_state.agents[agent].pose
        memo = self.tables.fields.target_states
        key = (pose, index)
        found = memo.get(key, _UNSEEN)
        if found is _UNSEEN:
            dx, rest = divmod(index - 1, 36)
            dy, rotation = divmod(rest, 4)
            dx -= REACH
            dy -= REACH
            i, j, heading = self.world.decode(pose)
            h = heading // 90
            (fi, fj), (ri, rj) = _STEPS[h], _STEPS[(h + 1) % 4]
            cell = self.world._cell_of.get((i + dy * fi + dx * ri, j + dy * fj + dx * rj))
            found = memo[key] = None if cell is None else cell * 4 + (h + rotation) % 4
        return found

    def mask_bits(self, agent: int) -> np.ndarray:
        """``np.packbits`` of the learnable sub-goal mask of ``agent``
        (:func:`emtp_bench.learnable.env.typed_mask`), bit by bit."""
        out = bytearray(_MASK_START)
        state = self.world_state
        a = state.agents[agent]
        world = self.world
        tables = self.tables
        channel = tables.channel_list
        reach = (tables._reach or tables.reach)[a.pose]
        if (
            self._facts is None
            or state.parent is not self._facts[0]
            or (state.put_step is not self._facts[1])
        ):
            self._facts = (state.parent, state.put_step)
            self._moved = moved_anchors(state)
        moved = self._moved
        if moved:  # as EmtpParallelEnv._in_reach
            poses = world.poses
            reach = [k for k in reach if k not in moved]
            reach.extend(k for k, r in moved.items() if r is not None and a.pose in poses[r])
        held_by = state.held_by
        if a.held < 0:
            pickupable = world.pickupable
            for k in reach:
                if pickupable[k] and held_by[k] < 0:
                    bit = FIRST_INTERACTION + channel[k]
                    out[bit >> 3] |= 128 >> (bit & 7)
        else:
            for k in reach:
                if k == a.held or held_by[k] >= 0:
                    continue
                for kind in tables.kinds(k, a.held):
                    bit = FIRST_INTERACTION + kind * N_TYPES + channel[k]
                    out[bit >> 3] |= 128 >> (bit & 7)
        return np.frombuffer(out, dtype=np.uint8)


_MASK_START = np.packbits(np.arange(N_SUBGOAL) < FIRST_INTERACTION).tobytes()
_UNSEEN = object()
_STEPS = [tuple(int(v) for v in step) for step in HEADING_STEPS]


class _Distances:
    """Per sample, the path steps from an agent's pose to each object type (the
    reference's ``_distances``): the world's table, with the rows of types whose instances
    have moved searched again (one search for all of them)."""

    def __init__(self, tables: WorldTables):
        self.tables = tables
        self._key = None
        self._moved: list[tuple[int, np.ndarray | None]] = []

    def _refresh(self, state) -> None:
        key = self._key
        if key is not None and state.parent is key[0] and state.put_step is key[1]:
            return
        self._key = (state.parent, state.put_step)
        world = self.tables.world
        moved = moved_anchors(state)
        self._moved = []
        if not moved:
            return
        channels, goal_sets = [], []
        by_type = world.indices_of_type
        for otype in dict.fromkeys(world.types[k] for k in moved):
            ks = by_type[otype]
            poses = tuple(sorted(set().union(*(world.poses_now(state, k) for k in ks))))
            channels.append(TYPE_IDS[otype] - 1)
            goal_sets.append(poses)
        rows = self.tables.fields.steps_of([g for g in goal_sets if g])
        found = iter(rows)
        self._moved = [
            (c, next(found) if g else None) for c, g in zip(channels, goal_sets, strict=True)
        ]

    def at(self, state, pose: int, out: np.ndarray) -> np.ndarray:
        """Fill ``out`` (float32 ``(N_TYPES,)``) with the steps from ``pose``."""
        self._refresh(state)
        out[:] = self.tables.by_pose[pose]
        for channel, row in self._moved:
            out[channel] = -1.0 if row is None else row[pose]
        return out


class EpisodeRows:
    """One episode's samples: the large fields in arrays filled row by row (at most
    ``capacity`` rows), the others in lists made into arrays at the end."""

    LARGE = ("map_bits", "mask_bits", "distance", "seen")

    def __init__(self, capacity: int):
        self.n = 0
        self.large = {
            k: np.zeros((capacity, *FIELDS[k][1]), dtype=FIELDS[k][0]) for k in self.LARGE
        }
        self.rows: dict[str, list] = {k: [] for k in PER_SAMPLE if k not in self.LARGE}

    def __len__(self) -> int:
        return self.n

    def arrays(self, constants: dict) -> dict[str, np.ndarray]:
        n = self.n
        out = {}
        for key, (dtype, shape, _) in FIELDS.items():
            if key in self.large:
                out[key] = self.large[key][:n]
            elif key in self.rows:
                out[key] = np.asarray(self.rows[key], dtype=dtype).reshape(n, *shape)
            else:
                value = np.asarray(constants[key], dtype=dtype).reshape(shape)
                out[key] = np.broadcast_to(value, (n, *shape))
        return out


class SceneCache:
    """:class:`WorldTables` of the worlds in use (the last ``size``; episodes of a split
    come scene by scene) and the :class:`GridFields` of their grids."""

    def __init__(self, data: SplitData, size: int = 8):
        self.data = data
        self.size = size
        self._tables: OrderedDict[int, WorldTables] = OrderedDict()
        self._fields: OrderedDict[int, GridFields] = OrderedDict()

    def _grid_fields(self, grid) -> GridFields:
        found = self._fields.get(id(grid))
        if found is None or found.grid is not grid:
            found = self._fields[id(grid)] = GridFields(grid)
            while len(self._fields) > 2:
                self._fields.popitem(last=False)
        return found

    def tables(self, world: World) -> WorldTables:
        found = self._tables.get(id(world))
        if found is not None and found.world is world:
            self._tables.move_to_end(id(world))
            return found
        world_visibility(world, self.data.world(world.scene.scene_id))
        made = self._tables[id(world)] = WorldTables(world, self._grid_fields(world.grid))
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
    channel = tables.channel_list
    names = env.possible_agents
    results: list[str | None] = [None] * len(names)
    previous = [NO_SUBGOAL] * len(names)
    rows = EpisodeRows(len(wins) * len(names))
    add = {k: v.append for k, v in rows.rows.items()}
    large = rows.large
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
            r = rows.n
            maps.window_bits(state, a, large["seen"][r], large["map_bits"][r])
            large["mask_bits"][r] = env.mask_bits(a)
            distances.at(state, agent.pose, large["distance"][r])
            rows.n += 1
            add["held"](0 if agent.held < 0 else channel[agent.held] + 1)
            add["last_result"](0 if result is None else RESULT_CODES.index(result) + 1)
            add["subtask"](upcoming[w][a])
            add["prev_subgoal"](previous[a])
            add["subgoal"](move)
            add["dx"](dx)
            add["dy"](dy)
            add["rot"](rot)
            add["stop"](stop)
            add["window"](w)
            add["agent"](a)
            previous[a] = move
            if move < FIRST_INTERACTION:
                moves[name] = move
            else:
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
