"""How a command becomes low-level actions: one :class:`Plan` per command in progress.

Each low-level joint step the environment asks every busy agent's plan for its next action
(:meth:`Plan.next`); ``None`` means the command is over and :attr:`Plan.result` says how it
ended, in words. Walking follows the shortest path over (cell, heading) states (ties:
MoveAhead, RotateLeft, RotateRight) around the cells of stopped agents; when the next move
would enter a teammate's cell, a detour of at most ``DETOUR_SLACK`` extra actions is taken,
else the agent waits, and after ``STUCK_STEPS`` steps without progress it makes one random
turn or move (from the episode's seeded generator). A walk gives up after twice its path
length plus ``WALK_SLACK`` steps. Exploring heads for the pose with the most unexplored
cells (of the room, for ``explore <room>``) per step of travel, gain / (moves + 3).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from emtp_bench.nav.paths import UNREACHABLE
from emtp_bench.sim.actions import (
    MOVE_AHEAD,
    PICKUP,
    PUT,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    WAIT,
    Action,
)
from emtp_bench.sim.transition import RESULTS

if TYPE_CHECKING:
    from emtp_bench.text.env import TextEnv

DETOUR_SLACK = 8
DETOUR_STEPS = 6  # steps a detour keeps away from the cells it went around
STUCK_STEPS = 3
WALK_SLACK = 20
EXPLORE_STEPS = 80  # longest single explore command, in low-level steps
VERB_OF = {PICKUP: "picked up", PUT: "put"}


def failure_words(code: str | None) -> str:
    """A simulator result code in words."""
    return RESULTS.get(code or "", code or "unknown")


class Plan:
    """A command in progress for agent ``agent`` (see the module docstring). A ``filler``
    plan never ends a decision step by itself."""

    filler = False

    def __init__(self, text: str):
        self.text = text
        self.result = ""
        self.steps = 0
        self._pending: Action | None = None

    def next(self, env: TextEnv, agent: int) -> Action | None:
        if self._pending is not None:
            action, self._pending = self._pending, None
            return action
        action = self._next(env, agent)
        if action is not None:
            self.steps += 1
        return action

    def hold(self, action: Action) -> None:
        """Give ``action`` again at the next call (the joint step was not executed)."""
        self._pending = action

    def observe(self, env: TextEnv, agent: int, action: Action, code: str | None) -> None:
        """What the last executed action of this plan did (``code``: the result)."""

    def _next(self, env: TextEnv, agent: int) -> Action | None:
        raise NotImplementedError


class Single(Plan):
    """One low-level action (wait, stop, say, a refused command's wait). A wait steps
    aside instead when a teammate's walk wants the waiting agent's cell."""

    def __init__(self, text: str, action: Action, result: str):
        super().__init__(text)
        self.action = action
        self.final = result
        self.done = False

    def _next(self, env, agent):
        if self.done:
            self.result = self.final
            return None
        self.done = True
        if self.action.code == WAIT:
            return env.sidestep(agent)
        return self.action


class Waiting(Plan):
    """``wait``: Wait (stepping aside when a teammate's walk wants the cell) until the
    decision step ends because another agent's command is over, or for one step when
    every agent waits."""

    filler = True

    def __init__(self, text: str):
        super().__init__(text)
        self.waited = 0

    def _next(self, env, agent):
        return env.sidestep(agent)

    def observe(self, env, agent, action, code):
        self.waited += 1
        self.result = f"done: waited {self.waited} step{'s' if self.waited != 1 else ''}"


class Walker:
    """Walks agent ``agent`` towards a set of goal states (see the module docstring)."""

    def __init__(self):
        self.budget: int | None = None
        self.stuck = 0
        self.last_d: int | None = None
        self.avoid: list[int] = []  # teammates' cells a detour keeps away from
        self.avoid_steps = 0

    def step(self, env: TextEnv, agent: int, goals: np.ndarray) -> Action | str | None:
        """The next move, ``None`` when at a goal, or a string saying why it cannot go."""
        if goals.size == 0:
            return "it cannot be reached from anywhere"
        world = env.world
        pose = env.state.agents[agent].pose
        permanent = env.stopped_cells(agent)
        field = env.fields.field(goals, permanent or None)
        d = int(field[pose])
        if d == 0:
            return None
        if d >= UNREACHABLE:
            return "no path leads there"
        if self.avoid_steps > 0:  # keep to the detour chosen a few steps ago
            self.avoid_steps -= 1
            blocked = sorted(set(permanent) | set(self.avoid))
            detour = env.fields.field(goals, blocked)
            if int(detour[pose]) < UNREACHABLE:
                field, d = detour, int(detour[pose])
        if self.budget is None:
            self.budget = 2 * d + WALK_SLACK
        if self.budget <= 0:
            return "the way stayed blocked"
        self.budget -= 1
        if self.last_d is not None and d >= self.last_d:
            self.stuck += 1
        else:
            self.stuck = 0
        self.last_d = d
        others = env.agent_cells(agent)
        move = _descend(world, field, pose, d)
        if move is None:
            return "no path leads there"
        env.wants[agent] = -1
        if move.code == MOVE_AHEAD and (world.ahead[pose] >> 2) in others:
            env.wants[agent] = world.ahead[pose] >> 2
            detour = env.fields.field(goals, sorted(set(permanent) | others))
            d2 = int(detour[pose])
            if d2 < UNREACHABLE and d2 <= d + DETOUR_SLACK:
                move = _descend(world, detour, pose, d2) or Action(WAIT)
                self.avoid = sorted(others)
                self.avoid_steps = DETOUR_STEPS
            else:
                move = Action(WAIT)
        if self.stuck >= STUCK_STEPS:
            self.stuck = 0
            options = [ROTATE_LEFT, ROTATE_RIGHT]
            ahead = world.ahead[pose]
            if ahead >= 0 and (ahead >> 2) not in others:
                options += [MOVE_AHEAD, MOVE_AHEAD]
            move = Action(int(options[int(env.rng.integers(len(options)))]))
        return move


def _descend(world, field: np.ndarray, state: int, d: int) -> Action | None:
    for code, table in (
        (MOVE_AHEAD, world.ahead),
        (ROTATE_LEFT, world.left),
        (ROTATE_RIGHT, world.right),
    ):
        t = table[state]
        if t >= 0 and int(field[t]) == d - 1:
            return Action(code)
    return None


class GoTo(Plan):
    """Walk to an interaction pose of object ``target``; with ``code``, then act on
    ``act_on`` (the target itself, or the receptacle for put/heat/cool/clean)."""

    def __init__(self, text: str, target: int, code: int = -1, done_words: str = ""):
        super().__init__(text)
        self.target = target
        self.code = code
        self.done_words = done_words
        self.walker = Walker()
        self.acted = False

    def _next(self, env, agent):
        if self.acted:
            return None
        name = env.names[self.target]
        if env.state.held_by[self.target] >= 0 and env.state.held_by[self.target] != agent:
            self.result = f"failed: {name} is held by agent_{env.state.held_by[self.target]}"
            return None
        goals = env.poses_of(self.target)
        move = self.walker.step(env, agent, goals)
        if isinstance(move, str):
            self.result = f"failed: could not reach {name} ({move})"
            return None
        if move is not None:
            return move
        if self.code < 0:
            self.result = f"done: you are at {name}"
            return None
        self.acted = True
        return Action(self.code, self.target)

    def observe(self, env, agent, action, code):
        if action.code == self.code and action.target == self.target:
            self.result = (
                f"done: {self.done_words}" if code == "ok" else f"failed: {failure_words(code)}"
            )


class Explore(Plan):
    """Explore the cells of ``scope`` (a bool mask over cells)."""

    def __init__(self, text: str, scope: np.ndarray, where: str, known_types: int):
        super().__init__(text)
        self.scope = scope
        self.where = where
        self.known_types = known_types
        self.target = -1
        self.walker = Walker()

    def _next(self, env, agent):
        memory = env.memory_of(agent)
        if self.steps and len(memory.types) > self.known_types:
            self.result = "done: you found something new"
            return None
        if self.steps >= EXPLORE_STEPS:
            self.result = f"done: explored for {self.steps} steps"
            return None
        for _ in range(3):
            if self.target < 0 or not self._gain(env, memory, self.target):
                self.target = env.explore_target(agent, self.scope)
                self.walker = Walker()
            if self.target < 0:
                self.result = f"done: nothing left to explore {self.where}"
                return None
            move = self.walker.step(env, agent, np.array([self.target], dtype=np.int64))
            if isinstance(move, Action):
                return move
            self.target = -1  # arrived, or cannot get there: choose again
        self.result = f"done: nothing left to explore {self.where}"
        return None

    def _gain(self, env, memory, target: int) -> bool:
        row = env.views.view[target]
        return bool(np.any(row & self.scope & ~memory.explored))
