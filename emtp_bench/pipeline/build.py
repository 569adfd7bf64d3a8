"""``emtp-bench build``: recipe -> KB -> scenes -> splits -> houses -> tasks -> episodes.

Work after the scene stage is split per scene, so it runs in ``workers`` processes with
the same result as one. Everything is written into a temporary sibling directory that
replaces ``OUT/<recipe>`` only when the whole build has succeeded; a killed build leaves
no partial table behind.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc

from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.episodes.build import EpisodeConfig, EpisodeReport, episodes_for_scene
from emtp_bench.errors import EmtpError, InputError, OutputError
from emtp_bench.io.atomic import atomic_write_text, publish_mode
from emtp_bench.io.manifest import MANIFEST_NAME, Manifest
from emtp_bench.io.parquet import write_table
from emtp_bench.kb.store import KnowledgeBase, bundled_dir
from emtp_bench.pipeline.recipe import SPLIT_NAMES, Recipe
from emtp_bench.pipeline.splits import check_leakage, file_splits, proportional_splits
from emtp_bench.processes import worker_pool
from emtp_bench.records.episode import DemonstrationRow, EpisodeRow
from emtp_bench.records.task import TaskRow
from emtp_bench.release.card import write_card
from emtp_bench.resources import DATA_DIRS, shipped_file
from emtp_bench.rng import make_rng
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.store import write_scenes
from emtp_bench.schema import to_table
from emtp_bench.sim.rules import Rules
from emtp_bench.tasks.sampler import SamplerConfig, SampleReport, task_rows

Progress = Callable[[str, int, int], None]


@dataclass
class BuildReport:
    recipe: Recipe
    out: Path
    scenes: Counter = field(default_factory=Counter)  # split -> scenes
    tasks: Counter = field(default_factory=Counter)
    episodes: Counter = field(default_factory=Counter)
    episodes_by_setting: Counter = field(default_factory=Counter)
    mean_l: dict[str, float] = field(default_factory=dict)
    task_report: SampleReport = field(default_factory=SampleReport)
    episode_report: EpisodeReport = field(default_factory=EpisodeReport)


def rules_from_kb(kb: KnowledgeBase) -> Rules:
    """Interaction rules from the KB: its placement table, and its heat/cool/clean triples
    (attested and documented) as the processing that works."""
    placement = kb.tables["placement"]
    triples = kb.tables["triples"]
    processing = frozenset(
        (a, r, o)
        for a, o, r in zip(triples["action"], triples["object"], triples["receptacle"], strict=True)
        if a in ("heat", "cool", "clean")
    )
    sources = {
        action: frozenset(r for a, r, _o in processing if a == action)
        for action in ("heat", "cool", "clean")
    }
    return Rules(
        frozenset(zip(placement["receptacle"], placement["object"], strict=True)),
        sources,
        processing,
    )


def check_out_dir(out: Path, recipe: Recipe) -> None:
    """Refuse to overwrite a build of another recipe, or a build directory itself."""
    out = Path(out)
    if (out / MANIFEST_NAME).is_file():
        raise OutputError(f"{out} is itself a built dataset; pass its parent directory as --out")
    target = out / recipe.name
    if (target / MANIFEST_NAME).is_file():
        existing = Manifest.read(target)
        other = existing.provenance.get("recipe_hash")
        if other != recipe.hash:
            raise OutputError(
                f"{target} already holds a build of recipe '{existing.provenance.get('recipe')}' "
                f"(hash {str(other)[:12]}...) that differs from {recipe.path}; choose another --out"
            )
    elif target.exists() and any(target.iterdir()):
        raise OutputError(f"{target} exists and is not an emtp-bench build; choose another --out")


def load_kb(
    recipe: Recipe, alfred: Path | None, tmp: Path, train_plans: set[str] | None
) -> tuple[KnowledgeBase, Path]:
    """The recipe's KB; one mined from ALFRED reads only ``train_plans`` (None: the train
    list of the project's fixed floor-plan split, for builds without floor plans). When
    the files it would read are those the bundled KB was mined from (the same
    :func:`~emtp_bench.kb.build.source_digest`), the bundled KB is used as it is."""
    if recipe.get("kb", "source") == "bundled":
        return KnowledgeBase.bundled(), bundled_dir()
    if alfred is None:
        raise InputError(
            recipe.path, "kb.source", "--alfred PATH for a knowledge base mined from ALFRED"
        )
    from emtp_bench.kb.build import mine, source_digest

    out = tmp / "kb"
    splits = recipe.get("kb", "splits", default=["train"])
    if train_plans is None:
        train_plans = fixed_train_floor_plans()
    shipped = Manifest.read(bundled_dir()).provenance.get("sources_sha256")
    if shipped == source_digest(alfred, splits, train_plans):
        # the bundled KB was mined from these very files (its manifest names their
        # sha256), and tests/test_kb_alfred.py checks that mining them gives its bytes
        return KnowledgeBase.bundled(), bundled_dir()
    mine(alfred, out, splits, on_bad="error", workers=2, floor_plans=train_plans)
    return KnowledgeBase.load(out), out


def train_floor_plans(scenes: list[Scene], assignment: dict[str, str]) -> set[str]:
    """AI2-THOR floor plans of the build's train split."""
    return {
        s.scene_id for s in scenes if s.source == "ai2thor" and assignment[s.scene_id] == "train"
    }


