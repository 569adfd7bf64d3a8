"""``emtp-bench release``: a public copy of a build and its private answer key.

Train (and any split not withheld) is copied byte for byte. Each withheld split keeps only
what an agent may know (:class:`~emtp_bench.records.release.PublicEpisodeRow`):

* every episode gets an opaque id ``<split>-<n>`` and a scene of its own world: the
  build's scene without the instances its mask removed (nothing names them any more: not
  the objects, the ``unreachable`` list nor a ``parent`` field), under an opaque id
  ``<split>-scene-<n>``. Episodes of one task share that scene;
* the numbering follows an HMAC-SHA256 of the build's ids keyed by the sha256 of the
  withheld tables themselves, so it is deterministic but says nothing about tasks or
  masks to whoever lacks the full build;
* ``max_steps`` is the split's largest step limit (the episode's own, ``max(min, factor *
  L)``, would reveal L); the scorer replays each episode to its own limit from the key;
* tasks and demonstrations of the split are not released.

The answer key (:class:`~emtp_bench.records.release.AnswerRow`) holds the goals, L, the
mask and the removed instances, and the build's ids; its sha256 is in the public
manifest. The release is written into a temporary sibling and renamed into place whole.
"""

from __future__ import annotations

import dataclasses
import hashlib
import hmac
import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from emtp_bench.errors import InputError, OutputError
from emtp_bench.io.atomic import atomic_write_text, publish_mode
from emtp_bench.io.manifest import MANIFEST_NAME, Manifest, sha256_file
from emtp_bench.io.parquet import read_table, table_rows, write_records
from emtp_bench.io.stream import part_files
from emtp_bench.pipeline.layout import SPLIT_TABLES
from emtp_bench.pipeline.recipe import SPLIT_NAMES
from emtp_bench.pipeline.validate import validate_dataset
from emtp_bench.records.episode import EpisodeRow
from emtp_bench.records.release import AnswerRow, PublicEpisodeRow
from emtp_bench.release.card import write_card
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.scatter import Move, scatter, scattered_moves
from emtp_bench.scenes.store import read_scenes, write_scenes

DEFAULT_WITHHELD = ("valid_unseen", "test_unseen")
COPIED_FILES = ("rules.json", "recipe.yaml")


@dataclass
class ReleaseReport:
    out: Path
    answers: Path
    answers_sha256: str
    withheld: tuple[str, ...]
    episodes: dict[str, int] = field(default_factory=dict)
    scenes: dict[str, int] = field(default_factory=dict)


def _check_paths(dataset: Path, out: Path, answers: Path) -> None:
    if not (dataset / MANIFEST_NAME).is_file():
        raise InputError(dataset, None, "a built dataset directory (with manifest.json)")
    kind = Manifest.read(dataset).kind
    if kind != "dataset":
        raise InputError(dataset / MANIFEST_NAME, "kind", "a full build ('dataset')", repr(kind))
    out_r, data_r, key_r = out.resolve(), dataset.resolve(), answers.resolve()
    if out_r == data_r or data_r in out_r.parents or out_r in data_r.parents:
        raise OutputError(f"{out}: the release must lie outside the dataset {dataset}")
    if out_r in key_r.parents or key_r.parent == out_r:
        raise OutputError(f"{answers}: the answer key must not lie inside the release {out}")
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise OutputError(f"{out}: exists and is not empty; choose a new --out directory")
    if answers.exists() and answers.is_dir():
        raise OutputError(f"{answers}: is a directory; --answers takes a file name")


def release_secret(dataset: Path, withheld: Sequence[str]) -> bytes:
    """The numbering key: sha256 over the withheld splits' full tables, file by file (a
    partitioned table's parts in order); never published."""
    digest = hashlib.sha256()
    for split in withheld:
        for table in SPLIT_TABLES:
            for path in part_files(dataset / split / f"{table}.parquet"):
                digest.update(sha256_file(path).encode())
    return digest.digest()


def _copy_table(source: Path, target: Path) -> None:
    """Copy a table byte for byte: a Parquet file or a partitioned dataset's directory."""
    if source.is_dir():
        shutil.copytree(source, target)
    else:
        shutil.copy2(source, target)


