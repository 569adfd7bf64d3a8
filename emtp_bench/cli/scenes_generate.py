"""``emtp-bench scenes generate``: procedural single rooms into a scenes.parquet."""

from __future__ import annotations

from pathlib import Path

import click
from rich.table import Table

from emtp_bench.cli.common import InputDirectory, OutputPath, console, progress_bars, quiet_option
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.kb.vocab import ROOM_KINDS
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.procedural import generate_scenes, parse_kinds, summarize
from emtp_bench.scenes.store import write_scenes


@click.command("generate")
@click.option("--n", "n", required=True, type=click.IntRange(min=1), help="Number of scenes.")
@click.option("--seed", required=True, type=click.IntRange(min=0), help="Random seed.")
@click.option(
    "--kinds",
    default=",".join(ROOM_KINDS),
    show_default=True,
    help="Comma-separated room kinds, generated round-robin.",
)
@click.option(
    "--kb",
    "kb_dir",
    type=InputDirectory(),
    default=None,
    help="Knowledge base directory [default: the bundled one].",
)
@click.option("--out", required=True, type=OutputPath("file"), help="scenes.parquet to write.")
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Processes generating scenes (the output does not depend on it).",
)
@quiet_option()
def generate_command(
    n: int, seed: int, kinds: str, kb_dir: Path | None, out: Path, workers: int, quiet: bool
) -> None:
    """Generate N AI2-THOR-like single rooms from the knowledge base's room statistics.

    Example: emtp-bench scenes generate --n 8 --seed 0 --kinds kitchen,bedroom --out
    rooms.parquet
    """
    kind_list = parse_kinds(kinds)
    kb = KnowledgeBase.bundled() if kb_dir is None else KnowledgeBase.load(kb_dir)
    with progress_bars(not quiet) as progress:
        scenes = generate_scenes(kb, n, seed, kind_list, progress, workers)
    write_scenes(scenes, out)
    print_summary(scenes)
    console.print(f"Wrote {len(scenes)} scenes to {out}")


def print_summary(scenes: list[Scene]) -> None:
    """Per kind: scenes, mean navigable and footprint cells, instances, receptacle types."""
    table = Table(title="Procedural scenes (means per scene)", title_justify="left")
    columns = (
        "kind",
        "scenes",
        "cells",
        "footprint",
        "instances",
        "pickupables",
        "receptacle types",
    )
    for column in columns:
        table.add_column(column, justify="left" if column == "kind" else "right")
    for s in summarize(scenes):
        table.add_row(
            s.kind,
            str(s.scenes),
            f"{s.cells:.1f}",
            f"{s.footprint:.1f}",
            f"{s.instances:.1f}",
            f"{s.pickupables:.1f}",
            f"{s.receptacle_types:.1f}",
        )
    console.print(table)
