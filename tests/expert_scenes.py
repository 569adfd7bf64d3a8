"""Hand-built scenes and a brute-force planner for the expert tests (tests/test_expert.py).

Cells ``(i, j)`` have their centre at ``(0.25 i, 0.25 j)`` m; heading 0 faces +z (j + 1),
90 faces +x (i + 1). The builders (``rect``, ``obj``, ``make_scene``) are
those of ``sim_scenes``.

``bfs_cost`` is an independent reference: a plain breadth-first search over
(cell, heading, stage) for one agent that knows nothing of the package's cost fields.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Sequence

from sim_scenes import make_scene, obj, rect

from emtp_bench.scenes.model import Scene
from emtp_bench.sim.rules import Rules
from emtp_bench.tasks.spec import TaskSpec

STEPS = ((0, 1), (1, 0), (0, -1), (-1, 0))  # (di, dj) per heading index (0, 90, 180, 270)

RULES = Rules(
    frozenset(
        {
            (r, o)
            for r in ("CounterTop", "Fridge", "GarbageCan", "Microwave", "SinkBasin", "Shelf")
            for o in ("Apple", "Bread")
        }
    )
)


def room_scene() -> Scene:
    """A 12 x 8 room (i 0..11, j 0..7) with a furniture block (i 4..6, j 2..5) in the middle.

    Along the north wall (row j = 8, furniture): a CounterTop at x 0.5 holding a Bread, a
    Microwave at x 2.5, a Shelf at x 1.5 holding an Apple. A Fridge stands in the
    south-east corner (2.75, -0.25), a SinkBasin on the west wall (-0.25, 0.5), a
    GarbageCan on the east wall (3.0, 1.5).
    """
    blocked = set(rect(4, 6, 2, 5))
    cells = [c for c in rect(0, 11, 0, 7) if c not in blocked]
    footprint = rect(-1, 12, -1, 8)
    counter = obj("CounterTop", 0.5, 2.0, receptacle=True)
    shelf = obj("Shelf", 1.5, 2.0, y=1.2, receptacle=True)
    objects = [
        counter,
        obj("Bread", 0.5, 2.0, y=0.95, pickupable=True, parent=counter),
        obj("Microwave", 2.5, 2.0, y=1.1, receptacle=True),
        shelf,
        obj("Apple", 1.5, 2.0, y=1.25, pickupable=True, parent=shelf),
        obj("Fridge", 2.75, -0.25, y=0.8, receptacle=True),
        obj("SinkBasin", -0.25, 0.5, y=0.85, receptacle=True),
        obj("GarbageCan", 3.0, 1.5, y=0.2, receptacle=True),
    ]
    return make_scene("expert-room", cells, footprint, objects)


def bay_corridor() -> Scene:
    """A corridor along +x, cells (0, 0) .. (14, 0), with one passing bay at (7, 1).

    Walls everywhere else: the footprint is the corridor, the bay and a furniture row
    j = -1 under each end. A GarbageCan and a Microwave stand at the west end
    (-0.25, -0.25); a CounterTop holding a Bread and a Shelf holding an Apple at the east
    end (3.75, -0.25) and (3.5, -0.25).
    """
    cells = rect(0, 14, 0, 0) + [(7, 1)]
    footprint = cells + rect(-1, 2, -1, -1) + rect(12, 15, -1, -1)
    counter = obj("CounterTop", 3.75, -0.25, receptacle=True)
    shelf = obj("Shelf", 3.5, -0.25, y=1.2, receptacle=True)
    objects = [
        obj("GarbageCan", -0.25, -0.25, y=0.2, receptacle=True),
        obj("Microwave", -0.25, -0.25, y=1.4, receptacle=True),
        counter,
        obj("Bread", 3.75, -0.25, y=0.95, pickupable=True, parent=counter),
        shelf,
        obj("Apple", 3.5, -0.25, y=1.25, pickupable=True, parent=shelf),
    ]
    return make_scene("bay-corridor", cells, footprint, objects)


def ring_scene() -> Scene:
    """A ring of cells around a block of furniture: i 0..8, j 0..4, minus i 1..7, j 1..3.

    A Microwave and a CounterTop with a Bread sit outside the ring's north-east corner.
    """
    hole = set(rect(1, 7, 1, 3))
    cells = [c for c in rect(0, 8, 0, 4) if c not in hole]
    footprint = rect(-1, 10, -1, 5)
    counter = obj("CounterTop", 2.5, 1.25, receptacle=True)
    objects = [
        counter,
        obj("Bread", 2.5, 1.25, y=0.95, pickupable=True, parent=counter),
        obj("Microwave", 2.5, 0.75, y=1.1, receptacle=True),
    ]
    return make_scene("ring", cells, footprint, objects)


# brute force ----------------------------------------------------------------------------
def stage_poses(scene: Scene, spec: TaskSpec, obj_type: str) -> list[set[tuple[int, int, int]]]:
    """Pose sets ((i, j, heading index)) of the stages of one object's chain."""

    def poses(otype: str, pick: bool) -> set[tuple[int, int, int]]:
        out = set()
        for o in scene.objects:
            if o.type == otype and (o.pickupable if pick else o.receptacle):
                out |= {(p.i, p.j, p.heading // 90) for p in o.poses}
        return out

    stages = [poses(obj_type, True), poses(spec.receptacle, False)]
    if spec.task_type == "III":
        stages.append(poses(spec.put_receptacle, False))
    return stages


def bfs_cost(scene: Scene, start: tuple[int, int, int], stages: Sequence[set]) -> int | None:
    """Fewest actions for one agent from ``start`` (i, j, heading deg) doing ``stages``."""
    nav = {(int(i), int(j)) for i, j in scene.cells}
    first = (start[0], start[1], start[2] // 90, 0)
    dist = {first: 0}
    queue = deque([first])
    while queue:
        s = queue.popleft()
        i, j, h, k = s
        d = dist[s]
        if k == len(stages):
            return d
        di, dj = STEPS[h]
        nexts = [(i, j, (h - 1) % 4, k), (i, j, (h + 1) % 4, k)]
        if (i + di, j + dj) in nav:
            nexts.append((i + di, j + dj, h, k))
        if (i, j, h) in stages[k]:
            nexts.append((i, j, h, k + 1))
        for t in nexts:
            if t not in dist:
                dist[t] = d + 1
                queue.append(t)
    return None


def best_assignment(
    scene: Scene, spec: TaskSpec, starts: Sequence[tuple[int, int, int]]
) -> tuple[int, int, tuple[tuple[int, ...], ...]]:
    """(makespan, total actions, allocation) minimising makespan, then total, then the
    allocation tuple, over every mapping of chains to agents and order per agent.

    An agent given two chains carries one object at a time, which only works when the
    chain ends by putting the object down (put / throw), so such agents are only allowed
    then.
    """
    chains = [stage_poses(scene, spec, o) for o in spec.objects]
    two_ok = spec.action in ("put", "throw") and spec.task_type != "III"
    best = None
    n = len(starts)
    for mapping in itertools.product(range(n), repeat=len(chains)):
        per_agent: list[list[int]] = [[] for _ in range(n)]
        for c, a in enumerate(mapping):
            per_agent[a].append(c)
        if not two_ok and any(len(p) > 1 for p in per_agent):
            continue
        for orders in itertools.product(*(itertools.permutations(p) for p in per_agent)):
            costs = []
            for a, order in enumerate(orders):
                stages = [s for c in order for s in chains[c]]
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