def fixed_train_floor_plans() -> set[str]:
    """The train list of the project's fixed floor-plan split (``splits/ai2thor.json``)."""
    path = shipped_file("splits/ai2thor.json")
    return set(json.loads(path.read_text(encoding="utf-8"))["train"])


def build_scenes(
    recipe: Recipe, kb: KnowledgeBase | None, alfred: Path | None, progress
) -> list[Scene]:
    source = recipe.get("scenes", "source")
    if source == "ai2thor":
        if alfred is None:
            raise InputError(
                recipe.path, "scenes.source", "--alfred PATH to import AI2-THOR floor plans"
            )
        from emtp_bench.scenes.thor import import_floor_plans

        scenes, _coverage = import_floor_plans(alfred, BadInputPolicy("error"), None, progress)
        return scenes
    from emtp_bench.scenes.procedural import generate_scenes

    kinds = recipe.get("scenes", "kinds", default=["kitchen", "living_room", "bedroom", "bathroom"])
    per_kind = recipe.get("scenes", "per_kind", default=10)
    return generate_scenes(kb, per_kind * len(kinds), recipe.seed, kinds, progress)


def assign_splits(recipe: Recipe, scenes: list[Scene]) -> dict[str, str]:
    if recipe.get("splits", "assignment") == "file":
        path = Path(recipe.get("splits", "file"))
        if not path.is_absolute():
            candidates = [Path(recipe.path).parent / path, Path.cwd() / path]
            if path.parts and path.parts[0] in DATA_DIRS:
                candidates.insert(1, shipped_file(path))
            path = next((p for p in candidates if p.is_file()), candidates[0])
        return file_splits(path, scenes)
    return proportional_splits(scenes, recipe.get("splits", "proportions"), recipe.seed)


def build_houses(
    recipe: Recipe, scenes: list[Scene], assignment: dict[str, str], progress
) -> list[Scene]:
    from emtp_bench.scenes.house import compose_houses

    houses = []
    for split in SPLIT_NAMES:
        n = recipe.get("houses", split, default=0)
        if not n:
            continue
        rooms = [s for s in scenes if assignment[s.scene_id] == split]
        split_seed = int(make_rng(recipe.seed, "houses", split).integers(2**31))
        for k, house in enumerate(compose_houses(rooms, n, split_seed)):
            renamed = house.replace(scene_id=f"house-{split}-{k:04d}")
            houses.append(renamed)
            assignment[renamed.scene_id] = split
            if progress:
                progress("houses", 1, sum(recipe.get("houses", s, default=0) for s in SPLIT_NAMES))
    return houses