def _table_path(rel: str) -> str:
    """The table a manifest entry belongs to: a part's partitioned dataset, else itself."""
    parent = rel.rpartition("/")[0]
    return parent if parent.endswith(".parquet") else rel


def _order(secret: bytes, keys: Sequence[str]) -> list[str]:
    """``keys`` sorted by their HMAC-SHA256 under ``secret``."""
    return sorted(keys, key=lambda k: hmac.new(secret, k.encode(), hashlib.sha256).hexdigest())


def variant_scene(
    scene: Scene, removed: frozenset[str], scene_id: str, rooms: dict[str, str]
) -> Scene:
    """``scene`` without the ``removed`` instances, named ``scene_id``, its house members
    renamed by ``rooms``; nothing left names a removed instance (a remaining object lying
    on one lies on the floor, as the simulator already treats it)."""
    objects = tuple(
        dataclasses.replace(o, parent=None) if o.parent in removed else o
        for o in scene.objects
        if o.object_id not in removed
    )
    unreachable = tuple(u for u in scene.unreachable if u not in removed)
    return scene.replace(
        scene_id=scene_id,
        objects=objects,
        unreachable=unreachable,
        rooms=tuple(dataclasses.replace(r, name=rooms.get(r.name, r.name)) for r in scene.rooms),
        members=tuple(rooms[m] for m in scene.members),
    )


def release(
    dataset: Path | str,
    out: Path | str,
    answers: Path | str,
    withhold: Sequence[str] = DEFAULT_WITHHELD,
) -> ReleaseReport:
    """Write the public release of ``dataset`` to ``out`` and its answer key to ``answers``."""
    dataset, out, answers = Path(dataset), Path(out), Path(answers)
    withheld = tuple(s for s in SPLIT_NAMES if s in set(withhold))
    unknown = sorted(set(withhold) - set(SPLIT_NAMES))
    if unknown or not withheld:
        raise InputError("--withhold", None, f"split names among {', '.join(SPLIT_NAMES)}")
    _check_paths(dataset, out, answers)
    validate_dataset(dataset)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.release-", dir=out.parent))
    publish_mode(staging, directory=True)
    try:
        report, key_rows = _write_public(dataset, staging, withheld)
        write_records(AnswerRow, key_rows, answers)
        report.answers = answers
        report.answers_sha256 = sha256_file(answers)
        _finish(dataset, staging, report)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if out.exists():
        out.rmdir()  # checked empty above
    os.replace(staging, out)
    report.out = out
    return report


