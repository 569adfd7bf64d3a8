"""``emtp-bench mine``: mine a knowledge base from an ALFRED checkout."""

from __future__ import annotations

import json
from pathlib import Path

import click
from rich.table import Table

from emtp_bench.alfred.checkout import SPLITS
from emtp_bench.cli.common import (
    InputFile,
    OutputPath,
    console,
    on_bad_option,
    progress_bars,
    quiet_option,
)
from emtp_bench.errors import InputError
from emtp_bench.kb.build import MineReport, mine
from emtp_bench.kb.store import KnowledgeBase

SHOWCASE_PAIRS = (
    ("heat", "Bread"),
    ("cool", "Apple"),
    ("clean", "Mug"),
    ("put", "Book"),
    ("throw", "Apple"),
)


@click.command("mine")
@click.option(
    "--alfred", "alfred", required=True, type=click.Path(path_type=Path), help="ALFRED checkout."
)
@click.option("--out", required=True, type=OutputPath("dir"), help="KB directory to write.")
@click.option(
    "--splits",
    default=None,
    help=f"Comma-separated splits (default: all present; known: {', '.join(SPLITS)}).",
)
@click.option(
    "--train-floor-plans",
    "plans_file",
    default=None,
    type=InputFile(),
    help="A split file (splits/ai2thor.json): mine only trajectories of its train floor plans.",
)
@on_bad_option()
@click.option(
    "--workers", default=2, show_default=True, type=click.IntRange(1, 64), help="Parser processes."
)
@quiet_option()
def mine_command(
    alfred: Path,
    out: Path,
    splits: str | None,
    plans_file: Path | None,
    on_bad: str,
    workers: int,
    quiet: bool,
) -> None:
    """Mine triples, affordances, placement, lexicon, room statistics and graded answers
    from ALFRED (with the shipped human votes).

    Example: emtp-bench mine --alfred ../shared/alfred --out kb --train-floor-plans
    splits/ai2thor.json
    """
    split_list = [s.strip() for s in splits.split(",") if s.strip()] if splits else None
    plans = read_train_floor_plans(plans_file) if plans_file else None
    with progress_bars(not quiet) as progress:
        report = mine(
            alfred,
            out,
            split_list,
            on_bad=on_bad,
            workers=workers,
            progress=progress,
            floor_plans=plans,
        )
    print_summary(report, KnowledgeBase.load(out), out)


def read_train_floor_plans(path: Path) -> set[str]:
    """The ``train`` list of a split file, with a clear error when it has none."""
    try:
        body = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(path, None, "a JSON split file", str(exc)) from None
    train = body.get("train") if isinstance(body, dict) else None
    if not isinstance(train, list) or not all(isinstance(x, str) for x in train):
        raise InputError(path, "train", "a list of floor-plan names", repr(train)[:80])
    return set(train)


def print_summary(report: MineReport, kb: KnowledgeBase, out: Path) -> None:
    reads = Table(title="Trajectories read", title_justify="left")
    for column in ("split", "files", "kept", "dropped"):
        reads.add_column(column, justify="right" if column != "split" else "left")
    for split in report.splits:
        files = report.stats.files.get(split, 0)
        kept = report.stats.kept.get(split, 0)
        reads.add_row(split, str(files), str(kept), str(files - kept))
    console.print(reads)
    if report.policy.dropped:
        drops = Table(
            title=f"Dropped by reason (--on-bad {report.policy.mode})", title_justify="left"
        )
        drops.add_column("reason")
        drops.add_column("count", justify="right")
        drops.add_column("first example")
        for reason, n in sorted(report.policy.dropped.items()):
            drops.add_row(reason, str(n), report.policy.examples.get(reason, ""))
        console.print(drops)
        for warning in report.policy.warnings:
            console.print(f"[yellow]warning:[/] {warning}")
    else:
        console.print("Dropped: none")
    triples = kb.tables["triples"]
    attested = triples[triples["source"] == "alfred"]
    console.print(
        f"Trajectories with a plan: {report.trajectories_with_plan}; "
        f"triples: {len(triples)} ({len(attested)} attested, "
        f"{len(triples) - len(attested)} prior); "
        f"floor plans: {report.floor_plans}; sentences parsed: {report.sentences}"
    )
    tops = Table(title="Top receptacles", title_justify="left")
    tops.add_column("action")
    tops.add_column("object")
    tops.add_column("receptacles (count, source)")
    for action, obj in SHOWCASE_PAIRS:
        ranked = kb.ranked_receptacles(action, obj)[:4]
        text = ", ".join(f"{r.receptacle} ({r.count}, {r.source})" for r in ranked) or "-"
        tops.add_row(action, obj, text)
    console.print(tops)
    console.print(f"Knowledge base written to {out}")
