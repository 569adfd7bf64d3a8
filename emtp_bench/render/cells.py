"""The cell layer of a picture: one colour per room, furniture darker, walls dark."""

from __future__ import annotations

import numpy as np

from emtp_bench.render.style import WALL_COLOUR, room_colour
from emtp_bench.scenes.model import GRID, Scene

RGB = tuple[float, ...]


def room_colours(scene: Scene) -> dict[int, tuple[RGB, RGB]]:
    """Room id -> (navigable, furniture) RGB colours used for that room in pictures."""
    ids = sorted({r.room for r in scene.rooms} | {int(r) for r in scene.footprint_room})
    ids += sorted({int(r) for r in scene.cell_room} - set(ids))
    return {room: room_colour(position) for position, room in enumerate(ids)}


def room_label(scene: Scene, room: int) -> str:
    """'room 1: living room (living_room)', or 'room 1' for a room the scene does not list."""
    for r in scene.rooms:
        if r.room == room:
            name = r.kind if r.name == r.kind else f"{r.name} ({r.kind})"
            return f"room {room}: {name}"
    return f"room {room}"


def raster(scene: Scene, bounds: tuple[float, ...]) -> tuple[np.ndarray, tuple[float, ...]]:
    """An RGB image of the cells inside ``bounds`` (x0, x1, z0, z1 in metres), one pixel per
    cell, and its extent in metres."""
    x0, x1, z0, z1 = bounds
    i0, i1 = int(np.floor(x0 / GRID)), int(np.ceil(x1 / GRID))
    j0, j1 = int(np.floor(z0 / GRID)), int(np.ceil(z1 / GRID))
    image = np.empty((j1 - j0 + 1, i1 - i0 + 1, 3))
    image[:] = np.array([int(WALL_COLOUR[k : k + 2], 16) / 255 for k in (1, 3, 5)])
    colours = room_colours(scene)
    for room, (_nav, furniture) in colours.items():
        under = scene.footprint[scene.footprint_room == room]
        image[under[:, 1] - j0, under[:, 0] - i0] = furniture
    for room, (nav, _furniture) in colours.items():
        free = scene.cells[scene.cell_room == room]
        image[free[:, 1] - j0, free[:, 0] - i0] = nav
    extent = ((i0 - 0.5) * GRID, (i1 + 0.5) * GRID, (j0 - 0.5) * GRID, (j1 + 0.5) * GRID)
    return image, extent
