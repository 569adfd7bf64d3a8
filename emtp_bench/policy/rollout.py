"""One rollout of a policy through the PettingZoo environment, as a submission line."""

from __future__ import annotations

import json
from typing import Any

from emtp_bench.errors import EmtpError
from emtp_bench.policy.context import EpisodeContext
from emtp_bench.policy.protocol import Policy
from emtp_bench.sim.env import EmtpParallelEnv

RESERVED_KEYS = ("episode_id", "actions")


def action_row(
    env: EmtpParallelEnv, actions: dict[str, int], texts: dict[int, str] | None = None
) -> list[str | None]:
    """The submission row of one step: each agent's action text, ``None`` once stopped
    (``texts`` remembers the text of each move index across the steps of a rollout)."""
    object_ids = env.world.object_ids
    texts = {} if texts is None else texts
    row: list[str | None] = []
    for name in env.possible_agents:
        if name not in env.agents:
            row.append(None)
            continue
        move = actions[name]
        text = texts.get(move) if type(move) is int else None
        if text is None:
            text = env.decode_action(move).text(object_ids)
            if type(move) is int:
                texts[move] = text
        row.append(text)
    return row


def episode_line(episode_id: str, rows: list[list[str | None]], policy: Policy) -> dict[str, Any]:
    """The submission line of a rollout: id, action rows, then the policy's optional
    ``diagnostics()`` (which may not set the id or the actions)."""
    line: dict[str, Any] = {"episode_id": episode_id, "actions": rows}
    diagnostics = getattr(policy, "diagnostics", None)
    if diagnostics is not None:
        extra = diagnostics()
        if not isinstance(extra, dict):
            raise EmtpError(f"policy {policy.name!r}: diagnostics() must return a dict")
        clash = sorted(set(extra) & set(RESERVED_KEYS))
        if clash:
            raise EmtpError(f"policy {policy.name!r}: diagnostics() may not set {clash}")
        line.update(extra)
    return line


def run_episode(context: EpisodeContext, policy: Policy) -> dict[str, Any]:
    """Roll ``policy`` out on one episode; the submission line as a dict."""
    env = EmtpParallelEnv(context.spec, communication=policy.communication, world=context.world)
    observations, _ = env.reset()
    policy.reset(context, env)
    rows: list[list[str | None]] = []
    texts: dict[int, str] = {}
    while env.agents:
        actions, messages = policy.act({name: observations[name] for name in env.agents})
        rows.append(action_row(env, actions, texts))
        observations, _, _, _, _ = env.step(actions, messages=messages or None)
    return episode_line(context.episode_id, rows, policy)


def submission_text(line: dict[str, Any]) -> str:
    """A submission line as compact ASCII JSON with its newline."""
    return json.dumps(line, separators=(",", ":"), ensure_ascii=True) + "\n"
