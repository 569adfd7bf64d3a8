"""Egocentric semantic maps: what each agent has seen, in a fixed window around it.

A map is ``uint8 (N_CHANNELS, WINDOW, WINDOW)`` over 0.25 m grid cells: ``WINDOW = 33``
cells (8.25 m) centred on the agent's cell (row ``RADIUS``, column ``RADIUS``, 4 m to each
side), turned so that the agent faces up: row ``RADIUS - a`` is ``a`` cells ahead, column
``RADIUS + r`` is ``r`` cells to its right. Channels:

* ``0 .. N_TYPES - 1``: channel ``type_id - 1`` is 1 on each cell where the agent last saw
  an instance of that type (:mod:`emtp_bench.learnable.vocab`); an instance it sees
  carried away or moved is updated, one whose cell it sees empty again is forgotten;
* ``NAVIGABLE``: seen cells an agent can stand on;
* ``EXPLORED``: cells the agent has seen (inside a room within 4 m, in its 90-degree field of
  view, with a clear sight line, the observation rules of docs/rules.md; plus the wall
  cells beside them);
* ``WALL``: seen cells that are not navigable (walls and furniture);
* ``AGENT``: the agent itself (the centre) and the teammates standing on a cell it sees now.

The memory is merged step by step (``Merge(mp_{t-1}, lp_t)`` in the paper's terms).

The sight table comes from the compiled pairs of :mod:`.sight`, and the merge runs in the
compiled :func:`_merge_kernel` over a batch of low-level steps; :mod:`.reference` holds the
plain definition they equal. :meth:`AgentMaps.window_bits` gives a window already packed
(``np.packbits`` of the flattened map) without making the map.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numba
import numpy as np

from emtp_bench.learnable.sight import pairs, visibility_matrix
from emtp_bench.learnable.vocab import N_TYPES, TYPE_IDS
from emtp_bench.nav.grid import HEADING_STEPS
from emtp_bench.scenes.geometry import OBSERVATION_DISTANCE, SightGrid
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.sight import own_cells
from emtp_bench.sim.state import WorldState
from emtp_bench.sim.world import World, moved_anchors

RADIUS = 16  # cells (4 m) on each side of the agent
WINDOW = 2 * RADIUS + 1
AREA = WINDOW * WINDOW
CELL_M = 0.25
NAVIGABLE, EXPLORED, WALL, AGENT = N_TYPES, N_TYPES + 1, N_TYPES + 2, N_TYPES + 3
N_CHANNELS = N_TYPES + 4
MAP_BITS = N_CHANNELS * AREA
MAP_BYTES = (MAP_BITS + 7) // 8
_TAIL_BIT = NAVIGABLE * AREA  # first bit of the four grid channels
_TAIL_BYTE = _TAIL_BIT // 8
_TAIL_LEAD = _TAIL_BIT - 8 * _TAIL_BYTE  # bits of the type channels in the first tail byte
_TAIL_LEN = 8 * (MAP_BYTES - _TAIL_BYTE)
FORGOTTEN = -(1 << 62)  # ``AgentMaps.known`` of an object not remembered


class SightTable:
    """Per (cell, heading) state, the canvas cells an agent sees (static: walls and
    furniture do not move). The canvas is the footprint's bounding box plus a one-cell ring
    of walls; canvas cell ``(i - i0, j - j0)`` has flat index ``(i - i0) * width + j - j0``.

    ``seen(s)`` are the footprint cells state ``s`` sees (ascending footprint order),
    ``seen_with_walls(s)`` those plus the wall cells beside them (each once)."""

    def __init__(self, scene: Scene):
        footprint = np.asarray(scene.footprint, dtype=np.int64).reshape(-1, 2)
        self.origin = footprint.min(axis=0) - 1
        self.shape = tuple(int(v) for v in footprint.max(axis=0) - self.origin + 2)
        height, width = self.shape
        self.width = width
        self.size = height * width
        inside = np.zeros(self.shape, dtype=bool)
        inside[footprint[:, 0] - self.origin[0], footprint[:, 1] - self.origin[1]] = True
        cells = np.asarray(scene.nav_grid.cells, dtype=np.int64)
        navigable = np.zeros(self.shape, dtype=bool)
        navigable[cells[:, 0] - self.origin[0], cells[:, 1] - self.origin[1]] = True
        self.navigable = navigable.ravel()
        self.n_states = 4 * len(cells)
        ci, ti, bits = pairs(cells, SightGrid(footprint), footprint * CELL_M, OBSERVATION_DISTANCE)
        flat_fp = (footprint[:, 0] - self.origin[0]) * width + footprint[:, 1] - self.origin[1]
        states = np.concatenate([ci[(bits >> h) & 1 == 1] * 4 + h for h in range(4)])
        flats = np.concatenate([flat_fp[ti[(bits >> h) & 1 == 1]] for h in range(4)])
        order = np.argsort(states, kind="stable")  # by state, footprint order within
        self.seen_index = flats[order]
        self.seen_ptr = np.zeros(self.n_states + 1, dtype=np.int64)
        self.seen_ptr[1:] = np.cumsum(np.bincount(states, minlength=self.n_states))
        self.walls_ptr, self.walls_index = _with_walls(
            self.seen_ptr, self.seen_index, ~inside.ravel(), height, width
        )

    def seen(self, state: int) -> np.ndarray:
        return self.seen_index[self.seen_ptr[state] : self.seen_ptr[state + 1]]

    def seen_with_walls(self, state: int) -> np.ndarray:
        return self.walls_index[self.walls_ptr[state] : self.walls_ptr[state + 1]]

    def flat(self, i: int, j: int) -> int:
        return int((i - self.origin[0]) * self.width + j - self.origin[1])


@numba.njit(cache=True, nogil=True)
def _with_walls(ptr, index, outside, height, width):  # pragma: no cover - compiled
    """CSR of each state's seen cells plus their outside neighbours, each cell once."""
    n = ptr.size - 1
    stamp = np.full(height * width, -1, dtype=np.int64)
    out_ptr = np.zeros(n + 1, dtype=np.int64)
    out = np.empty(5 * index.size, dtype=np.int64)
    k = 0
    for s in range(n):
        for q in range(ptr[s], ptr[s + 1]):
            c = index[q]
            if stamp[c] != s:
                stamp[c] = s
                out[k] = c
                k += 1
            ci, cj = c // width, c % width
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                ni, nj = ci + di, cj + dj
                if 0 <= ni < height and 0 <= nj < width:
                    f = ni * width + nj
                    if outside[f] and stamp[f] != s:
                        stamp[f] = s
                        out[k] = f
                        k += 1
        out_ptr[s + 1] = k
    return out_ptr, out[:k].copy()


