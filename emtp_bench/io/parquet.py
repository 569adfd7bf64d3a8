"""Parquet with explicit schemas and atomic writes.

Files are written from Arrow tables built with the record's declared schema, with fixed
writer options (zstd, no pandas metadata), so the same rows always give the same bytes.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TypeVar

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from emtp_bench.errors import InputError
from emtp_bench.io.atomic import atomic_write_bytes
from emtp_bench.io.stream import part_files
from emtp_bench.schema import arrow_schema, from_table, to_table

T = TypeVar("T")

WRITE_OPTIONS = {"compression": "zstd", "compression_level": 3, "use_dictionary": True}


def table_bytes(table: pa.Table, row_group_size: int | None = None) -> bytes:
    """Serialise ``table`` to Parquet bytes with the fixed writer options."""
    sink = io.BytesIO()
    pq.write_table(table, sink, row_group_size=row_group_size, **WRITE_OPTIONS)
    return sink.getvalue()


def write_table(table: pa.Table, path: Path, row_group_size: int | None = None) -> int:
    """Write ``table`` atomically to ``path`` (row groups of ``row_group_size`` rows,
    pyarrow's default when None); return the number of rows."""
    atomic_write_bytes(Path(path), table_bytes(table, row_group_size))
    return table.num_rows


def write_records(cls: type[T], rows: Sequence[T] | Iterable[T], path: Path) -> int:
    """Write record instances of ``cls`` to ``path`` with the declared schema."""
    return write_table(to_table(cls, rows), path)


def table_exists(path: Path) -> bool:
    """Whether ``path`` holds a table: a Parquet file or a partitioned dataset's parts."""
    return bool(part_files(path))


def _files(path: Path) -> list[Path]:
    files = part_files(path)
    if not files:
        raise InputError(path, None, "an existing Parquet file or partitioned dataset")
    return files


def table_schema(path: Path) -> pa.Schema:
    """The Arrow schema, with its metadata, of the table at ``path`` (a file or a
    partitioned dataset, whose parts share it)."""
    path = Path(path)
    try:
        return pq.read_schema(_files(path)[0])
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(path, None, "a readable Parquet file", got=str(exc)) from exc


def table_rows(path: Path) -> int:
    """Rows of the table at ``path``, from the footers of the files holding it."""
    path = Path(path)
    try:
        return sum(pq.ParquetFile(f).metadata.num_rows for f in _files(path))
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(path, None, "a readable Parquet file", got=str(exc)) from exc


def read_table(
    path: Path, cls: type | None = None, columns: Sequence[str] | None = None
) -> pa.Table:
    """Read a Parquet file, or a partitioned dataset (a directory of parts,
    :mod:`emtp_bench.io.stream`) as one table, only ``columns`` if given; if ``cls`` is
    given, check its schema matches the record."""
    path = Path(path)
    files = _files(path)
    columns = None if columns is None else list(columns)
    try:
        if len(files) == 1:
            table = pq.read_table(files[0], columns=columns)
        else:
            table = pa.concat_tables([pq.read_table(f, columns=columns) for f in files])
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(path, None, "a readable Parquet file", got=str(exc)) from exc
    if cls is not None:
        expected = arrow_schema(cls)
        if columns is not None:
            expected = pa.schema([f for f in expected if f.name in columns])
        for f in expected:
            if f.name not in table.schema.names:
                raise InputError(path, f.name, f"column of type {f.type}", got="no such column")
            got = table.schema.field(f.name).type
            if got != f.type:
                raise InputError(path, f.name, f"column of type {f.type}", got=str(got))
        try:
            table = table.select(expected.names).cast(expected)
        except (pa.ArrowInvalid, pa.ArrowTypeError) as exc:
            raise InputError(
                path, None, "the declared columns without nulls where none are allowed", str(exc)
            ) from None
    return table


def read_records(cls: type[T], path: Path) -> list[T]:
    return from_table(cls, read_table(path, cls))


def read_frame(
    path: Path, cls: type | None = None, columns: Sequence[str] | None = None
) -> pd.DataFrame:
    """A pandas DataFrame of a Parquet file or partitioned dataset (Arrow-backed strings
    and lists kept native)."""
    return read_table(path, cls, columns).to_pandas()
