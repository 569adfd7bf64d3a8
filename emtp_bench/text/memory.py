"""What an agent (or, in centralized mode, the team) has perceived: the objects it has
seen, their types, and the cells it has explored."""

from __future__ import annotations

import numpy as np


class Memory:
    """``known[k]``: object ``k`` has been seen; ``types``: the types seen; ``explored[c]``:
        cell ``c`` was observed from a pose the agent stood in (``room_seen[r]``: how many of
    room ``r``'s). ``version`` and
        ``explored_version`` count the changes of each (they key the text caches)."""

    def __init__(self, n_objects: int, cell_room: np.ndarray, n_rooms: int):
        self.known = np.zeros(n_objects, dtype=bool)
        self.explored = np.zeros(len(cell_room), dtype=bool)
        self.cell_room = cell_room
        self.room_seen = [0] * n_rooms  # explored cells per room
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
            for r, count in enumerate(
                np.bincount(self.cell_room[fresh], minlength=len(self.room_seen))
            ):
                self.room_seen[r] += int(count)
