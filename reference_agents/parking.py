"""Where an agent with nothing left to do stops: off doorways and off every known target's
interaction poses, on a cell that does not cut the grid apart together with the agents
known to have stopped (cells inside an open 3 x 3 block first, then the nearest).
"""

from __future__ import annotations

import numpy as np

from emtp_bench.sim.actions import STOP, WAIT, Action
from reference_agents.decomposition import TaskModel
from reference_agents.knowledge import Knowledge
from reference_agents.motion import Motion
from reference_agents.prior import FAR, MapPrior

PARK_SEARCH = 15  # farthest cell (in moves) an agent walks to before stopping
PARK_PATIENCE = 25  # steps spent heading for a parking cell before stopping where it is
PARK_TRIES = 12  # candidate parking cells checked for cutting the grid


class Parking:
    """The parking of agent ``index``; ``relevant`` are the types whose instances' poses
    it keeps free."""

    def __init__(
        self,
        index: int,
        prior: MapPrior,
        knowledge: Knowledge,
        task: TaskModel,
        relevant: set[str],
        motion: Motion,
    ):
        self.i = index
        self.prior = prior
        self.private = knowledge
        self.task = task
        self.relevant = relevant
        self.motion = motion
        self.park_cell: int | None = None
        self.park_since: int | None = None
        self.park_arrived: int | None = None
        self._park_stopped: frozenset[int] = frozenset()
        self._cut_cache: dict[tuple[int, frozenset[int]], bool] = {}

    def park(self, state: int, step: int, final: int) -> Action:
        """Leave doorways and target poses, then ``final`` (Stop or Wait). The parking cell
        is checked again whenever another agent is known to have stopped, and agents stop
        one after the other (agent ``i`` waits ``i`` steps on its cell), so two agents do
        not wall a third in by stopping in the same step. In a Type IV task, where teammates
        go on working, an agent never stops on a cell that cuts the grid apart: it keeps
        heading for its parking cell and waits (stepping aside for teammates) meanwhile."""
        cell = state >> 2
        cuts = self.task.tidy and self.cuts(cell, step)
        if final == STOP and cuts:
            final = WAIT
        stopped = frozenset(self.motion.permanent_blocked(step))
        if self.park_cell is None or stopped != self._park_stopped:
            self.park_cell = self.choose_park(cell, step)
            self._park_stopped = stopped
            self.park_since = step
            self.park_arrived = None
        patience = step - (self.park_since or step) > PARK_PATIENCE and not cuts
        if cell == self.park_cell or patience:
            if self.park_arrived is None:
                self.park_arrived = step
            if final == STOP and step - self.park_arrived < self.i:
                return Action(WAIT)
            return Action(final)
        goals = np.arange(self.park_cell * 4, self.park_cell * 4 + 4, dtype=np.int64)
        move = self.motion.navigate(goals, state, step)
        return move or Action(final)

    def cuts(self, cell: int, step: int) -> bool:
        """Whether stopping on ``cell`` cuts the grid apart with the agents known to have
        stopped."""
        stopped = frozenset(self.motion.permanent_blocked(step))
        key = (cell, stopped)
        if key not in self._cut_cache:
            prior = self.prior
            cuts = prior.components_without(stopped | {cell}) > prior.components_without(stopped)
            self._cut_cache[key] = cuts
        return self._cut_cache[key]

    def choose_park(self, cell: int, step: int) -> int:
        """The nearest cell where a stopped agent blocks nobody: off every known target's
        interaction poses, and not cutting the grid apart together with the agents known to
        have stopped (cells inside an open 3 x 3 block first). In a Type IV task, where
        teammates go on working, a cell farther than ``PARK_SEARCH`` moves is taken when no
        nearer one will do."""
        prior = self.prior
        k = self.private
        bad = prior.articulation.copy()
        for t in self.relevant:
            for x in k.seen_types.get(t, ()):
                poses = k.location(x)
                if poses.size:
                    bad[np.unique(poses >> 2)] = True
        for c in self.motion.transient_blocked(step):
            if 0 <= c < len(bad):
                bad[c] = True
        stopped = self.motion.permanent_blocked(step)
        bad[list(stopped)] = True
        base = prior.components_without(stopped)
        dist = prior.dist[cell].astype(np.int64)
        order = np.lexsort((dist, ~prior.open_block))  # open blocks first, then nearest
        rings = ((-1, PARK_SEARCH), (PARK_SEARCH, FAR - 1))
        for near, far in rings if self.task.tidy else rings[:1]:
            tried = 0
            for c in order.tolist():
                if bad[c] or not near < dist[c] <= far:
                    continue
                if prior.components_without(stopped | {c}) <= base:
                    return c
                tried += 1
                if tried >= PARK_TRIES:
                    break
        return cell
