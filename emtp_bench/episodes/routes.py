"""Routes: one agent doing several chains in a given order, with joint cost fields.

A route uses the chains' stages, which hold only the instances the rules let act on the
chain's object (:mod:`emtp_bench.episodes.chains`).

A route for the chain order ``(c1, ..., ck)`` concatenates the chains' stages. A chain that
ends in heat, cool or clean leaves its object in the hand, so when another chain follows
it the route inserts a **park** stage: ``PutObject`` on any static receptacle that accepts
the held type (the object keeps its flag, so the goal is unaffected). ``fields[k][x]`` is
the number of actions needed from state ``x`` to finish stages ``k..`` of the whole route,
built backwards with :func:`~emtp_bench.nav.staged.staged_field` from the fields of the
route's tail, so the cost of a second chain is counted from wherever the first one can
best end, not from one fixed end state.

:class:`Routes` memoises the fields per chain order (they do not depend on the agents'
start states): the route ``(c1, c2, ...)`` reuses the fields of ``(c2, ...)`` and
computes ``len(stages of c1) + [1 park]`` new fields.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from emtp_bench.episodes.chains import Chain, Stage
from emtp_bench.nav.paths import UNREACHABLE
from emtp_bench.nav.staged import stage_before
from emtp_bench.sim.actions import PUT
from emtp_bench.sim.world import World

NOT_IN = 1 << 40  # a floor for a chain outside the subset: above any bound


@dataclass(frozen=True)
class Route:
    """Stages and cost fields of one agent's chain order (the same layout as a Chain)."""

    order: tuple[int, ...]  # chain indices, in execution order
    stages: tuple[Stage, ...]
    fields: tuple[np.ndarray, ...]  # fields[k][x]: actions to finish stages k.. from x
    initial: tuple[np.ndarray, ...]  # initial[k][s]: cost of finishing from goal state s of k


def park_stage(world: World, object_type: str) -> Stage:
    """PutObject on any receptacle that accepts ``object_type`` and cannot be carried."""
    instances = tuple(
        k
        for k, t in enumerate(world.types)
        if world.receptacle[k]
        and not world.pickupable[k]
        and world.poses[k]
        and world.rules.accepts(t, object_type)
    )
    types = tuple(sorted({world.types[k] for k in instances}))
    states = sorted(set().union(*(world.poses[k] for k in instances))) if instances else []
    return Stage(PUT, types, np.asarray(states, dtype=np.int64), instances)


def _prepend(world: World, stages: Sequence[Stage], tail: np.ndarray | None):
    """Fields and initial costs of ``stages`` followed by a tail whose field is ``tail``
    (``None``: nothing follows)."""
    fields: list[np.ndarray] = []
    initial: list[np.ndarray] = []
    after = np.zeros(world.n_states, dtype=np.int32) if tail is None else tail
    for stage in reversed(stages):
        after, init = stage_before(world.grid, stage.goal_states, after)
        fields.append(after)
        initial.append(init)
    return fields[::-1], initial[::-1]


