"""Short names of objects and rooms in the text view.

An object is named by its type in lower case and its rank among the scene's instances of
that type (scene order, from 1): ``countertop 2``, ``apple 1``. A room is named by its kind
with the underscore spelled as a space, numbered only when a scene has several of one kind:
``kitchen``, ``living room``, ``bedroom 2``. Names never change during an episode.
"""

from __future__ import annotations

from collections.abc import Sequence


def type_word(object_type: str) -> str:
    """The text word of an object type: ``CounterTop`` -> ``countertop``."""
    return object_type.lower()


def object_names(types: Sequence[str]) -> tuple[str, ...]:
    """The short name of every object, in scene order."""
    seen: dict[str, int] = {}
    out = []
    for t in types:
        n = seen.get(t, 0) + 1
        seen[t] = n
        out.append(f"{type_word(t)} {n}")
    return tuple(out)


def room_names(kinds: Sequence[str]) -> tuple[str, ...]:
    """The name of every room (kinds in room order), numbered when a kind repeats."""
    total: dict[str, int] = {}
    for k in kinds:
        total[k] = total.get(k, 0) + 1
    seen: dict[str, int] = {}
    out = []
    for k in kinds:
        word = k.replace("_", " ")
        if total[k] > 1:
            seen[k] = seen.get(k, 0) + 1
            word = f"{word} {seen[k]}"
        out.append(word)
    return tuple(out)
