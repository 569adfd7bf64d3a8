"""Check a built dataset or a public release: every file fact of the manifest (sha256,
size, rows, schema fingerprint) and every provenance figure that can be recomputed (recipe
name, version, hash and seed from the copied recipe, the KB manifest's sha256, scenes, tasks
and episodes per split), tables against their schemas, demonstrations against episodes, and
no scene in two splits. A release's withheld splits hold only public episodes (no tasks, no
demonstrations). Every problem is collected, names the field that differs, and is reported
at once."""

from __future__ import annotations

import json
from pathlib import Path

from emtp_bench.errors import EmtpError
from emtp_bench.io.manifest import MANIFEST_NAME, Manifest, sha256_file
from emtp_bench.io.parquet import read_table
from emtp_bench.pipeline.layout import SPLIT_TABLES
from emtp_bench.pipeline.recipe import SPLIT_NAMES, load_recipe
from emtp_bench.pipeline.splits import check_leakage
from emtp_bench.records.episode import DemonstrationRow, EpisodeRow
from emtp_bench.records.release import PublicEpisodeRow
from emtp_bench.records.scene import SceneRow
from emtp_bench.records.task import TaskRow
from emtp_bench.scenes.model import Scene

TABLE_TYPES = {"tasks": TaskRow, "episodes": EpisodeRow, "demonstrations": DemonstrationRow}


class DatasetInvalid(EmtpError):
    def __init__(self, directory: Path, problems: list[str]):
        self.problems = problems
        super().__init__(
            f"{directory}: {len(problems)} problem(s):\n  " + "\n  ".join(problems[:30])
        )


def _read(path: Path, cls, problems: list[str]):
    try:
        return read_table(path, cls)
    except EmtpError as exc:
        problems.append(str(exc))
        return None


def _public_split(directory: Path, split: str, problems: list[str]):
    """A release's withheld split: public episodes only."""
    for name in ("tasks", "demonstrations"):
        if (directory / split / f"{name}.parquet").exists():
            problems.append(f"{split}/{name}.parquet: a withheld split must not ship its {name}")
    return _read(directory / split / "episodes.parquet", PublicEpisodeRow, problems)


def validate_dataset(directory: Path) -> int:
    """Number of files checked; raise :class:`DatasetInvalid` listing every problem."""
    directory = Path(directory)
    manifest = Manifest.read(directory)
    problems = manifest.verify(directory)
    withheld = set(manifest.provenance.get("withheld", [])) if manifest.kind == "release" else set()
    scenes = _read(directory / "scenes.parquet", SceneRow, problems)
    episode_scenes: dict[str, set[str]] = {}
    counted: dict[str, dict[str, int]] = {"tasks": {}, "episodes": {}, "scenes": {}}
    for split in SPLIT_NAMES:
        if split in withheld:
            public = _public_split(directory, split, problems)
            if public is not None:
                episode_scenes[split] = set(public.column("scene_id").to_pylist())
            continue
        tables = {
            name: _read(directory / split / f"{name}.parquet", TABLE_TYPES[name], problems)
            for name in SPLIT_TABLES
        }
        for name in ("tasks", "episodes"):
            if tables[name] is not None:
                counted[name][split] = tables[name].num_rows
        episodes, demos = tables["episodes"], tables["demonstrations"]
        if episodes is not None and demos is not None:
            eps = episodes.column("episode_id").to_pylist()
            shown = demos.column("episode_id").to_pylist()
            if sorted(eps) != sorted(shown):
                problems.append(f"{split}: episodes and demonstrations list different episode ids")
        if episodes is not None:
            episode_scenes[split] = set(episodes.column("scene_id").to_pylist())
    try:
        assignment = json.loads((directory / "splits.json").read_text(encoding="utf-8"))
        if not isinstance(assignment, dict):
            raise ValueError("not an object of scene id -> split")
    except (OSError, ValueError) as exc:
        problems.append(f"{directory / 'splits.json'}: expected scene id -> split JSON ({exc})")
        assignment = None
    if assignment is not None:
        for split in SPLIT_NAMES:
            counted["scenes"][split] = sum(1 for s in assignment.values() if s == split)
    problems += provenance_problems(directory, manifest, counted)
    if assignment is not None and scenes is not None:
        houses = [Scene.from_row(r) for r in scenes.to_pylist() if r["members"]]
        try:
            check_leakage(assignment, houses)
        except EmtpError as exc:
            problems.append(str(exc))
    if assignment is not None:
        for split, scene_ids in episode_scenes.items():
            for scene_id in sorted(scene_ids):
                if assignment.get(scene_id) != split:
                    problems.append(
                        f"{split}: episode scene {scene_id} belongs to {assignment.get(scene_id)}"
                    )
    if scenes is not None:
        known = set(scenes.column("scene_id").to_pylist())
        for split, scene_ids in episode_scenes.items():
            for scene_id in sorted(scene_ids - known):
                problems.append(f"{split}: episode scene {scene_id} is not in scenes.parquet")
    if problems:
        raise DatasetInvalid(directory, problems)
    return len(manifest.files)


def provenance_problems(
    directory: Path, manifest: Manifest, counted: dict[str, dict[str, int]]
) -> list[str]:
    """Provenance figures of the manifest that differ from what the dataset holds."""
    where = f"{MANIFEST_NAME}: provenance field"
    recorded = manifest.provenance
    problems = []
    for figure, per_split in counted.items():
        for split, value in sorted(per_split.items()):
            claimed = recorded.get(figure, {}).get(split)
            if claimed is not None and claimed != value:
                source = "splits.json" if figure == "scenes" else f"{split}/{figure}.parquet"
                problems.append(
                    f"{where} '{figure}.{split}' is {claimed}, the dataset has {value} ({source})"
                )
    kb_manifest = directory / "kb" / MANIFEST_NAME
    if (
        "kb_manifest_sha256" in recorded
        and kb_manifest.is_file()
        and recorded["kb_manifest_sha256"] != sha256_file(kb_manifest)
    ):
        problems.append(f"{where} 'kb_manifest_sha256' differs from kb/{MANIFEST_NAME}")
    recipe_path = directory / "recipe.yaml"
    if recipe_path.is_file():
        try:
            recipe = load_recipe(recipe_path)
        except EmtpError as exc:
            return [*problems, str(exc)]
        for key, value in (
            ("recipe", recipe.name),
            ("recipe_version", recipe.version),
            ("recipe_hash", recipe.hash),
            ("seed", recipe.seed),
        ):
            if key in recorded and recorded[key] != value:
                problems.append(
                    f"{where} '{key}' is {recorded[key]!r}, recipe.yaml gives {value!r}"
                )
    return problems
