"""Rows of the episode and demonstration tables of a built split."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, doc_field, record
from emtp_bench.records.scene import POSE_TYPE


def _list(t: pa.DataType) -> pa.DataType:
    return pa.list_(pa.field("item", t, nullable=False))


CLAUSE_TYPE = pa.struct(
    [
        doc_field("var", pa.int8(), "object-instance variable the clause binds"),
        doc_field("kind", pa.string(), "processed (state flag set) or placed (in or on)"),
        doc_field("object_type", pa.string(), "type of the instance the variable binds"),
        doc_field("action", pa.string(), "heat, cool or clean (processed clauses)", nullable=True),
        doc_field("receptacle_types", _list(pa.string()), "receptacle types that satisfy it"),
        doc_field(
            "grades", _list(pa.float64()), "grade in [0, 1] of each type, aligned (empty: all 1)"
        ),
    ]
)
SCATTER_TYPE = pa.struct(
    [
        doc_field("object_id", pa.string(), "instance moved before step 0"),
        doc_field("receptacle_id", pa.string(), "receptacle it starts in or on"),
    ]
)
GOAL_TYPE = pa.struct(
    [
        doc_field("clauses", _list(CLAUSE_TYPE), "conditions that must all hold"),
        doc_field("after", _list(_list(pa.int8())), "ordering (a, b): clause b holds after a"),
    ]
)


@record("episodes", "An episode: a task in a scene with agent start poses and its expert figures.")
@dataclass(frozen=True)
class EpisodeRow:
    episode_id: str = col(pa.string(), "unique id within the dataset")
    task_id: str = col(pa.string(), "the task this episode instantiates")
    scene_id: str = col(pa.string(), "scene (room or house) in scenes.parquet")
    split: str = col(pa.string(), "train, valid_unseen or test_unseen")
    setting: str = col(pa.string(), "easy (one room) or hard (multi-room house)")
    task_type: str = col(pa.string(), "I, II or III")
    mask_level: int = col(pa.int8(), "0 (unmasked) to 3: top-k candidate types removed")
    removed_objects: list = col(_list(pa.string()), "instance ids absent from this episode's scene")
    instruction: str = col(pa.string(), "the template instruction")
    n_agents: int = col(pa.int8(), "number of agents")
    starts: list = col(_list(POSE_TYPE), "agent start poses (cell indices, heading in degrees)")
    goal: dict = col(GOAL_TYPE, "strict goal conditions (schemas/goal.schema.json)")
    lenient_goal: dict = col(GOAL_TYPE, "goal accepting any receptacle the KB lists for the pair")
    max_steps: int = col(pa.int32(), "step limit in joint steps")
    expert_steps: int = col(
        pa.int32(), "L: makespan of the expert's collision-free plan (joint steps)"
    )
    expert_lower_bound: int = col(
        pa.int32(), "makespan of independent shortest paths, ignoring collisions"
    )
    expert_actions: int = col(pa.int32(), "total expert actions other than Wait and Stop")
    placement_level: int = col(
        pa.int8(),
        "start placement level: 0 strict (agents > 1 m apart and > 1 m from targets), "
        "1-4 relaxed for small rooms (docs/tasks_and_episodes.md, Episodes)",
        default=0,
    )
    scattered: list = col(
        _list(SCATTER_TYPE),
        "Type IV: instances put in or on another receptacle before step 0 (out of place)",
        default=(),
    )


@record(
    "demonstrations", "Expert demonstrations: per-step joint actions and the sub-task allocation."
)
@dataclass(frozen=True)
class DemonstrationRow:
    episode_id: str = col(pa.string(), "episode id")
    actions: list = col(
        _list(pa.list_(pa.field("item", pa.string(), nullable=True))),
        "per joint step, one action string per agent (null once the agent has stopped)",
    )
    allocation: list = col(
        _list(_list(pa.string())),
        "per agent, the sub-tasks it was assigned, as 'verb object receptacle' strings",
    )