# per-scene work (runs in worker processes) ------------------------------------------------
_STATE: dict = {}


def _scene_job(
    job: tuple[Scene, str],
) -> tuple[str, SceneTables, SampleReport, EpisodeReport]:
    scene, split = job
    kb, rules, sampler, episodes, seed = (
        _STATE["kb"],
        _STATE["rules"],
        _STATE["sampler"],
        _STATE["episodes"],
        _STATE["seed"],
    )
    task_report = SampleReport()
    tasks = task_rows(kb, scene, sampler, seed, task_report, _STATE.get("paraphraser"))
    episode_report = EpisodeReport()
    eps, demos = episodes_for_scene(scene, tasks, rules, split, episodes, seed, episode_report)
    return scene.scene_id, SceneTables.of(tasks, eps, demos), task_report, episode_report


TABLES = {"tasks": TaskRow, "episodes": EpisodeRow, "demonstrations": DemonstrationRow}
SORT_KEYS = {"tasks": "task_id", "episodes": "episode_id", "demonstrations": "episode_id"}


@dataclass
class SceneTables:
    """One scene's rows as Arrow tables (about a tenth of the memory of row objects),
    as a worker hands them back to the main process."""

    tables: dict[str, pa.Table]

    @classmethod
    def of(cls, tasks, episodes, demonstrations) -> SceneTables:
        rows = {"tasks": tasks, "episodes": episodes, "demonstrations": demonstrations}
        return cls({name: to_table(TABLES[name], rows[name]) for name in TABLES})


def split_table(name: str, parts: list[pa.Table]) -> pa.Table:
    """The scenes' tables of one split as one table sorted by id (a stable sort, by the
    ids' UTF-8 bytes, which is the order of Python's ``sorted`` on the strings)."""
    if not parts:
        return to_table(TABLES[name], [])
    table = pa.concat_tables(parts).combine_chunks()
    return table.take(pc.sort_indices(table, [(SORT_KEYS[name], "ascending")]))


def _merge(total: SampleReport | EpisodeReport, part) -> None:
    for name, value in vars(part).items():
        current = getattr(total, name)
        if isinstance(value, (Counter, dict)):
            current.update(value)
        else:
            setattr(total, name, current + value)


def build(
    recipe: Recipe,
    out: Path,
    alfred: Path | None = None,
    workers: int = 1,
    progress: Progress | None = None,
) -> BuildReport:
    """Build the dataset of ``recipe`` under ``out/<recipe.name>``."""
    out = Path(out)
    check_out_dir(out, recipe)
    if alfred is not None and not Path(alfred).is_dir():
        raise InputError(alfred, None, "an ALFRED checkout directory (--alfred)")
    out.mkdir(parents=True, exist_ok=True)
    target = out / recipe.name
    for old in sorted(out.glob(f".{recipe.name}.old-*")):
        if not target.exists() and (old / "old" / MANIFEST_NAME).is_file():
            os.replace(old / "old", target)  # an interrupted replacement: put the old build back
        shutil.rmtree(old, ignore_errors=True)
    for stale in out.glob(f".{recipe.name}.building-*"):
        shutil.rmtree(stale, ignore_errors=True)  # left by an interrupted build
    staging = Path(tempfile.mkdtemp(prefix=f".{recipe.name}.building-", dir=out))
    publish_mode(staging, directory=True)
    try:
        report = _build_into(recipe, staging, alfred, workers, progress)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    trash = None
    if target.exists():
        trash = Path(tempfile.mkdtemp(prefix=f".{recipe.name}.old-", dir=out))
        os.replace(target, trash / "old")
    os.replace(staging, target)  # from here on a complete build is in place
    if trash is not None:
        shutil.rmtree(trash, ignore_errors=True)
    report.out = target
    return report


