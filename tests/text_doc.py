"""The example episode of docs/text.md, regenerated from a build (tests/test_text.py checks
that the page shows exactly this)."""

from __future__ import annotations

from pathlib import Path

from emtp_bench.policy import SplitEpisodes
from emtp_bench.text import TextEnv
from reference_agents.text_agent import ScriptedTextAgent

EPISODE = "proc-bathroom-0-0000/III-clean-Cloth-Toilet/m0/e1"


def _short(text: str) -> str:
    out = []
    for line in text.split("\n"):
        s = line.strip()
        if s.startswith(("Known objects:", "Commands:")):
            what = "objects" if s.startswith("Known") else "commands"
            out.append(f"{line[: line.index(':') + 1]} ... ({s.count('; ') + 1} {what})")
        else:
            out.append(line)
    return "\n".join(out)


def example_markdown(split_dir: Path, episode_id: str = EPISODE) -> str:
    """The example as Markdown: observation 0 in full, then each answer and observation."""
    ctx = SplitEpisodes(split_dir).context(episode_id)
    env = TextEnv(ctx.spec, ctx.instruction, "centralized", world=ctx.world, seed=ctx.seed)
    observations, _ = env.reset()
    policy = ScriptedTextAgent("centralized")
    policy.reset(ctx, env)
    parts = [
        f"Episode `{episode_id}` of the tiny recipe's test_unseen split, centralized mode.",
        f"Observation 0 (in full):\n\n```text\n{observations['planner']}\n```",
    ]
    n = 0
    while env.agents:
        commands = policy.act(observations)
        parts.append(f"Answer {n}:\n\n```text\n{commands['planner']}\n```")
        observations, *_ = env.step(commands)
        n += 1
        last = "" if env.agents else ", the last (the goal holds;"
        head = f"Observation {n}{last or ' ('}known objects and commands elided):"
        parts.append(f"{head}\n\n```text\n{_short(observations['planner'])}\n```")
    rows = "\n".join(str(row) for row in env.low_level_actions)
    parts.append(
        f"The {env.state.step} low-level joint steps the {n} answers expanded into (the "
        f"submission line's `actions`):\n\n```text\n{rows}\n```"
    )
    return "\n\n".join(parts)
