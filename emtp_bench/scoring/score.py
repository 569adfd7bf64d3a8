"""Score a submission: validate everything, replay each episode, aggregate, report."""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from emtp_bench.errors import InputError, OutputError
from emtp_bench.io.atomic import atomic_write_text
from emtp_bench.io.manifest import sha256_file, table_sha256, versions
from emtp_bench.io.parquet import write_records
from emtp_bench.records.scoring import ResultRow
from emtp_bench.scoring.intervals import cluster_bootstrap_many
from emtp_bench.scoring.metrics import BUDGETS, balance, budget_label, mean, spl, within_budget
from emtp_bench.scoring.report import markdown_table
from emtp_bench.scoring.split import EpisodeInfo, SplitData
from emtp_bench.scoring.submission import SubmissionError, validate
from emtp_bench.sim.actions import Action, MalformedActionError
from emtp_bench.sim.episode import replay

Progress = Callable[[str, int, int], None]


def _failure(base: dict, submitted: bool, reason: str, detail: str) -> ResultRow:
    """A result row for an episode that was not replayed (missing or malformed)."""
    return ResultRow(
        **base,
        submitted=submitted,
        success=False,
        lenient_success=False,
        success_step=None,
        spl=0.0,
        graded_credit=0.0,
        graded_spl=0.0,
        steps=0,
        total_actions=0,
        balance=0.0,
        failed_actions=0,
        reason=reason,
        detail=detail,
    )


def _base(info: EpisodeInfo) -> dict:
    return dict(
        episode_id=info.episode_id,
        task_id=info.task_id,
        setting=info.setting,
        task_type=info.task_type,
        mask_level=info.mask_level,
        expert_steps=info.expert_steps,
    )


def missing_row(info: EpisodeInfo) -> ResultRow:
    """The result of an episode the submission does not hold."""
    return _failure(
        _base(info), submitted=False, reason="missing", detail="episode not in the submission"
    )


def score_parsed(
    split: SplitData, info: EpisodeInfo, joint_actions: list[tuple[Action | None, ...]]
) -> ResultRow:
    """Replay one episode's parsed joint actions (:func:`parse_actions`'s)."""
    base = _base(info)
    world = split.world_of(info)
    try:
        result = replay(
            world, info.starts, joint_actions, info.goal, info.max_steps, info.lenient_goal
        )
    except MalformedActionError as exc:
        return _failure(base, submitted=True, reason="malformed", detail=str(exc))
    detail = "" if result.success else "; ".join(info.goal.unmet(world, result.final_state))
    episode_spl = spl(result.success, info.expert_steps, result.success_step)
    credit = info.goal.credit(world, result.final_state) if result.success else 0.0
    return ResultRow(
        **base,
        submitted=True,
        success=result.success,
        lenient_success=result.lenient_success,
        success_step=result.success_step,
        spl=episode_spl,
        graded_credit=credit,
        graded_spl=credit * episode_spl,
        steps=result.steps,
        total_actions=sum(result.actions_per_agent),
        balance=balance(result.actions_per_agent),
        failed_actions=result.failed_actions,
        reason=result.reason,
        detail=detail,
    )


def per_episode_figures(rows: list[ResultRow]) -> dict[str, list[float]]:
    """Every averaged figure, per episode: SR, SPL, graded SR/SPL, SR/SPL within budgets."""
    figures: dict[str, list[float]] = {
        "SR": [float(r.success) for r in rows],
        "SPL": [r.spl for r in rows],
        "graded_SR": [r.graded_credit for r in rows],
        "graded_SPL": [r.graded_spl for r in rows],
        "lenient_SR": [float(r.lenient_success) for r in rows],
    }
    for factor in BUDGETS:
        hit = [within_budget(r.success, r.success_step, r.expert_steps, factor) for r in rows]
        label = budget_label(factor)
        figures[f"SR@{label}"] = [float(h) for h in hit]
        figures[f"SPL@{label}"] = [r.spl if h else 0.0 for r, h in zip(rows, hit, strict=True)]
    return figures


