"""What a policy is given for an episode, read from a built split."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from emtp_bench.errors import EmtpError, UnknownNameError
from emtp_bench.io.parquet import read_table
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.world import World


def episode_seed(episode_id: str) -> int:
    """The per-episode seed of every random choice a policy makes: the first 8 bytes
    (little-endian) of the SHA-256 of the episode id."""
    return int.from_bytes(hashlib.sha256(episode_id.encode()).digest()[:8], "little")


@dataclass(frozen=True)
class EpisodeContext:
    """What a policy is given for an episode. ``spec.goal`` is for oracle agents only (it is
    None on a public split, whose answers are withheld: docs/release.md); the others read
    the instruction, the static world (floor plan, and instance tables only for instances
    they have seen) and their observations."""

    episode_id: str
    spec: EpisodeSpec
    world: World
    instruction: str
    kb: KnowledgeBase
    seed: int

    @property
    def n_agents(self) -> int:
        return self.spec.n_agents


def _instructions(split_dir: Path) -> dict[str, str]:
    path = split_dir / "episodes.parquet"
    try:
        table = read_table(path, columns=["episode_id", "instruction"])
    except EmtpError as exc:
        raise EmtpError(f"{path}: cannot read the episodes' instructions ({exc})") from None
    ids, texts = (table.column(name).to_pylist() for name in ("episode_id", "instruction"))
    return dict(zip(ids, texts, strict=True))


class SplitEpisodes:
    """A split's episodes as :class:`EpisodeContext` objects (worlds cached per scene).

    The knowledge base is the build's (``<build>/kb``), else the bundled one. On a public
    split ``answers`` (the release's private key) gives oracle agents their goals."""

    def __init__(self, split_dir: Path | str, answers: Path | str | None = None):
        self.path = Path(split_dir)
        self.split = SplitData(self.path, answers)
        self.instructions = _instructions(self.path)
        kb_dir = self.path.parent / "kb"
        self.kb = KnowledgeBase.load(kb_dir) if kb_dir.is_dir() else KnowledgeBase.bundled()

    @property
    def episode_ids(self) -> list[str]:
        return sorted(self.split.episodes)

    def context(self, episode_id: str) -> EpisodeContext:
        info = self.split.episodes.get(episode_id)
        if info is None:
            raise UnknownNameError(f"episode of {self.path}", episode_id, self.split.episodes)
        return EpisodeContext(
            episode_id=episode_id,
            spec=self.split.spec(episode_id),
            world=self.split.world_of(info),
            instruction=self.instructions[episode_id],
            kb=self.kb,
            seed=episode_seed(episode_id),
        )
