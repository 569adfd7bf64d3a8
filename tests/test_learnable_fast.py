"""The compiled semantic-map machinery equals its plain definition.

:mod:`emtp_bench.learnable.sight` against :func:`emtp_bench.scenes.geometry.pair_visibility`
on random footprints, and :class:`~emtp_bench.learnable.semantic_map.AgentMaps` against
:class:`~emtp_bench.learnable.reference.ReferenceAgentMaps` along the tiny build's expert
demonstrations and random walks.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tiny_build import SPLITS, tiny_build

import emtp_bench
from emtp_bench.learnable import sight
from emtp_bench.learnable.reference import ReferenceAgentMaps, reference_sight_table
from emtp_bench.learnable.semantic_map import AgentMaps, sight_table
from emtp_bench.scenes.geometry import pair_visibility, visibility_matrix
from emtp_bench.scenes.sight import SightGrid
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.actions import Action, parse_action
from emtp_bench.sim.transition import transition


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


@st.composite
def sight_cases(draw):
    width = draw(st.integers(1, 12))
    height = draw(st.integers(1, 12))
    mask = draw(st.lists(st.booleans(), min_size=width * height, max_size=width * height))
    footprint = np.array(
        [(k % width, k // width) for k, on in enumerate(mask) if on] or [(0, 0)], dtype=np.int64
    )
    cells = footprint[draw(st.lists(st.integers(0, len(footprint) - 1), min_size=1, max_size=12))]
    lattice = st.integers(-8, 4 * 13).map(lambda v: v * 0.0625)  # corners, centres, edges
    free = st.floats(-0.5, 3.5, allow_nan=False).map(lambda v: round(v, 6))
    point = st.tuples(st.one_of(lattice, free), st.one_of(lattice, free))
    targets = np.array(draw(st.lists(point, min_size=1, max_size=12)), dtype=np.float64)
    distance = draw(st.sampled_from([0.5, 1.5, 4.0]))
    return footprint, cells, targets, distance


@settings(max_examples=300, deadline=None)
@given(sight_cases())
def test_compiled_pairs_equal_pair_visibility(case):
    footprint, cells, targets, distance = case
    grid = SightGrid(footprint)
    expected = pair_visibility(cells, grid, targets, distance)
    assert np.array_equal(sight.pair_visibility(cells, grid, targets, distance), expected)


def test_compiled_pairs_equal_pair_visibility_on_every_scene_of_the_tiny_build(dataset):
    for split in SPLITS:
        data = SplitData(dataset / split)
        for info in {e.scene_id: e for e in data.episodes.values()}.values():
            world = data.world_of(info)
            footprint = np.asarray(world.scene.footprint).reshape(-1, 2)
            cells = world.scene.nav_grid.cells
            grid = SightGrid(footprint)
            expected = pair_visibility(cells, grid, footprint * 0.25, 4.0)
            assert np.array_equal(
                sight.pair_visibility(cells, grid, footprint * 0.25, 4.0), expected
            )
            assert np.array_equal(
                sight.visibility_matrix(world.scene, 4.0), visibility_matrix(world.scene)
            )
            fast, ref = sight_table(world.scene), reference_sight_table(world.scene)
            for s in range(world.n_states):
                assert fast.seen(s).tolist() == ref.seen[s].tolist()
                walls = fast.seen_with_walls(s)
                assert sorted(walls.tolist()) == ref.seen_with_walls[s].tolist()


def _compare(ref: ReferenceAgentMaps, fast: AgentMaps, state, n_agents: int) -> None:
    for a in range(n_agents):
        window = ref.window(state, a)
        assert np.array_equal(fast.window(state, a), window)
        assert np.array_equal(fast.window_bits(state, a), np.packbits(window.ravel()))
        assert fast.known_objects(a).tolist() == sorted(ref.known[a])


def test_maps_equal_the_reference_along_every_demonstration(dataset):
    for split in ("train", "valid_unseen"):
        data = SplitData(dataset / split)
        demos = emtp_bench.load(dataset, split, "demonstrations")
        for row in demos.itertuples():
            info = data.episodes[row.episode_id]
            world = data.world_of(info)
            state = world.initial_state(info.starts)
            ref, fast = ReferenceAgentMaps(world, info.n_agents), AgentMaps(world, info.n_agents)
            ref.update(state)
            pending = [state]
            for t, joint in enumerate(row.actions):
                parsed = [None if a is None else parse_action(a, world.object_index) for a in joint]
                state, _ = transition(world, state, parsed)
                ref.update(state)
                pending.append(state)
                if t % 2:  # merged in batches of two steps
                    fast.update_many(pending)
                    pending = []
                    _compare(ref, fast, state, info.n_agents)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(0, 10))
def test_maps_equal_the_reference_along_random_walks(dataset, seed, which):
    data = SplitData(dataset / "train")
    episode_id = sorted(data.episodes)[which % len(data.episodes)]
    info = data.episodes[episode_id]
    world = data.world_of(info)
    rng = np.random.default_rng(seed)
    state = world.initial_state(info.starts)
    ref, fast = ReferenceAgentMaps(world, info.n_agents), AgentMaps(world, info.n_agents)
    ref.update(state)
    fast.update(state)
    for _ in range(30):
        joint = [None if a.stopped else Action(int(rng.integers(0, 3))) for a in state.agents]
        state, _ = transition(world, state, joint)
        ref.update(state)
        fast.update(state)
    _compare(ref, fast, state, info.n_agents)
