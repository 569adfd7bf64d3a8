"""Properties of the transition under random joint actions (hypothesis).

On small random scenes and on a real AI2-THOR floor plan, random joint actions (navigation and
interactions on random objects, biased towards objects in reach) must never put two agents on
one cell, never move an agent off the navigable cells, never duplicate or lose an object, and
must always give the same states for the same actions. Navigation results are also checked
against a plain reference model of the collision rule written here in (i, j, heading) terms.
"""

from __future__ import annotations

import numpy as np
import pytest
import sim_scenes as sc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from emtp_bench.sim import World, transition
from emtp_bench.sim.actions import Action
from emtp_bench.sim.state import FLOOR, HELD, WorldState
from emtp_bench.sim.world import (
    _walk_to_anchor,
    anchor,
    displaced,
    displaced_objects,
    moved_anchors,
)

STEP = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}
# navigation codes weighted towards MoveAhead (collisions), Stop rarely
NAV_CODES = [0] * 12 + [1, 1, 2, 2, 3] + [4]
KINDS = ["nav"] * 5 + ["plausible"] * 3 + ["any"]
RECEPTACLES = [
    ("CounterTop", False),
    ("Microwave", False),
    ("Fridge", False),
    ("SinkBasin", False),
    ("GarbageCan", False),
    ("StoveBurner", False),
    ("Plate", True),  # pickupable receptacles
    ("Bowl", True),
]
PICKUPABLES = ["Apple", "Bread", "Mug", "Tomato", "Egg"]


