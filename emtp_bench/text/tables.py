"""Text tables of a compiled world, shared by its episodes: object names, the static
command texts (``go to``/``pick up`` per object, what each object can be put in or
processed with), each object's description where it starts, and the key of every command
text listed so far."""

from __future__ import annotations

import weakref

import numpy as np

from emtp_bench.sim.rules import THROW_RECEPTACLE
from emtp_bench.sim.world import World
from emtp_bench.tasks.spec import preposition
from emtp_bench.text.commands import parse
from emtp_bench.text.names import object_names

_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _objects(texts: list[str]) -> np.ndarray:
    out = np.empty(len(texts), dtype=object)
    out[:] = texts
    return out


class WorldText:
    """See the module docstring; ``key_of`` maps a listed command text to its key."""

    def __init__(self, world: World):
        self.world = world
        names = object_names(world.types)
        self.names = names
        self.preps = tuple(preposition(t) for t in world.types)
        self.name_array = _objects(list(names))
        self.start_sights: dict[int, str] = {}  # pose -> "You see: ..." while nothing moved
        self.go = _objects([f"go to {n}" for n in names])
        self.pick = _objects([f"pick up {n}" for n in names])
        self.pickupable = np.array(world.pickupable, dtype=bool)
        self.key_of: dict[str, tuple] = {
            t: parse(t).key for t in ("continue", "explore", "wait", "stop")
        }
        for k, n in enumerate(names):
            self.key_of[self.go[k]] = ("go", n, "", "")
            self.key_of[self.pick[k]] = ("pick", n, "", "")
        starts = []
        for k, n in enumerate(names):
            p = world.initial_parent[k]
            starts.append(f"{n} ({self.preps[p]} {names[p]})" if p >= 0 else n)
        self.start_descriptions = _objects(starts)
        self.start_list: list[str] = starts
        self.go_list: list[str] = self.go.tolist()
        self.pick_list: list[str | None] = [
            t if world.pickupable[k] else None for k, t in enumerate(self.pick.tolist())
        ]
        self._by_type: dict[str, tuple[np.ndarray, list[tuple[str, ...]], list[bool]]] = {}
        self._held: dict[int, tuple[np.ndarray, list[list[str]], list[bool]]] = {}

    def register(self, text: str) -> str:
        """Remember the key of a command text made on the fly."""
        if text not in self.key_of:
            self.key_of[text] = parse(text).key
        return text

    def _targets(self, held_type: str):
        """Receptacles that take or process ``held_type``: indices, verbs, garbage cans."""
        found = self._by_type.get(held_type)
        if found is None:
            w = self.world
            rules = w.rules
            index, verbs, garbage = [], [], []
            for k, rtype in enumerate(w.types):
                vs = []
                accepts = w.receptacle[k] and rules.accepts(rtype, held_type)
                if accepts:
                    vs.append("put")
                vs += [v for v in ("heat", "cool", "clean") if rules.performs(v, rtype, held_type)]
                if vs:
                    index.append(k)
                    verbs.append(tuple(vs))
                    garbage.append(bool(accepts and rtype == THROW_RECEPTACLE))
            found = (np.array(index, dtype=np.int64), verbs, garbage)
            self._by_type[held_type] = found
        return found

    def held_items(self, held: int) -> tuple[np.ndarray, list[list[str]], list[bool]]:
        """For object ``held`` in hand: the receptacles' indices, each one's command texts
        (put, heat, cool, clean) and whether it is a garbage can."""
        found = self._held.get(held)
        if found is None:
            index, verbs, garbage = self._targets(self.world.types[held])
            h = self.names[held]
            texts = []
            for k, vs in zip(index.tolist(), verbs, strict=True):
                name = self.names[k]
                ts = []
                for v in vs:
                    text = (
                        f"put {h} {self.preps[k]} {name}" if v == "put" else f"{v} {h} with {name}"
                    )
                    self.key_of[text] = (v, h, name, "")
                    ts.append(text)
                texts.append(ts)
            found = (index, texts, garbage)
            self._held[held] = found
        return found


def world_text(world: World) -> WorldText:
    """The (cached) text tables of a compiled world."""
    tables = _CACHE.get(world)
    if tables is None:
        tables = WorldText(world)
        _CACHE[world] = tables
    return tables
