"""Fixed vocabularies of the learnable interface: object types, task types and actions.

Every id is the same in every scene and build: object type ``t`` has id
``TYPE_IDS[t] = 1 + sorted(OBJECT_TYPES).index(t)`` (0 means none), over the knowledge
base's type vocabulary (:data:`emtp_bench.kb.vocab.OBJECT_TYPES`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from emtp_bench.errors import EmtpError
from emtp_bench.kb.vocab import OBJECT_TYPES
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.tasks.spec import PLACE_ACTIONS, PROCESS_ACTIONS, TIDY_OBJECTS

TYPES: tuple[str, ...] = tuple(sorted(OBJECT_TYPES))
TYPE_IDS: dict[str, int] = {t: k + 1 for k, t in enumerate(TYPES)}
N_TYPES = len(TYPES)
INSTRUCTION_ACTIONS: tuple[str, ...] = PROCESS_ACTIONS + PLACE_ACTIONS
MAX_OBJECTS = TIDY_OBJECTS[1]
#: instruction vector: task type, action, MAX_OBJECTS object types, explicit receptacle
INSTRUCTION_LENGTH = 3 + MAX_OBJECTS


def type_id(object_type: str) -> int:
    """Id 1..N_TYPES of an object type of the vocabulary; an unknown type is an error."""
    found = TYPE_IDS.get(object_type)
    if found is None:
        raise EmtpError(
            f"object type '{object_type}' is not in the knowledge base's type vocabulary"
        )
    return found


@dataclass(frozen=True)
class Instruction:
    """What an instruction states explicitly (never the implicit receptacle)."""

    task_type: str  # I, II, III or IV
    action: str  # heat, cool, clean, put or throw
    objects: tuple[str, ...]  # target object types, in instruction order
    put_receptacle: str | None = None  # Type III's explicit receptacle

    @classmethod
    def from_task_row(cls, row: dict[str, Any]) -> Instruction:
        put = row.get("put_receptacle")
        return cls(
            task_type=str(row["task_type"]),
            action=str(row["action"]),
            objects=tuple(str(t) for t in row["objects"]),
            put_receptacle=put if isinstance(put, str) and put else None,
        )

    def vector(self) -> np.ndarray:
        """int64 ``(INSTRUCTION_LENGTH,)``: ``1 + TASK_TYPES.index``, ``1 +
        INSTRUCTION_ACTIONS.index``, the object type ids (0-padded to MAX_OBJECTS), and the
        explicit receptacle's type id (0 for none)."""
        if len(self.objects) > MAX_OBJECTS:
            raise EmtpError(f"an instruction names at most {MAX_OBJECTS} object types")
        out = np.zeros(INSTRUCTION_LENGTH, dtype=np.int64)
        out[0] = TASK_TYPES.index(self.task_type) + 1
        out[1] = INSTRUCTION_ACTIONS.index(self.action) + 1
        for n, t in enumerate(self.objects):
            out[2 + n] = type_id(t)
        out[-1] = type_id(self.put_receptacle) if self.put_receptacle else 0
        return out
