"""Speed of the text interface: observations per second, decision steps per second, and
the overhead of one LLM call excluding the model.

Usage: python benchmarks/text.py --split out/default/test_unseen [--episodes 60] [--calls 300]

* text observations: the scripted text agent (decentralized) plays ``--episodes`` episodes
  (the first by id, after a warm-up episode); the environment's rendering of every agent
  observation it returns is timed alone, in CPU seconds (the machine may be shared). Goal:
  at least 20,000 agent observations per second;
* decision steps: text env steps per CPU second with the scripted agent's commands (the
  agent's own time excluded; rendering included), and the low-level steps they expand into;
* LLM call overhead: ``--calls`` calls of the LLM agent's path (prompt, request hash,
  ``openai`` client, HTTP to a server on 127.0.0.1 that answers at once with ``wait``,
  response parsing, transcript record), and the same path served from the replay cache.

Prints wall time, CPU seconds and peak memory.
"""

from __future__ import annotations

import argparse
import json
import resource
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from emtp_bench.policy import SplitEpisodes
from emtp_bench.text import TextEnv
from reference_agents.llm import ChatClient, LLMAgent, ReplayClient
from reference_agents.llm.transcripts import load_cache, write_transcript
from reference_agents.text_agent import ScriptedTextAgent


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def observation_rates(episodes: SplitEpisodes, ids: list[str]) -> dict[str, float]:
    totals = {"observations": 0, "render_s": 0.0, "decisions": 0, "low": 0, "step_s": 0.0}
    for episode_id in ids:
        ctx = episodes.context(episode_id)
        env = TextEnv(ctx.spec, ctx.instruction, "decentralized", world=ctx.world, seed=ctx.seed)
        plain = env._observations

        def timed(names=None, plain=plain):
            start = time.process_time()
            out = plain(names)
            totals["render_s"] += time.process_time() - start
            totals["observations"] += len(out)
            return out

        env._observations = timed
        observations, _ = env.reset()
        policy = ScriptedTextAgent("decentralized")
        policy.reset(ctx, env)
        while env.agents:
            commands = policy.act({n: observations[n] for n in env.agents})
            before = env.state.step
            start = time.process_time()
            observations, *_ = env.step(commands)
            totals["step_s"] += time.process_time() - start
            totals["decisions"] += 1
            totals["low"] += env.state.step - before
    step_s = totals["step_s"]
    return {
        "observations": totals["observations"],
        "observations_per_s": totals["observations"] / totals["render_s"],
        "decisions_per_s": totals["decisions"] / step_s,
        "low_level_steps_per_s": totals["low"] / step_s,
        "low_level_per_decision": totals["low"] / totals["decisions"],
    }


class _Instant(BaseHTTPRequestHandler):
    def log_message(self, *args):
        return None

    def do_POST(self):
        self.rfile.read(int(self.headers["Content-Length"]))
        body = {
            "id": "x",
            "object": "chat.completion",
            "created": 0,
            "model": "none",
            "choices": [
                {
                    "index": 0,
                    "message": {"role": "assistant", "content": "wait"},
                    "finish_reason": "stop",
                }
            ],
            "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2},
        }
        data = json.dumps(body).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)


def call_overhead(
    episodes: SplitEpisodes, episode_id: str, calls: int, tmp: Path
) -> dict[str, float]:
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Instant)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    host, port = server.server_address[:2]
    ctx = episodes.context(episode_id)
    env = TextEnv(ctx.spec, ctx.instruction, "centralized", world=ctx.world, seed=ctx.seed)
    observations, _ = env.reset()
    text = observations["planner"]
    try:
        agent = LLMAgent(ChatClient(f"http://{host}:{port}/v1", retries=0), "none", "centralized")
        agent.reset(ctx, env)
        agent.act({"planner": text})  # warm-up (connection)
        start = time.perf_counter()
        for n in range(calls):
            agent.act({"planner": f"{text}\n(call {n})"})
        live = (time.perf_counter() - start) / calls
    finally:
        server.shutdown()
        server.server_close()
    write_transcript(tmp, episode_id, agent.calls)
    replay = LLMAgent(ReplayClient(load_cache(tmp), str(tmp)), "none", "centralized")
    replay.reset(ctx, env)
    replay.act({"planner": text})
    start = time.perf_counter()
    for n in range(calls):
        replay.act({"planner": f"{text}\n(call {n})"})
    cached = (time.perf_counter() - start) / calls
    prompt = len(agent.calls[-1]["request"]["messages"][-1]["content"])
    return {"live_ms": 1000 * live, "replay_ms": 1000 * cached, "observation_chars": prompt}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--split", required=True, type=Path)
    p.add_argument("--episodes", type=int, default=60)
    p.add_argument("--calls", type=int, default=300)
    args = p.parse_args()
    episodes = SplitEpisodes(args.split)
    ids = episodes.episode_ids
    observation_rates(episodes, ids[:1])  # warm-up: tables of the first scene
    wall, cpu = time.perf_counter(), time.process_time()
    rates = observation_rates(episodes, ids[: args.episodes])
    print(
        f"text observations: {rates['observations']} agent observations over {args.episodes} "
        f"episodes, {rates['observations_per_s']:,.0f} per second (goal 20,000)"
    )
    print(
        f"text env: {rates['decisions_per_s']:,.0f} decision steps/s, "
        f"{rates['low_level_steps_per_s']:,.0f} low-level steps/s "
        f"({rates['low_level_per_decision']:.2f} low-level steps per decision)"
    )
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        o = call_overhead(episodes, ids[0], args.calls, Path(tmp))
    print(
        f"LLM call overhead (no model): {o['live_ms']:.2f} ms per call through the openai "
        f"client and HTTP on 127.0.0.1, {o['replay_ms']:.3f} ms from the replay cache "
        f"(observation of {o['observation_chars']:,} characters)"
    )
    print(
        f"wall {time.perf_counter() - wall:.1f} s, CPU {time.process_time() - cpu:.1f} s, "
        f"peak memory {_peak_mb():.0f} MB"
    )


if __name__ == "__main__":
    main()
