"""The text view (emtp_bench.text): admissible commands are exactly what executes, bad
input never raises and costs one step, both modes run to the end and are deterministic,
and the scripted text agent plays as well as DTD-DTA through the same scorer."""

from __future__ import annotations

import copy
import json
import string
from pathlib import Path

import numpy as np
import pytest
import yaml
from tiny_build import tiny_build

from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.policy import SplitEpisodes, submission_text
from emtp_bench.scoring.score import score
from emtp_bench.text import TextEnv, parse
from emtp_bench.text.commands import ParseError
from emtp_bench.text.rollout import run_text_episode
from reference_agents.runner import run_split
from reference_agents.text_agent import ScriptedTextAgent
from reference_agents.text_runner import run_text_split

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return tiny_build(tmp_path_factory)[0] / "test_unseen"


@pytest.fixture(scope="module")
def episodes(tiny: Path) -> SplitEpisodes:
    return SplitEpisodes(tiny)


def _env(episodes: SplitEpisodes, episode_id: str, mode: str = "decentralized") -> TextEnv:
    ctx = episodes.context(episode_id)
    return TextEnv(ctx.spec, ctx.instruction, mode, world=ctx.world, seed=ctx.seed)


def _fork(env: TextEnv) -> TextEnv:
    """A copy of the environment sharing its static tables."""
    memo = {id(x): x for x in (env.world, env.views, env.fields, env.episode)}
    return copy.deepcopy(env, memo)


def test_parse_grammar() -> None:
    assert parse("Go to  Apple 1.").key == ("go", "apple 1", "", "")
    assert parse("put apple 1 on fridge 1").key == parse("put apple 1 in fridge 1").key
    assert parse("heat potato 2 with microwave 1").verb == "heat"
    assert parse("explore living room").room == "living room"
    assert parse("say I take the apple").message == "I take the apple"
    with pytest.raises(ParseError, match="did you mean 'explore'"):
        parse("explor kitchen")
    with pytest.raises(ParseError, match="a command is text"):
        parse(None)


def test_every_listed_command_executes_and_every_executed_was_listed(
    episodes: SplitEpisodes,
) -> None:
    checked = 0
    for episode_id in episodes.episode_ids[:4]:
        env = _env(episodes, episode_id)
        observations, _ = env.reset()
        policy = ScriptedTextAgent("decentralized")
        policy.reset(episodes.context(episode_id), env)
        decisions = 0
        while env.agents and decisions < 12:
            listed = {i: dict(env.admissible(i)) for i in env.acting()}
            for i, commands in listed.items():  # the observation lists exactly these
                line = f"Commands: {'; '.join([*commands.values(), 'say <message>'])}."
                assert line in observations[env.agent_names[i]].split("\n")
            if decisions % 4 == 0:  # every listed command of agent 0, each on a fork
                for text in listed.get(0, {}).values():
                    fork = _fork(env)
                    others = {n: "wait" for n in fork.agents if n != "agent_0"}
                    fork.step({"agent_0": text, **others})
                    assert not fork.results[0].startswith("not possible"), (text, fork.results)
                    checked += 1
            commands = policy.act({n: observations[n] for n in env.agents})
            observations, *_ = env.step(commands)
            for i, text in enumerate(env.executed[-1]):
                if text is None or text.startswith("say ") or text == "continue":
                    continue
                refused = env.results[i].startswith("not possible")
                assert refused or text in listed[i].values(), (text, sorted(listed[i].values()))
            decisions += 1
    assert checked > 50


def test_random_strings_never_raise_and_cost_one_step(episodes: SplitEpisodes) -> None:
    rng = np.random.default_rng(0)
    alphabet = list(string.printable) + ["\u00e9", "\u4e2d", "\x00"]
    words = ["go to", "pick up", "put", "in", "on", "with", "heat", "explore", "apple 1", "say"]
    env = _env(episodes, episodes.episode_ids[0])
    env.reset()
    tried = 0
    while tried < 1000:
        if not env.agents:
            env.reset()
        texts = {}
        for name in env.agents:
            if rng.random() < 0.5:
                n = int(rng.integers(0, 40))
                texts[name] = "".join(rng.choice(alphabet, size=n))
            else:
                texts[name] = " ".join(rng.choice(words, size=int(rng.integers(1, 5))))
            tried += 1
        before = env.state.step
        observations, *_ = env.step(texts)
        assert env.state.step >= before + 1
        assert all(isinstance(o, str) for o in observations.values())
    # non-strings too
    env.reset()
    before = env.state.step
    env.step({"agent_0": None, "agent_1": 17, "agent_2": ["go to"]})
    assert env.state.step == before + 1
    assert all(r.startswith("not possible") for r in env.results)


