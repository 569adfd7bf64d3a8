"""The dataset card of builds and releases: Hugging Face ``datasets`` loads every table it
declares, and its column dictionary covers every column and nested field."""

from __future__ import annotations

import json
import os
import shutil

import pyarrow.parquet as pq
import pytest
import yaml
from click.testing import CliRunner
from tiny_build import SPLITS, tiny_build

import emtp_bench
from emtp_bench.cli.main import cli
from emtp_bench.io.manifest import Manifest
from emtp_bench.release.card import CARD_NAME
from emtp_bench.release.columns import column_dictionary
from emtp_bench.release.export import release
from emtp_bench.schema import arrow_schema, registered_tables

os.environ.setdefault("HF_HUB_OFFLINE", "1")  # a local directory needs no hub
import datasets  # noqa: E402  (the test extra installs it)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


@pytest.fixture(scope="module")
def public(dataset, tmp_path_factory):
    root = tmp_path_factory.mktemp("card-release")
    return release(dataset, root / "public", root / "answers.parquet").out


def front_matter(directory) -> dict:
    text = (directory / CARD_NAME).read_text(encoding="utf-8")
    assert text.startswith("---\n")
    return yaml.safe_load(text.split("---\n")[1])


def declared(directory) -> dict[str, dict[str, str]]:
    """config -> split -> path, from the card's front matter."""
    return {
        c["config_name"]: {f["split"]: f["path"] for f in c["data_files"]}
        for c in front_matter(directory)["configs"]
    }


def test_card_is_written_into_the_build_and_listed(dataset):
    manifest = Manifest.read(dataset)
    assert CARD_NAME in manifest.files
    text = (dataset / CARD_NAME).read_text(encoding="utf-8")
    for heading in ("## Files and counts", "## Recipe", "## Columns", "## Provenance"):
        assert heading in text
    assert "## Known limitations" in text and "## Citation" in text
    assert "ALFRED" in text and "MIT licence" in text
    assert manifest.provenance["recipe_hash"] in text


def test_every_parquet_file_has_a_config(dataset):
    configs = declared(dataset)
    listed = {p for files in configs.values() for p in files.values()}
    parquet = {rel for rel in Manifest.read(dataset).files if rel.endswith(".parquet")}
    assert listed == parquet
    assert configs["episodes"] == {s: f"{s}/episodes.parquet" for s in SPLITS}


def test_load_dataset_reads_every_table_of_a_tiny_build(dataset, tmp_path):
    manifest = Manifest.read(dataset)
    tables = registered_tables()
    for config, files in declared(dataset).items():
        loaded = datasets.load_dataset(str(dataset), config, cache_dir=str(tmp_path / "hf"))
        assert set(loaded) == set(files)
        for split, rel in files.items():
            assert loaded[split].num_rows == manifest.files[rel]["rows"]
            assert loaded[split].column_names == arrow_schema(tables[config]).names


def test_load_dataset_reads_a_release(public, tmp_path):
    configs = declared(public)
    assert set(configs["public_episodes"]) == {"valid_unseen", "test_unseen"}
    assert set(configs["episodes"]) == {"train"}
    assert "tasks" in configs and set(configs["tasks"]) == {"train"}
    manifest = Manifest.read(public)
    for config, files in configs.items():
        loaded = datasets.load_dataset(str(public), config, cache_dir=str(tmp_path / "hf"))
        for split, rel in files.items():
            assert loaded[split].num_rows == manifest.files[rel]["rows"]
    loaded = datasets.load_dataset(str(public), "public_episodes", cache_dir=str(tmp_path / "hf"))
    assert loaded["test_unseen"].num_rows == len(emtp_bench.load(public, "test_unseen", "episodes"))
    assert "goal" not in loaded["test_unseen"].column_names
    text = (public / CARD_NAME).read_text(encoding="utf-8")
    assert "public release" in text
    assert Manifest.read(public).provenance["answers_sha256"] in text


def test_column_dictionary_covers_every_column_and_nested_field(dataset):
    text = (dataset / CARD_NAME).read_text(encoding="utf-8")
    for config in declared(dataset):
        cls = registered_tables()[config]
        entries = column_dictionary(cls)
        assert [e.path for e in entries if "." not in e.path] == arrow_schema(cls).names
        for entry in entries:
            assert f"| `{entry.path}` |" in text
            assert entry.doc
    paths = {e.path: e for e in column_dictionary(registered_tables()["episodes"])}
    assert paths["starts[].heading"].unit == "degrees"
    assert paths["goal.clauses[].receptacle_types"].type == "list<string>"


def test_every_registered_record_documents_its_nested_fields():
    for cls in registered_tables().values():
        column_dictionary(cls)  # raises on a nested field declared without doc_field()


def test_validate_checks_row_counts_against_the_manifest(dataset, tmp_path):
    copy = shutil.copytree(dataset, tmp_path / "tiny")
    body = json.loads((copy / "manifest.json").read_text())
    body["files"]["train/episodes.parquet"]["rows"] += 1
    (copy / "manifest.json").write_text(json.dumps(body))
    result = CliRunner().invoke(cli, ["validate", str(copy)])
    assert result.exit_code == 2
    rows = pq.read_metadata(copy / "train" / "episodes.parquet").num_rows
    assert f"train/episodes.parquet: {rows} rows, the manifest says {rows + 1}" in result.output


def test_every_manifest_carries_the_package_version(dataset, public):
    for root in (dataset, dataset / "kb", public, public / "kb"):
        assert Manifest.read(root).versions["emtp_bench"] == emtp_bench.__version__
