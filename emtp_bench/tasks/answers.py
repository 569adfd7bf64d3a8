"""The graded ground truth of an implicit slot in one scene.

For an (action, object) and a scene, every candidate receptacle type present gets the
knowledge base's grade in the room kind where it stands; in a house, where a type may stand
in several rooms, the weakest of those grades, since a goal accepts every instance of an
accepted type wherever it stands. The *accepted* types are the acceptable ones (grade >=
0.5, not vetoed); they are ordered by evidence, (grade, ALFRED count, prior), and types
with equal evidence form one *tie group*, never split by name. The first group is the
reference answer. For Type II the grade of a type is the lower of the two objects' grades,
and it is acceptable only when it is acceptable for both.

A Sink and its SinkBasin (a Bathtub and its BathtubBasin) are one fixture: graded under the
basin's name, and every type of the fixture present is accepted with that grade (for heat,
cool and clean only the basin, which is what performs the action).

A slot's candidate entry depends only on the KB and (action, objects, receptacle, room
kinds), so :func:`candidates` remembers each one per KB (:func:`kb_memo`), and the scenes
and mask levels of a build look each up once.
"""

from __future__ import annotations

import weakref
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from emtp_bench.kb.store import Graded, KnowledgeBase
from emtp_bench.scenes.fixtures import BASIN_OF, fixture_of
from emtp_bench.scenes.model import Scene

EvidenceKey = tuple[float, int, bool]
PROCESSING = ("heat", "cool", "clean")


@dataclass(frozen=True)
class Candidate:
    """A present candidate type (canonical fixture name) with its evidence in this scene."""

    receptacle: str
    grade: float
    acceptable: bool
    plausible: bool  # some evidence and no human veto: what the lenient goal accepts
    key: EvidenceKey


def present_receptacles(
    scene: Scene, removed: Iterable[str] = (), action: str | None = None
) -> dict[str, set[str]]:
    """Canonical receptacle type -> room kinds holding a reachable instance of it. For heat,
    cool and clean only a fixture's basin counts (a Sink without its SinkBasin cleans
    nothing)."""
    gone = set(removed) | set(scene.unreachable)
    kinds = {room.room: room.kind for room in scene.rooms}
    wholes = set(BASIN_OF.values()) if action in PROCESSING else set()
    out: dict[str, set[str]] = defaultdict(set)
    for o in scene.objects:
        if o.receptacle and o.poses and o.object_id not in gone and o.type not in wholes:
            out[fixture_of(o.type)].add(kinds.get(o.room, scene.kind))
    return dict(out)


def present_types(scene: Scene, removed: Iterable[str] = ()) -> set[str]:
    """Every receptacle type (not canonical) with a reachable instance left."""
    gone = set(removed) | set(scene.unreachable)
    return {o.type for o in scene.objects if o.receptacle and o.poses and o.object_id not in gone}


def _weakest_in_rooms(
    kb: KnowledgeBase, action: str, obj: str, receptacle: str, rooms
) -> Graded | None:
    """The weakest entry over the room kinds where the type stands (None if one has none)."""
    entries = [kb.grade_table(action, obj, room).get(receptacle) for room in sorted(rooms)]
    if not entries or any(e is None for e in entries):
        return None
    return min(entries, key=lambda e: e.key)


_MEMOS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def kb_memo(kb: KnowledgeBase, name: str) -> dict:
    """A dict for results that depend only on ``kb`` and their key, kept as long as ``kb``."""
    memos = _MEMOS.get(kb)
    if memos is None:
        memos = _MEMOS[kb] = {}
    return memos.setdefault(name, {})


