"""The pure-Python/numpy definition of the semantic maps (:mod:`.semantic_map`).

:class:`ReferenceSightTable` and :class:`ReferenceAgentMaps` are the first, plain
implementation: the sight table from :func:`emtp_bench.scenes.geometry.pair_visibility`,
the memory as dicts merged object by object. :mod:`.semantic_map` computes the same maps
with compiled loops; ``tests/test_learnable_fast.py`` checks that both agree.
"""

from __future__ import annotations

import numpy as np

from emtp_bench.learnable.semantic_map import (
    AGENT,
    CELL_M,
    EXPLORED,
    N_CHANNELS,
    NAVIGABLE,
    RADIUS,
    WALL,
    WINDOW,
    window_offsets,
    window_position,
)
from emtp_bench.learnable.vocab import TYPE_IDS
from emtp_bench.nav.grid import HEADING_STEPS
from emtp_bench.scenes.geometry import OBSERVATION_DISTANCE, SightGrid, pair_visibility
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.sight import own_cells
from emtp_bench.sim.observe import visible_mask
from emtp_bench.sim.state import WorldState
from emtp_bench.sim.world import World, anchor

_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1))


class ReferenceSightTable:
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


_TABLES: dict[tuple[str, bytes], ReferenceSightTable] = {}


def reference_sight_table(scene: Scene) -> ReferenceSightTable:
    """The scene's :class:`ReferenceSightTable`, made once (a few scenes, tests only)."""
    key = (scene.scene_id, scene.footprint.tobytes() + scene.cells.tobytes())
    if key not in _TABLES:
        if len(_TABLES) >= 8:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = ReferenceSightTable(scene)
    return _TABLES[key]


class ReferenceAgentMaps:
    """The semantic-map memory of every agent of one episode (see the module docstring)."""

    def __init__(self, world: World, n_agents: int):
        self.world = world
        self.table = reference_sight_table(world.scene)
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
        di, dj = window_offsets(heading)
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
