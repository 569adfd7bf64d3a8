"""Sub-goal actions (the paper's action space), executed by the shortest-path planner.

``make_env(episode, action_space="subgoal")``: each agent's move is one of

* ``0``: Stop;
* ``1 + (dx + 4) * 36 + (dy + 4) * 4 + r`` for ``dx, dy`` in -4..4 cells on the agent's
  egocentric axes (``dx`` to the right, ``dy`` ahead) and a rotation of ``r * 90`` degrees
  clockwise: go to that cell and face that way;
* ``325 + kind * n_objects + k``: PickupObject, PutObject, HeatObject, CoolObject,
  CleanObject on object ``k`` (one low-level step).

One env step runs low-level joint steps until every acting agent has finished its
sub-goal (agents done early Wait) or the episode ends. Moves follow the shortest path over
(cell, heading) states; a sub-goal whose target cell is not
navigable, or that is not reached within its path length plus ``SUBGOAL_SLACK`` steps,
ends as failed (result ``subgoal_failed``); a move blocked by another agent is retried
until then. An env step always executes at least one low-level joint step. Everything is
counted in low-level joint steps; ``env.low_level_actions`` holds the joint actions
executed, ready for a submission. Actions, messages, ``state()`` and ``render()`` are
those of :class:`~emtp_bench.sim.env.EmtpParallelEnv`, with these moves.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from emtp_bench.errors import EmtpError
from emtp_bench.nav.grid import HEADING_STEPS, NotNavigableError
from emtp_bench.nav.paths import UNREACHABLE, field_cache
from emtp_bench.sim.actions import PICKUP, STOP, WAIT, Action
from emtp_bench.sim.env import EmtpParallelEnv
from emtp_bench.sim.transition import transition

REACH = 4  # cells on each egocentric axis
N_MOVES = (2 * REACH + 1) ** 2 * 4
FIRST_INTERACTION = 1 + N_MOVES
SUBGOAL_SLACK = 8


class SubgoalParallelEnv(EmtpParallelEnv):
    """The environment with sub-goal actions (see the module docstring)."""

    #: the distance fields of the move targets seen so far, by target state (None: none kept)
    _target_fields: dict[int, np.ndarray] | None = None

    def __init__(self, episode, communication: bool = True, world=None, render_mode=None):
        super().__init__(episode, communication=communication, world=world, render_mode=render_mode)
        self.n_actions = FIRST_INTERACTION + 5 * self.n_objects
        self._act_space = self._action_space_for(self.n_actions)
        low = self._obs_space.spaces.copy()
        low["action_mask"] = spaces.MultiBinary(self.n_actions)
        self._obs_space = spaces.Dict(low)
        self._fields = field_cache(self.world.grid)
        self._target_fields = {}
        self.low_level_actions: list[list[str | None]] = []
        #: called with the world state after every low-level joint step (or None)
        self.low_step_hook = None

    # encoding -------------------------------------------------------------------------------
    @staticmethod
    def move_index(dx: int, dy: int, rotation: int) -> int:
        if not (-REACH <= dx <= REACH and -REACH <= dy <= REACH and 0 <= rotation < 4):
            raise EmtpError(f"sub-goal ({dx}, {dy}, {rotation}) outside -4..4 cells, 0..3 turns")
        return 1 + (dx + REACH) * 36 + (dy + REACH) * 4 + rotation

    def _target_state(self, agent: int, index: int) -> int | None:
        dx, rest = divmod(index - 1, 36)
        dy, rotation = divmod(rest, 4)
        dx -= REACH
        dy -= REACH
        pose = self.world_state.agents[agent].pose
        i, j, heading = self.world.decode(pose)
        h = heading // 90
        fi, fj = HEADING_STEPS[h]
        ri, rj = HEADING_STEPS[(h + 1) % 4]
        ti, tj = i + dy * fi + dx * ri, j + dy * fj + dx * rj
        try:
            cell = self.world.grid.cell_index(ti, tj)
        except NotNavigableError:
            return None
        return cell * 4 + (h + rotation) % 4

    def _mask(self, agent: int) -> np.ndarray:
        low = super()._mask(agent)
        mask = np.zeros(self.n_actions, dtype=np.int8)
        mask[:FIRST_INTERACTION] = 1
        mask[FIRST_INTERACTION:] = low[5 : 5 + 5 * self.n_objects]
        return mask

    # stepping -------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        self.low_level_actions = []
        return super().reset(seed=seed, options=options)

    def _plan(self, agent: int, index: int) -> dict[str, Any]:
        index = int(index)
        if not 0 <= index < self.n_actions:
            raise EmtpError(f"action index {index} outside 0..{self.n_actions - 1}")
        if index == 0:
            return {"kind": "stop"}
        if index >= FIRST_INTERACTION:
            kind, k = divmod(index - FIRST_INTERACTION, self.n_objects)
            return {"kind": "interact", "action": Action(PICKUP + kind, k)}
        target = self._target_state(agent, index)
        if target is None:
            return {"kind": "failed"}
        memo = self._target_fields
        field = None if memo is None else memo.get(target)
        if field is None:
            field = self._fields.field([target])
            if memo is not None:
                memo[target] = field
        start = self.world_state.agents[agent].pose
        if field[start] >= UNREACHABLE:
            return {"kind": "failed"}
        return {"kind": "move", "field": field, "budget": int(field[start]) + SUBGOAL_SLACK}

    def _next_low(self, agent: int, plan: dict[str, Any]) -> Action | None:
        """The next low-level action of a sub-goal, or None when it is over."""
        kind = plan["kind"]
        if kind == "stop":
            plan["kind"] = "done"
            return Action(STOP)
        if kind == "interact":
            plan["kind"] = "done"
            return plan["action"]
        if kind == "failed":
            plan["kind"] = "done"
            plan["failed"] = True
            return Action(WAIT)
        if kind != "move":
            return None
        field = plan["field"]
        state = self.world_state.agents[agent].pose
        if field[state] == 0:
            plan["kind"] = "done"
            return None
        if plan["budget"] <= 0:
            plan["kind"] = "done"
            plan["failed"] = True
            return None
        plan["budget"] -= 1
        value = field[state]
        for code, table in ((0, self.world.ahead), (1, self.world.left), (2, self.world.right)):
            t = table[state]
            if t >= 0 and field[t] == value - 1:
                return Action(code)
        plan["kind"] = "done"
        plan["failed"] = True
        return None

    def step(self, actions: Mapping[str, Any], messages: Mapping[str, str] | None = None):
        moves, outbox = self._moves_and_messages(actions, messages)
        plans: dict[int, dict[str, Any]] = {
            idx: self._plan(idx, moves[name])
            for idx, name in enumerate(self.possible_agents)
            if name in moves
        }
        low_steps = 0
        done = False
        while True:
            joint: list[Action | None] = []
            acting = False
            for idx in range(len(self.possible_agents)):
                a = self.world_state.agents[idx]
                if a.stopped:
                    joint.append(None)
                    continue
                nxt = self._next_low(idx, plans[idx]) if idx in plans else None
                acting = acting or nxt is not None
                joint.append(nxt if nxt is not None else Action(WAIT))
            if not acting:
                if low_steps:
                    break
                acting = True  # every sub-goal ended at once: the step still costs a Wait
            self.world_state, info = transition(self.world, self.world_state, joint)
            self.low_level_actions.append(
                [None if x is None else x.text(self.world.object_ids) for x in joint]
            )
            self._results = list(info.results)
            if self.low_step_hook is not None:
                self.low_step_hook(self.world_state)
            low_steps += 1
            done = self.episode.goal is not None and self.episode.goal.holds(
                self.world, self.world_state
            )
            if done or self.world_state.step >= self.episode.max_steps:
                break
            if all(a.stopped for a in self.world_state.agents):
                break
        for idx, plan in plans.items():
            if plan.get("failed"):
                self._results[idx] = "subgoal_failed"
        return self._finish_step(outbox, done, {"low_level_steps": low_steps})
