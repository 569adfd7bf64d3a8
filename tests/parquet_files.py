"""Comparing Parquet files written by possibly different pyarrow versions.

The bytes of a Parquet file depend on the writing library's version (page headers and
statistics); a file shipped in the package was written by the version of its day. Files
made twice in one environment are compared byte for byte elsewhere; a file against the
shipped one is compared by what it holds: the schema with its metadata, the rows, and the
row-group layout.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq


def assert_same_parquet(got: Path, shipped: Path) -> None:
    """``got`` holds the same schema (with metadata), rows and row groups as ``shipped``."""
    a, b = pq.ParquetFile(got), pq.ParquetFile(shipped)
    assert a.schema_arrow.equals(b.schema_arrow, check_metadata=True), (got, shipped)
    assert [a.metadata.row_group(k).num_rows for k in range(a.num_row_groups)] == [
        b.metadata.row_group(k).num_rows for k in range(b.num_row_groups)
    ], (got, shipped)
    assert a.read().equals(b.read(), check_metadata=True), f"{got} differs from {shipped}"
