"""The LLM agent as a text policy (``emtp_bench.text.rollout.TextPolicy``).

Centralized: one request per decision step with the team's observation; the reply's
``agent_<i>: <command>`` lines go to the environment as they are. Decentralized: one request
per agent that needs a new command (an agent whose command is still in progress goes on
with ``continue`` without asking the model). Every call is appended to :attr:`calls` (the
episode's transcript records); usage and latency are summed in :attr:`totals`.
"""

from __future__ import annotations

from typing import Any

from reference_agents.llm.prompt import command_of, messages
from reference_agents.llm.transcripts import request_hash

IN_PROGRESS = "-> in progress"


class LLMAgent:
    communication = True

    def __init__(self, client: Any, model: str, mode: str = "centralized", max_tokens: int = 256):
        self.client = client
        self.model = model
        self.mode = mode
        self.max_tokens = int(max_tokens)
        self.name = f"llm-{mode}"

    def reset(self, context, env) -> None:
        self.episode_id = context.episode_id
        self.env = env
        self.history: dict[str, list[tuple[str, str]]] = {}
        self.calls: list[dict[str, Any]] = []

    def _ask(self, agent: str, observation: str) -> str:
        body = {
            "model": self.model,
            "messages": messages(self.mode, self.history.get(agent, []), observation),
            "max_tokens": self.max_tokens,
            "temperature": 0.0,
        }
        response = self.client.complete(body)
        self.calls.append(
            {
                "episode_id": self.episode_id,
                "call": len(self.calls),
                "agent": agent,
                "step": int(self.env.state.step),
                "request_hash": request_hash(body),
                "request": body,
                "response": response.record(),
                "latency_s": round(response.latency_s, 6),
                "attempts": response.attempts,
                "replayed": response.replayed,
            }
        )
        self.history.setdefault(agent, []).append((observation, response.content))
        return response.content

    def act(self, observations):
        out: dict[str, str] = {}
        for agent, text in observations.items():
            if self.mode == "centralized":
                out[agent] = self._ask(agent, text)
                continue
            if f"{IN_PROGRESS} " in text or text.rstrip().endswith(IN_PROGRESS):
                out[agent] = "continue"
                continue
            out[agent] = command_of(self._ask(agent, text))
        return out

    def totals(self) -> dict[str, float]:
        """Calls, tokens and latency of the episode so far."""
        usage = [c["response"]["usage"] for c in self.calls]
        return {
            "calls": len(self.calls),
            "replayed": sum(1 for c in self.calls if c["replayed"]),
            "prompt_tokens": sum(u["prompt_tokens"] for u in usage),
            "completion_tokens": sum(u["completion_tokens"] for u in usage),
            "total_tokens": sum(u["total_tokens"] for u in usage),
            "latency_s": sum(c["latency_s"] for c in self.calls),
        }
