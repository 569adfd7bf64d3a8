"""Hand-built scenes, rules and helpers shared by the simulator tests.

Cells ``(i, j)`` have their centre at ``(0.25 i, 0.25 j)`` m; heading 0 faces +z (j + 1) and
90 faces +x (i + 1). Interaction poses come from ``with_interaction_poses``.

The kitchen (``kitchen()``) is a 21 x 5 block of navigable cells (i 0..20, j 0..4) with a row
of furniture cells along the north wall (j = 5, in the footprint but not navigable)::

    j=5   M . . . C . . . F . . . S . . . B . . . G      M Microwave   (0.25, 1.3)
    j=0..4  navigable                                    C CounterTop  (1.25, 1.3) with
                                                           Apple (1.15, 1.3), Bread (1.35, 1.3)
                                                         F Fridge (2.25), S SinkBasin (3.25),
                                                         B StoveBurner (4.25), G GarbageCan (5.0)

The appliances stand 1 m apart, so from the cell just south of one, facing north, only that
one (and what lies on it) is in reach.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from scene_builders import instance

from emtp_bench.scenes.geometry import with_interaction_poses
from emtp_bench.scenes.model import Door, ObjectInstance, Room, Scene
from emtp_bench.sim.actions import CODE_OF, Action
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.world import World


def rect(i0: int, i1: int, j0: int, j1: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)]


#: an instance as in ``scene_builders.instance``, closed unless said otherwise
obj = functools.partial(instance, openable=False)


def make_scene(
    scene_id: str,
    cells,
    footprint=None,
    objects=(),
    *,
    kind: str = "kitchen",
    cell_room=None,
    footprint_room=None,
    rooms: tuple[Room, ...] | None = None,
    doors: tuple[Door, ...] = (),
) -> Scene:
    cells = np.array(sorted(set(cells)), dtype=np.int32).reshape(-1, 2)
    footprint = cells if footprint is None else np.array(sorted(set(footprint)), dtype=np.int32)
    scene = Scene(
        scene_id,
        kind,
        "procedural",
        cells,
        np.zeros(len(cells)) if cell_room is None else np.asarray(cell_room),
        footprint,
        np.zeros(len(footprint)) if footprint_room is None else np.asarray(footprint_room),
        rooms if rooms is not None else (Room(0, kind, kind),),
        doors=doors,
        objects=tuple(objects),
    )
    return with_interaction_poses(scene)


def corridor(length: int = 6) -> Scene:
    """A 1-cell-wide corridor of cells (0, 0) .. (length - 1, 0); no objects."""
    return make_scene("corridor", rect(0, length - 1, 0, 0))


def kitchen_objects(two_apples: bool = False) -> list[ObjectInstance]:
    counter = obj("CounterTop", 1.25, 1.3, receptacle=True)
    objects = [
        obj("Microwave", 0.25, 1.3, y=1.1, receptacle=True, openable=True),
        counter,
        obj("Apple", 1.15, 1.3, y=0.95, pickupable=True, parent=counter),
        obj("Bread", 1.35, 1.3, y=0.95, pickupable=True, parent=counter),
        obj("Fridge", 2.25, 1.3, y=0.8, receptacle=True, openable=True),
        obj("SinkBasin", 3.25, 1.3, y=0.85, receptacle=True),
        obj("StoveBurner", 4.25, 1.3, y=0.9, receptacle=True),
        obj("GarbageCan", 5.0, 1.3, y=0.2, receptacle=True),
    ]
    if two_apples:
        objects.append(obj("Apple", 1.25, 1.3, y=0.96, pickupable=True, parent=counter))
    return objects


def kitchen(two_apples: bool = False) -> Scene:
    return make_scene(
        "kitchen2" if two_apples else "kitchen",
        rect(0, 20, 0, 4),
        rect(0, 20, 0, 5),
        kitchen_objects(two_apples),
    )


#: the cell south of each kitchen appliance, facing it (heading 0)
IN_FRONT = {
    "Microwave": (1, 4, 0),
    "CounterTop": (5, 4, 0),
    "Apple": (5, 4, 0),
    "Bread": (5, 4, 0),
    "Fridge": (9, 4, 0),
    "SinkBasin": (13, 4, 0),
    "StoveBurner": (17, 4, 0),
    "GarbageCan": (20, 4, 0),
}

KITCHEN_RULES = Rules(
    frozenset(
        {
            ("CounterTop", "Apple"),
            ("CounterTop", "Bread"),
            ("Microwave", "Apple"),
            ("Microwave", "Bread"),
            ("Fridge", "Apple"),
            ("Fridge", "Bread"),
            ("SinkBasin", "Apple"),
            ("GarbageCan", "Apple"),
            ("GarbageCan", "Bread"),
        }
    )
)


def house() -> Scene:
    """Two rooms joined by a door cell (8, 2).

    Room 0 (kitchen): cells i 0..7, j 0..4, furniture row j = 5 with a Microwave (0.25, 1.3)
    and a CounterTop (1.25, 1.3) holding an Apple. Room 1 (living room): cells i 9..16,
    j 0..4, furniture row j = 5 with a Fridge (2.75, 1.3) and a GarbageCan (3.75, 1.3). Column
    i = 8 is wall except the door.
    """
    room0 = rect(0, 7, 0, 4)
    room1 = rect(9, 16, 0, 4)
    door = (8, 2)
    cells = room0 + room1 + [door]
    foot0 = rect(0, 7, 0, 5)
    foot1 = rect(9, 16, 0, 5)
    footprint = foot0 + foot1 + [door]
    room_of = {c: 0 for c in foot0} | {c: 1 for c in foot1} | {door: 0}
    counter = obj("CounterTop", 1.25, 1.3, receptacle=True)
    objects = [
        obj("Microwave", 0.25, 1.3, y=1.1, receptacle=True, openable=True),
        counter,
        obj("Apple", 1.15, 1.3, y=0.95, pickupable=True, parent=counter),
        obj("Fridge", 2.75, 1.3, y=0.8, receptacle=True, openable=True, room=1),
        obj("GarbageCan", 3.75, 1.3, y=0.2, receptacle=True, room=1),
    ]
    sorted_cells = sorted(set(cells))
    sorted_foot = sorted(set(footprint))
    return make_scene(
        "house",
        sorted_cells,
        sorted_foot,
        objects,
        kind="house",
        cell_room=[room_of[c] for c in sorted_cells],
        footprint_room=[room_of[c] for c in sorted_foot],
        rooms=(Room(0, "kitchen", "kitchen"), Room(1, "living_room", "living_room")),
        doors=(Door(door[0], door[1], 0, 1),),
    )


@functools.lru_cache(maxsize=1)
def kb_rules() -> Rules:
    from emtp_bench.kb.store import KnowledgeBase

    table = KnowledgeBase.bundled().tables["placement"]
    return Rules(frozenset((r.receptacle, r.object) for r in table.itertuples()))


@functools.lru_cache(maxsize=2)
def floor_plan(alfred_root: Path, number: int = 1) -> Scene:
    from emtp_bench.alfred.policy import BadInputPolicy
    from emtp_bench.scenes.thor import import_floor_plans

    (scene,), _coverage = import_floor_plans(alfred_root, BadInputPolicy("error"), [number])
    return scene


def index(world: World, otype: str, n: int = 0) -> int:
    """Object index of the ``n``-th instance of ``otype`` in scene order."""
    found = [k for k, t in enumerate(world.types) if t == otype]
    return found[n]


def act(name: str, target: int = -1) -> Action:
    return Action(CODE_OF[name], target)


WAIT = act("Wait")
MOVE = act("MoveAhead")
LEFT = act("RotateLeft")
RIGHT = act("RotateRight")
STOP = act("Stop")
