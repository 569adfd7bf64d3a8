"""The fixed spaces of the learnable interface (the same for every scene of every build).

Moves, low level (``action_space="low"``, ``N_LOW`` of them): 0-4 MoveAhead, RotateLeft,
RotateRight, Wait, Stop; then ``5 + kind * N_TYPES + (type_id - 1)`` for kind 0-4
(PickupObject, PutObject, HeatObject, CoolObject, CleanObject) on an instance of that type.

Moves, sub-goal level (``action_space="subgoal"``, ``N_SUBGOAL``): 0 Stop; ``1 + (dx + 4)
* 36 + (dy + 4) * 4 + r`` to go to cell (dx, dy) on the agent's egocentric axes (-4..4
each, dx to the right, dy ahead) and turn ``r * 90`` degrees clockwise; then ``325 + kind *
N_TYPES + (type_id - 1)``: interact with the current sub-task's target, named by its type.

With communication an action is ``{"action": move, "message": float32 (MESSAGE_SIZE,) in
[-1, 1]}``; teammates' messages arrive at the next step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from emtp_bench.learnable.semantic_map import N_CHANNELS, WINDOW
from emtp_bench.learnable.vocab import INSTRUCTION_LENGTH, N_TYPES
from emtp_bench.sim.subgoal import FIRST_INTERACTION
from emtp_bench.sim.transition import RESULT_CODES

N_NAV = 5
N_KINDS = 5  # PickupObject, PutObject, HeatObject, CoolObject, CleanObject
N_LOW = N_NAV + N_KINDS * N_TYPES
N_SUBGOAL = FIRST_INTERACTION + N_KINDS * N_TYPES
MESSAGE_SIZE = 16
MAX_AGENTS = 4  # message slots: MAX_AGENTS - 1 teammates


def first_interaction(action_space: str) -> int:
    """Index of the first typed interaction in the ``"low"`` or ``"subgoal"`` moves."""
    return N_NAV if action_space == "low" else FIRST_INTERACTION


def n_moves(action_space: str) -> int:
    return N_LOW if action_space == "low" else N_SUBGOAL


class MoveAndVector(spaces.Dict):
    """``Dict(action=Discrete(n), message=Box(-1, 1, (MESSAGE_SIZE,)))``; ``sample(mask=...)``
    takes the observation's ``action_mask`` array for the move."""

    def __init__(self, n_actions: int) -> None:
        super().__init__(
            {
                "action": spaces.Discrete(n_actions),
                "message": spaces.Box(-1.0, 1.0, shape=(MESSAGE_SIZE,), dtype=np.float32),
            }
        )

    def sample(self, mask: Any = None, probability: Any = None) -> dict[str, Any]:
        if isinstance(mask, np.ndarray):
            return {"action": self["action"].sample(mask=mask), "message": self["message"].sample()}
        return super().sample(mask=mask, probability=probability)


def observation_space(action_space: str, communication: bool, max_agents: int) -> spaces.Dict:
    """The observation ``Dict`` (docs/environment.md, "Learnable interface")."""
    obs: dict[str, spaces.Space] = {
        "map": spaces.Box(0, 1, shape=(N_CHANNELS, WINDOW, WINDOW), dtype=np.uint8),
        "instruction": spaces.Box(0, N_TYPES, shape=(INSTRUCTION_LENGTH,), dtype=np.int64),
        "held": spaces.Discrete(N_TYPES + 1),
        "last_result": spaces.Discrete(len(RESULT_CODES) + 1),
        "action_mask": spaces.MultiBinary(n_moves(action_space)),
    }
    if communication:
        obs["messages"] = spaces.Box(
            -1.0, 1.0, shape=(max_agents - 1, MESSAGE_SIZE), dtype=np.float32
        )
        obs["teammates"] = spaces.MultiBinary(max_agents - 1)
    return spaces.Dict(obs)


def action_space_of(action_space: str, communication: bool) -> spaces.Space:
    n = n_moves(action_space)
    return MoveAndVector(n) if communication else spaces.Discrete(n)
