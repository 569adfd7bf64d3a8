"""An independent implementation of the interaction-pose rule of docs/scenes.md, for tests.

It shares no code with :mod:`emtp_bench.scenes.geometry` or :mod:`emtp_bench.scenes.sight`:
one pair (cell, instance) at a time, in Python integers and fractions. Instead of walking
the cells a sight line crosses, it clips the line against every wall cell of its bounding
box (Liang-Barsky: the open square is met for ``t`` in an open interval) and tests every
corner of those wall cells for the corner rule. Positions are micrometres,
``round(x * 1e6)``; cells are 250,000 um wide with their centres at multiples of it.
"""

from __future__ import annotations

from fractions import Fraction

from emtp_bench.scenes.model import ObjectInstance, Pose, Scene

CELL = 250_000
HALF = 125_000
STOP = 200_000  # the sight line ends 0.2 m before the instance
REACH = 1_500_000  # interaction distance


def microns(v: float) -> int:
    return round(v * 1_000_000)


def _entry(s: tuple[int, int], d: tuple[int, int], centre: tuple[int, int]) -> Fraction | None:
    """The least ``t`` in [0, 1] where ``s + t d`` is inside the open square around
    ``centre``, or None when the segment never enters its interior."""
    lo, hi = Fraction(0), Fraction(1)
    for axis in (0, 1):
        a, b = centre[axis] - HALF, centre[axis] + HALF
        if d[axis] == 0:
            if not a < s[axis] < b:
                return None
            continue
        t1, t2 = Fraction(a - s[axis], d[axis]), Fraction(b - s[axis], d[axis])
        if t1 > t2:
            t1, t2 = t2, t1
        lo, hi = max(lo, t1), min(hi, t2)
    return lo if lo < hi else None


def _before_end(t: Fraction, length2: int) -> bool:
    """``t < 1 - STOP / L`` with ``L^2 = length2``, exactly."""
    rest = 1 - t
    return rest > 0 and rest * rest * length2 > STOP * STOP


def sight_clear(walls: Walls, cell: tuple[int, int], target: tuple[int, int]) -> bool:
    """The sight line from ``cell``'s centre to ``target`` (um) crosses no wall."""
    s = (cell[0] * CELL, cell[1] * CELL)
    d = (target[0] - s[0], target[1] - s[1])
    length2 = d[0] * d[0] + d[1] * d[1]
    box = [
        range(
            (min(s[a], target[a]) + HALF) // CELL - 1,
            (max(s[a], target[a]) + HALF) // CELL + 2,
        )
        for a in (0, 1)
    ]
    for i in box[0]:
        for j in box[1]:
            if (i, j) not in walls:
                continue
            t = _entry(s, d, (i * CELL, j * CELL))
            if t is not None and _before_end(t, length2):
                return False
            for ci in (i * CELL - HALF, i * CELL + HALF):  # this wall cell's corners
                for cj in (j * CELL - HALF, j * CELL + HALF):
                    if _corner_blocks(walls, s, d, length2, (ci, cj)):
                        return False
    return True


def _corner_blocks(
    walls: Walls, s: tuple[int, int], d: tuple[int, int], length2: int, corner: tuple[int, int]
) -> bool:
    """The line passes through ``corner`` before its end, between two wall cells."""
    kx, kz = corner[0] - s[0], corner[1] - s[1]
    if d[0] * kz - d[1] * kx != 0 or d[0] == 0 or d[1] == 0:
        return False
    t = Fraction(d[0] * kx + d[1] * kz, length2)
    if not (t > 0 and _before_end(t, length2)):
        return False
    sx, sz = (1 if d[0] > 0 else -1), (1 if d[1] > 0 else -1)
    # the cells beside the line at the corner: ahead along x only, and ahead along z only
    side_a = ((corner[0] + sx * HALF) // CELL, (corner[1] - sz * HALF) // CELL)
    side_b = ((corner[0] - sx * HALF) // CELL, (corner[1] + sz * HALF) // CELL)
    return side_a in walls and side_b in walls


def in_field_of_view(dx: int, dz: int, heading: int) -> bool:
    """The 90-degree field of view around ``heading`` (boundary included)."""
    forward, lateral = {0: (dz, dx), 90: (dx, dz), 180: (-dz, dx), 270: (-dx, dz)}[heading]
    return forward >= abs(lateral)


def reference_poses(scene: Scene, obj: ObjectInstance, walls: Walls) -> set[Pose]:
    """Every interaction pose of ``obj`` by the documented rule, recorded poses included."""
    target = (microns(obj.x), microns(obj.z))
    own = (round(obj.x / 0.25), round(obj.z / 0.25))
    navigable = {(int(i), int(j)) for i, j in scene.cells.tolist()}
    poses = {p for p in obj.recorded_poses if (p.i, p.j) in navigable}
    for cell in navigable:
        dx, dz = target[0] - cell[0] * CELL, target[1] - cell[1] * CELL
        if dx * dx + dz * dz > REACH * REACH:
            continue
        headings = [h for h in (0, 90, 180, 270) if cell == own or in_field_of_view(dx, dz, h)]
        if headings and sight_clear(walls, cell, target):
            poses.update(Pose(cell[0], cell[1], h) for h in headings)
    return poses


class Walls:
    """The cells outside a scene's footprint (``cell in walls``)."""

    def __init__(self, scene: Scene):
        self.footprint = {(int(i), int(j)) for i, j in scene.footprint.tolist()}

    def __contains__(self, cell: object) -> bool:
        return cell not in self.footprint
