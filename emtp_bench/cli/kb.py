"""``emtp-bench kb``: inspect a knowledge base; derive the Housekeep human votes."""

from __future__ import annotations

from pathlib import Path

import click
from rich.table import Table

from emtp_bench.cli.common import InputDirectory, OutputPath, console
from emtp_bench.errors import UnknownNameError
from emtp_bench.kb.grades import ROOM_KINDS
from emtp_bench.kb.housekeep import (
    CoverageRow,
    coverage,
    coverage_counts,
    derive_from_housekeep,
    read_human_votes,
    shipped_path,
    write_human_votes,
)
from emtp_bench.kb.store import SOURCES, KnowledgeBase
from emtp_bench.kb.triples import ACTIONS
from emtp_bench.kb.vocab import OBJECT_TYPES


def _load(kb_dir: Path | None) -> KnowledgeBase:
    return KnowledgeBase.bundled() if kb_dir is None else KnowledgeBase.load(kb_dir)


@click.group("kb")
def kb_group() -> None:
    """Inspect a knowledge base (the bundled one unless --kb is given).

    Example: emtp-bench kb show heat Bread
    """


@kb_group.command("show")
@click.argument("action")
@click.argument("obj", metavar="OBJECT")
@click.option(
    "--kb", "kb_dir", type=InputDirectory(), default=None, help="KB directory [default: bundled]."
)
@click.option("--source", type=click.Choice(["all", *SOURCES]), default="all", show_default=True)
@click.option(
    "--room",
    type=click.Choice(ROOM_KINDS),
    default=None,
    help="Also show the graded answers in this room kind (grade, evidence, human votes).",
)
def show_command(action: str, obj: str, kb_dir: Path | None, source: str, room: str | None) -> None:
    """Ranked receptacles of ACTION on OBJECT, with counts and sources.

    Example: emtp-bench kb show put Knife --room kitchen
    """
    if action not in ACTIONS:
        raise UnknownNameError("action", action, ACTIONS)
    if obj not in OBJECT_TYPES:
        raise UnknownNameError("AI2-THOR object type", obj, OBJECT_TYPES)
    kb = _load(kb_dir)
    sources = SOURCES if source == "all" else (source,)
    ranked = kb.ranked_receptacles(action, obj, source=sources)
    if not ranked:
        console.print(f"No receptacles for ({action}, {obj}) in {kb.origin}")
        return
    table = Table(title=f"{action} {obj}", title_justify="left")
    table.add_column("rank", justify="right")
    table.add_column("receptacle")
    table.add_column("count", justify="right")
    table.add_column("source")
    for r in ranked:
        table.add_row(str(r.rank), r.receptacle, str(r.count), r.source)
    console.print(table)
    if room is not None:
        print_grades(kb, action, obj, room)
    words = kb.words_for(action)[:8]
    if words:
        console.print("Words for " + action + ": " + ", ".join(f"{w} ({n})" for w, n in words))


def print_grades(kb: KnowledgeBase, action: str, obj: str, room: str) -> None:
    """The graded candidates of (action, object) in a room kind, best first."""
    table = Table(title=f"{action} {obj} in a {room}: graded answers", title_justify="left")
    for column in ("receptacle", "grade", "ok", "decided by", "ALFRED", "prior", "correct"):
        table.add_column(column, justify="right" if column in ("grade", "ALFRED") else "left")
    rows = kb.tables["grades"]
    votes = {
        r.receptacle: f"{r.human_correct}/{r.human_annotators}"
        + (f" ({r.human_implausible} impl.)" if r.human_implausible else "")
        for r in rows[
            (rows.action == action) & (rows.object == obj) & (rows.room == room)
        ].itertuples(index=False)
        if r.human_annotators
    }
    for g in kb.graded(action, obj, room):
        table.add_row(
            g.receptacle,
            f"{g.grade:.2f}",
            "yes" if g.acceptable else "no",
            g.decided_by,
            str(g.alfred_count),
            "yes" if g.prior else "no",
            votes.get(g.receptacle, "-"),
        )
    console.print(table)


HOUSEKEEP_HELP = "Housekeep directory holding votes.csv (e.g. ../shared/housekeep)."


@kb_group.command("housekeep")
@click.option("--housekeep", "root", type=InputDirectory(), required=True, help=HOUSEKEEP_HELP)
@click.option(
    "--out",
    type=OutputPath("file"),
    default=None,
    help="Output Parquet file [default: the packaged emtp_bench/kb/human_votes.parquet].",
)
def housekeep_command(root: Path, out: Path | None) -> None:
    """Derive the per-AI2-THOR-type human votes from Housekeep and write them.

    Example: emtp-bench kb housekeep --housekeep ../shared/housekeep --out votes.parquet
    """
    rows = derive_from_housekeep(root)
    target = out or shipped_path()
    write_human_votes(rows, target)
    console.print(f"wrote {len(rows)} rows to {target}")
    _print_counts(coverage(rows))


@kb_group.command("coverage")
@click.option(
    "--housekeep",
    "root",
    type=InputDirectory(),
    default=None,
    help=HOUSEKEEP_HELP + " Without it, the packaged table is read.",
)
@click.option("--all-types", is_flag=True, help="Also list types our tasks do not use.")
def coverage_command(root: Path | None, all_types: bool) -> None:
    """Which AI2-THOR types have direct, proxy or no human evidence.

    Example: emtp-bench kb coverage --all-types
    """
    rows = read_human_votes() if root is None else derive_from_housekeep(root)
    cov = coverage(rows)
    for kind in ("object", "receptacle"):
        table = Table(title=f"{kind} types", title_justify="left")
        for name in ("type", "Housekeep categories", "evidence", "rows", "rooms", "note"):
            table.add_column(name, justify="right" if name == "rows" else "left")
        for r in cov:
            if r.kind == kind and (all_types or r.used_by_tasks):
                table.add_row(*_cells(r))
        console.print(table)
    _print_counts(cov)


def _cells(r: CoverageRow) -> tuple[str, ...]:
    cats = ", ".join(r.categories) or "-"
    return (r.type, cats, r.evidence, str(r.rows), ", ".join(r.rooms) or "-", r.note)


def _print_counts(cov: list[CoverageRow]) -> None:
    for kind in ("object", "receptacle"):
        used = coverage_counts(cov, kind)
        every = coverage_counts(cov, kind, tasks_only=False)
        console.print(
            f"{kind} types used by tasks: {used['direct']} direct, {used['proxy']} proxy, "
            f"{used['none']} no evidence (all mapped: {every['direct']} direct, "
            f"{every['proxy']} proxy, {every['none']} none)"
        )
