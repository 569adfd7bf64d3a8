"""A leaderboard of score reports, with paired differences on shared episodes.

Each report is a directory written by ``emtp-bench score`` (``scores.json`` and
``results.parquet``). Submissions are ranked by one figure (the headline SR@2L unless told
otherwise), ties broken by SPL and then by name. Each row shows its overall figures with
their 95% intervals from ``scores.json``, and the paired difference to the next row:
the mean over the episodes both reports scored of ``a_i - b_i`` (per-episode values of the
ranking figure), with a 95% interval from the bootstrap clustered by task
(:func:`emtp_bench.scoring.intervals.paired_difference`, seeded). A difference whose
interval excludes 0 is marked significant.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from emtp_bench.errors import InputError
from emtp_bench.io.parquet import read_records
from emtp_bench.records.scores import FIGURES
from emtp_bench.records.scoring import ResultRow
from emtp_bench.scoring.intervals import paired_difference
from emtp_bench.scoring.report import HEADLINE, with_interval
from emtp_bench.scoring.score import check_scores, per_episode_figures

SHOWN = (HEADLINE, "SR", "SPL", "graded_SR", "graded_SPL")


@dataclass(frozen=True)
class Report:
    """One score report: its name, ``scores.json`` and per-episode figures by episode id."""

    name: str
    path: Path
    scores: dict[str, Any]
    values: dict[str, dict[str, float]]  # figure -> episode id -> value
    clusters: dict[str, str]  # episode id -> task id


@dataclass(frozen=True)
class Paired:
    """``a - b`` of the ranking figure over ``episodes`` shared episodes, with its interval."""

    episodes: int
    difference: float
    low: float
    high: float

    @property
    def significant(self) -> bool:
        return self.low > 0 or self.high < 0


def read_report(path: Path | str, name: str | None = None) -> Report:
    """A report directory (or its ``scores.json``) with the ``results.parquet`` beside it."""
    path = Path(path)
    directory = path.parent if path.name == "scores.json" else path
    scores_path = directory / "scores.json"
    if not scores_path.is_file():
        raise InputError(path, None, "a score report directory holding scores.json")
    try:
        scores = json.loads(scores_path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(scores_path, None, "valid JSON", str(exc)) from None
    check_scores(scores, str(scores_path))
    rows = read_records(ResultRow, directory / "results.parquet")
    figures = per_episode_figures(rows)
    ids = [r.episode_id for r in rows]
    values = {key: dict(zip(ids, v, strict=True)) for key, v in figures.items()}
    clusters = {r.episode_id: r.task_id for r in rows}
    return Report(name or directory.name, directory, scores, values, clusters)


def paired(a: Report, b: Report, figure: str) -> Paired:
    """The paired difference ``a - b`` of ``figure`` on the episodes both scored."""
    shared = sorted(set(a.values[figure]) & set(b.values[figure]))
    if not shared:
        raise InputError(
            b.path, None, f"a report sharing episodes with {a.path} (none in common)", None
        )
    for e in shared:
        if a.clusters[e] != b.clusters[e]:
            raise InputError(b.path, "task_id", f"the task of episode {e} in {a.path}")
    diff, low, high = paired_difference(
        [a.values[figure][e] for e in shared],
        [b.values[figure][e] for e in shared],
        [a.clusters[e] for e in shared],
        f"paired/{figure}",
    )
    return Paired(len(shared), diff, low, high)


@dataclass(frozen=True)
class Leaderboard:
    figure: str
    reports: list[Report]  # ranked
    to_next: list[Paired | None]  # paired difference of each report to the next one


def leaderboard(reports: Sequence[Report], figure: str = HEADLINE) -> Leaderboard:
    """Rank ``reports`` by ``figure`` (then SPL, then name) and pair each with the next."""
    if figure not in FIGURES:
        raise InputError("--metric", None, f"one of {', '.join(FIGURES)}", repr(figure))
    names = [r.name for r in reports]
    if len(set(names)) != len(names):
        raise InputError("SCORES", None, "reports with distinct names (directory names)", names)
    ranked = sorted(
        reports,
        key=lambda r: (-r.scores["overall"][figure], -r.scores["overall"]["SPL"], r.name),
    )
    to_next: list[Paired | None] = [
        paired(a, b, figure) for a, b in zip(ranked, ranked[1:], strict=False)
    ]
    return Leaderboard(figure, ranked, [*to_next, None])


def _pct(x: float) -> str:
    return f"{100 * x:+.1f}"


def markdown(board: Leaderboard) -> str:
    """The leaderboard as a Markdown table, then how to read it."""
    header = ["Rank", "Submission", "Episodes", *SHOWN, f"{board.figure} to next [95% CI]"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for rank, (report, pair) in enumerate(zip(board.reports, board.to_next, strict=True), 1):
        overall = report.scores["overall"]
        cells = [str(rank), report.name, str(overall["episodes"])]
        cells += [with_interval(overall, key) for key in SHOWN]
        if pair is None:
            cells.append("-")
        else:
            mark = " *" if pair.significant else ""
            cells.append(f"{_pct(pair.difference)} [{_pct(pair.low)}, {_pct(pair.high)}]{mark}")
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Figures in % with 95% intervals (bootstrap clustered by task). Ranked by "
        f"{board.figure}. The last column is the paired difference to the next row on their "
        "shared episodes; * marks an interval that excludes 0.",
    ]
    return "\n".join(lines) + "\n"


def csv_text(board: Leaderboard) -> str:
    """The leaderboard as CSV: one row per submission, fractions in [0, 1]."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    header = ["rank", "submission", "episodes"]
    for key in SHOWN:
        header += [key, f"{key}_low", f"{key}_high"]
    header += ["to_next_episodes", "to_next_difference", "to_next_low", "to_next_high"]
    header += ["to_next_significant", "scores"]
    writer.writerow(header)
    for rank, (report, pair) in enumerate(zip(board.reports, board.to_next, strict=True), 1):
        overall = report.scores["overall"]
        row: list[Any] = [rank, report.name, overall["episodes"]]
        for key in SHOWN:
            ci = overall["ci95"].get(key) or [None, None]
            row += [_num(overall[key]), _num(ci[0]), _num(ci[1])]
        if pair is None:
            row += ["", "", "", "", ""]
        else:
            row += [pair.episodes, _num(pair.difference), _num(pair.low), _num(pair.high)]
            row.append("true" if pair.significant else "false")
        row.append(str(report.path / "scores.json"))
        writer.writerow(row)
    return out.getvalue()


def _num(x: float | None) -> str:
    return "" if x is None else f"{x:.6f}"
