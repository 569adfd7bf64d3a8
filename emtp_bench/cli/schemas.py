"""``emtp-bench schemas``: write or check the JSON Schemas under schemas/."""

from __future__ import annotations

from pathlib import Path

import click

from emtp_bench.cli.common import InputDirectory, OutputPath, console
from emtp_bench.schema import check_schemas, write_schemas


@click.group("schemas")
def schemas_group() -> None:
    """JSON Schemas generated from the record definitions.

    Example: emtp-bench schemas check --dir schemas
    """


@schemas_group.command("write")
@click.option("--out", type=OutputPath("dir"), default=Path("schemas"), help="Directory to write.")
def write_command(out: Path) -> None:
    """Regenerate every schema file.

    Example: emtp-bench schemas write --out schemas
    """
    for path in write_schemas(out):
        console.print(f"wrote {path}")


@schemas_group.command("check")
@click.option(
    "--dir",
    "directory",
    type=InputDirectory(),
    default=Path("schemas"),
    help="Directory holding the committed schema files.",
)
def check_command(directory: Path) -> None:
    """Fail if the schema files differ from the record definitions.

    Example: emtp-bench schemas check --dir schemas
    """
    check_schemas(directory)
    console.print(f"{directory}: schemas match the record definitions")
