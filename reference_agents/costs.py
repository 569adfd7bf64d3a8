"""Costs of finishing a chain, used both to allocate and to choose which instance to walk to.

:class:`ChainCosts` estimates in moves: shortest paths on the map prior between the cells
from which instances can be reached. Picking instance ``k`` costs the walk to ``k`` plus what
remains after it: the walk from ``k`` to the nearest known instance of an implicit
receptacle type and, for Type III, on to the named receptacle. Receptacles not yet seen add
nothing (their share is unknown and the same for every agent).

:class:`StageFields` is the oracles' cost model, the expert's: the number of actions (moves,
turns and one per interaction) to finish a sequence of stages from every (cell, heading)
state, each stage ending at an interaction pose of one of its instances.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence

import numpy as np

from emtp_bench.nav import UNREACHABLE, NavGrid, distance_field
from emtp_bench.nav.staged import staged_field
from emtp_bench.sim.actions import PUT
from reference_agents.decomposition import TaskModel
from reference_agents.knowledge import Knowledge

INF = 1e6
STAGE_CACHE = 256  # staged fields kept per episode


class ChainCosts:
    """Costs for one task, knowledge and current receptacle choice of implicit slot
    ``slot`` (Types I-III have one)."""

    def __init__(
        self,
        task: TaskModel,
        knowledge: Knowledge,
        receptacles: tuple[str, ...],
        slot: int = 0,
    ):
        self.task = task
        self.knowledge = knowledge
        self.table = knowledge.table
        self.dist = knowledge.prior.dist
        held_type = task.slot_object(slot)
        self.r_pool = usable_of(knowledge, receptacles, task.act_code, held_type)
        put = (task.put_receptacle,) if task.put_receptacle and task.task_type == "III" else ()
        self.p_pool = usable_of(knowledge, put, PUT, held_type)
        self._r_after: dict[int, float] = {}
        self._after: dict[int, float] = {}
        self._between = self.table.between

    def cells(self, k: int) -> np.ndarray:
        knowledge = self.knowledge
        if k not in knowledge.placed and k not in knowledge.holder:
            return self.table.cells[k]
        poses = knowledge.location(k)
        return np.unique(poses >> 2) if poses.size else poses

    def between(self, a: int, b: int) -> float:
        """Moves between the reach cells of two instances (where they are believed to be)."""
        ka, kb = self.knowledge.anchor(a), self.knowledge.anchor(b)
        key = (ka, kb) if ka <= kb else (kb, ka)
        value = self._between.get(key)
        if value is None:
            ca, cb = self.table.cells[ka], self.table.cells[kb]
            value = float(self.dist[np.ix_(ca, cb)].min()) if ca.size and cb.size else INF
            self._between[key] = value
        return value

    def r_after(self, r: int) -> float:
        """From receptacle instance ``r`` (after acting there) to the end of the chain."""
        if not self.p_pool:
            return 0.0
        if r not in self._r_after:
            self._r_after[r] = min(self.between(r, p) for p in self.p_pool)
        return self._r_after[r]

    def after_pick(self, k: int) -> float:
        """From a picked instance ``k`` to the end of the chain."""
        if not self.r_pool:
            return 0.0
        if k not in self._after:
            self._after[k] = min(self.between(k, r) + self.r_after(r) for r in self.r_pool)
        return self._after[k]

    @staticmethod
    def reach(drow: np.ndarray, cells: np.ndarray) -> float:
        return float(drow[cells].min()) if cells.size else INF

    def best_pick(self, drow: np.ndarray, pool: Sequence[int]) -> tuple[float, int | None]:
        """(cost, instance) of the cheapest pick among ``pool`` from a cell's distance row."""
        best, choice = INF, None
        for k in pool:
            cost = self.reach(drow, self.cells(k)) + self.after_pick(k)
            if cost < best:
                best, choice = cost, k
        return best, choice

    def best_target(
        self, drow: np.ndarray, pool: Sequence[int], then_put: bool
    ) -> tuple[float, int | None]:
        """(cost, instance) of the cheapest receptacle among ``pool`` (``then_put``: the
        Type III put still follows)."""
        best, choice = INF, None
        for r in pool:
            cost = self.reach(drow, self.cells(r)) + (self.r_after(r) if then_put else 0.0)
            if cost < best:
                best, choice = cost, r
        return best, choice


