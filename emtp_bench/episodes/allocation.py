"""Exact joint allocation of chains to agents, ignoring collisions.

An allocation gives every chain to one agent and each agent an order of its chains; agent
``a`` doing order ``o`` costs ``cost(a, o) = route(o).fields[0][start_a]`` actions
(:mod:`emtp_bench.episodes.routes`). An allocation's key is

    (makespan, total, allocation) = (max_a cost(a, o_a), sum_a cost(a, o_a), (o_0, o_1, ...))

and :func:`allocations` yields every feasible allocation in increasing key order (lazily),
so the first is the collision-ignoring optimum and its makespan the lower bound.

Search: for each (agent, chain subset) the order is chosen exactly, by trying the orders in
increasing ``Routes.bound`` and stopping once the bound exceeds the best cost found. Each
partition of the chains over the agents (``n_agents ** n_chains``) enters a heap keyed by
its lower bound ``(max_a lb(a, S_a), sum_a lb(a, S_a))``; a popped bound is replaced by the
exact key, a popped exact key is yielded. For ``m`` chains and ``n`` agents that is at most
``n ** m`` partitions (243 for 5 x 3) and ``sum_k m! / (m - k)!`` chain orders (325 for
5), whose fields are memoised per task.

Each agent's least bound of every chain subset comes from the chain orders' gap sums,
memoised per task (:meth:`Routes.orders`, :meth:`Routes.floors`), and the partitions of
``m`` chains over ``n`` agents are enumerated once per ``(n, m)``. :func:`allocations_reference`
is the plain definition (every order's :meth:`Routes.bound` per agent and subset), kept
for the tests that compare the two.
"""

from __future__ import annotations

import functools
import heapq
import itertools
from collections.abc import Iterator, Sequence

import numpy as np

from emtp_bench.episodes.routes import Routes
from emtp_bench.nav.paths import UNREACHABLE

Allocation = tuple[tuple[int, ...], ...]


class _AgentCostsReference:
    """Best order and cost per (agent, chain subset), with lower bounds, memoised."""

    def __init__(self, routes: Routes, starts: Sequence[int]):
        self.routes = routes
        self.starts = tuple(starts)
        self._orders: dict[tuple[int, ...], list[tuple[int, tuple[int, ...]]]] = {}
        self._best: dict[tuple[int, tuple[int, ...]], tuple[int, tuple[int, ...]]] = {}

    def _ranked(self, agent: int, subset: tuple[int, ...]) -> list[tuple[int, tuple[int, ...]]]:
        key = (agent, subset)
        if key not in self._orders:
            s = self.starts[agent]
            self._orders[key] = sorted(
                (self.routes.bound(o, s), o) for o in itertools.permutations(subset)
            )
        return self._orders[key]

    def bound(self, agent: int, subset: tuple[int, ...]) -> int:
        return self._ranked(agent, subset)[0][0] if subset else 0

    def best(self, agent: int, subset: tuple[int, ...]) -> tuple[int, tuple[int, ...]]:
        """(fewest actions, first order reaching it); cost UNREACHABLE if none can."""
        if not subset:
            return 0, ()
        key = (agent, subset)
        if key not in self._best:
            best = (UNREACHABLE, subset)
            for lower, order in self._ranked(agent, subset):
                if (lower, order) > best:
                    break
                cost = self.routes.cost(order, self.starts[agent])
                if (cost, order) < best:
                    best = (cost, order)
            self._best[key] = best
        return self._best[key]


def _refined(heap: list[tuple], costs) -> Iterator[tuple[int, int, Allocation]]:
    """Best-first search from ``heap`` of ``(bound makespan, bound total, 0, subsets)``
    entries: a popped bound is replaced by the subsets' exact best orders (``costs.best``),
    and exact entries come out as ``(makespan, total, allocation)`` in increasing order."""
    heapq.heapify(heap)
    while heap:
        makespan, total, exact, item = heapq.heappop(heap)
        if exact:
            yield makespan, total, item
            continue
        best = [costs.best(a, s) for a, s in enumerate(item)]
        if all(c < UNREACHABLE for c, _o in best):
            cs = [c for c, _o in best]
            heapq.heappush(heap, (max(cs), sum(cs), 1, tuple(o for _c, o in best)))


def allocations_reference(
    routes: Routes, starts: Sequence[int]
) -> Iterator[tuple[int, int, Allocation]]:
    """:func:`allocations` by its definition (the reference the tests compare it with)."""
    n, m = len(starts), len(routes.chains)
    costs = _AgentCostsReference(routes, starts)
    heap: list[tuple] = []
    for mapping in itertools.product(range(n), repeat=m):
        subsets = tuple(tuple(c for c in range(m) if mapping[c] == a) for a in range(n))
        bounds = [costs.bound(a, s) for a, s in enumerate(subsets)]
        if max(bounds) < UNREACHABLE:
            heap.append((max(bounds), sum(bounds), 0, subsets))
    yield from _refined(heap, costs)


