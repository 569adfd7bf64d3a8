"""Rows of the tasks table."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, doc_field, record
from emtp_bench.records.episode import GOAL_TYPE, SCATTER_TYPE

TASK_TYPES = ("I", "II", "III", "IV")  # IV: "tidy up", beyond the paper


def _list(t: pa.DataType) -> pa.DataType:
    return pa.list_(pa.field("item", t, nullable=False))


SUBTASK_TYPE = pa.struct(
    [
        doc_field("verb", pa.string(), "find, pick, heat, cool, clean, put or throw"),
        doc_field("object", pa.string(), "object type acted on"),
        doc_field("receptacle", pa.string(), "receptacle type, or 'blank'"),
    ]
)


@record(
    "tasks", "A task: an instruction with an implicit receptacle, in one (possibly masked) scene."
)
@dataclass(frozen=True)
class TaskRow:
    task_id: str = col(pa.string(), "unique id: <scene>/<type>-<action>-<objects>[-<put>]/m<level>")
    scene_id: str = col(pa.string(), "scene the task lives in")
    task_type: str = col(pa.string(), "I, II, III or IV (tidy up)")
    action: str = col(pa.string(), "heat, cool, clean, put or throw (the implicit slot's action)")
    objects: list = col(_list(pa.string()), "target object types (two for Type II)")
    receptacle: str = col(
        pa.string(), "reference answer of the implicit slot (first of `answers`, a label)"
    )
    answers: list = col(
        _list(pa.string()), "the reference answer: highest-graded accepted types present (ties)"
    )
    accepted_receptacles: list = col(
        _list(pa.string()), "every acceptable receptacle type present: the strict goal's set"
    )
    accepted_grades: list = col(
        _list(pa.float64()), "grade in [0, 1] of each accepted type, aligned"
    )
    object_answers: list = col(
        _list(pa.string()), "per object, its reference answer (Type IV: each its own)"
    )
    object_accepted: list = col(
        _list(_list(pa.string())), "per object, the types its goal clause accepts"
    )
    object_grades: list = col(_list(_list(pa.float64())), "per object, grades aligned")
    put_receptacle: str = col(pa.string(), "Type III: the explicit put receptacle", nullable=True)
    mask_level: int = col(
        pa.int8(), "0 unmasked; k removes the top k tie groups of accepted types present"
    )
    masked_types: list = col(_list(pa.string()), "receptacle types removed (fixture names)")
    removed_objects: list = col(
        _list(pa.string()), "instance ids removed (masked types and contents)"
    )
    ranking: list = col(
        _list(pa.string()), "the KB's candidates for the slot in the scene's room kinds, ranked"
    )
    lenient_receptacles: list = col(
        _list(_list(pa.string())),
        "per object, the present types with some evidence and no human veto (lenient goal)",
    )
    present_ranking: list = col(
        _list(pa.string()), "candidates present in the unmasked scene, best evidence first"
    )
    present_grades: list = col(_list(pa.float64()), "grade of each present candidate, aligned")
    acceptable_present: int = col(
        pa.int16(), "number of acceptable receptacle types present (after masking)"
    )
    ranked_above_answer: int = col(
        pa.int16(), "KB candidates (scene's room kinds) ranked above the reference answer"
    )
    unmasked_acceptable: int = col(
        pa.int16(), "number of acceptable receptacle types present in the unmasked scene"
    )
    instruction: str = col(pa.string(), "template instruction (the same at every mask level)")
    paraphrases: list = col(_list(pa.string()), "paraphrases that survived the parser round trip")
    goal: dict = col(GOAL_TYPE, "strict goal conditions")
    lenient_goal: dict = col(GOAL_TYPE, "lenient goal conditions")
    subtasks: list = col(_list(SUBTASK_TYPE), "ground-truth decomposition: sub-task triples")
    edges: list = col(_list(_list(pa.int8())), "precedence edges (a, b): sub-task a before b")
    scattered: list = col(
        _list(SCATTER_TYPE),
        "Type IV: instances put in or on another receptacle before step 0 (out of place)",
        default=(),
    )
