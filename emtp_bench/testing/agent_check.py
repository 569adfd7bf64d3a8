"""``check_agent``: run a policy on a few episodes through the environment and validate
what it submits.

A policy is any object with ``name``, ``communication``, ``reset(context, env)`` and
``act(observations)`` (:class:`emtp_bench.policy.Policy`). The check runs a fresh one per
episode on the first ``n_episodes`` episodes of a split (by id, or those given) and fails
with every problem found: actions missing for acting agents, given for agents that are not
acting or outside the action space; messages that are not strings, longer than 256
characters, not JSON or sent without communication; a policy that raises; and any problem
:func:`emtp_bench.scoring.submission.validate` reports about the submission written from
the rollouts. It does not score.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from emtp_bench.policy import Policy, PolicyFactory, SplitEpisodes, action_row, submission_text
from emtp_bench.scoring.submission import validate
from emtp_bench.sim.env import EmtpParallelEnv
from emtp_bench.testing.checks import ConformanceError

MESSAGE_LIMIT = 256  # characters per message


class AgentCheckError(ConformanceError):
    """A policy failed :func:`check_agent`; ``problems`` lists every failure."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__(f"{len(problems)} problem(s):\n  " + "\n  ".join(problems[:30]))


@dataclass
class AgentCheck:
    """What a passing check saw: the episodes, their step counts and submission lines."""

    episodes: list[str]
    steps: list[int] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)


def _action_problems(env: EmtpParallelEnv, actions: object, where: str) -> list[str]:
    if not isinstance(actions, dict):
        return [f"{where}: act() must return a dict of actions, got {type(actions).__name__}"]
    problems = [f"{where}: no action for active agent {n}" for n in env.agents if n not in actions]
    for name, a in actions.items():
        if name not in env.agents:
            problems.append(f"{where}: action for {name}, which is not acting")
            continue
        integral = isinstance(a, (int, np.integer)) and not isinstance(a, bool)
        if not integral or not env.action_space(name).contains(int(a)):
            problems.append(f"{where}: action {a!r} of {name} is outside the action space")
    return problems


def _message_problems(policy: Policy, messages: object, where: str) -> list[str]:
    if messages is None:
        return []
    if not isinstance(messages, dict):
        return [f"{where}: messages must be a dict of strings"]
    problems = []
    for name, text in messages.items():
        if not isinstance(text, str):
            problems.append(f"{where}: message of {name} is not a string")
            continue
        if len(text) > MESSAGE_LIMIT:
            problems.append(f"{where}: message of {name} has {len(text)} > 256 characters")
        try:
            json.loads(text)
        except ValueError:
            problems.append(f"{where}: message of {name} is not JSON")
        if not policy.communication:
            problems.append(f"{where}: {name} sent a message without communication")
    return problems


def _roll_out(policy: Policy, context, problems: list[str]) -> list[list[str | None]] | None:
    """The rows of one checked rollout; ``None`` (problems appended) when it failed."""
    env = EmtpParallelEnv(
        context.spec, communication=bool(policy.communication), world=context.world
    )
    rows: list[list[str | None]] = []
    try:
        observations, _ = env.reset()
        policy.reset(context, env)
        while env.agents:
            where = f"episode {context.episode_id} step {len(rows)}"
            actions, messages = policy.act({n: observations[n] for n in env.agents})
            step_problems = _action_problems(env, actions, where)
            step_problems += _message_problems(policy, messages, where)
            if step_problems:
                problems += step_problems
                return None
            rows.append(action_row(env, actions))
            observations, *_ = env.step(actions, messages=messages or None)
    except Exception as exc:  # noqa: BLE001 - the policy's crash is a finding, not a failure
        problems.append(
            f"episode {context.episode_id}: the agent raised {type(exc).__name__}: {exc}"
        )
        return None
    return rows


def check_agent(
    agent_factory: PolicyFactory,
    split_dir: Path | str,
    n_episodes: int = 3,
    episode_ids: Sequence[str] | None = None,
) -> AgentCheck:
    """Run a fresh policy per episode and validate the submission; raise
    :class:`AgentCheckError` listing every problem."""
    episodes = SplitEpisodes(split_dir)
    ids = list(episode_ids) if episode_ids is not None else episodes.episode_ids[:n_episodes]
    unknown = [e for e in ids if e not in episodes.split.episodes]
    if unknown:
        raise AgentCheckError([f"unknown episode id {e!r} in {split_dir}" for e in unknown])
    result = AgentCheck(ids)
    problems: list[str] = []
    for episode_id in ids:
        rows = _roll_out(agent_factory(), episodes.context(episode_id), problems)
        if rows is not None:
            result.steps.append(len(rows))
            result.lines.append(submission_text({"episode_id": episode_id, "actions": rows}))
    if not problems:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "submission.jsonl"
            path.write_text("".join(result.lines), encoding="ascii")
            problems += validate(path, episodes.split).problems
    if problems:
        raise AgentCheckError(problems)
    return result
