"""Small hand-made scenes for the geometry, picture and simulator tests: cell blocks, instances, and
scenes from explicit cells or from rooms given as boxes of cells.

Cells ``(i, j)`` have their centre at ``(0.25 i, 0.25 j)`` m. Interaction poses are not
computed here: call ``with_interaction_poses`` where a test needs them.
"""

from __future__ import annotations

import numpy as np

from emtp_bench.scenes.model import Door, ObjectInstance, Room, Scene, format_object_id

#: AI2-THOR types that open, for instances built without an explicit ``openable``
OPENABLE_TYPES = frozenset({"Fridge", "Cabinet", "Microwave", "Drawer"})


def rect(i0: int, i1: int, j0: int, j1: int) -> np.ndarray:
    """The cells of the box ``i0..i1`` x ``j0..j1`` (bounds included), i-major, int32."""
    return np.array([(i, j) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)], dtype=np.int32)


def instance(
    otype: str,
    x: float,
    z: float,
    *,
    y: float = 0.9,
    pickupable: bool = False,
    receptacle: bool = False,
    openable: bool | None = None,
    parent: ObjectInstance | None = None,
    room: int = 0,
) -> ObjectInstance:
    """An instance of ``otype`` at ``(x, y, z)`` m with its AI2-THOR style id; ``openable``
    defaults to whether the type opens (``OPENABLE_TYPES``)."""
    return ObjectInstance(
        object_id=format_object_id(otype, x, y, z),
        type=otype,
        x=x,
        y=y,
        z=z,
        pickupable=pickupable,
        receptacle=receptacle,
        openable=otype in OPENABLE_TYPES if openable is None else openable,
        parent=None if parent is None else parent.object_id,
        room=room,
    )


def pickupable(otype: str, x: float, z: float) -> ObjectInstance:
    """A pickupable instance at ``(x, 0.9, z)`` m."""
    return instance(otype, x, z, pickupable=True)


def cells_scene(cells: np.ndarray, footprint: np.ndarray, objects=()) -> Scene:
    """Scene ``test``: one kitchen room over ``footprint`` with navigable ``cells``."""
    return Scene(
        "test",
        "kitchen",
        "procedural",
        cells,
        np.zeros(len(cells)),
        footprint,
        np.zeros(len(footprint)),
        (Room(0, "kitchen", "kitchen"),),
        objects=tuple(objects),
    )


def rooms_scene(
    scene_id: str,
    kind: str,
    rooms: dict[int, tuple[range, range]],
    furniture: set[tuple[int, int]],
    objects: list[ObjectInstance],
    doors: tuple[Door, ...] = (),
    room_kinds: dict[int, str] | None = None,
) -> Scene:
    """A scene whose room ``r`` covers the box ``rooms[r]`` of cells (door cells join the
    footprint in their ``room_a``); every footprint cell outside ``furniture`` is
    navigable."""
    footprint, footprint_room = [], []
    for room, (irange, jrange) in rooms.items():
        for i in irange:
            for j in jrange:
                footprint.append((i, j))
                footprint_room.append(room)
    for door in doors:
        footprint.append((door.i, door.j))
        footprint_room.append(door.room_a)
    cells = [(c, r) for c, r in zip(footprint, footprint_room, strict=True) if c not in furniture]
    kinds = room_kinds or {room: kind for room in rooms}
    return Scene(
        scene_id=scene_id,
        kind=kind,
        source="synthetic",
        cells=np.array([c for c, _ in cells], dtype=np.int32),
        cell_room=np.array([r for _, r in cells], dtype=np.int16),
        footprint=np.array(footprint, dtype=np.int32),
        footprint_room=np.array(footprint_room, dtype=np.int16),
        rooms=tuple(Room(room, kinds[room], kinds[room]) for room in sorted(rooms)),
        doors=doors,
        objects=tuple(objects),
    )
