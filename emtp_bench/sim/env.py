"""A PettingZoo ParallelEnv over the simulator.

``EmtpParallelEnv(episode, communication=True, world=None, render_mode=None)`` (usually
made by :func:`emtp_bench.make_env`):

* agents ``agent_0 .. agent_{N-1}``; an agent that sends ``Stop`` terminates, all agents
  terminate when the goal holds (reward 1.0 each at that step), and all are truncated at
  ``max_steps``; an episode of a public split (no goal, docs/release.md) never terminates on
  success: its reward stays 0 and the scorer judges the submission against the answer key;
* moves ``0 .. 4 + 5 * n_objects``: 0-4 MoveAhead, RotateLeft, RotateRight, Wait, Stop;
  then PickupObject, PutObject, HeatObject, CoolObject, CleanObject for each object in
  scene order (``5 + kind * n_objects + k``);
* action space: without communication ``Discrete(5 + 5 * n_objects)``; with communication
  :class:`MoveAndMessage`, a ``Dict`` of ``"action"`` (that ``Discrete``) and
  ``"message"`` (``Text`` of at most 256 printable characters, ``""`` for none). A plain
  integer (a move without a message) and a dict without ``"message"`` are accepted too.
  Because the message is part of the action, PettingZoo's AEC conversion and other
  wrappers carry it. Each message reaches the other agents at the next step
  (``observation["messages"]``, a JSON object of sender -> message), cut to 256 printable
  characters. Without communication messages are dropped. ``step(actions,
  messages={"agent_0": "..."})`` is the older way to send them and is still accepted;
* observation dict: ``pose`` (i, j, heading), ``held`` (0 nothing, k + 1 object k),
  ``last_result`` (index into :data:`~emtp_bench.sim.transition.RESULT_CODES`),
  ``visible`` (MultiBinary over objects), ``action_mask`` (1 where the move can succeed
  now; navigation is always allowed), and ``messages``;
* ``state()``: the global state as an int64 vector (see :meth:`EmtpParallelEnv.state`),
  inside ``state_space``; the full world state is ``env.world_state``;
* ``render_mode="rgb_array"``: ``render()`` returns a top-down ``uint8`` (H, W, 3) frame;
  ``"ansi"``: a text grid (:mod:`emtp_bench.sim.picture`).
"""

from __future__ import annotations

import json
import numbers
import string
import weakref
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from pettingzoo import ParallelEnv

from emtp_bench.errors import EmtpError, UnknownNameError
from emtp_bench.sim.actions import CLEAN, PICKUP, PROCESSING, PUT, Action
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.picture import rgb_frame, text_grid
from emtp_bench.sim.state import FLOOR, HELD, AgentState
from emtp_bench.sim.transition import RESULT_CODES, transition
from emtp_bench.sim.world import World, moved_anchors

N_NAV = 5
N_INTERACT = CLEAN - PICKUP + 1
MESSAGE_LENGTH = 256
MESSAGE_CHARSET = frozenset(string.printable)
POSE_BOUND = 1 << 20
JSON_ESCAPE_FACTOR = 6  # json.dumps writes a control character as \\u00XX
RENDER_MODES = ("rgb_array", "ansi")
AGENT_FIELDS = 5  # i, j, heading, held + 1, stopped
OBJECT_FIELDS = 4  # location, hot, cool, clean

#: world -> for each navigation state, the objects that can be acted on from it at the start
_REACH: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: world -> {object facts: what observations derive from them per pose}, shared by the
#: environments of a world (every episode of it starts from the same facts)
_DERIVED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
DERIVED_KEPT = 16  # object facts remembered per world (then it starts again)


def derived_of(world: World, facts: tuple) -> dict:
    """The shared cache of observation parts for ``world`` in the object ``facts``
    (parents, holders, put steps)."""
    known = _DERIVED.get(world)
    if known is None:
        known = _DERIVED[world] = {}
    derived = known.get(facts)
    if derived is None:
        if len(known) >= DERIVED_KEPT:
            known.clear()
        derived = known[facts] = {}
    return derived


def reach_of(world: World) -> list[list[int]]:
    """For each navigation state of ``world``, the objects (ascending) whose starting
    interaction poses include it; made once per world."""
    reach = _REACH.get(world)
    if reach is None:
        reach = [[] for _ in range(world.n_states)]
        for k, poses in enumerate(world.poses):
            for s in poses:
                reach[s].append(k)
        _REACH[world] = reach
    return reach


