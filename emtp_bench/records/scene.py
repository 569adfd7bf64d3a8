"""Rows of the scene tables: one row per scene with native list/struct columns."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, record

POSE_TYPE = pa.struct(
    [
        pa.field("i", pa.int32(), nullable=False),
        pa.field("j", pa.int32(), nullable=False),
        pa.field("heading", pa.int16(), nullable=False),
    ]
)
ROOM_TYPE = pa.struct(
    [
        pa.field("room", pa.int16(), nullable=False),
        pa.field("kind", pa.string(), nullable=False),
        pa.field("name", pa.string(), nullable=False),
    ]
)
DOOR_TYPE = pa.struct(
    [
        pa.field("i", pa.int32(), nullable=False),
        pa.field("j", pa.int32(), nullable=False),
        pa.field("room_a", pa.int16(), nullable=False),
        pa.field("room_b", pa.int16(), nullable=False),
    ]
)
OBJECT_TYPE = pa.struct(
    [
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("type", pa.string(), nullable=False),
        pa.field("x", pa.float64(), nullable=False),
        pa.field("y", pa.float64(), nullable=False),
        pa.field("z", pa.float64(), nullable=False),
        pa.field("pickupable", pa.bool_(), nullable=False),
        pa.field("receptacle", pa.bool_(), nullable=False),
        pa.field("openable", pa.bool_(), nullable=False),
        pa.field("parent", pa.string(), nullable=True),
        pa.field("room", pa.int16(), nullable=False),
        pa.field("poses", pa.list_(pa.field("item", POSE_TYPE, nullable=False)), nullable=False),
        pa.field(
            "recorded_poses", pa.list_(pa.field("item", POSE_TYPE, nullable=False)), nullable=False
        ),
    ]
)


def _list(t: pa.DataType) -> pa.DataType:
    return pa.list_(pa.field("item", t, nullable=False))


@record(
    "scenes", "A scene: navigable grid, rooms, walls and object instances (see docs/scenes.md)."
)
@dataclass(frozen=True)
class SceneRow:
    scene_id: str = col(pa.string(), "unique id: FloorPlanN, proc-<kind>-<seed>-<n> or house-...")
    kind: str = col(pa.string(), "kitchen, living_room, bedroom, bathroom or house")
    source: str = col(pa.string(), "ai2thor, procedural or house")
    cell_i: list = col(_list(pa.int32()), "navigable cells: x index (x = i * 0.25 m)")
    cell_j: list = col(_list(pa.int32()), "navigable cells: z index (z = j * 0.25 m)")
    cell_room: list = col(_list(pa.int16()), "room of each navigable cell")
    footprint_i: list = col(_list(pa.int32()), "all cells inside a room (navigable or furniture)")
    footprint_j: list = col(_list(pa.int32()), "z index of each footprint cell")
    footprint_room: list = col(_list(pa.int16()), "room of each footprint cell")
    rooms: list = col(_list(ROOM_TYPE), "rooms of the scene (one for a single room)")
    doors: list = col(_list(DOOR_TYPE), "door cells joining two rooms (houses only)")
    objects: list = col(_list(OBJECT_TYPE), "object instances with interaction poses")
    unreachable: list = col(
        _list(pa.string()), "ids of instances with no reachable interaction pose"
    )
    members: list = col(_list(pa.string()), "scene ids of the rooms a house was composed from")


@record(
    "scene_coverage",
    "Per AI2-THOR floor plan: object types listed in objects.json versus reconstructed.",
)
@dataclass(frozen=True)
class CoverageRow:
    scene_id: str = col(pa.string(), "FloorPlanN")
    trajectories: int = col(pa.int32(), "ALFRED trajectories of the floor plan")
    pose_trajectory: str = col(
        pa.string(), "task id whose object_poses placed the pickupable objects", nullable=True
    )
    listed_types: list = col(_list(pa.string()), "types listed in objects.json")
    reconstructed_types: list = col(_list(pa.string()), "types with at least one instance")
    missing_types: list = col(_list(pa.string()), "listed types without a reconstructed instance")
    instances: int = col(pa.int32(), "instances reconstructed")
    unreachable: int = col(pa.int32(), "instances without a reachable interaction pose")
    components: int = col(
        pa.int32(), "4-connected components of the navigable cells (1 = connected)"
    )
