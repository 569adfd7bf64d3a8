"""Episodes of a tiny build against docs/rules.md, "Episodes and expert demonstrations".

Every episode of every split of ``recipes/tiny.yaml`` is checked: start placement, no goal
at step 0, ``max_steps``, and the demonstration replaying to success in exactly ``L``.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_scenes import make_scene, obj, rect
from tiny_build import SPLITS, tiny_build

import emtp_bench
from emtp_bench.episodes.chains import build_chains
from emtp_bench.episodes.placement import LEVELS, _spread, _spread_reference, placer
from emtp_bench.episodes.routes import Routes
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.actions import STOP, parse_action
from emtp_bench.sim.episode import replay
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.world import World
from emtp_bench.tasks.sampler import spec_of_row
from emtp_bench.tasks.spec import TaskSpec

GRID = 0.25


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root, _report = tiny_build(tmp_path_factory)
    return root


@pytest.fixture(scope="module")
def splits(dataset):
    """Per split: (SplitData, episodes by id, tasks by id, demonstrations by episode id)."""
    out = {}
    for split in SPLITS:
        data = SplitData(dataset / split)
        episodes = emtp_bench.load(dataset, split, "episodes")
        tasks = emtp_bench.load(dataset, split, "tasks")
        demos = emtp_bench.load(dataset, split, "demonstrations")
        out[split] = (
            data,
            {r["episode_id"]: r for r in episodes.to_dict("records")},
            {r["task_id"]: r for r in tasks.to_dict("records")},
            {r["episode_id"]: r for r in demos.to_dict("records")},
        )
    return out


def all_episodes(splits):
    for split, (data, episodes, tasks, demos) in splits.items():
        for episode_id, row in sorted(episodes.items()):
            info = data.episodes[episode_id]
            yield split, data.world_of(info), info, row, tasks[row["task_id"]], demos[episode_id]


def test_every_split_has_easy_and_hard_episodes(splits):
    for split, (_data, episodes, _tasks, demos) in splits.items():
        settings = {r["setting"] for r in episodes.values()}
        assert settings == {"easy", "hard"}, split
        assert set(episodes) == set(demos)
        for row in episodes.values():
            assert row["split"] == split
            assert row["n_agents"] == 3 and len(row["starts"]) == 3


def test_start_poses_on_navigable_cells_with_the_four_headings(splits):
    for _split, world, info, _row, _task, _demo in all_episodes(splits):
        navigable = {(int(i), int(j)) for i, j in world.scene.cells}
        assert len({(i, j) for i, j, _h in info.starts}) == len(info.starts)
        for i, j, heading in info.starts:
            assert (i, j) in navigable, info.episode_id
            assert heading in (0, 90, 180, 270), info.episode_id


def test_agents_start_apart_by_their_placement_level(splits):
    """More than 1 m apart at level 0; more than the level's agent gap (>= 0.5 m) else."""
    strict = 0
    for _split, _world, info, row, _task, _demo in all_episodes(splits):
        agent_gap, _target_gap = LEVELS[row["placement_level"]]
        strict += row["placement_level"] == 0
        for (i1, j1, _), (i2, j2, _) in itertools.combinations(info.starts, 2):
            assert np.hypot((i1 - i2) * GRID, (j1 - j2) * GRID) > agent_gap, info.episode_id
    assert strict > 50


def target_types(task) -> set[str]:
    """The objects, every accepted receptacle type and the explicit put receptacle."""
    types = set(task["objects"]) | set(task["accepted_receptacles"]) | {task["receptacle"]}
    if task["put_receptacle"]:
        types.add(task["put_receptacle"])
    return types


def test_agents_start_away_from_every_target_instance(splits):
    """More than 1 m from every instance of a target type at level 0, more than the
    level's target gap (>= 0.5 m) at a relaxed level."""
    checked = 0
    for _split, world, info, row, task, _demo in all_episodes(splits):
        _agent_gap, target_gap = LEVELS[row["placement_level"]]
        targets = [o for o in world.scene.objects if o.type in target_types(task)]
        assert targets
        for i, j, _h in info.starts:
            for o in targets:
                gap = np.hypot(i * GRID - o.x, j * GRID - o.z)
                assert gap > target_gap, (info.episode_id, (i, j), o.object_id, gap)
                checked += 1
    assert checked > 100


def test_placement_relaxes_targets_first_down_to_half_a_metre():
    assert LEVELS[0] == (1.0, 1.0)
    assert LEVELS[-1] == (0.5, 0.5)
    agent_gaps = [a for a, _t in LEVELS]
    target_gaps = [t for _a, t in LEVELS]
    assert agent_gaps == sorted(agent_gaps, reverse=True)
    assert target_gaps == sorted(target_gaps, reverse=True)
    first_agent_step = next(k for k, a in enumerate(agent_gaps) if a < 1.0)
    assert target_gaps[first_agent_step - 1] == min(target_gaps)  # targets relaxed first


