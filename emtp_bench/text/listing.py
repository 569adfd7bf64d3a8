"""The growing parts of an observation, kept up to date incrementally: the known objects'
descriptions and the ``go to`` / ``pick up`` commands, in the order the objects were first
seen. New sightings are appended (the cost is that of the new objects); a change of the
object facts (a pick-up, a put, a processed object) rebuilds them once."""

from __future__ import annotations

from typing import TYPE_CHECKING

from emtp_bench.text.memory import Memory

if TYPE_CHECKING:
    from emtp_bench.text.env import TextEnv


def _join(block: str, items: list[str]) -> str:
    if not items:
        return block
    tail = "; ".join(items)
    return f"{block}; {tail}" if block else tail


class Listing:
    """For one memory (an agent's, or the team's with ``viewer`` -1): ``known`` (object
    descriptions), ``go`` and ``pick`` (command texts) as lists and as '; '-joined blocks."""

    def __init__(self, env: TextEnv, memory: Memory, viewer: int):
        self.env = env
        self.memory = memory
        self.viewer = viewer
        self.facts = -1
        self.seen = 0  # objects of memory.order taken in
        self.known: list[str] = []
        self.go: list[str] = []
        self.pick: list[str] = []
        self.known_block = self.go_block = self.pick_block = ""

    def update(self) -> Listing:
        env = self.env
        order = self.memory.order
        if env.facts_version != self.facts:
            self.facts = env.facts_version
            self.seen = 0
            self.known, self.go, self.pick = [], [], []
            self.known_block = self.go_block = self.pick_block = ""
        if len(order) == self.seen:
            return self
        new = order[self.seen :]
        self.seen = len(order)
        tables = env.text
        moved = env.displaced_set()
        free = env.free_list()
        starts = tables.start_list
        if moved:
            known = [starts[k] if k not in moved else env.describe(k, self.viewer) for k in new]
        else:
            known = [starts[k] for k in new]
        go_texts, pick_texts = tables.go_list, tables.pick_list
        go = [go_texts[k] for k in new if free[k]]
        pick = [pick_texts[k] for k in new if free[k] and pick_texts[k] is not None]
        self.known += known
        self.go += go
        self.pick += pick
        self.known_block = _join(self.known_block, known)
        self.go_block = _join(self.go_block, go)
        self.pick_block = _join(self.pick_block, pick)
        return self
