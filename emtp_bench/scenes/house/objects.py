"""Objects of a member moved into the house: positions, ids rebuilt from them, parents
remapped, recorded poses moved (interaction poses are recomputed on the whole house)."""

from __future__ import annotations

import numpy as np

from emtp_bench.scenes.house.rules import HouseError
from emtp_bench.scenes.model import GRID, ObjectInstance, Pose, Scene, format_object_id


def moved_id(obj: ObjectInstance, x: float, y: float, z: float) -> str:
    """The id of ``obj`` at its moved position (AI2-THOR style; a suffix is kept)."""
    parts = obj.object_id.split("|")
    head, suffix = obj.type, ""
    if len(parts) >= 4:
        try:
            [float(p) for p in parts[1:4]]
        except ValueError:
            pass
        else:
            head = parts[0]
            suffix = "".join("|" + p for p in parts[4:])
    return format_object_id(head, x, y, z) + suffix


def moved_objects(
    member: Scene, room: int, offset: np.ndarray
) -> tuple[list[ObjectInstance], dict[str, str]]:
    dx, dz = float(offset[0]) * GRID, float(offset[1]) * GRID
    di, dj = int(offset[0]), int(offset[1])
    ids = {}
    moved = []
    for obj in member.objects:
        x, z = round(obj.x + dx, 6), round(obj.z + dz, 6)
        ids[obj.object_id] = moved_id(obj, x, obj.y, z)
        moved.append((obj, x, z))
    out = []
    for obj, x, z in moved:
        parent = None if obj.parent is None else ids.get(obj.parent)
        if obj.parent is not None and parent is None:
            raise HouseError(
                f"scene {member.scene_id}: object {obj.object_id} lies in unknown {obj.parent}"
            )
        out.append(
            ObjectInstance(
                object_id=ids[obj.object_id],
                type=obj.type,
                x=x,
                y=obj.y,
                z=z,
                pickupable=obj.pickupable,
                receptacle=obj.receptacle,
                openable=obj.openable,
                parent=parent,
                room=room,
                poses=(),
                recorded_poses=tuple(
                    sorted(Pose(p.i + di, p.j + dj, p.heading) for p in obj.recorded_poses)
                ),
            )
        )
    return out, ids
