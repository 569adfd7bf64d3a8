"""``emtp-bench release``: a public copy of a build and its private answer key."""

from __future__ import annotations

from pathlib import Path

import click

from emtp_bench.cli.common import console
from emtp_bench.pipeline.recipe import SPLIT_NAMES


@click.command("release")
@click.option(
    "--dataset", required=True, type=click.Path(path_type=Path), help="A built dataset directory."
)
@click.option(
    "--out", required=True, type=click.Path(path_type=Path), help="Public release directory."
)
@click.option(
    "--answers",
    required=True,
    type=click.Path(path_type=Path),
    help="Private answer key (Parquet) to write; keep it outside the release.",
)
@click.option(
    "--withhold",
    multiple=True,
    type=click.Choice(SPLIT_NAMES),
    default=("valid_unseen", "test_unseen"),
    show_default=True,
    help="Splits whose answers go to the key (repeat the option for several).",
)
def release_command(dataset: Path, out: Path, answers: Path, withhold: tuple[str, ...]) -> None:
    """Export a public release (answers withheld) and its private answer key.

    Example: emtp-bench release --dataset out/default --out release/default --answers
    answers/default.parquet
    """
    from emtp_bench.release.export import release

    report = release(dataset, out, answers, withhold)
    for split in SPLIT_NAMES:
        if split in report.withheld:
            console.print(
                f"{split}: {report.episodes[split]} public episodes in "
                f"{report.scenes[split]} scenes, answers withheld"
            )
        else:
            console.print(f"{split}: {report.episodes[split]} episodes, copied whole")
    console.print(f"Wrote the release to {report.out} (dataset card: {report.out}/README.md)")
    console.print(f"Wrote the answer key to {report.answers} (sha256 {report.answers_sha256})")