def _weakest_table(kb: KnowledgeBase, action: str, obj: str, rooms: frozenset) -> dict[str, Graded]:
    """Receptacle type -> :func:`_weakest_in_rooms` for every type graded in all of
    ``rooms`` (remembered per KB)."""
    memo = kb_memo(kb, "weakest")
    key = (action, obj, rooms)
    found = memo.get(key)
    if found is None:
        graded = set.intersection(*(set(kb.grade_table(action, obj, r)) for r in rooms or [""]))
        found = memo[key] = {
            r: entry
            for r in sorted(graded)
            if (entry := _weakest_in_rooms(kb, action, obj, r, rooms)) is not None
        }
    return found


def _slot_table(
    kb: KnowledgeBase, action: str, objects: tuple[str, ...], rooms: frozenset
) -> dict[str, Candidate]:
    """Receptacle type -> the slot's candidate entry for a type standing in room kinds
    ``rooms``, for every type each object has a grade for there (remembered per KB)."""
    memo = kb_memo(kb, "slot")
    key = (action, objects, rooms)
    found = memo.get(key)
    if found is not None:
        return found
    tables = [_weakest_table(kb, action, obj, rooms) for obj in objects]
    found = {}
    for receptacle in tables[0] if tables else ():
        entries = [t.get(receptacle) for t in tables]
        if any(e is None for e in entries):
            continue
        weakest = min(entries, key=lambda e: e.key)
        found[receptacle] = Candidate(
            receptacle,
            weakest.grade,
            all(e.acceptable for e in entries),
            all(e.grade > 0 for e in entries),
            (weakest.grade, min(e.alfred_count for e in entries), weakest.prior),
        )
    memo[key] = found
    return found


Prepared = tuple[tuple[frozenset, tuple[str, ...]], ...]


def prepare(present: dict[str, set[str]]) -> Prepared:
    """``present`` (:func:`present_receptacles`) grouped by room kinds: ``(rooms, types
    standing in exactly those kinds)``, for :func:`ranked_candidates`."""
    groups: dict[frozenset, list[str]] = {}
    for receptacle, rooms in present.items():
        groups.setdefault(frozenset(rooms), []).append(receptacle)
    return tuple((rooms, tuple(types)) for rooms, types in groups.items())


def candidates(
    kb: KnowledgeBase, action: str, objects: Sequence[str], present: dict[str, set[str]]
) -> list[Candidate]:
    """Present candidates of the slot, best evidence first (names order equal evidence)."""
    return ranked_candidates(kb, action, objects, prepare(present))


def ranked_candidates(
    kb: KnowledgeBase, action: str, objects: Sequence[str], present: Prepared
) -> list[Candidate]:
    """:func:`candidates` of a :func:`prepare`-d ``present``, as a scene's slots share it."""
    objects = tuple(objects)
    out = []
    for rooms, types in present:
        table = _slot_table(kb, action, objects, rooms)
        for receptacle in types:
            found = table.get(receptacle)
            if found is not None and receptacle not in objects:
                out.append(found)
    return sorted(out, key=_evidence_order)


def _evidence_order(c: Candidate) -> tuple:
    return (-c.key[0], -c.key[1], -c.key[2], c.receptacle)


def accepted(cands: Sequence[Candidate]) -> list[Candidate]:
    return [c for c in cands if c.acceptable]


def tie_groups(cands: Sequence[Candidate]) -> list[tuple[str, ...]]:
    """Consecutive candidates with equal evidence, as groups of receptacle types."""
    groups: list[list[str]] = []
    last = None
    for c in cands:
        if c.key != last:
            groups.append([])
            last = c.key
        groups[-1].append(c.receptacle)
    return [tuple(g) for g in groups]


def expand_fixtures(
    cands: Sequence[Candidate], types_present: set[str]
) -> tuple[tuple[str, ...], tuple[float, ...]]:
    """(types, grades) of ``cands`` with every present type of each fixture, in order."""
    types: list[str] = []
    grades: list[float] = []
    for c in cands:
        for t in sorted(t for t in types_present if fixture_of(t) == c.receptacle):
            types.append(t)
            grades.append(c.grade)
    return tuple(types), tuple(grades)
