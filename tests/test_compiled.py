"""The compiled hot loops equal the pure-Python definitions they speed up.

Distance fields (:func:`emtp_bench.nav.paths._reverse_bfs` against
``_reverse_bfs_reference``), staged fields (:func:`emtp_bench.nav.staged.staged_field`
against ``staged_field_reference``, :func:`~emtp_bench.nav.staged.stage_before` against
``stage_before_reference``) and the layered space-time search
(:func:`emtp_bench.episodes.spacetime._search_compiled`, which unpacks the per-cell packed
layers of the kernel, against ``_search_reference``) are
compared on random grids and, for the fields, on every object of the 120 floor plans.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_scenes import make_scene

from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.episodes.chains import Stage
from emtp_bench.episodes.paths import ExpertError
from emtp_bench.episodes.spacetime import (
    Reservations,
    _pack,
    _reconstruct,
    _reconstruct_compiled,
    _search_compiled,
    _search_reference,
    _unpack,
    plan_agent,
    plan_agent_reference,
)
from emtp_bench.nav.grid import NavGrid
from emtp_bench.nav.paths import (
    UNREACHABLE,
    _blocked_mask,
    _reverse_bfs,
    _reverse_bfs_reference,
    _search_table,
)
from emtp_bench.nav.staged import (
    stage_before,
    stage_before_reference,
    staged_field,
    staged_field_reference,
)
from emtp_bench.sim.actions import PICKUP
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.world import World


@st.composite
def grids(draw, max_side: int = 9):
    width = draw(st.integers(1, max_side))
    height = draw(st.integers(1, max_side))
    mask = draw(st.lists(st.booleans(), min_size=width * height, max_size=width * height))
    cells = [(k % width, k // width) for k, on in enumerate(mask) if on] or [(0, 0)]
    return cells


@st.composite
def field_cases(draw):
    cells = draw(grids())
    n_states = 4 * len(cells)
    goal_sets = draw(
        st.lists(st.lists(st.integers(0, n_states - 1), max_size=6), min_size=1, max_size=4)
    )
    blocked = draw(st.lists(st.integers(0, len(cells) - 1), max_size=3))
    sources = draw(st.dictionaries(st.integers(0, n_states - 1), st.integers(0, 40), max_size=6))
    return cells, goal_sets, blocked, sources


def _compare_fields(grid: NavGrid, goal_sets, blocked, sources) -> None:
    mask = _blocked_mask(grid, np.array(blocked, dtype=np.int64))
    table = _search_table(grid, mask)
    goals = [np.unique(np.array(g, dtype=np.int64)) for g in goal_sets]
    compiled = _reverse_bfs(table, grid.n_states, goals)
    reference = _reverse_bfs_reference(table, grid.n_states, goals)
    assert compiled.dtype == reference.dtype == np.int32
    assert np.array_equal(compiled, reference)
    initial = np.full(grid.n_states, UNREACHABLE, dtype=np.int64)
    for s, cost in sources.items():
        initial[s] = cost
    staged = staged_field(grid, initial, mask)
    staged_ref = staged_field_reference(grid, initial, mask)
    assert staged.dtype == staged_ref.dtype == np.int32
    assert np.array_equal(staged, staged_ref)


@settings(max_examples=200, deadline=None)
@given(field_cases())
def test_compiled_fields_equal_the_reference_on_random_grids(case):
    cells, goal_sets, blocked, sources = case
    _compare_fields(NavGrid(np.array(cells)), goal_sets, blocked, sources)


@st.composite
def stage_cases(draw):
    cells = draw(grids())
    n_states = 4 * len(cells)
    goals = draw(st.lists(st.integers(0, n_states - 1), max_size=8, unique=True))
    costs = st.one_of(st.integers(0, 60), st.just(int(UNREACHABLE)))
    after = draw(st.lists(costs, min_size=n_states, max_size=n_states))
    return cells, sorted(goals), after


@settings(max_examples=200, deadline=None)
@given(stage_cases())
def test_stage_before_equals_the_reference_on_random_grids(case):
    cells, goals, after = case
    grid = NavGrid(np.array(cells))
    goal_states = np.array(goals, dtype=np.int64)
    for dtype in (np.int32, np.int64):
        tail = np.array(after, dtype=dtype)
        field, initial = stage_before(grid, goal_states, tail)
        field_ref, initial_ref = stage_before_reference(grid, goal_states, tail)
        assert field.dtype == field_ref.dtype == np.int32
        assert initial.dtype == initial_ref.dtype == np.int64
        assert np.array_equal(field, field_ref)
        assert np.array_equal(initial, initial_ref)


@pytest.mark.alfred
def test_compiled_fields_equal_the_reference_on_the_120_floor_plans(alfred_root):
    from emtp_bench.scenes.thor import import_floor_plans

    scenes, _coverage = import_floor_plans(alfred_root, BadInputPolicy("error"))
    assert len(scenes) == 120
    rng = np.random.default_rng(0)
    compared = 0
    for scene in scenes:
        grid = scene.nav_grid
        goal_sets = []
        for obj in scene.objects:
            states = [grid.state(p.i, p.j, p.heading) for p in obj.poses]
            goal_sets.append(states)
        sources = {
            int(s): int(c)
            for s, c in zip(rng.integers(0, grid.n_states, 8), rng.integers(0, 60, 8), strict=True)
        }
        blocked = rng.integers(0, grid.n_cells, 3).tolist()
        _compare_fields(grid, goal_sets, [], sources)
        _compare_fields(grid, goal_sets, blocked, sources)
        compared += len(goal_sets)
    assert compared > 3000


RULES = Rules(frozenset())


@st.composite
def search_cases(draw):
    cells = draw(grids(max_side=8))
    n_cells = len(cells)
    n_states = 4 * n_cells
    tracks = draw(
        st.lists(st.lists(st.integers(0, n_cells - 1), min_size=1, max_size=25), max_size=3)
    )
    goals = draw(
        st.lists(
            st.lists(st.integers(0, n_states - 1), min_size=1, max_size=4),
            min_size=1,
            max_size=3,
        )
    )
    start = draw(st.integers(0, n_states - 1))
    horizon = draw(st.integers(0, 40))
    return cells, tracks, goals, start, horizon


def _search_setup(case) -> tuple[World, Reservations, np.ndarray]:
    """The world, the reservations masked to the horizon and the goal masks of a case."""
    cells, tracks, goals, _start, horizon = case
    world = World(make_scene("search", cells), RULES)
    reserved = Reservations(world.grid.n_cells)
    for track in tracks:
        reserved.add(track)
    goal_masks = np.zeros((len(goals), world.n_states), dtype=bool)
    for k, states in enumerate(goals):
        goal_masks[k, states] = True
    reserved.mask(horizon + 1)
    return world, reserved, goal_masks


@settings(max_examples=200, deadline=None)
@given(search_cases())
def test_compiled_space_time_search_equals_the_reference(case):
    _cells, _tracks, goals, start, horizon = case
    world, reserved, goal_masks = _search_setup(case)
    reference = _search_reference(world, start, goal_masks, reserved, horizon)
    compiled = _search_compiled(world, start, goal_masks, reserved, horizon)
    assert (reference is None) == (compiled is None)
    if reference is not None:
        assert np.array_equal(np.array(reference), compiled)


@settings(max_examples=200, deadline=None)
@given(search_cases())
def test_last_held_agrees_with_the_free_table(case):
    """A cell is free from ``t`` on exactly when its last held time is before ``t``."""
    _cells, _tracks, _goals, _start, horizon = case
    _world, reserved, _goal_masks = _search_setup(case)
    last = reserved.last_held()
    for t in range(horizon + 2):
        assert np.array_equal(reserved.free_forever_from(t), last < t)


@settings(max_examples=200, deadline=None)
@given(search_cases())
def test_packed_layers_round_trip(case):
    _cells, _tracks, goals, start, horizon = case
    world, reserved, goal_masks = _search_setup(case)
    layers = _search_reference(world, start, goal_masks, reserved, horizon)
    if layers is not None:
        assert np.array_equal(_unpack(_pack(np.array(layers))), np.array(layers))


@settings(max_examples=200, deadline=None)
@given(search_cases())
def test_compiled_walk_back_equals_the_reference(case):
    """The compiled reconstruction picks the same actions from the same layers."""
    _cells, _tracks, goals, start, horizon = case
    world, reserved, goal_masks = _search_setup(case)
    world.poses = tuple(frozenset(states) for states in goals)
    stages = [Stage(PICKUP, ("Thing",), np.unique(s), (k,)) for k, s in enumerate(goals)]
    layers = _search_reference(world, start, goal_masks, reserved, horizon)
    if layers is None:
        return
    reference = _reconstruct(world, stages, layers, reserved, goal_masks)
    assert _reconstruct_compiled(world, stages, layers, reserved, goal_masks) == reference
    compiled_layers = _search_compiled(world, start, goal_masks, reserved, horizon)
    assert _reconstruct_compiled(world, stages, compiled_layers, reserved, goal_masks) == reference


@settings(max_examples=60, deadline=None)
@given(search_cases())
def test_compiled_plans_equal_the_reference(case):
    """Whole plans, with each stage's goal the poses of one instance (as the expert's)."""
    cells, tracks, goals, start, horizon = case
    scene = make_scene("search", cells)
    world = World(scene, RULES)
    poses = {}
    stages = []
    for k, states in enumerate(goals):
        poses[k] = frozenset(states)
        stages.append(Stage(PICKUP, ("Thing",), np.unique(states), (k,)))
    world.poses = tuple(poses[k] for k in range(len(goals)))
    plans = []
    for planner in (plan_agent, plan_agent_reference):
        reserved = Reservations(world.grid.n_cells)
        for track in tracks:
            reserved.add(track)
        try:
            plans.append(planner(world, start, stages, reserved, horizon))
        except ExpertError as err:
            plans.append(str(err))
    assert plans[0] == plans[1]


def _same_interaction_poses(scene) -> None:
    from emtp_bench.scenes.geometry import (
        with_interaction_poses,
        with_interaction_poses_reference,
    )

    fast, plain = with_interaction_poses(scene), with_interaction_poses_reference(scene)
    assert [(o.poses, o.recorded_poses) for o in fast.objects] == [
        (o.poses, o.recorded_poses) for o in plain.objects
    ]
    assert fast.unreachable == plain.unreachable


def test_interaction_poses_equal_the_reference_on_procedural_rooms_and_houses():
    from emtp_bench.kb.store import KnowledgeBase
    from emtp_bench.scenes.house import compose_houses
    from emtp_bench.scenes.procedural import generate_room

    kb = KnowledgeBase.bundled()
    kinds = ("kitchen", "living_room", "bedroom", "bathroom")
    rooms = [generate_room(kb, kinds[k % 4], 3, k // 4) for k in range(12)]
    for scene in [*rooms, *compose_houses(rooms, 2, 5)]:
        _same_interaction_poses(scene)


@pytest.mark.alfred
def test_interaction_poses_equal_the_reference_on_the_120_floor_plans(alfred_root):
    from emtp_bench.scenes.thor import import_floor_plans

    scenes, _coverage = import_floor_plans(alfred_root, BadInputPolicy("error"))
    for scene in scenes:
        _same_interaction_poses(scene)
