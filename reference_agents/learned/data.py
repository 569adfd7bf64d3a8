"""Reading exported samples: ``iterate_batches(data_dir, ...)`` for a training loop.

::

    from reference_agents.learned.data import SampleSet

    samples = SampleSet("out/learn/train")            # reads manifest.json, checks sha256s
    for batch in samples.batches(256, seed=0, setting="easy"):
        batch["map"]          # uint8 (B, 126, 33, 33), unpacked
        batch["action_mask"]  # uint8 (B, 935), unpacked
        batch["subgoal"], batch["distance"], ...   # the fields of samples.FIELDS

Shards are read one at a time (memory is one shard plus one batch). With ``seed`` the
shard order and the order within each shard are shuffled by ``make_rng(seed, ...)``;
without, samples come in export order. ``select`` keeps the samples a predicate on the
shard's arrays marks (e.g. Easy only).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from emtp_bench import EmtpError
from emtp_bench.io.manifest import sha256_file
from emtp_bench.rng import make_rng
from reference_agents.learned.export import FORMATS, MANIFEST
from reference_agents.learned.samples import FIELDS, SETTINGS, read_shard, unpack_map, unpack_mask


class SampleSet:
    """An export directory (its manifest and shards)."""

    def __init__(self, directory: Path | str, verify: bool = True):
        self.path = Path(directory)
        manifest = self.path / MANIFEST
        if not manifest.is_file():
            raise EmtpError(f"{self.path}: no {MANIFEST}; make one with 'emtp-agents learn export'")
        try:
            self.manifest = json.loads(manifest.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise EmtpError(f"{manifest}: not JSON ({exc.msg}, line {exc.lineno})") from None
        if self.manifest.get("format") not in FORMATS:
            raise EmtpError(
                f"{manifest}: format {self.manifest.get('format')!r}, expected one of "
                f"{', '.join(FORMATS)}"
            )
        if set(self.manifest["fields"]) != set(FIELDS):
            raise EmtpError(f"{manifest}: fields differ from this version's samples")
        if verify:
            for shard in self.manifest["shards"]:
                path = self.path / shard["file"]
                if not path.is_file() or sha256_file(path) != shard["sha256"]:
                    raise EmtpError(f"{path}: missing or its sha256 differs from {manifest}")

    def __len__(self) -> int:
        return int(self.manifest["samples"])

    @property
    def sha256(self) -> str:
        return sha256_file(self.path / MANIFEST)

    def shards(self, order: list[int] | None = None) -> Iterator[dict[str, np.ndarray]]:
        names = [s["file"] for s in self.manifest["shards"]]
        for k in order if order is not None else range(len(names)):
            yield read_shard(self.path / names[k])

    def arrays(self, select: Callable | None = None) -> dict[str, np.ndarray]:
        """Every (selected) sample in one dict of packed arrays (small sets only)."""
        parts = [_select(s, select) for s in self.shards()]
        return {k: np.concatenate([p[k] for p in parts]) for k in FIELDS}

    def batches(
        self,
        batch_size: int,
        seed: int | None = None,
        setting: str | None = None,
        select: Callable | None = None,
    ) -> Iterator[dict[str, np.ndarray]]:
        """Batches of at most ``batch_size`` unpacked samples (see the module docstring)."""
        if setting is not None and setting not in SETTINGS:
            raise EmtpError(f"setting must be one of {SETTINGS}, got {setting!r}")
        wanted = SETTINGS.index(setting) if setting is not None else None

        def keep(arrays):
            mask = np.ones(len(arrays["episode"]), dtype=bool)
            if wanted is not None:
                mask &= arrays["setting"] == wanted
            if select is not None:
                mask &= select(arrays)
            return mask

        rng = make_rng(seed, "learn", "batches") if seed is not None else None
        order = list(range(len(self.manifest["shards"])))
        if rng is not None:
            order = [int(k) for k in rng.permutation(len(order))]
        for shard in self.shards(order):
            shard = _select(shard, keep)
            n = len(shard["episode"])
            index = rng.permutation(n) if rng is not None else np.arange(n)
            for lo in range(0, n, batch_size):
                yield unpack({k: v[index[lo : lo + batch_size]] for k, v in shard.items()})


def _select(arrays: dict[str, np.ndarray], select: Callable | None) -> dict[str, np.ndarray]:
    if select is None:
        return arrays
    mask = select(arrays)
    return {k: v[mask] for k, v in arrays.items()}


def unpack(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Packed arrays -> the same with ``map`` and ``action_mask`` unpacked."""
    out = {k: v for k, v in arrays.items() if k not in ("map_bits", "mask_bits")}
    out["map"] = unpack_map(arrays["map_bits"])
    out["action_mask"] = unpack_mask(arrays["mask_bits"])
    return out
