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
import weakref
from collections.abc import Sequence

import numba
import numpy as np

from emtp_bench.learnable.sight import pair_visibility, pairs, visibility_matrix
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


def world_visibility(world: World, base: World | None = None) -> np.ndarray:
    """``world.visibility`` (what each pose observes at the start), computed by the
    compiled pairs of :mod:`.sight` when the world has not computed it yet (the same
    matrix as :func:`emtp_bench.scenes.geometry.visibility_matrix`). With ``base``, a
    world of the same grid and footprint (the scene before masking and scattering), the
    column of an object standing where one of ``base``'s stands is copied from it: an
    object's column depends only on its position."""
    if "visibility" in world.__dict__:
        return world.visibility
    scene = world.scene
    if (
        base is None
        or base.grid is not world.grid
        or not np.array_equal(base.scene.footprint, scene.footprint)
    ):
        world.__dict__["visibility"] = visibility_matrix(scene, OBSERVATION_DISTANCE)
        return world.visibility
    known = world_visibility(base)
    where = {(o.x, o.z): n for n, o in enumerate(base.scene.objects)}
    columns = [where.get((o.x, o.z), -1) for o in scene.objects]
    out = known[:, np.maximum(np.array(columns, dtype=np.int64), 0)].copy()
    missing = [k for k, c in enumerate(columns) if c < 0]
    if missing:
        targets = np.array([[scene.objects[k].x, scene.objects[k].z] for k in missing])
        cells = scene.nav_grid.cells
        mask = pair_visibility(cells, SightGrid(scene.footprint), targets, OBSERVATION_DISTANCE)
        out[:, missing] = mask.transpose(0, 2, 1).reshape(len(cells) * 4, len(missing))
    world.__dict__["visibility"] = np.ascontiguousarray(out)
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


class WorldArrays:
    """Per world, what every episode's maps read: the sight table, each object's flat
    canvas cell (of its own cell) and type channel, and the visibility matrix."""

    def __init__(self, world: World):
        table = sight_table(world.scene)
        self.table = table
        centres = np.array([[o.x, o.z] for o in world.scene.objects], dtype=np.float64)
        own = own_cells(centres.reshape(-1, 2))
        self.object_flat = np.ascontiguousarray(
            (own[:, 0] - table.origin[0]) * table.width + own[:, 1] - table.origin[1]
        ).astype(np.int64)
        self.type_channel = np.array([TYPE_IDS[t] - 1 for t in world.types], dtype=np.int64)
        self.visibility = world_visibility(world)


_ARRAYS: weakref.WeakKeyDictionary[World, WorldArrays] = weakref.WeakKeyDictionary()


def world_arrays(world: World) -> WorldArrays:
    """The :class:`WorldArrays` of ``world``, made once while the world lives."""
    found = _ARRAYS.get(world)
    if found is None:
        found = _ARRAYS[world] = WorldArrays(world)
    return found


