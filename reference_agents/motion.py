"""One agent's moves on the grid: shortest paths around the teammates it knows about,
detours or waits when a moving teammate is in the way, stepping aside for a teammate with
priority, and a random shake when stuck.

Paths are followed on distance fields over (cell, heading) states (ties: MoveAhead,
RotateLeft, RotateRight). A failed move marks the cell ahead as blocked for
``BLOCK_STEPS`` steps plus a random back-off; a cell bumped into ``PERMANENT_BUMPS``
times within ``BUMP_MEMORY`` steps is treated like a stopped agent's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from emtp_bench.nav import UNREACHABLE, distance_field
from emtp_bench.sim.actions import MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT, WAIT, Action
from reference_agents.costs import StageFields
from reference_agents.knowledge import Knowledge
from reference_agents.prior import MapPrior

BLOCK_STEPS = 2  # a cell an agent bumped into stays blocked this many steps
PERMANENT_BUMPS = 3  # bumps after which a cell is treated like a stopped agent's
BUMP_MEMORY = 30
LOOKAHEAD = 4  # actions of the path checked against teammates' cells
DETOUR_SLACK = 12  # longest detour (extra actions) taken instead of waiting
STUCK_STEPS = 3
_AHEAD, _LEFT, _RIGHT = Action(MOVE_AHEAD), Action(ROTATE_LEFT), Action(ROTATE_RIGHT)


def priority(job: str | None, held: int) -> int:
    """Right of way: carrying or on a chain (2) beats finding (1) beats idling (0)."""
    if held >= 0 or (job or "").startswith("c"):
        return 2
    return 1 if job else 0


class Motion:
    """Moves of agent ``index`` (see the module docstring).

    ``want`` is the cell the agent's path enters next (-1 if none within three turns),
    which it tells its teammates; ``rng`` is the agent's one random stream (back-offs and
    shakes draw from it in the order they happen).
    """

    def __init__(
        self,
        index: int,
        world: Any,
        prior: MapPrior,
        knowledge: Knowledge,
        communication: bool,
        rng: np.random.Generator,
        fields: StageFields | None,
    ):
        self.i = index
        self.world = world
        self.prior = prior
        self.private = knowledge
        self.comm = communication
        self.rng = rng
        self.fields = fields
        self.want = -1
        self.blocked: dict[int, int] = {}
        self.bumps: dict[int, tuple[int, int]] = {}  # cell -> (count, last step)
        self.stuck = 0
        self._blocked_fields: dict[tuple, np.ndarray] = {}

    # what the last move taught --------------------------------------------------------------
    def bumped(self, state: int, step: int) -> None:
        """A MoveAhead from ``state`` failed on another agent: block the cell ahead."""
        ahead = self.world.ahead[state]
        if ahead >= 0:
            cell = ahead >> 2
            count = self.bumps.get(cell, (0, step))[0] + 1
            self.bumps[cell] = (count, step)
            # random back-off, so two agents contesting a cell do not retry in step
            backoff = int(self.rng.integers(0, 2 + min(count, 6)))
            self.blocked[cell] = step + BLOCK_STEPS + backoff
        self.stuck += 1

    def moved(self) -> None:
        """A MoveAhead succeeded."""
        self.stuck = 0

    # blocked cells --------------------------------------------------------------------------
    def permanent_blocked(self, step: int) -> set[int]:
        """Cells of agents known to have stopped, and cells bumped into again and again."""
        k = self.private
        cells = {
            k.agent_state[a] >> 2
            for a in range(len(k.agent_state))
            if a != self.i and k.agent_stopped[a]
        }
        for cell, (count, last) in self.bumps.items():
            if count >= PERMANENT_BUMPS and step - last <= BUMP_MEMORY:
                cells.add(cell)
        return cells

    def transient_blocked(self, step: int) -> set[int]:
        """Cells bumped into just now and, with communication, the teammates' cells."""
        cells = {c for c, until in self.blocked.items() if until > step}
        k = self.private
        for a in range(len(k.agent_state)):
            if a == self.i or k.agent_stopped[a]:
                continue
            if self.comm or step == 0:
                cells.add(k.agent_state[a] >> 2)
                if self.comm:
                    cells.add(k.agent_next[a])
        return cells

    def blocked_cells(self, step: int) -> set[int]:
        return self.permanent_blocked(step) | self.transient_blocked(step)

    # paths ----------------------------------------------------------------------------------
    def navigate(
        self, goals: np.ndarray, state: int, step: int, rest: tuple[np.ndarray, ...] = ()
    ) -> Action | None:
        """The next action towards ``goals`` (state ids); None if there or unreachable.
        With ``rest`` the field is the staged one through the later stages' goals.

        The path avoids cells of stopped agents; when a moving teammate (or a cell just
        bumped into) lies on the next four actions of it, a detour is taken if it is short,
        else the agent waits for the way to clear."""
        permanent = self.permanent_blocked(step)
        if rest and self.fields is not None:
            stages = (goals, *rest)
            field = self.fields.chain(stages, sorted(permanent))
            there = int(self.fields.initial(stages)[state])
        else:
            field = self.prior.field(goals, tuple(sorted(permanent)))
            there = 0
        d = int(field[state])
        if d == there or d >= UNREACHABLE:
            return None
        transient = self.transient_blocked(step) - permanent
        self.want = self.first_cell(field, state, d)
        if transient and self.path_hits(field, state, d, transient):
            blocked = sorted(permanent | transient)
            key = (goals.tobytes(), tuple(blocked), tuple(r.tobytes() for r in rest))
            detour = self._blocked_fields.get(key)
            if detour is None and rest and self.fields is not None:
                detour = self.fields.chain((goals, *rest), blocked)
            if detour is None:
                detour = distance_field(self.prior.grid, goals, blocked)
                if len(self._blocked_fields) > 64:
                    self._blocked_fields.clear()
                self._blocked_fields[key] = detour
            d2 = int(detour[state])
            if d2 >= UNREACHABLE or d2 > d + DETOUR_SLACK:
                self.stuck += 1
                if self.stuck >= STUCK_STEPS:
                    return self.unstick(state, set(blocked))
                return Action(WAIT)
            field, d = detour, d2
        if self.stuck >= STUCK_STEPS:
            return self.unstick(state, permanent | transient)
        return self.descend(field, state, d) or Action(WAIT)

    def first_cell(self, field: np.ndarray, state: int, d: int) -> int:
        """The first cell a MoveAhead enters along ``field`` (-1 if within 3 turns none)."""
        for _ in range(min(3, d)):
            move = self.descend(field, state, d)
            if move is None:
                return -1
            if move.code == MOVE_AHEAD:
                return self.world.ahead[state] >> 2
            state = (self.world.left if move.code == ROTATE_LEFT else self.world.right)[state]
            d -= 1
        return -1

    def path_hits(self, field: np.ndarray, state: int, d: int, cells: set[int]) -> bool:
        """Whether the next ``LOOKAHEAD`` actions along ``field`` enter one of ``cells``."""
        for _ in range(min(LOOKAHEAD, d)):
            move = self.descend(field, state, d)
            if move is None:
                return False
            if move.code == MOVE_AHEAD:
                state = self.world.ahead[state]
                if state >> 2 in cells:
                    return True
            elif move.code == ROTATE_LEFT:
                state = self.world.left[state]
            else:
                state = self.world.right[state]
            d -= 1
            if d <= 0:
                break
        return False

    def descend(self, field: np.ndarray, state: int, d: int) -> Action | None:
        """The first of MoveAhead, RotateLeft, RotateRight that lowers ``field`` from
        ``d`` at ``state`` by one (None if none does)."""
        w = self.world
        lower = d - 1
        t = w.ahead[state]
        if t >= 0 and field[t] == lower:  # integer fields: as int(field[t]) == d - 1
            return _AHEAD
        t = w.left[state]
        if t >= 0 and field[t] == lower:
            return _LEFT
        t = w.right[state]
        if t >= 0 and field[t] == lower:
            return _RIGHT
        return None

    def unstick(self, state: int, blocked: set[int]) -> Action:
        self.stuck = 0
        options = [ROTATE_LEFT, ROTATE_RIGHT]
        ahead = self.world.ahead[state]
        if ahead >= 0 and (ahead >> 2) not in blocked:
            options += [MOVE_AHEAD, MOVE_AHEAD]
        return Action(int(options[int(self.rng.integers(len(options)))]))

    # right of way ---------------------------------------------------------------------------
    def step_aside(self, state: int, held: int, job: str | None, step: int) -> Action | None:
        """Step aside when a teammate with priority (carrying or on a chain beats finding,
        finding beats idling, then the lower index) wants to enter this cell."""
        k = self.private
        cell = state >> 2
        mine = (priority(job, held), -self.i)
        waiting = [
            a
            for a in range(len(k.agent_state))
            if a != self.i
            and not k.agent_stopped[a]
            and k.agent_want[a] == cell
            and (priority(k.agent_job[a], k.agent_held[a]), -a) > mine
        ]
        if not waiting:
            return None
        avoid = self.blocked_cells(step) | {k.agent_want[a] for a in range(len(k.agent_want))}
        avoid |= {k.agent_state[a] >> 2 for a in waiting}
        nb = self.prior.grid.neighbours[cell]
        other = k.agent_state[waiting[0]] >> 2
        options = [int(c) for c in nb if c >= 0 and int(c) not in avoid]
        if not options:
            return None
        target = max(options, key=lambda c: (self.prior.dist[other, c], -c))
        heading = int(np.flatnonzero(nb == target)[0])
        now = state % 4
        if heading == now:
            return Action(MOVE_AHEAD)
        return Action(ROTATE_RIGHT if (heading - now) % 4 == 1 else ROTATE_LEFT)
