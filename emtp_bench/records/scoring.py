"""Rows of a score report's per-episode results table."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, record


@record("results", "Per-episode outcome of replaying a submission.")
@dataclass(frozen=True)
class ResultRow:
    episode_id: str = col(pa.string(), "episode id")
    task_id: str = col(pa.string(), "the episode's task (the cluster of the bootstrap)")
    setting: str = col(pa.string(), "easy or hard")
    task_type: str = col(pa.string(), "I, II or III")
    mask_level: int = col(pa.int8(), "0 to 3")
    submitted: bool = col(pa.bool_(), "false when the episode is missing from the submission")
    success: bool = col(pa.bool_(), "R: the strict goal held within max_steps")
    lenient_success: bool = col(pa.bool_(), "the lenient goal (any KB-listed receptacle) held")
    success_step: int = col(pa.int32(), "D: joint steps until the goal first held", nullable=True)
    expert_steps: int = col(pa.int32(), "L: the expert's makespan in joint steps")
    spl: float = col(pa.float64(), "R * L / max(L, D)")
    graded_credit: float = col(
        pa.float64(),
        "R * mean over implicit slots of grade(type used) / grade(reference answer), in [0, 1]",
    )
    graded_spl: float = col(pa.float64(), "graded_credit * L / max(L, D)")
    steps: int = col(pa.int32(), "joint steps replayed")
    total_actions: int = col(pa.int32(), "agent actions other than Wait and Stop")
    balance: float = col(pa.float64(), "least over most active agent's action count (0 if none)")
    failed_actions: int = col(pa.int32(), "actions that failed as data (blocked, out of reach ...)")
    reason: str = col(
        pa.string(), "success, all_stopped, max_steps, actions_exhausted, missing or malformed"
    )
    detail: str = col(pa.string(), "unmet goal clauses or the malformed call, empty on success")
