"""The shipped conformance checks run on every bundled configuration."""

from __future__ import annotations

import json

import pytest
from split_fixture import OPTIMAL, build_split
from tiny_build import tiny_build

from emtp_bench import make_env
from emtp_bench.policy import SplitEpisodes, run_episode
from emtp_bench.scoring.split import SplitData
from emtp_bench.testing import AgentCheckError, check_agent, check_env, check_submission


def test_check_env_passes_on_the_corridor(tmp_path):
    split = SplitData(build_split(tmp_path / "data"))
    for communication in (True, False):
        check_env(make_env(split.spec("heat-bread"), communication=communication), num_cycles=60)


def test_check_env_passes_on_rooms_and_houses_of_a_build(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)
    split = SplitData(dataset / "test_unseen")
    settings = {}
    for episode_id, info in sorted(split.episodes.items()):
        settings.setdefault(info.setting, episode_id)
    assert set(settings) == {"easy", "hard"}
    for episode_id in settings.values():
        info = split.episodes[episode_id]
        check_env(make_env(split.spec(episode_id), world=split.world_of(info)), num_cycles=40)


def test_check_submission_lists_problems(tmp_path):
    split = build_split(tmp_path / "data")
    good = tmp_path / "good.jsonl"
    good.write_text(
        json.dumps({"episode_id": "heat-bread", "actions": [[a] for a in OPTIMAL]}) + "\n"
    )
    assert check_submission(split, good) == []
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"episode_id": "heat-bread", "actions": [["Jump"]]}\n')
    problems = check_submission(split, bad)
    assert len(problems) == 1 and "unknown action 'Jump'" in problems[0]


@pytest.mark.parametrize("key", ["pose", "visible", "action_mask"])
def test_observation_keys_present(tmp_path, key):
    split = SplitData(build_split(tmp_path / "data"))
    env = make_env(split.spec("heat-bread"))
    obs, _ = env.reset()
    assert key in obs["agent_0"]


class StopAtOnce:
    """The shortest valid policy: every agent stops on its first step."""

    name = "stop"
    communication = False

    def reset(self, context, env):
        self.stop = env.encode_action(env.decode_action(4))

    def act(self, observations):
        return {n: self.stop for n in observations}, {}


class Broken(StopAtOnce):
    def __init__(self, flaw: str):
        self.flaw = flaw

    def act(self, observations):
        actions, _ = super().act(observations)
        first = sorted(observations)[0]
        if self.flaw == "raises":
            raise RuntimeError("lost track of the map")
        if self.flaw == "missing":
            del actions[first]
        if self.flaw == "stranger":
            actions["agent_9"] = 0
        if self.flaw == "bool":
            actions[first] = True
        if self.flaw == "silent-channel":
            return actions, {first: "{}"}
        if self.flaw == "actions-only":
            return actions
        if self.flaw == "steps-itself":
            self.env.step(actions)
        return actions, {}

    def reset(self, context, env):
        super().reset(context, env)
        self.env = env

    def diagnostics(self):
        if self.flaw == "bad-diagnostics":
            return {"actions": []}
        return {}


class Unnamed(StopAtOnce):
    name = None


def test_check_agent_passes_a_valid_policy_and_returns_its_lines(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)
    result = check_agent(StopAtOnce, dataset / "test_unseen", n_episodes=2)
    assert len(result.episodes) == 2 and result.steps == [1, 1]
    episodes = SplitEpisodes(dataset / "test_unseen")
    line = run_episode(episodes.context(result.episodes[0]), StopAtOnce())
    assert json.loads(result.lines[0]) == line


@pytest.mark.parametrize(
    "flaw, expected",
    [
        ("raises", "the agent raised RuntimeError: lost track of the map"),
        ("missing", "no action for active agent agent_0"),
        ("stranger", "action for agent_9, which is not acting"),
        ("bool", "action True of agent_0 is outside the action space"),
        ("silent-channel", "agent_0 sent a message without communication"),
        ("actions-only", "act() must return (actions, messages)"),
        ("steps-itself", "the policy stepped or reset the environment itself"),
        ("bad-diagnostics", "diagnostics() may not set ['actions']"),
    ],
)
def test_check_agent_names_each_flaw(tmp_path_factory, flaw, expected):
    dataset, _ = tiny_build(tmp_path_factory)
    with pytest.raises(AgentCheckError) as info:
        check_agent(lambda: Broken(flaw), dataset / "test_unseen", n_episodes=1)
    assert any(expected in p for p in info.value.problems), info.value.problems


def test_check_agent_rejects_unknown_episode_ids(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)
    with pytest.raises(AgentCheckError, match="unknown episode id 'nope'"):
        check_agent(StopAtOnce, dataset / "test_unseen", episode_ids=["nope"])


def test_check_agent_names_a_policy_without_its_attributes(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)
    with pytest.raises(AgentCheckError, match="has no string attribute 'name'"):
        check_agent(Unnamed, dataset / "test_unseen", n_episodes=1)


def test_check_agent_refuses_to_check_nothing(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)
    with pytest.raises(AgentCheckError, match="n_episodes must be at least 1"):
        check_agent(StopAtOnce, dataset / "test_unseen", n_episodes=0)
    with pytest.raises(AgentCheckError, match="episode_ids is empty"):
        check_agent(StopAtOnce, dataset / "test_unseen", episode_ids=[])


def test_check_agent_names_bad_messages(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)

    class Talker(StopAtOnce):
        communication = True

        def act(self, observations):
            actions, _ = super().act(observations)
            first = sorted(observations)[0]
            return actions, {first: '{"a": NaN}', "agent_7": "{}", "agent_1": "{\u0007}"}

    with pytest.raises(AgentCheckError) as info:
        check_agent(Talker, dataset / "test_unseen", n_episodes=1)
    text = "\n".join(info.value.problems)
    assert "message of agent_0 is not JSON" in text
    assert "message from agent_7, which is not acting" in text
