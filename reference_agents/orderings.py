"""The paper's orderings checked cell by cell on a set of runs.

Each claim compares a better and a worse agent over the cells (setting x task type) of
every pair the claim covers (for "DTD over FTD": the pair dtd-X / ftd-X for each of the
six allocations X). A cell counts as *holds* when the better agent's metric is strictly
higher, *tie* when equal to the printed precision (0.1 percentage point), *fails*
otherwise. Cells where either run misses an episode (a partial run, ``--limit``) are
skipped, since the scorer counts a missing episode as a failure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from reference_agents.allocation import ALLOCATIONS
from reference_agents.registry import TD_NAMES

SETTINGS = ("easy", "hard")
TYPES = ("I", "II", "III")
DECOMPOSITIONS = tuple(TD_NAMES)  # the paper's column order


@dataclass(frozen=True)
class Claim:
    text: str
    pairs: tuple[tuple[str, str], ...]  # (better, worse) agent names


def _over_allocations(better: str, worse: str) -> tuple[tuple[str, str], ...]:
    return tuple((f"{better}-{ta}", f"{worse}-{ta}") for ta in ALLOCATIONS)


def _over_decompositions(better: str, worse: str) -> tuple[tuple[str, str], ...]:
    return tuple((f"{td}-{better}", f"{td}-{worse}") for td in DECOMPOSITIONS)


CLAIMS = (
    Claim("DTD over FTD", _over_allocations("dtd", "ftd")),
    Claim("Oracle-TD over DTD", _over_allocations("oracle", "dtd")),
    Claim("DTA over FTA", _over_decompositions("dta", "fta")),
    Claim("FTA over Init", _over_decompositions("fta", "init")),
    Claim("Init over Random", _over_decompositions("init", "random")),
    Claim("Oracle-DTA over DTA", _over_decompositions("oracle_dta", "dta")),
    Claim("Oracle-FTA over FTA", _over_decompositions("oracle_fta", "fta")),
    Claim(
        "multi-agent over single agent",
        (("oracle-oracle_fta", "single-oracle"), ("dtd-dta", "single-dtd")),
    ),
    Claim(
        "communication over none",
        (("oracle-oracle_fta", "oracle-oracle_fta-nocomm"), ("dtd-dta", "dtd-dta-nocomm")),
    ),
)


def _value(scores: dict[str, Any], setting: str, task_type: str, metric: str) -> float | None:
    group = scores["by_setting_and_type"].get(f"{setting}/{task_type}")
    if not group or group.get("missing", 0) > 0:
        return None
    return round(100 * group[metric], 1)


def tally(claim: Claim, scores: dict[str, dict[str, Any]], metric: str) -> dict[str, list[str]]:
    """Cells where the claim holds, ties and fails: ``{"holds": [...], ...}`` of labels
    ``better vs worse setting/type``."""
    out: dict[str, list[str]] = {"holds": [], "tie": [], "fails": []}
    for better, worse in claim.pairs:
        if better not in scores or worse not in scores:
            continue
        for setting in SETTINGS:
            for task_type in TYPES:
                a = _value(scores[better], setting, task_type, metric)
                b = _value(scores[worse], setting, task_type, metric)
                if a is None or b is None:
                    continue
                label = f"{better} vs {worse} {setting}/{task_type}"
                out["holds" if a > b else "tie" if a == b else "fails"].append(label)
    return out


def orderings_table(scores: dict[str, dict[str, Any]]) -> str:
    """Markdown: for each claim, cells holding / tied / failing on SR and on SPL, and the
    cells where it fails on SR."""
    lines = [
        "| Claim | SR holds / tie / fails | SPL holds / tie / fails | fails on SR |",
        "|---|---|---|---|",
    ]
    for claim in CLAIMS:
        sr, spl = tally(claim, scores, "SR"), tally(claim, scores, "SPL")
        if not any(sr.values()):
            continue
        counts = [f"{len(t['holds'])} / {len(t['tie'])} / {len(t['fails'])}" for t in (sr, spl)]
        failing = "; ".join(sr["fails"]) or "none"
        lines.append(f"| {claim.text} | {counts[0]} | {counts[1]} | {failing} |")
    return "\n".join(lines) + "\n"
