"""The navigation grid: navigable 0.25 m cells, (cell, heading) states and their successors.

Conventions follow AI2-THOR. A cell is a pair of integer grid indices ``(i, j)`` with
``x = i * 0.25`` m and ``z = j * 0.25`` m. Headings are 0, 90, 180 and 270 degrees, with heading
index ``h = deg / 90``; heading 0 faces +z (``j + 1``), 90 faces +x (``i + 1``), 180 faces -z and
270 faces -x. The state of an agent standing on navigable cell number ``c`` (in the canonical
order of :attr:`NavGrid.cells`, sorted by ``(i, j)``) with heading index ``h`` is ``c * 4 + h``.

Three unit-cost actions move between states: ``MoveAhead`` (one cell along the heading, with no
successor when the target cell is not navigable), ``RotateLeft`` (heading - 90 degrees) and
``RotateRight`` (heading + 90 degrees).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from emtp_bench.errors import EmtpError

GRID_SIZE_M: float = 0.25
"""Side of one grid cell, in metres."""

N_HEADINGS: int = 4
"""Number of headings per cell; a state id is ``cell_index * N_HEADINGS + heading_index``."""

HEADINGS_DEG: tuple[int, ...] = (0, 90, 180, 270)
"""Heading in degrees for each heading index."""

HEADING_STEPS: np.ndarray = np.array([[0, 1], [1, 0], [0, -1], [-1, 0]], dtype=np.int64)
"""Grid step ``(di, dj)`` taken by ``MoveAhead`` for each heading index."""
HEADING_STEPS.setflags(write=False)

ACTIONS: tuple[str, ...] = ("MoveAhead", "RotateLeft", "RotateRight")
"""Action names, in the column order of :attr:`NavGrid.succ` (also the tie-break order)."""

MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT = 0, 1, 2
"""Column of each action in :attr:`NavGrid.succ`."""

NO_STATE: int = -1
"""Entry of :attr:`NavGrid.succ` where ``MoveAhead`` is blocked, and of :meth:`NavGrid.cell_indices`
for cells that are not navigable."""


class NavError(EmtpError):
    """Base class of the errors raised by the navigation layer."""


class GridError(NavError, ValueError):
    """The navigable cells handed to :class:`NavGrid` are malformed (shape, values, duplicates)."""


class NotNavigableError(NavError, KeyError):
    """A cell ``(i, j)`` is not one of the grid's navigable cells."""

    def __init__(self, cell: tuple[int, int]):
        self.cell = (int(cell[0]), int(cell[1]))
        super().__init__(f"cell (i={self.cell[0]}, j={self.cell[1]}) is not navigable")

    def __str__(self) -> str:
        return str(self.args[0])

    def __reduce__(self):
        return (self.__class__, (self.cell,))


class InvalidStateError(NavError, ValueError):
    """A state id, cell index or heading is out of range for the grid."""


