"""The learnable interface: fixed spaces across scenes, PettingZoo conformance, typed
interactions that replay the expert, and the split factory."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test
from tiny_build import SPLITS, tiny_build

import emtp_bench
from emtp_bench.errors import EmtpError
from emtp_bench.learnable import SplitParallelEnv, make_learnable_env
from emtp_bench.learnable.semantic_map import AGENT, EXPLORED, N_CHANNELS, RADIUS, WINDOW
from emtp_bench.learnable.spaces import N_LOW, N_NAV, N_SUBGOAL
from emtp_bench.learnable.vocab import N_TYPES, TYPE_IDS
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.actions import PICKUP, parse_action


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


def test_spaces_are_identical_across_every_scene_of_a_build(dataset):
    reference = None
    scenes = set()
    for split in SPLITS:
        data = SplitData(dataset / split)
        for episode_id, info in sorted(data.episodes.items()):
            if info.scene_id in scenes:
                continue
            scenes.add(info.scene_id)
            for kind in ("low", "subgoal"):
                env = make_learnable_env(data, episode_id, action_space=kind)
                observations, _ = env.reset(seed=0)
                spaces = (env.observation_space("agent_0"), env.action_space("agent_0"))
                if reference is None:
                    reference = {}
                reference.setdefault(kind, spaces)
                assert spaces == reference[kind], (episode_id, kind)
                for obs in observations.values():
                    assert spaces[0].contains(obs)
    assert len(scenes) >= 6  # rooms and houses of every split
    low_obs, low_act = reference["low"]
    assert low_obs["map"].shape == (N_CHANNELS, WINDOW, WINDOW)
    assert low_act["action"].n == N_LOW and reference["subgoal"][1]["action"].n == N_SUBGOAL


def test_the_map_starts_with_the_agent_at_the_centre_and_its_view_explored(dataset):
    env = emtp_bench.make_env(
        sorted(SplitData(dataset / "train").episodes)[0],
        split=dataset / "train",
        interface="learnable",
    )
    observations, _ = env.reset()
    for obs in observations.values():
        grid = obs["map"]
        assert grid[AGENT, RADIUS, RADIUS] == 1
        assert grid[EXPLORED].sum() > 10
        assert grid[EXPLORED, WINDOW - 1].sum() == 0  # nothing behind the agent's back row


@pytest.mark.parametrize("kind", ["low", "subgoal"])
def test_parallel_api_test_passes(dataset, kind):
    data = SplitData(dataset / "train")
    episode_id = sorted(data.episodes)[0]
    parallel_api_test(make_learnable_env(data, episode_id, action_space=kind), num_cycles=200)
    parallel_api_test(make_learnable_env(data, episode_id, communication=False), num_cycles=50)


def test_parallel_api_test_passes_on_the_split_factory(dataset):
    env = SplitParallelEnv(dataset / "train", action_space="subgoal", order="random")
    parallel_api_test(env, num_cycles=100)


def _typed(env, agent: int, text: str | None) -> int:
    """The learnable low-level move replaying one expert action string."""
    action = parse_action(text, env.world.object_index)
    if action.target < 0:
        return action.code
    channel = TYPE_IDS[env.world.types[action.target]] - 1
    return N_NAV + (action.code - PICKUP) * N_TYPES + channel


def test_typed_low_level_moves_replay_every_expert_demonstration(dataset):
    for split in ("train", "valid_unseen"):
        data = SplitData(dataset / split)
        demos = emtp_bench.load(dataset, split, "demonstrations")
        for row in demos.itertuples():
            env = make_learnable_env(data, row.episode_id, communication=False)
            observations, _ = env.reset()
            for joint in row.actions:
                actions = {
                    name: _typed(env, n, joint[n])
                    for n, name in enumerate(env.possible_agents)
                    if name in env.agents
                }
                for name, move in actions.items():
                    if move >= N_NAV:  # the expert's interactions succeed: the mask says so
                        assert observations[name]["action_mask"][move] == 1
                observations, *_ = env.step(actions)
            assert env.success_step == data.episodes[row.episode_id].expert_steps


def test_messages_are_vectors_delivered_to_teammates_at_the_next_step(dataset):
    data = SplitData(dataset / "train")
    env = make_learnable_env(data, sorted(data.episodes)[0])
    env.reset()
    actions = {name: {"action": 3} for name in env.agents}
    actions["agent_0"] = {"action": 3, "message": np.full(16, 2.0, dtype=np.float32)}
    observations, *_ = env.step(actions)
    assert observations["agent_1"]["teammates"].tolist() == [1, 1, 0]
    assert np.all(observations["agent_1"]["messages"][0] == 1.0)  # clipped to [-1, 1]
    assert np.all(observations["agent_1"]["messages"][1] == 0.0)
    assert np.all(observations["agent_0"]["messages"] == 0.0)
    with pytest.raises(EmtpError, match="16 finite floats"):
        env.step({name: {"action": 3, "message": [0.0]} for name in env.agents})


def test_an_absent_type_waits_with_out_of_reach(dataset):
    data = SplitData(dataset / "train")
    env = make_learnable_env(data, sorted(data.episodes)[0], communication=False)
    env.reset()
    absent = next(t for t in TYPE_IDS if t not in env.world.indices_of_type)
    move = N_NAV + TYPE_IDS[absent] - 1  # PickupObject of a type the scene lacks
    before = env.world_state.agents[0].pose
    _, _, _, _, infos = env.step({name: move if name == "agent_0" else 3 for name in env.agents})
    assert infos["agent_0"]["result"] == "out_of_reach"
    assert env.world_state.agents[0].pose == before


def test_the_factory_draws_in_order_or_by_seed(dataset):
    env = SplitParallelEnv(dataset / "train", communication=False)
    ids = [env.reset()[1]["agent_0"]["episode_id"] for _ in range(len(env.episode_ids) + 1)]
    assert ids == [*env.episode_ids, env.episode_ids[0]]
    drawn = []
    for _ in range(2):
        seeded = SplitParallelEnv(dataset / "train", order="random", setting="easy")
        drawn.append([seeded.reset(seed=s)[1]["agent_0"]["episode_id"] for s in (1, 2, 3)])
    assert drawn[0] == drawn[1]
    assert all(seeded.data.episodes[e].setting == "easy" for e in drawn[0])
    chosen = env.reset(options={"episode_id": ids[2]})[1]["agent_0"]["episode_id"]
    assert chosen == ids[2]


def test_make_env_selects_the_interface_and_rejects_what_it_cannot_serve(dataset):
    data = SplitData(dataset / "train")
    episode_id = sorted(data.episodes)[0]
    with pytest.raises(EmtpError, match="interface must be 'ids' or 'learnable'"):
        emtp_bench.make_env(episode_id, split=dataset / "train", interface="pixels")
    with pytest.raises(EmtpError, match="needs an episode of a split"):
        emtp_bench.make_env(data.spec(episode_id), interface="learnable")
    ids_env = emtp_bench.make_env(episode_id, split=dataset / "train")
    assert "visible" in ids_env.observation_space("agent_0").spaces  # the default is unchanged
