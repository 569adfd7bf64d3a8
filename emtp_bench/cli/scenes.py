"""``emtp-bench scenes``: import AI2-THOR floor plans from ALFRED data."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import click
from rich.table import Table

from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.cli.common import (
    OutputPath,
    console,
    on_bad_option,
    progress_bars,
    quiet_option,
)
from emtp_bench.cli.scenes_generate import generate_command
from emtp_bench.cli.scenes_house import house_command
from emtp_bench.io.parquet import write_records
from emtp_bench.records.scene import CoverageRow
from emtp_bench.scenes.store import write_scenes
from emtp_bench.scenes.thor import import_floor_plans


@click.group("scenes")
def scenes_group() -> None:
    """Build scene tables.

    Example: emtp-bench scenes generate --n 8 --seed 0 --out scenes.parquet
    """


scenes_group.add_command(generate_command)
scenes_group.add_command(house_command)


def _coverage_path(out: Path) -> Path:
    return out.with_name(out.stem + ".coverage.parquet")


@scenes_group.command("import")
@click.option("--alfred", required=True, type=click.Path(path_type=Path), help="ALFRED checkout.")
@click.option("--out", required=True, type=OutputPath("file"), help="scenes.parquet to write.")
@click.option(
    "--floor-plans",
    default=None,
    help="Comma-separated floor plan numbers (default: every layout present).",
)
@on_bad_option()
@quiet_option()
def import_command(
    alfred: Path, out: Path, floor_plans: str | None, on_bad: str, quiet: bool
) -> None:
    """Rebuild AI2-THOR floor plans; also writes <out>.coverage.parquet.

    Example: emtp-bench scenes import --alfred ../shared/alfred --out thor.parquet
    --floor-plans 1,201
    """
    numbers = None
    if floor_plans:
        try:
            numbers = [int(n.replace("FloorPlan", "")) for n in floor_plans.split(",") if n.strip()]
        except ValueError:
            raise click.BadParameter(
                "expected numbers such as 1,201,301", param_hint="'--floor-plans'"
            ) from None
    policy = BadInputPolicy(on_bad)
    with progress_bars(not quiet) as progress:
        scenes, coverage = import_floor_plans(alfred, policy, numbers, progress)
    write_scenes(scenes, out)
    cov_path = _coverage_path(out)
    write_records(CoverageRow, coverage, cov_path)
    print_coverage(scenes, coverage, policy)
    console.print(f"Wrote {len(scenes)} scenes to {out} and the coverage report to {cov_path}")


def print_coverage(scenes, coverage: list[CoverageRow], policy: BadInputPolicy) -> None:
    by_kind = Counter(s.kind for s in scenes)
    table = Table(title="Floor plans imported", title_justify="left")
    for column in ("kind", "floor plans", "cells", "instances", "unreachable"):
        table.add_column(column, justify="left" if column == "kind" else "right")
    for kind in sorted(by_kind):
        group = [s for s in scenes if s.kind == kind]
        table.add_row(
            kind,
            str(len(group)),
            str(sum(s.n_cells for s in group)),
            str(sum(len(s.objects) for s in group)),
            str(sum(len(s.unreachable) for s in group)),
        )
    console.print(table)
    missing = Counter(t for c in coverage for t in c.missing_types)
    if missing:
        text = ", ".join(f"{t} ({n})" for t, n in missing.most_common(12))
        console.print(f"Listed in objects.json but not reconstructed (floor plans): {text}")
    without_surfaces = sorted(_no_plan_ids(scenes), key=lambda s: int(s.replace("FloorPlan", "")))
    if without_surfaces:
        console.print(
            "Only openable receptacles known (no plans in ALFRED): " + ", ".join(without_surfaces)
        )
    if policy.dropped:
        console.print(
            "Dropped: " + ", ".join(f"{r} ({n})" for r, n in sorted(policy.dropped.items()))
        )


def _no_plan_ids(scenes) -> set[str]:
    out = set()
    for s in scenes:
        surfaces = [o for o in s.objects if o.receptacle and not o.openable and not o.pickupable]
        if not surfaces:
            out.add(s.scene_id)
    return out