def chain_costs(
    task: TaskModel, knowledge: Knowledge, receptacles: tuple[str, ...], slot: int = 0
) -> ChainCosts:
    """The :class:`ChainCosts` of a chain, kept in the knowledge's memo until it changes
    (its pools and remembered costs follow from what the knowledge holds then)."""
    memo = knowledge.memo()
    key = ("chain_costs", task.memo_key, receptacles, slot)
    found = memo.get(key)
    if found is None:
        found = ChainCosts(task, knowledge, receptacles, slot=slot)
        memo[key] = found
    return found


def usable_of(
    knowledge: Knowledge, rtypes: Sequence[str], code: int, held_type: str | None
) -> list[int]:
    """Known instances of any of ``rtypes`` on which action ``code`` may work."""
    out: list[int] = []
    for rtype in dict.fromkeys(rtypes):
        out += knowledge.usable(rtype, code, held_type)
    return out


def drop_pool(knowledge: Knowledge, otype: str) -> list[int]:
    """Known fixed receptacles that accept ``otype``, where a finished object is put down."""
    table = knowledge.table
    rules = table.world.rules
    pool = [
        r
        for t, insts in knowledge.seen_types.items()
        if rules.accepts(t, otype)
        for r in insts
        if table.receptacle[r] and not table.pickupable[r] and r not in knowledge.unusable
    ]
    return sorted(r for r in pool if knowledge.location(r).size)


def goal_states(knowledge: Knowledge, pool: Sequence[int]) -> np.ndarray:
    """The interaction poses of ``pool``'s instances where they are believed to be (sorted
    state ids; kept in the knowledge's memo until it changes, so callers must not modify
    the array)."""
    memo = knowledge.memo()
    key = ("goal_states", tuple(pool))
    found = memo.get(key)
    if found is None:
        found = _goal_states(knowledge, pool)
        memo[key] = found
    return found


def _goal_states(knowledge: Knowledge, pool: Sequence[int]) -> np.ndarray:
    poses = [knowledge.location(k) for k in pool]
    poses = [p for p in poses if p.size]
    return np.unique(np.concatenate(poses)) if poses else np.zeros(0, dtype=np.int64)


class StageFields:
    """Staged cost fields of one grid, cached (least recently used) by their stages.

    A stage is a sorted array of goal states; finishing it costs the actions to reach one of
    them plus one for the interaction there."""

    def __init__(self, grid: NavGrid):
        self.grid = grid
        self._fields: OrderedDict[tuple, np.ndarray] = OrderedDict()

    def _get(self, key: tuple, build) -> np.ndarray:
        field = self._fields.get(key)
        if field is None:
            field = build()
            field.setflags(write=False)
            self._fields[key] = field
            while len(self._fields) > STAGE_CACHE:
                self._fields.popitem(last=False)
        else:
            self._fields.move_to_end(key)
        return field

    def initial(self, stages: Sequence[np.ndarray]) -> np.ndarray:
        """Per state, the cost of acting there for the first stage and finishing the rest
        (:data:`UNREACHABLE` off the first stage's goal states)."""
        key = ("initial", *(s.tobytes() for s in stages))

        def build() -> np.ndarray:
            init = np.full(self.grid.n_states, UNREACHABLE, dtype=np.int64)
            goals = stages[0]
            if not goals.size:
                return init
            after = np.zeros(goals.size, dtype=np.int64)
            if len(stages) > 1:
                after = self.chain(stages[1:])[goals].astype(np.int64)
            init[goals] = np.where(after < UNREACHABLE, after + 1, UNREACHABLE)
            return init

        return self._get(key, build)

    def chain(self, stages: Sequence[np.ndarray], blocked: Sequence[int] = ()) -> np.ndarray:
        """Actions to finish ``stages`` from every state (``blocked`` cells may not be
        entered on the way to the first stage)."""
        if not stages:
            return np.zeros(self.grid.n_states, dtype=np.int32)
        blocked = tuple(sorted(set(int(c) for c in blocked)))
        key = ("chain", blocked, *(s.tobytes() for s in stages))

        def build() -> np.ndarray:
            if len(stages) == 1 and not blocked:
                to_goal = distance_field(self.grid, stages[0]).astype(np.int64)
                return np.where(to_goal < UNREACHABLE, to_goal + 1, UNREACHABLE).astype(np.int32)
            mask = None
            if blocked:
                mask = np.zeros(self.grid.n_cells, dtype=bool)
                mask[list(blocked)] = True
            return staged_field(self.grid, self.initial(stages), mask)

        return self._get(key, build)

    def cost(self, state: int, stages: Sequence[np.ndarray]) -> float:
        """Actions to finish ``stages`` from ``state`` (``INF`` if impossible)."""
        if any(not s.size for s in stages):
            return INF
        value = int(self.chain(stages)[state])
        return INF if value >= UNREACHABLE else float(value)
