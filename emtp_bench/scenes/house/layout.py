"""Members of a house on the slots of a row or a two-column grid, slid towards each other
(the Layout rule of :mod:`emtp_bench.scenes.house`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emtp_bench.scenes.house.islands import link_islands
from emtp_bench.scenes.house.rules import JITTER, SLIDE_LIMIT, WALL
from emtp_bench.scenes.model import Scene


@dataclass
class Member:
    scene: Scene
    nav: np.ndarray  # (n, 2) int64 cells
    foot: np.ndarray  # (m, 2) int64 cells, navigable cells included
    inst: np.ndarray  # (p, 2) int64 cells of the instances
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, scene: Scene) -> Member:
        scene = link_islands(scene)
        nav = np.asarray(scene.cells, dtype=np.int64).reshape(-1, 2)
        foot = np.unique(np.vstack([np.asarray(scene.footprint, dtype=np.int64), nav]), axis=0)
        inst = np.array([o.cell for o in scene.objects], dtype=np.int64).reshape(-1, 2)
        return cls(scene, nav, foot, inst, foot.min(axis=0), foot.max(axis=0))

    @property
    def extent(self) -> np.ndarray:
        return self.hi - self.lo + 1


def forbid(forbidden: np.ndarray, lo: np.ndarray, cells: np.ndarray) -> None:
    """Mark the cells within ``WALL`` cells (Chebyshev) of ``cells`` in ``forbidden``."""
    rel = cells - lo
    for a in range(-WALL, WALL + 1):
        for b in range(-WALL, WALL + 1):
            forbidden[rel[:, 0] + a, rel[:, 1] + b] = True


@dataclass
class Layout:
    offsets: list[np.ndarray]  # per member: cell offset (di, dj)
    pairs: list[tuple[int, int]]  # members on neighbouring slots, lower index first


def draw_layout(rng: np.random.Generator, members: list[Member]) -> Layout:
    """Seeded slots, in-slot positions and compaction (see the module rules)."""
    n = len(members)
    grid = n >= 3 and bool(rng.integers(2))
    slots = [(s % 2, s // 2) if grid else (s, 0) for s in range(n)]
    if bool(rng.integers(2)):
        slots = [(b, a) for a, b in slots]
    order = [int(k) for k in rng.permutation(n)]  # order[s]: member on slot s
    slot_of = {order[s]: slots[s] for s in range(n)}
    offsets: list[np.ndarray] = [np.zeros(2, dtype=np.int64) for _ in range(n)]
    n_slots = [max(s[a] for s in slots) + 1 for a in (0, 1)]
    for axis in (0, 1):
        sizes = [0] * n_slots[axis]
        for k, m in enumerate(members):
            t = slot_of[k][axis]
            sizes[t] = max(sizes[t], int(m.extent[axis]))
        starts = np.concatenate([[0], np.cumsum(np.asarray(sizes) + WALL)])[:-1]
        for k, m in enumerate(members):
            t = slot_of[k][axis]
            slack = sizes[t] - int(m.extent[axis])
            jitter = int(rng.integers(0, JITTER + 1))
            if n_slots[axis] == 1:
                pos = slack // 2 + int(rng.integers(-JITTER, JITTER + 1))
            elif t == 0:
                pos = slack - jitter
            else:
                pos = jitter
            pos = min(max(pos, 0), slack)
            offsets[k][axis] = int(starts[t]) + pos - int(m.lo[axis])
    placed_lo = np.min([m.lo + off for m, off in zip(members, offsets, strict=True)], axis=0)
    placed_hi = np.max([m.hi + off for m, off in zip(members, offsets, strict=True)], axis=0)
    box_lo = placed_lo - SLIDE_LIMIT - WALL - 1
    forbidden = np.zeros(tuple(placed_hi - box_lo + WALL + 2), dtype=bool)
    for s in range(n):
        k = order[s]
        slid = [0, 0]
        moved = True
        while moved and s > 0:
            moved = False
            for axis in (0, 1):
                if slots[s][axis] == 0 or slid[axis] >= SLIDE_LIMIT:
                    continue
                trial = offsets[k].copy()
                trial[axis] -= 1
                rel = members[k].foot + trial - box_lo
                if not forbidden[rel[:, 0], rel[:, 1]].any():
                    offsets[k] = trial
                    slid[axis] += 1
                    moved = True
        forbid(forbidden, box_lo, members[k].foot + offsets[k])
    pairs = []
    for s in range(n):
        for r in range(s + 1, n):
            if sum(abs(a - b) for a, b in zip(slots[s], slots[r], strict=True)) == 1:
                pairs.append(tuple(sorted((order[s], order[r]))))
    return Layout(offsets, sorted(pairs))
