"""Geometry on the grid: fields of view, interaction poses and visibility.

Rules (docs/scenes.md, "Geometry"), with positions read to the micrometre so that every
comparison is exact integer arithmetic:

* an interaction pose of an instance is a (cell, heading) of a navigable cell whose centre
  lies at most ``INTERACTION_DISTANCE`` = 1.5 m from the instance horizontally
  (``dx^2 + dz^2 <= 1.5^2``), with the instance inside the 90-degree field of view centred
  on the heading, boundary included (heading 0: ``dz >= |dx|``; 90: ``dx >= |dz|``; 180:
  ``-dz >= |dx|``; 270: ``-dx >= |dz|``, with ``(dx, dz)`` from the cell centre to the
  instance), and a clear sight line (:mod:`emtp_bench.scenes.sight`);
* on the instance's own cell (the one whose centre is nearest it) every heading is a pose;
* recorded poses (AI2-THOR floor plans) on navigable cells are added;
* an agent observes the instances within ``OBSERVATION_DISTANCE`` = 4 m under the same
  field-of-view, own-cell and sight rules.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from emtp_bench.scenes import visibility
from emtp_bench.scenes.model import ObjectInstance, Pose, Scene
from emtp_bench.scenes.sight import (
    CELL_UM,
    MICRONS,
    SightGrid,
    clear_sight,
    own_cells,
    to_microns,
)

__all__ = [
    "FIELD_OF_VIEW",
    "HEADINGS",
    "INTERACTION_DISTANCE",
    "OBSERVATION_DISTANCE",
    "SightGrid",
    "clear_lines",
    "in_view",
    "interaction_poses",
    "pair_visibility",
    "poses_in_range",
    "visibility_matrix",
    "with_interaction_poses",
    "with_interaction_poses_reference",
]

INTERACTION_DISTANCE = 1.5  # metres (AI2-THOR visibilityDistance)
OBSERVATION_DISTANCE = 4.0  # metres
FIELD_OF_VIEW = 90.0  # degrees (the rule above is written for 90 degrees)
HEADINGS = (0, 90, 180, 270)
_CHUNK = 1_000_000  # (cell, target) pairs per batch


def _view(delta_um: np.ndarray) -> np.ndarray:
    """(n, 4) bool: the field-of-view rule for offsets (n, 2) in micrometres, cell to target."""
    dx, dz = delta_um[:, 0], delta_um[:, 1]
    return np.stack([dz >= np.abs(dx), dx >= np.abs(dz), -dz >= np.abs(dx), -dx >= np.abs(dz)], 1)


def in_view(starts_xz: np.ndarray, target_xz: np.ndarray) -> np.ndarray:
    """(n, 4) bool: the target (metres) lies in the field of view for each start and heading."""
    starts = to_microns(np.asarray(starts_xz).reshape(-1, 2))
    return _view(to_microns(target_xz)[None, :] - starts)


def clear_lines(sight: SightGrid, starts_xz: np.ndarray, target_xz: np.ndarray) -> np.ndarray:
    """True for each start (n, 2, metres: cell centres) whose sight line to ``target_xz``
    crosses no wall (:func:`~emtp_bench.scenes.sight.clear_sight`)."""
    starts_um = to_microns(np.asarray(starts_xz).reshape(-1, 2))
    cells = starts_um // CELL_UM
    if np.any(cells * CELL_UM != starts_um):
        raise ValueError("sight lines start at cell centres (multiples of 0.25 m)")
    target = np.repeat(to_microns(target_xz).reshape(1, 2), len(cells), axis=0)
    return clear_sight(sight, cells, target)


def pair_visibility(
    cells: np.ndarray, sight: SightGrid, targets_xz: np.ndarray, max_distance: float
) -> np.ndarray:
    """(n_cells, n_targets, 4) bool: the (cell, heading) pairs that see each target
    (metres) within ``max_distance`` m by the module's rules (own cell: every heading)."""
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    targets_xz = np.asarray(targets_xz, dtype=np.float64).reshape(-1, 2)
    out = np.zeros((len(cells), len(targets_xz), 4), dtype=bool)
    if len(cells) == 0 or len(targets_xz) == 0:
        return out
    targets = to_microns(targets_xz)
    own = own_cells(targets_xz)
    reach = round(max_distance * MICRONS)
    centres = cells * CELL_UM
    for lo in range(0, len(cells), max(1, _CHUNK // len(targets))):
        block = slice(lo, lo + max(1, _CHUNK // len(targets)))
        delta = targets[None, :, :] - centres[block, None, :]  # (cells, targets, 2) um
        ci, ti = np.nonzero(delta[..., 0] ** 2 + delta[..., 1] ** 2 <= reach**2)
        if not ci.size:
            continue
        at_home = np.all(cells[block][ci] == own[ti], axis=1)
        view = _view(delta[ci, ti]) | at_home[:, None]
        seen = view.any(axis=1)
        ci, ti, view = ci[seen], ti[seen], view[seen]
        clear = clear_sight(sight, cells[block][ci], targets[ti])
        out[ci + lo, ti] = view & clear[:, None]
    return out


def poses_in_range(
    cells: np.ndarray, sight: SightGrid, target_xz: np.ndarray, max_distance: float
) -> np.ndarray:
    """(n_cells, 4) bool: (cell, heading) pairs seeing the target within ``max_distance`` m."""
    return pair_visibility(cells, sight, np.asarray(target_xz).reshape(1, 2), max_distance)[:, 0]


def interaction_poses(scene_cells: np.ndarray, sight: SightGrid, obj: ObjectInstance) -> list[Pose]:
    """Interaction poses of ``obj`` by the geometric rule, sorted."""
    mask = poses_in_range(scene_cells, sight, np.array([obj.x, obj.z]), INTERACTION_DISTANCE)
    cell_idx, heading_idx = np.nonzero(mask)
    return [
        Pose(int(scene_cells[c, 0]), int(scene_cells[c, 1]), HEADINGS[h])
        for c, h in zip(cell_idx, heading_idx, strict=True)
    ]


def with_interaction_poses(scene: Scene) -> Scene:
    """The scene with every instance's poses set to geometric poses plus its recorded ones
    (those on navigable cells), and ``unreachable`` listing instances left without a pose.
    The (cell, heading, instance) pairs come from the compiled
    :func:`emtp_bench.scenes.visibility.pair_visibility`, equal to :func:`pair_visibility`."""
    return _with_poses(scene, visibility.pair_visibility)


def with_interaction_poses_reference(scene: Scene) -> Scene:
    """:func:`with_interaction_poses` with the numpy :func:`pair_visibility`."""
    return _with_poses(scene, pair_visibility)


def _with_poses(scene: Scene, seen) -> Scene:
    """:func:`with_interaction_poses` with ``seen`` as the pair visibility."""
    sight = SightGrid(scene.footprint)
    cells = scene.cells
    navigable = {(int(i), int(j)) for i, j in cells.tolist()}
    targets = np.array([[o.x, o.z] for o in scene.objects], dtype=np.float64).reshape(-1, 2)
    mask = seen(cells, sight, targets, INTERACTION_DISTANCE)
    pose_table = [[Pose(int(i), int(j), h) for h in HEADINGS] for i, j in cells.tolist()]
    objects = []
    unreachable = []
    for k, obj in enumerate(scene.objects):
        cell_idx, heading_idx = np.nonzero(mask[:, k, :])
        geometric = [
            pose_table[c][h] for c, h in zip(cell_idx.tolist(), heading_idx.tolist(), strict=True)
        ]
        recorded = tuple(sorted(p for p in obj.recorded_poses if (p.i, p.j) in navigable))
        # geometric poses come out in (i, j, heading) order already
        poses = tuple(sorted(set(geometric).union(recorded))) if recorded else tuple(geometric)
        if not poses:
            unreachable.append(obj.object_id)
        objects.append(dataclasses.replace(obj, poses=poses, recorded_poses=recorded))
    return scene.replace(objects=tuple(objects), unreachable=tuple(sorted(unreachable)))


def visibility_matrix(scene: Scene, max_distance: float = OBSERVATION_DISTANCE) -> np.ndarray:
    """(n_states, n_objects) bool: instance k is observed from state s (``cell * 4 + h``).

    Objects are in ``scene.objects`` order; states follow :class:`~emtp_bench.nav.NavGrid`.
    """
    sight = SightGrid(scene.footprint)
    cells = scene.nav_grid.cells
    targets = np.array([[o.x, o.z] for o in scene.objects], dtype=np.float64).reshape(-1, 2)
    mask = pair_visibility(cells, sight, targets, max_distance)  # (cells, objects, 4)
    return np.ascontiguousarray(mask.transpose(0, 2, 1).reshape(len(cells) * 4, len(targets)))
