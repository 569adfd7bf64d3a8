"""A PettingZoo ParallelEnv over the simulator.

``make_env(episode, communication=True, action_space="low")``:

* agents ``agent_0 .. agent_{N-1}``; an agent that sends ``Stop`` terminates, all agents
  terminate when the goal holds (reward 1.0 each at that step), and all are truncated at
  ``max_steps``;
* action space ``Discrete(5 + 5 * n_objects)``: 0-4 MoveAhead, RotateLeft, RotateRight, Wait,
  Stop; then PickupObject, PutObject, HeatObject, CoolObject, CleanObject for each object
  in scene order (``5 + kind * n_objects + k``). With communication an agent sends a message
  by passing ``messages={"agent_0": "<json>"}`` to :meth:`step` beside the actions; each
  message (at most 256 printable characters) reaches the other agents at the next step
  (``observation["messages"]``, a JSON object of sender -> message). Without communication
  messages are dropped;
* the world state is ``env.world_state`` (``env.state()`` is PettingZoo's global-state
  method, which this environment does not provide);
* observation dict: ``pose`` (i, j, heading), ``held`` (0 nothing, k + 1 object k),
  ``last_result`` (index into :data:`~emtp_bench.sim.transition.RESULT_CODES`),
  ``visible`` (MultiBinary over objects), ``action_mask`` (1 where the action can succeed
  now; navigation is always allowed), and ``messages``.
"""

from __future__ import annotations

import json
import string
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from emtp_bench.errors import EmtpError
from emtp_bench.sim.actions import CLEAN, PICKUP, PROCESSING, PUT, Action
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.observe import visible_mask
from emtp_bench.sim.transition import RESULT_CODES, transition
from emtp_bench.sim.world import World, moved_anchors

N_NAV = 5
N_INTERACT = CLEAN - PICKUP + 1
MESSAGE_LENGTH = 256
MESSAGE_CHARSET = frozenset(string.printable)
POSE_BOUND = 1 << 20
JSON_ESCAPE_FACTOR = 6  # json.dumps writes a control character as \\u00XX


def make_env(
    episode: EpisodeSpec,
    communication: bool = True,
    action_space: str = "low",
    world: World | None = None,
) -> EmtpParallelEnv:
    """The environment of one episode (see the module docstring).

    ``world`` may pass an already compiled :class:`World` of the episode's scene (for
    example ``SplitData.world_of``), so episodes of one scene share its visibility tables.
    """
    if action_space == "subgoal":
        from emtp_bench.sim.subgoal import SubgoalParallelEnv

        return SubgoalParallelEnv(episode, communication=communication, world=world)
    if action_space != "low":
        raise EmtpError(f"action_space must be 'low' or 'subgoal', got '{action_space}'")
    return EmtpParallelEnv(episode, communication=communication, world=world)


