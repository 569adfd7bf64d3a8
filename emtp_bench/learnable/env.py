"""``LearnableParallelEnv``: one episode behind the fixed spaces of :mod:`.spaces`.

It runs the episode in :class:`~emtp_bench.sim.env.EmtpParallelEnv` (``"low"``) or
:class:`~emtp_bench.sim.subgoal.SubgoalParallelEnv` (``"subgoal"``) and translates:

* a typed interaction (kind, object type) goes to the instance of that type the
  interaction succeeds on now (the lowest index), else to the first instance of that type
  in reach (the step fails with the simulator's result), else to the first of that type in
  the scene (``out_of_reach``); with no instance of the type in the scene the agent waits
  and its result is ``out_of_reach``;
* the ``action_mask`` is 1 for every navigation or sub-goal move and for a typed
  interaction exactly when it would succeed now;
* messages are float vectors (:data:`~.spaces.MESSAGE_SIZE`, clipped to [-1, 1]); teammate
  ``m`` (the m-th other agent by index) fills row ``m`` of ``observation["messages"]`` and
  ``observation["teammates"][m] = 1``.

Termination, truncation, rewards, infos, ``state()`` and ``render()`` are the wrapped
environment's (``env.base``); the wrapped environment builds no observations of its own
(its ``reset`` and ``step`` give ``None`` for each agent's).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from emtp_bench.errors import EmtpError, UnknownNameError
from emtp_bench.learnable.semantic_map import AgentMaps
from emtp_bench.learnable.spaces import (
    MAX_AGENTS,
    MESSAGE_SIZE,
    N_KINDS,
    N_NAV,
    action_space_of,
    first_interaction,
    n_moves,
    observation_space,
)
from emtp_bench.learnable.vocab import N_TYPES, TYPE_IDS, Instruction
from emtp_bench.sim.actions import WAIT
from emtp_bench.sim.env import RENDER_MODES, EmtpParallelEnv, split_move
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.subgoal import SubgoalParallelEnv
from emtp_bench.sim.transition import RESULT_CODES
from emtp_bench.sim.world import World

ACTION_SPACES = ("low", "subgoal")
ABSENT = "out_of_reach"  # result of an interaction on a type the scene lacks
STAY = SubgoalParallelEnv.move_index(0, 0, 0)


class LearnableParallelEnv(ParallelEnv):
    """The learnable interface over one episode (see the module docstring)."""

    metadata = {"name": "emtp_bench_learnable_v0", "render_modes": list(RENDER_MODES)}

    def __init__(
        self,
        episode: EpisodeSpec,
        instruction: Instruction,
        communication: bool = True,
        action_space: str = "low",
        world: World | None = None,
        render_mode: str | None = None,
        max_agents: int = MAX_AGENTS,
    ):
        if action_space not in ACTION_SPACES:
            raise UnknownNameError("action_space", str(action_space), ACTION_SPACES)
        if episode.n_agents > max_agents:
            raise EmtpError(
                f"episode {episode.episode_id} has {episode.n_agents} agents; the learnable "
                f"interface was made for at most max_agents={max_agents}"
            )
        cls = _SubgoalBase if action_space == "subgoal" else _LowBase
        self.base: EmtpParallelEnv = cls(
            episode, communication=False, world=world, render_mode=render_mode
        )
        self.episode = episode
        self.instruction = instruction
        self._instruction_vector = instruction.vector()
        self.communication = communication
        self.kind = action_space
        self.max_agents = max_agents
        self.render_mode = render_mode
        self.possible_agents = list(self.base.possible_agents)
        self.agents: list[str] = []
        self.n_actions = n_moves(action_space)
        self._first = first_interaction(action_space)
        self._obs_space = observation_space(action_space, communication, max_agents)
        self._act_space = action_space_of(action_space, communication)
        world = self.base.world
        self.world = world
        self._type_channel = np.array([TYPE_IDS[t] - 1 for t in world.types], dtype=np.int64)
        self.maps: AgentMaps | None = None
        if isinstance(self.base, SubgoalParallelEnv):
            self.base.low_step_hook = self._merge_view

    @property
    def state_space(self):
        return self.base.state_space

    @property
    def world_state(self):
        return self.base.world_state

    @property
    def success_step(self) -> int | None:
        return self.base.success_step

    def observation_space(self, agent: str):
        return self._obs_space

    def action_space(self, agent: str):
        return self._act_space

    # translation ----------------------------------------------------------------------------
    def typed_mask(self, n: int) -> np.ndarray:
        """int8 ``(n_actions,)``: the learnable action mask of agent ``n``."""
        return typed_mask(self.base, self._type_channel, self.kind, n)

    def resolve(self, n: int, move: int) -> tuple[int, bool]:
        """(wrapped move index, whether the typed target type is absent from the scene)."""
        return resolve(self.base, self.kind, n, move)

    def _split(self, agent: str, action: Any) -> tuple[int, np.ndarray | None]:
        move, message = split_move(agent, action, "vector")
        if message is not None:
            message = np.asarray(message, dtype=np.float32)
            if message.shape != (MESSAGE_SIZE,) or not np.all(np.isfinite(message)):
                raise EmtpError(
                    f"{agent}: 'message' must be {MESSAGE_SIZE} finite floats, got shape "
                    f"{message.shape}"
                )
            message = np.clip(message, -1.0, 1.0)
        return move, message

    # observations ---------------------------------------------------------------------------
    def _merge_view(self, state) -> None:
        if self.maps is not None:
            self.maps.update(state)

    def _observe(self, n: int, results: list[str | None]) -> dict[str, Any]:
        state = self.base.world_state
        a = state.agents[n]
        result = results[n]
        obs: dict[str, Any] = {
            "map": self.maps.window(state, n),
            "instruction": self._instruction_vector.copy(),
            "held": 0 if a.held < 0 else int(self._type_channel[a.held]) + 1,
            "last_result": 0 if result is None else RESULT_CODES.index(result) + 1,
            "action_mask": self.typed_mask(n),
        }
        if self.communication:
            slots = np.zeros((self.max_agents - 1, MESSAGE_SIZE), dtype=np.float32)
            present = np.zeros(self.max_agents - 1, dtype=np.int8)
            others = [m for m in range(len(self.possible_agents)) if m != n]
            for slot, m in enumerate(others):
                present[slot] = 1
                if m in self._inbox:
                    slots[slot] = self._inbox[m]
            obs["messages"] = slots
            obs["teammates"] = present
        return obs

    # PettingZoo API -------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        self.base.reset(seed=seed, options=options)
        self.maps = AgentMaps(self.world, len(self.possible_agents))
        self.maps.update(self.base.world_state)
        self._inbox: dict[int, np.ndarray] = {}
        self.agents = list(self.base.agents)
        results: list[str | None] = [None] * len(self.possible_agents)
        observations = {name: self._observe(i, results) for i, name in enumerate(self.agents)}
        return observations, {name: {} for name in self.agents}

    def step(self, actions: Mapping[str, Any]):
        moves: dict[str, int] = {}
        outbox: dict[int, np.ndarray] = {}
        absent: set[int] = set()
        for n, name in enumerate(self.possible_agents):
            if name not in self.agents:
                continue
            if name not in actions:
                raise EmtpError(f"no action for active agent {name}")
            move, message = self._split(name, actions[name])
            moves[name], missing = self.resolve(n, move)
            if missing:
                absent.add(n)
            if message is not None and self.communication:
                outbox[n] = message
        _, rewards, terminations, truncations, infos = self.base.step(moves)
        if not isinstance(self.base, SubgoalParallelEnv):
            self.maps.update(self.base.world_state)
        results = list(self.base._results)
        for n in absent:
            results[n] = ABSENT
            name = self.possible_agents[n]
            if name in infos:
                infos[name] = {**infos[name], "result": ABSENT}
        self._inbox = outbox
        index = {name: i for i, name in enumerate(self.possible_agents)}
        observations = {name: self._observe(index[name], results) for name in rewards}
        self.agents = list(self.base.agents)
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        return self.base.state()

    def render(self):
        return self.base.render()

    def close(self):
        return None

    @property
    def low_level_actions(self) -> list[list[str | None]]:
        """Sub-goal level only: the joint low-level actions executed so far."""
        return getattr(self.base, "low_level_actions", [])


class _Unobserved:
    """A wrapped environment without observations: the learnable one builds its own."""

    def _observe(self, agent: int) -> None:
        return None


class _LowBase(_Unobserved, EmtpParallelEnv):
    pass


class _SubgoalBase(_Unobserved, SubgoalParallelEnv):
    pass


_TYPES_BY_CHANNEL: tuple[str, ...] = tuple(sorted(TYPE_IDS, key=TYPE_IDS.__getitem__))


def typed_mask(base: EmtpParallelEnv, type_channel: np.ndarray, kind: str, n: int) -> np.ndarray:
    """int8 ``(n_moves(kind),)``: the learnable action mask of agent ``n`` of ``base``
    (``type_channel[k]``: object ``k``'s type id - 1)."""
    first = first_interaction(kind)
    mask = np.zeros(n_moves(kind), dtype=np.int8)
    mask[:first] = 1
    low = EmtpParallelEnv._mask(base, n)  # the low-level mask, 5 + kind * n_objects + k
    m = base.n_objects
    for interaction in range(N_KINDS):
        ks = np.flatnonzero(low[N_NAV + interaction * m : N_NAV + (interaction + 1) * m])
        mask[first + interaction * N_TYPES + type_channel[ks]] = 1
    return mask


def resolve(base: EmtpParallelEnv, kind: str, n: int, move: int) -> tuple[int, bool]:
    """(``base`` move index, whether the typed target type is absent from the scene) of
    agent ``n``'s learnable move (see the module docstring)."""
    n_actions, first = n_moves(kind), first_interaction(kind)
    if not 0 <= move < n_actions:
        raise EmtpError(f"action index {move} outside 0..{n_actions - 1}")
    if move < first:
        return move, False
    interaction, channel = divmod(move - first, N_TYPES)
    candidates = base.world.indices_of_type.get(_TYPES_BY_CHANNEL[channel], ())
    if not candidates:
        return (WAIT if kind == "low" else STAY), True
    m = base.n_objects
    low = EmtpParallelEnv._mask(base, n)
    chosen = next((k for k in candidates if low[N_NAV + interaction * m + k]), None)
    if chosen is None:
        reach = set(base._in_reach(base.world_state.agents[n].pose))
        chosen = next((k for k in candidates if k in reach), candidates[0])
    base_first = N_NAV if kind == "low" else first_interaction("subgoal")
    return base_first + interaction * m + chosen, False
