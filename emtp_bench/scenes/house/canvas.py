"""A dense local canvas of cells (room owner, navigable, instance) and the shortest
4-connected run between two sets of its cells."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

CROSS = ndimage.generate_binary_structure(2, 1)
SQUARE = np.ones((3, 3), dtype=bool)
STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


@dataclass
class Canvas:
    """Dense arrays over a box of cells: ``owner`` (room or -1 for wall), ``nav``, ``inst``."""

    lo: np.ndarray
    owner: np.ndarray
    nav: np.ndarray
    inst: np.ndarray

    @classmethod
    def empty(cls, lo: np.ndarray, hi: np.ndarray) -> Canvas:
        shape = tuple(int(v) for v in hi - lo + 1)
        return cls(
            lo=lo.astype(np.int64),
            owner=np.full(shape, -1, dtype=np.int16),
            nav=np.zeros(shape, dtype=bool),
            inst=np.zeros(shape, dtype=bool),
        )

    def local(self, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rel = np.asarray(cells, dtype=np.int64).reshape(-1, 2) - self.lo
        return rel[:, 0], rel[:, 1]

    def cells_of(self, mask: np.ndarray) -> np.ndarray:
        return (np.argwhere(mask) + self.lo).astype(np.int32)


def bfs_link(allowed: np.ndarray, sources: np.ndarray, targets: np.ndarray) -> list | None:
    """Shortest 4-connected run of ``allowed`` cells from a source to a target cell.

    Returns the run's cells (local indices, source side first, ends excluded), ``[]`` when a
    source touches a target, or ``None`` when no run exists. Ties: the first target in
    row-major order, then the fixed step order.
    """
    dist = np.full(allowed.shape, -1, dtype=np.int32)
    dist[sources] = 0
    frontier = sources.copy()
    passable = allowed & ~sources & ~targets
    step = 0
    while frontier.any():
        grown = ndimage.binary_dilation(frontier, structure=CROSS)
        hit = grown & targets
        if hit.any():
            cell = tuple(int(v) for v in np.argwhere(hit)[0])
            run = []
            d = step
            while d > 0:
                for di, dj in STEPS:
                    n = (cell[0] + di, cell[1] + dj)
                    if 0 <= n[0] < dist.shape[0] and 0 <= n[1] < dist.shape[1] and dist[n] == d:
                        cell = n
                        break
                run.append(cell)
                d -= 1
            return run[::-1]
        step += 1
        frontier = grown & passable & (dist < 0)
        dist[frontier] = step
    return None
