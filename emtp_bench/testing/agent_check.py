"""``check_agent``: run a policy on a few episodes through the environment and validate
what it submits.

A policy is any object with ``name``, ``communication``, ``reset(context, env)`` and
``act(observations)`` (:class:`emtp_bench.policy.Policy`). The check runs a fresh one per
episode on the first ``n_episodes`` episodes of a split (by id, or those given) and fails
listing what it found: a policy without ``name``/``communication``; ``act()`` not returning
``(actions, messages)``; actions missing for acting agents, given for agents that are not
acting or outside the action space; messages that are not strings, from agents that are
not acting, longer than 256 characters, with characters the environment would strip, not
JSON (or with NaN), or sent without communication; a policy that steps or resets the
environment itself, raises, or returns bad ``diagnostics()``; and any problem
:func:`emtp_bench.scoring.submission.validate` reports about the submission written from
the rollouts (run only when every rollout finished). An episode's rollout stops at its
first bad step. It does not score.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from emtp_bench.policy import (
    EpisodeContext,
    Policy,
    PolicyFactory,
    SplitEpisodes,
    action_row,
    episode_line,
    submission_text,
)
from emtp_bench.scoring.submission import validate
from emtp_bench.sim.env import MESSAGE_CHARSET, MESSAGE_LENGTH, EmtpParallelEnv
from emtp_bench.testing.checks import ConformanceError

SHOWN_PROBLEMS = 30


class AgentCheckError(ConformanceError):
    """A policy failed :func:`check_agent`; ``problems`` lists every failure."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        shown = problems[:SHOWN_PROBLEMS]
        text = f"{len(problems)} problem(s):\n  " + "\n  ".join(shown)
        if len(problems) > len(shown):
            text += f"\n  ... and {len(problems) - len(shown)} more"
        super().__init__(text)


@dataclass
class AgentCheck:
    """What a passing check saw: the episodes, their step counts and submission lines."""

    episodes: list[str]
    steps: list[int] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _action_problems(env: EmtpParallelEnv, actions: object, where: str) -> list[str]:
    if not isinstance(actions, dict):
        return [f"{where}: act() must return a dict of actions, got {type(actions).__name__}"]
    problems = [f"{where}: no action for active agent {n}" for n in env.agents if n not in actions]
    for name, a in actions.items():
        if name not in env.agents:
            problems.append(f"{where}: action for {name}, which is not acting")
            continue
        integral = isinstance(a, (int, np.integer)) and not isinstance(a, bool)
        if not integral or not env.move_space.contains(int(a)):
            problems.append(f"{where}: action {a!r} of {name} is outside the action space")
    return problems


def _message_problems(
    env: EmtpParallelEnv, policy: Policy, messages: object, where: str
) -> list[str]:
    if messages is None:
        return []
    if not isinstance(messages, dict):
        return [f"{where}: messages must be a dict of strings"]
    problems = []
    for name, text in messages.items():
        if not isinstance(text, str):
            problems.append(f"{where}: message of {name} is not a string")
            continue
        if text == "":
            continue  # no message
        if not policy.communication:
            problems.append(f"{where}: {name} sent a message without communication")
        if name not in env.agents:
            problems.append(f"{where}: message from {name}, which is not acting")
        if len(text) > MESSAGE_LENGTH:
            problems.append(
                f"{where}: message of {name} has {len(text)} > {MESSAGE_LENGTH} characters"
            )
        if any(ch not in MESSAGE_CHARSET for ch in text):
            problems.append(f"{where}: message of {name} has non-printable characters")
        try:
            json.loads(text, parse_constant=_reject_constant)
        except ValueError:
            problems.append(f"{where}: message of {name} is not JSON")
    return problems


def _policy_problems(policy: object, episode_id: str) -> list[str]:
    problems = []
    if not isinstance(getattr(policy, "name", None), str):
        problems.append(f"episode {episode_id}: the policy has no string attribute 'name'")
    if not isinstance(getattr(policy, "communication", None), (bool, np.bool_)):
        problems.append(f"episode {episode_id}: the policy has no bool attribute 'communication'")
    for method in ("reset", "act"):
        if not callable(getattr(policy, method, None)):
            problems.append(f"episode {episode_id}: the policy has no method {method}()")
    return problems


def _roll_out(
    agent_factory: PolicyFactory, context: EpisodeContext, problems: list[str]
) -> tuple[int, str] | None:
    """Steps and submission line of one checked rollout; ``None`` (problems appended)
    when it failed."""
    found: list[str] = []
    try:
        policy = agent_factory()
        found = _policy_problems(policy, context.episode_id)
        if found:
            return None
        env = EmtpParallelEnv(
            context.spec, communication=bool(policy.communication), world=context.world
        )
        observations, _ = env.reset()
        policy.reset(context, env)
        rows: list[list[str | None]] = []
        while env.agents:
            where = f"episode {context.episode_id} step {len(rows)}"
            result = policy.act({n: observations[n] for n in env.agents})
            if env.world_state.step != len(rows):
                found = [f"{where}: the policy stepped or reset the environment itself"]
                return None
            if not (isinstance(result, tuple) and len(result) == 2):
                found = [f"{where}: act() must return (actions, messages)"]
                return None
            actions, messages = result
            found = _action_problems(env, actions, where)
            found += _message_problems(env, policy, messages, where)
            if found:
                return None
            rows.append(action_row(env, actions))
            observations, *_ = env.step(actions, messages=messages or None)
        return len(rows), submission_text(episode_line(context.episode_id, rows, policy))
    except Exception as exc:  # noqa: BLE001 - the policy's crash is a finding, not a failure
        found.append(f"episode {context.episode_id}: the agent raised {type(exc).__name__}: {exc}")
        return None
    finally:
        problems += found


def check_agent(
    agent_factory: PolicyFactory,
    split_dir: Path | str,
    n_episodes: int = 3,
    episode_ids: Sequence[str] | None = None,
) -> AgentCheck:
    """Run a fresh policy per episode and validate the submission; raise
    :class:`AgentCheckError` listing every problem."""
    episodes = SplitEpisodes(split_dir)
    if episode_ids is None:
        if n_episodes < 1:
            raise AgentCheckError([f"n_episodes must be at least 1, got {n_episodes}"])
        ids = episodes.episode_ids[:n_episodes]
    else:
        ids = list(episode_ids)
        if not ids:
            raise AgentCheckError(["episode_ids is empty: nothing would be checked"])
    repeated = sorted({e for e in ids if ids.count(e) > 1})
    unknown = [e for e in ids if e not in episodes.split.episodes]
    if repeated or unknown:
        raise AgentCheckError(
            [f"episode id {e!r} is given more than once" for e in repeated]
            + [f"unknown episode id {e!r} in {split_dir}" for e in unknown]
        )
    result = AgentCheck(ids)
    problems: list[str] = []
    for episode_id in ids:
        rolled = _roll_out(agent_factory, episodes.context(episode_id), problems)
        if rolled is not None:
            result.steps.append(rolled[0])
            result.lines.append(rolled[1])
    if not problems:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "submission.jsonl"
            path.write_text("".join(result.lines), encoding="ascii")
            problems += validate(path, episodes.split).problems
    if problems:
        raise AgentCheckError(problems)
    return result
