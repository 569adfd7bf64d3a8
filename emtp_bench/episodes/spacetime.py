"""Collision-free planning for one agent among already planned ones (prioritized planning).

The agent searches over (stage, navigation state) pairs in time, one joint step per layer,
under the simulator's collision rule ("no entering occupied or contested cells"): with
``H(t)`` the cells of higher-priority agents at time ``t`` (an agent that has finished
keeps its cell), the agent's cell at ``t`` must avoid ``H(t + 1)``, a MoveAhead at step
``t`` must enter a cell outside ``H(t)`` and ``H(t + 1)``, and the cell where it finishes
must stay free of higher-priority agents for good.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from emtp_bench.episodes.chains import Stage
from emtp_bench.episodes.paths import MOVES, ExpertError, instance_at
from emtp_bench.sim.actions import MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT, WAIT, Action
from emtp_bench.sim.world import World

FOREVER = 2**62  # Reservations.last_held of a cell where a planned agent ends


class Reservations:
    """Cells held by planned agents over time; after its plan an agent keeps its last cell."""

    def __init__(self, n_cells: int):
        self.n_cells = n_cells
        self.tracks: list[list[int]] = []
        self._masks: np.ndarray | None = None
        self._free: np.ndarray | None = None

    def add(self, cells_over_time: list[int]) -> None:
        self.tracks.append(cells_over_time)
        self._masks = self._free = None

    def _build(self, horizon: int) -> None:
        length = max([horizon + 2, *(len(t) + 1 for t in self.tracks)])
        masks = np.zeros((length, self.n_cells), dtype=bool)
        for track in self.tracks:
            cells = np.asarray(track, dtype=np.int64)
            masks[np.arange(len(cells)), cells] = True
            masks[len(cells) :, cells[-1]] = True
        self._masks = masks
        self._free = None

    def mask(self, t: int) -> np.ndarray:
        if self._masks is None or t >= len(self._masks):
            self._build(max(t, 64))
        return self._masks[t]

    def masks(self, t: int) -> np.ndarray:
        """The (time, cell) bool table of :meth:`mask`, covering every time up to at
        least ``t``."""
        self.mask(t)
        return self._masks

    def tables(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """The (time, cell) bool tables of :meth:`mask` and :meth:`free_forever_from`,
        covering every time up to at least ``t``."""
        self.free_forever_from(t)
        return self._masks, self._free

    def free_forever_from(self, t: int) -> np.ndarray:
        """Cells no planned agent occupies at any time >= t."""
        masks = self.masks(t)
        if self._free is None:
            self._free = ~np.logical_or.accumulate(masks[::-1], axis=0)[::-1]
        return self._free[t]

    def last_held(self) -> np.ndarray:
        """int64 per cell: the last time a planned agent occupies it (-1: never;
        :data:`FOREVER` for a cell where an agent ends), so the cell is free at every time
        ``>= t`` exactly when ``last_held < t``."""
        last = np.full(self.n_cells, -1, dtype=np.int64)
        for track in self.tracks:
            cells = np.asarray(track, dtype=np.int64)
            np.maximum.at(last, cells, np.arange(len(cells), dtype=np.int64))
        for track in self.tracks:
            last[track[-1]] = FOREVER
        return last


def plan_agent(
    world: World, start: int, stages: Sequence[Stage], reserved: Reservations, horizon: int
) -> list[Action]:
    """Fewest-steps actions doing ``stages`` from ``start`` while avoiding ``reserved``.

    The layers come from the compiled search, packed per cell (:func:`_search_packed`);
    the same plan as :func:`plan_agent_reference`, which keeps the definition in numpy."""
    return _plan(world, start, stages, reserved, horizon, _search_packed, _reconstruct_packed)


def plan_agent_reference(
    world: World, start: int, stages: Sequence[Stage], reserved: Reservations, horizon: int
) -> list[Action]:
    """:func:`plan_agent` with the layers searched by the numpy definition and walked back
    in Python (:func:`_reconstruct`)."""
    return _plan(world, start, stages, reserved, horizon, _search_reference, _reconstruct)


def _plan(world, start, stages, reserved, horizon, search, reconstruct) -> list[Action]:
    n = world.n_states
    if not stages:
        return []
    goal_masks = np.zeros((len(stages), n), dtype=bool)
    for k, stage in enumerate(stages):
        goal_masks[k, stage.goal_states] = True
    reserved.mask(horizon + 1)  # build the tables once for the whole horizon
    layers = search(world, start, goal_masks, reserved, horizon)
    if layers is None:
        raise ExpertError(f"no collision-free plan within {horizon} steps")
    return reconstruct(world, stages, layers, reserved, goal_masks)


def _search_reference(world, start, goal_masks, reserved, horizon):
    """Layers ``[t][stage, state]`` of the states reachable at each joint step ``t``, until
    the first layer holding a finished state (``None`` if none within ``horizon``).

    Layer ``t + 1`` holds, for a state not on a cell of ``H(t + 1)`` in layer ``t`` at a
    stage below the last: itself (Wait), both rotations, the cell ahead if outside ``H(t)``
    and ``H(t + 1)`` (MoveAhead), and itself at the next stage if it is a goal of the
    stage (the interaction); finished states are kept only on cells free from ``t + 1`` on.
    """
    n_stage, n = goal_masks.shape
    ahead = np.asarray(world.ahead)
    left = np.asarray(world.left)
    right = np.asarray(world.right)
    valid_move = ahead >= 0
    cells = np.arange(n) >> 2
    cur = np.zeros((n_stage + 1, n), dtype=bool)
    cur[0, start] = True
    layers = [cur]
    src_idx = np.flatnonzero(valid_move)
    dst = ahead[src_idx]
    for t in range(horizon):
        h_now = reserved.mask(t)[cells]
        h_next = reserved.mask(t + 1)[cells]
        stay_ok = ~h_next  # the agent's cell at t must avoid H(t + 1)
        nxt = np.zeros_like(cur)
        active = cur[:n_stage] & stay_ok
        nxt[:n_stage] |= active  # wait
        nxt[:n_stage, left] |= active
        nxt[:n_stage, right] |= active
        movers = active & valid_move
        target_ok = ~(h_now | h_next)
        moved = movers[:, src_idx] & target_ok[dst]
        nxt[:n_stage, dst] |= moved
        for k in range(n_stage):
            done = active[k] & goal_masks[k]
            nxt[k + 1] |= done
        if nxt[n_stage].any():
            free = reserved.free_forever_from(t + 1)[cells]
            nxt[n_stage] &= free
        layers.append(nxt)
        cur = nxt
        if cur[n_stage].any():
            return layers
        if not cur.any():
            break
    return None


def _search_compiled(world, start, goal_masks, reserved, horizon):
    """:func:`_search_reference` run by the compiled kernel (the same layers, as an array
    ``[t, stage, state]``)."""
    packed = _search_packed(world, start, goal_masks, reserved, horizon)
    return None if packed is None else _unpack(packed)


def _search_packed(world, start, goal_masks, reserved, horizon):
    """The layers of :func:`_search_reference` packed per cell (:func:`_layers_kernel`):
    an array ``[t, stage, cell]`` of uint8 whose bit ``h`` is state ``4 * cell + h``
    (``None`` if no layer holds a finished state within ``horizon``)."""
    masks = reserved.masks(horizon + 1)
    goal_bits = _pack(goal_masks[None])[0]
    layers, last = _layers_kernel(
        world.grid.neighbours, goal_bits, masks, reserved.last_held(), start, horizon
    )
    return None if last < 0 else layers[: last + 1]


def _pack(layers: np.ndarray) -> np.ndarray:
    """Bool ``[..., state]`` as uint8 ``[..., cell]``, bit ``h`` for state ``4 * cell + h``."""
    layers = np.asarray(layers, dtype=bool)
    bits = layers.reshape(*layers.shape[:-1], -1, 4).astype(np.uint8)
    return (bits << np.arange(4, dtype=np.uint8)).sum(axis=-1, dtype=np.uint8)


def _unpack(packed: np.ndarray) -> np.ndarray:
    """The bool ``[..., state]`` array of :func:`_pack`'s packed ``[..., cell]``."""
    bits = (packed[..., None] >> np.arange(4, dtype=np.uint8)) & 1
    return bits.reshape(*packed.shape[:-1], -1).astype(bool)


