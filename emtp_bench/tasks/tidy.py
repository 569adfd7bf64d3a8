"""Where a Type IV ("tidy up") task scatters its objects before step 0.

Tidying up means carrying things that are out of place to where they belong, as in
Housekeep's rearrangement episodes. Every instance of each object type of the task is moved
(:mod:`emtp_bench.scenes.scatter`) onto a *destination*: a receptacle instance in the same
room that the placement constraints allow for the type but that is not an accepted type for
it (so the goal does not hold at step 0), that stands on the floor (furniture: nothing
masked can carry it away), is not openable, can be reached, and lies at least ``carry``
metres (horizontal distance between centres) from every instance of an accepted type, with
``carry`` the first of :data:`TIDY_CARRY` that leaves a destination; of those, the farthest
third (at least one; distance to the nearest accepted instance, ties by scene order) are
kept, since a thing out of place is away from where it belongs. The destinations of a
task's objects lie at least ``spread`` metres apart, the first of :data:`TIDY_SPREAD` for
which enough objects can be placed. An instance that anything rests on is never moved (the
type is then not eligible).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from emtp_bench.scenes.model import ObjectInstance, Scene

TIDY_CARRY = (2.0, 1.0)  # metres from every accepted instance, tried in order
TIDY_SPREAD = (2.0, 1.0, 0.0)  # metres between the destinations of a task, tried in order

Options = tuple[tuple[str, tuple[ObjectInstance, ...]], ...]  # (instance id, destinations)


def destinations(
    scene: Scene, object_type: str, accepted: set[str], placeable: set[tuple[str, str]]
) -> Options | None:
    """Per instance of ``object_type``, its destinations (in scene order); ``None`` when an
    instance has none or cannot be moved. ``placeable`` holds (receptacle type, object type)
    pairs a put may realise."""
    supports = {o.parent for o in scene.objects if o.parent}
    unreachable = set(scene.unreachable)
    goals = [(o.x, o.z) for o in scene.objects if o.type in accepted]
    furniture = [
        r
        for r in scene.objects
        if r.receptacle
        and not r.pickupable
        and not r.openable
        and r.parent is None
        and r.poses
        and r.object_id not in unreachable
        and r.type not in accepted
        and (r.type, object_type) in placeable
    ]
    out = []
    instances = [o for o in scene.objects if o.type == object_type]
    if not instances or not goals:
        return None
    for o in instances:
        if o.object_id in supports:
            return None
        here = [r for r in furniture if r.room == o.room]
        options: tuple[ObjectInstance, ...] = ()
        for carry in TIDY_CARRY:
            far = sorted(
                (r for r in here if _nearest(r, goals) >= carry), key=lambda r: -_nearest(r, goals)
            )
            options = tuple(far[: max(1, len(far) // 3)])
            if options:
                break
        if not options:
            return None
        out.append((o.object_id, options))
    return tuple(out)


def _nearest(r: ObjectInstance, points: Iterable[tuple[float, float]]) -> float:
    return min(math.hypot(r.x - x, r.z - z) for x, z in points)


def place(
    rng, options: Options, taken: list[tuple[float, float]], spread: float
) -> list[tuple[str, ObjectInstance]] | None:
    """One seeded destination per instance, each at least ``spread`` m from ``taken`` and
    from the others chosen; ``None`` if an instance has no such destination."""
    taken = list(taken)
    moves = []
    for object_id, recs in options:
        free = [r for r in recs if all(math.hypot(r.x - x, r.z - z) >= spread for x, z in taken)]
        if not free:
            return None
        r = free[int(rng.integers(len(free)))]
        moves.append((object_id, r))
        taken.append((r.x, r.z))
    return moves
