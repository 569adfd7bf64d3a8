"""Streaming Parquet writes: tables appended as they come, in bounded memory.

A :class:`TableWriter` buffers appended rows until it holds ``row_group_rows`` of them and
writes them as one row group (the last group holds the rest), so the bytes depend only on
the rows and their order, never on how they were cut into appends. It holds the rows
waiting for their row group as compressed Arrow IPC (about a sixth of their Arrow
size), and about two row groups uncompressed while it writes one. With the same row-group
size, the file equals what :func:`emtp_bench.io.parquet.write_table` writes for the whole
table at once; a table of at most ``row_group_rows`` rows gives the same bytes as
``write_table`` with its defaults.

A table of more than ``file_row_groups`` row groups becomes a partitioned dataset: a
directory ``NAME.parquet/`` of ``part-00000.parquet``, ``part-00001.parquet``, ... (each
of ``file_row_groups`` groups but the last), which ``pyarrow.dataset``, pandas and
:func:`~emtp_bench.io.parquet.read_table` read as one table, in part order.

A process that makes the rows elsewhere (a build worker) hands them over as
:class:`PackedTable` (:func:`pack_table`): bytes, which pickle and unpickle for nothing,
against several milliseconds for a scene's Arrow tables. The writer takes either.

Writes are atomic: everything goes to a hidden temporary sibling that replaces ``path``
only on :meth:`TableWriter.close`; an exception (or a crash) leaves no half-written file
at ``path``. (Replacing an existing file by a partitioned dataset, or the reverse, moves
the old one aside first: a crash in that instant leaves neither at ``path``.)
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.ipc
import pyarrow.parquet as pq

from emtp_bench.errors import EmtpError, OutputError
from emtp_bench.io.atomic import publish_mode

PART_FORMAT = "part-{:05d}.parquet"
#: row groups per file before a table is written as a partitioned dataset
FILE_ROW_GROUPS = 8


def part_files(path: Path) -> list[Path]:
    """The files holding the table at ``path``: itself, or a partitioned dataset's parts
    in order (empty if there is neither)."""
    path = Path(path)
    if path.is_file():
        return [path]
    if path.is_dir():
        return sorted(p for p in path.glob("part-*.parquet") if p.is_file())
    return []


@dataclass(frozen=True)
class PackedTable:
    """A table as one Arrow IPC stream compressed with zstd (``data``; ``size`` bytes
    uncompressed), with its row count and, when packed with a sort key, that column's
    name and first and last values (checked to increase strictly through the table)."""

    data: bytes
    size: int
    num_rows: int
    sort_key: str | None = None
    first_key: object = None
    last_key: object = None


def pack_table(table: pa.Table, sort_key: str | None = None) -> PackedTable:
    """``table`` as a :class:`PackedTable`: about a sixth of its memory, and a copy (a
    table unpickled from a worker's message no longer keeps the message alive). One
    compression call per table: compressing each buffer (the IPC writer's own option)
    costs ten times more on a scene's small tables. The compressed stream is kept as
    ``bytes`` of its own length: ``pa.compress`` into an Arrow buffer keeps the codec's
    worst-case allocation, about the stream's whole size."""
    first = last = None
    if sort_key is not None and table.num_rows:
        first, last = increasing_bounds(table.column(sort_key), sort_key)
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    raw = sink.getvalue()
    data = pa.compress(raw, codec="zstd", asbytes=True)
    return PackedTable(data, raw.size, table.num_rows, sort_key, first, last)


def unpack_table(packed: PackedTable) -> pa.Table:
    """The table of :func:`pack_table`."""
    buffer = pa.decompress(packed.data, packed.size, codec="zstd")
    return pa.ipc.open_stream(buffer).read_all()


def increasing_bounds(keys: pa.ChunkedArray | pa.Array, name: str) -> tuple[object, object]:
    """The first and last of ``keys``, which must increase strictly (else an error)."""
    if isinstance(keys, pa.ChunkedArray):
        keys = keys.combine_chunks()
    if len(keys) > 1 and not pc.all(pc.less(keys[:-1], keys[1:])).as_py():
        raise EmtpError(f"rows out of '{name}' order within one table; they must come sorted")
    return keys[0].as_py(), keys[-1].as_py()


class TableWriter:
    """Append tables of one schema; :meth:`close` publishes the file (or the parts).

    ``sort_key``: a column whose values must increase strictly across everything
    appended (the writer refuses rows out of order rather than write another order)."""

    def __init__(
        self,
        path: Path,
        schema: pa.Schema,
        row_group_rows: int,
        file_row_groups: int = FILE_ROW_GROUPS,
        sort_key: str | None = None,
        options: dict | None = None,
    ):
        from emtp_bench.io.parquet import WRITE_OPTIONS

        if row_group_rows < 1 or file_row_groups < 1:
            raise EmtpError("row groups need at least one row and files at least one group")
        self.path = Path(path)
        self.schema = schema
        self.row_group_rows = int(row_group_rows)
        self.file_row_groups = int(file_row_groups)
        self.sort_key = sort_key
        self.options = dict(WRITE_OPTIONS if options is None else options)
        self.rows = 0  # rows written or buffered
        self._buffer: list[PackedTable] = []  # appended rows, compressed IPC
        self._buffered = 0
        self._last_key = None
        self._parts: list[tuple[Path, int]] = []  # (temporary file, rows) of closed parts
        self._writer: pq.ParquetWriter | None = None
        self._part_path: Path | None = None
        self._part_groups = 0
        self._part_rows = 0
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._tmp = Path(
                tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
            )
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from exc
        self._closed = False

    # appending -----------------------------------------------------------------------
    def write(self, table: pa.Table | PackedTable) -> None:
        """Append ``table``'s rows (its schema must be the writer's; a
        :class:`PackedTable` is checked when its rows are read for their row group, and
        must have been packed with the writer's sort key)."""
        if isinstance(table, PackedTable):
            packed = table
        else:
            self._check_schema(table.schema)
            if table.num_rows == 0:
                return
            try:
                packed = pack_table(table, self.sort_key)
            except EmtpError as exc:
                raise EmtpError(f"{self.path}: {exc}") from None
        if packed.num_rows == 0:
            return
        if self.sort_key is not None:
            if packed.sort_key != self.sort_key:
                raise EmtpError(
                    f"{self.path}: packed rows bound by '{packed.sort_key}', "
                    f"expected '{self.sort_key}'"
                )
            self._check_order(packed.first_key, packed.last_key)
        self._buffer.append(packed)
        self._buffered += packed.num_rows
        self.rows += packed.num_rows
        while self._buffered >= self.row_group_rows:
            combined = self._buffered_table()
            self._write_group(combined.slice(0, self.row_group_rows))
            rest = combined.slice(self.row_group_rows)
            del combined
            self._buffer = [pack_table(rest)] if rest.num_rows else []
            self._buffered = rest.num_rows

    def _check_schema(self, schema: pa.Schema) -> None:
        if not schema.equals(self.schema, check_metadata=False):
            raise EmtpError(f"{self.path}: appended rows have another schema than the table's")

    def _buffered_table(self) -> pa.Table:
        tables = [unpack_table(b) for b in self._buffer]
        for table in tables:
            self._check_schema(table.schema)
        return pa.concat_tables(tables).combine_chunks()

    def _check_order(self, first, last) -> None:
        if self._last_key is not None and not self._last_key < first:
            raise EmtpError(
                f"{self.path}: rows out of '{self.sort_key}' order (after "
                f"{self._last_key!r} came {first!r}); the stream must arrive sorted"
            )
        self._last_key = last

    def _write_group(self, group: pa.Table) -> None:
        if self._writer is not None and self._part_groups >= self.file_row_groups:
            self._close_part()
        if self._writer is None:
            self._part_path = self._tmp / PART_FORMAT.format(len(self._parts))
            self._writer = pq.ParquetWriter(str(self._part_path), self.schema, **self.options)
            self._part_groups = self._part_rows = 0
        self._writer.write_table(group, row_group_size=self.row_group_rows)
        self._part_groups += 1
        self._part_rows += group.num_rows

    def _close_part(self) -> None:
        assert self._writer is not None and self._part_path is not None
        self._writer.close()
        self._writer = None
        with open(self._part_path, "rb") as handle:
            os.fsync(handle.fileno())
        publish_mode(self._part_path)
        self._parts.append((self._part_path, self._part_rows))

    # finishing -----------------------------------------------------------------------
    def close(self) -> list[tuple[Path, int]]:
        """Write the last row group and publish ``path``; return each file written
        with its rows (``path`` itself, or the parts of the partitioned dataset)."""
        if self._closed:
            raise EmtpError(f"{self.path}: the writer is already closed")
        try:
            if self._buffered or self.rows == 0:
                # an empty table is one empty row group, as pyarrow writes it at once
                rest = self._buffered_table() if self._buffer else self.schema.empty_table()
                self._write_group(rest)
            self._buffer, self._buffered = [], 0
            self._close_part()
            out = self._publish()
        except OSError as exc:
            self.abort()
            raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from exc
        except BaseException:
            self.abort()
            raise
        self._closed = True
        return out

    def _publish(self) -> list[tuple[Path, int]]:
        single = len(self._parts) == 1
        old = None
        if self.path.is_dir() or (not single and self.path.exists()):
            old = self._tmp.with_name(self._tmp.name + ".old")  # a file and a directory
            os.replace(self.path, old)  # cannot replace each other: move the old one aside
        if single:
            ((tmp, rows),) = self._parts
            os.replace(tmp, self.path)
            shutil.rmtree(self._tmp, ignore_errors=True)
            out = [(self.path, rows)]
        else:
            publish_mode(self._tmp, directory=True)
            os.replace(self._tmp, self.path)
            out = [(self.path / tmp.name, rows) for tmp, rows in self._parts]
        if old is not None:
            shutil.rmtree(old) if old.is_dir() else old.unlink()
        return out

    def abort(self) -> None:
        """Drop everything written so far; ``path`` is left as it was."""
        if self._writer is not None:
            with contextlib.suppress(OSError, pa.ArrowException):
                self._writer.close()
            self._writer = None
        shutil.rmtree(self._tmp, ignore_errors=True)
        self._buffer, self._buffered = [], 0
        self._closed = True

    def __enter__(self) -> TableWriter:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is not None:
            self.abort()
        elif not self._closed:
            self.close()
