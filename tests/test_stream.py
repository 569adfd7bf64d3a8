"""emtp_bench.io.stream: streaming Parquet writes equal the in-memory writer, a
partitioned dataset reads as one table, and a failed write leaves nothing."""

from __future__ import annotations

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emtp_bench.errors import EmtpError
from emtp_bench.io.parquet import read_table, table_bytes
from emtp_bench.io.stream import TableWriter, pack_table, part_files, unpack_table

SCHEMA = pa.schema(
    [
        pa.field("id", pa.string(), nullable=False),
        pa.field("n", pa.int64(), nullable=False),
        pa.field("words", pa.list_(pa.string()), nullable=False),
        pa.field("x", pa.float64(), nullable=True),
    ],
    metadata={"table": "example"},
)


def example(n: int, start: int = 0) -> pa.Table:
    rows = range(start, start + n)
    return pa.table(
        {
            "id": [f"row-{k:06d}" for k in rows],
            "n": [k * 7 % 11 for k in rows],
            "words": [["a", "b" * (k % 5), str(k)][: k % 4] for k in rows],
            "x": [None if k % 3 == 0 else k / 3 for k in rows],
        },
        schema=SCHEMA,
    )


def stream(path, table: pa.Table, cuts: list[int], row_group_rows: int, file_row_groups=8):
    """Write ``table`` through a TableWriter in pieces cut at ``cuts``."""
    bounds = [0, *sorted(c for c in cuts if 0 < c < table.num_rows), table.num_rows]
    with TableWriter(path, SCHEMA, row_group_rows, file_row_groups, sort_key="id") as writer:
        for a, b in zip(bounds, bounds[1:], strict=False):
            writer.write(table.slice(a, b - a))
    return writer


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(0, 60),
    row_group_rows=st.integers(1, 70),
    cuts=st.lists(st.integers(0, 60), max_size=8),
)
def test_streaming_equals_the_in_memory_writer(tmp_path_factory, n, row_group_rows, cuts):
    path = tmp_path_factory.mktemp("stream") / "t.parquet"
    table = example(n)
    stream(path, table, cuts, row_group_rows, file_row_groups=1000)
    assert path.read_bytes() == table_bytes(table, row_group_size=row_group_rows)
    if n <= row_group_rows:  # one group: what pyarrow writes with its defaults
        assert path.read_bytes() == table_bytes(table)
    assert pq.ParquetFile(path).metadata.num_row_groups == max(1, -(-n // row_group_rows))


def test_bytes_do_not_depend_on_how_rows_were_cut(tmp_path):
    table = example(100)
    digests = set()
    for k, cuts in enumerate([[], [1], list(range(0, 100, 3)), [50, 51, 99]]):
        path = tmp_path / f"t{k}.parquet"
        stream(path, table, cuts, row_group_rows=16, file_row_groups=2)
        digests.add(tuple(p.read_bytes() for p in part_files(path)))
    assert len(digests) == 1


def test_a_partitioned_dataset_reads_as_one_table(tmp_path):
    path = tmp_path / "t.parquet"
    table = example(100)
    writer = stream(path, table, [10, 33, 70], row_group_rows=8, file_row_groups=3)
    parts = part_files(path)
    assert path.is_dir()
    assert [p.name for p in parts] == [f"part-{k:05d}.parquet" for k in range(5)]
    assert [pq.ParquetFile(p).metadata.num_rows for p in parts] == [24, 24, 24, 24, 4]
    assert writer.rows == 100
    assert read_table(path).equals(table)
    assert ds.dataset(path, format="parquet").to_table().equals(table)
    frame = pd.read_parquet(path)
    assert frame["id"].tolist() == table.column("id").to_pylist()
    assert frame["n"].tolist() == table.column("n").to_pylist()
    # each part is what the in-memory writer gives for its rows
    for k, p in enumerate(parts):
        rows = table.slice(24 * k, 24)
        assert p.read_bytes() == table_bytes(rows, row_group_size=8)


def test_a_table_of_at_most_one_file_is_a_plain_file(tmp_path):
    path = tmp_path / "t.parquet"
    stream(path, example(24), [5], row_group_rows=8, file_row_groups=3)
    assert path.is_file()
    assert read_table(path).equals(example(24))


def test_an_empty_table_equals_the_in_memory_writers(tmp_path):
    path = tmp_path / "t.parquet"
    with TableWriter(path, SCHEMA, 8) as writer:
        writer.write(example(0))
    assert path.read_bytes() == table_bytes(example(0))


def test_a_failed_write_leaves_nothing(tmp_path):
    path = tmp_path / "t.parquet"
    with pytest.raises(RuntimeError, match="killed"), TableWriter(path, SCHEMA, 4, 2) as writer:
        writer.write(example(30))  # several parts written already
        raise RuntimeError("killed while streaming")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_rewrite_keeps_the_old_file(tmp_path):
    path = tmp_path / "t.parquet"
    stream(path, example(5), [], row_group_rows=8)
    before = path.read_bytes()
    with pytest.raises(RuntimeError), TableWriter(path, SCHEMA, 8) as writer:
        writer.write(example(9))
        raise RuntimeError("killed")
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["t.parquet"]


def test_a_partitioned_dataset_replaces_a_file_and_back(tmp_path):
    path = tmp_path / "t.parquet"
    stream(path, example(5), [], row_group_rows=8)
    stream(path, example(40), [], row_group_rows=8, file_row_groups=2)
    assert path.is_dir() and read_table(path).equals(example(40))
    stream(path, example(5), [], row_group_rows=8)
    assert path.is_file() and read_table(path).equals(example(5))
    assert [p.name for p in tmp_path.iterdir()] == ["t.parquet"]


def test_rows_out_of_order_are_refused(tmp_path):
    path = tmp_path / "t.parquet"
    with (
        pytest.raises(EmtpError, match="rows out of 'id' order"),
        TableWriter(path, SCHEMA, 8, sort_key="id") as writer,
    ):
        writer.write(example(5, start=10))
        writer.write(example(5, start=0))
    assert not path.exists()


def test_another_schema_is_refused(tmp_path):
    path = tmp_path / "t.parquet"
    with pytest.raises(EmtpError, match="another schema"), TableWriter(path, SCHEMA, 8) as writer:
        writer.write(example(3).drop_columns(["x"]))
    assert list(tmp_path.iterdir()) == []


def test_buffered_rows_hold_only_their_compressed_size(tmp_path):
    """Rows waiting for their row group are kept compressed: once the appended table is
    gone, the Arrow memory still held is far below the table's own size."""
    pool = pa.default_memory_pool()
    table = example(20_000)
    before = pool.bytes_allocated()
    with TableWriter(tmp_path / "t.parquet", SCHEMA, 50_000, sort_key="id") as writer:
        writer.write(table)
        size = table.nbytes
        del table
        held = pool.bytes_allocated() - before + size
        assert held < size / 4, f"{held} bytes of Arrow memory held for {size} bytes of rows"
    assert read_table(tmp_path / "t.parquet").num_rows == 20_000


def test_packed_tables_write_the_same_bytes(tmp_path):
    """Rows handed over packed (as build workers do) give the file appended tables give."""
    table = example(50)
    stream(tmp_path / "plain.parquet", table, [7, 30], 16, file_row_groups=2)
    with TableWriter(tmp_path / "packed.parquet", SCHEMA, 16, 2, sort_key="id") as writer:
        for a, b in [(0, 7), (7, 30), (30, 50)]:
            writer.write(pack_table(table.slice(a, b - a), "id"))
    plain, packed = part_files(tmp_path / "plain.parquet"), part_files(tmp_path / "packed.parquet")
    assert len(plain) == len(packed) == 2
    assert [p.read_bytes() for p in plain] == [p.read_bytes() for p in packed]
    assert unpack_table(pack_table(table)).equals(table)


def test_packed_tables_are_checked(tmp_path):
    with pytest.raises(EmtpError, match="within one table"):
        pack_table(example(5).take([1, 0, 2, 3, 4]), "id")
    path = tmp_path / "t.parquet"
    unbound, later, earlier = pack_table(example(3)), example(5, 10), example(5, 0)
    cases = [
        ("bound by 'None', expected 'id'", "id", [unbound]),
        ("rows out of 'id' order", "id", [pack_table(later, "id"), pack_table(earlier, "id")]),
        ("another schema", None, [pack_table(example(5).drop_columns(["x"]))]),
    ]
    for message, key, appends in cases:
        writer = TableWriter(path, SCHEMA, 4, sort_key=key)
        with pytest.raises(EmtpError, match=message), writer as w:
            for packed in appends:
                w.write(packed)
    assert list(tmp_path.iterdir()) == []
