"""One rollout of a text policy through :class:`~emtp_bench.text.env.TextEnv`, as a
submission line (the low-level joint actions the commands expanded into)."""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from typing import Any, Protocol

from emtp_bench.policy.context import EpisodeContext
from emtp_bench.policy.rollout import episode_line
from emtp_bench.text.env import TextEnv


class TextPolicy(Protocol):
    """``reset`` once per episode after ``env.reset()``; ``act`` once per step with the
    text observations of the acting agents (``planner`` in centralized mode), returning
    their commands as text."""

    name: str
    mode: str

    def reset(self, context: EpisodeContext, env: TextEnv) -> None: ...

    def act(self, observations: Mapping[str, str]) -> dict[str, str]: ...


def run_text_episode(
    context: EpisodeContext,
    policy: TextPolicy,
    lock: contextlib.AbstractContextManager | None = None,
) -> dict[str, Any]:
    """Roll ``policy`` out on one episode; the submission line as a dict (the commands
    given per step stay in ``env.executed``). With ``lock``, every environment call runs
    inside it and only ``policy.act`` outside, so episodes can run in threads while a model
    answers."""
    guard = lock if lock is not None else contextlib.nullcontext()
    with guard:
        env = TextEnv(
            context.spec, context.instruction, policy.mode, world=context.world, seed=context.seed
        )
        observations, _ = env.reset()
        policy.reset(context, env)
        live = list(env.agents)
    while live:
        commands = policy.act({name: observations[name] for name in live})
        with guard:
            observations, _, _, _, _ = env.step(commands)
            live = list(env.agents)
    with guard:
        return episode_line(context.episode_id, env.low_level_actions, policy)
