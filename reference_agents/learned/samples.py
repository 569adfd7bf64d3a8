"""The fields of one exported training sample (per agent and sub-goal step), and shards.

``FIELDS`` maps each field to its stored dtype and per-sample shape; ``map_bits`` and
``mask_bits`` hold ``np.packbits`` of the flattened ``map`` and ``action_mask`` of the
learnable sub-goal observation (:mod:`emtp_bench.learnable`), which the iterator unpacks.

A shard is an Arrow IPC file (``shard-NNNNN.arrow``, buffers compressed with zstd): one
column per field, a fixed-size list of the field's dtype for fields with a shape.
:func:`read_shard` also reads the ``.npz`` shards of format 1 (one array per field).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa

from emtp_bench.io.atomic import atomic_open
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


SHARD_SUFFIX = ".arrow"
_IPC = pa.ipc.IpcWriteOptions(compression=pa.Codec("zstd", compression_level=3))


def shard_table(arrays: dict[str, np.ndarray]) -> pa.Table:
    """The Arrow table of one shard's arrays (``FIELDS`` order)."""
    columns = {}
    for key, (dtype, shape, _) in FIELDS.items():
        values = np.ascontiguousarray(arrays[key], dtype=dtype)
        if shape:
            width = int(np.prod(shape))
            flat = pa.array(values.reshape(-1))
            columns[key] = pa.FixedSizeListArray.from_arrays(flat, width)
        else:
            columns[key] = pa.array(values)
    return pa.table(columns)


def write_shard(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write one shard atomically (see the module docstring)."""
    table = shard_table(arrays)
    with atomic_open(path) as handle, pa.ipc.new_file(handle, table.schema, options=_IPC) as out:
        out.write_table(table)


def read_shard(path: Path) -> dict[str, np.ndarray]:
    """A shard's arrays (``.arrow``, or a format-1 ``.npz``)."""
    if path.suffix == ".npz":
        with np.load(path) as arrays:
            return {key: arrays[key] for key in arrays.files}
    with pa.memory_map(str(path)) as source:
        table = pa.ipc.open_file(source).read_all()
    out = {}
    for key in table.column_names:
        column = table.column(key).combine_chunks()
        dtype, shape, _ = FIELDS.get(key, (None, (), ""))
        if pa.types.is_fixed_size_list(column.type):
            values = column.values.to_numpy(zero_copy_only=False)
            out[key] = values.reshape(len(column), *shape).copy()
        else:
            out[key] = column.to_numpy(zero_copy_only=False).copy()
    return out
