"""Doors between neighbouring rooms: straight runs of cells preferred, a bent corridor when
much shorter (the Doors rule of :mod:`emtp_bench.scenes.house`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from emtp_bench.scenes.house.canvas import SQUARE, Canvas, bfs_link
from emtp_bench.scenes.house.rules import DOOR_WIDTH, STRAIGHT_SLACK, WALL
from emtp_bench.scenes.model import Door, Scene


@dataclass(frozen=True)
class Line:
    """A straight door candidate on one line: cells ``start < c < stop`` along ``axis``."""

    axis: int  # 0: the run goes along i (x), 1: along j (z)
    t: int  # local index of the line on the other axis
    start: int
    stop: int
    wall_lo: int
    wall_hi: int

    @property
    def length(self) -> int:
        return self.stop - self.start - 1

    def cells(self) -> list[tuple[int, int]]:
        run = range(self.start + 1, self.stop)
        return [(c, self.t) if self.axis == 0 else (self.t, c) for c in run]


def straight_lines(canvas: Canvas, a: int, b: int, allowed: np.ndarray) -> dict:
    """Per (axis, line): the shortest straight candidate joining rooms ``a`` and ``b``."""
    best: dict[tuple[int, int], Line] = {}
    for axis in (0, 1):
        nav = canvas.nav if axis == 0 else canvas.nav.T
        owner = canvas.owner if axis == 0 else canvas.owner.T
        ok = allowed if axis == 0 else allowed.T
        bad = np.vstack([np.zeros((1, nav.shape[1]), dtype=np.int64), np.cumsum(~ok, axis=0)])
        line, pos = np.nonzero(nav.T)  # by line, then position along it
        same = line[1:] == line[:-1]
        p, q, t = pos[:-1][same], pos[1:][same], line[:-1][same]
        ra, rb = owner[p, t], owner[q, t]
        keep = (
            (((ra == a) & (rb == b)) | ((ra == b) & (rb == a)))
            & (q - p >= 2)
            & (bad[q, t] - bad[p + 1, t] == 0)
        )
        for pk, qk, tk in zip(p[keep], q[keep], t[keep], strict=True):
            wall = np.flatnonzero(owner[pk + 1 : qk, tk] < 0) + pk + 1
            if len(wall) == 0:
                continue
            found = Line(axis, int(tk), int(pk), int(qk), int(wall.min()), int(wall.max()))
            old = best.get((axis, int(tk)))
            if old is None or found.length < old.length:
                best[(axis, int(tk))] = found
    return best


def door_windows(lines: dict, width: int) -> list[tuple[int, list[Line]]]:
    """Runs of ``width`` neighbouring parallel lines whose wall parts touch, with their cost."""
    out = []
    for (axis, t), first in sorted(lines.items(), key=lambda kv: kv[0]):
        group = [first]
        for w in range(1, width):
            nxt = lines.get((axis, t + w))
            prev = group[-1]
            if nxt is None or nxt.wall_lo > prev.wall_hi or nxt.wall_hi < prev.wall_lo:
                break
            group.append(nxt)
        if len(group) == width:
            out.append((max(line.length for line in group), group))
    return out


def carve_door(
    canvas: Canvas, a: int, b: int, rng: np.random.Generator
) -> list[tuple[int, int]] | None:
    """Carve one door between rooms ``a`` < ``b``; return its former wall cells, or None."""
    own = (canvas.owner == a) | (canvas.owner == b)
    other = (canvas.owner >= 0) & ~own
    near_other = ndimage.binary_dilation(other, structure=SQUARE, iterations=WALL)
    allowed = ~canvas.nav & ~canvas.inst & (own | ((canvas.owner < 0) & ~near_other))
    bent = bfs_link(allowed, canvas.nav & (canvas.owner == a), canvas.nav & (canvas.owner == b))
    if bent is None:
        return None
    lines = straight_lines(canvas, a, b, allowed)
    chosen: list[tuple[int, int]] | None = None
    for width in range(DOOR_WIDTH, 0, -1):
        windows = door_windows(lines, width)
        if not windows:
            continue
        cost = min(c for c, _ in windows)
        if cost > len(bent) + STRAIGHT_SLACK:
            continue
        shortest = [group for c, group in windows if c == cost]
        group = shortest[int(rng.integers(len(shortest)))]
        chosen = [cell for line in group for cell in line.cells()]
        break
    if chosen is None:
        chosen = bent
    wall_cells = [cell for cell in chosen if canvas.owner[cell] < 0]
    for cell in chosen:
        if canvas.owner[cell] < 0:
            canvas.owner[cell] = a
        canvas.nav[cell] = True
    return wall_cells


def carve_doors(
    canvas: Canvas, pairs: list[tuple[int, int]], rng: np.random.Generator
) -> list[Door] | None:
    """One door per pair of neighbouring rooms, or None if some pair cannot be joined."""
    doors = []
    for a, b in pairs:
        wall_cells = carve_door(canvas, a, b, rng)
        if wall_cells is None:
            return None
        for cell in wall_cells:
            i, j = (int(v) for v in np.asarray(cell) + canvas.lo)
            doors.append(Door(i, j, a, b))
    return doors


def door_cost(doors: list[Door]) -> tuple[int, float]:
    """Cells of the largest door, then mean cells per door (fewer is better)."""
    per_pair: dict[tuple[int, int], int] = {}
    for d in doors:
        per_pair[(d.room_a, d.room_b)] = per_pair.get((d.room_a, d.room_b), 0) + 1
    if not per_pair:
        return (0, 0.0)
    return (max(per_pair.values()), len(doors) / len(per_pair))


def door_pairs(scene: Scene) -> list[tuple[int, int]]:
    """The room pairs ``(a, b)``, ``a < b``, joined by at least one door cell."""
    return sorted({(d.room_a, d.room_b) for d in scene.doors})
