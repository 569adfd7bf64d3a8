"""The ground truth of a built dataset, measured: what people think of the answers, ties,
how many acceptable receptacles each task offers, masking, scene coverage and leakage.

Figures (tasks that have at least one episode, per split and overall):

* ``put_with_people``: put tasks (Types I, II, IV) whose objects Housekeep's annotators
  judged in a room kind of the scene; of those, ``put_approved`` is the share whose every
  reference answer (each object's own for Type IV) has ``correct >= annotators / 2`` in
  every room kind where it stands, and ``put_implausible`` the share with a reference
  answer people veto in a room kind where it stands (must be 0);
* ``tied``: share of tasks whose reference answer holds several fixtures (equal evidence);
* ``acceptable_present``: distribution of the number of acceptable types present;
* ``by_level``: tasks per mask level; ``dropped``: masked variants dropped, by reason;
* ``kinds_without_episodes``: scenes, per room kind and split, that got no episode;
* ``leaked_floor_plans``: floor plans the KB was mined from that are not train scenes.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from emtp_bench.errors import InputError
from emtp_bench.io.manifest import Manifest
from emtp_bench.io.parquet import read_frame
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.pipeline.recipe import SPLIT_NAMES
from emtp_bench.scenes.fixtures import fixture_of
from emtp_bench.scenes.store import read_scenes


@dataclass
class SplitAudit:
    tasks: int = 0
    put_tasks: int = 0
    put_with_people: int = 0
    put_approved: int = 0
    put_implausible: int = 0
    tied: int = 0
    acceptable_present: Counter = field(default_factory=Counter)
    by_level: Counter = field(default_factory=Counter)
    answers: Counter = field(default_factory=Counter)  # (action, object, answer) -> tasks
    scenes_without_episodes: dict[str, list[str]] = field(default_factory=dict)

    def share(self, part: int, whole: int) -> float:
        return part / whole if whole else 0.0


@dataclass
class Audit:
    splits: dict[str, SplitAudit]
    dropped: dict[str, int]
    leaked_floor_plans: list[str]


def _room_kinds(scenes) -> dict[str, dict[str, set[str]]]:
    """scene id -> receptacle fixture -> room kinds where an instance stands."""
    out: dict[str, dict[str, set[str]]] = {}
    for scene in scenes:
        kinds = {room.room: room.kind for room in scene.rooms}
        per: dict[str, set[str]] = {}
        for o in scene.objects:
            if o.receptacle:
                per.setdefault(fixture_of(o.type), set()).add(kinds.get(o.room, scene.kind))
        out[scene.scene_id] = per
    return out


def _people(kb: KnowledgeBase, obj: str, receptacle: str, kinds: set[str]) -> str | None:
    """'vetoed' if people veto (put, obj, receptacle) in any room kind of ``kinds`` where
    it stands, else 'approved' if at least half approve in every such room kind, else
    'judged'; None if no annotator judged the object there."""
    verdicts = set()
    for kind in kinds:
        entry = kb.grade_table("put", obj, kind).get(fixture_of(receptacle))
        if entry is None or not kb.judged_by_people(obj, kind):
            continue
        if entry.decided_by == "implausible":
            verdicts.add("vetoed")
        elif entry.decided_by == "housekeep" and entry.grade >= 0.5:
            verdicts.add("approved")
        else:
            verdicts.add("judged")
    for verdict in ("vetoed", "judged", "approved"):
        if verdict in verdicts:
            return verdict
    return None


def audit_split(
    kb: KnowledgeBase, tasks: pd.DataFrame, episodes: pd.DataFrame, rooms, scene_kind
) -> SplitAudit:
    out = SplitAudit()
    with_episodes = set(episodes["task_id"])
    for row in tasks.itertuples(index=False):
        if row.task_id not in with_episodes:
            continue
        out.tasks += 1
        out.by_level[int(row.mask_level)] += 1
        out.acceptable_present[int(row.acceptable_present)] += 1
        fixtures = {fixture_of(a) for a in row.answers}
        out.tied += len(fixtures) > 1
        for obj in row.objects:
            out.answers[(row.action, obj, "+".join(sorted(fixtures)))] += 1
        if row.action != "put" or row.task_type == "III":
            continue
        out.put_tasks += 1
        if row.task_type == "IV":  # each object with its own reference answer
            answers = row.object_answers
            pairs = [(o, fixture_of(a)) for o, a in zip(row.objects, answers, strict=True)]
        else:
            pairs = [(obj, answer) for obj in row.objects for answer in fixtures]
        verdicts = [
            _people(kb, obj, answer, rooms[row.scene_id].get(answer, set()))
            for obj, answer in pairs
        ]
        if any(v is None for v in verdicts):
            continue
        out.put_with_people += 1
        out.put_approved += all(v == "approved" for v in verdicts)
        out.put_implausible += any(v == "vetoed" for v in verdicts)
    scenes_with = set(episodes["scene_id"])
    for scene_id in sorted(set(tasks["scene_id"]) | set(scene_kind)):
        if scene_id not in scenes_with and scene_id in scene_kind:
            out.scenes_without_episodes.setdefault(scene_kind[scene_id], []).append(scene_id)
    return out


def audit(dataset: Path) -> Audit:
    """Audit a built dataset directory (``out/<recipe>``)."""
    dataset = Path(dataset)
    if Manifest.read(dataset).kind == "release":
        raise InputError(
            dataset, None, "a full build (a release withholds the answers the audit measures)"
        )
    kb = KnowledgeBase.load(dataset / "kb")
    scenes = read_scenes(dataset / "scenes.parquet")
    assignment = json.loads((dataset / "splits.json").read_text(encoding="utf-8"))
    rooms = _room_kinds(scenes)
    splits = {}
    for split in SPLIT_NAMES:
        kinds = {s.scene_id: s.kind for s in scenes if assignment.get(s.scene_id) == split}
        tasks = read_frame(dataset / split / "tasks.parquet")
        episodes = read_frame(dataset / split / "episodes.parquet")
        splits[split] = audit_split(kb, tasks, episodes, rooms, kinds)
    provenance = Manifest.read(dataset).provenance
    mined = Manifest.read(dataset / "kb").provenance.get("floor_plans_mined", [])
    train = {s for s, split in assignment.items() if split == "train"}
    thor = {s for s in assignment if s.startswith("FloorPlan")}
    leaked = sorted(p for p in mined if p in thor and p not in train)
    if not thor:  # procedural builds: held-out floor plans of the project's fixed split
        from emtp_bench.pipeline.build import fixed_train_floor_plans

        leaked = sorted(set(mined) - fixed_train_floor_plans())
    return Audit(splits, dict(provenance.get("tasks_dropped", {})), leaked)