_TABLES: dict[tuple[str, bytes], SightTable] = {}
_MAX_TABLES = 32


def sight_table(scene: Scene) -> SightTable:
    """The :class:`SightTable` of a scene, shared by its masked and scattered variants
    (they keep its cells and footprint)."""
    key = (scene.scene_id, scene.footprint.tobytes() + scene.cells.tobytes())
    table = _TABLES.get(key)
    if table is None:
        if len(_TABLES) >= _MAX_TABLES:
            _TABLES.pop(next(iter(_TABLES)))
        table = _TABLES[key] = SightTable(scene)
    return table


def world_visibility(world: World) -> np.ndarray:
    """``world.visibility`` (what each pose observes at the start), computed by the
    compiled pairs of :mod:`.sight` when the world has not computed it yet (the same
    matrix as :func:`emtp_bench.scenes.geometry.visibility_matrix`)."""
    if "visibility" not in world.__dict__:
        world.__dict__["visibility"] = visibility_matrix(world.scene, OBSERVATION_DISTANCE)
    return world.visibility


@functools.lru_cache(maxsize=4)
def window_offsets(heading: int) -> tuple[np.ndarray, np.ndarray]:
    """(di, dj) grid offsets of every window cell for heading index ``heading``."""
    ahead = RADIUS - np.arange(WINDOW)[:, None]  # by row
    right = np.arange(WINDOW)[None, :] - RADIUS  # by column
    fi, fj = HEADING_STEPS[heading]
    ri, rj = HEADING_STEPS[(heading + 1) % 4]
    return ahead * fi + right * ri, ahead * fj + right * rj


def window_position(agent_ij: tuple[int, int], heading: int, cell: tuple[int, int]):
    """(row, column) of grid cell ``cell`` in the window of an agent at ``agent_ij`` facing
    heading index ``heading``, or None outside the window."""
    di, dj = cell[0] - agent_ij[0], cell[1] - agent_ij[1]
    fi, fj = HEADING_STEPS[heading]
    ri, rj = HEADING_STEPS[(heading + 1) % 4]
    row = RADIUS - (di * fi + dj * fj)
    col = RADIUS + di * ri + dj * rj
    if 0 <= row < WINDOW and 0 <= col < WINDOW:
        return int(row), int(col)
    return None


