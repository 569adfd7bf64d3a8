"""The expert against brute force on hand-built scenes (docs/rules.md, "Episodes").

Single agent: the expert's makespan equals a plain BFS optimum over (cell, heading, stage).
Type II with three agents: the allocation minimises the makespan, then the total actions,
then the allocation tuple, over every assignment (one agent may do both chains, parking a
heated, cooled or cleaned object on a receptacle before the next), with costs from
single-agent BFS over the concatenated stages, whenever the best independent plan does not
collide. Corridors where agents block each other: the plan is collision-free, ``L`` exceeds
the stored lower bound, and that bound is the makespan of the best independent paths.
tests/test_expert_optimal.py checks ``L`` against a brute force over the joint state.
"""

from __future__ import annotations

import itertools
import zlib

import numpy as np
import pytest
from expert_scenes import (
    RULES,
    bay_corridor,
    best_assignment,
    bfs_cost,
    room_scene,
    stage_poses,
)

from emtp_bench.episodes.allocation import allocations
from emtp_bench.episodes.chains import build_chains
from emtp_bench.episodes.expert import (
    ExpertPlan,
    _independent,
    _prioritized,
    _replays_cleanly,
    _tracks_collide,
    plan_episode,
)
from emtp_bench.episodes.paths import descend, sequence_plan
from emtp_bench.episodes.routes import Routes
from emtp_bench.sim.actions import MOVE_AHEAD, PICKUP, PUT, STOP, Action
from emtp_bench.sim.episode import replay
from emtp_bench.sim.transition import transition
from emtp_bench.sim.world import World
from emtp_bench.tasks.spec import TaskSpec

TYPE_I_III = [
    TaskSpec("I", "heat", ("Bread",), "Microwave"),
    TaskSpec("I", "cool", ("Apple",), "Fridge"),
    TaskSpec("I", "clean", ("Apple",), "SinkBasin"),
    TaskSpec("I", "throw", ("Bread",), "GarbageCan"),
    TaskSpec("I", "put", ("Apple",), "CounterTop"),
    TaskSpec("III", "heat", ("Bread",), "Microwave", "Shelf"),
    TaskSpec("III", "cool", ("Apple",), "Fridge", "CounterTop"),
    TaskSpec("III", "clean", ("Bread",), "SinkBasin", "Fridge"),
]
TYPE_II = [
    TaskSpec("II", "heat", ("Bread", "Apple"), "Microwave"),
    TaskSpec("II", "put", ("Bread", "Apple"), "Fridge"),
    TaskSpec("II", "throw", ("Apple", "Bread"), "GarbageCan"),
    TaskSpec("II", "clean", ("Apple", "Bread"), "SinkBasin"),
]


@pytest.fixture(scope="module")
def room():
    scene = room_scene()
    assert scene.unreachable == ()
    return scene, World(scene, RULES)


def random_poses(scene, rng, n: int, gap: float = 1.0) -> list[tuple[int, int, int]]:
    """``n`` start poses on distinct navigable cells more than ``gap`` m apart."""
    cells = scene.cells
    while True:
        idx = rng.choice(len(cells), n, replace=False)
        centres = cells[idx] * 0.25
        if all(np.hypot(*(centres[a] - centres[b])) > gap for a in range(n) for b in range(a)):
            return [(int(cells[k][0]), int(cells[k][1]), int(rng.integers(4)) * 90) for k in idx]


def joint_of(per_agent) -> list[tuple[Action | None, ...]]:
    """Pad per-agent lists the expert's way: Stop right after the last action, then None."""
    horizon = max(len(a) for a in per_agent)
    return ExpertPlan(tuple(map(tuple, per_agent)), (), horizon, horizon, 0).joint_actions()


def replays_cleanly(world, starts, joint) -> bool:
    """Every action of every joint step succeeds in the simulator."""
    state = world.initial_state(starts)
    for step in joint:
        state, info = transition(world, state, step)
        if any(r is not None and r != "ok" for r in info.results):
            return False
    return True


def check_demonstration(world, starts, plan: ExpertPlan, goal) -> None:
    """The padded plan replays with every action 'ok' and first reaches the goal at L."""
    joint = plan.joint_actions()
    assert len(joint) == plan.makespan
    assert replays_cleanly(world, starts, joint)
    result = replay(world, starts, joint, goal, max_steps=max(100, 3 * plan.makespan))
    assert result.success and result.reason == "success"
    assert result.success_step == plan.makespan
    assert result.failed_actions == 0
    assert not goal.holds(world, world.initial_state(starts))


