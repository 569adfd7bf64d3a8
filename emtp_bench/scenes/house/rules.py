"""The house composer's constants (cells and counts; see :mod:`emtp_bench.scenes.house`) and
its error."""

from __future__ import annotations

from emtp_bench.errors import EmtpError
from emtp_bench.scenes.model import SCENE_KINDS

WALL = 1  # cells: least wall thickness between two rooms' footprints (diagonals included)
DOOR_WIDTH = 2  # cells: preferred width of a door
JITTER = 2  # cells: largest random shift of a room inside its slot
SLIDE_LIMIT = 8  # cells: farthest a room slides towards its neighbours, per axis
STRAIGHT_SLACK = 2  # cells: a straight door may be this much longer than a bent corridor
LAYOUT_CHOICES = 4  # layouts drawn; the one with the smallest doors is kept
MAX_ATTEMPTS = 12  # layouts drawn at most while none joins every room
ROOM_KINDS = tuple(k for k in SCENE_KINDS if k != "house")
DEFAULT_KINDS = ("kitchen", "living_room", "bedroom", "bathroom")


class HouseError(EmtpError):
    """Rooms cannot be composed into a house (bad members or no layout found)."""
