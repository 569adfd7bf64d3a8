"""The learned agents' section of ``emtp-agents report``: their Table III (FTD/DTD x
FTA/DTA) and Table IV (single agent, without and with communication) rows beside the
paper's own learned numbers, and the paper's orderings checked on them cell by cell
(:func:`reference_agents.orderings.tally`: paired 95% intervals clustered by task)."""

from __future__ import annotations

from typing import Any

import pandas as pd

from emtp_bench.scoring.report import with_interval
from reference_agents.learned.variants import ALLOCATIONS, DECOMPOSITIONS
from reference_agents.orderings import SETTINGS, TYPES, Claim, tally

#: the paper's Table III (SR, SPL in percent) for FTD/DTD x FTA/DTA, per setting and type
PAPER_III: dict[tuple[str, str, str, str], tuple[float, float]] = {
    ("easy", "fta", "I", "ftd"): (17.3, 4.4),
    ("easy", "fta", "I", "dtd"): (44.9, 9.7),
    ("easy", "fta", "II", "ftd"): (3.8, 0.9),
    ("easy", "fta", "II", "dtd"): (14.7, 3.6),
    ("easy", "fta", "III", "ftd"): (22.0, 6.1),
    ("easy", "fta", "III", "dtd"): (22.0, 6.1),
    ("easy", "dta", "I", "ftd"): (18.9, 5.1),
    ("easy", "dta", "I", "dtd"): (45.1, 10.3),
    ("easy", "dta", "II", "ftd"): (4.6, 1.1),
    ("easy", "dta", "II", "dtd"): (17.3, 4.4),
    ("easy", "dta", "III", "ftd"): (27.0, 6.8),
    ("easy", "dta", "III", "dtd"): (27.0, 6.8),
    ("hard", "fta", "I", "ftd"): (18.1, 11.8),
    ("hard", "fta", "I", "dtd"): (18.6, 12.0),
    ("hard", "fta", "II", "ftd"): (2.7, 0.9),
    ("hard", "fta", "II", "dtd"): (8.0, 3.2),
    ("hard", "fta", "III", "ftd"): (4.5, 0.8),
    ("hard", "fta", "III", "dtd"): (4.5, 0.8),
    ("hard", "dta", "I", "ftd"): (19.6, 12.5),
    ("hard", "dta", "I", "dtd"): (22.0, 13.2),
    ("hard", "dta", "II", "ftd"): (5.3, 2.3),
    ("hard", "dta", "II", "dtd"): (9.3, 3.9),
    ("hard", "dta", "III", "ftd"): (13.4, 2.9),
    ("hard", "dta", "III", "dtd"): (13.4, 2.9),
}

#: the paper's Table IV (SR, SPL per type I-III; its runs use Oracle-TD and Oracle-FTA)
PAPER_IV: dict[tuple[str, str], tuple[float, ...]] = {
    ("easy", "learned-single"): (46.3, 10.4, 10.1, 2.3, 22.0, 8.7),
    ("easy", "learned-dtd-dta-nocomm"): (77.8, 16.0, 29.8, 7.0, 26.5, 6.0),
    ("easy", "learned-dtd-dta"): (78.2, 16.2, 31.3, 7.5, 31.0, 7.2),
    ("hard", "learned-single"): (23.9, 10.6, 1.3, 0.8, 4.5, 1.6),
    ("hard", "learned-dtd-dta-nocomm"): (52.7, 26.4, 18.7, 8.0, 7.5, 1.9),
    ("hard", "learned-dtd-dta"): (55.0, 30.7, 20.0, 6.7, 11.9, 3.1),
}

TABLE_IV_ROWS = (
    ("learned-single", "Single-Agent (learned, DTD, DTA)"),
    ("learned-dtd-dta-nocomm", "Multi-Agent w/o Com. (learned, DTD, DTA)"),
    ("learned-dtd-dta", "Multi-Agent (learned, DTD, DTA)"),
)


def _pairs_td(better: str, worse: str) -> tuple[tuple[str, str], ...]:
    return tuple(
        (f"learned-{better}-{ta}{c}", f"learned-{worse}-{ta}{c}")
        for ta in ALLOCATIONS
        for c in ("", "-nocomm")
    )


def _pairs_ta(better: str, worse: str) -> tuple[tuple[str, str], ...]:
    return tuple(
        (f"learned-{td}-{better}{c}", f"learned-{td}-{worse}{c}")
        for td in DECOMPOSITIONS
        for c in ("", "-nocomm")
    )


LEARNED_CLAIMS = (
    Claim("DTD over FTD", _pairs_td("dtd", "ftd")),
    Claim("DTA over FTA", _pairs_ta("dta", "fta")),
    Claim("multi-agent over single agent", (("learned-dtd-dta", "learned-single"),)),
    Claim(
        "communication over none",
        tuple(
            (f"learned-{td}-{ta}", f"learned-{td}-{ta}-nocomm")
            for td in DECOMPOSITIONS
            for ta in ALLOCATIONS
        ),
    ),
)


def _cell(scores: dict[str, Any] | None, setting: str, task_type: str) -> list[str]:
    group = (scores or {}).get("by_setting_and_type", {}).get(f"{setting}/{task_type}")
    if not group:
        return ["-", "-"]
    return [with_interval(group, "SR"), with_interval(group, "SPL")]


