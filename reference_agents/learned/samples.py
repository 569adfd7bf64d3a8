"""The fields of one exported training sample (per agent and sub-goal step).

``FIELDS`` maps each field to its stored dtype and per-sample shape; ``map_bits`` and
``mask_bits`` hold ``np.packbits`` of the flattened ``map`` and ``action_mask`` of the
learnable sub-goal observation (:mod:`emtp_bench.learnable`), which the iterator unpacks.
"""

from __future__ import annotations

import numpy as np

from emtp_bench.learnable.semantic_map import N_CHANNELS, WINDOW
from emtp_bench.learnable.spaces import N_SUBGOAL
from emtp_bench.learnable.vocab import INSTRUCTION_LENGTH, MAX_OBJECTS, N_TYPES

MAP_SHAPE = (N_CHANNELS, WINDOW, WINDOW)
MAP_BYTES = (int(np.prod(MAP_SHAPE)) + 7) // 8
MASK_BYTES = (N_SUBGOAL + 7) // 8
NO_SUBGOAL = N_SUBGOAL  # prev_subgoal before an agent's first sub-goal
SETTINGS = ("easy", "hard")

FIELDS: dict[str, tuple[str, tuple[int, ...], str]] = {
    # observation
    "map_bits": ("uint8", (MAP_BYTES,), "packed egocentric semantic map (126, 33, 33)"),
    "mask_bits": ("uint8", (MASK_BYTES,), "packed sub-goal action mask (935,)"),
    "instruction": ("int16", (INSTRUCTION_LENGTH,), "instruction ids (learnable.vocab)"),
    "held": ("int16", (), "type id held (0 none)"),
    "last_result": ("int8", (), "last result code (0 none, else RESULT_CODES index + 1)"),
    "subtask": ("int16", (3,), "next interaction: kind + 1, object type id, receptacle type id"),
    "prev_subgoal": ("int16", (), f"previous sub-goal index ({NO_SUBGOAL}: none yet)"),
    # targets
    "subgoal": ("int16", (), "the expert's sub-goal index in the learnable sub-goal space"),
    "dx": ("int8", (), "sub-goal x cells + 4 (0..8; -1 when not a move)"),
    "dy": ("int8", (), "sub-goal y cells + 4 (0..8; -1 when not a move)"),
    "rot": ("int8", (), "sub-goal quarter turns (0..3; -1 when not a move)"),
    "stop": ("int8", (), "1 when the sub-goal ends navigation (Stop or an interaction)"),
    "receptacle": ("int16", (), "type id of the task's reference receptacle"),
    "object_receptacles": ("int16", (MAX_OBJECTS,), "per instruction object, its answer type"),
    "distance": ("float32", (N_TYPES,), "path steps to the nearest pose of each type (-1 none)"),
    "seen": ("uint8", (N_TYPES,), "1 for types in the agent's map memory now"),
    # bookkeeping
    "episode": ("int32", (), "index into the manifest's episodes"),
    "window": ("int32", (), "sub-goal step of the episode"),
    "agent": ("int8", (), "agent index"),
    "n_agents": ("int8", (), "agents in the episode"),
    "setting": ("int8", (), "0 easy, 1 hard"),
    "task_type": ("int8", (), "1-4 for I-IV"),
}


def empty_block(n: int) -> dict[str, np.ndarray]:
    return {k: np.zeros((n, *shape), dtype=dtype) for k, (dtype, shape, _) in FIELDS.items()}


def unpack_map(bits: np.ndarray) -> np.ndarray:
    """(B, MAP_BYTES) packed -> uint8 (B, 126, 33, 33)."""
    flat = np.unpackbits(bits, axis=-1, count=int(np.prod(MAP_SHAPE)))
    return flat.reshape(len(bits), *MAP_SHAPE)


def unpack_mask(bits: np.ndarray) -> np.ndarray:
    return np.unpackbits(bits, axis=-1, count=N_SUBGOAL)
