"""Distance fields with per-source starting costs (multi-stage plans).

``staged_field(grid, initial)`` returns, for every state ``x``, the minimum over sources
``s`` of ``dist(x, s) + initial[s]`` (``initial`` is :data:`UNREACHABLE` for non-sources):
the cost of reaching a stage's goal and then finishing the remaining stages from there.
:func:`staged_field_reference` is Dial's bucket algorithm run backwards over the
predecessor table, one level at a time with numpy; :func:`staged_field` computes the same
field with a compiled two-queue search.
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
