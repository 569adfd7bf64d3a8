"""What a picture's key says: receptacles grouped by place and numbered, and what lies on them.

Non-pickupable objects closer than ``GROUP_RADIUS`` share one marker and number; in a
house, numbers run room by room. Each group's key entry lists the pickupable objects
in or on its members, with what lies on those in brackets; targets are starred.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from emtp_bench.render.style import receptacle_colour
from emtp_bench.scenes.model import ObjectInstance, Scene

GROUP_RADIUS = 0.12  # metres: receptacles closer than this share one marker and number
LOOSE_NUMBER = "\u2013"  # the key number of the row of objects on no receptacle
STAR = "\u2605"


@dataclass
class Group:
    """Co-located non-pickupable objects drawn as one numbered square."""

    members: list[ObjectInstance]
    number: int = 0
    contents: list[ObjectInstance] = field(default_factory=list)

    @property
    def x(self) -> float:
        return float(np.mean([o.x for o in self.members]))

    @property
    def z(self) -> float:
        return float(np.mean([o.z for o in self.members]))

    @property
    def room(self) -> int:
        return min(o.room for o in self.members)

    @property
    def types(self) -> str:
        counts = Counter(o.type for o in self.members)
        return ", ".join(t if n == 1 else f"{t}\u00d7{n}" for t, n in sorted(counts.items()))

    @property
    def sort_key(self) -> tuple:
        return (self.types, round(self.x, 2), round(self.z, 2))


@dataclass
class KeyEntry:
    """One row of the key: the map number, its text, colour, highlight and room."""

    number: str
    text: str
    colour: str
    highlight: bool
    room: int | None = None


@dataclass
class Inventory:
    """Receptacle groups with their contents, loose pickupables, and what lies on pickupables."""

    groups: list[Group]
    loose: list[ObjectInstance]
    children: dict[str, list[ObjectInstance]]


def group_static(objects: list[ObjectInstance], by_room: bool = False) -> list[Group]:
    """Single-linkage groups of non-pickupable objects closer than GROUP_RADIUS, numbered
    from 1 (``by_room``: room by room, then by types and place)."""
    groups: list[Group] = []
    for obj in sorted(objects, key=lambda o: o.object_id):
        near = [
            g
            for g in groups
            if any(np.hypot(m.x - obj.x, m.z - obj.z) < GROUP_RADIUS for m in g.members)
        ]
        if not near:
            groups.append(Group([obj]))
            continue
        merged = near[0]
        merged.members.append(obj)
        for other in near[1:]:
            merged.members.extend(other.members)
            groups.remove(other)
    groups.sort(key=lambda g: ((g.room,) if by_room else ()) + g.sort_key)
    for number, group in enumerate(groups, start=1):
        group.number = number
    return groups


def is_house(scene: Scene) -> bool:
    """Whether pictures of ``scene`` split the key by room."""
    return len(scene.rooms) > 1


def inventory(scene: Scene) -> Inventory:
    """The groups, loose pickupables and nested contents of ``scene``."""
    groups = group_static([o for o in scene.objects if not o.pickupable], is_house(scene))
    group_of = {m.object_id: g for g in groups for m in g.members}
    by_id = scene.object_by_id
    children: dict[str, list[ObjectInstance]] = {}
    loose: list[ObjectInstance] = []
    pickupables = [o for o in scene.objects if o.pickupable]
    for obj in sorted(pickupables, key=lambda o: (o.type, o.object_id)):
        parent = by_id.get(obj.parent) if obj.parent else None
        if parent is None or parent.object_id == obj.object_id:
            loose.append(obj)
        elif parent.object_id in group_of:
            group_of[parent.object_id].contents.append(obj)
        else:
            children.setdefault(parent.object_id, []).append(obj)
    return Inventory(groups, loose, children)


def describe(
    objects: list[ObjectInstance],
    children: dict[str, list[ObjectInstance]],
    targets: set[str],
    seen: set[str],
) -> str:
    """'Apple, Bread×2, Plate [Egg]' for pickupables, with what lies on each nested."""
    items = []
    for obj in objects:
        if obj.object_id in seen:
            continue
        seen.add(obj.object_id)
        text = obj.type + (f" {STAR}" if obj.object_id in targets else "")
        inner = children.get(obj.object_id, [])
        if inner:
            text += f" [{describe(inner, children, targets, seen)}]"
        items.append(text)
    counts = Counter(items)
    return ", ".join(t if n == 1 else f"{t}\u00d7{n}" for t, n in sorted(counts.items()))


def key_entries(found: Inventory, targets: set[str]) -> list[KeyEntry]:
    """One entry per group, then the pickupables lying on no receptacle (or in a cycle)."""
    entries = []
    seen: set[str] = set()
    for group in found.groups:
        contents = describe(group.contents, found.children, targets, seen) or "\u2014"
        named = any(m.object_id in targets for m in group.members)
        star = f" {STAR}" if named else ""
        entries.append(
            KeyEntry(
                str(group.number),
                f"{group.types}{star}: {contents}",
                receptacle_colour(group.members[0].type),
                named or STAR in contents,
                group.room,
            )
        )
    contents = describe(found.loose, found.children, targets, seen)
    stranded = [o for inner in found.children.values() for o in inner if o.object_id not in seen]
    contents = ", ".join(c for c in (contents, describe(stranded, {}, targets, seen)) if c)
    if contents:
        entries.append(KeyEntry(LOOSE_NUMBER, f"on no receptacle: {contents}", "#444444", False))
    return entries


def scene_key(scene: Scene, targets: Sequence[str] | None = None) -> list[tuple[str, str]]:
    """The side key of a picture as (map number, text) rows.

    Receptacles standing at one place share a number; the text lists the pickupable objects
    in or on them, with what lies on those in brackets (``"DiningTable: Plate [Apple]"``).
    Targets are starred. The last row, numbered ``"\u2013"``, lists objects on no receptacle.
    """
    target_ids = {scene.get(t).object_id for t in targets or ()}
    return [(e.number, e.text) for e in key_entries(inventory(scene), target_ids)]
