"""What exploring means in the text view: the navigable cells each pose observes, and
cell-to-cell path lengths.

A pose (``cell * 4 + heading / 90``) observes a navigable cell when the cell centre lies
within 4 m, inside the 90-degree field of view and with no wall on the sight line: the
simulator's perception rule (:mod:`emtp_bench.scenes.geometry`) applied to cell centres. An
agent has *explored* the cells observed from every pose it stood in. Tables are computed
once per compiled world and shared by its episodes.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import shortest_path

from emtp_bench.scenes.geometry import OBSERVATION_DISTANCE, SightGrid, pair_visibility
from emtp_bench.sim.world import World

FAR = 1_000_000  # path length standing for "unreachable", in moves

_CACHE: OrderedDict[tuple, CellViews] = OrderedDict()
_CACHE_SIZE = 16


class CellViews:
    """``view[s]``: bool row over cells observed from pose ``s``; ``dist[a, b]``: moves
    between cells ``a`` and ``b`` over 4-neighbour steps (``FAR`` if not connected);
    ``room[c]``: the room index of cell ``c``."""

    def __init__(self, world: World):
        grid = world.grid
        scene = world.scene
        cells = grid.cells
        n = len(cells)
        sight = SightGrid(scene.footprint)
        seen = pair_visibility(cells, sight, cells.astype(np.float64) * 0.25, OBSERVATION_DISTANCE)
        self.view = np.ascontiguousarray(seen.transpose(0, 2, 1).reshape(n * 4, n))
        self.view_sparse = sparse.csr_matrix(self.view, dtype=np.float32)
        nb = grid.neighbours
        src = np.repeat(np.arange(n), nb.shape[1])
        dst = nb.ravel()
        keep = dst >= 0
        graph = sparse.csr_matrix((np.ones(int(keep.sum())), (src[keep], dst[keep])), shape=(n, n))
        dist = shortest_path(graph, unweighted=True, directed=False)
        dist[~np.isfinite(dist)] = FAR
        self.dist = dist.astype(np.int64)
        self.room = np.array(
            [scene.room_of_cell(int(i), int(j)) for i, j in cells.tolist()], dtype=np.int64
        )
        self.n_cells = n


def cell_views(world: World) -> CellViews:
    """The exploration tables of a compiled world, cached by its floor plan (masked
    variants of a scene share them: removing objects changes no cell)."""
    scene = world.scene
    digest = hashlib.sha256()
    for part in (world.grid.cells, scene.footprint, scene.cells, scene.cell_room):
        digest.update(np.ascontiguousarray(part).tobytes())
    key = (scene.scene_id, digest.hexdigest())
    views = _CACHE.get(key)
    if views is None:
        views = CellViews(world)
        _CACHE[key] = views
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return views
