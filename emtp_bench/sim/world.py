"""A compiled scene: the static tables the transition reads (integers and tuples only)."""

from __future__ import annotations

import functools
import weakref
from collections.abc import Mapping, Sequence
from types import MappingProxyType

import numpy as np

from emtp_bench.errors import EmtpError
from emtp_bench.nav.grid import HEADINGS_DEG, NavGrid
from emtp_bench.scenes.model import ObjectInstance, Scene
from emtp_bench.scenes.scatter import Move, scatter
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.state import FLOOR, HELD, AgentState, WorldState

NO_POSES: frozenset[int] = frozenset()
_HEADING_INDEX = {h: n for n, h in enumerate(HEADINGS_DEG)}
_MAX_DEPTH = 32


def carried(state: WorldState, k: int) -> bool:
    """True while ``k`` or anything it lies in or on is held by an agent."""
    for _ in range(_MAX_DEPTH):
        p = state.parent[k]
        if p == HELD:
            return True
        if p < 0:
            return False
        k = p
    return False


def displaced(state: WorldState, k: int) -> bool:
    """True when ``k`` or a support below it has been put somewhere new (or is carried)."""
    for _ in range(_MAX_DEPTH):
        if state.put_step[k] >= 0 or state.parent[k] == HELD:
            return True
        p = state.parent[k]
        if p < 0:
            return False
        k = p
    return False


def _immutable(state: WorldState) -> bool:
    """Whether the object facts can key a memo (the transition's working view has lists)."""
    return type(state.parent) is tuple and type(state.put_step) is tuple


def displaced_objects(state: WorldState) -> tuple[int, ...]:
    """Every object that is carried or no longer where it started (directly or through
    its supports), in index order; empty until something has been picked up.

    Equal to ``[k for k in range(n) if displaced(state, k)]``: the objects put or held,
    then, level by level, whatever rests on one of them. Memoised on the object facts, as
    every agent's observation and action mask asks it of the same state."""
    if not _immutable(state):
        return tuple(k for k in range(len(state.parent)) if displaced(state, k))
    return _moved(state.put_step, state.parent)


@functools.lru_cache(maxsize=16)
def _moved(put: tuple[int, ...], parent: tuple[int, ...]) -> tuple[int, ...]:
    if max(put, default=-1) < 0 and HELD not in parent:
        return ()
    moved = {k for k, (s, p) in enumerate(zip(put, parent, strict=True)) if s >= 0 or p == HELD}
    resting = [k for k, p in enumerate(parent) if p >= 0 and k not in moved]
    for _ in range(_MAX_DEPTH - 1):  # as deep as displaced() looks: k and 31 supports
        grown = [k for k in resting if parent[k] in moved]
        if not grown:
            break
        moved.update(grown)
        resting = [k for k in resting if k not in moved]
    return tuple(sorted(moved))


def anchor(state: WorldState, k: int) -> int | None:
    """The undisplaced object whose starting place is where ``k`` now is (``None`` while
    carried): ``k`` itself until it or a support below it moves, else the first support
    down the chain that has stayed in place. Memoised on immutable states (the transition
    also asks it of its working view, whose facts are lists)."""
    if not _immutable(state):
        return _walk_to_anchor(state, k)
    return _anchors(state.put_step, state.parent).get(k, k)


def moved_anchors(state: WorldState) -> Mapping[int, int | None]:
    """``{k: anchor(state, k)}`` for every displaced object, in index order (every other
    object is its own anchor); a read-only view, memoised per immutable state."""
    if not _immutable(state):
        return {k: _walk_to_anchor(state, k) for k in displaced_objects(state)}
    return _anchors(state.put_step, state.parent)


@functools.lru_cache(maxsize=16)
def _anchors(put: tuple[int, ...], parent: tuple[int, ...]) -> Mapping[int, int | None]:
    state = WorldState(0, (), parent, (), (), (), put)
    return MappingProxyType({k: _walk_to_anchor(state, k) for k in _moved(put, parent)})


def _walk_to_anchor(state: WorldState, k: int) -> int | None:
    if carried(state, k):
        return None
    node = k
    for _ in range(_MAX_DEPTH):
        if not displaced(state, node) or state.parent[node] < 0:
            return node
        node = state.parent[node]
    return node


class NavTables:
    """A grid's successor tables and cells as Python lists, made once per grid and shared
    by every world of its scene (masked, scattered or not; removal keeps the cells)."""

    def __init__(self, grid: NavGrid):
        self.grid = grid
        succ = grid.succ
        self.ahead: list[int] = succ[:, 0].tolist()
        self.left: list[int] = succ[:, 1].tolist()
        self.right: list[int] = succ[:, 2].tolist()
        self.cells: list[tuple[int, int]] = [(int(i), int(j)) for i, j in grid.cells.tolist()]
        self.cell_of: dict[tuple[int, int], int] = {c: k for k, c in enumerate(self.cells)}

        self._poses: dict[int, tuple[ObjectInstance, frozenset[int]]] = {}

    @functools.cached_property
    def ahead_source(self) -> dict[int, int]:
        return {v: s for s, v in enumerate(self.ahead) if v >= 0}

    def poses_of(self, obj: ObjectInstance) -> frozenset[int]:
        """State ids of ``obj``'s interaction poses on navigable cells, computed once per
        instance (every masked world of a scene holds the same instances)."""
        known = self._poses.get(id(obj))
        if known is not None and known[0] is obj:
            return known[1]
        ids = set()
        for p in obj.poses:
            cell = self.cell_of.get((p.i, p.j))
            if cell is not None:
                ids.add(cell * 4 + _HEADING_INDEX[p.heading])
        poses = frozenset(ids)
        self._poses[id(obj)] = (obj, poses)
        return poses