def _build_into(recipe: Recipe, root: Path, alfred, workers: int, progress) -> BuildReport:
    report = BuildReport(recipe, root)
    if recipe.get("scenes", "source") == "ai2thor":
        scenes = build_scenes(recipe, None, alfred, progress)
        assignment = assign_splits(recipe, scenes)
        kb, kb_source = load_kb(recipe, alfred, root, train_floor_plans(scenes, assignment))
    else:
        kb, kb_source = load_kb(recipe, alfred, root, None)
        scenes = build_scenes(recipe, kb, alfred, progress)
        assignment = assign_splits(recipe, scenes)
    if kb_source != root / "kb":
        shutil.copytree(kb_source, root / "kb")
    rules = rules_from_kb(kb)
    houses = build_houses(recipe, scenes, assignment, progress)
    check_leakage(assignment, houses)
    every = sorted(scenes + houses, key=lambda s: s.scene_id)
    sampler = SamplerConfig(
        per_type=dict(recipe.get("tasks", "per_type", default={"I": 4, "II": 2, "III": 4})),
        mask_levels=tuple(recipe.get("tasks", "mask_levels", default=[0, 1, 2, 3])),
    )
    episode_config = EpisodeConfig(
        per_task=recipe.get("episodes", "per_task", default=5),
        n_agents=recipe.get("episodes", "agents", default=3),
        max_steps_factor=recipe.get("episodes", "max_steps_factor", default=3),
        max_steps_min=recipe.get("episodes", "max_steps_min", default=100),
    )
    _STATE.update(kb=kb, rules=rules, sampler=sampler, episodes=episode_config, seed=recipe.seed)
    _STATE["paraphraser"] = _paraphraser(kb, recipe)
    jobs = [(scene, assignment[scene.scene_id]) for scene in every]
    parts: dict[str, dict[str, list[pa.Table]]] = {
        s: {name: [] for name in TABLES} for s in SPLIT_NAMES
    }
    results = _run_jobs(jobs, workers, progress)
    for (_scene_id, scene_tables, t_rep, e_rep), (_scene, split) in zip(results, jobs, strict=True):
        for name, table in scene_tables.tables.items():
            parts[split][name].append(table)
        _merge(report.task_report, t_rep)
        _merge(report.episode_report, e_rep)
        report.scenes[split] += 1
    per_split = {
        s: {name: split_table(name, parts[s][name]) for name in TABLES} for s in SPLIT_NAMES
    }
    del parts
    if not any(per_split[s]["episodes"].num_rows for s in SPLIT_NAMES):
        raise EmtpError(
            f"{recipe.path}: the build gives no episode (task quotas, scenes or placement "
            f"constraints leave nothing; drops: {dict(report.task_report.dropped)})"
        )
    write_dataset(recipe, root, every, assignment, rules, per_split, report)
    return report


class BuildParaphraser:
    """Paraphrases for the tasks of one scene (WordNet off, so bytes do not depend on
    which NLTK data a machine has); the parser is loaded once per process.

    A spec's paraphrases depend only on (seed, spec, its scene's types)
    (:meth:`Paraphraser.paraphrase_many`), so each distinct input is paraphrased once per
    process and remembered for the rest of the build."""

    def __init__(self, kb: KnowledgeBase, n: int):
        self.kb = kb
        self.n = n
        self._engine = None
        self._memo: dict[tuple, tuple[str, ...]] = {}

    def __call__(self, specs, seed: int, scene_types=None) -> list[list[str]]:
        specs = list(specs)
        types = [None] * len(specs) if scene_types is None else list(scene_types)
        keys = [
            (spec, seed, None if t is None else frozenset(t))
            for spec, t in zip(specs, types, strict=True)
        ]
        todo = list(dict.fromkeys(key for key in keys if key not in self._memo))
        if todo:
            if self._engine is None:
                from emtp_bench.tasks.language import Paraphraser

                self._engine = Paraphraser(self.kb, wordnet="off")
            results = self._engine.paraphrase_many(
                [spec for spec, _seed, _types in todo], self.n, seed, [t for *_, t in todo]
            )
            for key, result in zip(todo, results, strict=True):
                self._memo[key] = tuple(p.text for p in result)
        return [list(self._memo[key]) for key in keys]


