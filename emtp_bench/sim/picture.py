"""What the environment's ``render()`` returns: a top-down RGB frame and a text grid.

Both are drawn from the world state alone (no plotting library), with the grid's +z
(``j``) up and +x (``i``) to the right, one cell of 0.25 m per ``CELL_PIXELS`` pixels or
per character. Walls and cells outside every room are dark, cells inside a room but not
navigable (under furniture) mid-grey, navigable cells light; receptacles are brown squares
and pickupable objects orange dots, each where it rests now (a carried object is drawn
inside its carrier); agents are triangles pointing along their heading, one colour each.
"""

from __future__ import annotations

import numpy as np

from emtp_bench.nav.grid import GRID_SIZE_M
from emtp_bench.sim.state import WorldState
from emtp_bench.sim.world import World, anchor

CELL_PIXELS = 8  # pixels per 0.25 m cell in an RGB frame
BORDER_CELLS = 1  # cells of wall drawn around the scene's footprint

WALL_RGB = (61, 61, 61)
FURNITURE_RGB = (150, 150, 150)
FLOOR_RGB = (235, 235, 228)
RECEPTACLE_RGB = (160, 82, 45)
PICKUPABLE_RGB = (255, 127, 14)
AGENT_RGB: tuple[tuple[int, int, int], ...] = (
    (230, 25, 75),
    (60, 180, 75),
    (67, 99, 216),
    (245, 130, 49),
    (145, 30, 180),
    (0, 128, 128),
    (240, 50, 230),
    (154, 99, 36),
)

WALL_CHAR, FURNITURE_CHAR, FLOOR_CHAR, OBJECT_CHAR = "#", "=", ".", "o"
HEADING_WORDS = {0: "north (+z)", 90: "east (+x)", 180: "south (-z)", 270: "west (-x)"}


class _Canvas:
    """Cell bounds of a world's footprint (with a border) and the cell kind per cell."""

    def __init__(self, world: World) -> None:
        scene = world.scene
        cells = np.vstack([scene.footprint.reshape(-1, 2), scene.cells.reshape(-1, 2)])
        self.i0, self.j0 = (cells.min(axis=0) - BORDER_CELLS).tolist()
        i1, j1 = (cells.max(axis=0) + BORDER_CELLS).tolist()
        self.width, self.height = i1 - self.i0 + 1, j1 - self.j0 + 1
        kind = np.zeros((self.height, self.width), dtype=np.int8)  # 0 wall, 1 furniture, 2 floor
        for value, part in ((1, scene.footprint), (2, scene.cells)):
            part = part.reshape(-1, 2)
            kind[self.row(part[:, 1]), part[:, 0] - self.i0] = value
        self.kind = kind

    def row(self, j):
        """Row of grid index ``j`` (row 0 is the largest ``j``, at the top)."""
        return self.height - 1 - (j - self.j0)


def _object_places(world: World, state: WorldState) -> list[tuple[int, float, float]]:
    """(object index, x, z) of every object not carried, where it rests in ``state``."""
    objects = world.scene.objects
    out = []
    for k in range(len(world.object_ids)):
        a = anchor(state, k)
        if a is not None:
            out.append((k, objects[a].x, objects[a].z))
    return out


