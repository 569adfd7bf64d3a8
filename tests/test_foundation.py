"""rng, atomic writes, Parquet round trips and manifests."""

from __future__ import annotations

import os

import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emtp_bench.errors import EmtpError, InputError, OutputError
from emtp_bench.io.atomic import atomic_open
from emtp_bench.io.manifest import Manifest
from emtp_bench.io.parquet import read_records, read_table, table_bytes, write_records
from emtp_bench.records.kb import TripleRow
from emtp_bench.rng import choice_cdf, draw_index, make_rng


def test_rng_streams_are_reproducible_and_independent():
    a = make_rng(7, "tasks", "FloorPlan1").integers(0, 1 << 30, 5)
    b = make_rng(7, "tasks", "FloorPlan1").integers(0, 1 << 30, 5)
    c = make_rng(7, "tasks", "FloorPlan2").integers(0, 1 << 30, 5)
    d = make_rng(8, "tasks", "FloorPlan1").integers(0, 1 << 30, 5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert not np.array_equal(a, d)


def test_rng_known_value_is_stable_across_runs():
    # A change here changes every generated dataset: bump the dataset version with it.
    assert make_rng(0, "stability").integers(0, 1000, 3).tolist() == _KNOWN_RNG_VALUES


_KNOWN_RNG_VALUES = [549, 928, 567]


def test_rng_rejects_bad_seeds():
    for bad in (-1, 1.5, "3", True):
        with pytest.raises(EmtpError, match="seed must be a non-negative integer"):
            make_rng(bad)


ROWS = [
    TripleRow("heat", "Bread", "Microwave", 3, 1, 1, "alfred"),
    TripleRow("heat", "Bread", "Toaster", 0, 0, 2, "prior"),
]


def test_parquet_round_trip_keeps_declared_types(tmp_path):
    path = tmp_path / "t.parquet"
    assert write_records(TripleRow, ROWS, path) == 2
    assert read_records(TripleRow, path) == ROWS
    table = read_table(path, TripleRow)
    assert table.schema.field("rank").type == pa.int32()
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_parquet_bytes_are_deterministic():
    from emtp_bench.schema import to_table

    assert table_bytes(to_table(TripleRow, ROWS)) == table_bytes(to_table(TripleRow, ROWS))


def test_crash_during_write_leaves_no_file(tmp_path):
    target = tmp_path / "out.parquet"
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write(b"partial")
        raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []


def test_crash_during_write_keeps_previous_version(tmp_path):
    target = tmp_path / "out.parquet"
    write_records(TripleRow, ROWS, target)
    before = target.read_bytes()
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write(b"partial")
        raise RuntimeError("killed")
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.parquet"]


def test_disk_full_is_a_clear_error(tmp_path, monkeypatch):
    def full(_fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OutputError, match="No space left on device"):
        write_records(TripleRow, ROWS, tmp_path / "x.parquet")
    assert list(tmp_path.iterdir()) == []


def test_read_table_names_the_wrong_column(tmp_path):
    path = tmp_path / "t.parquet"
    pa.parquet.write_table(pa.table({"action": [1]}), path)
    with pytest.raises(InputError, match="field 'action': expected column of type string"):
        read_table(path, TripleRow)
    (tmp_path / "junk.parquet").write_bytes(b"not parquet")
    with pytest.raises(InputError, match="a readable Parquet file"):
        read_table(tmp_path / "junk.parquet")


def test_manifest_records_and_verifies(tmp_path):
    path = tmp_path / "t.parquet"
    write_records(TripleRow, ROWS, path)
    manifest = Manifest(kind="test")
    manifest.add(tmp_path, path, 2)
    manifest.write(tmp_path)
    again = Manifest.read(tmp_path)
    assert again.files["t.parquet"]["rows"] == 2
    assert again.verify(tmp_path) == []
    path.write_bytes(b"tampered")
    problems = again.verify(tmp_path)
    assert problems[0].startswith("t.parquet: sha256 differs from the manifest")
    assert problems[1].startswith("t.parquet: 'bytes' is ")
    assert problems[2].startswith("t.parquet: not a readable Parquet file")
    assert manifest.to_json() == Manifest.read(tmp_path).to_json()


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.integers(1, 5000), min_size=1, max_size=40),
    st.integers(0, 2**32),
    st.integers(1, 6),
)
def test_draw_index_is_generator_choice_with_p(counts, seed, draws):
    weights = np.array(counts, dtype=float)
    p = weights / weights.sum()
    cdf = choice_cdf(p)
    a, b = make_rng(seed, "choice"), make_rng(seed, "choice")
    for _ in range(draws):
        assert draw_index(a, cdf) == int(b.choice(len(p), p=p))
    assert a.random() == b.random()  # the streams stay in step
