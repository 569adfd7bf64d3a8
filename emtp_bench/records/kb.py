"""Rows of the knowledge-base tables (see docs/knowledge_base.md for the counting rules)."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from emtp_bench.records.declare import col, record

SOURCE_DOC = (
    "where the row comes from: 'alfred' (attested in ALFRED) or 'prior' (AI2-THOR documentation)"
)


@record("kb_triples", "Ranked (action, object, receptacle) triples with trajectory counts.")
@dataclass(frozen=True)
class TripleRow:
    action: str = col(pa.string(), "one of heat, cool, clean, put, throw")
    object: str = col(
        pa.string(), "AI2-THOR object type, base form (TomatoSliced counts as Tomato)"
    )
    receptacle: str = col(pa.string(), "AI2-THOR receptacle type")
    count: int = col(pa.int64(), "number of trajectories whose task-level triple this is")
    count_sliced: int = col(pa.int64(), "of those, trajectories where the object was sliced")
    rank: int = col(
        pa.int32(), "1-based rank among receptacles of (action, object); alfred rows first"
    )
    source: str = col(pa.string(), SOURCE_DOC)


@record(
    "kb_followups",
    "The put that follows a heat/cool/clean in ALFRED's pick_*_then_place tasks (Type III).",
)
@dataclass(frozen=True)
class FollowupRow:
    process_action: str = col(pa.string(), "heat, cool or clean")
    object: str = col(pa.string(), "AI2-THOR object type, base form")
    process_receptacle: str = col(pa.string(), "receptacle type that performed the processing")
    put_receptacle: str = col(pa.string(), "receptacle type the processed object was put on or in")
    count: int = col(pa.int64(), "number of trajectories")


@record("kb_affordances", "Which object types can undergo which action.")
@dataclass(frozen=True)
class AffordanceRow:
    action: str = col(pa.string(), "one of heat, cool, clean, put, throw")
    object: str = col(pa.string(), "AI2-THOR object type, base form")
    count: int = col(pa.int64(), "trajectories attesting it (0 for prior rows)")
    source: str = col(pa.string(), SOURCE_DOC)


@record("kb_placement", "Placement constraints: which receptacle types accept which object types.")
@dataclass(frozen=True)
class PlacementRow:
    receptacle: str = col(pa.string(), "AI2-THOR receptacle type")
    object: str = col(pa.string(), "AI2-THOR object type, base form")
    count: int = col(
        pa.int64(), "PutObject steps in ALFRED plans placing the object there (0 for prior rows)"
    )
    source: str = col(pa.string(), SOURCE_DOC)


@record("kb_lexicon", "Words people use for actions and object types in ALFRED's annotations.")
@dataclass(frozen=True)
class LexiconRow:
    kind: str = col(pa.string(), "'action' or 'object'")
    key: str = col(pa.string(), "action name (heat ...) or AI2-THOR object type")
    phrase: str = col(
        pa.string(), "lower-case lemma phrase: a verb or phrasal verb, or a noun phrase"
    )
    count: int = col(pa.int64(), "annotation sentences using the phrase for the key")
    share_of_key: float = col(pa.float64(), "count / all phrase uses for the key: P(phrase | key)")
    share_of_phrase: float = col(
        pa.float64(), "count / all uses of the phrase within the kind: P(key | phrase)"
    )


@record(
    "kb_room_types", "How often each object type appears per room kind in AI2-THOR floor plans."
)
@dataclass(frozen=True)
class RoomTypeRow:
    room_kind: str = col(pa.string(), "kitchen, living_room, bedroom or bathroom")
    object_type: str = col(pa.string(), "AI2-THOR object type")
    floor_plans_with: int = col(pa.int32(), "floor plans of that kind listing the type")
    floor_plans_total: int = col(pa.int32(), "floor plans of that kind")
    presence: float = col(pa.float64(), "floor_plans_with / floor_plans_total")
    mean_instances: float = col(
        pa.float64(),
        "mean number of distinct instances per floor plan that has the type, where ids are known",
        nullable=True,
    )


@record("kb_room_sizes", "Size of each AI2-THOR floor plan on the 0.25 m grid.")
@dataclass(frozen=True)
class RoomSizeRow:
    floor_plan: str = col(pa.string(), "FloorPlanN")
    room_kind: str = col(pa.string(), "kitchen, living_room, bedroom or bathroom")
    reachable_cells: int = col(pa.int32(), "reachable 0.25 m cells in gen/layouts")
    width_cells: int = col(pa.int32(), "extent of reachable cells along x, in cells")
    depth_cells: int = col(pa.int32(), "extent of reachable cells along z, in cells")


@record(
    "kb_human_votes",
    "Housekeep's human votes (Kant et al., ECCV 2022) on where an object type belongs, per room "
    "kind and receptacle type.",
)
@dataclass(frozen=True)
class HumanVoteRow:
    object: str = col(pa.string(), "AI2-THOR object type")
    room: str = col(pa.string(), "kitchen, living_room, bedroom or bathroom")
    receptacle: str = col(pa.string(), "AI2-THOR receptacle type")
    correct: int = col(pa.int32(), "votes for 'correct' (tidy) placement, summed over categories")
    misplaced: int = col(pa.int32(), "votes for 'misplaced' (untidy but found there)")
    implausible: int = col(pa.int32(), "votes for 'implausible' (never found there)")
    annotators: int = col(pa.int32(), "10 x number of pooled object categories")
    object_categories: list[str] = col(
        pa.list_(pa.field("item", pa.string(), nullable=False)),
        "Housekeep object categories pooled for the object type",
    )
    receptacle_category: str = col(
        pa.string(), "Housekeep receptacle category taken: most correct votes in the room"
    )
    match: str = col(pa.string(), "'direct' if both sides map directly, else 'proxy'")
    source: str = col(pa.string(), "'housekeep'")
