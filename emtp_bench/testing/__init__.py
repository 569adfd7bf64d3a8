"""Conformance checks shipped to users: run them on your own environments, agents and
submissions."""

from emtp_bench.testing.agent_check import AgentCheck, AgentCheckError, check_agent
from emtp_bench.testing.checks import ConformanceError, check_env, check_submission

__all__ = [
    "AgentCheck",
    "AgentCheckError",
    "ConformanceError",
    "check_agent",
    "check_env",
    "check_submission",
]
