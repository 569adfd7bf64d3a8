"""A build whose KB is mined from ALFRED uses the bundled KB when the files mining would
read are those the bundled KB was mined from (its manifest's ``sources_sha256``)."""

from __future__ import annotations

from pathlib import Path

import alfred_fixtures as af
import pytest

from emtp_bench.io.manifest import Manifest
from emtp_bench.kb.build import source_digest
from emtp_bench.kb.store import bundled_dir
from emtp_bench.pipeline.build import fixed_train_floor_plans, load_kb
from emtp_bench.pipeline.recipe import load_recipe

REPO = Path(__file__).resolve().parents[1]


def _mined_recipe(tmp: Path):
    body = (REPO / "recipes" / "paper.yaml").read_text(encoding="utf-8")
    path = tmp / "paper.yaml"
    path.write_text(body, encoding="utf-8")
    return load_recipe(path)


@pytest.mark.alfred
def test_the_bundled_kb_stands_in_for_mining_the_same_files(alfred_root, tmp_path):
    plans = fixed_train_floor_plans()
    shipped = Manifest.read(bundled_dir()).provenance["sources_sha256"]
    assert source_digest(alfred_root, ["train"], plans) == shipped
    kb, where = load_kb(_mined_recipe(tmp_path), alfred_root, tmp_path, plans)
    assert where == bundled_dir()
    assert not (tmp_path / "kb").exists()
    # other floor plans are other inputs
    assert source_digest(alfred_root, ["train"], plans - {"FloorPlan1"}) != shipped


def test_other_files_are_mined_and_their_digest_recorded(tmp_path):
    root = tmp_path / "alfred"
    files = af.build_checkout(root)
    plans = {"FloorPlan1", "FloorPlan301"}
    digest = source_digest(root, ["train"], plans)
    _kb, where = load_kb(_mined_recipe(tmp_path), root, tmp_path, plans)
    assert where == tmp_path / "kb"
    assert Manifest.read(where).provenance["sources_sha256"] == digest
    # one byte more in one trajectory file, or one split more, is another digest
    files["clean"].write_bytes(files["clean"].read_bytes() + b" ")
    assert source_digest(root, ["train"], plans) != digest
    assert source_digest(root, ["train", "valid_seen"], plans) != digest
