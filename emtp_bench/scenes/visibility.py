"""Compiled visibility: which (cell, target) pairs see each other, one loop per pair.

:func:`pairs` lists the (cell, target, headings) pairs that see each other under the rules
of :mod:`emtp_bench.scenes.geometry` (within ``max_distance``, the 90-degree field of view
with its boundary, every heading on the target's own cell, and a clear sight line by
:func:`emtp_bench.scenes.sight.clear_sight`). The sight line is walked in the compiled
:func:`_pairs_kernel` with the same integer traversal; where the end test's two sides come
within the relative tie band (``1e-12``) the kernel leaves the pair undecided and the
pure-numpy :func:`~emtp_bench.scenes.sight.clear_sight` decides it in Python integers, so
the result is :func:`~emtp_bench.scenes.geometry.pair_visibility`'s exactly (tested on
random footprints in ``tests/test_learnable_fast.py`` and on scenes in
``tests/test_compiled.py``). :func:`pair_visibility` and :func:`visibility_matrix` are
those of :mod:`emtp_bench.scenes.geometry` from these pairs.
"""

from __future__ import annotations

import numba
import numpy as np

from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.sight import (
    CELL_UM,
    HALF_UM,
    MICRONS,
    STOP_SHORT_UM,
    SightGrid,
    clear_sight,
    own_cells,
    to_microns,
)

_TIE = 1e-12  # as emtp_bench.scenes.sight
UNDECIDED = 2  # a pair the kernel leaves to clear_sight


