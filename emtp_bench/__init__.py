"""emtp_bench: a benchmark for embodied multi-agent task planning from ambiguous instructions."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from emtp_bench.errors import EmtpError

if TYPE_CHECKING:
    import pandas as pd

    from emtp_bench.scoring.score import ScoreReport
    from emtp_bench.sim.env import EmtpParallelEnv
    from emtp_bench.sim.episode import EpisodeSpec
    from emtp_bench.sim.world import World

__version__ = "0.1.0"

__all__ = ["EmtpError", "__version__", "load", "make_env", "score"]


def make_env(
    episode: EpisodeSpec | str | Any,
    communication: bool = True,
    action_space: str = "low",
    world: World | None = None,
    *,
    split: str | Path | None = None,
    render_mode: str | None = None,
    interface: str = "ids",
) -> EmtpParallelEnv:
    """A PettingZoo ParallelEnv for ``episode``: an ``EpisodeSpec``, an episode id with
    ``split=`` its split directory, or a row of ``load(..., "episodes")`` (see
    :mod:`emtp_bench.environment` and :mod:`emtp_bench.sim.env`); ``interface="learnable"``
    gives fixed spaces across scenes (:mod:`emtp_bench.learnable`)."""
    from emtp_bench.environment import make_env as _make_env

    return _make_env(
        episode,
        communication=communication,
        action_space=action_space,
        world=world,
        split=split,
        render_mode=render_mode,
        interface=interface,
    )


def load(directory: str | Path, split: str, table: str) -> pd.DataFrame:
    """A typed pandas DataFrame of ``table`` (tasks, episodes, demonstrations) of a split.

    ``directory`` is a built dataset (``out/<recipe>``) or a public release; ``split`` is
    train, valid_unseen or test_unseen, or another split directory of ``directory`` (a
    subsample written by ``benchmarks/subsample_split.py``). A release's withheld split has
    only ``episodes``, with the public columns (``schemas/public_episodes.schema.json``).
    ``frame.attrs["split_dir"]`` names the split directory read, so that
    ``make_env(frame.iloc[k])`` finds the episode's scene.
    """
    from emtp_bench.errors import UnknownNameError
    from emtp_bench.io.parquet import read_frame, table_exists
    from emtp_bench.pipeline.recipe import SPLIT_NAMES
    from emtp_bench.pipeline.validate import TABLE_TYPES
    from emtp_bench.records.release import PublicEpisodeRow
    from emtp_bench.scoring.answers import is_public_split

    split_dir = Path(directory) / split
    if split not in SPLIT_NAMES and not table_exists(split_dir / "episodes.parquet"):
        found = [d.name for d in Path(directory).glob("*") if table_exists(d / "episodes.parquet")]
        raise UnknownNameError("split", split, [*SPLIT_NAMES, *found])
    if table not in TABLE_TYPES:
        raise UnknownNameError("table", table, TABLE_TYPES)
    if table == "episodes" and is_public_split(split_dir):
        frame = read_frame(split_dir / "episodes.parquet", PublicEpisodeRow)
    else:
        frame = read_frame(split_dir / f"{table}.parquet", TABLE_TYPES[table])
    frame.attrs["split_dir"] = str(split_dir)
    return frame


def score(
    split: str | Path,
    submission: str | Path,
    out: str | Path | None = None,
    answers: str | Path | None = None,
) -> ScoreReport:
    """Replay ``submission`` on ``split`` and score it (see :mod:`emtp_bench.scoring.score`);
    a public split needs its release's private answer key ``answers``."""
    from emtp_bench.scoring.score import score as _score

    return _score(split, submission, out, answers=answers)
