"""Scattered objects: a Type IV ("tidy up") task starts with its objects out of place.

A move ``(object_id, receptacle_id)`` puts the instance in or on the receptacle before step
0, exactly as a ``PutObject`` by an agent would: the object takes the receptacle's position
(x, y, z in metres), room and interaction poses, and the receptacle becomes its parent
(docs/tasks_and_episodes.md, "Type IV"). The scene itself is not changed; the task's world
is compiled from the scattered copy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from emtp_bench.errors import EmtpError
from emtp_bench.scenes.model import Scene

Move = tuple[str, str]  # (object instance id, receptacle instance id)


def scatter(scene: Scene, moves: Sequence[Move]) -> Scene:
    """``scene`` with every ``(object_id, receptacle_id)`` of ``moves`` applied."""
    if not moves:
        return scene
    by_id = {o.object_id: o for o in scene.objects}
    target = {}
    for object_id, receptacle_id in moves:
        if object_id not in by_id or receptacle_id not in by_id:
            missing = object_id if object_id not in by_id else receptacle_id
            raise EmtpError(f"scattered object: no instance {missing!r} in scene {scene.scene_id}")
        receptacle = by_id[receptacle_id]
        if not receptacle.receptacle:
            raise EmtpError(f"scattered object: {receptacle_id!r} is not a receptacle")
        target[object_id] = receptacle
    objects = []
    for o in scene.objects:
        r = target.get(o.object_id)
        if r is not None:
            o = replace(
                o,
                x=r.x,
                y=r.y,
                z=r.z,
                room=r.room,
                parent=r.object_id,
                poses=r.poses,
                recorded_poses=r.recorded_poses,
            )
        objects.append(o)
    return scene.replace(objects=tuple(objects))


def scattered_moves(rows) -> tuple[Move, ...]:
    """Moves from a ``scattered`` column value (``{object_id, receptacle_id}`` structs)."""
    return tuple((str(m["object_id"]), str(m["receptacle_id"])) for m in rows)