def aggregate(rows: list[ResultRow], name: str = "overall") -> dict[str, Any]:
    """Means of every figure over ``rows`` (missing episodes count as 0), with 95% intervals
    from a bootstrap clustered by task (:mod:`emtp_bench.scoring.intervals`)."""
    figures = per_episode_figures(rows)
    out: dict[str, Any] = {"episodes": len(rows), "tasks": len({r.task_id for r in rows})}
    out.update({key: mean(values) for key, values in figures.items()})
    out["total_actions"] = sum(r.total_actions for r in rows)
    out["mean_balance"] = mean([r.balance for r in rows])
    out["missing"] = sum(1 for r in rows if not r.submitted)
    if out["tasks"] >= 2:  # one task gives no estimate of the spread between tasks
        intervals = cluster_bootstrap_many(figures, [r.task_id for r in rows], name)
        out["ci95"] = {key: [round(lo, 6), round(hi, 6)] for key, (lo, hi) in intervals.items()}
    else:
        out["ci95"] = {key: None for key in figures}
    return out


def breakdown(rows: list[ResultRow], key: Callable[[ResultRow], Any], name: str) -> dict[str, Any]:
    groups: dict[str, list[ResultRow]] = defaultdict(list)
    for r in rows:
        groups[str(key(r))].append(r)
    return {k: aggregate(v, f"{name}/{k}") for k, v in sorted(groups.items())}


@dataclass
class ScoreReport:
    scores: dict[str, Any]
    rows: list[ResultRow]
    missing: list[str]
    title: str = "Submission"  # the submission's file name, heading table.md and the print


def provenance(split: SplitData, submission: Path) -> dict[str, Any]:
    """What was scored, by content: sha256 of the dataset's manifest, of the split's
    episodes (:func:`~emtp_bench.io.manifest.table_sha256`) and of the submission, the
    split's name, and package versions. No path as typed, so scoring the same files
    through another path gives identical bytes."""
    return {
        "split_name": split.path.resolve().name,
        "split_manifest_sha256": split.manifest_sha256(),
        "episodes_sha256": table_sha256(split.episodes_path),
        "submission_sha256": sha256_file(submission),
        "versions": versions(),
    }


_WORKER: dict[str, SplitData] = {}
REPLAY_BATCH = 32  # episodes per replay job on workers


def _init_replay_worker(split_dir: str, answers: str | None) -> None:
    _WORKER["split"] = SplitData(split_dir, answers)


def replay_batch(batch: list[tuple[str, list]]) -> list[ResultRow]:
    """Result rows of ``(episode id, parsed joint actions)`` pairs, in a worker's split."""
    split = _WORKER["split"]
    return [score_parsed(split, split.episodes[e], joint) for e, joint in batch]


def _replay_elsewhere(
    split: SplitData,
    parsed: dict[str, list],
    executor: str,
    workers: int,
    scheduler: str | None,
    progress: Progress | None,
) -> dict[str, ResultRow]:
    """Replay the parsed lines on an executor's workers, in batches of episodes of one
    world (the rows are those of the replay in this process)."""
    from emtp_bench.executors import open_executor

    def world_key(e: str) -> tuple:
        info = split.episodes[e]
        return (info.scene_id, tuple(sorted(info.removed_objects)), info.scattered, e)

    ids = sorted(parsed, key=world_key)
    batches = [
        [(e, parsed[e]) for e in ids[n : n + REPLAY_BATCH]]
        for n in range(0, len(ids), REPLAY_BATCH)
    ]
    answers = None if split.answers is None else str(Path(split.answers.path).resolve())
    initargs = (str(split.path.resolve()), answers)
    replayed: dict[str, ResultRow] = {}
    kind: Any = executor
    with open_executor(kind, workers, scheduler, _init_replay_worker, initargs) as pool:
        for rows in pool.map(replay_batch, batches):
            replayed.update((row.episode_id, row) for row in rows)
            if progress:
                progress("replay", len(rows), len(split.episodes))
    return replayed


