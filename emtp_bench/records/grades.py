"""Rows of the knowledge base's graded-answer table (docs/knowledge_base.md, "Grades")."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, record


@record(
    "kb_grades",
    "Every candidate receptacle of an (action, object) in a room kind, with its evidence and "
    "its grade in [0, 1].",
)
@dataclass(frozen=True)
class GradeRow:
    action: str = col(pa.string(), "one of heat, cool, clean, put, throw")
    object: str = col(pa.string(), "AI2-THOR object type (base form)")
    room: str = col(pa.string(), "room kind: kitchen, living_room, bedroom or bathroom")
    receptacle: str = col(pa.string(), "AI2-THOR receptacle type")
    grade: float = col(pa.float64(), "grade in [0, 1] by the documented rule")
    acceptable: bool = col(pa.bool_(), "grade >= 0.5 and not vetoed as implausible")
    decided_by: str = col(
        pa.string(),
        "the evidence that set the grade: 'housekeep' (human votes), 'implausible' (human "
        "veto), 'not_offered' (object judged by people, receptacle not among their choices), "
        "'alfred' (ALFRED task counts) or 'prior' (AI2-THOR documentation)",
    )
    alfred_count: int = col(pa.int64(), "ALFRED trajectories whose task is this triple")
    alfred_share: float = col(pa.float64(), "alfred_count / the largest count of the pair")
    prior: bool = col(pa.bool_(), "the AI2-THOR prior documents the receptacle for the pair")
    human_correct: int = col(pa.int32(), "Housekeep annotators voting 'correct' (0 if none)")
    human_implausible: int = col(pa.int32(), "Housekeep annotators voting 'implausible'")
    human_annotators: int = col(pa.int32(), "Housekeep annotators asked (0: no human evidence)")
