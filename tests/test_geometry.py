"""Interaction poses and visibility on hand-made grids."""

from __future__ import annotations

import numpy as np
from scene_builders import cells_scene, pickupable, rect

from emtp_bench.scenes.geometry import (
    SightGrid,
    clear_lines,
    in_view,
    interaction_poses,
    visibility_matrix,
    with_interaction_poses,
)
from emtp_bench.scenes.model import ObjectInstance, Pose


def test_field_of_view_is_90_degrees_with_boundary_included():
    starts = np.array([[0.0, 0.0]])
    # target straight ahead along +z: heading 0 only
    assert in_view(starts, np.array([0.0, 1.0])).tolist() == [[True, False, False, False]]
    # exactly 45 degrees between +z and +x: both headings 0 and 90
    assert in_view(starts, np.array([1.0, 1.0])).tolist() == [[True, True, False, False]]
    # slightly past 45 degrees from +z: only heading 90
    assert in_view(starts, np.array([1.0, 0.9])).tolist() == [[False, True, False, False]]
    assert in_view(starts, np.array([-1.0, 0.0])).tolist() == [[False, False, False, True]]


def test_interaction_distance_is_1_5_metres():
    cells = rect(0, 0, 0, 12)  # a corridor along +z, cell j at z = 0.25 j
    sight = SightGrid(cells)
    target = pickupable("Apple", 0.0, 3.0)
    poses = interaction_poses(cells, sight, target)
    # cells at z >= 1.5 see it facing +z (distance <= 1.5); the cell under the object sees
    # it whatever the heading
    facing_north = sorted(p.j for p in poses if p.heading == 0)
    facing_south = sorted(p.j for p in poses if p.heading == 180)
    assert facing_north == [6, 7, 8, 9, 10, 11, 12]
    assert facing_south == [12]
    assert Pose(0, 12, 180) in poses and Pose(0, 5, 0) not in poses


def test_walls_block_sight_and_furniture_does_not():
    # two rooms side by side separated by a wall column at i = 4 (outside the footprint)
    left, right = rect(0, 3, 0, 3), rect(5, 8, 0, 3)
    cells = np.vstack([left, right])
    sight = SightGrid(cells)
    start = np.array([[0.5, 0.5]])
    assert not clear_lines(sight, start, np.array([1.75, 0.5]))[0]
    assert clear_lines(sight, start, np.array([0.75, 0.5]))[0]
    # furniture: a footprint cell that is not navigable still lets sight pass
    footprint = rect(0, 8, 0, 3)
    assert clear_lines(SightGrid(footprint), start, np.array([1.75, 0.5]))[0]


def test_unreachable_instances_are_reported():
    cells = rect(0, 3, 0, 3)
    footprint = rect(0, 20, 0, 3)
    scene = cells_scene(
        cells,
        footprint,
        [pickupable("Apple", 0.5, 0.5), pickupable("Book", 4.0, 0.5)],
    )
    scene = with_interaction_poses(scene)
    assert scene.unreachable == ("Book|+04.00|+00.90|+00.50",)
    assert scene.get("Apple|+00.50|+00.90|+00.50").poses


def test_recorded_poses_are_always_included_when_navigable():
    cells = rect(0, 3, 0, 3)
    far = ObjectInstance(
        "Fridge|+04.00|+00.90|+00.50",
        "Fridge",
        4.0,
        0.9,
        0.5,
        False,
        True,
        True,
        None,
        0,
        recorded_poses=(Pose(3, 2, 90), Pose(30, 30, 0)),
    )
    scene = with_interaction_poses(cells_scene(cells, rect(0, 20, 0, 3), [far]))
    fridge = scene.get(far.object_id)
    assert fridge.poses == (Pose(3, 2, 90),)
    assert fridge.recorded_poses == (Pose(3, 2, 90),)
    assert scene.unreachable == ()


def test_visibility_matrix_uses_4_metres_and_walls():
    cells = rect(0, 0, 0, 24)
    target = pickupable("Apple", 0.0, 6.0)
    scene = cells_scene(cells, cells, [target])
    vis = visibility_matrix(scene)
    states_facing_north = [scene.nav_grid.state(0, j, 0) for j in range(25)]
    seen = [j for j, s in enumerate(states_facing_north) if vis[s, 0]]
    assert seen == list(range(8, 25))  # z >= 2.0 m (4 m away) up to the object's own cell
    # and from z = 6.25 facing south
    assert vis[scene.nav_grid.state(0, 24, 180), 0]
    assert not vis[scene.nav_grid.state(0, 7, 0), 0]
    assert not vis[scene.nav_grid.state(0, 20, 180), 0]
