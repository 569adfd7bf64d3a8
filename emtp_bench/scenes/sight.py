"""Exact sight lines on the grid: which cells a segment crosses, and whether a wall is among them.

Rule (docs/scenes.md, "Geometry"): the sight line is the segment from the centre of the
agent's cell towards the instance, ending ``STOP_SHORT`` = 0.2 m before it (so that the
cell an instance stands in, such as a counter's wall cell, does not hide it; a line
shorter than that is empty and clear). It is blocked when

* it passes through the interior of a wall cell (a cell outside the footprint), or
* it passes exactly through a grid corner before its end and the two cells beside it at
  that corner, the ones it only touches, are both walls: two wall cells touching at a
  corner close the gap between them, while a single wall cell touched at its corner does
  not block.

A cell touched only at the line's end point is not crossed. Positions are read to the
micrometre (``round(x * 1e6)``) and every test is exact: the cells crossed are found by a
grid traversal (Amanatides and Woo, 1987) whose next boundary is chosen by comparing
``offset_x * |dz|`` with ``offset_z * |dx|`` in integers (equality is a corner), and a
boundary at parameter ``t = offset / |d_axis|`` lies before the end when
``STOP_SHORT^2 * |d_axis|^2 < (|d_axis| - offset)^2 * (dx^2 + dz^2)``, compared in floats
and, where the two sides come within 1e-12 of each other, again in Python integers. The
start is always a cell centre, so the line never runs along a cell boundary.
"""

from __future__ import annotations

import numpy as np

from emtp_bench.scenes.model import GRID

MICRONS = 1_000_000  # micrometres per metre
CELL_UM = round(GRID * MICRONS)  # a cell's side in micrometres (250,000)
HALF_UM = CELL_UM // 2
STOP_SHORT = 0.2  # metres: the sight line ends this far before the instance
STOP_SHORT_UM = round(STOP_SHORT * MICRONS)
_TIE = 1e-12  # relative gap below which the end test is redone in integers


def to_microns(metres: np.ndarray) -> np.ndarray:
    """Positions in metres -> int64 micrometres (nearest; the geometry's resolution)."""
    return np.rint(np.asarray(metres, dtype=np.float64) * MICRONS).astype(np.int64)


def own_cells(points_xz: np.ndarray) -> np.ndarray:
    """(n, 2) int64: the cell whose centre is nearest each point in metres (ties to even, as
    :attr:`~emtp_bench.scenes.model.ObjectInstance.cell`)."""
    return np.rint(np.asarray(points_xz, dtype=np.float64).reshape(-1, 2) / GRID).astype(np.int64)


class SightGrid:
    """Boolean occupancy of the footprint: True where sight passes (inside a room)."""

    def __init__(self, footprint: np.ndarray):
        footprint = np.asarray(footprint, dtype=np.int64).reshape(-1, 2)
        if len(footprint) == 0:
            self.origin = np.zeros(2, dtype=np.int64)
            self.open = np.zeros((1, 1), dtype=bool)
            return
        self.origin = footprint.min(axis=0) - 1
        shape = footprint.max(axis=0) - self.origin + 2
        self.open = np.zeros(tuple(shape), dtype=bool)
        local = footprint - self.origin
        self.open[local[:, 0], local[:, 1]] = True

    def open_cells(self, cells: np.ndarray) -> np.ndarray:
        """For cells ``(..., 2)`` (int): True where the cell is inside a room."""
        local = np.asarray(cells, dtype=np.int64) - self.origin
        inside = (
            (local[..., 0] >= 0)
            & (local[..., 1] >= 0)
            & (local[..., 0] < self.open.shape[0])
            & (local[..., 1] < self.open.shape[1])
        )
        out = np.zeros(local.shape[:-1], dtype=bool)
        idx = local[inside]
        out[inside] = self.open[idx[:, 0], idx[:, 1]]
        return out


def clear_sight(sight: SightGrid, start_cells: np.ndarray, targets_um: np.ndarray) -> np.ndarray:
    """(n,) bool: the line from each start cell's centre to its target is not blocked.

    ``start_cells`` (n, 2) int cells, ``targets_um`` (n, 2) int64 micrometres,
    """
    cell = np.asarray(start_cells, dtype=np.int64).reshape(-1, 2).copy()
    target = np.asarray(targets_um, dtype=np.int64).reshape(-1, 2)
    n = len(cell)
    delta = target - cell * CELL_UM
    step = np.sign(delta)
    size = np.abs(delta)
    length2 = size[:, 0] ** 2 + size[:, 1] ** 2  # um^2
    offset = np.full((n, 2), HALF_UM, dtype=np.int64)  # distance to the next boundary, per axis
    clear = np.ones(n, dtype=bool)
    live = np.arange(n)
    while live.size:
        sz = size[live]
        off = offset[live]
        crosses = (sz > 0) & (off < sz)  # the next boundary lies before the end, per axis
        moving = crosses[:, 0] | crosses[:, 1]
        live, sz, off, crosses = live[moving], sz[moving], off[moving], crosses[moving]
        if not live.size:
            break
        order = off[:, 0] * sz[:, 1] - off[:, 1] * sz[:, 0]  # < 0: x boundary first
        both = crosses[:, 0] & crosses[:, 1]
        step_x = crosses[:, 0] & (~both | (order <= 0))
        step_z = crosses[:, 1] & (~both | (order >= 0))
        num = np.where(step_x, off[:, 0], off[:, 1])
        den = np.where(step_x, sz[:, 0], sz[:, 1])
        before = _before_end(num, den, length2[live])
        live, step_x, step_z = live[before], step_x[before], step_z[before]
        if not live.size:
            break
        corner = step_x & step_z
        here = cell[live]
        s = step[live]
        if corner.any():
            k = np.flatnonzero(corner)
            side_x = here[k] + np.stack([s[k, 0], np.zeros_like(k)], axis=1)
            side_z = here[k] + np.stack([np.zeros_like(k), s[k, 1]], axis=1)
            closed = ~sight.open_cells(side_x) & ~sight.open_cells(side_z)
            clear[live[k[closed]]] = False
        moved = here + np.stack([step_x * s[:, 0], step_z * s[:, 1]], axis=1)
        cell[live] = moved
        offset[live, 0] += step_x * CELL_UM
        offset[live, 1] += step_z * CELL_UM
        clear[live[~sight.open_cells(moved)]] = False
        live = live[clear[live]]
    return clear


def _before_end(num: np.ndarray, den: np.ndarray, length2: np.ndarray) -> np.ndarray:
    """Whether the boundary at ``t = num / den`` (0 < t < 1) lies before the line's end,
    ``t < 1 - STOP_SHORT / L``: ``STOP_SHORT^2 den^2 < (den - num)^2 L^2`` (see the module)."""
    rest = (den - num).astype(np.float64)
    lhs = float(STOP_SHORT_UM) ** 2 * den.astype(np.float64) ** 2
    rhs = rest**2 * length2.astype(np.float64)
    out = lhs < rhs
    tie = np.abs(lhs - rhs) <= _TIE * np.maximum(lhs, rhs)
    for k in np.flatnonzero(tie).tolist():  # exact in Python integers
        d, r, n2 = int(den[k]), int(den[k] - num[k]), int(length2[k])
        out[k] = STOP_SHORT_UM**2 * d * d < r * r * n2
    return out
