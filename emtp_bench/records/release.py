"""Rows of a public release's evaluation splits and of its private answer key.

A release (``emtp-bench release``, docs/release.md) keeps train whole; each withheld
split keeps only what an agent may know (:class:`PublicEpisodeRow`), and everything a
scorer needs beyond that goes to the answer key (:class:`AnswerRow`), which the host keeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, record
from emtp_bench.records.episode import GOAL_TYPE
from emtp_bench.records.scene import POSE_TYPE


def _list(t: pa.DataType) -> pa.DataType:
    return pa.list_(pa.field("item", t, nullable=False))


@record(
    "public_episodes",
    "An episode of a withheld split as released: what an agent may know, no answers.",
)
@dataclass(frozen=True)
class PublicEpisodeRow:
    episode_id: str = col(pa.string(), "opaque id within the release: <split>-<number>")
    scene_id: str = col(
        pa.string(), "opaque id of the episode's scene as the agents find it (scenes.parquet)"
    )
    split: str = col(pa.string(), "valid_unseen or test_unseen")
    setting: str = col(pa.string(), "easy (one room) or hard (multi-room house)")
    task_type: str = col(pa.string(), "I, II, III or IV (tidy up)")
    instruction: str = col(pa.string(), "the template instruction")
    n_agents: int = col(pa.int8(), "number of agents")
    starts: list = col(
        _list(POSE_TYPE), "agent start poses (cell indices, heading in degrees)", unit="cells, deg"
    )
    max_steps: int = col(
        pa.int32(),
        "step limit of the environment: the split's largest (each episode's own is in the key)",
        unit="joint steps",
    )


@record("answers", "The private answer key of a release: one row per withheld episode.")
@dataclass(frozen=True)
class AnswerRow:
    episode_id: str = col(pa.string(), "the public episode id (public_episodes.episode_id)")
    split: str = col(pa.string(), "the withheld split the episode belongs to")
    source_episode_id: str = col(pa.string(), "the episode's id in the full build")
    task_id: str = col(pa.string(), "the episode's task in the full build (bootstrap cluster)")
    source_scene_id: str = col(pa.string(), "the unmasked scene in the full build")
    mask_level: int = col(pa.int8(), "0 (unmasked) to 3: top-k candidate types removed")
    removed_objects: list = col(
        _list(pa.string()), "instance ids of the full build's scene absent from the episode"
    )
    goal: dict = col(GOAL_TYPE, "strict goal conditions (schemas/goal.schema.json)")
    lenient_goal: dict = col(GOAL_TYPE, "goal accepting any receptacle the KB lists for the pair")
    max_steps: int = col(
        pa.int32(),
        "the episode's own step limit, max(min, factor * L) by the recipe: the replay's",
        unit="joint steps",
    )
    expert_steps: int = col(
        pa.int32(), "L: makespan of the expert's collision-free plan", unit="joint steps"
    )
    expert_lower_bound: int = col(
        pa.int32(),
        "makespan of independent shortest paths, ignoring collisions",
        unit="joint steps",
    )
    expert_actions: int = col(
        pa.int32(), "total expert actions other than Wait and Stop", unit="actions"
    )
