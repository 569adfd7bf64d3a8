"""``emtp-bench build``: reproducible bytes, validation, scoring the expert, loading, and the
atomic write into OUT/<recipe> (refusals, interrupted builds, a full disk)."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from tiny_build import SPLITS, TINY, tiny_build, tree_digest

import emtp_bench
import emtp_bench.pipeline.build as pipeline_build
from emtp_bench.cli.main import cli
from emtp_bench.errors import InputError, OutputError, UnknownNameError
from emtp_bench.io.manifest import Manifest
from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.pipeline.validate import TABLE_TYPES
from emtp_bench.schema import arrow_schema


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


def invoke(*args: str):
    return CliRunner().invoke(cli, [str(a) for a in args])


def leftovers(out: Path) -> list[str]:
    """Staging or trash directories of the tiny recipe left in ``out``."""
    return sorted(p.name for p in Path(out).iterdir() if p.name.startswith(".tiny."))


def copy_build(dataset: Path, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copytree(dataset, out / "tiny"))


# reproducibility ---------------------------------------------------------------------------
def test_build_lays_out_every_table(dataset):
    manifest = Manifest.read(dataset)
    assert manifest.kind == "dataset"
    expected = {"scenes.parquet", "splits.json", "rules.json", "recipe.yaml"} | {
        f"{s}/{t}.parquet" for s in SPLITS for t in TABLE_TYPES
    }
    assert expected <= set(manifest.files)
    digest = tree_digest(dataset)
    # every file but the dataset manifest itself
    assert set(manifest.files) == set(digest) - {"manifest.json"}
    assert manifest.provenance["kb_manifest_sha256"] == digest["kb/manifest.json"]
    assert manifest.provenance["recipe"] == "tiny"
    assert manifest.provenance["recipe_hash"] == load_recipe(TINY).hash
    assert all(manifest.provenance["episodes"][s] > 0 for s in SPLITS)
    assert leftovers(dataset.parent) == []


def test_same_seed_gives_identical_manifest_and_bytes(dataset, tmp_path_factory):
    again, _report = tiny_build(tmp_path_factory, key="again")
    assert (again / "manifest.json").read_bytes() == (dataset / "manifest.json").read_bytes()
    assert tree_digest(again) == tree_digest(dataset)
    for path in sorted(dataset.rglob("*.parquet")):
        assert path.read_bytes() == (again / path.relative_to(dataset)).read_bytes(), path


def test_two_workers_give_the_same_bytes_as_one(dataset, tmp_path):
    out = tmp_path / "out"
    result = invoke("build", "--recipe", TINY, "--out", out, "--workers", "2", "--quiet")
    assert result.exit_code == 0, result.output
    assert "Built recipe 'tiny'" in result.output
    assert tree_digest(out / "tiny") == tree_digest(dataset)
    assert leftovers(out) == []


def test_dask_executor_gives_the_same_bytes_as_local(dataset, tmp_path):
    """The per-scene jobs on a dask LocalCluster of one worker process (the build's state
    reaches it through the executor's initializer) give the local build's bytes."""
    out = tmp_path / "out"
    result = invoke(
        "build", "--recipe", TINY, "--out", out, "--executor", "dask", "--workers", "1", "--quiet"
    )
    assert result.exit_code == 0, result.output
    assert tree_digest(out / "tiny") == tree_digest(dataset)
    assert leftovers(out) == []


def test_scheduler_without_dask_is_refused(tmp_path):
    result = invoke("build", "--recipe", TINY, "--out", tmp_path, "--scheduler", "localhost:8786")
    assert result.exit_code == 2
    assert "--scheduler localhost:8786 needs --executor dask" in result.output


def test_partitioned_tables_load_and_validate_as_one(dataset, tmp_path, monkeypatch):
    """With row groups of 4 rows and 2 groups per file, every table of more than 8 rows
    is written as a partitioned dataset (NAME.parquet/part-*.parquet): the build
    validates, and load, pandas and pyarrow.dataset read each as the single-file table."""
    import pandas as pd
    import pyarrow.dataset as ds

    groups = {name: 4 for name in pipeline_build.ROW_GROUP_ROWS}
    monkeypatch.setattr(pipeline_build, "ROW_GROUP_ROWS", groups)
    monkeypatch.setattr(pipeline_build, "FILE_ROW_GROUPS", 2)
    report = build(load_recipe(TINY), tmp_path / "out")
    parted = report.out
    manifest = Manifest.read(parted)
    assert (parted / "train" / "episodes.parquet").is_dir()
    assert "train/episodes.parquet/part-00002.parquet" in manifest.files
    assert (parted / "scenes.parquet").is_dir()
    invoke_result = invoke("validate", parted)
    assert invoke_result.exit_code == 0, invoke_result.output
    for split in SPLITS:
        for table in TABLE_TYPES:
            expected = emtp_bench.load(dataset, split, table)
            pd.testing.assert_frame_equal(emtp_bench.load(parted, split, table), expected)
        path = parted / split / "episodes.parquet"
        single = dataset / split / "episodes.parquet"
        assert (
            ds.dataset(path, format="parquet")
            .to_table()
            .equals(ds.dataset(single, format="parquet").to_table())
        )
        assert pd.read_parquet(path)["episode_id"].tolist() == (
            pd.read_parquet(single)["episode_id"].tolist()
        )
    assert manifest.provenance == Manifest.read(dataset).provenance


def test_rooms_generated_by_their_jobs_are_the_generated_scenes(tmp_path):
    """A recipe without houses (a one-room-per-kind slice of recipes/million.yaml) has
    each room generated by its job: scenes.parquet is what generate_scenes gives."""
    import yaml

    from emtp_bench.io.parquet import table_bytes
    from emtp_bench.kb.store import KnowledgeBase
    from emtp_bench.scenes.procedural import generate_scenes
    from emtp_bench.scenes.store import scenes_table

    body = yaml.safe_load((TINY.parent / "million.yaml").read_text())
    body["scenes"]["per_kind"] = 1
    path = tmp_path / "million.yaml"
    path.write_text(yaml.safe_dump(body))
    recipe = load_recipe(path)
    assert not any(recipe.get("houses", s) for s in SPLITS)
    report = build(recipe, tmp_path / "out")
    kinds = body["scenes"]["kinds"]
    expected = generate_scenes(KnowledgeBase.bundled(), len(kinds), body["seed"], kinds)
    scenes = report.out / "scenes.parquet"
    assert scenes.read_bytes() == table_bytes(scenes_table(expected))
    assert sum(report.episodes.values()) > 0
    assert invoke("validate", report.out).exit_code == 0


def test_manifest_lists_the_sha256_of_every_file(dataset):
    manifest = Manifest.read(dataset)
    digest = tree_digest(dataset)
    for rel, entry in manifest.files.items():
        assert entry["sha256"] == digest[rel], rel
        assert entry["bytes"] == (dataset / rel).stat().st_size


def test_dataset_directory_gets_the_usual_permissions(dataset):
    umask = os.umask(0)
    os.umask(umask)
    assert (dataset / "train").stat().st_mode & 0o777 == 0o777 & ~umask
    assert dataset.stat().st_mode & 0o777 == 0o777 & ~umask


# validate ---------------------------------------------------------------------------------
def test_validate_passes_on_the_build(dataset):
    result = invoke("validate", dataset)
    assert result.exit_code == 0, result.output
    assert "match the manifest" in result.output


def test_validate_fails_clearly_after_tampering(dataset, tmp_path):
    copy = copy_build(dataset, tmp_path)
    target = copy / "test_unseen" / "episodes.parquet"
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0xFF
    target.write_bytes(bytes(data))
    result = invoke("validate", copy)
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "test_unseen/episodes.parquet: sha256 differs from the manifest" in result.output


def test_validate_names_a_missing_file(dataset, tmp_path):
    copy = copy_build(dataset, tmp_path)
    (copy / "rules.json").unlink()
    result = invoke("validate", copy)
    assert result.exit_code == 2
    assert "rules.json: listed in the manifest but missing" in result.output


def edit_manifest(copy: Path, change) -> None:
    body = json.loads((copy / "manifest.json").read_text())
    change(body)
    (copy / "manifest.json").write_text(json.dumps(body, indent=2, sort_keys=True) + "\n")


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            lambda m: m["files"]["train/tasks.parquet"].update(rows=999),
            "rows, the manifest says 999",
        ),
        (
            lambda m: m["files"]["scenes.parquet"].update(bytes=1),
            "scenes.parquet: 'bytes' is 1 in the manifest, the file has ",
        ),
        (
            lambda m: m["files"]["rules.json"].update(sha256="0" * 64),
            "rules.json: sha256 differs from the manifest (000000000000... in the manifest",
        ),
        (
            lambda m: m["files"]["valid_unseen/episodes.parquet"].update(schema_sha256="0" * 64),
            "valid_unseen/episodes.parquet: 'schema_sha256' differs from the manifest",
        ),
        (
            lambda m: m["provenance"]["episodes"].update(test_unseen=1),
            "manifest.json: provenance field 'episodes.test_unseen' is 1, the dataset has ",
        ),
        (
            lambda m: m["provenance"]["tasks"].update(train=0),
            "provenance field 'tasks.train' is 0, the dataset has ",
        ),
        (
            lambda m: m["provenance"]["scenes"].update(valid_unseen=99),
            "provenance field 'scenes.valid_unseen' is 99, the dataset has ",
        ),
        (
            lambda m: m["provenance"].update(seed=7),
            "provenance field 'seed' is 7, recipe.yaml gives 0",
        ),
        (
            lambda m: m["provenance"].update(recipe_hash="f" * 64),
            "provenance field 'recipe_hash' is 'ffff",
        ),
        (
            lambda m: m["provenance"].update(kb_manifest_sha256="0" * 64),
            "provenance field 'kb_manifest_sha256' differs from kb/manifest.json",
        ),
    ],
    ids=["rows", "bytes", "sha256", "schema", "episodes", "tasks", "scenes", "seed", "hash", "kb"],
)
def test_validate_names_the_hand_edited_manifest_field(dataset, tmp_path, change, expected):
    copy = copy_build(dataset, tmp_path)
    edit_manifest(copy, change)
    result = invoke("validate", copy)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert f"{copy}: 1 problem(s):" in result.output
    assert expected in result.output, result.output


def test_every_parquet_file_has_a_schema_fingerprint(dataset):
    manifest = Manifest.read(dataset)
    parquet = [rel for rel in manifest.files if rel.endswith(".parquet")]
    assert parquet and all(len(manifest.files[rel]["schema_sha256"]) == 64 for rel in parquet)


# scoring the expert -------------------------------------------------------------------------
@pytest.mark.parametrize("split", SPLITS)
def test_expert_submission_scores_exactly_one(dataset, tmp_path, split):
    submission = tmp_path / "expert.jsonl"
    result = invoke("expert", "--split", dataset / split, "--out", submission)
    assert result.exit_code == 0, result.output
    n_episodes = len(emtp_bench.load(dataset, split, "episodes"))
    assert len(submission.read_text().splitlines()) == n_episodes > 0
    out = tmp_path / "scores"
    result = invoke(
        "score", "--split", dataset / split, "--submission", submission, "--out", out, "--quiet"
    )
    assert result.exit_code == 0, result.output
    scores = json.loads((out / "scores.json").read_text())
    overall = scores["overall"]
    assert overall["episodes"] == n_episodes
    assert overall["SR"] == 1.0
    assert overall["SPL"] == 1.0
    assert overall["lenient_SR"] == 1.0
    assert overall["missing"] == 0
    episodes = emtp_bench.load(dataset, split, "episodes")
    assert overall["total_actions"] == int(episodes["expert_actions"].sum())


# load ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("table", sorted(TABLE_TYPES))
def test_load_returns_the_declared_columns(dataset, table):
    for split in SPLITS:
        frame = emtp_bench.load(dataset, split, table)
        assert list(frame.columns) == arrow_schema(TABLE_TYPES[table]).names
        assert len(frame) > 0


def test_load_unknown_names_suggest_the_closest(dataset):
    with pytest.raises(UnknownNameError, match=r"unknown split 'tset_unseen'\. Did you mean "):
        emtp_bench.load(dataset, "tset_unseen", "episodes")
    with pytest.raises(UnknownNameError, match=r"Did you mean 'test_unseen'"):
        emtp_bench.load(dataset, "tset_unseen", "episodes")
    with pytest.raises(
        UnknownNameError, match=r"unknown table 'episode'\. Did you mean 'episodes'"
    ):
        emtp_bench.load(dataset, "train", "episode")


def test_load_reads_a_subsample_split_by_its_name(dataset, tmp_path):
    copy = tmp_path / "dataset"
    shutil.copytree(dataset, copy)
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "subsample_split.py"
    subprocess.run(
        [sys.executable, str(script), "--split", str(copy / "test_unseen"), "--episodes", "5"],
        check=True,
        capture_output=True,
    )
    episodes = emtp_bench.load(copy, "test_unseen_sub5", "episodes")
    full = emtp_bench.load(copy, "test_unseen", "episodes")
    assert len(episodes) == 5 and set(episodes["episode_id"]) <= set(full["episode_id"])
    assert episodes.attrs["split_dir"] == str(copy / "test_unseen_sub5")
    with pytest.raises(UnknownNameError, match=r"Did you mean 'test_unseen_sub5'"):
        emtp_bench.load(copy, "test_unseen_sub6", "episodes")


# the output directory ---------------------------------------------------------------------
def other_recipe(tmp_path: Path) -> Path:
    """The tiny recipe with another seed: same name, different hash."""
    text = TINY.read_text().replace("seed: 0", "seed: 1")
    assert text != TINY.read_text()
    path = tmp_path / "tiny.yaml"
    path.write_text(text)
    return path


def test_another_recipes_build_is_refused_and_left_untouched(dataset, tmp_path):
    out = tmp_path / "out"
    old = copy_build(dataset, out)
    before = tree_digest(old)
    recipe = load_recipe(other_recipe(tmp_path))
    assert recipe.name == "tiny" and recipe.hash != load_recipe(TINY).hash
    with pytest.raises(OutputError, match=r"already holds a build of recipe 'tiny'.*another --out"):
        build(recipe, out)
    assert tree_digest(old) == before
    assert leftovers(out) == []
    result = invoke("build", "--recipe", other_recipe(tmp_path), "--out", out, "--quiet")
    assert result.exit_code == 2
    assert "already holds a build of recipe 'tiny'" in result.output
    assert "Traceback" not in result.output
    assert tree_digest(old) == before


def test_a_build_directory_given_as_out_is_refused(dataset, tmp_path):
    old = copy_build(dataset, tmp_path / "out")
    before = tree_digest(old)
    with pytest.raises(OutputError, match="is itself a built dataset"):
        build(load_recipe(TINY), old)
    assert tree_digest(old) == before


def test_a_foreign_directory_is_refused(tmp_path):
    out = tmp_path / "out"
    (out / "tiny").mkdir(parents=True)
    (out / "tiny" / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="is not an emtp-bench build"):
        build(load_recipe(TINY), out)
    assert (out / "tiny" / "notes.txt").read_text() == "mine"


def test_build_failing_late_leaves_nothing(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("killed while writing the dataset")

    monkeypatch.setattr(pipeline_build, "write_dataset", boom)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="killed"):
        build(load_recipe(TINY), out)
    assert not (out / "tiny").exists()
    assert leftovers(out) == []


def test_full_disk_leaves_nothing_and_says_so(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    out = tmp_path / "out"
    with pytest.raises(OutputError, match="No space left on device"):
        build(load_recipe(TINY), out)
    assert not (out / "tiny").exists()
    assert leftovers(out) == []


def test_failed_rebuild_keeps_the_previous_build(dataset, tmp_path, monkeypatch):
    out = tmp_path / "out"
    old = copy_build(dataset, out)
    before = tree_digest(old)

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline_build, "write_dataset", boom)
    with pytest.raises(KeyboardInterrupt):
        build(load_recipe(TINY), out)
    assert tree_digest(old) == before
    assert leftovers(out) == []


def test_interrupt_while_replacing_an_old_build_keeps_a_build(dataset, tmp_path, monkeypatch):
    out = tmp_path / "out"
    copy_build(dataset, out)
    real_rmtree = shutil.rmtree

    def interrupted(path, *args, **kwargs):
        if ".tiny.old-" in str(path):
            raise KeyboardInterrupt  # the user presses Ctrl-C while the old build is deleted
        return real_rmtree(path, *args, **kwargs)

    monkeypatch.setattr(pipeline_build.shutil, "rmtree", interrupted)
    with pytest.raises(KeyboardInterrupt):
        build(load_recipe(TINY), out)
    monkeypatch.undo()
    assert (out / "tiny" / "manifest.json").is_file()  # the new build is already in place
    build(load_recipe(TINY), out)  # the next build clears what the interrupted one left
    assert leftovers(out) == []


def test_missing_alfred_path_is_a_clear_error(tmp_path):
    out = tmp_path / "out"
    missing = tmp_path / "no-such-alfred"
    with pytest.raises(InputError, match="ALFRED checkout directory"):
        build(load_recipe(TINY), out, alfred=missing)
    result = invoke("build", "--recipe", TINY, "--alfred", missing, "--out", out, "--quiet")
    assert result.exit_code == 2
    assert str(missing) in result.output and "ALFRED checkout" in result.output
    assert "Traceback" not in result.output
    assert not (out / "tiny").exists()


def test_alfred_recipe_without_alfred_is_a_clear_error(tmp_path):
    out = tmp_path / "out"
    paper = TINY.parent / "paper.yaml"
    result = invoke("build", "--recipe", paper, "--out", out, "--quiet")
    assert result.exit_code == 2
    assert "scenes.source" in result.output and "--alfred PATH" in result.output
    assert not (out / "paper").exists()
    assert not out.exists() or not [p for p in out.iterdir() if p.name.startswith(".paper.")]