class EmtpParallelEnv(ParallelEnv):
    metadata = {"name": "emtp_bench_v0", "render_modes": []}

    def __init__(
        self, episode: EpisodeSpec, communication: bool = True, world: World | None = None
    ):
        self.episode = episode
        self.communication = communication
        self.world = world or World(episode.scene, episode.rules)
        self.n_objects = len(self.world.object_ids)
        self.n_actions = N_NAV + N_INTERACT * self.n_objects
        self.possible_agents = [f"agent_{i}" for i in range(episode.n_agents)]
        self.agents: list[str] = []
        reach: list[list[int]] = [[] for _ in range(self.world.n_states)]
        for k, poses in enumerate(self.world.poses):
            for s in poses:
                reach[s].append(k)
        self._reach = reach
        obs = {
            "pose": spaces.Box(-POSE_BOUND, POSE_BOUND, shape=(3,), dtype=np.int64),
            "held": spaces.Discrete(self.n_objects + 1),
            "last_result": spaces.Discrete(len(RESULT_CODES) + 1),
            "visible": spaces.MultiBinary(self.n_objects),
            "action_mask": spaces.MultiBinary(self.n_actions),
        }
        if communication:
            obs["messages"] = spaces.Text(
                max_length=(MESSAGE_LENGTH * JSON_ESCAPE_FACTOR + 32) * episode.n_agents,
                min_length=0,
                charset=string.printable,
            )
        self._obs_space = spaces.Dict(obs)
        self._act_space = spaces.Discrete(self.n_actions)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    # ----------------------------------------------------------------------------------------
    def decode_action(self, index: int) -> Action:
        index = int(index)
        if not 0 <= index < self.n_actions:
            raise EmtpError(f"action index {index} outside 0..{self.n_actions - 1}")
        if index < N_NAV:
            return Action(index)
        kind, k = divmod(index - N_NAV, self.n_objects)
        return Action(PICKUP + kind, k)

    def encode_action(self, action: Action) -> int:
        if action.target < 0:
            return action.code
        return N_NAV + (action.code - PICKUP) * self.n_objects + action.target

    def _mask(self, agent: int) -> np.ndarray:
        mask = np.zeros(self.n_actions, dtype=np.int8)
        mask[:N_NAV] = 1
        state = self.world_state
        a = state.agents[agent]
        world = self.world
        for k in self._in_reach(a.pose):
            if a.held < 0:
                if world.pickupable[k] and state.held_by[k] < 0:
                    mask[N_NAV + k] = 1
                continue
            if k == a.held or state.held_by[k] >= 0:
                continue
            rtype = world.types[k]
            if world.receptacle[k] and world.rules.accepts(rtype, world.types[a.held]):
                mask[N_NAV + (PUT - PICKUP) * self.n_objects + k] = 1
            for code, name in PROCESSING.items():
                if world.rules.performs(name, rtype, world.types[a.held]):
                    mask[N_NAV + (code - PICKUP) * self.n_objects + k] = 1
        return mask

    def _in_reach(self, pose: int) -> list[int]:
        """Objects that can be acted on from ``pose`` now (moved objects where they rest)."""
        moved = moved_anchors(self.world_state)
        if not moved:
            return list(self._reach[pose])
        poses = self.world.poses
        out = [k for k in self._reach[pose] if k not in moved]
        out.extend(k for k, a in moved.items() if a is not None and pose in poses[a])
        return out

    def _observe(self, agent: int) -> dict[str, Any]:
        a = self.world_state.agents[agent]
        i, j, heading = self.world.grid.decode(a.pose)
        result = self._results[agent]
        obs = {
            "pose": np.array([i, j, heading], dtype=np.int64),
            "held": 0 if a.held < 0 else a.held + 1,
            "last_result": 0 if result is None else RESULT_CODES.index(result) + 1,
            "visible": visible_mask(self.world, self.world_state, agent).astype(np.int8),
            "action_mask": self._mask(agent),
        }
        if self.communication:
            inbox = {
                name: msg
                for name, msg in self._inbox.items()
                if name != self.possible_agents[agent]
            }
            obs["messages"] = json.dumps(inbox, ensure_ascii=True, sort_keys=True)
        return obs

    # PettingZoo API -------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        self.world_state = self.world.initial_state(self.episode.starts)
        self.agents = list(self.possible_agents)
        self._results: list[str | None] = [None] * len(self.possible_agents)
        self._inbox: dict[str, str] = {}
        self.success_step: int | None = None
        observations = {name: self._observe(i) for i, name in enumerate(self.possible_agents)}
        infos = {name: {} for name in self.agents}
        return observations, infos

    def _outbox(self, messages: dict[str, str] | None) -> dict[str, str]:
        """Messages of acting agents, cut to MESSAGE_LENGTH printable characters."""
        return {
            name: "".join(ch for ch in str(m) if ch in MESSAGE_CHARSET)[:MESSAGE_LENGTH]
            for name, m in (messages or {}).items()
            if name in self.agents and m
        }

    def _finish_step(self, outbox: dict[str, str], done: bool, extra: dict | None = None):
        """Deliver messages, record success, and build the PettingZoo step tuple."""
        self._inbox = outbox if self.communication else {}
        if done and self.success_step is None:
            self.success_step = self.world_state.step
        truncated = self.world_state.step >= self.episode.max_steps
        active = list(self.agents)
        index = {name: self.possible_agents.index(name) for name in active}
        observations = {name: self._observe(index[name]) for name in active}
        rewards = {name: 1.0 if done else 0.0 for name in active}
        terminations = {n: done or self.world_state.agents[index[n]].stopped for n in active}
        truncations = {n: truncated and not terminations[n] for n in active}
        infos = {n: {"result": self._results[index[n]], **(extra or {})} for n in active}
        self.agents = [n for n in active if not (terminations[n] or truncations[n])]
        return observations, rewards, terminations, truncations, infos

    def step(self, actions: dict[str, Any], messages: dict[str, str] | None = None):
        outbox = self._outbox(messages)
        joint: list[Action | None] = []
        for name in self.possible_agents:
            if name not in self.agents:
                joint.append(None)
                continue
            if name not in actions:
                raise EmtpError(f"no action for active agent {name}")
            joint.append(self.decode_action(actions[name]))
        self.world_state, info = transition(self.world, self.world_state, joint)
        self._results = list(info.results)
        done = self.episode.goal.holds(self.world, self.world_state)
        return self._finish_step(outbox, done)

    def render(self):
        return None

    def close(self):
        return None
