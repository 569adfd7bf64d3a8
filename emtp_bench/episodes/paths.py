"""Turning staged cost fields (a chain's or a route's) into action sequences.

``descend`` follows the fields greedily from a state: at a goal state of the current stage
it interacts when that is optimal (``field == initial``), else it takes the first of
MoveAhead, RotateLeft, RotateRight that lowers the field by one; each interaction acts on
the lowest-numbered instance of the stage whose interaction poses include the agent's pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from emtp_bench.episodes.chains import Chain, Stage
from emtp_bench.errors import EmtpError
from emtp_bench.nav.paths import UNREACHABLE
from emtp_bench.sim.actions import MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT, WAIT, Action
from emtp_bench.sim.world import World

NAV_ORDER = (MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT)
#: one shared (immutable) Action per navigation code and Wait, so plans do not build them
MOVES: dict[int, Action] = {code: Action(code) for code in (*NAV_ORDER, WAIT)}


class Staged(Protocol):
    """Stages with backward cost fields: a :class:`Chain` or a route."""

    stages: tuple[Stage, ...]
    fields: tuple[np.ndarray, ...]
    initial: tuple[np.ndarray, ...]


class ExpertError(EmtpError):
    """The expert cannot solve an episode (unreachable target, no collision-free plan)."""


def instance_at(world: World, stage: Stage, state: int) -> int:
    for k in stage.instances:
        if state in world.poses[k]:
            return k
    raise ExpertError(f"no {'/'.join(stage.target_types)} can be reached from state {state}")


def descend(world: World, chain: Staged, state: int) -> tuple[list[Action], int]:
    """Actions finishing ``chain`` (a chain or a route) from ``state``, and the final state."""
    nexts = (world.ahead, world.left, world.right)
    actions: list[Action] = []
    for k, stage in enumerate(chain.stages):
        field = chain.fields[k]
        initial = chain.initial[k]
        if field[state] >= UNREACHABLE:
            raise ExpertError(
                f"{'/'.join(stage.target_types)} cannot be reached from state {state}"
            )
        while not (initial[state] < UNREACHABLE and field[state] == initial[state]):
            value = field[state]
            for code, table in zip(NAV_ORDER, nexts, strict=True):
                t = table[state]
                if t >= 0 and field[t] == value - 1:
                    actions.append(MOVES[code])
                    state = t
                    break
            else:  # pragma: no cover - fields are consistent by construction
                raise ExpertError(f"inconsistent cost field at state {state}")
        actions.append(Action(stage.code, instance_at(world, stage, state)))
    return actions, state


def sequence_plan(world: World, chains: Sequence[Chain], start: int) -> tuple[list[Action], int]:
    """Actions doing ``chains`` one after the other from ``start``, each chain greedily from
    where the previous one ended (not jointly optimal: the expert uses routes)."""
    actions: list[Action] = []
    state = start
    for chain in chains:
        more, state = descend(world, chain, state)
        actions.extend(more)
    return actions, state
