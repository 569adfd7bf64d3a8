"""Reference agents for emtp_bench: transparent heuristic planners, deterministic per episode.

They implement ``emtp_bench.policy.Policy`` and pass ``emtp_bench.testing.check_agent``.
They use only emtp_bench's public API (``emtp_bench.make_env``/``load``, the policy
interface, the split loader, the simulator, navigation, the knowledge base and the task
definitions); the package never imports them. See ``docs/agents.md`` and
``python -m reference_agents list``.
"""

from reference_agents.registry import LISTED, AgentConfig, parse_agent
from reference_agents.runner import run_many, run_split
from reference_agents.team import PlannerTeam, RandomActions, make_policy

__all__ = [
    "LISTED",
    "AgentConfig",
    "PlannerTeam",
    "RandomActions",
    "make_policy",
    "parse_agent",
    "run_many",
    "run_split",
]
