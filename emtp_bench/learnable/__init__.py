"""The learnable interface: fixed observation and action spaces across every scene.

See docs/environment.md ("Learnable interface"): egocentric semantic maps
(:mod:`.semantic_map`), instruction and type ids (:mod:`.vocab`), typed low-level and
sub-goal moves with vector messages (:mod:`.spaces`, :mod:`.env`), and environments over a
split (:mod:`.split_env`).
"""

from emtp_bench.learnable.env import LearnableParallelEnv
from emtp_bench.learnable.split_env import SplitParallelEnv, make_learnable_env

__all__ = ["LearnableParallelEnv", "SplitParallelEnv", "make_learnable_env"]