def rgb_frame(world: World, state: WorldState, cell_pixels: int = CELL_PIXELS) -> np.ndarray:
    """A top-down picture of ``state`` as a ``uint8`` array of shape (H, W, 3).

    ``H = cell_pixels * (rows of the footprint + 2)`` and likewise ``W`` for columns."""
    if cell_pixels < 4:
        raise ValueError(f"cell_pixels must be at least 4, got {cell_pixels}")
    canvas = _Canvas(world)
    palette = np.array([WALL_RGB, FURNITURE_RGB, FLOOR_RGB], dtype=np.uint8)
    image = np.repeat(np.repeat(palette[canvas.kind], cell_pixels, 0), cell_pixels, 1)
    h, w = image.shape[:2]

    def centre(x: float, z: float) -> tuple[int, int]:
        col = (x / GRID_SIZE_M - canvas.i0 + 0.5) * cell_pixels
        row = (canvas.height - (z / GRID_SIZE_M - canvas.j0 + 0.5)) * cell_pixels
        return int(np.floor(row)), int(np.floor(col))

    def square(row: int, col: int, half: int, rgb) -> None:
        image[max(row - half, 0) : min(row + half, h), max(col - half, 0) : min(col + half, w)] = (
            rgb
        )

    places = _object_places(world, state)
    big, small = max(cell_pixels // 4, 1), max(cell_pixels // 8, 1)
    for k, x, z in places:  # receptacles first, so that what lies on them stays visible
        if not world.pickupable[k]:
            square(*centre(x, z), big, RECEPTACLE_RGB)
    for k, x, z in places:
        if world.pickupable[k]:
            square(*centre(x, z), small, PICKUPABLE_RGB)
    triangle = _triangles(cell_pixels)
    for a, agent in enumerate(state.agents):
        i, j, heading = world.decode(agent.pose)
        top = canvas.row(j) * cell_pixels
        left = (i - canvas.i0) * cell_pixels
        block = image[top : top + cell_pixels, left : left + cell_pixels]
        block[triangle[heading // 90]] = AGENT_RGB[a % len(AGENT_RGB)]
        if agent.held >= 0:
            mid = cell_pixels // 2
            square(top + mid, left + mid, small, PICKUPABLE_RGB)
    return image


def _triangles(cell_pixels: int) -> list[np.ndarray]:
    """Per heading index, the (cell_pixels, cell_pixels) mask of a triangle pointing along
    that heading (heading 0, +z, points up the picture; 90, +x, to the right)."""
    c = (np.arange(cell_pixels) + 0.5) / cell_pixels * 2 - 1  # -1 .. 1 across the cell
    r = np.broadcast_to(c[:, None], (cell_pixels, cell_pixels))  # -1 top row .. 1 bottom
    q = r.T  # -1 left column .. 1 right
    masks = []
    for forward, lateral in ((-r, q), (q, r), (r, q), (-q, r)):
        inside = (forward >= -0.85) & (forward <= 0.85)
        masks.append(inside & (np.abs(lateral) <= 0.5 * (0.85 - forward) + 0.1))
    return masks


def text_grid(world: World, state: WorldState, max_steps: int | None = None) -> str:
    """The map of ``state`` as text, one character per cell, then one line per agent.

    ``#`` wall or outside, ``=`` not navigable (furniture), ``.`` navigable, ``o`` a cell
    holding an object, ``0``-``9`` the agent of that index (the agent lines give its pose,
    heading and what it holds)."""
    canvas = _Canvas(world)
    chars = np.array([WALL_CHAR, FURNITURE_CHAR, FLOOR_CHAR])[canvas.kind]
    for _k, x, z in _object_places(world, state):
        i, j = int(round(x / GRID_SIZE_M)), int(round(z / GRID_SIZE_M))
        row, col = canvas.row(j), i - canvas.i0
        if 0 <= row < canvas.height and 0 <= col < canvas.width:
            chars[row, col] = OBJECT_CHAR
    lines_below = []
    for a, agent in enumerate(state.agents):
        i, j, heading = world.decode(agent.pose)
        chars[canvas.row(j), i - canvas.i0] = str(a % 10)
        held = "nothing" if agent.held < 0 else world.object_ids[agent.held]
        status = ", stopped" if agent.stopped else ""
        lines_below.append(
            f"{a % 10} agent_{a} at (i={i}, j={j}) facing {HEADING_WORDS[heading]}, "
            f"holding {held}{status}"
        )
    step = f"step {state.step}" + ("" if max_steps is None else f" of {max_steps}")
    rows = ["".join(r) for r in chars]
    return "\n".join([step, *rows, *lines_below]) + "\n"
