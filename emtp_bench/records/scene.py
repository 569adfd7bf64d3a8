"""Rows of the scene tables: one row per scene with native list/struct columns."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, doc_field, record

POSE_TYPE = pa.struct(
    [
        doc_field("i", pa.int32(), "cell x index (x = i * 0.25 m)", unit="cells"),
        doc_field("j", pa.int32(), "cell z index (z = j * 0.25 m)", unit="cells"),
        doc_field("heading", pa.int16(), "0 faces +z, 90 faces +x", unit="degrees"),
    ]
)
ROOM_TYPE = pa.struct(
    [
        doc_field("room", pa.int16(), "room number within the scene"),
        doc_field("kind", pa.string(), "kitchen, living_room, bedroom or bathroom"),
        doc_field("name", pa.string(), "the room's scene id (a house's member) or its kind"),
    ]
)
DOOR_TYPE = pa.struct(
    [
        doc_field("i", pa.int32(), "door cell x index", unit="cells"),
        doc_field("j", pa.int32(), "door cell z index", unit="cells"),
        doc_field("room_a", pa.int16(), "room on one side"),
        doc_field("room_b", pa.int16(), "room on the other side"),
    ]
)
_POSES = pa.list_(pa.field("item", POSE_TYPE, nullable=False))
OBJECT_TYPE = pa.struct(
    [
        doc_field("object_id", pa.string(), "instance id, AI2-THOR style Type|x|y|z"),
        doc_field("type", pa.string(), "AI2-THOR object type"),
        doc_field("x", pa.float64(), "position x", unit="m"),
        doc_field("y", pa.float64(), "position y (height)", unit="m"),
        doc_field("z", pa.float64(), "position z", unit="m"),
        doc_field("pickupable", pa.bool_(), "an agent can pick it up"),
        doc_field("receptacle", pa.bool_(), "things can be put in or on it"),
        doc_field("openable", pa.bool_(), "it opens (Fridge, Cabinet ...)"),
        doc_field("parent", pa.string(), "id of the receptacle it lies in or on", nullable=True),
        doc_field("room", pa.int16(), "room it stands in"),
        doc_field("poses", _POSES, "interaction poses: (cell, heading) to act on it from"),
        doc_field("recorded_poses", _POSES, "poses ALFRED recorded (AI2-THOR floor plans)"),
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
