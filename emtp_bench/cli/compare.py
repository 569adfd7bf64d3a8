"""``emtp-bench compare``: a leaderboard of score reports with paired differences."""

from __future__ import annotations

from pathlib import Path

import click

from emtp_bench.records.scores import FIGURES
from emtp_bench.scoring.report import HEADLINE


@click.command("compare")
@click.argument("scores", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--metric",
    type=click.Choice(list(FIGURES)),
    default=HEADLINE,
    show_default=True,
    help="Figure that ranks the submissions and is paired between neighbours.",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["markdown", "csv"]),
    default="markdown",
    show_default=True,
)
@click.option(
    "--out", type=click.Path(path_type=Path), default=None, help="Also write the table here."
)
def compare_command(scores: tuple[Path, ...], metric: str, fmt: str, out: Path | None) -> None:
    """Rank score reports (directories written by `emtp-bench score`) into a leaderboard.

    Example: emtp-bench compare scores/dtd-dta scores/random --metric SR@2L
    """
    from emtp_bench.io.atomic import atomic_write_text
    from emtp_bench.scoring.compare import csv_text, leaderboard, markdown, read_report

    board = leaderboard([read_report(path) for path in scores], metric)
    text = csv_text(board) if fmt == "csv" else markdown(board)
    click.echo(text, nl=False)
    if out is not None:
        atomic_write_text(out, text)
