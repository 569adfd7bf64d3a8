"""Exploring the unknown part of the map: head for the pose that shows the most unobserved
cells per step of travel, ``gain / (moves + 3)``, leaving the cells within
``CLAIM_RADIUS`` of a teammate's exploration target mostly to it (score times 0.3).
"""

from __future__ import annotations

import numpy as np

from emtp_bench.sim.actions import Action
from reference_agents.knowledge import Knowledge
from reference_agents.motion import Motion
from reference_agents.prior import FAR, MapPrior

EXPLORE_PATIENCE = 20  # steps before an exploration target is reconsidered
CLAIM_RADIUS = 6  # cells around a teammate's exploration target that are left to it


class Explorer:
    """Exploration of agent ``index``; ``target`` is its current target state (-1: none),
    which it tells its teammates."""

    def __init__(
        self,
        index: int,
        prior: MapPrior,
        knowledge: Knowledge,
        communication: bool,
        motion: Motion,
    ):
        self.i = index
        self.prior = prior
        self.private = knowledge
        self.comm = communication
        self.motion = motion
        self.target = -1
        self.target_since = 0

    def explore(self, state: int, step: int) -> Action | None:
        """Head for the pose that shows the most unobserved cells per step of travel."""
        for _ in range(2):
            if (
                self.target < 0
                or self.target == state
                or step - self.target_since > EXPLORE_PATIENCE
            ) or not self.gain(self.target):
                self.choose_target(state, step)
            if self.target < 0:
                return None
            move = self.motion.navigate(np.array([self.target], dtype=np.int64), state, step)
            if move is not None:
                return move
            self.target = -1
        return None

    def gain(self, target: int) -> int:
        """Unobserved cells that ``target`` (a state id) shows."""
        bits = self.prior.seen_bits(target) & self.prior.observable_bits
        return (bits & ~self.private.explored_bits).bit_count()

    def choose_target(self, state: int, step: int) -> None:
        k = self.private
        prior = self.prior
        if not k.unexplored_count():
            self.target = -1
            return
        gains = k.view_gains()
        dist = np.repeat(prior.dist[state >> 2], 4).astype(np.float64)
        score = gains / (dist + 3.0)
        score[dist >= FAR] = 0.0
        score[state] = 0.0
        if self.comm:
            for a, x in enumerate(k.agent_target):
                if a != self.i and x >= 0 and not k.agent_stopped[a]:
                    near = prior.dist[x >> 2] <= CLAIM_RADIUS
                    score[np.repeat(near, 4)] *= 0.3
        best = int(np.argmax(score))
        self.target = best if score[best] > 0 else -1
        self.target_since = step
