"""Interaction poses and visibility on hand-made grids."""

from __future__ import annotations

import geometry_reference as reference
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scene_builders import cells_scene, pickupable, rect
from tiny_build import tiny_build

from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.scenes.geometry import (
    SightGrid,
    clear_lines,
    in_view,
    interaction_poses,
    visibility_matrix,
    with_interaction_poses,
)
from emtp_bench.scenes.model import ObjectInstance, Pose
from emtp_bench.scenes.store import read_scenes
from emtp_bench.scenes.thor import import_floor_plans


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


# -- exact sight lines (docs/scenes.md, "Geometry") -------------------------------------------


def _line(footprint: np.ndarray, start_cell: tuple[int, int], target_xz: tuple[float, float]):
    """(the package's verdict, the reference's verdict) for one sight line."""
    start = np.array([start_cell], dtype=np.float64) * 0.25
    package = bool(clear_lines(SightGrid(footprint), start, np.array(target_xz))[0])
    walls = reference.Walls(cells_scene(footprint, footprint))
    target = (reference.microns(target_xz[0]), reference.microns(target_xz[1]))
    return package, reference.sight_clear(walls, start_cell, target)


def _without(cells: np.ndarray, *holes: tuple[int, int]) -> np.ndarray:
    return np.array([c for c in cells.tolist() if tuple(c) not in holes], dtype=np.int32)


def test_a_line_clipping_a_wall_corner_by_millimetres_is_blocked():
    # a wall cell (2, 1) spans x 0.375-0.625 m, z 0.125-0.375 m; the line from cell (0, 0) to
    # (1.25, 0.24) passes 5 mm below its corner (0.625, 0.125), the line to (1.25, 0.26)
    # 5 mm above it, through the cell's interior for the last 2.4 cm of its width
    footprint = _without(rect(0, 6, 0, 3), (2, 1))
    assert _line(footprint, (0, 0), (1.25, 0.24)) == (True, True)
    assert _line(footprint, (0, 0), (1.25, 0.26)) == (False, False)


def test_a_line_through_a_corner_is_blocked_only_between_two_wall_cells():
    # the line from cell (0, 0) to (0.75, 0.75) m runs through the corner (0.125, 0.125)
    # and (0.375, 0.375); cells (1, 0) and (0, 1) are the cells beside the first corner
    room = rect(0, 5, 0, 5)
    assert _line(room, (0, 0), (0.75, 0.75)) == (True, True)
    assert _line(_without(room, (1, 0)), (0, 0), (0.75, 0.75)) == (True, True)
    assert _line(_without(room, (1, 0), (0, 1)), (0, 0), (0.75, 0.75)) == (False, False)
    # the same corner pair beside the line's end (0.2 m short of the target) does not count
    closed_far = _without(room, (2, 1), (1, 2))  # beside the corner (0.375, 0.375)
    assert _line(closed_far, (0, 0), (0.75, 0.75)) == (False, False)  # 0.53 m of line left
    assert _line(closed_far, (0, 0), (0.5, 0.5)) == (True, True)  # the line ends at 0.42 m


def test_a_line_ends_0_2_m_before_the_instance_and_a_cell_touched_at_its_end_is_not_crossed():
    # a wall at cell (2, 0), x from 0.375 m: a target at x = 0.575 ends the line exactly on
    # the wall's edge (touching it), one micrometre further crosses into it
    footprint = _without(rect(0, 6, 0, 0), (2, 0))
    assert _line(footprint, (0, 0), (0.575, 0.0)) == (True, True)
    assert _line(footprint, (0, 0), (0.575001, 0.0)) == (False, False)
    # an instance standing in a wall cell, 0.1 m inside it, is not hidden by that cell
    assert _line(footprint, (0, 0), (0.6, 0.0)) == (False, False)  # 0.025 m inside the wall
    inside = _without(rect(0, 6, 0, 0), (3, 0))  # the wall from x = 0.625
    assert _line(inside, (0, 0), (0.725, 0.0)) == (True, True)


def test_every_heading_is_a_pose_on_the_instance_own_cell():
    cells = rect(0, 6, 0, 6)
    holder = ObjectInstance(
        "TowelHolder|+00.85|+01.20|+00.62", "TowelHolder", 0.85, 1.2, 0.62, False, True,
        False, None, 0,
    )  # fmt: skip
    scene = with_interaction_poses(cells_scene(cells, cells, [holder]))
    poses = scene.get(holder.object_id).poses
    assert holder.cell == (3, 2)
    assert {p.heading for p in poses if (p.i, p.j) == (3, 2)} == {0, 90, 180, 270}
    # from a neighbouring cell only the headings whose field of view holds it
    assert {p.heading for p in poses if (p.i, p.j) == (2, 2)} == {90}
    vis = visibility_matrix(scene)
    assert all(vis[scene.nav_grid.state(3, 2, h), 0] for h in (0, 90, 180, 270))


def test_field_of_view_boundary_is_exact_in_micrometres():
    starts = np.array([[0.25, 0.5]])
    # (0.1, 0.1) m away: exactly 45 degrees, in both views; a micrometre off, in one
    assert in_view(starts, np.array([0.35, 0.6])).tolist() == [[True, True, False, False]]
    assert in_view(starts, np.array([0.350001, 0.6])).tolist() == [[False, True, False, False]]


@st.composite
def _grid_and_line(draw):
    holes = draw(st.sets(st.tuples(st.integers(0, 9), st.integers(0, 9)), max_size=40))
    cells = [c for c in rect(0, 9, 0, 9).tolist() if tuple(c) not in holes]
    start = draw(st.sampled_from(cells)) if cells else [0, 0]
    # targets on a 1/40 m lattice (corners and boundaries are hit often) or anywhere
    lattice = st.integers(-10, 400).map(lambda v: v * 0.025)
    free = st.floats(-0.25, 10 * 0.25, allow_nan=False).map(lambda v: round(v, 6))
    tx = draw(st.one_of(lattice, free))
    tz = draw(st.one_of(lattice, free))
    return np.array(cells, dtype=np.int32).reshape(-1, 2), tuple(start), (tx, tz)


@settings(max_examples=400, deadline=None, derandomize=True)
@given(_grid_and_line())
def test_traversal_agrees_with_clipping_every_wall_cell(case):
    footprint, start, target = case
    if not len(footprint):
        return
    package, ref = _line(footprint, start, target)
    assert package == ref


def _recomputed(scenes) -> tuple[int, list[str]]:
    """(instances checked, those whose stored poses differ from the reference's)."""
    n, differ = 0, []
    for scene in scenes:
        walls = reference.Walls(scene)
        for obj in scene.objects:
            n += 1
            if set(obj.poses) != reference.reference_poses(scene, obj, walls):
                differ.append(f"{scene.scene_id} {obj.object_id}")
    return n, differ


@pytest.mark.alfred
def test_every_pose_of_the_120_floor_plans_is_recomputed_independently(alfred_root):
    scenes, _coverage = import_floor_plans(alfred_root, BadInputPolicy("error"))
    assert len(scenes) == 120
    n, differ = _recomputed(scenes)
    assert n == 5163
    assert differ == []


def test_every_pose_of_a_built_split_is_recomputed_independently(tmp_path_factory):
    root, _report = tiny_build(tmp_path_factory)
    scenes = read_scenes(root / "scenes.parquet")
    assert {s.source for s in scenes} >= {"procedural", "house"}
    n, differ = _recomputed(scenes)
    assert n > 100
    assert differ == []
