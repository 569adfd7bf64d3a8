"""The column dictionary of a table, generated from its record definition.

Every column and every nested field gets one entry: its path (``starts[].heading`` for a
field of the structs in a list, ``goal.clauses[].var`` for a field of a struct), its type,
its unit and its meaning. Top-level meanings and units come from :func:`emtp_bench.schema.
col`; nested ones from the Arrow field metadata set by :func:`emtp_bench.schema.doc_field`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pyarrow as pa


@dataclass(frozen=True)
class ColumnEntry:
    path: str
    type: str
    unit: str | None
    doc: str
    nullable: bool


def type_name(t: pa.DataType) -> str:
    """A short type name: ``string``, ``int32``, ``list<string>``, ``list<struct>``."""
    if pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
        return f"list<{type_name(t.value_type)}>"
    if pa.types.is_struct(t):
        return "struct"
    return str(t)


def _meta(field: pa.Field, key: str) -> str | None:
    value = (field.metadata or {}).get(key.encode())
    return None if value is None else value.decode()


def _nested(path: str, t: pa.DataType) -> list[ColumnEntry]:
    """Entries of the fields inside ``t`` (through lists) below column path ``path``."""
    while pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
        path += "[]"
        t = t.value_type
    if not pa.types.is_struct(t):
        return []
    out = []
    for child in t:
        child_path = f"{path}.{child.name}"
        doc = _meta(child, "doc")
        if doc is None:
            raise TypeError(f"nested field {child_path} has no doc; declare it with doc_field()")
        out.append(
            ColumnEntry(
                child_path, type_name(child.type), _meta(child, "unit"), doc, child.nullable
            )
        )
        out += _nested(child_path, child.type)
    return out


def column_dictionary(cls: type) -> list[ColumnEntry]:
    """Every column and nested field of record type ``cls``, in declaration order."""
    out = []
    for f in dataclasses.fields(cls):
        arrow = f.metadata["arrow"]
        out.append(
            ColumnEntry(
                f.name,
                type_name(arrow),
                f.metadata.get("unit"),
                f.metadata["doc"],
                f.metadata["nullable"],
            )
        )
        out += _nested(f.name, arrow)
    return out


def markdown_dictionary(cls: type) -> str:
    """The column dictionary of ``cls`` as a Markdown table."""
    lines = ["| column | type | unit | meaning |", "|---|---|---|---|"]
    for e in column_dictionary(cls):
        kind = e.type + (" (nullable)" if e.nullable else "")
        text = e.doc.replace("|", "\\|")
        lines.append(f"| `{e.path}` | {kind} | {e.unit or '-'} | {text} |")
    return "\n".join(lines) + "\n"