def printable_message(message: Any) -> str:
    """``message`` as text cut to MESSAGE_LENGTH characters of ``string.printable``."""
    text = str(message)
    if text.isascii() and text.isprintable():  # nothing to drop (ASCII 32-126)
        return text[:MESSAGE_LENGTH]
    return "".join(ch for ch in text if ch in MESSAGE_CHARSET)[:MESSAGE_LENGTH]


class MoveAndMessage(spaces.Dict):
    """``Dict(action=Discrete(n), message=Text(256))``: a move and the message sent with it.

    ``sample(mask=...)`` also takes the observation's ``action_mask`` array (the
    PettingZoo convention), applying it to the move; the message is sampled freely."""

    def __init__(self, n_actions: int) -> None:
        super().__init__(
            {
                "action": spaces.Discrete(n_actions),
                "message": spaces.Text(
                    max_length=MESSAGE_LENGTH, min_length=0, charset=string.printable
                ),
            }
        )

    def sample(self, mask: Any = None, probability: Any = None) -> dict[str, Any]:
        if isinstance(mask, np.ndarray):
            return {"action": self["action"].sample(mask=mask), "message": self["message"].sample()}
        if isinstance(probability, np.ndarray):
            return {
                "action": self["action"].sample(probability=probability),
                "message": self["message"].sample(),
            }
        return super().sample(mask=mask, probability=probability)