#: id(grid) -> its tables, kept while a world uses them (the tables hold the grid, so
#: its id is not reused meanwhile); never pickled with a grid
_NAV_TABLES: weakref.WeakValueDictionary[int, NavTables] = weakref.WeakValueDictionary()


def nav_tables(grid: NavGrid) -> NavTables:
    """The shared :class:`NavTables` of ``grid``, made again once no world holds them."""
    tables = _NAV_TABLES.get(id(grid))
    if tables is None or tables.grid is not grid:
        tables = NavTables(grid)
        _NAV_TABLES[id(grid)] = tables
    return tables


class World:
    """Static facts of one scene for the simulator.

    Object ``k`` is ``scene.objects[k]``. ``poses[k]`` is the frozenset of navigation state
    ids (``cell_index * 4 + heading / 90``) from which ``k`` can be acted on where it
    stands at the start; an object that has been moved takes the poses of what it lies on.
    ``scattered`` moves (a Type IV task's, :mod:`emtp_bench.scenes.scatter`) are applied
    first; ``removed`` instances (a masked episode's) are then not part of the world.
    """

    def __init__(
        self,
        scene: Scene,
        rules: Rules,
        removed: frozenset[str] = frozenset(),
        scattered: tuple[Move, ...] = (),
    ):
        grid = scene.nav_grid  # shared with the unmasked scene (removal keeps the cells)
        scene = scatter(scene, scattered)
        if removed:
            scene = scene.replace(
                objects=tuple(o for o in scene.objects if o.object_id not in removed)
            )
        self.scene = scene
        self.rules = rules
        self.grid = grid
        #: action text -> parsed action, for this world's object ids (filled by parsers)
        self.parsed_actions: dict = {}
        #: joint action texts (a tuple, no null and no Stop) -> parsed joint action
        self.parsed_joints: dict = {}
        self.n_states = grid.n_states
        tables = nav_tables(grid)
        self._tables = tables
        self.ahead: list[int] = tables.ahead
        self.left: list[int] = tables.left
        self.right: list[int] = tables.right
        objects = scene.objects
        self.object_ids: tuple[str, ...] = tuple(o.object_id for o in objects)
        self.object_index: dict[str, int] = {oid: k for k, oid in enumerate(self.object_ids)}
        self.types: tuple[str, ...] = tuple(o.type for o in objects)
        self.pickupable: tuple[bool, ...] = tuple(o.pickupable for o in objects)
        self.receptacle: tuple[bool, ...] = tuple(o.receptacle for o in objects)
        self._cells: list[tuple[int, int]] = tables.cells
        cell_of = tables.cell_of
        self._cell_of = cell_of
        self.poses: tuple[frozenset[int], ...] = tuple(tables.poses_of(o) for o in objects)
        self.initial_parent: tuple[int, ...] = tuple(
            self.object_index.get(o.parent, FLOOR) if o.parent else FLOOR for o in objects
        )

    @property
    def ahead_source(self) -> dict[int, int]:
        """``{ahead[s]: s}``: the state a MoveAhead into each state comes from."""
        return self._tables.ahead_source

    def decode(self, state: int) -> tuple[int, int, int]:
        """(i, j, heading degrees) of navigation state ``state``."""
        i, j = self._cells[state >> 2]
        return i, j, (state & 3) * 90

    def state_of(self, i: int, j: int, heading: int) -> int:
        """State id of cell ``(i, j)`` facing ``heading`` degrees (as ``grid.state``)."""
        if type(i) is int and type(j) is int and type(heading) is int:
            cell = self._cell_of.get((i, j))
            h = _HEADING_INDEX.get(heading)
            if cell is not None and h is not None:
                return cell * 4 + h
        return self.grid.state(i, j, heading)

    def initial_state(self, starts: Sequence[tuple[int, int, int]]) -> WorldState:
        """The state at step 0 with agents at ``starts`` ((i, j, heading) each)."""
        agents = []
        cells = set()
        for i, j, heading in starts:
            cell = self._cell_of.get((int(i), int(j)))
            if cell is None or int(heading) % 90 or not 0 <= int(heading) < 360:
                raise EmtpError(f"start pose ({i}, {j}, {heading}) is not a navigable pose")
            pose = cell * 4 + int(heading) // 90
            if pose >> 2 in cells:
                raise EmtpError(f"two agents start on cell ({i}, {j})")
            cells.add(pose >> 2)
            agents.append(AgentState(pose, -1, False))
        n = len(self.object_ids)
        return WorldState(
            step=0,
            agents=tuple(agents),
            parent=self.initial_parent,
            held_by=(-1,) * n,
            flag_step=((-1, -1, -1),) * n,
            flag_source=((None, None, None),) * n,
            put_step=(-1,) * n,
        )

    def poses_now(self, state: WorldState, k: int) -> frozenset[int]:
        """Where object ``k`` can be acted on in ``state``: the poses of the static object
        it now rests on (itself until it or its support moves); none while carried."""
        a = anchor(state, k)
        return NO_POSES if a is None else self.poses[a]

    @functools.cached_property
    def indices_of_type(self) -> dict[str, tuple[int, ...]]:
        """Object indices of each type, ascending."""
        out: dict[str, list[int]] = {}
        for k, t in enumerate(self.types):
            out.setdefault(t, []).append(k)
        return {t: tuple(ks) for t, ks in out.items()}

    @functools.cached_property
    def visibility(self) -> np.ndarray:
        """(n_states, n_objects) bool: what an agent observes from each pose at the start."""
        from emtp_bench.scenes.geometry import visibility_matrix

        return visibility_matrix(self.scene)
