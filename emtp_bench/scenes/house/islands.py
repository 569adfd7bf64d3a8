"""Single-room scenes whose navigable cells fall apart are joined into one component."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from emtp_bench.scenes.house.canvas import CROSS, Canvas, bfs_link
from emtp_bench.scenes.house.rules import HouseError
from emtp_bench.scenes.model import Scene


def link_islands(scene: Scene) -> Scene:
    """The scene with its navigable cells made connected (4-neighbour).

    While there are several components, the largest of those other than the biggest (ties:
    the first in (i, j) order) is joined to any other component by the shortest run of
    non-navigable footprint cells holding no instance; failing that, of any footprint cells;
    failing that, of any cells (those outside the footprint join it, in the island's room).
    The run's cells become navigable. Objects and their poses are unchanged: call
    :func:`~emtp_bench.scenes.geometry.with_interaction_poses` afterwards if needed.
    """
    if scene.n_cells == 0 or scene.nav_grid.is_connected():
        return scene
    cells = np.asarray(scene.cells, dtype=np.int64)
    foot = np.asarray(scene.footprint, dtype=np.int64)
    every = np.vstack([cells, foot])
    canvas = Canvas.empty(every.min(axis=0) - 2, every.max(axis=0) + 2)
    canvas.owner[canvas.local(foot)] = scene.footprint_room
    canvas.owner[canvas.local(cells)] = scene.cell_room
    canvas.nav[canvas.local(cells)] = True
    inst = np.array([o.cell for o in scene.objects], dtype=np.int64).reshape(-1, 2)
    inside = np.all((inst - canvas.lo >= 0) & (inst - canvas.lo < canvas.owner.shape), axis=1)
    canvas.inst[canvas.local(inst[inside])] = True
    while True:
        labels, count = ndimage.label(canvas.nav, structure=CROSS)
        if count <= 1:
            break
        sizes = np.bincount(labels.ravel())[1:]
        biggest = int(np.argmax(sizes)) + 1
        rest = [k + 1 for k in np.argsort(-sizes, kind="stable") if k + 1 != biggest]
        island = labels == rest[0]
        others = canvas.nav & ~island
        footprint = canvas.owner >= 0
        run = None
        for allowed in (footprint & ~canvas.inst, footprint, np.ones_like(footprint)):
            run = bfs_link(allowed & ~canvas.nav, island, others)
            if run is not None:
                break
        if run is None:
            raise HouseError(f"scene {scene.scene_id}: cannot connect its navigable cells")
        room = int(canvas.owner[tuple(np.argwhere(island)[0])])
        for cell in run:
            if canvas.owner[cell] < 0:
                canvas.owner[cell] = room
            canvas.nav[cell] = True
    nav_cells = canvas.cells_of(canvas.nav)
    foot_cells = canvas.cells_of(canvas.owner >= 0)
    return scene.replace(
        cells=nav_cells,
        cell_room=canvas.owner[canvas.local(nav_cells)],
        footprint=foot_cells,
        footprint_room=canvas.owner[canvas.local(foot_cells)],
    )