def test_a_small_room_is_placed_at_a_relaxed_level():
    """A 5 x 5 room (25 cells) with a target in the middle: no cell is more than 1 m from
    it with three agents more than 1 m apart, so placement goes down the levels."""
    scene = make_scene(
        "small",
        rect(0, 4, 0, 4),
        rect(-1, 5, -1, 5),
        [obj("GarbageCan", 0.5, 0.5, receptacle=True), obj("CD", 0.5, 0.75, pickupable=True)],
    )
    rules = Rules(frozenset({("GarbageCan", "CD")}))
    world = World(scene, rules)
    spec = TaskSpec("I", "throw", ("CD",), "GarbageCan")
    routes = Routes(world, build_chains(world, spec))
    place = placer(world, spec, [routes.single(0)], hard=False)
    placement = place(3, np.random.default_rng(0))
    assert placement is not None and placement.level > 0
    agent_gap, target_gap = LEVELS[placement.level]
    centres = [np.array(world.grid.cells[s >> 2]) * GRID for s in placement.starts]
    for a, b in itertools.combinations(centres, 2):
        assert np.hypot(*(a - b)) > agent_gap
    for c in centres:
        for o in scene.objects:
            assert np.hypot(c[0] - o.x, c[1] - o.z) > target_gap
    again = placer(world, spec, [routes.single(0)], hard=False)
    assert again(3, np.random.default_rng(0)) == placement  # seeded


def test_hard_agents_start_outside_rooms_holding_target_objects(splits):
    hard = 0
    for _split, world, info, row, task, _demo in all_episodes(splits):
        scene = world.scene
        assert (row["setting"] == "hard") == (scene.kind == "house")
        if row["setting"] != "hard":
            continue
        hard += 1
        rooms = {o.room for o in scene.objects if o.type in task["objects"]}
        assert rooms
        for i, j, _h in info.starts:
            assert scene.room_of_cell(i, j) not in rooms, (info.episode_id, (i, j))
    assert hard > 0


def test_no_goal_holds_at_step_zero(splits):
    for _split, world, info, _row, _task, _demo in all_episodes(splits):
        state = world.initial_state(info.starts)
        assert not info.goal.holds(world, state), info.episode_id


def test_goal_matches_the_task(splits):
    for _split, _world, info, row, task, _demo in all_episodes(splits):
        spec = spec_of_row(task)
        assert info.goal == spec.goal(), info.episode_id
        assert set(task["answers"]) <= set(task["accepted_receptacles"]), info.episode_id
        assert row["task_type"] == task["task_type"] and row["mask_level"] == task["mask_level"]
        assert sorted(row["removed_objects"]) == sorted(task["removed_objects"])


def test_max_steps_is_max_100_and_3_l(splits):
    for _split, _world, info, row, _task, _demo in all_episodes(splits):
        assert row["max_steps"] == max(100, 3 * row["expert_steps"]), info.episode_id
        assert 0 < row["expert_lower_bound"] <= row["expert_steps"]


def test_demonstrations_replay_to_success_in_exactly_l(splits):
    episodes = 0
    for _split, world, info, row, _task, demo in all_episodes(splits):
        steps = demo["actions"]
        assert len(steps) == row["expert_steps"], info.episode_id
        joint = [
            tuple(None if a is None else parse_action(a, world.object_index) for a in step)
            for step in steps
        ]
        result = replay(world, info.starts, joint, info.goal, info.max_steps, info.lenient_goal)
        assert result.success and result.reason == "success", info.episode_id
        assert result.success_step == row["expert_steps"], info.episode_id
        assert result.failed_actions == 0, info.episode_id  # collision-free
        assert result.lenient_success
        assert sum(result.actions_per_agent) == row["expert_actions"], info.episode_id
        # padding: an agent's actions, then at most one Stop, then nulls to the end
        for agent in range(info.n_agents):
            column = [step[agent] for step in joint]
            stops = [t for t, a in enumerate(column) if a is not None and a.code == STOP]
            assert len(stops) <= 1, info.episode_id
            end = stops[0] + 1 if stops else len(column)
            assert all(a is not None for a in column[:end]), info.episode_id
            assert all(a is None for a in column[end:]), info.episode_id
        episodes += 1
    assert episodes > 50


def test_allocation_gives_every_subtask_to_an_agent(splits):
    for _split, _world, info, _row, task, demo in all_episodes(splits):
        allocation = [list(a) for a in demo["allocation"]]
        assert len(allocation) == info.n_agents
        given = [s for per_agent in allocation for s in per_agent]
        expected = [f"{s['verb']} {s['object']} {s['receptacle']}" for s in task["subtasks"]]
        assert sorted(given) == sorted(expected), info.episode_id
        # an agent with sub-tasks acts; an agent without any only stops
        for agent, subtasks in enumerate(allocation):
            acted = any(
                step[agent] is not None and step[agent].split(" ")[0] not in ("Wait", "Stop")
                for step in demo["actions"]
            )
            assert acted == bool(subtasks), (info.episode_id, agent)


def test_episode_ids_are_unique_across_splits(dataset, splits):
    ids = [e for _data, episodes, _t, _d in splits.values() for e in episodes]
    assert len(ids) == len(set(ids))
    assignment = json.loads((dataset / "splits.json").read_text())
    for split, (_data, episodes, _t, _d) in splits.items():
        assert {assignment[r["scene_id"]] for r in episodes.values()} == {split}


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 14), st.integers(0, 14)), min_size=1, max_size=40, unique=True
    ),
    st.integers(1, 5),
    st.sampled_from(sorted({g for level in LEVELS for g in level})),
    st.integers(0, 2**32),
)
def test_spread_matches_its_reference(cells, n, gap, seed):
    centres = np.array(cells, dtype=np.float64) * GRID
    order = np.random.default_rng(seed).permutation(len(cells))
    assert _spread(centres, order, n, gap) == _spread_reference(centres, order, n, gap)
