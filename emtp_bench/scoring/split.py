"""Load a built split for scoring: episodes, their scenes and the interaction rules.

A split directory ``DIR/<recipe>/<split>/`` holds ``episodes.parquet``; its parent holds
``scenes.parquet``, ``rules.json`` and ``manifest.json``. Each table is a Parquet file or a
partitioned dataset (a directory of parts, :mod:`emtp_bench.io.stream`). A public split of a release
(docs/release.md) holds no goals: with its private answer key (``answers``) it scores as
the full split does; without, its episodes run in the environment but cannot be scored
(``goal`` is None).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

from emtp_bench.errors import InputError, UnknownNameError
from emtp_bench.io.manifest import MANIFEST_NAME, sha256_file
from emtp_bench.io.parquet import read_table, table_exists
from emtp_bench.records.episode import EpisodeRow
from emtp_bench.records.release import PublicEpisodeRow
from emtp_bench.scenes.scatter import Move, scattered_moves
from emtp_bench.scenes.store import read_scenes
from emtp_bench.scoring.answers import AnswerKey, is_public_split
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.goals import Goal
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.world import World


@dataclass(frozen=True)
class EpisodeInfo:
    episode_id: str
    task_id: str | None  # None on a public split without its answer key
    scene_id: str
    setting: str
    task_type: str
    mask_level: int | None
    removed_objects: frozenset[str]
    n_agents: int
    starts: tuple[tuple[int, int, int], ...]
    goal: Goal | None
    lenient_goal: Goal | None
    max_steps: int
    expert_steps: int | None
    source_episode_id: str | None = None  # the full build's id (public split with its key)
    public_max_steps: int | None = None  # a public split's step limit (hides L, see below)
    scattered: tuple[Move, ...] = ()  # Type IV: moves applied before step 0

    @property
    def submission_max_steps(self) -> int:
        """Most joint steps a submission line may hold: a public split's limit (the largest
        of its split, so that it does not reveal L), else ``max_steps``; the replay stops at
        ``max_steps`` either way."""
        return self.public_max_steps if self.public_max_steps is not None else self.max_steps


def _locate(split_dir: Path, name: str) -> Path:
    for candidate in (split_dir / name, split_dir.resolve().parent / name):
        if candidate.exists():
            return candidate
    raise InputError(split_dir, None, f"a built split with {name} beside it or in its parent")


class SplitData:
    """Episodes of one split, with lazily compiled worlds per scene."""

    def __init__(self, split_dir: Path | str, answers: Path | str | None = None):
        self.path = Path(split_dir)
        if not table_exists(self.path / "episodes.parquet"):
            raise InputError(self.path, None, "a split directory holding episodes.parquet")
        self.episodes_path = self.path / "episodes.parquet"
        self.scenes_path = _locate(self.path, "scenes.parquet")
        self.rules = Rules.read(_locate(self.path, "rules.json"))
        self.public = is_public_split(self.path)
        self.answers: AnswerKey | None = None
        if answers is not None:
            if not self.public:
                raise InputError(
                    answers,
                    None,
                    f"--answers only with a public split ({self.path} is a full split)",
                )
            self.answers = AnswerKey(answers)
            self.answers.check_release(self.path)
        self.episodes: dict[str, EpisodeInfo] = {}
        if self.public:
            self._read_public()
        else:
            self._read_full()
        self._scene_ids = sorted({e.scene_id for e in self.episodes.values()})

    def _read_full(self) -> None:
        table = read_table(self.episodes_path, EpisodeRow)
        for row in table.to_pylist():
            where = f"{self.episodes_path} episode {row['episode_id']}"
            self.episodes[row["episode_id"]] = EpisodeInfo(
                episode_id=row["episode_id"],
                task_id=row["task_id"],
                scene_id=row["scene_id"],
                setting=row["setting"],
                task_type=row["task_type"],
                mask_level=int(row["mask_level"]),
                removed_objects=frozenset(row["removed_objects"]),
                scattered=scattered_moves(row.get("scattered", ())),
                n_agents=int(row["n_agents"]),
                starts=tuple((p["i"], p["j"], p["heading"]) for p in row["starts"]),
                goal=Goal.from_dict(row["goal"], where),
                lenient_goal=Goal.from_dict(row["lenient_goal"], where),
                max_steps=int(row["max_steps"]),
                expert_steps=int(row["expert_steps"]),
            )

    def _read_public(self) -> None:
        """Public episodes; with the key, each takes its goals, L, task and mask from it
        (its scene already lacks the removed instances)."""
        table = read_table(self.episodes_path, PublicEpisodeRow)
        for row in table.to_pylist():
            key = self.answers.row(row["episode_id"], self.path) if self.answers else None
            where = f"{self.answers.path if self.answers else ''} episode {row['episode_id']}"
            self.episodes[row["episode_id"]] = EpisodeInfo(
                episode_id=row["episode_id"],
                task_id=key["task_id"] if key else None,
                scene_id=row["scene_id"],
                setting=row["setting"],
                task_type=row["task_type"],
                mask_level=int(key["mask_level"]) if key else None,
                removed_objects=frozenset(),
                n_agents=int(row["n_agents"]),
                starts=tuple((p["i"], p["j"], p["heading"]) for p in row["starts"]),
                goal=Goal.from_dict(key["goal"], where) if key else None,
                lenient_goal=Goal.from_dict(key["lenient_goal"], where) if key else None,
                max_steps=int(key["max_steps"]) if key else int(row["max_steps"]),
                expert_steps=int(key["expert_steps"]) if key else None,
                source_episode_id=key["source_episode_id"] if key else None,
                public_max_steps=int(row["max_steps"]),
            )

    @property
    def scorable(self) -> bool:
        """Whether every episode has its goals (a full split, or a public one with its key)."""
        return not self.public or self.answers is not None

    def scoring_order(self) -> list[str]:
        """Episode ids in the order the scorer replays them: the full build's id order, so
        a public split scored with its key sums its figures in the same order."""
        return sorted(self.episodes, key=lambda e: self.episodes[e].source_episode_id or e)

    @functools.cached_property
    def _scenes(self) -> dict:
        return {s.scene_id: s for s in read_scenes(self.scenes_path, self._scene_ids)}

    @functools.lru_cache(maxsize=256)  # noqa: B019 - one SplitData per scoring run
    def world(
        self,
        scene_id: str,
        removed: frozenset[str] = frozenset(),
        scattered: tuple[Move, ...] = (),
    ) -> World:
        """The compiled world of a scene with the ``scattered`` moves applied and without
        the ``removed`` instances."""
        if scene_id not in self._scenes:
            raise UnknownNameError(f"scene in {self.scenes_path}", scene_id, self._scenes)
        return World(self._scenes[scene_id], self.rules, removed, scattered)

    def world_of(self, info: EpisodeInfo) -> World:
        return self.world(info.scene_id, info.removed_objects, info.scattered)

    def spec(self, episode_id: str) -> EpisodeSpec:
        info = self.episodes.get(episode_id)
        if info is None:
            raise UnknownNameError(f"episode of {self.path}", episode_id, self.episodes)
        return EpisodeSpec(
            episode_id,
            self.world_of(info).scene,
            self.rules,
            info.starts,
            info.goal,
            info.lenient_goal,
            info.max_steps,
        )

    def manifest_sha256(self) -> str | None:
        return split_manifest_sha256(self.path)


def split_manifest_sha256(split_dir: Path) -> str | None:
    """sha256 of the manifest of the dataset holding split directory ``split_dir``."""
    path = Path(split_dir).resolve().parent / MANIFEST_NAME
    return sha256_file(path) if path.is_file() else None
