"""``emtp-bench tasks``: sample tasks with implicit receptacles and masked variants."""

from __future__ import annotations

import click
from rich.table import Table

from emtp_bench.cli.common import (
    InputDirectory,
    InputFile,
    OutputPath,
    console,
    progress_bars,
    quiet_option,
)
from emtp_bench.errors import EmtpError
from emtp_bench.io.parquet import write_records
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.records.task import TASK_TYPES, TaskRow
from emtp_bench.scenes.store import read_scenes
from emtp_bench.tasks.sampler import SamplerConfig, SampleReport, sample_tasks


def _per_type(text: str) -> dict[str, int]:
    out = {}
    for part in text.split(","):
        key, _, value = part.partition("=")
        if key.strip() not in TASK_TYPES or not value.strip().isdigit():
            raise click.BadParameter(
                f"expected I=n,II=n,III=n,IV=n, got '{part}'", param_hint="'--per-type'"
            )
        out[key.strip()] = int(value)
    return out


@click.command("tasks")
@click.option(
    "--kb",
    "kb_dir",
    type=InputDirectory(),
    default=None,
    help="KB directory [default: bundled].",
)
@click.option(
    "--scenes",
    "scenes_path",
    required=True,
    type=InputFile(),
    help="scenes.parquet.",
)
@click.option("--out", required=True, type=OutputPath("file"), help="tasks.parquet to write.")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0))
@click.option(
    "--per-type", default="I=4,II=2,III=4", show_default=True, help="Base tasks per scene and type."
)
@click.option(
    "--mask-levels", default="0,1,2,3", show_default=True, help="Mask levels to generate."
)
@quiet_option()
def tasks_command(kb_dir, scenes_path, out, seed, per_type, mask_levels, quiet) -> None:
    """Sample Type I/II/III/IV tasks per scene, with masking augmentation.

    Example: emtp-bench tasks --scenes rooms.parquet --out tasks.parquet --per-type I=2,II=1
    """
    try:
        levels = tuple(int(v) for v in mask_levels.split(","))
    except ValueError:
        raise click.BadParameter(
            "expected numbers such as 0,1,2,3", param_hint="'--mask-levels'"
        ) from None
    if any(v < 0 or v > 3 for v in levels):
        raise click.BadParameter("mask levels run from 0 to 3", param_hint="'--mask-levels'")
    kb = KnowledgeBase.bundled() if kb_dir is None else KnowledgeBase.load(kb_dir)
    config = SamplerConfig(per_type=_per_type(per_type), mask_levels=levels)
    scenes = read_scenes(scenes_path)
    with progress_bars(not quiet) as progress:
        rows, report = sample_tasks(kb, scenes, config, seed, progress=progress)
    if not rows:
        reasons = "; ".join(f"{s}: {why}" for s, why in sorted(report.scenes_without_tasks.items()))
        raise EmtpError(f"{scenes_path}: no task can be sampled ({reasons[:500]})")
    write_records(TaskRow, rows, out)
    print_summary(report, len(scenes))
    console.print(f"Wrote {len(rows)} tasks to {out}")


def print_summary(report: SampleReport, n_scenes: int) -> None:
    table = Table(title=f"Tasks over {n_scenes} scenes", title_justify="left")
    table.add_column("by")
    table.add_column("counts")
    table.add_row("type", ", ".join(f"{k}: {v}" for k, v in sorted(report.by_type.items())))
    table.add_row("action", ", ".join(f"{k}: {v}" for k, v in sorted(report.by_action.items())))
    table.add_row("mask level", ", ".join(f"{k}: {v}" for k, v in sorted(report.by_level.items())))
    table.add_row(
        "dropped", ", ".join(f"{k}: {v}" for k, v in sorted(report.dropped.items())) or "none"
    )
    if report.scenes_without_tasks:
        table.add_row(
            "no tasks",
            ", ".join(f"{s} ({why})" for s, why in sorted(report.scenes_without_tasks.items())),
        )
    console.print(table)
