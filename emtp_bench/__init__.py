"""emtp_bench: a benchmark for embodied multi-agent task planning from ambiguous instructions."""

from emtp_bench.errors import EmtpError

__version__ = "0.1.0"

__all__ = ["EmtpError", "__version__"]


def make_env(
    episode,
    communication: bool = True,
    action_space: str = "low",
    world=None,
    *,
    split=None,
    render_mode=None,
):
    """A PettingZoo ParallelEnv for ``episode``: an ``EpisodeSpec``, an episode id with
    ``split=`` its split directory, or a row of ``load(..., "episodes")`` (see
    :mod:`emtp_bench.environment` and :mod:`emtp_bench.sim.env`)."""
    from emtp_bench.environment import make_env as _make_env

    return _make_env(
        episode,
        communication=communication,
        action_space=action_space,
        world=world,
        split=split,
        render_mode=render_mode,
    )


def load(directory, split: str, table: str):
    """A typed pandas DataFrame of ``table`` (tasks, episodes, demonstrations) of a split.

    ``directory`` is a built dataset (``out/<recipe>``); ``split`` is train, valid_unseen
    or test_unseen. ``frame.attrs["split_dir"]`` names the split directory read, so that
    ``make_env(frame.iloc[k])`` finds the episode's scene.
    """
    from pathlib import Path

    from emtp_bench.errors import UnknownNameError
    from emtp_bench.io.parquet import read_frame
    from emtp_bench.pipeline.recipe import SPLIT_NAMES
    from emtp_bench.pipeline.validate import TABLE_TYPES

    if split not in SPLIT_NAMES:
        raise UnknownNameError("split", split, SPLIT_NAMES)
    if table not in TABLE_TYPES:
        raise UnknownNameError("table", table, TABLE_TYPES)
    frame = read_frame(Path(directory) / split / f"{table}.parquet", TABLE_TYPES[table])
    frame.attrs["split_dir"] = str(Path(directory) / split)
    return frame