class EmtpParallelEnv(ParallelEnv):
    """The environment of one episode with low-level actions (see the module docstring)."""

    metadata = {"name": "emtp_bench_v0", "render_modes": list(RENDER_MODES)}

    def __init__(
        self,
        episode: EpisodeSpec,
        communication: bool = True,
        world: World | None = None,
        render_mode: str | None = None,
    ):
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise UnknownNameError("render_mode", str(render_mode), RENDER_MODES)
        self.render_mode = render_mode
        self.episode = episode
        self.communication = communication
        self.world = world or World(episode.scene, episode.rules)
        self.n_objects = len(self.world.object_ids)
        self.n_actions = N_NAV + N_INTERACT * self.n_objects
        self.possible_agents = [f"agent_{i}" for i in range(episode.n_agents)]
        self.agents: list[str] = []
        self._reach = reach_of(self.world)
        self._facts: tuple | None = None  # the object facts self._derived belongs to
        self._derived: dict = {}
        self._goal_memo: tuple | None = None  # (object facts, whether the goal held)
        self._inbox_entries: tuple | None = None  # (inbox, its encoded entries)
        self._decoded: dict[int, Action] = {}  # move index -> action (decode_action)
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
        self._act_space = self._action_space_for(self.n_actions)
        self.state_space = self._state_space()
        self.world_state = self.world.initial_state(episode.starts)

    def _action_space_for(self, n_actions: int) -> spaces.Space:
        """The action space, and ``move_space`` (the ``Discrete`` of the moves alone)."""
        space = MoveAndMessage(n_actions) if self.communication else spaces.Discrete(n_actions)
        self.move_space = space["action"] if self.communication else space
        return space

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    # ----------------------------------------------------------------------------------------
    def decode_action(self, index: int) -> Action:
        index = int(index)
        known = self._decoded.get(index)
        if known is not None:
            return known
        action = self._decode(index)
        self._decoded[index] = action
        return action

    def _decode(self, index: int) -> Action:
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

    def split_action(self, agent: str, action: Any) -> tuple[int, str | None]:
        """(move index, message or None) of one agent's action: an integer, or a mapping
        with an integer ``"action"`` and an optional string ``"message"``."""
        move, message = split_move(agent, action, "str")
        if message is not None and not isinstance(message, str):
            raise EmtpError(f"{agent}: 'message' must be a string, got {type(message).__name__}")
        return move, message or None

    def _derived_now(self) -> dict:
        """A cache of what the observations derive from the object facts (parents, holders,
        put steps) at a pose, shared by the environments of the world and looked up again
        only when the state holds other fact tuples (a step with no successful interaction
        keeps them); a fresh one for states with list facts."""
        s = self.world_state
        known = self._facts
        if (
            known is not None
            and s.parent is known[0]
            and s.held_by is known[1]
            and s.put_step is known[2]
        ):
            return self._derived
        facts = (s.parent, s.held_by, s.put_step)
        if not all(type(f) is tuple for f in facts):
            self._facts = None
            return {}
        self._facts = facts
        self._derived = derived_of(self.world, facts)
        return self._derived

    def _moved_now(self, derived: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(carried objects, other displaced objects, the anchors of those) now, as index
        arrays kept in ``derived``."""
        moved = derived.get("moved")
        if moved is None:
            anchors = moved_anchors(self.world_state)
            carried = [k for k, a in anchors.items() if a is None]
            placed = [k for k, a in anchors.items() if a is not None]
            moved = (
                np.array(carried, dtype=np.int64),
                np.array(placed, dtype=np.int64),
                np.array([anchors[k] for k in placed], dtype=np.int64),
            )
            derived["moved"] = moved
        return moved

    def _mask(self, agent: int) -> np.ndarray:
        """int8 ``(n_actions,)``: 1 where agent ``agent``'s move can succeed now."""
        a = self.world_state.agents[agent]
        derived = self._derived_now()
        key = ("mask", self.n_actions, a.pose, a.held)
        mask = derived.get(key)
        if mask is None:
            mask = self._mask_of(a.pose, a.held)
            derived[key] = mask
        return mask.copy()

    def _mask_of(self, pose: int, held: int) -> np.ndarray:
        """The action mask of an agent at ``pose`` holding ``held`` (-1 nothing) now."""
        mask = np.zeros(self.n_actions, dtype=np.int8)
        mask[:N_NAV] = 1
        state = self.world_state
        a = AgentState(pose, held, False)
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

    def _visible(self, agent: int) -> np.ndarray:
        """int8 ``(n_objects,)``: the instances agent ``agent`` observes now."""
        pose = self.world_state.agents[agent].pose
        derived = self._derived_now()
        key = ("visible", pose)
        visible = derived.get(key)
        if visible is None:
            # visible_mask(...).astype(np.int8), on index arrays of the displaced objects
            row = self.world.visibility[pose]
            visible = row.astype(np.int8)
            carried, placed, anchors = self._moved_now(derived)
            visible[carried] = 0
            visible[placed] = row[anchors]
            derived[key] = visible
        return visible.copy()

    def _observe(self, agent: int) -> dict[str, Any]:
        a = self.world_state.agents[agent]
        i, j, heading = self.world.decode(a.pose)
        result = self._results[agent]
        obs = {
            "pose": np.array([i, j, heading], dtype=np.int64),
            "held": 0 if a.held < 0 else a.held + 1,
            "last_result": 0 if result is None else RESULT_CODES.index(result) + 1,
            "visible": self._visible(agent),
            "action_mask": self._mask(agent),
        }
        if self.communication:
            obs["messages"] = self._messages_for(self.possible_agents[agent])
        return obs

    def _messages_for(self, name: str) -> str:
        """The inbox without ``name``'s own message as ``json.dumps(..., ensure_ascii=True,
        sort_keys=True)`` writes it, from entries encoded once per inbox."""
        inbox = self._inbox
        known = self._inbox_entries
        if known is None or known[0] is not inbox:
            entries = [(n, f"{json.dumps(n)}: {json.dumps(m)}") for n, m in sorted(inbox.items())]
            known = self._inbox_entries = (inbox, entries)
        return "{" + ", ".join(text for n, text in known[1] if n != name) + "}"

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

    def _outbox(self, messages: Mapping[str, str | None]) -> dict[str, str]:
        """Messages of acting agents, cut to MESSAGE_LENGTH printable characters."""
        return {
            name: printable_message(m) for name, m in messages.items() if name in self.agents and m
        }

    def _moves_and_messages(
        self, actions: Mapping[str, Any], messages: Mapping[str, str] | None
    ) -> tuple[dict[str, int], dict[str, str]]:
        """Each active agent's move index, and the messages sent (from the actions, or
        from the older ``messages`` argument; both for one agent is an error)."""
        moves: dict[str, int] = {}
        sent: dict[str, str] = {}
        for name in self.agents:
            if name not in actions:
                raise EmtpError(f"no action for active agent {name}")
            moves[name], message = self.split_action(name, actions[name])
            if message is not None:
                sent[name] = message
        for name, message in (messages or {}).items():
            if name in sent and message:
                raise EmtpError(f"{name}: a message both in its action and in messages=")
            if message:
                sent[name] = message
        return moves, self._outbox(sent)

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

    def step(self, actions: Mapping[str, Any], messages: Mapping[str, str] | None = None):
        moves, outbox = self._moves_and_messages(actions, messages)
        joint: list[Action | None] = [
            self.decode_action(moves[name]) if name in moves else None
            for name in self.possible_agents
        ]
        self.world_state, info = transition(self.world, self.world_state, joint)
        self._results = list(info.results)
        return self._finish_step(outbox, self._goal_holds())

    def _goal_holds(self) -> bool:
        """Whether the episode's goal holds now (never without a goal). The goal reads only
        the object facts, so the answer is kept while the state holds the same fact tuples."""
        goal = self.episode.goal
        if goal is None:
            return False
        s = self.world_state
        facts = (s.parent, s.flag_step, s.flag_source, s.put_step)
        memo = self._goal_memo
        if memo is not None and all(f is g for f, g in zip(facts, memo[0], strict=True)):
            return memo[1]
        done = goal.holds(self.world, s)
        if all(type(f) is tuple for f in facts):
            self._goal_memo = (facts, done)
        return done

    # global state and pictures --------------------------------------------------------------
    def _state_space(self) -> spaces.Box:
        """Bounds of :meth:`state`, entry by entry."""
        cells = self.world.grid.cells
        (i_lo, j_lo), (i_hi, j_hi) = cells.min(axis=0), cells.max(axis=0)
        n, m = len(self.possible_agents), self.n_objects
        low = np.concatenate([[0], np.tile([i_lo, j_lo, 0, 0, 0], n), np.zeros(OBJECT_FIELDS * m)])
        high = np.concatenate(
            [
                [self.episode.max_steps],
                np.tile([i_hi, j_hi, 270, m, 1], n),
                np.tile([m + 1, 1, 1, 1], m),
            ]
        )
        return spaces.Box(low.astype(np.int64), high.astype(np.int64), dtype=np.int64)

    def state(self) -> np.ndarray:
        """The global state as an int64 vector of ``1 + 5 N + 4 n_objects`` entries:

        the step; per agent ``i, j, heading`` (degrees), ``held`` (0 nothing, k + 1 object
        k) and ``stopped`` (0/1); per object its location (0 on no receptacle, 1 carried,
        ``p + 2`` in or on object ``p``) and whether it is hot, cool and clean (0/1)."""
        state = self.world_state
        out = [state.step]
        for a in state.agents:
            out.extend(self.world.decode(a.pose))
            out.extend((a.held + 1, int(a.stopped)))
        for k, p in enumerate(state.parent):
            location = 0 if p == FLOOR else 1 if p == HELD else p + 2
            out.extend((location, int(state.is_hot(k)), int(state.is_cool(k))))
            out.append(int(state.is_clean(k)))
        return np.asarray(out, dtype=np.int64)

    def render(self) -> np.ndarray | str | None:
        """A top-down ``uint8`` (H, W, 3) frame (``rgb_array``), a text grid (``ansi``),
        or None with a warning when the environment was made without a render mode."""
        if self.render_mode is None:
            logger.warn(
                "render() called without a render_mode; make the env with one of "
                f"{list(RENDER_MODES)}"
            )
            return None
        if self.render_mode == "rgb_array":
            return rgb_frame(self.world, self.world_state)
        return text_grid(self.world, self.world_state, self.episode.max_steps)

    def close(self):
        return None


def split_move(agent: str, action: Any, message_kind: str) -> tuple[int, Any]:
    """(integer move, raw message or None) of an integer action or a mapping with the keys
    ``"action"`` and optionally ``"message"``; ``message_kind`` names the message's type in
    the error."""
    if type(action) is int:
        return action, None
    message = None
    move = action
    if isinstance(action, Mapping):
        extra = sorted(str(k) for k in action if k not in ("action", "message"))
        if "action" not in action or extra:
            raise EmtpError(
                f"{agent}: a dict action has the keys 'action' and optionally 'message', "
                f"got {sorted(str(k) for k in action)}"
            )
        move, message = action["action"], action.get("message")
    if isinstance(move, np.ndarray) and move.ndim == 0:
        move = move.item()
    if isinstance(move, bool) or not isinstance(move, numbers.Integral):
        raise EmtpError(
            f"{agent}: an action is an integer move or {{'action': int, 'message': "
            f"{message_kind}}}, got {type(move).__name__} {move!r}"
        )
    return int(move), message
