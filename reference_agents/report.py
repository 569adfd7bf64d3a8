"""The paper's tables from a directory of runs: Table III (3 decompositions x 6 allocations,
Easy/Hard, Types I/II/III, SR and SPL) and Table IV (single agent vs multi-agent, with and
without communication), as Markdown, plus a bar chart (PNG).

A run directory holds ``<agent>.jsonl`` submissions (as written by ``reference_agents run``
or ``suite``). Each is scored with :func:`emtp_bench.scoring.score.score`; the scores are
cached in ``<agent>.scores/`` and reused while the submission's sha256 is unchanged.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from emtp_bench.scoring.report import with_interval
from emtp_bench.scoring.score import score
from emtp_bench.scoring.split import split_manifest_sha256
from reference_agents.allocation import ALLOCATIONS
from reference_agents.orderings import DECOMPOSITIONS as TD_ORDER
from reference_agents.orderings import SETTINGS, TYPES, orderings_table
from reference_agents.registry import TA_NAMES, TABLE_IV, TD_NAMES

TABLE_IV_NAMES = {
    "single-oracle": "Single-Agent (Oracle-TD, Oracle-FTA)",
    "oracle-oracle_fta-nocomm": "Multi-Agent w/o Com. (Oracle-TD, Oracle-FTA)",
    "oracle-oracle_fta": "Multi-Agent (Oracle-TD, Oracle-FTA)",
    "single-dtd": "Single-Agent (DTD, DTA)",
    "dtd-dta-nocomm": "Multi-Agent w/o Com. (DTD, DTA)",
    "dtd-dta": "Multi-Agent (DTD, DTA)",
}


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def load_scores(
    split_dir: Path, runs: Path, answers: Path | None = None
) -> dict[str, dict[str, Any]]:
    """Agent name -> scores (as in scores.json) for every submission in ``runs``; a public
    split of a release is scored against its answer key ``answers``."""
    out = {}
    answers_sha = _sha256(Path(answers)) if answers is not None else None
    for submission in sorted(Path(runs).glob("*.jsonl")):
        name = submission.stem
        cache = submission.with_suffix(".scores")
        cached = cache / "scores.json"
        if cached.is_file():
            scores = json.loads(cached.read_text())
            provenance = scores.get("provenance", {})
            if (
                provenance.get("submission_sha256") == _sha256(submission)
                and provenance.get("split_manifest_sha256") == split_manifest_sha256(split_dir)
                and provenance.get("answers_sha256") == answers_sha
                and "graded_SR" in scores.get("overall", {})
            ):
                out[name] = scores
                continue
        out[name] = score(split_dir, submission, cache, answers=answers).scores
    return out


STRICT = ("SR", "SPL")
BUDGET = ("SR@2L", "graded_SR")
LABELS = {"SR": "SR", "SPL": "SPL", "SR@2L": "SR@2L", "graded_SR": "gSR", "graded_SPL": "gSPL"}


def load_results(runs: Path, names) -> dict[str, pd.DataFrame]:
    """Agent name -> its per-episode results (the scorer's ``results.parquet``)."""
    return {
        name: pd.read_parquet(Path(runs) / f"{name}.scores" / "results.parquet") for name in names
    }


def _cell(
    scores: dict[str, Any] | None, setting: str, task_type: str, metrics: tuple[str, str] = STRICT
) -> tuple[str, str]:
    if scores is None:
        return "-", "-"
    group = scores["by_setting_and_type"].get(f"{setting}/{task_type}")
    if not group:
        return "-", "-"
    return with_interval(group, metrics[0]), with_interval(group, metrics[1])


def table_iii(scores: dict[str, dict[str, Any]], metrics: tuple[str, str] = STRICT) -> str:
    """Markdown Table III: rows setting x allocation, columns type x decomposition."""
    header = ["Setting", "Allocation"]
    labels = (LABELS[metrics[0]], LABELS[metrics[1]])
    for t in TYPES:
        for td in TD_ORDER:
            header += [f"{t} {TD_NAMES[td]} {labels[0]}", f"{t} {TD_NAMES[td]} {labels[1]}"]
    lines = [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    for setting in SETTINGS:
        for ta in ALLOCATIONS:
            row = [setting.capitalize(), TA_NAMES[ta]]
            for t in TYPES:
                for td in TD_ORDER:
                    row += list(_cell(scores.get(f"{td}-{ta}"), setting, t, metrics))
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def table_iv(scores: dict[str, dict[str, Any]], metrics: tuple[str, str] = STRICT) -> str:
    """Markdown Table IV: single vs multi-agent, with and without communication."""
    labels = (LABELS[metrics[0]], LABELS[metrics[1]])
    header = ["Setting", "Method"] + [f"Type {t} {m}" for t in TYPES for m in labels]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for setting in SETTINGS:
        for name in TABLE_IV:
            row = [setting.capitalize(), TABLE_IV_NAMES.get(name, name)]
            for t in TYPES:
                row += list(_cell(scores.get(name), setting, t, metrics))
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def tidy_table(scores: dict[str, dict[str, Any]]) -> str:
    """Markdown: every run on Type IV (tidy up), per setting, with intervals."""
    metrics = ("SR@2L", "SR", "SPL", "graded_SR")
    header = ["Agent"] + [f"{s.capitalize()} {m}" for s in SETTINGS for m in metrics]
    header += [f"{s.capitalize()} balance" for s in SETTINGS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, sc in sorted(scores.items()):
        groups = [sc["by_setting_and_type"].get(f"{s}/IV") for s in SETTINGS]
        if not any(groups):
            continue
        row = [name] + [with_interval(g, m) for g in groups for m in metrics]
        row += [f"{g['mean_balance']:.2f}" if g else "-" for g in groups]
        lines.append("| " + " | ".join(row) + " |")
    if len(lines) == 2:
        return "No Type IV episodes in these runs.\n"
    return "\n".join(lines) + "\n"


def overall_table(scores: dict[str, dict[str, Any]]) -> str:
    """Markdown: every run overall, each figure with its 95% interval."""
    metrics = ("SR@2L", "SR", "SPL", "graded_SR", "graded_SPL", "lenient_SR")
    lines = [
        "| Agent | Episodes | " + " | ".join(metrics) + " | mean balance |",
        "|---|---|" + "---|" * len(metrics) + "---|",
    ]
    for name, s in sorted(scores.items()):
        o = s["overall"]
        figures = " | ".join(with_interval(o, m) for m in metrics)
        lines.append(f"| {name} | {o['episodes']} | {figures} | {o['mean_balance']:.2f} |")
    return "\n".join(lines) + "\n"


def render(split_dir: Path, runs: Path, answers: Path | None = None) -> str:
    """The whole Markdown report (``answers``: the answer key of a public split)."""
    scores = load_scores(Path(split_dir), Path(runs), answers)
    if not scores:
        return f"No submissions (*.jsonl) in {runs}.\n"
    parts = [
        f"# Reference agents on {split_dir}",
        "",
        "Figures in percent with 95% intervals from a bootstrap clustered by task. '-' marks a "
        "run that is missing from the directory.",
        "",
        "## Table III: task decomposition x task allocation",
        "",
        table_iii(scores),
        "## Table III, budget-tied and graded: SR within 2 L and graded SR",
        "",
        "SR@2L counts a success only if reached within twice the expert's makespan; graded "
        "SR weighs it by the grade of the receptacle used relative to the reference answer's.",
        "",
        table_iii(scores, BUDGET),
        "## Table IV: single agent vs multi-agent",
        "",
        table_iv(scores),
        "## Table IV, budget-tied and graded",
        "",
        table_iv(scores, BUDGET),
        "## The paper's orderings, cell by cell (setting x task type)",
        "",
        "Paired on the same episodes; a cell holds or fails only where the 95% interval of the "
        "difference (bootstrap clustered by task) excludes zero.",
        "",
        orderings_table(load_results(runs, scores)),
        "## Type IV (tidy up, beyond the paper)",
        "",
        tidy_table(scores),
        "## Every run, overall",
        "",
        overall_table(scores),
    ]
    if any(name.startswith("learned") for name in scores):
        from reference_agents.learned.report import learned_section

        parts += ["", learned_section(scores, load_results(runs, scores))]
    return "\n".join(parts)


def _budget_curve(overall: dict[str, Any]) -> tuple[list[float], list[float]]:
    """(budgets in multiples of L, SR in %) with plain SR at the step limit."""
    xs = [1.5, 2.0, 3.0]
    ys = [100 * overall.get(f"SR@{b:g}L", 0.0) for b in xs]
    return xs + [4.0], ys + [100 * overall["SR"]]


def _draw_budgets(ax, scores: dict[str, Any], names: list[str], title: str, ncol: int = 1):
    """SR (%) against the step budget on ``ax``, one line per run of ``names``."""
    for name in names:
        xs, ys = _budget_curve(scores[name]["overall"])
        ax.plot(xs, ys, marker="o", lw=1, alpha=0.8, label=name)
    ax.set_xticks([1.5, 2.0, 3.0, 4.0], ["1.5 L", "2 L", "3 L", "max_steps"])
    ax.set_ylabel("SR (%)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=ncol, loc="lower right")


def _error(group: dict[str, Any], metric: str) -> tuple[float, float]:
    ci = group.get("ci95", {}).get(metric)
    value = 100 * group[metric]
    if not ci:
        return 0.0, 0.0
    return value - 100 * ci[0], 100 * ci[1] - value


def bar_chart(split_dir: Path, runs: Path, out: Path, answers: Path | None = None) -> Path:
    """Overall SR@2L and SPL of the Table III runs grouped by allocation (with 95%
    intervals), SR against the step budget per agent, and the Table IV runs; with learned
    runs, a third row of them beside their heuristic counterparts (PNG, SVG or PDF by
    extension); a public split is scored against its answer key ``answers``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    scores = load_scores(Path(split_dir), Path(runs), answers)
    learned = any(name.startswith("learned") for name in scores)
    fig, axes = plt.subplots(3 if learned else 2, 2, figsize=(16, 13.5 if learned else 9))
    x = np.arange(len(ALLOCATIONS))
    width = 0.27
    for ax, metric in zip(axes[0], ("SR@2L", "SPL"), strict=True):
        for n, td in enumerate(TD_ORDER):
            names = [f"{td}-{ta}" for ta in ALLOCATIONS]
            values = [100 * scores[k]["overall"][metric] if k in scores else 0.0 for k in names]
            errors = np.array(
                [_error(scores[k]["overall"], metric) if k in scores else (0, 0) for k in names]
            ).T
            ax.bar(x + (n - 1) * width, values, width, yerr=errors, capsize=2, label=TD_NAMES[td])
        ax.set_xticks(x, [TA_NAMES[ta] for ta in ALLOCATIONS], rotation=20)
        ax.set_title(f"Table III runs: {metric} (%), 95% intervals clustered by task")
        ax.set_ylim(0, 118)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(loc="upper center", ncol=3, fontsize=8)
    heuristic = sorted(k for k in scores if not k.startswith("learned"))
    title = "Success within a step budget (multiples of the expert's L)"
    _draw_budgets(axes[1][0], scores, heuristic, title, ncol=2)
    ax = axes[1][1]
    names = [n for n in TABLE_IV if n in scores]
    y = np.arange(len(names))
    for n, metric in enumerate(("SR@2L", "SPL")):
        values = [100 * scores[name]["overall"][metric] for name in names]
        ax.barh(y + (n - 0.5) * 0.4, values, 0.4, label=metric)
    ax.set_yticks(y, names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(0, 130)
    ax.set_title("Table IV runs (%)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(axis="x", alpha=0.3)
    if learned:
        from reference_agents.learned.report import draw_learned

        draw_learned(axes[2][0], scores)
        names = sorted(k for k in scores if k.startswith("learned"))
        _draw_budgets(axes[2][1], scores, names, "Learned runs: success within a step budget")
    fig.suptitle(f"Reference agents on {Path(split_dir).name}")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