def learned_table_iii(scores: dict[str, dict[str, Any]], communication: bool = True) -> str:
    """Markdown: rows setting x allocation, columns type x decomposition (SR, SPL), each
    learned cell followed by the paper's."""
    suffix = "" if communication else "-nocomm"
    header = ["Setting", "Allocation"]
    for t in TYPES:
        for td in DECOMPOSITIONS:
            name = td.upper()
            header += [f"{t} {name} SR", f"{t} {name} SPL", f"{t} {name} paper SR / SPL"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for setting in SETTINGS:
        for ta in ALLOCATIONS:
            row = [setting.capitalize(), ta.upper()]
            for t in TYPES:
                for td in DECOMPOSITIONS:
                    row += _cell(scores.get(f"learned-{td}-{ta}{suffix}"), setting, t)
                    sr, spl = PAPER_III[(setting, ta, t, td)]
                    row.append(f"{sr:.1f} / {spl:.1f}")
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def learned_table_iv(scores: dict[str, dict[str, Any]]) -> str:
    """Markdown: single agent, without and with communication (SR, SPL per type), and the
    paper's row (its Oracle-TD, Oracle-FTA runs) as SR / SPL per type."""
    header = ["Setting", "Method"] + [f"Type {t} {m}" for t in TYPES for m in ("SR", "SPL")]
    header += [f"Type {t} paper SR / SPL" for t in TYPES]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for setting in SETTINGS:
        for name, label in TABLE_IV_ROWS:
            row = [setting.capitalize(), label]
            for t in TYPES:
                row += _cell(scores.get(name), setting, t)
            paper = PAPER_IV[(setting, name)]
            row += [f"{paper[2 * k]:.1f} / {paper[2 * k + 1]:.1f}" for k in range(3)]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def learned_orderings(results: dict[str, pd.DataFrame], metrics=("SR", "SPL")) -> str:
    """Markdown: each claim's cells holding / tied / failing on the learned runs."""
    head = " | ".join(f"{m} holds / tie / fails" for m in metrics)
    lines = [f"| Claim | {head} |", "|---|" + "---|" * len(metrics)]
    for claim in LEARNED_CLAIMS:
        tallies = [tally(claim, results, m) for m in metrics]
        if not tallies[0]:
            continue
        counts = []
        for cells in tallies:
            n = {v: sum(c.verdict == v for c in cells) for v in ("holds", "tie", "fails")}
            counts.append(f"{n['holds']} / {n['tie']} / {n['fails']}")
        lines.append(f"| {claim.text} | {' | '.join(counts)} |")
    return "\n".join(lines) + "\n"


def heuristic_counterpart(name: str) -> str:
    """The reference agent a learned variant replaces parts of: ``learned-dtd-dta`` ->
    ``dtd-dta``, ``learned-single`` -> ``single-dtd`` (both decompose with DTD)."""
    rest = name.removeprefix("learned-")
    return "single-dtd" if rest == "single" else rest


def learned_bars(scores: dict[str, dict[str, Any]], metric: str) -> list[tuple[str, float, float]]:
    """(run, overall ``metric`` in %, heuristic counterpart's in % or NaN) for every
    learned run scored, in name order."""
    rows = []
    for name in sorted(k for k in scores if k.startswith("learned")):
        other = scores.get(heuristic_counterpart(name))
        heuristic = 100 * other["overall"][metric] if other else float("nan")
        rows.append((name, 100 * scores[name]["overall"][metric], heuristic))
    return rows


def draw_learned(ax, scores: dict[str, dict[str, Any]]) -> None:
    """Horizontal bars on ``ax``: SR@2L and SPL (%) of each learned run, with the same
    figures of its heuristic counterpart where that run was scored too (hatched)."""
    import numpy as np

    rows = {m: learned_bars(scores, m) for m in ("SR@2L", "SPL")}
    names = [name for name, _, _ in rows["SR@2L"]]
    y = np.arange(len(names))
    for k, metric in enumerate(("SR@2L", "SPL")):
        learned = [v for _, v, _ in rows[metric]]
        heuristic = [h for _, _, h in rows[metric]]
        offset = (2 * k - 1.5) * 0.2
        ax.barh(y + offset, learned, 0.2, label=f"{metric} learned")
        ax.barh(
            y + offset + 0.2, heuristic, 0.2, hatch="//", alpha=0.5, label=f"{metric} heuristic"
        )
    ax.set_yticks(y, names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(0, 118)
    ax.set_title("Learned runs beside their heuristic counterparts (%)")
    ax.legend(loc="lower right", fontsize=7, ncol=2)
    ax.grid(axis="x", alpha=0.3)


def learned_section(scores: dict[str, dict[str, Any]], results: dict[str, pd.DataFrame]) -> str:
    """The report's learned section ('' without learned runs)."""
    learned = {k: v for k, v in scores.items() if k.startswith("learned")}
    if not learned:
        return ""
    parts = [
        "## The learned planner: Table III (FTD/DTD x FTA/DTA), with communication",
        "",
        "Each learned cell is followed by the paper's own figure (its Table III).",
        "",
        learned_table_iii(learned),
        "## The learned planner: Table III without communication",
        "",
        learned_table_iii(learned, communication=False),
        "## The learned planner: Table IV",
        "",
        learned_table_iv(learned),
        "## The paper's orderings on the learned runs (SR and SPL, paired 95% intervals)",
        "",
        learned_orderings({k: v for k, v in results.items() if k.startswith("learned")}),
    ]
    return "\n".join(parts)
