"""Record definitions -> pyarrow schemas and JSON Schemas.

A persisted record is a frozen dataclass registered with :func:`record`. Each field is
declared with :func:`col`, which stores its Arrow type and a one-line description in the
field metadata (both live in :mod:`emtp_bench.records.declare`, so that the record modules
never import this one). From that single definition this module derives

* the Parquet/Arrow schema (:func:`arrow_schema`), used for every write, and
* the JSON Schema (:func:`json_schema`), committed under ``schemas/`` and drift-tested.

Never let pyarrow infer a schema: :func:`to_table` always builds arrays with the declared
types.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import pyarrow as pa

from emtp_bench.errors import SchemaDriftError, UnknownNameError
from emtp_bench.records.declare import REGISTRY, col, record

__all__ = [
    "all_schema_texts",
    "arrow_schema",
    "check_schemas",
    "col",
    "columns_to_table",
    "extra_schemas",
    "from_table",
    "json_schema",
    "record",
    "record_type",
    "registered_tables",
    "schema_text",
    "to_table",
    "write_schemas",
]

T = TypeVar("T")

# the registry of declared records; ``col`` and ``record`` are part of this module's API
_REGISTRY = REGISTRY
JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def registered_tables() -> dict[str, type]:
    """All registered record types by table name (importing every record module first)."""
    import emtp_bench.records  # noqa: F401  (registers the records)

    return dict(sorted(_REGISTRY.items()))


def record_type(table: str) -> type:
    tables = registered_tables()
    if table not in tables:
        raise UnknownNameError("table", table, tables)
    return tables[table]


def arrow_schema(cls: type) -> pa.Schema:
    """The Arrow schema of record type ``cls``, with field descriptions as metadata."""
    fields = [
        pa.field(
            f.name,
            f.metadata["arrow"],
            nullable=f.metadata["nullable"],
            metadata={"doc": f.metadata["doc"]},
        )
        for f in dataclasses.fields(cls)
    ]
    return pa.schema(fields, metadata={"table": cls.__table_name__})


def _json_type(arrow_type: pa.DataType) -> dict[str, Any]:
    if pa.types.is_string(arrow_type) or pa.types.is_large_string(arrow_type):
        return {"type": "string"}
    if pa.types.is_boolean(arrow_type):
        return {"type": "boolean"}
    if pa.types.is_integer(arrow_type):
        out: dict[str, Any] = {"type": "integer"}
        if pa.types.is_unsigned_integer(arrow_type):
            out["minimum"] = 0
        return out
    if pa.types.is_floating(arrow_type):
        return {"type": "number"}
    if pa.types.is_list(arrow_type) or pa.types.is_large_list(arrow_type):
        return {"type": "array", "items": _json_type(arrow_type.value_type)}
    if pa.types.is_fixed_size_list(arrow_type):
        size = arrow_type.list_size
        return {
            "type": "array",
            "items": _json_type(arrow_type.value_type),
            "minItems": size,
            "maxItems": size,
        }
    if pa.types.is_struct(arrow_type):
        props = {}
        required = []
        for child in arrow_type:
            props[child.name] = _json_type(child.type)
            if child.nullable:
                props[child.name] = {"anyOf": [props[child.name], {"type": "null"}]}
            else:
                required.append(child.name)
        return {
            "type": "object",
            "properties": props,
            "required": required,
            "additionalProperties": False,
        }
    raise TypeError(f"no JSON Schema mapping for Arrow type {arrow_type}")


def json_schema(cls: type) -> dict[str, Any]:
    """The JSON Schema (2020-12) of one row of ``cls``."""
    props: dict[str, Any] = {}
    required: list[str] = []
    for f in dataclasses.fields(cls):
        spec = _json_type(f.metadata["arrow"])
        spec = {"description": f.metadata["doc"], **spec}
        if f.metadata["nullable"]:
            spec = {"description": f.metadata["doc"], "anyOf": [_strip_doc(spec), {"type": "null"}]}
        else:
            required.append(f.name)
        props[f.name] = spec
    return {
        "$schema": JSON_SCHEMA_DIALECT,
        "$id": f"https://emtp-bench.dev/schemas/{cls.__table_name__}.schema.json",
        "title": cls.__table_name__,
        "description": cls.__table_doc__,
        "type": "object",
        "properties": props,
        "required": required,
        "additionalProperties": False,
    }


def _strip_doc(spec: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in spec.items() if k != "description"}


def schema_text(schema: Mapping[str, Any]) -> str:
    """Canonical JSON text of a schema (sorted keys, two-space indent, final newline)."""
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"


def extra_schemas() -> dict[str, dict[str, Any]]:
    """Schemas of documents that are not table rows (goals, submissions, recipes ...)."""
    from emtp_bench.records.documents import GOAL_JSON_SCHEMA, SUBMISSION_JSON_SCHEMA
    from emtp_bench.records.recipe import RECIPE_JSON_SCHEMA
    from emtp_bench.records.scores import SCORES_JSON_SCHEMA

    return {
        "goal": GOAL_JSON_SCHEMA,
        "recipe": RECIPE_JSON_SCHEMA,
        "scores": SCORES_JSON_SCHEMA,
        "submission": SUBMISSION_JSON_SCHEMA,
    }


def all_schema_texts() -> dict[str, str]:
    """File name under ``schemas/`` -> canonical text, for every persisted format."""
    out = {
        f"{name}.schema.json": schema_text(json_schema(cls))
        for name, cls in registered_tables().items()
    }
    for name, spec in extra_schemas().items():
        out[f"{name}.schema.json"] = schema_text(spec)
    return dict(sorted(out.items()))


def write_schemas(directory: Path) -> list[Path]:
    """Write every schema into ``directory``; return the files written."""
    from emtp_bench.io.atomic import atomic_write_text

    directory.mkdir(parents=True, exist_ok=True)
    expected = all_schema_texts()
    for stale in directory.glob("*.schema.json"):
        if stale.name not in expected:
            stale.unlink()
    written = []
    for name, text in expected.items():
        path = directory / name
        atomic_write_text(path, text)
        written.append(path)
    return written


def check_schemas(directory: Path) -> None:
    """Raise :class:`SchemaDriftError` if ``directory`` differs from the generated schemas."""
    expected = all_schema_texts()
    present = {p.name for p in directory.glob("*.schema.json")}
    problems = []
    for name, text in expected.items():
        path = directory / name
        if not path.exists():
            problems.append(f"{name} missing")
        elif path.read_text(encoding="utf-8") != text:
            problems.append(f"{name} differs from its record definition")
    for name in sorted(present - set(expected)):
        problems.append(f"{name} has no record definition")
    if problems:
        raise SchemaDriftError(
            f"schemas in {directory} drifted: "
            + "; ".join(problems)
            + ". Regenerate with `emtp-bench schemas write`."
        )


def to_table(cls: type[T], rows: Sequence[T] | Iterable[T]) -> pa.Table:
    """An Arrow table of ``rows`` (instances of ``cls``) with the declared schema."""
    rows = list(rows)
    schema = arrow_schema(cls)
    columns = {f.name: [getattr(r, f.name) for r in rows] for f in dataclasses.fields(cls)}
    return columns_to_table(cls, columns, schema=schema)


def columns_to_table(
    cls: type, columns: Mapping[str, Any], schema: pa.Schema | None = None
) -> pa.Table:
    """An Arrow table from column values (lists or arrays) with the declared schema."""
    schema = schema or arrow_schema(cls)
    missing = [f.name for f in schema if f.name not in columns]
    extra = [k for k in columns if k not in schema.names]
    if missing or extra:
        raise TypeError(f"{cls.__name__}: missing columns {missing}, unexpected columns {extra}")
    arrays = [pa.array(columns[f.name], type=f.type) for f in schema]
    return pa.Table.from_arrays(arrays, schema=schema)


def from_table(cls: type[T], table: pa.Table) -> list[T]:
    """Rows of ``table`` as instances of ``cls``."""
    names = [f.name for f in dataclasses.fields(cls)]
    data = table.select(names).to_pylist()
    return [cls(**row) for row in data]
