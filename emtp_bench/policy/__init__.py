"""The agent interface: what a policy is given for an episode (:class:`EpisodeContext`),
what it must provide (:class:`Policy`), and one rollout through the environment into a
submission line (:func:`run_episode`). ``emtp_bench.testing.check_agent`` checks a policy
against it; ``reference_agents`` implements it."""

from emtp_bench.policy.context import EpisodeContext, SplitEpisodes, episode_seed
from emtp_bench.policy.protocol import Policy, PolicyFactory
from emtp_bench.policy.rollout import action_row, episode_line, run_episode, submission_text

__all__ = [
    "EpisodeContext",
    "Policy",
    "PolicyFactory",
    "SplitEpisodes",
    "action_row",
    "episode_line",
    "episode_seed",
    "run_episode",
    "submission_text",
]
