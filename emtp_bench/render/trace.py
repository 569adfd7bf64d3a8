"""A rollout replayed for drawing: every state, each agent's cells and its interactions."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from emtp_bench.sim.actions import PICKUP, PROCESSING, PUT, Action
from emtp_bench.sim.state import WorldState
from emtp_bench.sim.transition import transition
from emtp_bench.sim.world import World, anchor

KIND_OF_CODE = {PICKUP: "pick", PUT: "put", **{code: "process" for code in PROCESSING}}


@dataclass(frozen=True)
class Interaction:
    """A successful interaction: at joint step ``step`` (1 = the first), agent ``agent``
    standing at ``(i, j)`` facing ``heading`` did ``action`` (``kind`` pick, put or
    process) on ``object_id``, which was at ``(x, z)``."""

    step: int
    agent: int
    kind: str
    action: str
    object_id: str
    i: int
    j: int
    heading: int
    x: float  # metres: where the object acted on was (for a put, the receptacle)
    z: float


@dataclass
class Trace:
    """``states[t]`` after ``t`` joint steps; ``paths[a]`` the cells agent ``a`` stood on,
    in order, without repeats in a row; ``cells[t][a]`` agent ``a``'s (i, j, heading)."""

    states: list[WorldState]
    cells: list[list[tuple[int, int, int]]]
    paths: list[list[tuple[int, int]]]
    interactions: list[Interaction]

    @property
    def steps(self) -> int:
        return len(self.states) - 1

    def paths_until(self, step: int) -> list[list[tuple[int, int]]]:
        """Each agent's cells up to joint step ``step`` (no repeats in a row)."""
        out: list[list[tuple[int, int]]] = [[] for _ in self.cells[0]]
        for poses in self.cells[: step + 1]:
            for a, (i, j, _h) in enumerate(poses):
                if not out[a] or out[a][-1] != (i, j):
                    out[a].append((i, j))
        return out


def trace(
    world: World,
    starts: Sequence[tuple[int, int, int]],
    joint_actions: Sequence[Sequence[Action | None]],
    goal=None,
    max_steps: int | None = None,
) -> Trace:
    """Replay ``joint_actions`` from ``starts``; stop, as the scorer's replay does, when
    every agent has stopped, ``goal`` (if given) holds or ``max_steps`` steps are done."""
    state = world.initial_state(starts)
    states = [state]
    cells = [[world.decode(a.pose) for a in state.agents]]
    interactions: list[Interaction] = []
    for joint in joint_actions:
        if max_steps is not None and state.step >= max_steps:
            break
        before = state
        state, info = transition(world, state, joint)
        for a, action in enumerate(joint):
            if action is None or action.code not in KIND_OF_CODE or info.results[a] != "ok":
                continue
            i, j, heading = world.decode(before.agents[a].pose)
            rest = anchor(before, action.target)  # never None: a carried object is no target
            where = world.scene.objects[action.target if rest is None else rest]
            interactions.append(
                Interaction(
                    state.step,
                    a,
                    KIND_OF_CODE[action.code],
                    action.text(world.object_ids).split(" ")[0],
                    world.object_ids[action.target],
                    i,
                    j,
                    heading,
                    where.x,
                    where.z,
                )
            )
        states.append(state)
        cells.append([world.decode(a.pose) for a in state.agents])
        if all(a.stopped for a in state.agents):
            break
        if goal is not None and goal.holds(world, state):
            break
    result = Trace(states, cells, [], interactions)
    result.paths = result.paths_until(result.steps)
    return result