class AgentMaps:
    """The semantic-map memory of every agent of one episode (see the module docstring).

    ``explored[n]`` is a bool canvas; ``known[n, k]`` the flat canvas cell where agent
    ``n`` last saw object ``k`` (``FORGOTTEN``: not remembered)."""

    def __init__(self, world: World, n_agents: int):
        self.world = world
        arrays = world_arrays(world)
        self.table = arrays.table
        self.n_objects = len(world.object_ids)
        self.explored = np.zeros((n_agents, self.table.size), dtype=bool)
        self.known = np.full((n_agents, self.n_objects), FORGOTTEN, dtype=np.int64)
        self._object_flat = arrays.object_flat
        self._type_channel = arrays.type_channel
        self._visibility = arrays.visibility
        self._anchor_key: tuple | None = None
        self._anchors = np.arange(self.n_objects, dtype=np.int64)

    def anchors(self, state: WorldState) -> np.ndarray:
        """:func:`anchor_array` of ``state``, remembered while the objects stay put."""
        key = self._anchor_key
        if key is None or state.parent is not key[0] or state.put_step is not key[1]:
            self._anchor_key = (state.parent, state.put_step)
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
        poses = np.array([[a.pose for a in state.agents] for state in states], dtype=np.int64)
        stopped = np.array([[a.stopped for a in state.agents] for state in states], dtype=bool)
        anchors = np.stack([self.anchors(state) for state in states])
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

    def window_bits(
        self,
        state: WorldState,
        n: int,
        seen: np.ndarray | None = None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """``np.packbits(self.window(state, n).ravel())`` (``uint8 (MAP_BYTES,)``), set bit
        by bit by the compiled :func:`_window_kernel` without making the map (into
        ``out``, zeros, when given); ``seen`` (uint8 ``(N_TYPES,)``, zeros) gets 1 for the
        types of the objects remembered."""
        table = self.table
        world = self.world
        i, j, heading_deg = world.decode(state.agents[n].pose)
        others = [world.decode(a.pose)[:2] for m, a in enumerate(state.agents) if m != n]
        if out is None:
            out = np.zeros(MAP_BYTES, dtype=np.uint8)
        _window_kernel(
            i,
            j,
            heading_deg // 90,
            table.origin[0],
            table.origin[1],
            table.shape[0],
            table.shape[1],
            table.navigable,
            self.explored[n],
            self.known[n],
            self._type_channel,
            table.seen(state.agents[n].pose),
            np.array(others, dtype=np.int64).reshape(-1, 2),
            out,
            np.zeros(N_TYPES, dtype=np.uint8) if seen is None else seen,
        )
        return out

    def window(self, state: WorldState, n: int) -> np.ndarray:
        """The egocentric map of agent ``n`` (``uint8 (N_CHANNELS, WINDOW, WINDOW)``)."""
        flat = np.unpackbits(self.window_bits(state, n), count=MAP_BITS)
        return flat.reshape(N_CHANNELS, WINDOW, WINDOW)


@numba.njit(cache=True, nogil=True)
def _set_bit(out, bit):  # pragma: no cover - compiled
    out[bit >> 3] |= np.uint8(128 >> (bit & 7))


@numba.njit(cache=True, nogil=True)
def _window_kernel(
    i,
    j,
    heading,
    oi,
    oj,
    height,
    width,
    navigable,
    explored,
    known,
    type_channel,
    in_view,
    others,
    out,
    seen,
):  # pragma: no cover - compiled
    """The packed window (see :meth:`AgentMaps.window_bits`): grid channels where the agent
    has explored, remembered objects by type (their types also in ``seen``), itself and
    the teammates on cells in view."""
    steps = ((0, 1), (1, 0), (0, -1), (-1, 0))  # HEADING_STEPS
    fi, fj = steps[heading]
    ri, rj = steps[(heading + 1) % 4]
    for r in range(WINDOW):
        ahead = RADIUS - r
        for c in range(WINDOW):
            right = c - RADIUS
            gi = i + ahead * fi + right * ri - oi
            gj = j + ahead * fj + right * rj - oj
            if gi < 0 or gi >= height or gj < 0 or gj >= width:
                continue
            f = gi * width + gj
            if explored[f]:
                cell = r * WINDOW + c
                _set_bit(out, EXPLORED * AREA + cell)
                _set_bit(out, (NAVIGABLE if navigable[f] else WALL) * AREA + cell)
    for k in range(known.size):
        flat = known[k]
        if flat == FORGOTTEN:
            continue
        seen[type_channel[k]] = 1
        di = flat // width + oi - i
        dj = flat % width + oj - j
        row = RADIUS - (di * fi + dj * fj)
        col = RADIUS + di * ri + dj * rj
        if 0 <= row < WINDOW and 0 <= col < WINDOW:
            _set_bit(out, type_channel[k] * AREA + row * WINDOW + col)
    _set_bit(out, AGENT * AREA + RADIUS * WINDOW + RADIUS)
    for m in range(others.shape[0]):
        ti, tj = others[m, 0], others[m, 1]
        flat = (ti - oi) * width + tj - oj
        seen = False
        for q in range(in_view.size):
            if in_view[q] == flat:
                seen = True
                break
        if not seen:
            continue
        di, dj = ti - i, tj - j
        row = RADIUS - (di * fi + dj * fj)
        col = RADIUS + di * ri + dj * rj
        if 0 <= row < WINDOW and 0 <= col < WINDOW:
            _set_bit(out, AGENT * AREA + row * WINDOW + col)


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