def pairs(
    cells: np.ndarray, sight: SightGrid, targets_xz: np.ndarray, max_distance: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cell index, target index, heading bits) of every pair that sees, ordered by cell,
    then target; bit ``h`` (1 << h) set for each heading index ``h`` that sees."""
    cells = np.ascontiguousarray(np.asarray(cells, dtype=np.int64).reshape(-1, 2))
    targets_xz = np.asarray(targets_xz, dtype=np.float64).reshape(-1, 2)
    if len(cells) == 0 or len(targets_xz) == 0:
        empty = np.empty(0, dtype=np.int64)
        return empty, empty, np.empty(0, dtype=np.uint8)
    targets = np.ascontiguousarray(to_microns(targets_xz))
    own = np.ascontiguousarray(own_cells(targets_xz))
    reach = round(max_distance * MICRONS)
    ci, ti, bits, status = _pairs_kernel(
        cells,
        targets,
        own,
        np.int64(reach) * np.int64(reach),
        np.ascontiguousarray(sight.open),
        np.int64(sight.origin[0]),
        np.int64(sight.origin[1]),
    )
    undecided = np.flatnonzero(status == UNDECIDED)
    if undecided.size:
        clear = clear_sight(sight, cells[ci[undecided]], targets[ti[undecided]])
        status[undecided] = clear
    keep = status == 1
    return ci[keep], ti[keep], bits[keep]


def pair_visibility(
    cells: np.ndarray, sight: SightGrid, targets_xz: np.ndarray, max_distance: float
) -> np.ndarray:
    """(n_cells, n_targets, 4) bool, equal to
    :func:`emtp_bench.scenes.geometry.pair_visibility`."""
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    targets_xz = np.asarray(targets_xz, dtype=np.float64).reshape(-1, 2)
    out = np.zeros((len(cells), len(targets_xz), 4), dtype=bool)
    ci, ti, bits = pairs(cells, sight, targets_xz, max_distance)
    for h in range(4):
        on = (bits >> h) & 1 == 1
        out[ci[on], ti[on], h] = True
    return out


def visibility_matrix(scene: Scene, max_distance: float) -> np.ndarray:
    """(n_states, n_objects) bool, equal to
    :func:`emtp_bench.scenes.geometry.visibility_matrix`."""
    cells = scene.nav_grid.cells
    targets = np.array([[o.x, o.z] for o in scene.objects], dtype=np.float64).reshape(-1, 2)
    mask = pair_visibility(cells, SightGrid(scene.footprint), targets, max_distance)
    return np.ascontiguousarray(mask.transpose(0, 2, 1).reshape(len(cells) * 4, len(targets)))


@numba.njit(cache=True, nogil=True)
def _is_open(open_grid, oi, oj, i, j):  # pragma: no cover - compiled
    a, b = i - oi, j - oj
    if a < 0 or b < 0 or a >= open_grid.shape[0] or b >= open_grid.shape[1]:
        return False
    return open_grid[a, b]


@numba.njit(cache=True, nogil=True)
def _line_status(open_grid, oi, oj, ci, cj, tx, tz):  # pragma: no cover - compiled
    """1 clear, 0 blocked, UNDECIDED: :func:`clear_sight` for one line."""
    dx = tx - ci * CELL_UM
    dz = tz - cj * CELL_UM
    sx = 1 if dx > 0 else (-1 if dx < 0 else 0)
    sz = 1 if dz > 0 else (-1 if dz < 0 else 0)
    ax = abs(dx)
    az = abs(dz)
    length2 = float(ax * ax + az * az)
    offx = np.int64(HALF_UM)
    offz = np.int64(HALF_UM)
    stop2 = float(STOP_SHORT_UM) ** 2
    while True:
        cx = ax > 0 and offx < ax
        cz = az > 0 and offz < az
        if not (cx or cz):
            return 1
        order = offx * az - offz * ax
        both = cx and cz
        step_x = cx and ((not both) or order <= 0)
        step_z = cz and ((not both) or order >= 0)
        if step_x:
            num, den = offx, ax
        else:
            num, den = offz, az
        rest = float(den - num)
        lhs = stop2 * float(den) ** 2
        rhs = rest**2 * length2
        if abs(lhs - rhs) <= _TIE * max(lhs, rhs):
            return UNDECIDED
        if not lhs < rhs:
            return 1
        corner = step_x and step_z
        if corner and not (
            _is_open(open_grid, oi, oj, ci + sx, cj) or _is_open(open_grid, oi, oj, ci, cj + sz)
        ):
            return 0  # through a corner between two wall cells
        if step_x:
            ci += sx
            offx += CELL_UM
        if step_z:
            cj += sz
            offz += CELL_UM
        if not _is_open(open_grid, oi, oj, ci, cj):
            return 0


@numba.njit(cache=True, nogil=True)
def _pairs_kernel(cells, targets, own, reach2, open_grid, oi, oj):  # pragma: no cover
    """Every (cell, target) pair within reach with a heading that sees it, its heading
    bits and its line status (see :func:`_line_status`)."""
    n, m = cells.shape[0], targets.shape[0]
    count = 0
    for c in range(n):
        x0 = cells[c, 0] * CELL_UM
        z0 = cells[c, 1] * CELL_UM
        for t in range(m):
            dx = targets[t, 0] - x0
            dz = targets[t, 1] - z0
            if dx * dx + dz * dz <= reach2:
                count += 1
    ci = np.empty(count, dtype=np.int64)
    ti = np.empty(count, dtype=np.int64)
    bits = np.empty(count, dtype=np.uint8)
    status = np.empty(count, dtype=np.int8)
    k = 0
    for c in range(n):
        x0 = cells[c, 0] * CELL_UM
        z0 = cells[c, 1] * CELL_UM
        for t in range(m):
            dx = targets[t, 0] - x0
            dz = targets[t, 1] - z0
            if dx * dx + dz * dz > reach2:
                continue
            if cells[c, 0] == own[t, 0] and cells[c, 1] == own[t, 1]:
                b = 15
            else:
                b = 0
                if dz >= abs(dx):
                    b |= 1
                if dx >= abs(dz):
                    b |= 2
                if -dz >= abs(dx):
                    b |= 4
                if -dx >= abs(dz):
                    b |= 8
            if b == 0:
                continue
            ci[k] = c
            ti[k] = t
            bits[k] = b
            status[k] = _line_status(
                open_grid, oi, oj, cells[c, 0], cells[c, 1], targets[t, 0], targets[t, 1]
            )
            k += 1
    return ci[:k], ti[:k], bits[:k], status[:k]
