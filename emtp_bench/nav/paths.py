"""Shortest action sequences over (cell, heading) states.

A distance field holds, for every state of a :class:`~emtp_bench.nav.grid.NavGrid`, the minimum
number of unit-cost actions (``MoveAhead``, ``RotateLeft``, ``RotateRight``) needed to reach any
state of a goal set, or :data:`UNREACHABLE`. Fields are computed by a multi-source breadth-first
search run backwards from the goals over the grid's predecessor table, one whole level per step.

``blocked_cells`` (cell indices) marks cells that ``MoveAhead`` may not enter, such as cells held by
other agents. A state on a blocked cell is still a valid start: it can turn and move off the cell.
A field computed with blocked cells must be followed with the same blocked cells.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Iterable, Sequence

import numba
import numpy as np
from numpy.typing import ArrayLike

from emtp_bench.nav.grid import (
    ACTIONS,
    MOVE_AHEAD,
    N_HEADINGS,
    InvalidStateError,
    NavError,
    NavGrid,
)

UNREACHABLE: int = int(np.iinfo(np.int32).max)
"""Field value of a state from which no goal state can be reached (2**31 - 1)."""


class UnreachableError(NavError):
    """No goal state can be reached from the requested start state."""


class FieldMismatchError(NavError, ValueError):
    """A distance field does not belong to the grid (or blocked cells) it is used with."""


def _goal_array(grid: NavGrid, goal_states: ArrayLike) -> np.ndarray:
    return np.unique(grid.check_states(np.atleast_1d(np.asarray(goal_states))))


def _blocked_mask(grid: NavGrid, blocked_cells: ArrayLike | None) -> np.ndarray | None:
    if blocked_cells is None:
        return None
    cells = np.atleast_1d(np.asarray(blocked_cells))
    if cells.size == 0:
        return None
    if cells.dtype == np.bool_ or not np.issubdtype(cells.dtype, np.integer):
        raise InvalidStateError(
            f"blocked_cells must be integer cell indices, got dtype {cells.dtype}"
        )
    bad = (cells < 0) | (cells >= grid.n_cells)
    if np.any(bad):
        raise InvalidStateError(
            f"blocked cell index {int(cells[bad][0])} is out of range for a grid of "
            f"{grid.n_cells} cells (0..{grid.n_cells - 1})"
        )
    mask = np.zeros(grid.n_cells, dtype=bool)
    mask[cells] = True
    return mask


def _search_table(grid: NavGrid, blocked: np.ndarray | None) -> np.ndarray:
    """Predecessor table with -1 replaced by the local sentinel ``n_states`` (without
    ``blocked``, the grid's read-only :attr:`~emtp_bench.nav.grid.NavGrid.search_table`)."""
    if blocked is None:
        return grid.search_table
    table = grid.search_table.copy()
    table[np.repeat(blocked, N_HEADINGS), MOVE_AHEAD] = grid.n_states
    return table


def _reverse_bfs(table: np.ndarray, n_states: int, goals: Sequence[np.ndarray]) -> np.ndarray:
    """(k, n_states) int32 fields for ``k`` goal sets: :func:`_reverse_bfs_reference`
    computed by the compiled queue search :func:`_bfs_kernel` (the same fields)."""
    if not goals:
        return np.empty((0, n_states), dtype=np.int32)
    offsets = np.zeros(len(goals) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([g.size for g in goals])
    flat = np.concatenate(goals).astype(np.int64)
    return _bfs_kernel(np.ascontiguousarray(table, dtype=np.int64), n_states, flat, offsets)


@numba.njit(cache=True, nogil=True)
def _bfs_kernel(table, n_states, goals, offsets):  # pragma: no cover - compiled
    """Breadth-first search from ``goals[offsets[m]:offsets[m + 1]]`` for each set ``m``
    over ``table`` (predecessors; ``n_states`` where there is none), one FIFO queue."""
    k = offsets.size - 1
    out = np.full((k, n_states), UNREACHABLE, dtype=np.int32)
    queue = np.empty(n_states, dtype=np.int64)
    for m in range(k):
        dist = out[m]
        head = 0
        tail = 0
        for q in range(offsets[m], offsets[m + 1]):
            g = goals[q]
            if dist[g] == UNREACHABLE:
                dist[g] = 0
                queue[tail] = g
                tail += 1
        while head < tail:
            s = queue[head]
            head += 1
            d = dist[s] + 1
            for a in range(table.shape[1]):
                p = table[s, a]
                if p < n_states and dist[p] == UNREACHABLE:
                    dist[p] = d
                    queue[tail] = p
                    tail += 1
    return out


def _reverse_bfs_reference(
    table: np.ndarray, n_states: int, goals: Sequence[np.ndarray]
) -> np.ndarray:
    """(k, n_states) int32 fields for ``k`` goal sets, searched together level by level.

    Set ``k`` occupies the slice ``[k * (n_states + 1), (k + 1) * (n_states + 1))`` of one flat
    array whose last slot is a sentinel that counts as already reached.
    """
    k = len(goals)
    stride = n_states + 1
    dist = np.full(k * stride, UNREACHABLE, dtype=np.int32)
    dist[n_states::stride] = 0
    frontier = np.concatenate(
        [g + m * stride for m, g in enumerate(goals)] or [np.empty(0, dtype=np.int64)]
    ).astype(np.int64)
    dist[frontier] = 0
    stamp = np.empty(k * stride, dtype=np.int64)
    level = 0
    while frontier.size:
        level += 1
        if k == 1:
            cand = table[frontier].ravel()
        else:
            base = frontier - frontier % stride
            cand = (table[frontier - base] + base[:, None]).ravel()
        cand = cand[dist[cand] == UNREACHABLE]
        if cand.size == 0:
            break
        dist[cand] = level
        order = np.arange(cand.size)
        stamp[cand] = order
        frontier = cand[stamp[cand] == order]
    return dist.reshape(k, stride)[:, :n_states].copy()


def distance_field(
    grid: NavGrid, goal_states: ArrayLike, blocked_cells: ArrayLike | None = None
) -> np.ndarray:
    """Minimum number of actions from every state to any of ``goal_states``.

    Returns an int32 array of shape ``(grid.n_states,)``; goal states hold 0 and states that
    cannot reach a goal hold :data:`UNREACHABLE`. An empty goal set gives a field that is
    :data:`UNREACHABLE` everywhere. ``blocked_cells`` are cell indices ``MoveAhead`` may not enter.
    """
    goals = _goal_array(grid, goal_states)
    table = _search_table(grid, _blocked_mask(grid, blocked_cells))
    return _reverse_bfs(table, grid.n_states, [goals])[0]


def distance_fields(
    grid: NavGrid, goal_sets: Iterable[ArrayLike], blocked_cells: ArrayLike | None = None
) -> np.ndarray:
    """Distance fields of several goal sets at once: int32 array of shape ``(k, grid.n_states)``.

    Row ``m`` equals ``distance_field(grid, goal_sets[m], blocked_cells)``; the sets are searched
    together, which amortises the per-level overhead when many fields are needed.
    """
    goals = [_goal_array(grid, g) for g in goal_sets]
    if not goals:
        return np.empty((0, grid.n_states), dtype=np.int32)
    table = _search_table(grid, _blocked_mask(grid, blocked_cells))
    return _reverse_bfs(table, grid.n_states, goals)


def _check_field(grid: NavGrid, field: ArrayLike) -> np.ndarray:
    arr = np.asarray(field)
    if arr.shape != (grid.n_states,):
        raise FieldMismatchError(
            f"distance field has shape {arr.shape}, expected ({grid.n_states},) for this grid"
        )
    return arr


def _describe(grid: NavGrid, state: int) -> str:
    i, j, deg = grid.decode(state)
    return f"state {state} (cell ({i}, {j}), heading {deg})"


def _descend(
    grid: NavGrid, field: ArrayLike, start_state: int, blocked_cells: ArrayLike | None
) -> tuple[list[int], list[str]]:
    dist = _check_field(grid, field)
    start = int(grid.check_states(start_state))
    blocked = _blocked_mask(grid, blocked_cells)
    d = int(dist[start])
    if d == UNREACHABLE:
        raise UnreachableError(f"no goal state can be reached from {_describe(grid, start)}")
    if d < 0:
        raise FieldMismatchError(f"distance field holds {d} at {_describe(grid, start)}")
    succ = grid.succ
    states = [start]
    actions: list[str] = []
    s = start
    while d > 0:
        for a in range(len(ACTIONS)):
            t = int(succ[s, a])
            if t < 0 or (a == MOVE_AHEAD and blocked is not None and blocked[t // N_HEADINGS]):
                continue
            if int(dist[t]) == d - 1:
                break
        else:
            raise FieldMismatchError(
                f"no action from {_describe(grid, s)} lowers the distance field below {d}; the "
                "field was computed for another grid or other blocked cells"
            )
        s, d = t, d - 1
        states.append(s)
        actions.append(ACTIONS[a])
    return states, actions


def extract_states(
    grid: NavGrid, field: ArrayLike, start_state: int, blocked_cells: ArrayLike | None = None
) -> list[int]:
    """State ids visited from ``start_state`` to a goal along ``field``, both ends included.

    The walk takes ``field[start_state]`` actions, choosing at each state the first of
    ``MoveAhead``, ``RotateLeft``, ``RotateRight`` that lowers the field by one. Raises
    :class:`UnreachableError` if the start cannot reach a goal.
    """
    return _descend(grid, field, start_state, blocked_cells)[0]


def extract_path(
    grid: NavGrid, field: ArrayLike, start_state: int, blocked_cells: ArrayLike | None = None
) -> list[str]:
    """Action names leading from ``start_state`` to a goal along ``field``.

    Deterministic: ties are broken in the order ``MoveAhead``, ``RotateLeft``, ``RotateRight``.
    Returns ``[]`` when the start is a goal; raises :class:`UnreachableError` if no goal can be
    reached. ``blocked_cells`` must be those the field was computed with.
    """
    return _descend(grid, field, start_state, blocked_cells)[1]


def shortest_path(
    grid: NavGrid,
    start_state: int,
    goal_states: ArrayLike,
    blocked_cells: ArrayLike | None = None,
) -> list[str]:
    """Action names of one shortest path from ``start_state`` to any of ``goal_states``."""
    field = distance_field(grid, goal_states, blocked_cells)
    return extract_path(grid, field, start_state, blocked_cells)


def replay(
    grid: NavGrid,
    start_state: int,
    actions: Iterable[str],
    blocked_cells: ArrayLike | None = None,
) -> list[int]:
    """State ids visited when ``actions`` are executed from ``start_state`` (start included).

    Raises :class:`NavError` on an unknown action name or a ``MoveAhead`` into a cell that is
    not navigable or is blocked.
    """
    blocked = _blocked_mask(grid, blocked_cells)
    s = int(grid.check_states(start_state))
    states = [s]
    for step, name in enumerate(actions):
        try:
            a = ACTIONS.index(name)
        except ValueError:
            raise NavError(
                f"action {step} is {name!r}; expected one of {', '.join(ACTIONS)}"
            ) from None
        t = int(grid.succ[s, a])
        if t < 0 or (a == MOVE_AHEAD and blocked is not None and blocked[t // N_HEADINGS]):
            raise NavError(f"action {step} ({name}) is blocked at {_describe(grid, s)}")
        s = t
        states.append(s)
    return states


CacheKey = tuple[tuple[int, ...], tuple[int, ...]]


class FieldCache:
    """Distance fields of one grid, kept in a least-recently-used cache of ``maxsize`` fields.

    A field is keyed by its goal set and blocked cells (each as a sorted tuple of unique ids), so
    the same set given in any order is one entry. Cached fields are read-only int32 arrays of
    shape ``(grid.n_states,)``; each costs ``4 * n_states`` bytes.
    """

    def __init__(self, grid: NavGrid, maxsize: int = 128):
        if not isinstance(maxsize, int) or isinstance(maxsize, bool) or maxsize < 1:
            raise ValueError(f"maxsize must be a positive integer, got {maxsize!r}")
        self.grid = grid
        self.maxsize = maxsize
        self.hits = 0
        self.misses = 0
        self._fields: OrderedDict[CacheKey, np.ndarray] = OrderedDict()

    def __len__(self) -> int:
        return len(self._fields)

    def __repr__(self) -> str:
        return (
            f"FieldCache({self.grid!r}, maxsize={self.maxsize}, size={len(self)}, "
            f"hits={self.hits}, misses={self.misses})"
        )

    def clear(self) -> None:
        """Drop every cached field and reset the hit and miss counters."""
        self._fields.clear()
        self.hits = 0
        self.misses = 0

    def key(self, goal_states: ArrayLike, blocked_cells: ArrayLike | None = None) -> CacheKey:
        """Cache key of a goal set and blocked cells."""
        return self._key(goal_states, self._blocked_key(blocked_cells))

    def _blocked_key(self, blocked_cells: ArrayLike | None) -> tuple[int, ...]:
        mask = _blocked_mask(self.grid, blocked_cells)
        return () if mask is None else tuple(int(c) for c in np.flatnonzero(mask))

    def _key(self, goal_states: ArrayLike, blocked: tuple[int, ...]) -> CacheKey:
        return tuple(int(s) for s in _goal_array(self.grid, goal_states)), blocked

    def field(self, goal_states: ArrayLike, blocked_cells: ArrayLike | None = None) -> np.ndarray:
        """The distance field of ``goal_states`` (see :func:`distance_field`), from the cache."""
        return self.fields([goal_states], blocked_cells)[0]

    def fields(
        self, goal_sets: Iterable[ArrayLike], blocked_cells: ArrayLike | None = None
    ) -> list[np.ndarray]:
        """The distance field of each goal set, computing all missing ones in one search."""
        blocked = self._blocked_key(blocked_cells)
        keys = [self._key(g, blocked) for g in goal_sets]
        found: dict[CacheKey, np.ndarray] = {}
        missing: dict[CacheKey, None] = {}
        for k in keys:
            if k in found or k in missing:
                self.hits += 1
            elif k in self._fields:
                self._fields.move_to_end(k)
                found[k] = self._fields[k]
                self.hits += 1
            else:
                missing[k] = None
                self.misses += 1
        if missing:
            mask = _blocked_mask(self.grid, np.array(blocked, dtype=np.int64))
            goals = [np.array(k[0], dtype=np.int64) for k in missing]
            computed = _reverse_bfs(_search_table(self.grid, mask), self.grid.n_states, goals)
            for k, row in zip(missing, computed, strict=True):
                row.setflags(write=False)
                found[k] = row
                self._fields[k] = row
            while len(self._fields) > self.maxsize:
                self._fields.popitem(last=False)
        return [found[k] for k in keys]

    def cost(
        self,
        start_states: ArrayLike,
        goal_states: ArrayLike,
        blocked_cells: ArrayLike | None = None,
    ) -> np.ndarray:
        """int32 action counts from each start state to the nearest of ``goal_states``."""
        starts = self.grid.check_states(start_states)
        return self.field(goal_states, blocked_cells)[starts]

    def cost_matrix(
        self,
        start_states: ArrayLike,
        goal_sets: Sequence[ArrayLike],
        blocked_cells: ArrayLike | None = None,
    ) -> np.ndarray:
        """int32 array ``(len(start_states), len(goal_sets))`` of action counts (or UNREACHABLE)."""
        starts = np.atleast_1d(self.grid.check_states(start_states))
        fields = self.fields(goal_sets, blocked_cells)
        if not fields:
            return np.empty((starts.size, 0), dtype=np.int32)
        return np.stack([f[starts] for f in fields], axis=1)


def field_cache(grid: NavGrid) -> FieldCache:
    """The shared :class:`FieldCache` of ``grid`` (created on first use, default size)."""
    cache = grid.__dict__.get("_field_cache")
    if cache is None:
        cache = FieldCache(grid)
        grid.__dict__["_field_cache"] = cache
    return cache


def pairwise_cost(
    grid: NavGrid,
    sources: ArrayLike,
    goal_sets: Sequence[ArrayLike],
    blocked_cells: ArrayLike | None = None,
    cache: FieldCache | None = None,
) -> np.ndarray:
    """Action counts from each source state to each goal set.

    Returns an int32 array of shape ``(len(sources), len(goal_sets))`` whose entry ``[a, b]`` is
    the minimum number of actions from ``sources[a]`` to any state of ``goal_sets[b]``, or
    :data:`UNREACHABLE`. Fields come from ``cache`` (by default the grid's shared
    :func:`field_cache`), so repeated goal sets are searched once.
    """
    if cache is None:
        cache = field_cache(grid)
    elif cache.grid is not grid:
        raise ValueError("the FieldCache belongs to a different NavGrid")
    return cache.cost_matrix(sources, goal_sets, blocked_cells)