def heading_index(heading_deg: float) -> int:
    """Heading index 0-3 of a heading in degrees (any multiple of 90, taken modulo 360)."""
    try:
        value = float(heading_deg)
    except (TypeError, ValueError):
        raise InvalidStateError(
            f"heading must be a number of degrees, got {heading_deg!r}"
        ) from None
    if not np.isfinite(value) or value % 90.0 != 0.0:
        raise InvalidStateError(
            f"heading must be a multiple of 90 degrees (0, 90, 180, 270), got {heading_deg!r}"
        )
    return int(value // 90.0) % N_HEADINGS


def _as_index_array(cells: ArrayLike, what: str) -> np.ndarray:
    arr = np.asarray(cells)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise GridError(
            f"{what} must be an (n, 2) array of (i, j) grid indices, got shape {arr.shape}"
        )
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.number):
        raise GridError(f"{what} must hold integer grid indices, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.integer):
        return arr.astype(np.int64)
    if not np.all(np.isfinite(arr)) or not np.array_equal(arr, np.rint(arr)):
        raise GridError(
            f"{what} must hold integer grid indices; use NavGrid.from_metres for (x, z) in metres"
        )
    return arr.astype(np.int64)


class NavGrid:
    """Navigable cells of one scene and the (cell, heading) state graph over them.

    ``cells`` is an (n, 2) int64 array of grid indices ``(i, j)`` sorted by ``(i, j)``; row ``c``
    is cell index ``c``. ``succ`` is an (n_states, 3) int64 array: ``succ[s, a]`` is the state
    reached from state ``s`` by action ``ACTIONS[a]``, or ``NO_STATE`` (-1) where ``MoveAhead``
    would leave the navigable cells. All arrays are read-only.
    """

    def __init__(self, cells: ArrayLike):
        """Build the grid from an (n, 2) array of navigable ``(i, j)`` grid indices (n >= 1).

        Raises :class:`GridError` (a ``ValueError``) on a bad shape, non-integer values, an
        empty array or duplicate cells.
        """
        arr = _as_index_array(cells, "navigable cells")
        if arr.shape[0] == 0:
            raise GridError("a navigation grid needs at least one navigable cell")
        order = np.lexsort((arr[:, 1], arr[:, 0]))
        arr = arr[order]
        dup = np.flatnonzero(np.all(arr[1:] == arr[:-1], axis=1))
        if dup.size:
            shown = ", ".join(f"({arr[k, 0]}, {arr[k, 1]})" for k in dup[:5])
            more = f" and {dup.size - 5} more" if dup.size > 5 else ""
            raise GridError(f"duplicate navigable cells: {shown}{more}")
        self._lo = arr.min(axis=0)
        span = arr.max(axis=0) - self._lo + 1
        if np.any(span >= 2**31):
            raise GridError(f"grid indices span {tuple(int(v) for v in span)} cells; too large")
        self._width = int(span[1])
        self._span = span
        arr.setflags(write=False)
        self.cells: np.ndarray = arr
        self._keys = (arr[:, 0] - self._lo[0]) * self._width + (arr[:, 1] - self._lo[1])
        self.n_cells: int = int(arr.shape[0])
        self.n_states: int = self.n_cells * N_HEADINGS

    @classmethod
    def from_metres(cls, xz: ArrayLike, grid_size: float = GRID_SIZE_M) -> NavGrid:
        """Build the grid from an (n, 2) array of cell positions ``(x, z)`` in metres.

        Each coordinate is divided by ``grid_size`` (metres, 0.25 by default) and rounded to the
        nearest integer index; positions that round to the same cell raise :class:`GridError`.
        """
        arr = np.asarray(xz, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise GridError(f"positions must be an (n, 2) array of (x, z) metres, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise GridError("positions must be finite (x, z) metres")
        return cls(np.rint(arr / grid_size).astype(np.int64))

    def __repr__(self) -> str:
        return f"NavGrid(n_cells={self.n_cells}, n_states={self.n_states})"

    def __len__(self) -> int:
        return self.n_cells

    # -- cells --------------------------------------------------------------------------------

    def cell_indices(self, cells: ArrayLike) -> np.ndarray:
        """Cell index (int64) of each row ``(i, j)`` of an (m, 2) array; -1 where not navigable."""
        query = _as_index_array(cells, "cells")
        rel = query - self._lo
        inside = np.all((rel >= 0) & (rel < self._span), axis=1)
        keys = rel[:, 0] * self._width + rel[:, 1]
        pos = np.searchsorted(self._keys, np.where(inside, keys, -1))
        pos = np.minimum(pos, self.n_cells - 1)
        found = inside & (self._keys[pos] == keys)
        return np.where(found, pos, NO_STATE).astype(np.int64)

    def cell_index(self, i: int, j: int) -> int:
        """Cell index of grid cell ``(i, j)``; :class:`NotNavigableError` if it is not navigable."""
        try:
            index = self._index_of_cell.get((i, j))
        except TypeError:  # unhashable (arrays): the validating path below decides
            index = None
        if index is not None:
            return index
        index = int(self.cell_indices(np.array([[i, j]]))[0])  # validates the type
        if index < 0:
            raise NotNavigableError((i, j))
        return index

    @cached_property
    def _index_of_cell(self) -> dict[tuple[int, int], int]:
        return {(int(i), int(j)): n for n, (i, j) in enumerate(self.cells)}

    def cell_xz(self, cell_index: ArrayLike) -> np.ndarray:
        """Position ``(x, z)`` in metres of one cell index (shape (2,)) or of an array of them."""
        idx = self._check_cells(cell_index)
        return self.cells[idx] * GRID_SIZE_M

    @cached_property
    def neighbours(self) -> np.ndarray:
        """(n_cells, 4) int64: the cell one step along each heading index, or -1 if none."""
        targets = self.cells[:, None, :] + HEADING_STEPS[None, :, :]
        out = self.cell_indices(targets.reshape(-1, 2)).reshape(self.n_cells, N_HEADINGS)
        out.setflags(write=False)
        return out

    def components(self) -> np.ndarray:
        """Connected-component label (int64) per cell under 4-neighbour adjacency.

        Labels are 0, 1, ... numbered in the order of each component's first cell.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        nb = self.neighbours[:, :2]  # +z and +x neighbours; adjacency is symmetric
        src = np.repeat(np.arange(self.n_cells), 2)
        dst = nb.ravel()
        keep = dst >= 0
        adj = coo_matrix(
            (np.ones(int(keep.sum()), dtype=np.int8), (src[keep], dst[keep])),
            shape=(self.n_cells, self.n_cells),
        )
        _, labels = connected_components(adj, directed=False)
        _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
        rank = np.empty(first.size, dtype=np.int64)
        rank[np.argsort(first)] = np.arange(first.size)
        return rank[inverse.ravel()]

    def is_connected(self) -> bool:
        """Whether every navigable cell can be reached from every other one."""
        return bool(self.components().max() == 0)

    # -- states -------------------------------------------------------------------------------

    def state(self, i: int, j: int, heading_deg: float) -> int:
        """State id of standing on cell ``(i, j)`` facing ``heading_deg`` degrees."""
        return self.cell_index(i, j) * N_HEADINGS + heading_index(heading_deg)

    def state_from_metres(self, x: float, z: float, heading_deg: float) -> int:
        """State id of the pose ``(x m, z m, heading_deg)``, rounding to the 0.25 m grid."""
        i, j = (int(v) for v in np.rint(np.array([x, z], dtype=np.float64) / GRID_SIZE_M))
        return self.state(i, j, heading_deg)

    def states_of_cells(
        self, cell_indices: ArrayLike, headings_deg: ArrayLike | None = None
    ) -> np.ndarray:
        """Sorted unique state ids of the given cells facing the given headings (default: all)."""
        cells = self._check_cells(np.atleast_1d(np.asarray(cell_indices)))
        if headings_deg is None:
            hs = np.arange(N_HEADINGS)
        else:
            hs = np.array([heading_index(h) for h in np.atleast_1d(headings_deg)], dtype=np.int64)
        return np.unique((cells[:, None] * N_HEADINGS + hs[None, :]).ravel())

    def decode(self, state: int) -> tuple[int, int, int]:
        """``(i, j, heading_deg)`` of a state id."""
        s = int(self.check_states(state))
        i, j = self.cells[s // N_HEADINGS]
        return int(i), int(j), HEADINGS_DEG[s % N_HEADINGS]

    def decode_array(self, states: ArrayLike) -> np.ndarray:
        """(m, 3) int64 array of ``(i, j, heading_deg)`` rows for an array of state ids."""
        s = np.atleast_1d(self.check_states(states))
        out = np.empty((s.size, 3), dtype=np.int64)
        out[:, :2] = self.cells[s // N_HEADINGS]
        out[:, 2] = (s % N_HEADINGS) * 90
        return out

    def check_states(self, states: ArrayLike) -> np.ndarray:
        """``states`` as an int64 array; raises :class:`InvalidStateError` on ids out of range."""
        arr = np.asarray(states)
        if arr.dtype == np.bool_ or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
            raise InvalidStateError(f"state ids must be integers, got dtype {arr.dtype}")
        arr = arr.astype(np.int64)
        bad = (arr < 0) | (arr >= self.n_states)
        if np.any(bad):
            raise InvalidStateError(
                f"state id {int(arr[bad].ravel()[0])} is out of range for a grid of "
                f"{self.n_states} states (0..{self.n_states - 1})"
            )
        return arr

    def _check_cells(self, cell_indices: ArrayLike) -> np.ndarray:
        arr = np.asarray(cell_indices)
        if arr.dtype == np.bool_ or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
            raise InvalidStateError(f"cell indices must be integers, got dtype {arr.dtype}")
        arr = arr.astype(np.int64)
        bad = (arr < 0) | (arr >= self.n_cells)
        if np.any(bad):
            raise InvalidStateError(
                f"cell index {int(arr[bad].ravel()[0])} is out of range for a grid of "
                f"{self.n_cells} cells (0..{self.n_cells - 1})"
            )
        return arr

    @cached_property
    def succ(self) -> np.ndarray:
        """(n_states, 3) int64 successor table, columns ``ACTIONS``; -1 where MoveAhead fails."""
        cell = np.repeat(np.arange(self.n_cells, dtype=np.int64), N_HEADINGS)
        h = np.tile(np.arange(N_HEADINGS, dtype=np.int64), self.n_cells)
        out = np.empty((self.n_states, 3), dtype=np.int64)
        target = self.neighbours.ravel()
        out[:, MOVE_AHEAD] = np.where(target >= 0, target * N_HEADINGS + h, NO_STATE)
        out[:, ROTATE_LEFT] = cell * N_HEADINGS + (h - 1) % N_HEADINGS
        out[:, ROTATE_RIGHT] = cell * N_HEADINGS + (h + 1) % N_HEADINGS
        out.setflags(write=False)
        return out

    @cached_property
    def search_table(self) -> np.ndarray:
        """(n_states, 3) int64 :attr:`pred` with -1 replaced by the sentinel ``n_states``
        (the table the compiled searches read; read-only)."""
        out = np.where(self.pred >= 0, self.pred, self.n_states)
        out.setflags(write=False)
        return out

    @cached_property
    def pred(self) -> np.ndarray:
        """(n_states, 3) int64 predecessor table: ``pred[s, a]`` is the state from which action
        ``ACTIONS[a]`` leads to ``s``, or -1 if no state does (MoveAhead from outside the grid)."""
        cell = np.repeat(np.arange(self.n_cells, dtype=np.int64), N_HEADINGS)
        h = np.tile(np.arange(N_HEADINGS, dtype=np.int64), self.n_cells)
        behind = self.neighbours[cell, (h + 2) % N_HEADINGS]
        out = np.empty((self.n_states, 3), dtype=np.int64)
        out[:, MOVE_AHEAD] = np.where(behind >= 0, behind * N_HEADINGS + h, NO_STATE)
        out[:, ROTATE_LEFT] = cell * N_HEADINGS + (h + 1) % N_HEADINGS
        out[:, ROTATE_RIGHT] = cell * N_HEADINGS + (h - 1) % N_HEADINGS
        out.setflags(write=False)
        return out
