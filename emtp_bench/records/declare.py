"""How a persisted record is declared: :func:`col` for a field, :func:`record` for its table.

Each field stores its Arrow type and a one-line description in the dataclass field
metadata; :func:`record` registers the dataclass under its table name in ``REGISTRY``.
:mod:`emtp_bench.schema` derives the Parquet and JSON Schemas from these declarations.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import pyarrow as pa

T = TypeVar("T")

REGISTRY: dict[str, type] = {}


def col(
    arrow_type: pa.DataType,
    doc: str,
    *,
    nullable: bool = False,
    default: Any = dataclasses.MISSING,
    unit: str | None = None,
):
    """Declare a record field with its Arrow type, description and unit (for the dataset
    card's column dictionary; None for names, ids and counts of things)."""
    metadata = {"arrow": arrow_type, "doc": doc, "nullable": nullable, "unit": unit}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def doc_field(
    name: str, arrow_type: pa.DataType, doc: str, *, unit: str | None = None, nullable: bool = False
) -> pa.Field:
    """A field of a nested (struct) type with its description and unit as Arrow metadata,
    so the column dictionary documents nested fields from the same definition."""
    metadata = {"doc": doc} if unit is None else {"doc": doc, "unit": unit}
    return pa.field(name, arrow_type, nullable=nullable, metadata=metadata)


def record(table: str, doc: str):
    """Register a frozen dataclass as the row type of persisted table ``table``."""

    def wrap(cls: type[T]) -> type[T]:
        if not dataclasses.is_dataclass(cls):
            raise TypeError(f"{cls.__name__} must be a dataclass")
        for f in dataclasses.fields(cls):
            if "arrow" not in f.metadata:
                raise TypeError(f"{cls.__name__}.{f.name} has no Arrow type; declare it with col()")
        cls.__table_name__ = table  # type: ignore[attr-defined]
        cls.__table_doc__ = doc  # type: ignore[attr-defined]
        if table in REGISTRY and REGISTRY[table] is not cls:
            raise TypeError(f"table '{table}' registered twice")
        REGISTRY[table] = cls
        return cls

    return wrap
