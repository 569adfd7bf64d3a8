"""What an agent (or, in centralized mode, the team) has perceived: the objects it has
seen, their types, and the cells it has explored."""

from __future__ import annotations

import numpy as np


class Memory:
    """``known[k]``: object ``k`` has been seen; ``types``: the types seen; ``explored[c]``:
        cell ``c`` was observed from a pose the agent stood in (``room_seen[r]``: how many of
    room ``r``'s; ``open_rooms``: the rooms with cells left to explore). ``version`` and
        ``explored_version`` count the changes of each (they key the text caches)."""

    def __init__(self, n_objects: int, cell_room: np.ndarray, room_cells: list[int]):
        self.known = np.zeros(n_objects, dtype=bool)
        self.explored = np.zeros(len(cell_room), dtype=bool)
        self.cell_room = cell_room
        self.room_cells = room_cells
        self.room_seen = [0] * len(room_cells)  # explored cells per room
        self.open_rooms = tuple(r for r, n in enumerate(room_cells) if n > 0)
        self.types: set[str] = set()
        self.order: list[int] = []  # objects in the order first seen
        self.version = 0
        self.explored_version = 0

    def see(self, visible: np.ndarray, view_row: np.ndarray, types: tuple[str, ...]) -> None:
        new = visible & ~self.known
        if new.any():
            for k in np.flatnonzero(new).tolist():
                self.order.append(k)
                self.types.add(types[k])
            self.known |= new
            self.version += 1
        fresh = view_row & ~self.explored
        if fresh.any():
            self.explored |= fresh
            self.explored_version += 1
            counts = np.bincount(self.cell_room[fresh], minlength=len(self.room_seen))
            for r, count in enumerate(counts.tolist()):
                self.room_seen[r] += count
            self.open_rooms = tuple(
                r for r, n in enumerate(self.room_cells) if self.room_seen[r] < n
            )
