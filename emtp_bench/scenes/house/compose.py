"""Composing houses: members checked, layouts drawn and scored by their doors, the house
scene assembled with interaction poses recomputed."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy import ndimage

from emtp_bench.errors import UnknownNameError
from emtp_bench.rng import make_rng
from emtp_bench.scenes.geometry import with_interaction_poses
from emtp_bench.scenes.house.canvas import CROSS, Canvas
from emtp_bench.scenes.house.doors import carve_doors, door_cost
from emtp_bench.scenes.house.layout import Layout, Member, draw_layout
from emtp_bench.scenes.house.objects import moved_objects
from emtp_bench.scenes.house.rules import (
    DEFAULT_KINDS,
    LAYOUT_CHOICES,
    MAX_ATTEMPTS,
    ROOM_KINDS,
    WALL,
    HouseError,
)
from emtp_bench.scenes.model import Door, ObjectInstance, Room, Scene

Progress = Callable[[str, int, int], None]


def check_members(rooms: Sequence[Scene]) -> None:
    if not rooms:
        raise HouseError("a house needs at least one room")
    seen = set()
    for scene in rooms:
        if scene.kind == "house" or len(scene.rooms) != 1:
            raise HouseError(
                f"scene {scene.scene_id} is not a single room (kind {scene.kind}, "
                f"{len(scene.rooms)} rooms); houses are composed from single rooms"
            )
        if scene.n_cells == 0:
            raise HouseError(f"scene {scene.scene_id} has no navigable cell")
        if scene.scene_id in seen:
            raise HouseError(f"scene {scene.scene_id} appears twice in one house")
        seen.add(scene.scene_id)


def compose_house(rooms: list[Scene], seed: int, house_id: str | None = None) -> Scene:
    """One house (kind and source ``house``) from single-room scenes, room ``k`` = ``rooms[k]``.

    The layout is drawn from ``make_rng(seed, "house", house_id or member ids)``; the default
    id is ``house-<seed>-<id>+<id>...``. Raises :class:`HouseError` on bad members or when
    no layout with doors is found in ``MAX_ATTEMPTS`` draws.
    """
    check_members(rooms)
    ids = tuple(s.scene_id for s in rooms)
    scene_id = house_id if house_id is not None else f"house-{seed}-" + "+".join(ids)
    rng = make_rng(seed, "house", house_id or ids)
    members = [Member.of(s) for s in rooms]
    best = None
    for draw in range(MAX_ATTEMPTS):
        layout = draw_layout(rng, members)
        canvas = place(members, layout.offsets)
        doors = carve_doors(canvas, layout.pairs, rng)
        if doors is None or ndimage.label(canvas.nav, structure=CROSS)[1] != 1:
            continue
        cost = door_cost(doors)
        if best is None or cost < best[0]:
            best = (cost, draw, layout, canvas, doors)
        if draw + 1 >= LAYOUT_CHOICES:
            break
    if best is None:
        raise HouseError(
            f"no layout joins the rooms {', '.join(ids)} by doors after {MAX_ATTEMPTS} draws"
        )
    _, _, layout, canvas, doors = best
    return house_scene(scene_id, rooms, members, layout, canvas, doors)


def place(members: list[Member], offsets: list[np.ndarray]) -> Canvas:
    feet = [m.foot + off for m, off in zip(members, offsets, strict=True)]
    every = np.vstack(feet)
    margin = WALL + 2
    canvas = Canvas.empty(every.min(axis=0) - margin, every.max(axis=0) + margin)
    for k, (m, off) in enumerate(zip(members, offsets, strict=True)):
        canvas.owner[canvas.local(m.foot + off)] = k
        canvas.nav[canvas.local(m.nav + off)] = True
        if len(m.inst):
            canvas.inst[canvas.local(m.inst + off)] = True
    return canvas


def house_scene(
    scene_id: str,
    rooms: Sequence[Scene],
    members: list[Member],
    layout: Layout,
    canvas: Canvas,
    doors: list[Door],
) -> Scene:
    objects: list[ObjectInstance] = []
    for k, m in enumerate(members):
        moved, _ = moved_objects(m.scene, k, layout.offsets[k])
        objects.extend(moved)
    seen: dict[str, str] = {}
    for obj in objects:
        if obj.object_id in seen:
            raise HouseError(f"two instances get the id {obj.object_id} in house {scene_id}")
        seen[obj.object_id] = obj.type
    nav_cells = canvas.cells_of(canvas.nav)
    foot_cells = canvas.cells_of(canvas.owner >= 0)
    house = Scene(
        scene_id=scene_id,
        kind="house",
        source="house",
        cells=nav_cells,
        cell_room=canvas.owner[canvas.local(nav_cells)],
        footprint=foot_cells,
        footprint_room=canvas.owner[canvas.local(foot_cells)],
        rooms=tuple(Room(k, s.kind, s.scene_id) for k, s in enumerate(rooms)),
        doors=tuple(sorted(doors, key=lambda d: (d.room_a, d.room_b, d.i, d.j))),
        objects=tuple(sorted(objects, key=lambda o: o.object_id)),
        members=tuple(s.scene_id for s in rooms),
    )
    return with_interaction_poses(house)


def compose_houses(
    scenes: list[Scene],
    n: int,
    seed: int,
    kinds: Sequence[str] = DEFAULT_KINDS,
    progress: Progress | None = None,
) -> list[Scene]:
    """``n`` houses ``house-<seed>-<index:04d>``, each with one room per entry of ``kinds``.

    House ``h`` draws its rooms with ``make_rng(seed, "houses", h)`` from the single-room
    scenes of each kind (sorted by id), never twice the same scene within a house.
    """
    if n < 0:
        raise HouseError(f"the number of houses must be non-negative, got {n}")
    kinds = tuple(kinds)
    if not kinds:
        raise HouseError("a house needs at least one room kind")
    for kind in kinds:
        if kind not in ROOM_KINDS:
            raise UnknownNameError("room kind", kind, ROOM_KINDS)
    pools: dict[str, list[Scene]] = {}
    for scene in sorted(scenes, key=lambda s: s.scene_id):
        if scene.kind != "house" and len(scene.rooms) == 1:
            pools.setdefault(scene.kind, []).append(scene)
    for kind in set(kinds):
        have = len(pools.get(kind, []))
        if have < kinds.count(kind):
            raise HouseError(
                f"houses need {kinds.count(kind)} distinct {kind} scene(s), the input has {have}"
            )
    houses = []
    for h in range(n):
        rng = make_rng(seed, "houses", h)
        used: set[str] = set()
        chosen = []
        for kind in kinds:
            pool = [s for s in pools[kind] if s.scene_id not in used]
            pick = pool[int(rng.integers(len(pool)))]
            used.add(pick.scene_id)
            chosen.append(pick)
        houses.append(compose_house(chosen, seed, house_id=f"house-{seed}-{h:04d}"))
        if progress:
            progress("houses", 1, n)
    return houses