@numba.njit(cache=True, nogil=True)
def _layers_kernel(
    neighbours, goal_bits, masks, last_held, start, horizon
):  # pragma: no cover - compiled
    """Packed layers of :func:`_search_reference` (``[t, stage, cell]``, bit ``h`` for
    heading ``h``) over the grid's ``neighbours`` (the cell one step along each heading,
    -1 where none), the stages' packed goal states ``goal_bits[stage, cell]``, the
    reservation ``masks[t, cell]`` and ``last_held[cell]``
    (:meth:`Reservations.last_held`); returns the layers and the last one's index (-1:
    none). A cell's four headings are expanded together: Wait keeps them, RotateLeft
    and RotateRight turn them (heading ``h`` to ``h - 1`` and ``h + 1``, modulo 4), and
    MoveAhead takes each to the neighbour along it."""
    n_stage, n_cells = goal_bits.shape
    capacity = 32
    layers = np.zeros((capacity, n_stage + 1, n_cells), dtype=np.uint8)
    layers[0, 0, start >> 2] = np.uint8(1 << (start & 3))
    top = 0  # the highest stage holding a state in layer t
    for t in range(horizon):
        if t + 1 >= capacity:
            grown = np.zeros((2 * capacity, n_stage + 1, n_cells), dtype=np.uint8)
            grown[:capacity] = layers
            layers = grown
            capacity *= 2
        h_now = masks[t]
        h_next = masks[t + 1]
        reached = False
        new_top = top
        for k in range(min(top, n_stage - 1) + 1):
            row = layers[t, k]
            out = layers[t + 1, k]
            up = layers[t + 1, k + 1]
            goal = goal_bits[k]
            for c in range(n_cells):
                m = row[c]
                if m == 0 or h_next[c]:
                    continue
                reached = True
                out[c] |= m | (((m >> 1) | (m << 3)) & 15) | (((m << 1) | (m >> 3)) & 15)
                for h in range(4):
                    if m & (1 << h):
                        d = neighbours[c, h]
                        if d >= 0 and not (h_now[d] or h_next[d]):
                            out[d] |= np.uint8(1 << h)
                g = m & goal[c]
                if g:
                    up[c] |= g
                    new_top = max(new_top, k + 1)
        finished = False
        done = layers[t + 1, n_stage]
        for c in range(n_cells):
            if done[c]:
                if last_held[c] <= t:  # free from t + 1 on
                    finished = True
                else:
                    done[c] = 0
        if finished:
            return layers, t + 1
        if not reached:
            break
        top = new_top
    return layers, -1


