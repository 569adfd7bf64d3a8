"""Distance fields with per-source starting costs (multi-stage plans).

``staged_field(grid, initial)`` returns, for every state ``x``, the minimum over sources
``s`` of ``dist(x, s) + initial[s]`` (``initial`` is :data:`UNREACHABLE` for non-sources):
the cost of reaching a stage's goal and then finishing the remaining stages from there.
:func:`staged_field_reference` is Dial's bucket algorithm run backwards over the
predecessor table, one level at a time with numpy; :func:`staged_field` computes the same
field with a compiled two-queue search.

:func:`stage_before` is one step of a route's fields built backwards: the initial costs
of a stage whose goal states are followed by a tail with field ``after``, and their staged
field, in one compiled call (:func:`stage_before_reference` is its numpy definition).
"""

from __future__ import annotations

import numba
import numpy as np

from emtp_bench.nav.grid import NavGrid
from emtp_bench.nav.paths import UNREACHABLE, _search_table


def staged_field(
    grid: NavGrid, initial: np.ndarray, blocked: np.ndarray | None = None
) -> np.ndarray:
    """int32 field: min over sources of (actions to reach the source + its initial cost)."""
    table = _search_table(grid, blocked if blocked is not None and blocked.any() else None)
    initial = np.asarray(initial)
    sources = np.flatnonzero(initial < UNREACHABLE)
    costs = initial[sources].astype(np.int64)
    order = np.argsort(costs, kind="stable")
    return _staged_kernel(table, grid.n_states, sources[order].astype(np.int64), costs[order])


@numba.njit(cache=True, nogil=True)
def _staged_kernel(table, n, sources, costs):  # pragma: no cover - compiled
    """Unit-cost shortest distances from ``sources`` (ascending ``costs``, their starting
    values) over ``table`` (predecessors; ``n`` where there is none): nodes leave in
    nondecreasing distance, taken from the sorted sources or from the FIFO of reached
    nodes, whichever is nearer; each node is expanded once."""
    dist = np.full(n, np.int64(UNREACHABLE), dtype=np.int64)
    for q in range(sources.size):
        if costs[q] < dist[sources[q]]:
            dist[sources[q]] = costs[q]
    done = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int64)
    head = 0
    tail = 0
    q = 0
    while q < sources.size or head < tail:
        if head == tail or (q < sources.size and costs[q] <= dist[queue[head]]):
            node = sources[q]
            q += 1
        else:
            node = queue[head]
            head += 1
        if done[node]:
            continue
        done[node] = True
        d = dist[node] + 1
        for a in range(table.shape[1]):
            p = table[node, a]
            if p < n and d < dist[p]:
                dist[p] = d
                queue[tail] = p
                tail += 1
    out = np.empty(n, dtype=np.int32)
    for s in range(n):
        out[s] = dist[s] if dist[s] < UNREACHABLE else UNREACHABLE
    return out


def stage_before(
    grid: NavGrid, goal_states: np.ndarray, after: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(int32 field, int64 initial) of a stage ending at ``goal_states`` (one action, the
    interaction) followed by a tail that takes ``after[x]`` actions from state ``x``:
    ``initial[s] = after[s] + 1`` at the goal states where the tail is reachable
    (:data:`UNREACHABLE` elsewhere) and the field is ``staged_field(grid, initial)``."""
    goals = np.asarray(goal_states, dtype=np.int64)
    return _stage_before_kernel(grid.search_table, grid.n_states, goals, np.asarray(after))


@numba.njit(cache=True, nogil=True)
def _stage_before_kernel(table, n, goals, after):  # pragma: no cover - compiled
    """:func:`stage_before_reference` over the search ``table``: the initial costs, then
    :func:`_staged_kernel` from the sources in state order, stably sorted by cost."""
    initial = np.full(n, np.int64(UNREACHABLE), dtype=np.int64)
    for g in goals:
        cost = np.int64(after[g])
        if cost < UNREACHABLE:
            initial[g] = cost + 1
    count = 0
    for s in range(n):
        if initial[s] < UNREACHABLE:
            count += 1
    sources = np.empty(count, dtype=np.int64)
    k = 0
    for s in range(n):
        if initial[s] < UNREACHABLE:
            sources[k] = s
            k += 1
    costs = initial[sources]
    order = np.argsort(costs, kind="mergesort")
    return _staged_kernel(table, n, sources[order], costs[order]), initial


def stage_before_reference(
    grid: NavGrid, goal_states: np.ndarray, after: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`stage_before` with numpy and :func:`staged_field_reference`."""
    initial = np.full(grid.n_states, UNREACHABLE, dtype=np.int64)
    cost = after[goal_states].astype(np.int64)
    ok = cost < UNREACHABLE
    initial[goal_states[ok]] = cost[ok] + 1
    return staged_field_reference(grid, initial), initial


def staged_field_reference(
    grid: NavGrid, initial: np.ndarray, blocked: np.ndarray | None = None
) -> np.ndarray:
    """:func:`staged_field` as Dial's bucket algorithm, one level at a time with numpy."""
    n = grid.n_states
    table = _search_table(grid, blocked if blocked is not None and blocked.any() else None)
    dist = np.full(n + 1, UNREACHABLE, dtype=np.int64)
    dist[n] = -1  # the sentinel never improves
    sources = np.flatnonzero(initial < UNREACHABLE)
    if sources.size == 0:
        return np.full(n, UNREACHABLE, dtype=np.int32)
    costs = initial[sources].astype(np.int64)
    dist[sources] = costs
    order = np.argsort(costs, kind="stable")
    sources, costs = sources[order], costs[order]
    level = int(costs[0])
    next_source = int(np.searchsorted(costs, level, side="right"))
    frontier = sources[:next_source]
    while True:
        if frontier.size:
            cand = table[frontier].ravel()
            cand = cand[dist[cand] > level + 1]
            if cand.size:
                dist[cand] = level + 1
                cand = np.unique(cand)
        else:
            cand = np.empty(0, dtype=np.int64)
        level += 1
        if next_source < sources.size and costs[next_source] <= level:
            upto = int(np.searchsorted(costs, level, side="right"))
            fresh = sources[next_source:upto]
            fresh = fresh[dist[fresh] == level]
            cand = np.union1d(cand, fresh)
            next_source = upto
        if cand.size == 0:
            if next_source >= sources.size:
                break
            level = int(costs[next_source]) - 1
            frontier = cand
            continue
        frontier = cand
    out = dist[:n]
    out[out < 0] = UNREACHABLE
    return out.astype(np.int32)
