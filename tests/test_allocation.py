"""The expert's allocation search equals its plain definition.

:func:`emtp_bench.episodes.allocation.allocations` (least bounds from the task's memoised
chain orders, partitions enumerated once) against ``allocations_reference`` (every order's
:meth:`Routes.bound` per agent and subset): the same allocations, keys and order, on random
start states and chain multisets (repeated chains make ties), in an open room, a ring and
a corridor where some chains cannot be reached from some states.
"""

from __future__ import annotations

import pytest
from expert_scenes import RULES, bay_corridor, ring_scene, room_scene
from hypothesis import given, settings
from hypothesis import strategies as st

from emtp_bench.episodes.allocation import allocations, allocations_reference
from emtp_bench.episodes.chains import build_chains
from emtp_bench.episodes.routes import Routes
from emtp_bench.nav.paths import UNREACHABLE
from emtp_bench.sim.world import World
from emtp_bench.tasks.spec import TaskSpec

SPECS = [
    TaskSpec("II", "heat", ("Bread", "Apple"), "Microwave"),  # chains hold their object
    TaskSpec("II", "put", ("Bread", "Apple"), "Fridge"),
    TaskSpec("III", "clean", ("Bread",), "SinkBasin", "Shelf"),
    TaskSpec("I", "throw", ("Apple",), "GarbageCan"),
]


@pytest.fixture(scope="module")
def worlds():
    out = []
    for scene in (room_scene(), ring_scene(), bay_corridor()):
        world = World(scene, RULES)
        pool = []
        for spec in SPECS:
            try:
                pool += build_chains(world, spec)
            except Exception:  # a scene without the spec's types
                continue
        out.append((world, pool))
    return out


@settings(max_examples=60, deadline=None)
@given(
    which=st.integers(0, 2),
    picks=st.lists(st.integers(0, 50), min_size=1, max_size=4),
    starts=st.lists(st.integers(0, 10**6), min_size=1, max_size=3),
)
def test_allocations_equal_the_reference(worlds, which, picks, starts):
    world, pool = worlds[which]
    chains = [pool[k % len(pool)] for k in picks]
    states = [s % world.n_states for s in starts]
    fast = list(allocations(Routes(world, chains), states))
    reference = list(allocations_reference(Routes(world, chains), states))
    assert fast == reference


def test_the_comparison_meets_unreachable_chains(worlds):
    """Some start state of the corridor cannot finish some chain, so the UNREACHABLE paths
    of both searches are compared above too."""
    found = False
    for world, pool in worlds:
        routes = Routes(world, pool)
        states = range(world.n_states)
        found |= any(routes.cost((c,), s) >= UNREACHABLE for c in range(len(pool)) for s in states)
    assert found
