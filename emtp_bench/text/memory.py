"""What an agent (or, in centralized mode, the team) has perceived: the objects it has
seen, their types, and the cells it has explored."""

from __future__ import annotations

import numpy as np


class Memory:
    """``known[k]``: object ``k`` has been seen; ``types``: the types seen; ``explored[c]``:
    cell ``c`` was observed from a pose the agent stood in."""

    def __init__(self, n_objects: int, n_cells: int):
        self.known = np.zeros(n_objects, dtype=bool)
        self.explored = np.zeros(n_cells, dtype=bool)
        self.types: set[str] = set()
        self.order: list[int] = []  # objects in the order first seen

    def see(self, visible: np.ndarray, view_row: np.ndarray, types: tuple[str, ...]) -> None:
        new = visible & ~self.known
        if new.any():
            for k in np.flatnonzero(new).tolist():
                self.order.append(k)
                self.types.add(types[k])
            self.known |= new
        self.explored |= view_row