def test_a_refused_command_says_why(episodes: SplitEpisodes) -> None:
    env = _env(episodes, episodes.episode_ids[0])
    env.reset()
    observations, *_ = env.step(
        {"agent_0": "pick up unicorn 1", "agent_1": "continue", "agent_2": "flyy away"}
    )
    assert env.state.step == 1
    assert env.results[0] == "not possible: you know of no object called 'unicorn 1'"
    assert env.results[1] == "not possible: no command is in progress"
    assert "is not a command" in env.results[2]
    assert "not possible: you know of no object called 'unicorn 1'" in observations["agent_0"]


@pytest.mark.parametrize("mode", ["centralized", "decentralized"])
def test_rollouts_are_deterministic_and_score(tiny: Path, tmp_path: Path, mode: str) -> None:
    one = run_text_split(tiny, lambda: ScriptedTextAgent(mode), tmp_path / "a.jsonl")
    two = run_text_split(tiny, lambda: ScriptedTextAgent(mode), tmp_path / "b.jsonl", concurrency=2)
    assert one.out.read_bytes() == two.out.read_bytes()
    report = score(tiny, one.out)
    assert report.scores["overall"]["SR"] > 0.5


def test_observation_wording(episodes: SplitEpisodes) -> None:
    env = _env(episodes, episodes.episode_ids[0], "centralized")
    observations, _ = env.reset()
    text = observations["planner"]
    lines = text.split("\n")
    assert lines[0].startswith("Instruction: ")
    assert lines[1].startswith("Step 0 of ")
    assert lines[2].startswith("Rooms: ")
    assert lines[3].startswith("Known objects: ")
    assert lines[4].startswith("agent_0: in the ")
    assert "Commands: " in text and "; wait; stop." in text
    again, _ = _env(episodes, episodes.episode_ids[0], "centralized").reset()
    assert again["planner"] == text


def _default_split(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("text-default")
    body = yaml.safe_load((REPO / "recipes" / "default.yaml").read_text(encoding="utf-8"))
    build(load_recipe(REPO / "recipes" / "default.yaml"), out)
    return out / body["name"] / "test_unseen"


def test_scripted_text_agent_matches_dtd_dta_on_the_default_split(
    tmp_path_factory, tmp_path: Path
) -> None:
    split = _default_split(tmp_path_factory)
    reference = run_split(split, "dtd-dta", tmp_path / "dtd-dta.jsonl", progress=False)
    text = run_text_split(split, lambda: ScriptedTextAgent("centralized"), tmp_path / "t.jsonl")
    sr_reference = score(split, reference.out).scores["overall"]["SR"]
    sr_text = score(split, text.out).scores["overall"]["SR"]
    assert abs(sr_text - sr_reference) <= 0.05, (sr_text, sr_reference)


def test_submission_line_is_the_low_level_actions(episodes: SplitEpisodes) -> None:
    episode_id = episodes.episode_ids[0]
    line = run_text_episode(episodes.context(episode_id), ScriptedTextAgent("centralized"))
    body = json.loads(submission_text(line))
    assert body["episode_id"] == episode_id
    assert all(len(row) == 3 for row in body["actions"])


def test_docs_show_the_example_episode(tiny: Path) -> None:
    from text_doc import example_markdown

    page = (REPO / "docs" / "text.md").read_text(encoding="utf-8")
    assert example_markdown(tiny) in page


def test_the_python_example_of_the_docs_runs(tiny: Path) -> None:
    page = (REPO / "docs" / "text.md").read_text(encoding="utf-8")
    code = page.split("```python\n", 1)[1].split("```", 1)[0]
    code = code.replace('"out/default/test_unseen"', repr(str(tiny)))
    exec(compile(code, "docs/text.md", "exec"), {})
