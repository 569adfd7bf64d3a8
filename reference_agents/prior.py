"""What every reference agent knows before the episode starts: the floor plan.

The map prior is the scene's navigable grid (``env.world.grid``) and its room footprint
(cells outside every room are walls and block sight). From it come

* ``dist``: cell-to-cell path lengths in moves (breadth-first search over 4-neighbour cells);
* ``view``: for every pose (``cell * 4 + heading``), the footprint cells an agent there
  observes: within 4 m, inside the 90-degree field of view, no wall on the sight line
  (the simulator's perception rule, applied to cell centres instead of objects);
* ``articulation``: cells whose removal disconnects the grid (doors, corridors), where an
  agent should not stop.

No object location is part of the prior. :class:`InstanceTable` holds per-instance lookups
(interaction poses and cells) that an agent may use only for instances it has seen (or, for
oracle agents, for the ground truth).
"""

from __future__ import annotations

import functools
import weakref
from collections import OrderedDict
from dataclasses import dataclass
from dataclasses import field as dataclass_field

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import shortest_path

from emtp_bench.nav import GRID_SIZE_M, FieldCache, NavGrid

VIEW_DISTANCE = 4.0  # metres, the simulator's observation distance
SIGHT_STOP_SHORT = 0.2  # metres before the target where the sight line stops
SIGHT_SAMPLES = 41  # samples per sight line (about one every 0.1 m over 4 m)
FAR = 10_000  # path length standing for "unreachable"
_COS_HALF_FOV = float(np.cos(np.radians(45.0))) - 1e-9
_HEADING_VECTORS = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]])  # (dx, dz)
_PAIRS_PER_CHUNK = 40_000
FRONT_FIELDS = 256  # distance fields a prior keeps by goal bytes (then it starts again)


