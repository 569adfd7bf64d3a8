"""``emtp-bench scenes compose``: join single-room scenes into houses (Hard setting)."""

from __future__ import annotations

import time
from pathlib import Path

import click
from rich.table import Table

from emtp_bench.cli.common import InputFile, OutputPath, console, progress_bars, quiet_option
from emtp_bench.scenes.house import DEFAULT_KINDS, ROOM_KINDS, compose_houses, door_pairs
from emtp_bench.scenes.model import GRID, Scene
from emtp_bench.scenes.store import read_scenes, write_scenes


def _parse_kinds(value: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in value.split(",") if k.strip())
    if not kinds:
        raise click.BadParameter(
            "expected room kinds such as kitchen,bedroom", param_hint="'--kinds'"
        )
    for kind in kinds:
        if kind not in ROOM_KINDS:
            raise click.BadParameter(
                f"unknown room kind '{kind}'; known: {', '.join(ROOM_KINDS)}",
                param_hint="'--kinds'",
            )
    return kinds


@click.command("compose")
@click.option(
    "--scenes",
    "scenes_path",
    required=True,
    type=InputFile(),
    help="scenes.parquet holding single-room scenes.",
)
@click.option("--n", "n", required=True, type=click.IntRange(min=1), help="Houses to build.")
@click.option("--seed", required=True, type=click.IntRange(min=0), help="Seed of the layouts.")
@click.option("--out", required=True, type=OutputPath("file"), help="houses.parquet to write.")
@click.option(
    "--kinds",
    default=",".join(DEFAULT_KINDS),
    show_default=True,
    help="Comma-separated room kinds, one room of each per house.",
)
@quiet_option()
def house_command(scenes_path: Path, n: int, seed: int, out: Path, kinds: str, quiet: bool) -> None:
    """Compose N houses, each with one room per kind, joined by doors.

    Example: emtp-bench scenes compose --scenes rooms.parquet --n 2 --seed 0 --out
    houses.parquet
    """
    wanted = _parse_kinds(kinds)
    scenes = read_scenes(scenes_path)
    started = time.perf_counter()
    with progress_bars(not quiet) as progress:
        houses = compose_houses(scenes, n, seed, wanted, progress)
    elapsed = time.perf_counter() - started
    write_scenes(houses, out)
    print_summary(houses, elapsed)
    console.print(f"Wrote {len(houses)} houses to {out}")


def print_summary(houses: list[Scene], seconds: float) -> None:
    """A table of houses, mean navigable cells, doors and door cells per house."""
    count = max(len(houses), 1)
    table = Table(title="Houses composed", title_justify="left")
    for column in ("houses", "rooms", "mean cells", "doors/house", "door cells/house", "s/house"):
        table.add_column(column, justify="right")
    table.add_row(
        str(len(houses)),
        f"{sum(len(h.rooms) for h in houses) / count:.1f}",
        f"{sum(h.n_cells for h in houses) / count:.1f}",
        f"{sum(len(door_pairs(h)) for h in houses) / count:.2f}",
        f"{sum(len(h.doors) for h in houses) / count:.1f}",
        f"{seconds / count:.3f}",
    )
    console.print(table)
    area = sum(h.n_cells for h in houses) / count * GRID * GRID
    unreachable = sum(len(h.unreachable) for h in houses)
    console.print(
        f"Mean navigable area {area:.1f} m2; instances without an interaction pose: {unreachable}"
    )
