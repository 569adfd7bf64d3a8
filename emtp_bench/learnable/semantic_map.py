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
"""

from __future__ import annotations

import functools

import numpy as np

from emtp_bench.learnable.vocab import N_TYPES, TYPE_IDS
from emtp_bench.nav.grid import HEADING_STEPS
from emtp_bench.scenes.geometry import OBSERVATION_DISTANCE, SightGrid, pair_visibility
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.sight import own_cells
from emtp_bench.sim.observe import visible_mask
from emtp_bench.sim.state import WorldState
from emtp_bench.sim.world import World, anchor

RADIUS = 16  # cells (4 m) on each side of the agent
WINDOW = 2 * RADIUS + 1
CELL_M = 0.25
NAVIGABLE, EXPLORED, WALL, AGENT = N_TYPES, N_TYPES + 1, N_TYPES + 2, N_TYPES + 3
N_CHANNELS = N_TYPES + 4
_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1))


class SightTable:
    """Per (cell, heading) state, the canvas cells an agent sees (static: walls and
    furniture do not move). The canvas is the footprint's bounding box plus a one-cell ring
    of walls; canvas cell ``(i - i0, j - j0)`` has flat index ``(i - i0) * width + j - j0``."""

    def __init__(self, scene: Scene):
        footprint = np.asarray(scene.footprint, dtype=np.int64).reshape(-1, 2)
        self.origin = footprint.min(axis=0) - 1
        self.shape = tuple(int(v) for v in footprint.max(axis=0) - self.origin + 2)
        height, width = self.shape
        self.width = width
        inside = np.zeros(self.shape, dtype=bool)
        inside[footprint[:, 0] - self.origin[0], footprint[:, 1] - self.origin[1]] = True
        cells = np.asarray(scene.nav_grid.cells, dtype=np.int64)
        navigable = np.zeros(self.shape, dtype=bool)
        navigable[cells[:, 0] - self.origin[0], cells[:, 1] - self.origin[1]] = True
        self.navigable = navigable.ravel()
        seen = pair_visibility(
            cells, SightGrid(footprint), footprint * CELL_M, OBSERVATION_DISTANCE
        )  # (n_cells, n_footprint, 4)
        flat_fp = (footprint[:, 0] - self.origin[0]) * width + footprint[:, 1] - self.origin[1]
        outside = ~inside.ravel()
        self.seen: list[np.ndarray] = []  # footprint cells seen, per state
        self.seen_with_walls: list[np.ndarray] = []
        for c in range(len(cells)):
            for h in range(4):
                core = flat_fp[np.flatnonzero(seen[c, :, h])]
                ring = [core]
                ci, cj = np.divmod(core, width)
                for di, dj in _NEIGHBOURS:
                    ni, nj = ci + di, cj + dj
                    ok = (ni >= 0) & (ni < height) & (nj >= 0) & (nj < width)
                    flat = ni[ok] * width + nj[ok]
                    ring.append(flat[outside[flat]])
                self.seen.append(core)
                self.seen_with_walls.append(np.unique(np.concatenate(ring)))

    def flat(self, i: int, j: int) -> int:
        return int((i - self.origin[0]) * self.width + j - self.origin[1])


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


@functools.lru_cache(maxsize=4)
def _window_offsets(heading: int) -> tuple[np.ndarray, np.ndarray]:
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


class AgentMaps:
    """The semantic-map memory of every agent of one episode (see the module docstring)."""

    def __init__(self, world: World, n_agents: int):
        self.world = world
        self.table = sight_table(world.scene)
        self.explored = [np.zeros(self.table.navigable.size, dtype=bool) for _ in range(n_agents)]
        self.known: list[dict[int, int]] = [{} for _ in range(n_agents)]  # object -> flat cell
        centres = np.array([[o.x, o.z] for o in world.scene.objects], dtype=np.float64)
        self._object_cells = [tuple(map(int, c)) for c in own_cells(centres.reshape(-1, 2))]
        self._type_channel = np.array([TYPE_IDS[t] - 1 for t in world.types], dtype=np.int64)

    def object_cell(self, state: WorldState, k: int) -> tuple[int, int] | None:
        """Grid cell where object ``k`` rests now (None while carried)."""
        a = anchor(state, k)
        return None if a is None else self._object_cells[a]

    def update(self, state: WorldState) -> None:
        """Merge what every agent sees in ``state`` into its memory."""
        table = self.table
        for n, agent in enumerate(state.agents):
            if agent.stopped and self.explored[n].any():
                continue
            self.explored[n][table.seen_with_walls[agent.pose]] = True
            in_view = set(table.seen[agent.pose].tolist())
            visible = visible_mask(self.world, state, n)
            known = self.known[n]
            for k in list(known):
                if not visible[k] and known[k] in in_view:
                    del known[k]
            for k in np.flatnonzero(visible).tolist():
                cell = self.object_cell(state, k)
                if cell is not None:
                    known[k] = table.flat(*cell)

    def window(self, state: WorldState, n: int) -> np.ndarray:
        """The egocentric map of agent ``n`` (``uint8 (N_CHANNELS, WINDOW, WINDOW)``)."""
        table = self.table
        world = self.world
        i, j, heading_deg = world.decode(state.agents[n].pose)
        heading = heading_deg // 90
        out = np.zeros((N_CHANNELS, WINDOW, WINDOW), dtype=np.uint8)
        di, dj = _window_offsets(heading)
        ci = i + di - table.origin[0]
        cj = j + dj - table.origin[1]
        height, width = table.shape
        valid = (ci >= 0) & (ci < height) & (cj >= 0) & (cj < width)
        flat = np.where(valid, ci * width + cj, 0)
        explored = self.explored[n][flat] & valid
        navigable = table.navigable[flat] & explored
        out[EXPLORED] = explored
        out[NAVIGABLE] = navigable
        out[WALL] = explored & ~navigable
        known = self.known[n]
        if known:
            ks = np.fromiter(known.keys(), dtype=np.int64, count=len(known))
            cells = np.fromiter(known.values(), dtype=np.int64, count=len(known))
            di = cells // width + table.origin[0] - i
            dj = cells % width + table.origin[1] - j
            fi, fj = HEADING_STEPS[heading]
            ri, rj = HEADING_STEPS[(heading + 1) % 4]
            rows = RADIUS - (di * fi + dj * fj)
            cols = RADIUS + di * ri + dj * rj
            ok = (rows >= 0) & (rows < WINDOW) & (cols >= 0) & (cols < WINDOW)
            out[self._type_channel[ks[ok]], rows[ok], cols[ok]] = 1
        out[AGENT, RADIUS, RADIUS] = 1
        in_view = set(table.seen[state.agents[n].pose].tolist())
        for m, other in enumerate(state.agents):
            if m == n:
                continue
            oi, oj, _ = world.decode(other.pose)
            if table.flat(oi, oj) in in_view:
                pos = window_position((i, j), heading, (oi, oj))
                if pos is not None:
                    out[AGENT, pos[0], pos[1]] = 1
        return out
