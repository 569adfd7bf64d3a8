"""Houses for the Hard setting: single-room scenes joined by doors into one scene.

Rules:

* **Members.** Each member is a single-room scene (any kind but ``house``); room ``k`` of the
  house is member ``k`` (``Room(k, member.kind, member.scene_id)``). A member whose
  navigable cells fall apart into several components (ten AI2-THOR floor plans do) is first
  made connected by :func:`link_islands`.
* **Layout.** Members are put on slots of a row (along x or z) or of a two-column grid, in a
  seeded order, then translated by whole cells. Along an axis with one slot a room is centred
  with a jitter of up to ``JITTER`` cells; along an axis with several slots the first slot is
  aligned to its far edge and the others to their near edge (rooms lean towards each other),
  with the same jitter. Each room then slides one cell at a time towards its lower slots
  (at most ``SLIDE_LIMIT`` cells per axis) while at least ``WALL`` wall cells remain between
  its footprint and every placed footprint, diagonals included (Chebyshev distance).
* **Doors.** Rooms on neighbouring slots are joined by one door. A door is a straight run of
  cells along x or z from a navigable cell of one room to a navigable cell of the other, every
  cell between them being a non-navigable footprint cell of the two rooms (holding no instance)
  or a wall cell at least ``WALL`` cells (diagonals included) away from every other room;
  these cells become navigable. Runs of ``DOOR_WIDTH`` neighbouring parallel lines whose wall
  parts touch are preferred, then single lines; a run costs the cells of its longest line,
  and the seeded draw picks one of the cheapest.
  A straight door is used only if it is at most ``STRAIGHT_SLACK`` cells longer than the
  shortest bent corridor through the same cells; otherwise the bent corridor is carved.
* **Choice.** ``LAYOUT_CHOICES`` layouts are drawn, then more (up to ``MAX_ATTEMPTS`` in
  all) until one joins every room; among those that do, the one whose largest door has the
  fewest cells is kept, then the one with the fewest cells per door (ties: the first drawn).
* **Door cells.** Every carved cell that was a wall is recorded as ``Door(i, j, a, b)`` with
  ``a < b``; it joins the footprint and belongs to room ``a`` (the lower room index). Carved
  cells that were footprint keep their room.
* **Objects.** Positions move with their room (rounded to 1e-6 m); ids are rebuilt with
  :func:`~emtp_bench.scenes.model.format_object_id` from the moved position (a suffix such as
  ``|SinkBasin`` is kept), parents are remapped, recorded poses move with the room, and
  interaction poses are recomputed on the whole house (a door may add poses).

Modules: ``rules`` (constants), ``canvas`` (cell arrays, shortest runs), ``islands``,
``layout``, ``doors``, ``objects``, ``compose``.

Units: cells of 0.25 m, ``(i, j)`` with centre ``(0.25 i, 0.25 j)`` m; positions in metres.
"""

from emtp_bench.scenes.house.compose import compose_house, compose_houses
from emtp_bench.scenes.house.doors import door_pairs
from emtp_bench.scenes.house.islands import link_islands
from emtp_bench.scenes.house.rules import DEFAULT_KINDS, ROOM_KINDS, HouseError

__all__ = [
    "DEFAULT_KINDS",
    "ROOM_KINDS",
    "HouseError",
    "compose_house",
    "compose_houses",
    "door_pairs",
    "link_islands",
]
