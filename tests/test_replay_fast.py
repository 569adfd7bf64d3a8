"""The replay's integer fast path (:func:`emtp_bench.sim.episode.replay`) equals the plain
fold over the transition (:func:`replay_reference`) on every episode of the default
build: its expert demonstrations, a random navigation submission up to each episode's
step limit, and the demonstrations perturbed (random moves, turns and waits swapped in,
interactions with other objects, early stops), so collisions, failed interactions and
stopped agents all occur."""

from __future__ import annotations

import re

import numpy as np
import pytest
from tiny_build import SPLITS, recipe_build

from emtp_bench.io.parquet import read_table
from emtp_bench.records.episode import DemonstrationRow
from emtp_bench.scoring.split import SplitData
from emtp_bench.scoring.submission import parse_actions
from emtp_bench.sim.actions import INTERACTIONS, STOP, WAIT, Action, MalformedActionError
from emtp_bench.sim.episode import replay, replay_reference


def _perturbed(joint_actions, n_objects: int, rng) -> list[tuple[Action | None, ...]]:
    out = []
    stopped = [False] * len(joint_actions[0]) if joint_actions else []
    for joint in joint_actions:
        row: list[Action | None] = []
        for agent, action in enumerate(joint):
            if stopped[agent]:
                row.append(None)
                continue
            if action is None:  # the demonstration's agent stopped earlier
                action = Action(WAIT)
            draw = rng.random()
            if draw < 0.15:
                action = Action(int(rng.integers(0, 4)))
            elif draw < 0.18 and n_objects:
                code = int(rng.choice(sorted(INTERACTIONS)))
                action = Action(code, int(rng.integers(0, n_objects)))
            elif draw < 0.19:
                action = Action(STOP)
            if action.code == STOP:
                stopped[agent] = True
            row.append(action)
        out.append(tuple(row))
    return out


def _same(world, info, joint_actions) -> None:
    args = (world, info.starts, joint_actions, info.goal, info.max_steps, info.lenient_goal)
    try:
        expected = replay_reference(*args)
    except MalformedActionError as exc:
        with pytest.raises(MalformedActionError, match=re.escape(str(exc))):
            replay(*args)
        return
    assert replay(*args) == expected, info.episode_id


@pytest.fixture(scope="module")
def default_build(tmp_path_factory):
    return recipe_build(tmp_path_factory, "default")[0]


@pytest.mark.parametrize("split_name", SPLITS)
def test_fast_replay_equals_the_transition_fold_on_every_default_episode(default_build, split_name):
    split = SplitData(default_build / split_name)
    demos = read_table(default_build / split_name / "demonstrations.parquet", DemonstrationRow)
    actions = dict(zip(demos["episode_id"].to_pylist(), demos["actions"].to_pylist(), strict=True))
    rng = np.random.default_rng(0)
    outcomes = set()
    for episode_id in sorted(split.episodes):
        info = split.episodes[episode_id]
        world = split.world_of(info)
        expert, problems = parse_actions(
            {"actions": actions[episode_id]}, world, info.n_agents, info.submission_max_steps
        )
        assert problems == []
        _same(world, info, expert)
        codes = rng.integers(0, 4, size=(info.max_steps, info.n_agents)).tolist()
        _same(world, info, [tuple(Action(c) for c in row) for row in codes])
        perturbed = _perturbed(expert, len(world.object_ids), rng)
        _same(world, info, perturbed)
        args = (world, info.starts, perturbed, info.goal, info.max_steps, info.lenient_goal)
        result = replay_reference(*args)
        outcomes.add((result.reason, result.failed_actions > 0))
    # the perturbed plans exercise success, stops and failed actions
    assert {reason for reason, _ in outcomes} >= {"success", "actions_exhausted"}
    assert True in {failed for _, failed in outcomes}


def test_malformed_steps_raise_the_same_errors(default_build):
    split = SplitData(default_build / "test_unseen")
    info = split.episodes[sorted(split.episodes)[0]]
    world = split.world_of(info)
    n = info.n_agents
    cases = [
        [(Action(0),) * (n + 1)],
        [(Action(STOP),) + (Action(WAIT),) * (n - 1), (Action(WAIT),) * n],
        [(None,) * n],
        [(Action(11),) * n],
        [(Action(-1),) * n],
    ]
    for joint_actions in cases:
        _same(world, info, joint_actions)
