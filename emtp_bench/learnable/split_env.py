"""Learnable environments of a built split: one episode by id, or a factory over a split.

``make_learnable_env(split_dir, episode_id, ...)`` is one episode (what
``emtp_bench.make_env(..., interface="learnable")`` returns); ``SplitParallelEnv(split_dir,
...)`` is one ParallelEnv whose ``reset()`` draws the next episode of the split (``order=
"sequential"``, wrapping around) or a uniformly drawn one (``"random"``, from
:func:`emtp_bench.rng.make_rng` of the last ``reset(seed=...)``); ``reset(options=
{"episode_id": id})`` picks one. Its spaces are the same for every episode.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from pettingzoo import ParallelEnv

from emtp_bench.errors import EmtpError, InputError, UnknownNameError
from emtp_bench.io.parquet import read_table, table_exists
from emtp_bench.learnable.env import LearnableParallelEnv
from emtp_bench.learnable.semantic_map import world_visibility
from emtp_bench.learnable.spaces import MAX_AGENTS, action_space_of, observation_space
from emtp_bench.learnable.vocab import Instruction
from emtp_bench.records.task import TaskRow
from emtp_bench.rng import make_rng
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.env import RENDER_MODES

ORDERS = ("sequential", "random")


@functools.lru_cache(maxsize=8)
def _instructions(tasks_path: Path, mtime: float) -> dict[str, Instruction]:
    table = read_table(tasks_path, TaskRow)
    return {row["task_id"]: Instruction.from_task_row(row) for row in table.to_pylist()}


def instructions_of(split_dir: Path | str) -> dict[str, Instruction]:
    """task id -> :class:`Instruction` of a full split (its ``tasks.parquet``)."""
    path = Path(split_dir) / "tasks.parquet"
    if not table_exists(path):
        raise InputError(
            Path(split_dir),
            None,
            "a full split with tasks.parquet (the learnable interface "
            "reads each instruction's action and object types from it)",
        )
    return _instructions(path, path.stat().st_mtime)


def make_learnable_env(
    split: Path | str | SplitData,
    episode_id: str,
    communication: bool = True,
    action_space: str = "low",
    render_mode: str | None = None,
    max_agents: int = MAX_AGENTS,
) -> LearnableParallelEnv:
    """The learnable environment of episode ``episode_id`` of a built split."""
    data = split if isinstance(split, SplitData) else SplitData(split)
    spec = data.spec(episode_id)
    info = data.episodes[episode_id]
    instruction = instructions_of(data.path).get(info.task_id)
    if instruction is None:
        raise InputError(data.path / "tasks.parquet", None, f"the task '{info.task_id}'")
    world = data.world_of(info)
    world_visibility(world, data.world(info.scene_id))  # compiled, before the env reads it
    return LearnableParallelEnv(
        spec,
        instruction,
        communication=communication,
        action_space=action_space,
        world=world,
        render_mode=render_mode,
        max_agents=max_agents,
    )


class SplitParallelEnv(ParallelEnv):
    """Episodes of one split behind one learnable ParallelEnv (see the module docstring).

    ``episode_ids`` restricts the episodes (in the given order), ``setting`` keeps only
    ``"easy"`` or ``"hard"`` ones. ``env.current`` is the episode's environment."""

    metadata = {"name": "emtp_bench_learnable_split_v0", "render_modes": list(RENDER_MODES)}

    def __init__(
        self,
        split_dir: Path | str,
        communication: bool = True,
        action_space: str = "low",
        order: str = "sequential",
        episode_ids: list[str] | None = None,
        setting: str | None = None,
        render_mode: str | None = None,
        max_agents: int = MAX_AGENTS,
    ):
        if order not in ORDERS:
            raise UnknownNameError("order", str(order), ORDERS)
        self.data = SplitData(split_dir)
        instructions_of(self.data.path)  # a full split, checked now
        ids = list(episode_ids) if episode_ids is not None else sorted(self.data.episodes)
        for episode_id in ids:
            if episode_id not in self.data.episodes:
                raise UnknownNameError(f"episode of {self.data.path}", episode_id, ids)
        if setting is not None:
            ids = [e for e in ids if self.data.episodes[e].setting == setting]
        if not ids:
            raise EmtpError(f"no episodes of {self.data.path} to draw (setting={setting!r})")
        self.episode_ids = ids
        self.communication = communication
        self.kind = action_space
        self.order = order
        self.render_mode = render_mode
        self.max_agents = max_agents
        most = max(self.data.episodes[e].n_agents for e in ids)
        self.possible_agents = [f"agent_{i}" for i in range(most)]
        self.agents: list[str] = []
        self._obs_space = observation_space(action_space, communication, max_agents)
        self._act_space = action_space_of(action_space, communication)
        self._next = 0
        self._rng = make_rng(0, "learnable", "episodes")
        self.current: LearnableParallelEnv | None = None

    def observation_space(self, agent: str):
        return self._obs_space

    def action_space(self, agent: str):
        return self._act_space

    def _draw(self, seed: int | None, options: dict | None) -> str:
        if options and "episode_id" in options:
            episode_id = str(options["episode_id"])
            if episode_id not in self.data.episodes:
                raise UnknownNameError(f"episode of {self.data.path}", episode_id, self.episode_ids)
            return episode_id
        if self.order == "sequential":
            episode_id = self.episode_ids[self._next % len(self.episode_ids)]
            self._next += 1
            return episode_id
        if seed is not None:
            self._rng = make_rng(int(seed), "learnable", "episodes")
        return self.episode_ids[int(self._rng.integers(len(self.episode_ids)))]

    def reset(self, seed: int | None = None, options: dict | None = None):
        episode_id = self._draw(seed, options)
        self.current = make_learnable_env(
            self.data,
            episode_id,
            communication=self.communication,
            action_space=self.kind,
            render_mode=self.render_mode,
            max_agents=self.max_agents,
        )
        self.current._obs_space = self._obs_space  # one space object for every episode
        self.current._act_space = self._act_space
        observations, infos = self.current.reset(seed=seed)
        self.agents = list(self.current.agents)
        for name in infos:
            infos[name] = {**infos[name], "episode_id": episode_id}
        return observations, infos

    def step(self, actions: dict[str, Any]):
        if self.current is None:
            raise EmtpError("step() before reset()")
        out = self.current.step(actions)
        self.agents = list(self.current.agents)
        return out

    def state(self):
        return self.current.state()

    def render(self):
        return None if self.current is None else self.current.render()

    def close(self):
        return None
