"""Rows of the episode and demonstration tables of a built split."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, record
from emtp_bench.records.scene import POSE_TYPE


def _list(t: pa.DataType) -> pa.DataType:
    return pa.list_(pa.field("item", t, nullable=False))


CLAUSE_TYPE = pa.struct(
    [
        pa.field("var", pa.int8(), nullable=False),
        pa.field("kind", pa.string(), nullable=False),
        pa.field("object_type", pa.string(), nullable=False),
        pa.field("action", pa.string(), nullable=True),
        pa.field("receptacle_types", _list(pa.string()), nullable=False),
        pa.field("grades", _list(pa.float64()), nullable=False),
    ]
)
GOAL_TYPE = pa.struct(
    [
        pa.field("clauses", _list(CLAUSE_TYPE), nullable=False),
        pa.field("after", _list(_list(pa.int8())), nullable=False),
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
