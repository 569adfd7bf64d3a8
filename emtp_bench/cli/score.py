"""``emtp-bench score``: replay a submission on a split and report SR/SPL."""

from __future__ import annotations

from pathlib import Path

import click

from emtp_bench.cli.common import (
    InputFile,
    OutputPath,
    SplitDirectory,
    console,
    executor_options,
    progress_bars,
    quiet_option,
)
from emtp_bench.executors import check_executor
from emtp_bench.scoring.report import markdown_table
from emtp_bench.scoring.score import score


@click.command("score")
@click.option("--split", "split_dir", required=True, type=SplitDirectory(), help="Split directory.")
@click.option("--submission", required=True, type=InputFile(), help="Submission JSONL.")
@click.option(
    "--out",
    required=True,
    type=OutputPath("dir"),
    help="Report directory (scores.json, results.parquet, table.md).",
)
@click.option(
    "--answers",
    type=InputFile(),
    default=None,
    help="Private answer key of a public split's release (emtp-bench release).",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 64),
    default=1,
    help="Processes replaying episodes, local or in a dask LocalCluster (the report does not "
    "depend on it).",
)
@executor_options
@quiet_option()
def score_command(
    split_dir: Path,
    submission: Path,
    out: Path,
    answers: Path | None,
    workers: int,
    executor: str,
    scheduler: str | None,
    quiet: bool,
) -> None:
    """Validate, replay and score; write scores.json, results.parquet and table.md.

    Example: emtp-bench score --split out/default/test_unseen --submission expert.jsonl
    --out scores/expert (on a dask cluster: --executor dask --scheduler HOST:8786)
    """
    check_executor(executor, scheduler)
    with progress_bars(not quiet) as progress:
        report = score(
            split_dir,
            submission,
            out,
            progress,
            answers=answers,
            workers=workers,
            executor=executor,
            scheduler=scheduler,
        )
    console.print(markdown_table(report.scores, title=report.title), markup=False)
    if report.missing:
        shown = ", ".join(report.missing[:10])
        more = f" and {len(report.missing) - 10} more" if len(report.missing) > 10 else ""
        console.print(f"Missing episodes (scored as failures): {shown}{more}")
    console.print(f"Wrote {out}/scores.json, results.parquet and table.md")