def _write_public(
    dataset: Path, root: Path, withheld: tuple[str, ...]
) -> tuple[ReleaseReport, list[AnswerRow]]:
    report = ReleaseReport(root, Path(), "", withheld)
    shutil.copytree(dataset / "kb", root / "kb")
    for name in COPIED_FILES:
        shutil.copy2(dataset / name, root / name)
    assignment = json.loads((dataset / "splits.json").read_text(encoding="utf-8"))
    scenes = {s.scene_id: s for s in read_scenes(dataset / "scenes.parquet")}
    public_scenes = [s for s in scenes.values() if assignment.get(s.scene_id) not in withheld]
    public_assignment = {k: v for k, v in assignment.items() if v not in withheld}
    secret = release_secret(dataset, withheld)
    key_rows: list[AnswerRow] = []
    for split in SPLIT_NAMES:
        (root / split).mkdir()
        if split not in withheld:
            for table in SPLIT_TABLES:
                _copy_table(dataset / split / f"{table}.parquet", root / split / f"{table}.parquet")
            report.episodes[split] = table_rows(dataset / split / "episodes.parquet")
            continue
        episodes = [
            EpisodeRow(**r)
            for r in read_table(dataset / split / "episodes.parquet", EpisodeRow).to_pylist()
        ]
        worlds = {json.dumps(_world_key(e)): e for e in episodes}
        world_ids = {
            _world_key(worlds[text]): f"{split}-scene-{n:04d}"
            for n, text in enumerate(_order(secret, sorted(worlds)), start=1)
        }
        base_ids = sorted(k for k, v in assignment.items() if v == split)
        rooms = {
            base: f"{split}-room-{n:04d}"
            for n, base in enumerate(_order(secret, base_ids), start=1)
        }
        public_assignment.update({room: split for room in rooms.values()})
        for (scene_id, removed, moves), new_id in sorted(world_ids.items(), key=lambda kv: kv[1]):
            scattered = scatter(scenes[scene_id], moves)
            variant = variant_scene(scattered, frozenset(removed), new_id, rooms)
            public_scenes.append(variant)
            public_assignment[new_id] = split
        limit = max((e.max_steps for e in episodes), default=0)
        by_id = {e.episode_id: e for e in episodes}
        public_rows = []
        for n, source_id in enumerate(_order(secret, sorted(by_id)), start=1):
            e = by_id[source_id]
            public_id = f"{split}-{n:05d}"
            world_id = world_ids[_world_key(e)]
            public_rows.append(
                PublicEpisodeRow(
                    episode_id=public_id,
                    scene_id=world_id,
                    split=split,
                    setting=e.setting,
                    task_type=e.task_type,
                    instruction=e.instruction,
                    n_agents=e.n_agents,
                    starts=e.starts,
                    max_steps=limit,
                )
            )
            key_rows.append(
                AnswerRow(
                    episode_id=public_id,
                    split=split,
                    source_episode_id=e.episode_id,
                    task_id=e.task_id,
                    source_scene_id=e.scene_id,
                    mask_level=e.mask_level,
                    removed_objects=sorted(e.removed_objects),
                    goal=e.goal,
                    lenient_goal=e.lenient_goal,
                    max_steps=e.max_steps,
                    expert_steps=e.expert_steps,
                    expert_lower_bound=e.expert_lower_bound,
                    expert_actions=e.expert_actions,
                )
            )
        write_records(PublicEpisodeRow, public_rows, root / split / "episodes.parquet")
        report.episodes[split] = len(public_rows)
        report.scenes[split] = len(world_ids)
    write_scenes(public_scenes, root / "scenes.parquet")
    atomic_write_text(
        root / "splits.json", json.dumps(dict(sorted(public_assignment.items())), indent=1) + "\n"
    )
    key_rows.sort(key=lambda r: r.episode_id)
    return report, key_rows


def _world_key(episode: EpisodeRow) -> tuple[str, tuple[str, ...], tuple[Move, ...]]:
    """The world an episode runs in: its scene, the instances its mask removed and the
    moves that scattered its objects (Type IV)."""
    return (
        episode.scene_id,
        tuple(sorted(episode.removed_objects)),
        scattered_moves(episode.scattered),
    )


def _finish(dataset: Path, root: Path, report: ReleaseReport) -> None:
    """The public manifest (with the key's sha256) and the dataset card."""
    source = Manifest.read(dataset)
    manifest = Manifest(kind="release")
    regenerated = {"scenes.parquet", "splits.json"} | {
        f"{s}/{t}.parquet" for s in report.withheld for t in SPLIT_TABLES
    }
    for rel, entry in sorted(source.files.items()):
        if _table_path(rel) not in regenerated and rel != "README.md":
            manifest.add(root, root / rel, entry.get("rows"))
    manifest.add(root, root / "scenes.parquet", read_table(root / "scenes.parquet").num_rows)
    manifest.add(root, root / "splits.json", None)
    for split in report.withheld:
        manifest.add(root, root / split / "episodes.parquet", report.episodes[split])
    kept = ("recipe", "recipe_version", "recipe_hash", "seed", "kb_manifest_sha256")
    manifest.provenance = {
        **{k: source.provenance[k] for k in kept if k in source.provenance},
        "source_manifest_sha256": sha256_file(dataset / MANIFEST_NAME),
        "answers_sha256": report.answers_sha256,
        "withheld": list(report.withheld),
        "episodes": dict(sorted(report.episodes.items())),
        "withheld_scenes": dict(sorted(report.scenes.items())),
    }
    card = write_card(root, manifest)
    manifest.add(root, card, None)
    manifest.write(root)