@functools.lru_cache(maxsize=64)
def _partitions(n: int, m: int) -> tuple[tuple[tuple[int, ...], tuple[tuple[int, ...], ...]], ...]:
    """``(masks, subsets)`` of every map of ``m`` chains to ``n`` agents, in
    ``itertools.product`` order: agent ``a`` gets the chains of bit mask ``masks[a]``,
    ``subsets[a]`` in increasing order."""
    out = []
    for mapping in itertools.product(range(n), repeat=m):
        masks = [0] * n
        for c, a in enumerate(mapping):
            masks[a] |= 1 << c
        out.append((tuple(masks), tuple(_subset(mask) for mask in masks)))
    return tuple(out)


@functools.lru_cache(maxsize=64)
def _mask_array(n: int, m: int) -> np.ndarray:
    """The masks of :func:`_partitions` as an int64 array, one row per partition."""
    return np.array([masks for masks, _subsets in _partitions(n, m)], dtype=np.int64)


@functools.lru_cache(maxsize=1024)
def _subset(mask: int) -> tuple[int, ...]:
    return tuple(c for c in range(mask.bit_length()) if mask >> c & 1)


class _AgentCosts:
    """:class:`_AgentCostsReference` from the task's memoised chain orders: an order's
    bound from agent ``a``'s start is its first chain's single cost plus its gap sum."""

    def __init__(self, routes: Routes, starts: Sequence[int]):
        self.routes = routes
        self.starts = tuple(starts)
        m = len(routes.chains)
        #: singles[a][c]: actions for agent a to do chain c alone
        self.singles = [[int(routes.single(c)[s]) for c in range(m)] for s in self.starts]
        self._best: dict[tuple[int, tuple[int, ...]], tuple[int, tuple[int, ...]]] = {}

    def bound_rows(self) -> np.ndarray:
        """The least bound of every chain subset per agent, int64 (agents, bit masks; 0 for
        the empty subset), from :meth:`Routes.floor_rows`."""
        rows = self.routes.floor_rows()
        singles = np.array(self.singles, dtype=np.int64)  # (agents, chains)
        out = np.minimum((rows[None, :, :] + singles[:, None, :]).min(axis=2), UNREACHABLE)
        out[:, 0] = 0
        return out

    def best(self, agent: int, subset: tuple[int, ...]) -> tuple[int, tuple[int, ...]]:
        """(fewest actions, first order reaching it); cost UNREACHABLE if none can."""
        if not subset:
            return 0, ()
        key = (agent, subset)
        found = self._best.get(key)
        if found is None:
            single = self.singles[agent]
            ranked = sorted(
                (min(single[o[0]] + gaps, UNREACHABLE), o) for gaps, o in self.routes.orders(subset)
            )
            start = self.starts[agent]
            route = self.routes.route
            found = (UNREACHABLE, subset)
            for lower, order in ranked:
                if (lower, order) > found:
                    break
                cost = int(route(order).fields[0][start])  # Routes.cost of a non-empty order
                if (cost, order) < found:
                    found = (cost, order)
            self._best[key] = found
        return found


def _refined_fast(heap: list[tuple], costs: _AgentCosts) -> Iterator[tuple[int, int, Allocation]]:
    """:func:`_refined` reading ``costs``' memo of exact best orders directly (one call
    of :meth:`_AgentCosts.best` per (agent, subset) rather than per popped entry)."""
    heapq.heapify(heap)
    memo = costs._best
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        makespan, total, exact, item = pop(heap)
        if exact:
            yield makespan, total, item
            continue
        top = total = 0
        orders = []
        for a, subset in enumerate(item):
            if subset:
                found = memo.get((a, subset))
                if found is None:
                    found = costs.best(a, subset)
                cost, order = found
                if cost >= UNREACHABLE:
                    break
                top = max(top, cost)
                total += cost
                orders.append(order)
            else:
                orders.append(())
        else:
            push(heap, (top, total, 1, tuple(orders)))


def allocations(routes: Routes, starts: Sequence[int]) -> Iterator[tuple[int, int, Allocation]]:
    """Every feasible allocation as ``(makespan, total, allocation)``, in increasing order."""
    n, m = len(starts), len(routes.chains)
    costs = _AgentCosts(routes, starts)
    lower = costs.bound_rows()
    bounds = lower[np.arange(n), _mask_array(n, m)]  # (partitions, agents)
    tops, totals = bounds.max(axis=1), bounds.sum(axis=1)
    keep = np.flatnonzero(tops < UNREACHABLE)
    parts = _partitions(n, m)
    heap = [
        (top, total, 0, parts[k][1])
        for top, total, k in zip(
            tops[keep].tolist(), totals[keep].tolist(), keep.tolist(), strict=True
        )
    ]
    yield from _refined_fast(heap, costs)