def _reconstruct(world, stages, layers, reserved, goal_masks) -> list[Action]:
    """Walk back from the first finished state, preferring interaction, MoveAhead,
    RotateLeft, RotateRight, then Wait among consistent predecessors."""
    n_stage = len(stages)
    last = len(layers) - 1
    state = int(np.flatnonzero(layers[last][n_stage])[0])
    stage = n_stage
    actions: list[Action] = []
    ahead_source = world.ahead_source
    for t in range(last, 0, -1):
        prev = layers[t - 1]
        h_now = reserved.mask(t - 1)
        h_next = reserved.mask(t)
        options = []
        stays = not h_next[state >> 2]
        if stage > 0 and prev[stage - 1, state] and goal_masks[stage - 1][state] and stays:
            options.append((stage - 1, state, None))
        if stage < n_stage:
            p = ahead_source.get(state)
            entering_ok = not (h_now[state >> 2] or h_next[state >> 2])
            if p is not None and prev[stage, p] and not h_next[p >> 2] and entering_ok:
                options.append((stage, p, MOVE_AHEAD))
            for code, table in ((ROTATE_LEFT, world.left), (ROTATE_RIGHT, world.right)):
                q = _rot_source(table, state)
                if q is not None and prev[stage, q] and stays:
                    options.append((stage, q, code))
            if prev[stage, state] and stays:
                options.append((stage, state, WAIT))
        if not options:  # pragma: no cover - layers are consistent by construction
            raise ExpertError("space-time plan could not be reconstructed")
        stage_prev, state_prev, code = options[0]
        if code is None:
            st = stages[stage_prev]
            actions.append(Action(st.code, instance_at(world, st, state)))
        else:
            actions.append(Action(code))
        stage, state = stage_prev, state_prev
    actions.reverse()
    return actions


def _reconstruct_compiled(world, stages, layers, reserved, goal_masks) -> list[Action]:
    """:func:`_reconstruct` with the walk back run by the compiled kernel (the same
    choices); ``layers`` is an array ``[t, stage, state]`` or a list of layers."""
    return _reconstruct_packed(world, stages, _pack(np.asarray(layers)), reserved, goal_masks)


