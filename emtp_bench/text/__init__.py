"""The world as text and commands in words, for language-model planners (docs/text.md).

:class:`~emtp_bench.text.env.TextEnv` wraps an episode with PettingZoo-style parallel
``reset``/``step`` over text observations and text commands; commands expand into
low-level actions (:mod:`emtp_bench.text.plans`) so text agents are scored by the same
replay as every other agent. :func:`~emtp_bench.text.rollout.run_text_episode` rolls a
text policy out into a submission line.
"""

from emtp_bench.text.commands import Command, ParseError, parse
from emtp_bench.text.env import MODES, TextEnv

__all__ = ["MODES", "Command", "ParseError", "TextEnv", "parse"]
