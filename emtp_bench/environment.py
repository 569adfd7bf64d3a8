"""``make_env``: the environment of one episode, however the episode is given.

An episode may be given as

* an :class:`~emtp_bench.sim.episode.EpisodeSpec` (what the simulator runs);
* an episode id with ``split=`` a split directory of a built dataset
  (``out/<recipe>/<split>``);
* a row of ``emtp_bench.load(directory, split, "episodes")`` (a pandas Series, or a dict
  of its columns): the row names its episode and remembers the split directory it was
  loaded from (``split=`` names it otherwise). The environment is built from the stored
  episode of that id; a row whose fields differ from the stored ones is an error.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from emtp_bench.errors import EmtpError
from emtp_bench.sim.env import EmtpParallelEnv
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.subgoal import SubgoalParallelEnv
from emtp_bench.sim.world import World

ACTION_SPACES = ("low", "subgoal")
INTERFACES = ("ids", "learnable")
SPLIT_DIR_ATTR = "split_dir"  # key of DataFrame.attrs naming where emtp_bench.load read it
CHECKED_FIELDS = ("scene_id", "n_agents", "max_steps", "mask_level", "setting", "task_type")


def make_env(
    episode: EpisodeSpec | str | Any,
    communication: bool = True,
    action_space: str = "low",
    world: World | None = None,
    *,
    split: Path | str | None = None,
    render_mode: str | None = None,
    interface: str = "ids",
) -> EmtpParallelEnv:
    """The PettingZoo ParallelEnv of one episode (see the module docstring).

    ``action_space`` is ``"low"`` or ``"subgoal"``; ``world`` may pass an already compiled
    :class:`World` of the episode's scene (for example ``SplitData.world_of``) so that
    episodes of one scene share its tables; ``render_mode`` is None, ``"rgb_array"`` or
    ``"ansi"``. ``interface="learnable"`` gives the fixed spaces of
    :mod:`emtp_bench.learnable` instead of the scene's instance ids (an episode of a full
    split: an id with ``split=``, or a loaded row).
    """
    if action_space not in ACTION_SPACES:
        raise EmtpError(f"action_space must be 'low' or 'subgoal', got '{action_space}'")
    if interface not in INTERFACES:
        raise EmtpError(f"interface must be 'ids' or 'learnable', got '{interface}'")
    if interface == "learnable":
        return _learnable(episode, split, communication, action_space, render_mode)
    spec, world = resolve_episode(episode, split, world)
    cls = SubgoalParallelEnv if action_space == "subgoal" else EmtpParallelEnv
    return cls(spec, communication=communication, world=world, render_mode=render_mode)


def _learnable(episode: Any, split, communication: bool, action_space: str, render_mode):
    from emtp_bench.learnable import make_learnable_env

    if isinstance(episode, EpisodeSpec):
        raise EmtpError(
            "make_env(interface='learnable') needs an episode of a split (an id with split=, "
            "or a loaded row): it reads the instruction's types from the split's tasks"
        )
    if isinstance(episode, str):
        if split is None:
            raise EmtpError(
                f"make_env: episode id '{episode}' needs split= the split directory holding it"
            )
        episode_id, source = episode, split
    else:
        row = _as_row(episode)
        if row is None:
            raise EmtpError(
                "make_env: an episode is an episode id with split=DIR or a row of "
                f"emtp_bench.load(..., 'episodes'), got {type(episode).__name__}"
            )
        source = split if split is not None else _row_split_dir(episode)
        if source is None:
            raise EmtpError(
                f"make_env: the row of episode '{row['episode_id']}' does not say which split "
                "it came from; pass split= the split directory"
            )
        episode_id = str(row["episode_id"])
        _from_split(source, episode_id, row, None)  # the row must match the stored episode
    return make_learnable_env(
        source,
        episode_id,
        communication=communication,
        action_space=action_space,
        render_mode=render_mode,
    )


def resolve_episode(
    episode: Any, split: Path | str | None, world: World | None = None
) -> tuple[EpisodeSpec, World | None]:
    """(spec, world) of an episode given as a spec, an id with a split, or a loaded row."""
    if isinstance(episode, EpisodeSpec):
        if split is not None:
            raise EmtpError("make_env: split= is for an episode id or row, not an EpisodeSpec")
        return episode, world
    if isinstance(episode, str):
        if split is None:
            raise EmtpError(
                f"make_env: episode id '{episode}' needs split= the split directory holding it"
            )
        return _from_split(split, episode, None, world)
    row = _as_row(episode)
    if row is not None:
        source = split if split is not None else _row_split_dir(episode)
        if source is None:
            raise EmtpError(
                f"make_env: the row of episode '{row['episode_id']}' does not say which split "
                "it came from; pass split= the split directory"
            )
        return _from_split(source, str(row["episode_id"]), row, world)
    raise EmtpError(
        "make_env: an episode is an EpisodeSpec, an episode id with split=DIR, or a row of "
        f"emtp_bench.load(..., 'episodes'), got {type(episode).__name__}"
    )


def _as_row(episode: Any) -> Mapping[str, Any] | None:
    """The fields of a pandas row or a mapping that names an episode, else None."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        pd = None
    if pd is not None and isinstance(episode, pd.DataFrame):
        raise EmtpError(
            f"make_env: got a table of {len(episode)} episodes; pass one row, e.g. frame.iloc[0]"
        )
    if pd is not None and isinstance(episode, pd.Series):
        episode = episode.to_dict()
    if isinstance(episode, Mapping) and "episode_id" in episode:
        return episode
    return None


def _row_split_dir(episode: Any) -> str | None:
    attrs = getattr(episode, "attrs", None)
    return None if not attrs else attrs.get(SPLIT_DIR_ATTR)


def _from_split(
    split: Path | str, episode_id: str, row: Mapping[str, Any] | None, world: World | None
) -> tuple[EpisodeSpec, World]:
    from emtp_bench.scoring.split import SplitData

    data = SplitData(split)
    spec = data.spec(episode_id)
    info = data.episodes[episode_id]
    if row is not None:
        for name in CHECKED_FIELDS:
            if name in row and row[name] != getattr(info, name):
                raise EmtpError(
                    f"make_env: the row's {name} {row[name]!r} differs from episode "
                    f"'{episode_id}' of {data.path} ({getattr(info, name)!r}); the "
                    "environment is built from the stored episode"
                )
    return spec, world if world is not None else data.world_of(info)