class Routes:
    """Memoised routes over the chains of one task (one world)."""

    def __init__(self, world: World, chains: Sequence[Chain]):
        self.world = world
        self.chains = tuple(chains)
        self.stages = tuple(ch.stages for ch in chains)
        self._routes: dict[tuple[int, ...], Route] = {}
        self._parks: dict[int, Stage] = {}
        self._parked: dict[tuple[int, tuple[int, ...]], tuple[np.ndarray, np.ndarray]] = {}
        self._gaps: dict[tuple[int, int], int] = {}
        self._orders: dict[tuple[int, ...], tuple[tuple[int, tuple[int, ...]], ...]] = {}
        self._floors: dict[tuple[int, ...], tuple[int, ...]] = {}
        self._floor_rows: np.ndarray | None = None
        #: collision repair's space-time plans of one agent, by (start state, chain order,
        #: cells over time of the agents planned before it, horizon), for the task's other
        #: allocations and episodes (:func:`emtp_bench.episodes.expert._prioritized`)
        self.plans: dict[tuple, tuple | None] = {}

    def holds_after(self, c: int) -> bool:
        """Whether chain ``c`` ends with its object still in the hand."""
        return self.stages[c][-1].code != PUT

    def park(self, c: int) -> Stage:
        if c not in self._parks:
            self._parks[c] = park_stage(self.world, self.chains[c].object_type)
        return self._parks[c]

    def _parked_field(self, c: int, tail: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(field, initial) of parking chain ``c``'s object, then doing ``tail``."""
        key = (c, tail)
        if key not in self._parked:
            fields, initial = _prepend(self.world, [self.park(c)], self.route(tail).fields[0])
            self._parked[key] = (fields[0], initial[0])
        return self._parked[key]

    def route(self, order: tuple[int, ...]) -> Route:
        """The route of ``order`` (a tuple of distinct chain indices), memoised."""
        found = self._routes.get(order)
        if found is not None:
            return found
        head = self.stages[order[0]]
        if len(order) == 1:
            fields, initial = _prepend(self.world, head, None)
            route = Route(order, head, tuple(fields), tuple(initial))
        else:
            tail = self.route(order[1:])
            stages, fields, initial = list(tail.stages), list(tail.fields), list(tail.initial)
            if self.holds_after(order[0]):
                parked, init = self._parked_field(order[0], order[1:])
                stages.insert(0, self.park(order[0]))
                fields.insert(0, parked)
                initial.insert(0, init)
            more, more_init = _prepend(self.world, head, fields[0])
            route = Route(
                order,
                (*head, *stages),
                (*more, *fields),
                (*more_init, *initial),
            )
        self._routes[order] = route
        return route

    def single(self, c: int) -> np.ndarray:
        """Actions to do chain ``c`` alone, from every state."""
        return self.route((c,)).fields[0]

    def cost(self, order: tuple[int, ...], state: int) -> int:
        """Actions for one agent at ``state`` to do ``order`` (:data:`UNREACHABLE` if it
        cannot); 0 for the empty order."""
        return int(self.route(order).fields[0][state]) if order else 0

    def gap(self, c: int, d: int) -> int:
        """Fewest actions, over the end states of chain ``c``, to do chain ``d`` next (with
        the park when ``c`` holds its object): a lower bound on that part of any route."""
        key = (c, d)
        if key not in self._gaps:
            field = self._parked_field(c, (d,))[0] if self.holds_after(c) else self.single(d)
            ends = self.stages[c][-1].goal_states
            self._gaps[key] = int(field[ends].min()) if ends.size else UNREACHABLE
        return self._gaps[key]

    def bound(self, order: tuple[int, ...], state: int) -> int:
        """Lower bound on :meth:`cost`: the first chain alone from ``state`` plus the gaps
        between consecutive chains."""
        total = int(self.single(order[0])[state])
        for c, d in zip(order, order[1:], strict=False):
            if total >= UNREACHABLE:
                break
            total += self.gap(c, d)
        return min(total, UNREACHABLE)

    def orders(self, subset: tuple[int, ...]) -> tuple[tuple[int, tuple[int, ...]], ...]:
        """``(gaps, order)`` for every order of ``subset`` (distinct chain indices), with
        ``gaps`` the sum of :meth:`gap` between its consecutive chains: :meth:`bound` from
        state ``x`` is ``min(single(order[0])[x] + gaps, UNREACHABLE)``. Memoised."""
        found = self._orders.get(subset)
        if found is None:
            found = tuple(
                (sum(self.gap(c, d) for c, d in zip(o, o[1:], strict=False)), o)
                for o in itertools.permutations(subset)
            )
            self._orders[subset] = found
        return found

    def floors(self, subset: tuple[int, ...]) -> tuple[int, ...]:
        """Per chain of ``subset`` (in its order), the fewest :meth:`orders` gaps of an
        order starting with it, so the least bound of ``subset`` from ``x`` is
        ``min(min_i single(subset[i])[x] + floors[i], UNREACHABLE)``. Memoised."""
        found = self._floors.get(subset)
        if found is None:
            best = dict.fromkeys(subset, None)
            for gaps, order in self.orders(subset):
                if best[order[0]] is None or gaps < best[order[0]]:
                    best[order[0]] = gaps
            found = self._floors[subset] = tuple(best[c] for c in subset)
        return found

    def floor_rows(self) -> np.ndarray:
        """``rows[mask, c]``: :meth:`floors` of chain ``c`` in the subset of bit mask
        ``mask`` (int64, :data:`NOT_IN` where ``c`` is not in it), so the least bound of
        every subset from ``x`` is ``min((rows + singles(x)).min(axis=1), UNREACHABLE)``
        (and 0 for the empty subset). Memoised."""
        if self._floor_rows is None:
            m = len(self.chains)
            rows = np.full((1 << m, m), NOT_IN, dtype=np.int64)
            for mask in range(1, 1 << m):
                subset = tuple(c for c in range(m) if mask >> c & 1)
                rows[mask, list(subset)] = self.floors(subset)
            self._floor_rows = rows
        return self._floor_rows