def anchor_array(state: WorldState, n_objects: int) -> np.ndarray:
    """int64 ``(n_objects,)``: each object's anchor (:func:`emtp_bench.sim.world.anchor`),
    -1 while carried."""
    out = np.arange(n_objects, dtype=np.int64)
    for k, a in moved_anchors(state).items():
        out[k] = -1 if a is None else a
    return out


class AgentMaps:
    """The semantic-map memory of every agent of one episode (see the module docstring).

    ``explored[n]`` is a bool canvas; ``known[n, k]`` the flat canvas cell where agent
    ``n`` last saw object ``k`` (``FORGOTTEN``: not remembered)."""

    def __init__(self, world: World, n_agents: int):
        self.world = world
        self.table = sight_table(world.scene)
        self.n_objects = len(world.object_ids)
        self.explored = np.zeros((n_agents, self.table.size), dtype=bool)
        self.known = np.full((n_agents, self.n_objects), FORGOTTEN, dtype=np.int64)
        centres = np.array([[o.x, o.z] for o in world.scene.objects], dtype=np.float64)
        own = own_cells(centres.reshape(-1, 2))
        table = self.table
        self._object_flat = np.ascontiguousarray(
            (own[:, 0] - table.origin[0]) * table.width + own[:, 1] - table.origin[1]
        ).astype(np.int64)
        self._type_channel = np.array([TYPE_IDS[t] - 1 for t in world.types], dtype=np.int64)
        self._visibility = world_visibility(world)
        self._anchor_key: tuple | None = None
        self._anchors = np.arange(self.n_objects, dtype=np.int64)

    def anchors(self, state: WorldState) -> np.ndarray:
        """:func:`anchor_array` of ``state``, remembered while the objects stay put."""
        key = (state.parent, state.put_step)
        if (
            self._anchor_key is None
            or key[0] is not self._anchor_key[0]
            or (key[1] is not self._anchor_key[1])
        ):
            self._anchor_key = key
            self._anchors = anchor_array(state, self.n_objects)
        return self._anchors

    def known_objects(self, n: int) -> np.ndarray:
        """Indices of the objects agent ``n`` remembers, ascending."""
        return np.flatnonzero(self.known[n] != FORGOTTEN)

    def update(self, state: WorldState) -> None:
        """Merge what every agent sees in ``state`` into its memory."""
        self.update_many([state])

    def update_many(self, states: Sequence[WorldState]) -> None:
        """:meth:`update` with each state in turn (one compiled call)."""
        if not states:
            return
        n_agents = len(states[0].agents)
        poses = np.empty((len(states), n_agents), dtype=np.int64)
        stopped = np.empty((len(states), n_agents), dtype=np.bool_)
        anchors = np.empty((len(states), self.n_objects), dtype=np.int64)
        for t, state in enumerate(states):
            for n, a in enumerate(state.agents):
                poses[t, n] = a.pose
                stopped[t, n] = a.stopped
            anchors[t] = self.anchors(state)
        table = self.table
        _merge_kernel(
            poses,
            stopped,
            anchors,
            self._visibility,
            self._object_flat,
            table.seen_ptr,
            table.seen_index,
            table.walls_ptr,
            table.walls_index,
            self.explored,
            self.known,
        )

    def _frame(self, state: WorldState, n: int):
        """(i, j, heading index, window flat canvas indices, their validity)."""
        table = self.table
        i, j, heading_deg = self.world.decode(state.agents[n].pose)
        heading = heading_deg // 90
        di, dj = window_offsets(heading)
        ci = (i - table.origin[0]) + di
        cj = (j - table.origin[1]) + dj
        height, width = table.shape
        valid = (ci >= 0) & (ci < height) & (cj >= 0) & (cj < width)
        flat = np.where(valid, ci * width + cj, 0)
        return i, j, heading, flat, valid

    def _objects(self, n: int, i: int, j: int, heading: int) -> tuple[np.ndarray, np.ndarray]:
        """(channel, row * WINDOW + column) of each remembered object inside the window."""
        table = self.table
        known = self.known[n]
        ks = np.flatnonzero(known != FORGOTTEN)
        cells = known[ks]
        width = table.width
        di = cells // width + table.origin[0] - i
        dj = cells % width + table.origin[1] - j
        fi, fj = HEADING_STEPS[heading]
        ri, rj = HEADING_STEPS[(heading + 1) % 4]
        rows = RADIUS - (di * fi + dj * fj)
        cols = RADIUS + di * ri + dj * rj
        ok = (rows >= 0) & (rows < WINDOW) & (cols >= 0) & (cols < WINDOW)
        return self._type_channel[ks[ok]], rows[ok] * WINDOW + cols[ok]

    def _teammates(self, state: WorldState, n: int, i: int, j: int, heading: int) -> list[int]:
        """row * WINDOW + column of each teammate on a cell agent ``n`` sees now."""
        table = self.table
        in_view = None
        out = []
        for m, other in enumerate(state.agents):
            if m == n:
                continue
            if in_view is None:
                in_view = table.seen(state.agents[n].pose)
            oi, oj, _ = self.world.decode(other.pose)
            flat = table.flat(oi, oj)
            if np.any(in_view == flat):
                pos = window_position((i, j), heading, (oi, oj))
                if pos is not None:
                    out.append(pos[0] * WINDOW + pos[1])
        return out

    def _grid_channels(self, n: int, flat: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """bool (3, WINDOW, WINDOW): NAVIGABLE, EXPLORED, WALL."""
        explored = self.explored[n][flat] & valid
        navigable = self.table.navigable[flat] & explored
        return np.stack([navigable, explored, explored & ~navigable])

    def window(self, state: WorldState, n: int) -> np.ndarray:
        """The egocentric map of agent ``n`` (``uint8 (N_CHANNELS, WINDOW, WINDOW)``)."""
        i, j, heading, flat, valid = self._frame(state, n)
        out = np.zeros((N_CHANNELS, AREA), dtype=np.uint8)
        out[NAVIGABLE:AGENT] = self._grid_channels(n, flat, valid).reshape(3, AREA)
        channels, cells = self._objects(n, i, j, heading)
        out[channels, cells] = 1
        out[AGENT, RADIUS * WINDOW + RADIUS] = 1
        out[AGENT, self._teammates(state, n, i, j, heading)] = 1
        return out.reshape(N_CHANNELS, WINDOW, WINDOW)

    def window_bits(self, state: WorldState, n: int) -> np.ndarray:
        """``np.packbits(self.window(state, n).ravel())`` (``uint8 (MAP_BYTES,)``), made
        without the map: the four grid channels are packed, the objects' bits set."""
        i, j, heading, flat, valid = self._frame(state, n)
        tail = np.zeros(_TAIL_LEN, dtype=np.uint8)
        tail[_TAIL_LEAD : _TAIL_LEAD + 3 * AREA] = self._grid_channels(n, flat, valid).ravel()
        agents = _TAIL_LEAD + 3 * AREA
        tail[agents + RADIUS * WINDOW + RADIUS] = 1
        team = self._teammates(state, n, i, j, heading)
        if team:
            tail[agents + np.asarray(team)] = 1
        out = np.zeros(MAP_BYTES, dtype=np.uint8)
        out[_TAIL_BYTE:] = np.packbits(tail)
        channels, cells = self._objects(n, i, j, heading)
        if channels.size:
            bit = channels * AREA + cells
            np.bitwise_or.at(out, bit >> 3, (128 >> (bit & 7)).astype(np.uint8))
        return out


@numba.njit(cache=True, nogil=True)
def _merge_kernel(
    poses,
    stopped,
    anchors,
    visibility,
    object_flat,
    seen_ptr,
    seen_index,
    walls_ptr,
    walls_index,
    explored,
    known,
):  # pragma: no cover - compiled
    """Merge each step's view into every agent's memory (:meth:`AgentMaps.update` per
    step): explored cells, objects seen (to where they rest), remembered objects whose cell
    is seen without them (forgotten). A stopped agent that has explored is skipped."""
    n_steps, n_agents = poses.shape
    size = explored.shape[1]
    n_objects = known.shape[1]
    stamp = np.zeros(size, dtype=np.int64)
    tick = 0
    for t in range(n_steps):
        for n in range(n_agents):
            if stopped[t, n]:
                started = False
                for c in range(size):
                    if explored[n, c]:
                        started = True
                        break
                if started:
                    continue
            pose = poses[t, n]
            for q in range(walls_ptr[pose], walls_ptr[pose + 1]):
                explored[n, walls_index[q]] = True
            tick += 1
            for q in range(seen_ptr[pose], seen_ptr[pose + 1]):
                stamp[seen_index[q]] = tick
            for k in range(n_objects):
                a = anchors[t, k]
                if a >= 0 and visibility[pose, a]:
                    known[n, k] = object_flat[a]
                else:
                    c = known[n, k]
                    if 0 <= c < size and stamp[c] == tick:
                        known[n, k] = FORGOTTEN
    return tick