def score(
    split_dir: Path | str,
    submission: Path | str,
    out: Path | str | None = None,
    progress: Progress | None = None,
    answers: Path | str | None = None,
    workers: int = 1,
    executor: str = "local",
    scheduler: str | None = None,
) -> ScoreReport:
    """Validate ``submission`` against the split, replay it, and write the reports to ``out``.

    A public split of a release needs its private answer key (``answers``); scored with
    it, every figure equals that of the full split (docs/release.md). With ``workers > 1``
    or ``executor="dask"`` (:mod:`emtp_bench.executors`) the parsed lines are replayed on
    workers; the reports are the same bytes."""
    from emtp_bench.executors import check_executor

    check_executor(executor, scheduler)
    if out is not None and Path(out).exists() and not Path(out).is_dir():
        raise OutputError(f"{out}: exists and is not a directory (--out takes a report directory)")
    split = SplitData(split_dir, answers)
    if not split.scorable:
        raise InputError(
            split_dir, None, "a full split, or its release's answer key (--answers PRIVATE_FILE)"
        )
    total = len(split.episodes)
    replayed: dict[str, ResultRow] = {}
    elsewhere = executor != "local" or workers > 1
    parsed: dict[str, list] = {}

    def replay_line(episode_id: str, joint_actions) -> None:
        if elsewhere:
            parsed[episode_id] = joint_actions
            return
        replayed[episode_id] = score_parsed(split, split.episodes[episode_id], joint_actions)
        if progress:
            progress("replay", 1, total)

    # each line is parsed once, in validation, and (in this process) replayed at once; no
    # report is made unless the whole submission is valid
    checked = validate(Path(submission), split, replay_line)
    if checked.problems:
        raise SubmissionError(Path(submission), checked.problems)
    if elsewhere:
        replayed = _replay_elsewhere(split, parsed, executor, workers, scheduler, progress)
    rows = []
    for episode_id in split.scoring_order():
        row = replayed.get(episode_id)
        if row is None:
            row = missing_row(split.episodes[episode_id])
            if progress:
                progress("replay", 1, total)
        rows.append(row)
    missing = sorted(r.episode_id for r in rows if not r.submitted)
    scores = {
        "overall": aggregate(rows),
        "by_setting": breakdown(rows, lambda r: r.setting, "setting"),
        "by_task_type": breakdown(rows, lambda r: r.task_type, "type"),
        "by_mask_level": breakdown(rows, lambda r: r.mask_level, "mask"),
        "by_setting_and_type": breakdown(
            rows, lambda r: f"{r.setting}/{r.task_type}", "setting_type"
        ),
        "missing_episodes": missing,
        "provenance": provenance(split, Path(submission)),
    }
    if split.answers is not None:
        scores["provenance"]["answers_sha256"] = split.answers.sha256
    report = ScoreReport(scores, rows, missing, Path(submission).name)
    if out is not None:
        write_report(report, Path(out))
    return report


def check_scores(scores: dict[str, Any], where: str = "scores.json") -> None:
    """Raise if ``scores`` does not follow ``schemas/scores.schema.json``."""
    import jsonschema

    from emtp_bench.records.scores import SCORES_JSON_SCHEMA

    error = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(SCORES_JSON_SCHEMA).iter_errors(scores)
    )
    if error is not None:
        field = "/".join(str(p) for p in error.absolute_path) or None
        raise InputError(where, field, "a score report following scores.schema.json", error.message)


def write_report(report: ScoreReport, out: Path) -> None:
    check_scores(report.scores, str(out / "scores.json"))
    out.mkdir(parents=True, exist_ok=True)
    write_records(ResultRow, report.rows, out / "results.parquet")
    atomic_write_text(
        out / "scores.json", json.dumps(report.scores, indent=2, sort_keys=True) + "\n"
    )
    atomic_write_text(out / "table.md", markdown_table(report.scores, title=report.title))
