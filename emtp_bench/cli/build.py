"""``emtp-bench build``, ``validate`` and ``expert``."""

from __future__ import annotations

import json
from pathlib import Path

import click
from rich.table import Table

from emtp_bench.cli.common import (
    InputDirectory,
    OutputPath,
    SplitDirectory,
    console,
    executor_options,
    progress_bars,
    quiet_option,
    warn,
)
from emtp_bench.errors import InputError
from emtp_bench.executors import check_executor
from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import SPLIT_NAMES, load_recipe


@click.command("build")
@click.option(
    "--recipe",
    "recipe_path",
    required=True,
    type=click.Path(path_type=Path),
    help="Recipe file, or a shipped recipe: default, paper, tiny, million.",
)
@click.option(
    "--alfred",
    type=click.Path(path_type=Path),
    default=None,
    help="ALFRED checkout, for recipes that mine ALFRED or import its floor plans (paper).",
)
@click.option(
    "--out",
    type=OutputPath("dir"),
    default=Path("out"),
    help="Directory to build OUT/<recipe> in.",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 64),
    default=1,
    help="Processes building episodes, local or in a dask LocalCluster (the output does not "
    "depend on it).",
)
@executor_options
@quiet_option()
def build_command(
    recipe_path: Path,
    alfred: Path | None,
    out: Path,
    workers: int,
    executor: str,
    scheduler: str | None,
    quiet: bool,
) -> None:
    """Build a dataset: scenes, tasks, episodes and expert demonstrations per split.

    Example: emtp-bench build --recipe recipes/default.yaml --out out --workers 2
    (on a dask cluster: --executor dask --scheduler HOST:8786)
    """
    check_executor(executor, scheduler)
    recipe = load_recipe(recipe_path)
    if alfred is not None and not alfred.is_dir():
        raise InputError(alfred, None, "an ALFRED checkout directory (--alfred)")
    if alfred is not None and not recipe.uses_alfred:
        warn(
            f"--alfred {alfred} is not used: recipe '{recipe.name}' has kb.source "
            f"{recipe.get('kb', 'source')} and scenes.source {recipe.get('scenes', 'source')}"
        )
    with progress_bars(not quiet) as progress:
        report = build(
            recipe,
            out,
            alfred=alfred,
            workers=workers,
            progress=progress,
            executor=executor,
            scheduler=scheduler,
        )
    table = Table(title=f"Built recipe '{recipe.name}' into {report.out}", title_justify="left")
    for column in ("split", "scenes", "tasks", "episodes", "easy", "hard", "mean L"):
        table.add_column(column, justify="left" if column == "split" else "right")
    for split in SPLIT_NAMES:
        table.add_row(
            split,
            str(report.scenes[split]),
            str(report.tasks[split]),
            str(report.episodes[split]),
            str(report.episodes_by_setting[(split, "easy")]),
            str(report.episodes_by_setting[(split, "hard")]),
            f"{report.mean_l[split]:.1f}",
        )
    console.print(table)
    drops = dict(report.task_report.dropped) | {
        f"episode:{k}": v for k, v in report.episode_report.dropped.items()
    }
    console.print("Dropped: " + (", ".join(f"{k} {v}" for k, v in sorted(drops.items())) or "none"))
    console.print(
        f"Expert plans repaired for collisions: {report.episode_report.collision_repairs}"
    )
    levels = report.episode_report.placement_levels
    if any(k > 0 for k in levels):
        text = ", ".join(f"level {k}: {v}" for k, v in sorted(levels.items()))
        console.print(
            f"Agent placement relaxed for small rooms (docs/tasks_and_episodes.md): {text}"
        )
    team = report.episode_report.team
    if team["episodes"]:
        console.print(
            f"Type IV expert plans using every agent (team quota): "
            f"{team['kept_all_agents']} of {team['episodes']} "
            f"({100 * team['kept_all_agents'] / team['episodes']:.1f}%; first draw "
            f"{100 * team['first_draw_all_agents'] / team['episodes']:.1f}%)"
        )
    for scene_id, why in sorted(report.episode_report.scenes_without_episodes.items()):
        console.print(f"No episode in {scene_id}: {why}")


@click.command("validate")
@click.argument("directory", type=InputDirectory())
def validate_command(directory: Path) -> None:
    """Check a built dataset DIRECTORY (OUT/<recipe>) against its manifest (row counts,
    sha256, sizes, schema fingerprints) and schemas, and for split leakage.

    Example: emtp-bench validate out/default
    """
    from emtp_bench.pipeline.validate import validate_dataset

    checked = validate_dataset(directory)
    console.print(
        f"{directory}: {checked} files match the manifest (sha256, sizes, rows, schemas) and "
        "their schemas, the provenance figures match the tables; no leakage"
    )


@click.command("expert")
@click.option("--split", "split_dir", required=True, type=SplitDirectory(), help="Split directory.")
@click.option("--out", required=True, type=OutputPath("file"), help="Submission JSONL to write.")
def expert_command(split_dir: Path, out: Path) -> None:
    """Write the expert demonstrations of a split as a submission.

    Example: emtp-bench expert --split out/default/test_unseen --out expert.jsonl
    """
    from emtp_bench.io.atomic import atomic_open
    from emtp_bench.io.parquet import read_table
    from emtp_bench.records.episode import DemonstrationRow

    table = read_table(split_dir / "demonstrations.parquet", DemonstrationRow)
    with atomic_open(out) as handle:
        for row in table.to_pylist():
            line = {"episode_id": row["episode_id"], "actions": row["actions"]}
            handle.write((json.dumps(line, separators=(",", ":")) + "\n").encode())
    console.print(f"Wrote {table.num_rows} expert episodes to {out}")