def _reconstruct_packed(world, stages, packed, reserved, goal_masks) -> list[Action]:
    """:func:`_reconstruct_compiled` over layers packed per cell (:func:`_pack`)."""
    masks = reserved.masks(len(packed))
    stage_of, state_of, codes = _walk_back_kernel(world.grid.succ, packed, masks, goal_masks)
    if len(codes) and codes[0] == _FAILED:  # pragma: no cover - layers are consistent
        raise ExpertError("space-time plan could not be reconstructed")
    actions: list[Action] = []
    for stage, state, code in zip(
        stage_of.tolist(), state_of.tolist(), codes.tolist(), strict=True
    ):
        if code == _INTERACT:
            st = stages[stage]
            actions.append(Action(st.code, instance_at(world, st, state)))
        else:
            actions.append(MOVES[code])
    return actions


_INTERACT = -1  # the walk back's code of a stage's interaction
_FAILED = -2  # no consistent predecessor


@numba.njit(cache=True, nogil=True)
def _walk_back_kernel(succ, layers, masks, goal_masks):  # pragma: no cover - compiled
    """:func:`_reconstruct`'s walk over the packed ``layers[t, stage, cell]`` (bit ``h``:
    state ``4 * cell + h``): per step, in time order, the stage and state it starts from
    and its code (an action code, ``_INTERACT`` for the stage's interaction); codes
    ``[_FAILED]`` if a step has no predecessor."""
    n_stage, n = goal_masks.shape
    last = layers.shape[0] - 1
    state = 0
    for s in range(n):
        if _held(layers, last, n_stage, s):
            state = s
            break
    source = np.full(n, -1, dtype=np.int64)  # ahead_source: the last state moving into s
    for s in range(n):
        d = succ[s, 0]
        if d >= 0:
            source[d] = s
    stage_of = np.empty(last, dtype=np.int64)
    state_of = np.empty(last, dtype=np.int64)
    codes = np.empty(last, dtype=np.int64)
    stage = n_stage
    for t in range(last, 0, -1):
        h_now = masks[t - 1]
        h_next = masks[t]
        stays = not h_next[state >> 2]
        prev_stage, prev_state, code = -1, -1, _FAILED
        interacts = stage > 0 and goal_masks[stage - 1, state] and stays
        if interacts and _held(layers, t - 1, stage - 1, state):
            prev_stage, prev_state, code = stage - 1, state, _INTERACT
        elif stage < n_stage:
            p = source[state]
            entering_ok = not (h_now[state >> 2] or h_next[state >> 2])
            if p >= 0 and _held(layers, t - 1, stage, p) and not h_next[p >> 2] and entering_ok:
                prev_stage, prev_state, code = stage, p, MOVE_AHEAD
            else:
                for column in (1, 2):  # succ's RotateLeft, then RotateRight column
                    rotation = ROTATE_LEFT if column == 1 else ROTATE_RIGHT
                    q = -1
                    base = state & ~3
                    for r in range(base, base + 4):
                        if succ[r, column] == state:
                            q = r
                            break
                    if q >= 0 and _held(layers, t - 1, stage, q) and stays:
                        prev_stage, prev_state, code = stage, q, rotation
                        break
                if code == _FAILED and _held(layers, t - 1, stage, state) and stays:
                    prev_stage, prev_state, code = stage, state, WAIT
        if code == _FAILED:
            failed = np.full(1, _FAILED, dtype=np.int64)
            return failed, failed, failed
        stage_of[t - 1] = prev_stage
        state_of[t - 1] = prev_state
        codes[t - 1] = code
        stage, state = prev_stage, prev_state
    return stage_of, state_of, codes


@numba.njit(cache=True, nogil=True, inline="always")
def _held(layers, t, stage, state):  # pragma: no cover - compiled
    """Whether packed ``layers`` hold ``state`` at ``stage`` in layer ``t``."""
    return (layers[t, stage, state >> 2] >> (state & 3)) & 1 == 1


def _rot_source(table: list[int], state: int) -> int | None:
    """The state that ``table`` (a rotation) maps onto ``state``."""
    base = state & ~3
    for s in range(base, base + 4):
        if table[s] == state:
            return s
    return None