@st.composite
def small_scenes(draw):
    width = draw(st.integers(2, 7))
    height = draw(st.integers(1, 4))
    footprint = sc.rect(0, width - 1, 0, height)  # row j = height is furniture
    floor = sc.rect(0, width - 1, 0, height - 1)
    holes = draw(st.sets(st.sampled_from(floor), max_size=len(floor) // 3))
    cells = [c for c in floor if c not in holes]
    if len(cells) < 2:
        cells = floor
    objects = []
    n_rec = draw(st.integers(1, 4))
    for n in range(n_rec):
        otype, pickupable = draw(st.sampled_from(RECEPTACLES))
        i = draw(st.integers(0, width - 1))
        j = draw(st.integers(0, height))
        objects.append(
            sc.obj(
                otype,
                0.25 * i + 0.01 * n,
                0.25 * j,
                y=0.5 + 0.1 * n,
                receptacle=True,
                pickupable=pickupable,
            )
        )
    for n in range(draw(st.integers(1, 4))):
        otype = draw(st.sampled_from(PICKUPABLES))
        parent = draw(st.none() | st.sampled_from(objects[:n_rec]))
        i = draw(st.integers(0, width - 1))
        j = draw(st.integers(0, height))
        x, z = (parent.x, parent.z) if parent is not None else (0.25 * i, 0.25 * j)
        objects.append(
            sc.obj(otype, x + 0.02 * (n + 1), z, y=1.0 + 0.1 * n, pickupable=True, parent=parent)
        )
    return sc.make_scene("random", cells, footprint, objects)


@st.composite
def starts_on(draw, scene, max_agents=3):
    cells = [tuple(int(v) for v in c) for c in scene.cells]
    n = draw(st.integers(1, min(max_agents, len(cells))))
    chosen = draw(st.lists(st.sampled_from(cells), min_size=n, max_size=n, unique=True))
    return [(i, j, draw(st.sampled_from([0, 90, 180, 270]))) for i, j in chosen]


def plausible(world, state, agent):
    """(code, target) interactions whose preconditions look met (without consulting masks)."""
    a = state.agents[agent]
    reach = [k for k in range(len(world.object_ids)) if a.pose in world.poses_now(state, k)]
    if a.held < 0:
        return [(5, k) for k in reach if world.pickupable[k] and state.held_by[k] < 0]
    return [(c, k) for k in reach if state.held_by[k] < 0 for c in (6, 7, 8, 9)]


def draw_joint(data, world, state):
    n_obj = len(world.object_ids)
    joint = []
    for idx, a in enumerate(state.agents):
        if a.stopped:
            joint.append(None)
            continue
        kind = data.draw(st.sampled_from(KINDS))
        if kind == "nav":
            joint.append(Action(data.draw(st.sampled_from(NAV_CODES))))
            continue
        options = plausible(world, state, idx) if kind == "plausible" else []
        if options:
            joint.append(Action(*data.draw(st.sampled_from(options))))
        else:
            code = data.draw(st.integers(5, 9))
            joint.append(Action(code, data.draw(st.integers(0, n_obj - 1))))
    return joint


def expected_moves(world, state, joint):
    """Reference collision rule: result of every MoveAhead, from plain cell arithmetic."""
    navigable = {tuple(int(v) for v in c) for c in world.scene.cells}
    decoded = [world.grid.decode(a.pose) for a in state.agents]
    start_cells = {(i, j) for i, j, _ in decoded}
    targets = {}
    for idx, (i, j, h) in enumerate(decoded):
        if joint[idx] is not None and joint[idx].code == 0:
            di, dj = STEP[h]
            targets[idx] = (i + di, j + dj)
    out = {}
    for idx, cell in targets.items():
        if cell not in navigable:
            out[idx] = ("not_navigable", decoded[idx])
        elif cell in start_cells:
            out[idx] = ("occupied", decoded[idx])
        elif sum(1 for c in targets.values() if c == cell) > 1:
            out[idx] = ("contested", decoded[idx])
        else:
            out[idx] = ("ok", (*cell, decoded[idx][2]))
    return out


def check_step(world, prev, state, joint, results):
    n_obj = len(world.object_ids)
    navigable = {tuple(int(v) for v in c) for c in world.scene.cells}
    assert state.step == prev.step + 1
    # the level-by-level set of moved objects equals the per-object definition
    assert displaced_objects(state) == tuple(k for k in range(n_obj) if displaced(state, k))
    assert [anchor(state, k) for k in range(n_obj)] == [
        _walk_to_anchor(state, k) for k in range(n_obj)
    ]
    assert list(moved_anchors(state)) == list(displaced_objects(state))
    # agents: on navigable cells, never two on one cell
    decoded = [world.grid.decode(a.pose) for a in state.agents]
    cells = [(i, j) for i, j, _ in decoded]
    assert len(set(cells)) == len(cells), cells
    assert all(c in navigable for c in cells)
    assert all(0 <= a.pose < world.n_states for a in state.agents)
    # navigation results agree with the reference collision rule
    for idx, (result, pose) in expected_moves(world, prev, joint).items():
        assert results[idx] == result, (idx, results, joint)
        assert decoded[idx] == pose
    for idx, (old, new) in enumerate(zip(prev.agents, state.agents, strict=True)):
        if old.stopped:
            assert joint[idx] is None and results[idx] is None and new == old
            continue
        assert results[idx] is not None
        if results[idx] != "ok":
            assert new == old, (idx, joint[idx], results[idx])
        code = joint[idx].code
        if code == 4:
            assert new == old._replace(stopped=True)
        else:
            assert not new.stopped
        if code in (1, 2):
            assert new.pose in (world.left[old.pose], world.right[old.pose])
            assert new.pose >> 2 == old.pose >> 2
        if code >= 5 or code == 3:
            assert new.pose == old.pose
    # objects: each either held by exactly one agent that points back, or lying somewhere
    holders = [a.held for a in state.agents if a.held >= 0]
    assert len(set(holders)) == len(holders)
    for idx, a in enumerate(state.agents):
        if a.held >= 0:
            assert state.held_by[a.held] == idx
    for k in range(n_obj):
        h = state.held_by[k]
        if h >= 0:
            assert state.parent[k] == HELD and state.agents[h].held == k
            assert world.pickupable[k]
        else:
            assert state.parent[k] == FLOOR or 0 <= state.parent[k] < n_obj
            assert state.parent[k] != k
            assert all(a.held != k for a in state.agents)
        if not world.pickupable[k]:
            assert state.parent[k] == world.initial_parent[k] and h == -1
        # the support chain ends on the floor or in a hand (no cycles)
        seen, j = set(), k
        while state.parent[j] >= 0:
            assert j not in seen
            seen.add(j)
            j = state.parent[j]
        # flags
        hot, cold, _clean = state.flag_step[k]
        assert hot < 0 or cold < 0
        for t, source in zip(state.flag_step[k], state.flag_source[k], strict=True):
            assert (t >= 0) == (source is not None)
            assert t <= state.step
    # successful interactions did what they say; failed ones by everybody change no object
    any_ok = False
    for idx, act in enumerate(joint):
        if act is None or act.code < 5 or results[idx] != "ok":
            continue
        any_ok = True
        old, new = prev.agents[idx], state.agents[idx]
        if act.code == 5:
            assert new.held == act.target and old.held == -1
        elif act.code == 6:
            assert new.held == -1
            if state.held_by[old.held] < 0:
                assert state.parent[old.held] == act.target
            else:  # picked up again by a later agent in the same step
                assert state.held_by[old.held] > idx
            assert state.put_step[old.held] == state.step
            assert world.rules.accepts(world.types[act.target], world.types[old.held])
        else:
            slot = act.code - 7
            assert new.held == old.held >= 0
            assert state.flag_step[old.held][slot] == state.step
            assert state.flag_source[old.held][slot] == world.types[act.target]
    if not any_ok:
        assert state._replace(step=0, agents=()) == prev._replace(step=0, agents=())


def run_and_check(data, world, starts, n_steps):
    state = world.initial_state(starts)
    states, joints = [state], []
    for _ in range(n_steps):
        if all(a.stopped for a in state.agents):
            break
        joint = draw_joint(data, world, state)
        nxt, info = transition(world, state, joint)
        check_step(world, state, nxt, joint, info.results)
        joints.append(joint)
        states.append(nxt)
        state = nxt
    return states, joints


def replay_states(world, starts, joints):
    state = world.initial_state(starts)
    states = [state]
    for joint in joints:
        state, _ = transition(world, state, joint)
        states.append(state)
    return states


@settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(data=st.data())
def test_random_actions_on_small_random_scenes(data):
    scene = data.draw(small_scenes())
    world = World(scene, sc.kb_rules())
    starts = data.draw(starts_on(scene))
    n_steps = data.draw(st.integers(1, 40))
    states, joints = run_and_check(data, world, starts, n_steps)
    # the same actions always give the same states, also on a freshly compiled world
    assert replay_states(world, starts, joints) == states
    assert replay_states(World(scene, sc.kb_rules()), starts, joints) == states


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(data=st.data())
def test_random_actions_on_the_hand_built_kitchen_with_crowding(data):
    world = KITCHEN_WORLD
    # three agents in the 3 x 2 block in front of the counter: many collisions and pickups
    block = [(i, j) for i in (4, 5, 6) for j in (3, 4)]
    chosen = data.draw(st.lists(st.sampled_from(block), min_size=3, max_size=3, unique=True))
    starts = [(i, j, data.draw(st.sampled_from([0, 90, 180, 270]))) for i, j in chosen]
    states, joints = run_and_check(data, world, starts, data.draw(st.integers(1, 40)))
    assert replay_states(world, starts, joints) == states


KITCHEN_WORLD = World(sc.kitchen(), sc.KITCHEN_RULES)


@pytest.fixture(scope="module")
def floor_world(alfred_root):
    return World(sc.floor_plan(alfred_root), sc.kb_rules())


@pytest.mark.alfred
@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)
@given(data=st.data())
def test_random_actions_on_a_real_floor_plan(floor_world, data):
    world = floor_world
    cells = world.scene.cells
    # start the agents near each other so that they collide
    first = data.draw(st.integers(0, len(cells) - 1))
    near = np.flatnonzero(np.abs(cells - cells[first]).sum(axis=1) <= 2)
    chosen = data.draw(
        st.lists(st.sampled_from(near.tolist()), min_size=1, max_size=3, unique=True)
    )
    starts = [
        (int(cells[c][0]), int(cells[c][1]), data.draw(st.sampled_from([0, 90, 180, 270])))
        for c in chosen
    ]
    states, joints = run_and_check(data, world, starts, data.draw(st.integers(1, 40)))
    assert replay_states(world, starts, joints) == states


def _facts(parent, put):
    return WorldState(0, (), tuple(parent), (), (), (), tuple(put))


def test_moved_objects_and_anchors_on_a_stack():
    # 0 CounterTop, 1 Table (static); 2 Plate on the counter, 3 Apple on the plate
    on_counter = _facts([FLOOR, FLOOR, 0, 2], [-1, -1, -1, -1])
    assert displaced_objects(on_counter) == () and anchor(on_counter, 3) == 3
    carried = _facts([FLOOR, FLOOR, HELD, 2], [-1, -1, -1, -1])
    assert displaced_objects(carried) == (2, 3)
    assert anchor(carried, 3) is None and anchor(carried, 1) == 1
    put_on_table = _facts([FLOOR, FLOOR, 1, 2], [-1, -1, 5, -1])
    assert dict(moved_anchors(put_on_table)) == {2: 1, 3: 1}  # both rest where the table is
    with pytest.raises(TypeError):
        moved_anchors(put_on_table)[3] = 0  # the memoised view is read-only


def test_moved_objects_on_a_chain_deeper_than_the_walk_limit():
    n = 40  # object k rests on k - 1; object 0 was put somewhere
    state = _facts([FLOOR] + list(range(n - 1)), [3] + [-1] * (n - 1))
    expected = tuple(k for k in range(n) if displaced(state, k))
    assert expected == tuple(range(32))  # displaced() walks k and 31 supports
    assert displaced_objects(state) == expected
    working = state._replace(parent=list(state.parent), put_step=list(state.put_step))
    assert displaced_objects(working) == expected  # the transition's list-valued view
    assert list(moved_anchors(working)) == list(expected)
