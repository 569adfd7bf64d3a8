"""The LLM agent against a real HTTP server on 127.0.0.1 (an OpenAI-compatible stub whose
answers come from the scripted text agent): it solves episodes end to end, its transcripts
replay the submission byte for byte with the server stopped, retries back off, and an
unreachable server gives one clear error."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import pytest
from llm_stub import StubServer
from tiny_build import tiny_build

from emtp_bench.policy import SplitEpisodes
from emtp_bench.scoring.score import score
from reference_agents.llm import ChatClient, LLMAgent, LLMError, ReplayClient
from reference_agents.llm.transcripts import load_cache, request_hash
from reference_agents.text_agent import ScriptedTextAgent
from reference_agents.text_runner import run_text_split

N_EPISODES = 6


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return tiny_build(tmp_path_factory)[0] / "test_unseen"


@pytest.fixture(scope="module")
def some_ids(tiny: Path) -> list[str]:
    """Six episodes spread over the split (rooms and the house)."""
    return SplitEpisodes(tiny).episode_ids[::4][:N_EPISODES]


@pytest.fixture(scope="module")
def stub_inputs(tiny: Path):
    episodes = SplitEpisodes(tiny)
    rules = episodes.context(episodes.episode_ids[0]).world.rules
    return episodes.kb, rules


@pytest.mark.parametrize("mode", ["centralized", "decentralized"])
def test_llm_agent_solves_episodes_and_replays_offline(
    tiny: Path, tmp_path: Path, stub_inputs, some_ids: list[str], mode: str
) -> None:
    transcripts = tmp_path / "transcripts"
    with StubServer(*stub_inputs) as server:
        client = ChatClient(server.base_url, timeout_s=10, retries=1)
        live = run_text_split(
            tiny,
            lambda: LLMAgent(client, "stub-model", mode, max_tokens=64),
            tmp_path / "live.jsonl",
            concurrency=3,
            episode_ids=some_ids,
            transcripts=transcripts,
        )
        answered = server.requests
    assert answered == live.totals["calls"] > 0
    rows = [r for r in score(tiny, live.out).rows if r.episode_id in _ids(live.out)]
    assert sum(r.success for r in rows) >= 2
    assert live.totals["total_tokens"] > 0 and live.totals["latency_s"] > 0
    if mode == "centralized":  # the stub answers as the scripted agent would
        scripted = run_text_split(
            tiny, lambda: ScriptedTextAgent(mode), tmp_path / "s.jsonl", episode_ids=some_ids
        )
        assert scripted.out.read_bytes() == live.out.read_bytes()
    # the server is stopped: a live client now fails, the replay does not
    with pytest.raises(LLMError, match="cannot reach the model server"):
        ChatClient(server.base_url, timeout_s=2, retries=0).complete(
            {"model": "stub-model", "messages": [{"role": "user", "content": "x"}]}
        )
    replay = ReplayClient(load_cache(transcripts), str(transcripts))
    again = run_text_split(
        tiny,
        lambda: LLMAgent(replay, "stub-model", mode, max_tokens=64),
        tmp_path / "replayed.jsonl",
        episode_ids=some_ids,
    )
    assert again.out.read_bytes() == live.out.read_bytes()
    assert again.totals["replayed"] == again.totals["calls"] == live.totals["calls"]
    assert again.totals["total_tokens"] == live.totals["total_tokens"]


def _ids(path: Path) -> set[str]:
    return {json.loads(line)["episode_id"] for line in path.read_text().splitlines()}


def test_transcript_records(tiny: Path, tmp_path: Path, stub_inputs) -> None:
    with StubServer(*stub_inputs) as server:
        client = ChatClient(server.base_url, timeout_s=10, retries=0)
        run_text_split(
            tiny,
            lambda: LLMAgent(client, "stub-model", "centralized"),
            tmp_path / "out.jsonl",
            limit=1,
            transcripts=tmp_path / "t",
        )
    files = sorted((tmp_path / "t").glob("*.jsonl"))
    assert len(files) == 1 and "/" not in files[0].name
    records = [json.loads(line) for line in files[0].read_text().splitlines()]
    first = records[0]
    assert set(first) == {
        "episode_id", "call", "agent", "step", "request_hash", "request", "response",
        "latency_s", "attempts", "replayed",
    }  # fmt: skip
    assert first["request_hash"] == request_hash(first["request"])
    assert first["request"]["messages"][0]["role"] == "system"
    assert first["request"]["messages"][-1]["content"].startswith("Instruction: ")
    assert [r["call"] for r in records] == list(range(len(records)))
    assert first["response"]["content"].startswith("agent_0: ")


def test_retries_back_off_then_succeed(stub_inputs) -> None:
    with StubServer(*stub_inputs, fail_first=2) as server:
        client = ChatClient(server.base_url, timeout_s=10, retries=2)
        body = {
            "model": "m",
            "messages": [{"role": "user", "content": "Instruction: Heat the apple.\nStep 0"}],
        }
        response = client.complete(body)
    assert response.attempts == 3
    with StubServer(*stub_inputs, fail_first=5) as server:
        client = ChatClient(server.base_url, timeout_s=10, retries=1)
        with pytest.raises(LLMError, match="after 2 attempts"):
            client.complete(body)


def test_unreachable_server_is_one_clear_error() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    client = ChatClient(f"http://127.0.0.1:{port}/v1", timeout_s=2, retries=0)
    with pytest.raises(LLMError) as info:
        client.complete({"model": "m", "messages": [{"role": "user", "content": "hi"}]})
    text = str(info.value)
    assert text.startswith(f"cannot reach the model server at http://127.0.0.1:{port}/v1")
    assert "is it running?" in text


def test_replay_miss_names_the_request(tmp_path: Path) -> None:
    (tmp_path / "a.jsonl").write_text(
        json.dumps({"request_hash": "0" * 64, "response": {"content": "wait"}}) + "\n"
    )
    replay = ReplayClient(load_cache(tmp_path), str(tmp_path))
    with pytest.raises(LLMError, match="no recorded response for request"):
        replay.complete({"model": "m", "messages": []})
    (tmp_path / "b.jsonl").write_text("not json\n")
    with pytest.raises(Exception, match="b.jsonl: line 1: expected a transcript record"):
        load_cache(tmp_path)


def test_cli_runs_the_llm_agent_and_replays_it(tiny: Path, tmp_path: Path, stub_inputs) -> None:
    from click.testing import CliRunner

    from reference_agents.cli import cli

    common = ["run", "--agent", "llm", "--split", str(tiny), "--model", "stub-model", "--quiet"]
    common += ["--limit", "3"]
    with StubServer(*stub_inputs) as server:
        live = CliRunner().invoke(
            cli, [*common, "--out", str(tmp_path / "a.jsonl"), "--base-url", server.base_url]
        )
    assert live.exit_code == 0, live.output
    assert "llm-centralized: 3 episodes" in live.output
    assert "model calls " in live.output and " tokens " in live.output
    transcripts = tmp_path / "a.jsonl.transcripts"
    assert len(list(transcripts.glob("*.jsonl"))) == 3
    again = CliRunner().invoke(
        cli, [*common, "--out", str(tmp_path / "b.jsonl"), "--replay", str(transcripts)]
    )
    assert again.exit_code == 0, again.output
    assert (tmp_path / "a.jsonl").read_bytes() == (tmp_path / "b.jsonl").read_bytes()
    down = CliRunner().invoke(
        cli,
        [*common, "--out", str(tmp_path / "c.jsonl"), "--base-url", server.base_url]
        + ["--retries", "0", "--timeout", "2"],
    )
    assert down.exit_code != 0
    assert "cannot reach the model server at" in down.output
    assert "Traceback" not in down.output
    scripted = CliRunner().invoke(
        cli,
        ["run", "--agent", "text-scripted", "--split", str(tiny), "--out", str(tmp_path / "s")]
        + ["--limit", "3", "--model", "x"],
    )
    assert scripted.exit_code == 2 and "--model: only with --agent llm" in scripted.output