def view_matrix(cells: np.ndarray, footprint: np.ndarray) -> sparse.csr_matrix:
    """(4 * n_cells, n_footprint) 0/1 matrix: footprint cell ``f`` is seen from pose ``s``."""
    cells = np.asarray(cells, dtype=np.int64)
    fp = np.asarray(footprint, dtype=np.int64).reshape(-1, 2)
    origin = fp.min(axis=0) - 1
    shape = fp.max(axis=0) - origin + 2
    open_cells = np.zeros(tuple(int(v) for v in shape), dtype=bool)
    open_cells[fp[:, 0] - origin[0], fp[:, 1] - origin[1]] = True
    fp_xy = fp * GRID_SIZE_M
    t = np.linspace(0.0, 1.0, SIGHT_SAMPLES)
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    per_chunk = max(1, _PAIRS_PER_CHUNK // max(1, len(fp)))
    for lo in range(0, len(cells), per_chunk):
        centre = cells[lo : lo + per_chunk] * GRID_SIZE_M
        delta = fp_xy[None, :, :] - centre[:, None, :]
        dist = np.hypot(delta[..., 0], delta[..., 1])
        ci, fi = np.nonzero(dist <= VIEW_DISTANCE + 1e-9)
        d = dist[ci, fi]
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(d[:, None] > 1e-9, delta[ci, fi] / d[:, None], 0.0)
        reach = np.clip(d - SIGHT_STOP_SHORT, 0.0, None)
        points = centre[ci][:, None, :] + unit[:, None, :] * (
            reach[:, None, None] * t[None, :, None]
        )
        idx = np.rint(points / GRID_SIZE_M).astype(np.int64) - origin
        inside = (
            (idx[..., 0] >= 0)
            & (idx[..., 1] >= 0)
            & (idx[..., 0] < shape[0])
            & (idx[..., 1] < shape[1])
        )
        clear = np.zeros(inside.shape, dtype=bool)
        clear[inside] = open_cells[idx[..., 0][inside], idx[..., 1][inside]]
        clear = clear.all(axis=1)
        view = (unit @ _HEADING_VECTORS.T >= _COS_HALF_FOV) | (d[:, None] <= 1e-9)
        pair, heading = np.nonzero(view & clear[:, None])
        rows.append((lo + ci[pair]) * 4 + heading)
        cols.append(fi[pair])
    r = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    c = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
    data = np.ones(len(r), dtype=np.float32)
    out = sparse.csr_matrix((data, (r, c)), shape=(4 * len(cells), len(fp)), dtype=np.float32)
    out.sum_duplicates()
    return out


def _cell_graph(grid: NavGrid) -> sparse.csr_matrix:
    nb = grid.neighbours
    src = np.repeat(np.arange(grid.n_cells), 4)
    dst = nb.ravel()
    keep = dst >= 0
    data = np.ones(int(keep.sum()), dtype=np.float64)
    return sparse.csr_matrix((data, (src[keep], dst[keep])), shape=(grid.n_cells, grid.n_cells))


def _articulation(grid: NavGrid) -> np.ndarray:
    import networkx as nx

    graph = nx.Graph()
    graph.add_nodes_from(range(grid.n_cells))
    nb = grid.neighbours
    for c in range(grid.n_cells):
        for n in nb[c, :2]:
            if n >= 0:
                graph.add_edge(c, int(n))
    out = np.zeros(grid.n_cells, dtype=bool)
    out[list(nx.articulation_points(graph))] = True
    return out


def _open_block(grid: NavGrid) -> np.ndarray:
    out = np.ones(grid.n_cells, dtype=bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            out &= grid.cell_indices(grid.cells + np.array([di, dj])) >= 0
    return out


@dataclass
class MapPrior:
    """The floor-plan prior of one scene (shared by its masked variants)."""

    grid: NavGrid
    dist: np.ndarray  # (n_cells, n_cells) int32 path lengths in moves (FAR if none)
    view: sparse.csr_matrix  # (n_states, n_footprint)
    observable: np.ndarray  # (n_footprint,) bool: seen from some pose
    nav_fp: np.ndarray  # (n_cells,) footprint index of each navigable cell
    articulation: np.ndarray  # (n_cells,) bool
    open_block: np.ndarray  # (n_cells,) bool: the cell and its 8 neighbours are navigable
    graph: sparse.csr_matrix  # 4-neighbour cell adjacency
    fields: FieldCache
    _front: dict = dataclass_field(default_factory=dict, repr=False)  # goal bytes -> field
    _components: dict = dataclass_field(default_factory=dict, repr=False)  # blocked -> components
    _seen_bits: dict = dataclass_field(default_factory=dict, repr=False)  # state -> view bits

    @property
    def n_cells(self) -> int:
        return self.grid.n_cells

    @property
    def n_footprint(self) -> int:
        return int(self.view.shape[1])

    def field(self, goals: np.ndarray, blocked: tuple[int, ...]) -> np.ndarray:
        """The distance field of the int64 goal states ``goals`` around the sorted
        ``blocked`` cells, remembered by their bytes in front of :attr:`fields`."""
        key = (goals.dtype.str, goals.tobytes(), blocked)
        found = self._front.get(key)
        if found is None:
            if len(self._front) >= FRONT_FIELDS:
                self._front.clear()
            found = self.fields.field(goals, list(blocked) if blocked else None)
            self._front[key] = found
        return found

    def components_without(self, cells) -> int:
        """Connected components of the grid once ``cells`` are taken out (remembered)."""
        key = frozenset(int(c) for c in cells)
        count = self._components.get(key)
        if count is None:
            from scipy.sparse.csgraph import connected_components

            keep = np.ones(self.n_cells, dtype=bool)
            keep[list(key)] = False
            sub = self.graph[keep][:, keep]
            count = int(connected_components(sub, directed=False)[0]) if keep.any() else 0
            if len(self._components) >= FRONT_FIELDS * 16:
                self._components.clear()
            self._components[key] = count
        return count

    def seen_from(self, state: int) -> np.ndarray:
        """Footprint indices observed from pose ``state``."""
        lo, hi = self.view.indptr[state], self.view.indptr[state + 1]
        return self.view.indices[lo:hi]

    @functools.cached_property
    def observable_bits(self) -> int:
        """:attr:`observable` as an integer (bit ``f``: footprint cell ``f``)."""
        return as_bits(self.observable)

    @functools.cached_property
    def viewers(self) -> sparse.csc_matrix | None:
        """:attr:`view` by columns (the poses that see each footprint cell), or None when
        its entries are not all one (then gains are not counts)."""
        csc = self.view.tocsc()
        return csc if bool(np.all(csc.data == 1.0)) else None

    def seen_bits(self, state: int) -> int:
        """:meth:`seen_from` as an integer whose bit ``f`` is set for footprint cell ``f``
        (remembered per pose)."""
        bits = self._seen_bits.get(state)
        if bits is None:
            row = np.zeros(self.n_footprint, dtype=bool)
            row[self.seen_from(state)] = True
            bits = self._seen_bits[state] = as_bits(row)
        return bits


def as_bits(mask: np.ndarray) -> int:
    """A boolean vector as an integer whose bit ``f`` is ``mask[f]``."""
    return int.from_bytes(np.packbits(mask, bitorder="little").tobytes(), "little")


def build_prior(grid: NavGrid, footprint: np.ndarray) -> MapPrior:
    """Compute the prior of a grid and its footprint (a second or two for a house)."""
    footprint = np.asarray(footprint, dtype=np.int64).reshape(-1, 2)
    cells = grid.cells
    fp_index = {(int(i), int(j)): n for n, (i, j) in enumerate(footprint.tolist())}
    missing = [(int(i), int(j)) for i, j in cells.tolist() if (int(i), int(j)) not in fp_index]
    if missing:  # navigable cells are inside rooms; be lenient with odd scenes
        footprint = np.vstack([footprint, np.array(missing, dtype=np.int64)])
        fp_index.update({c: len(fp_index) + n for n, c in enumerate(missing)})
    nav_fp = np.array([fp_index[(int(i), int(j))] for i, j in cells.tolist()], dtype=np.int64)
    graph = _cell_graph(grid)
    raw = shortest_path(graph, method="D", unweighted=True)
    dist = np.where(np.isfinite(raw), raw, FAR).astype(np.int32)
    view = view_matrix(cells, footprint)
    observable = np.asarray(view.sum(axis=0)).ravel() > 0
    return MapPrior(
        grid=grid,
        dist=dist,
        view=view,
        observable=observable,
        nav_fp=nav_fp,
        articulation=_articulation(grid),
        open_block=_open_block(grid),
        graph=graph,
        fields=FieldCache(grid, maxsize=512),
    )


_PRIORS: OrderedDict[tuple, MapPrior] = OrderedDict()
_PRIOR_CACHE_SIZE = 32


def prior_of(world) -> MapPrior:
    """The (cached) prior of a compiled world's scene."""
    scene = world.scene
    key = (scene.scene_id, world.grid.n_cells, len(scene.footprint))
    prior = _PRIORS.get(key)
    if prior is None:
        prior = build_prior(world.grid, scene.footprint)
        _PRIORS[key] = prior
        while len(_PRIORS) > _PRIOR_CACHE_SIZE:
            _PRIORS.popitem(last=False)
    else:
        _PRIORS.move_to_end(key)
    return prior


class InstanceTable:
    """Per-instance lookups of one compiled world (object indices follow ``world``)."""

    def __init__(self, world):
        self.world = world
        self.types: tuple[str, ...] = world.types
        self.pickupable = world.pickupable
        self.receptacle = world.receptacle
        self.poses: list[np.ndarray] = [np.array(sorted(p), dtype=np.int64) for p in world.poses]
        self.cells: list[np.ndarray] = [np.unique(p >> 2) for p in self.poses]
        self.pose_sets: list[frozenset[int]] = [frozenset(p.tolist()) for p in self.poses]
        self.between: dict[tuple[int, int], float] = {}  # cached instance-to-instance moves
        self.by_type: dict[str, list[int]] = {}
        for k, t in enumerate(self.types):
            self.by_type.setdefault(t, []).append(k)

    @property
    def visibility(self) -> np.ndarray:
        """(n_states, n_objects): instance seen from a pose where it starts (static)."""
        return self.world.visibility


_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def instances_of(world) -> InstanceTable:
    table = _TABLES.get(world)
    if table is None:
        table = InstanceTable(world)
        _TABLES[world] = table
    return table