def park_poses(scene, otype: str) -> set[tuple[int, int, int]]:
    """Poses ((i, j, heading index)) of every static receptacle that accepts ``otype``."""
    return {
        (p.i, p.j, p.heading // 90)
        for o in scene.objects
        if o.receptacle and not o.pickupable and RULES.accepts(o.type, otype)
        for p in o.poses
    }


def best_assignment_parked(scene, spec, starts):
    """(makespan, total, allocation) over every mapping of chains to agents and order per
    agent, by single-agent BFS; a chain ending with the object in hand (heat, cool, clean)
    is followed by a put on any accepting receptacle before the agent's next chain."""
    chains = [stage_poses(scene, spec, o) for o in spec.objects]
    holds = spec.action in ("heat", "cool", "clean") and spec.task_type != "III"
    best = None
    n = len(starts)
    for mapping in itertools.product(range(n), repeat=len(chains)):
        per_agent: list[list[int]] = [[] for _ in range(n)]
        for c, a in enumerate(mapping):
            per_agent[a].append(c)
        for orders in itertools.product(*(itertools.permutations(p) for p in per_agent)):
            costs = []
            for a, order in enumerate(orders):
                stages = []
                for k, c in enumerate(order):
                    if k and holds:
                        stages.append(park_poses(scene, spec.objects[order[k - 1]]))
                    stages += chains[c]
                cost = bfs_cost(scene, starts[a], stages) if stages else 0
                if cost is None:
                    break
                costs.append(cost)
            else:
                key = (max(costs), sum(costs), tuple(tuple(o) for o in orders))
                if best is None or key < best:
                    best = key
    assert best is not None
    return best


# one agent: brute-force optimum ----------------------------------------------------------
@pytest.mark.parametrize("spec", TYPE_I_III, ids=lambda s: f"{s.task_type}-{s.action}")
def test_single_agent_makespan_equals_bfs_optimum(room, spec):
    scene, world = room
    chains = build_chains(world, spec)
    goal = spec.goal()
    rng = np.random.default_rng(zlib.crc32(f"{spec.task_type}-{spec.action}".encode()))
    for start in random_poses(scene, rng, 8, gap=0.0):
        optimum = bfs_cost(scene, start, stage_poses(scene, spec, spec.objects[0]))
        assert optimum is not None
        plan = plan_episode(world, chains, [world.state_of(*start)], goal)
        assert plan.makespan == optimum, start
        assert plan.lower_bound == optimum
        assert plan.total_actions == optimum  # one agent, no waits
        assert plan.allocation == ((0,),)
        check_demonstration(world, [start], plan, goal)


@pytest.mark.parametrize("spec", TYPE_I_III[:1] + TYPE_I_III[5:6], ids=["I-heat", "III-heat"])
def test_three_agents_one_chain_goes_to_the_cheapest_agent(room, spec):
    scene, world = room
    chains = build_chains(world, spec)
    rng = np.random.default_rng(7)
    for _ in range(8):
        starts = random_poses(scene, rng, 3)
        costs = [bfs_cost(scene, s, stage_poses(scene, spec, spec.objects[0])) for s in starts]
        plan = plan_episode(world, chains, [world.state_of(*s) for s in starts], spec.goal())
        assert plan.lower_bound == min(costs)
        # one mover, two idle agents: a collision only happens if an idle agent is in the way
        if plan.makespan == plan.lower_bound:
            assert plan.total_actions == min(costs)
            cheapest = [a for a, c in enumerate(costs) if c == min(costs)]
            mover = [a for a, order in enumerate(plan.allocation) if order]
            assert len(mover) == 1 and mover[0] in cheapest
        check_demonstration(world, starts, plan, spec.goal())


# three agents, two chains: exact allocation ---------------------------------------------
@pytest.mark.parametrize("spec", TYPE_II, ids=lambda s: f"II-{s.action}")
def test_type_ii_allocation_is_the_best_over_all_assignments(room, spec):
    scene, world = room
    chains = build_chains(world, spec)
    goal = spec.goal()
    rng = np.random.default_rng(11)
    clean_cases = 0
    for _ in range(10):
        starts = random_poses(scene, rng, 3)
        states = [world.state_of(*s) for s in starts]
        makespan, total, allocation = best_assignment_parked(scene, spec, starts)
        plan = plan_episode(world, chains, states, goal)
        assert (plan.makespan, plan.total_actions) >= (makespan, total)
        assert plan.lower_bound == makespan
        # does the best assignment's independent plan collide?
        routes = Routes(world, chains)
        per_agent = [
            descend(world, routes.route(order), s)[0] if order else []
            for order, s in zip(allocation, states, strict=True)
        ]
        assert max(len(a) for a in per_agent) == makespan
        assert sum(len(a) for a in per_agent) == total
        if replays_cleanly(world, starts, joint_of(per_agent)):
            clean_cases += 1
            assert (plan.makespan, plan.total_actions, plan.allocation) == (
                makespan,
                total,
                allocation,
            ), starts
            assert plan.per_agent == tuple(tuple(a) for a in per_agent)
        check_demonstration(world, starts, plan, goal)
    assert clean_cases >= 6  # the comparison above is not vacuous


@pytest.mark.parametrize("spec", TYPE_II[1:3], ids=["II-put", "II-throw"])
def test_type_ii_lower_bound_is_the_best_independent_makespan(room, spec):
    """put/throw: one agent may carry both objects in turn, so every assignment is valid."""
    scene, world = room
    chains = build_chains(world, spec)
    rng = np.random.default_rng(5)
    for _ in range(10):
        starts = random_poses(scene, rng, 3)
        plan = plan_episode(world, chains, [world.state_of(*s) for s in starts], spec.goal())
        assert plan.lower_bound == best_assignment(scene, spec, starts)[0]
        assert plan.makespan >= plan.lower_bound


def test_heat_two_objects_one_agent_parks_the_first(room):
    """Agent 2 heats both objects: it heats the Bread, puts it back in the Microwave (the
    bread stays hot) and fetches the Apple, 10 actions in all. Without the park the second
    PickupObject would fail (the hand still holds the bread); with it the plan ties the
    two-agent makespan of 10 with 3 fewer actions."""
    scene, world = room
    spec = TYPE_II[0]
    chains = build_chains(world, spec)
    starts = [(1, 3, 0), (4, 0, 0), (8, 6, 270)]
    states = [world.state_of(*s) for s in starts]
    plan = plan_episode(world, chains, states, spec.goal())
    expected = best_assignment_parked(scene, spec, starts)
    assert (plan.makespan, plan.total_actions, plan.allocation) == expected
    assert expected == (10, 10, ((), (), (0, 1)))
    assert best_assignment(scene, spec, starts)[:2] == (10, 13)  # without parking
    microwave = world.types.index("Microwave")
    assert Action(PUT, microwave) in plan.per_agent[2]
    assert plan.lower_bound == plan.makespan
    check_demonstration(world, starts, plan, spec.goal())


# corridors: collisions ------------------------------------------------------------------
@pytest.fixture(scope="module")
def corridor():
    scene = bay_corridor()
    return scene, World(scene, RULES)


def test_idle_agent_blocking_the_shortest_path(corridor):
    """Agent 0 (2, 0) facing east is cheapest (18 actions: 8 moves, pick the Bread, turn
    twice, 6 moves, throw), but idle agent 1 stands on (3, 0) facing west and stops at
    once. Agent 1 doing it costs one more (19): L = 19 > 18 = lower bound."""
    scene, world = corridor
    spec = TaskSpec("I", "throw", ("Bread",), "GarbageCan")
    starts = [(2, 0, 90), (3, 0, 270), (0, 0, 270)]
    stages = stage_poses(scene, spec, "Bread")
    assert [bfs_cost(scene, s, stages) for s in starts] == [18, 19, 22]
    chains = build_chains(world, spec)
    plan = plan_episode(world, chains, [world.state_of(*s) for s in starts], spec.goal())
    assert plan.lower_bound == 18
    assert plan.makespan == 19
    assert plan.allocation == ((), (0,), ())
    assert plan.total_actions == 19
    joint = plan.joint_actions()
    assert joint[0][0] == Action(STOP) and joint[0][2] == Action(STOP)
    assert all(step[0] is None and step[2] is None for step in joint[1:])
    check_demonstration(world, starts, plan, spec.goal())
    # the independent plan of the cheapest agent does collide with the idle agent
    alone = sequence_plan(world, chains, world.state_of(*starts[0]))[0]
    assert not replays_cleanly(world, starts, joint_of([alone, [], []]))


def test_agents_that_would_have_to_pass_in_a_corridor(corridor):
    """Throw the Bread and the Apple (both at the east end) in the GarbageCan (west end).
    Best independent paths: agent 0 (west end) fetches the Apple (18 actions), agent 1
    (east end) the Bread (14): they meet head-on in the corridor. The repaired plan is
    collision-free and longer; it is never worse than agent 1 doing both (30 actions)."""
    scene, world = corridor
    spec = TaskSpec("II", "throw", ("Bread", "Apple"), "GarbageCan")
    starts = [(0, 0, 90), (14, 0, 270)]
    states = [world.state_of(*s) for s in starts]
    makespan, total, allocation = best_assignment(scene, spec, starts)
    assert (makespan, total, allocation) == (18, 32, ((1,), (0,)))
    chains = build_chains(world, spec)
    independent = [
        sequence_plan(world, [chains[c] for c in order], s)[0]
        for order, s in zip(allocation, states, strict=True)
    ]
    assert not replays_cleanly(world, starts, joint_of(independent))
    plan = plan_episode(world, chains, states, spec.goal())
    assert plan.lower_bound == 18
    solo = min(
        bfs_cost(scene, starts[1], stage_poses(scene, spec, a) + stage_poses(scene, spec, b))
        for a, b in (("Bread", "Apple"), ("Apple", "Bread"))
    )
    assert solo == 30
    assert plan.lower_bound < plan.makespan <= solo
    check_demonstration(world, starts, plan, spec.goal())


def test_expert_is_deterministic(corridor):
    scene, world = corridor
    spec = TaskSpec("II", "throw", ("Bread", "Apple"), "GarbageCan")
    chains = build_chains(world, spec)
    states = [world.state_of(0, 0, 90), world.state_of(14, 0, 270)]
    first = plan_episode(world, chains, states, spec.goal())
    again = plan_episode(world, build_chains(world, spec), states, spec.goal())
    assert first == again


# padding ----------------------------------------------------------------------------------
def test_joint_actions_pad_with_stop_then_none():
    move, pick, put = Action(MOVE_AHEAD), Action(PICKUP, 0), Action(PUT, 1)
    plan = ExpertPlan(((move, pick, move, put), (move,), ()), ((0,), (), ()), 4, 4, 5)
    stop = Action(STOP)
    assert plan.joint_actions() == [
        (move, move, stop),
        (pick, stop, None),
        (move, None, None),
        (put, None, None),
    ]
    # the makespan bounds the steps: the agent that finishes last never sends Stop
    assert len(plan.joint_actions()) == plan.makespan


# collision check before the replay ----------------------------------------------------------
def _independent_plans(world, spec, starts, limit: int = 12):
    """The first ``limit`` allocations' independent plans (no collision repair)."""
    chains = build_chains(world, spec)
    routes = Routes(world, chains)
    for makespan, total, allocation in itertools.islice(allocations(routes, starts), limit):
        per_agent = _independent(world, routes, starts, allocation)
        yield ExpertPlan(tuple(per_agent), allocation, makespan, makespan, total)


def test_colliding_tracks_never_replay_cleanly(room, corridor):
    """A plan whose cells over time break the collision rule fails its replay, and the
    check finds the corridor's head-on and blocked plans."""
    rng = np.random.default_rng(7)
    cases = [
        (
            corridor,
            TaskSpec("II", "throw", ("Bread", "Apple"), "GarbageCan"),
            [(0, 0, 90), (14, 0, 270)],
        ),
        (
            corridor,
            TaskSpec("I", "throw", ("Bread",), "GarbageCan"),
            [(2, 0, 90), (3, 0, 270), (0, 0, 270)],
        ),
    ]
    for spec in TYPE_I_III + TYPE_II:
        for n in (2, 3):
            cases.append((room, spec, random_poses(room[0], rng, n, gap=0.5)))
    rejected = 0
    for (_scene, world), spec, poses in cases:
        starts = [world.state_of(*p) for p in poses]
        for plan in _independent_plans(world, spec, starts):
            if _tracks_collide(world, starts, plan):
                rejected += 1
                assert _replays_cleanly(world, starts, plan, spec.goal()) is None
    assert rejected >= 2


def test_repair_bound_keeps_every_plan_below_it(room, corridor):
    """Collision repair given a bound returns the unbounded repair whenever that is below
    the bound."""
    rng = np.random.default_rng(11)
    cases = [(corridor, TYPE_II[2], [(0, 0, 90), (14, 0, 270)])]
    for spec in TYPE_II:
        cases.append((room, spec, random_poses(room[0], rng, 3, gap=0.5)))
    checked = 0
    for (_scene, world), spec, poses in cases:
        starts = [world.state_of(*p) for p in poses]
        routes = Routes(world, build_chains(world, spec))
        for makespan, _total, allocation in itertools.islice(allocations(routes, starts), 6):
            full = _prioritized(world, Routes(world, routes.chains), starts, allocation, makespan)
            if full is None:
                continue
            key = (full.makespan, full.total_actions)
            for above in (key, (key[0], key[1] + 1), (key[0] + 1, 0), (key[0] + 5, 0)):
                bounded = _prioritized(world, routes, starts, allocation, makespan, above)
                if key < above:
                    checked += 1
                    assert bounded == full
    assert checked > 0