def _paraphraser(kb: KnowledgeBase, recipe: Recipe):
    n = recipe.get("tasks", "paraphrases", default=0)
    if not n:
        return None
    return BuildParaphraser(kb, n)


def _run_jobs(jobs, workers: int, progress):
    if workers <= 1 or len(jobs) < 2:
        out = []
        for job in jobs:
            out.append(_scene_job(job))
            if progress:
                progress("episodes", 1, len(jobs))
        return out
    # the largest scenes (houses) first, so no worker is left with one at the end; the
    # results go back into job order, so the output does not depend on the schedule
    order = sorted(range(len(jobs)), key=lambda k: (-_job_size(jobs[k][0]), k))
    results: dict[str, tuple] = {}
    with worker_pool(workers, "fork") as pool:  # workers leave Ctrl-C to this process
        for result in pool.imap_unordered(_scene_job, [jobs[k] for k in order], chunksize=1):
            results[result[0]] = result
            if progress:
                progress("episodes", 1, len(jobs))
    return [results[scene.scene_id] for scene, _split in jobs]


def _job_size(scene: Scene) -> int:
    return scene.n_cells * max(1, len(scene.objects))


def write_dataset(
    recipe, root: Path, scenes, assignment, rules, per_split, report: BuildReport
) -> None:
    manifest = Manifest(kind="dataset")
    path = root / "scenes.parquet"
    manifest.add(root, path, write_scenes(scenes, path))
    import json

    atomic_write_text(
        root / "splits.json", json.dumps(dict(sorted(assignment.items())), indent=1) + "\n"
    )
    manifest.add(root, root / "splits.json", None)
    atomic_write_text(root / "rules.json", rules.to_json())
    manifest.add(root, root / "rules.json", None)
    atomic_write_text(root / "recipe.yaml", Path(recipe.path).read_text(encoding="utf-8"))
    manifest.add(root, root / "recipe.yaml", None)
    kb_manifest = Manifest.read(root / "kb")
    for rel in kb_manifest.files:
        manifest.add(root, root / "kb" / rel, kb_manifest.files[rel].get("rows"))
    manifest.add(root, root / "kb" / MANIFEST_NAME, None)
    for split in SPLIT_NAMES:
        sdir = root / split
        sdir.mkdir(exist_ok=True)
        for name in TABLES:
            p = sdir / f"{name}.parquet"
            manifest.add(root, p, write_table(per_split[split][name], p))
        eps = per_split[split]["episodes"]
        report.tasks[split] = per_split[split]["tasks"].num_rows
        report.episodes[split] = eps.num_rows
        for setting in eps.column("setting").to_pylist():
            report.episodes_by_setting[(split, setting)] += 1
        steps = eps.column("expert_steps").to_pylist()
        report.mean_l[split] = sum(steps) / len(steps) if steps else 0.0
    manifest.provenance = {
        "recipe": recipe.name,
        "recipe_version": recipe.version,
        "recipe_hash": recipe.hash,
        "seed": recipe.seed,
        "kb_manifest_sha256": _sha(root / "kb" / MANIFEST_NAME),
        "scenes": dict(sorted(report.scenes.items())),
        "tasks": dict(sorted(report.tasks.items())),
        "episodes": dict(sorted(report.episodes.items())),
        "tasks_dropped": dict(sorted(report.task_report.dropped.items())),
        "episodes_dropped": dict(sorted(report.episode_report.dropped.items())),
        "collision_repairs": report.episode_report.collision_repairs,
        "placement_levels": {
            str(k): v for k, v in sorted(report.episode_report.placement_levels.items())
        },
        "scenes_without_episodes": dict(
            sorted(report.episode_report.scenes_without_episodes.items())
        ),
    }
    manifest.add(root, write_card(root, manifest), None)  # README.md, the dataset card
    manifest.write(root)


def _sha(path: Path) -> str:
    from emtp_bench.io.manifest import sha256_file

    return sha256_file(path)
