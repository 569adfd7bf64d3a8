"""``emtp-bench audit``: the ground truth of a built dataset, measured."""

from __future__ import annotations

from pathlib import Path

import click
from rich.table import Table

from emtp_bench.cli.common import InputDirectory, console
from emtp_bench.errors import InputError
from emtp_bench.io.manifest import MANIFEST_NAME
from emtp_bench.pipeline.audit import Audit, audit
from emtp_bench.pipeline.recipe import SPLIT_NAMES


def _pct(part: int, whole: int) -> str:
    return f"{100 * part / whole:.1f}% ({part}/{whole})" if whole else "-"


@click.command("audit")
@click.argument("dataset", type=InputDirectory())
@click.option(
    "--answers",
    "top",
    default=0,
    type=click.IntRange(0),
    help="Show the N most common answers per split.",
)
def audit_command(dataset: Path, top: int) -> None:
    """What people think of a built dataset's answers, ties, acceptable receptacles per
    task, masking, scenes without episodes and KB leakage.

    Example: emtp-bench audit out/default --answers 10
    """
    if not (dataset / MANIFEST_NAME).is_file():
        raise InputError(dataset, None, "a built dataset directory (holding manifest.json)")
    print_audit(audit(dataset), top)


def print_audit(result: Audit, top: int = 0) -> None:
    table = Table(title="Ground truth (tasks with episodes)", title_justify="left")
    for column in ("figure", *SPLIT_NAMES):
        table.add_column(column)
    s = result.splits

    def row(name: str, cell) -> None:
        table.add_row(name, *(cell(s[split]) for split in SPLIT_NAMES))

    row("tasks", lambda a: str(a.tasks))
    row("put tasks judged by people", lambda a: _pct(a.put_with_people, a.put_tasks))
    row("  answer approved by >= half", lambda a: _pct(a.put_approved, a.put_with_people))
    row("  answer people call implausible", lambda a: _pct(a.put_implausible, a.put_with_people))
    row("reference answer tied", lambda a: _pct(a.tied, a.tasks))
    for n in (1, 2, 3):
        label = f"acceptable types present: {n}" + ("+" if n == 3 else "")

        def cell(a, n=n) -> str:
            count = sum(
                v for k, v in a.acceptable_present.items() if (k >= 3 if n == 3 else k == n)
            )
            return _pct(count, a.tasks)

        row(label, cell)
    for level in range(4):
        row(f"mask level {level}", lambda a, level=level: str(a.by_level.get(level, 0)))
    row(
        "scenes without episodes",
        lambda a: (
            ", ".join(f"{k}: {len(v)}" for k, v in sorted(a.scenes_without_episodes.items()))
            or "none"
        ),
    )
    console.print(table)
    for split in SPLIT_NAMES:
        for kind, ids in sorted(s[split].scenes_without_episodes.items()):
            console.print(f"{split}: {kind} scenes without episodes: {', '.join(ids)}")
    drops = ", ".join(f"{k} {v}" for k, v in sorted(result.dropped.items())) or "none"
    console.print(f"Task variants dropped: {drops}")
    leaked = ", ".join(result.leaked_floor_plans) or "none"
    console.print(f"KB floor plans outside the train split: {leaked}")
    if top:
        for split in SPLIT_NAMES:
            common = s[split].answers.most_common(top)
            text = "; ".join(f"{a} {o} -> {r} ({n})" for (a, o, r), n in common)
            console.print(f"{split} most common answers: {text}")
