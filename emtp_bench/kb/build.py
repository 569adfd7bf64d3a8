"""Mine a knowledge base from an ALFRED checkout and write it as a KB directory."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from emtp_bench.alfred.checkout import AlfredCheckout
from emtp_bench.alfred.layouts import FloorPlanLayout, read_layout
from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.alfred.reader import ReadStats, count_files, iter_trajectories
from emtp_bench.alfred.traj import Trajectory
from emtp_bench.errors import AlfredError
from emtp_bench.io.atomic import publish_mode
from emtp_bench.io.manifest import Manifest, sha256_file
from emtp_bench.io.parquet import write_records
from emtp_bench.kb.grades import grade_rows
from emtp_bench.kb.housekeep import read_human_votes
from emtp_bench.kb.lexicon import count_uses, lexicon_items, lexicon_rows
from emtp_bench.kb.mine import (
    MiningCounts,
    _prior_candidates,
    build_affordances,
    build_followups,
    build_placement,
    build_triples,
)
from emtp_bench.kb.prior import Prior
from emtp_bench.kb.rooms import InstanceTally, room_size_rows, room_type_rows
from emtp_bench.kb.store import TABLES

Progress = Callable[[str, int, int], None]  # (stage, advance, total)


@dataclass
class MineReport:
    """What a mining run read, dropped and produced."""

    splits: list[str]
    stats: ReadStats
    policy: BadInputPolicy
    rows: dict[str, int] = field(default_factory=dict)
    trajectories_with_plan: int = 0
    task_types: dict[str, int] = field(default_factory=dict)
    floor_plans: int = 0
    sentences: int = 0
    mined_floor_plans: list[str] = field(default_factory=list)
    skipped_by_floor_plan: int = 0
    sources_sha256: str = ""  # source_digest of what was mined


def read_layouts(
    checkout: AlfredCheckout, policy: BadInputPolicy, floor_plans: set[str] | None = None
) -> list[FloorPlanLayout]:
    layouts = []
    for number in checkout.floor_plans():
        if floor_plans is not None and f"FloorPlan{number}" not in floor_plans:
            continue
        try:
            layouts.append(read_layout(checkout, number))
        except AlfredError as exc:
            policy.drop("layout_unreadable", exc)
    return layouts


def source_digest(alfred: Path | str, splits: list[str], floor_plans: set[str] | None) -> str:
    """sha256 naming everything mining reads from the checkout: the splits and floor plans
    asked for, then each ``traj_data.json`` of the splits and each layout file of the floor
    plans (path relative to the checkout and the sha256 of its bytes), in reading order.
    Equal digests mean equal inputs, so a KB mined from them can stand in for mining."""
    checkout = AlfredCheckout(alfred)
    checkout.check_splits(splits)
    asked = None if floor_plans is None else sorted(floor_plans)
    digest = hashlib.sha256(json.dumps({"splits": list(splits), "floor_plans": asked}).encode())
    files = [path for split in splits for path in checkout.trajectory_files(split)]
    if checkout.layout_dir.is_dir():
        for name in sorted(os.listdir(checkout.layout_dir)):
            plan = name.split("-", 1)[0]
            if plan.startswith("FloorPlan") and (floor_plans is None or plan in floor_plans):
                files.append(checkout.layout_dir / name)
    for path in files:
        rel = path.relative_to(checkout.root).as_posix()
        digest.update(f"{rel}\0{sha256_file(path)}\n".encode())
    return digest.hexdigest()


def mine(
    alfred: Path | str,
    out: Path | str,
    splits: list[str] | None = None,
    on_bad: str = "error",
    workers: int = 2,
    prior: Prior | None = None,
    progress: Progress | None = None,
    floor_plans: set[str] | None = None,
) -> MineReport:
    """Mine ``splits`` (default: every split present) of ``alfred`` into KB directory ``out``.

    With ``floor_plans``, only trajectories and layouts of those floor plans are mined (a
    build passes its train floor plans, so the KB has never seen its valid or test scenes).
    """
    checkout = AlfredCheckout(alfred)
    splits = list(splits) if splits else checkout.available_splits()
    if not splits:
        raise AlfredError(checkout.json_dir, None, "at least one split directory with trajectories")
    policy = BadInputPolicy(on_bad)
    prior = prior or Prior.load()
    stats = ReadStats()
    total = count_files(checkout, splits)
    tick = (lambda: progress("read", 1, total)) if progress else None
    trajectories: list[Trajectory] = list(iter_trajectories(checkout, splits, policy, stats, tick))
    read = len(trajectories)
    if floor_plans is not None:
        trajectories = [t for t in trajectories if t.scene.floor_plan in floor_plans]
    counts = MiningCounts()
    counts.add_all(trajectories, policy)
    tally = InstanceTally()
    tally.add_all(trajectories)
    layouts = read_layouts(checkout, policy, floor_plans)

    items = lexicon_items(trajectories)
    distinct = len({i.text for i in items})
    parse_tick = (lambda n: progress("parse", n, distinct)) if progress else None
    lex_counts = count_uses(items, workers=workers, on_progress=parse_tick)

    triples = build_triples(counts, prior)
    placement = build_placement(counts, prior)
    human_rows = read_human_votes()
    human = _frame(human_rows)
    popularity: Counter = Counter()
    prior_listed = [
        (action, r.object, receptacle)
        for action in ("heat", "cool", "clean", "put", "throw")
        for r in triples
        if r.action == action and r.rank == 1
        for receptacle in _prior_candidates(prior, action, r.object, popularity)
    ]
    tables = {
        "triples": triples,
        "followups": build_followups(counts),
        "affordances": build_affordances(counts, prior),
        "placement": placement,
        "lexicon": lexicon_rows(lex_counts),
        "room_types": room_type_rows(layouts, tally),
        "room_sizes": room_size_rows(layouts),
        "human_votes": human_rows,
        "grades": grade_rows(
            _frame(triples), human, [(r.receptacle, r.object) for r in placement], prior_listed
        ),
    }
    report = MineReport(splits, stats, policy)
    report.trajectories_with_plan = counts.trajectories_with_plan
    report.task_types = dict(sorted(counts.task_types.items()))
    report.floor_plans = len(layouts)
    report.sentences = distinct
    report.mined_floor_plans = sorted(
        {t.scene.floor_plan for t in trajectories}, key=lambda f: int(f[9:])
    )
    report.skipped_by_floor_plan = read - len(trajectories)
    report.sources_sha256 = source_digest(checkout.root, splits, floor_plans)
    write_kb(Path(out), tables, report)
    return report


def write_kb(out: Path, tables: dict[str, list], report: MineReport) -> Manifest:
    """Write the KB into a staging directory that then replaces ``out`` whole, so a crash
    never leaves a mix of old and new tables under one manifest."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.mining-", dir=out.parent))
    try:
        manifest = _write_tables(staging, tables, report)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    publish_mode(staging, directory=True)
    if out.exists():
        trash = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        os.replace(out, trash / "old")
        os.replace(staging, out)
        shutil.rmtree(trash, ignore_errors=True)
    else:
        os.replace(staging, out)
    return manifest


def _write_tables(out: Path, tables: dict[str, list], report: MineReport) -> Manifest:
    manifest = Manifest(kind="knowledge_base")
    for name, rows in tables.items():
        path = out / f"{name}.parquet"
        report.rows[name] = write_records(TABLES[name], rows, path)
        manifest.add(out, path, report.rows[name])
    manifest.provenance = {
        "source": "alfred",
        "splits": report.splits,
        "trajectories_read": dict(report.stats.kept),
        "trajectories_with_plan": report.trajectories_with_plan,
        "dropped": dict(sorted(report.policy.dropped.items())),
        "floor_plans": report.floor_plans,
        "sentences_parsed": report.sentences,
        "floor_plans_mined": report.mined_floor_plans,
        "trajectories_skipped_by_floor_plan": report.skipped_by_floor_plan,
        "sources_sha256": report.sources_sha256,
        "human_evidence": "Housekeep (Kant et al., ECCV 2022; MIT), see human_votes",
    }
    manifest.write(out)
    return manifest


def _frame(rows: list) -> pd.DataFrame:
    return pd.DataFrame([vars(r) for r in rows])
