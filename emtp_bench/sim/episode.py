"""Episodes in the simulator and the replay fold over :func:`transition`.

An episode ends when its goal first holds (success, ``D`` = that step), when every agent
has stopped, or after ``max_steps`` joint steps (failure). ``replay`` is what the expert
check and the scorer run: a fold of the transition over submitted joint actions, with
steps in which no agent interacts (``MoveAhead``, rotations, ``Wait``, ``Stop``) applied
to integer poses without building states; :func:`replay_reference` is the plain fold, and
the two give equal results on every input.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from emtp_bench.scenes.model import Scene
from emtp_bench.sim.actions import (
    CLEAN,
    MOVE_AHEAD,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    STOP,
    WAIT,
    Action,
    MalformedActionError,
)
from emtp_bench.sim.goals import Goal
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.state import AgentState, WorldState
from emtp_bench.sim.transition import transition
from emtp_bench.sim.world import World


@dataclass(frozen=True)
class EpisodeSpec:
    """What the simulator needs to run an episode. ``goal`` is None on a public split of a
    release (its answers withheld): the episode then ends only when every agent has stopped
    or at ``max_steps``, and the scorer finds the success step by replay."""

    episode_id: str
    scene: Scene
    rules: Rules
    starts: tuple[tuple[int, int, int], ...]  # (i, j, heading) per agent
    goal: Goal | None
    lenient_goal: Goal | None
    max_steps: int

    @property
    def n_agents(self) -> int:
        return len(self.starts)


@dataclass(frozen=True)
class ReplayResult:
    """Outcome of replaying joint actions.

    ``steps`` is the number of joint steps executed; ``success_step`` (``D``) the step at
    which the goal first held, else None; ``actions_per_agent`` counts actions other than
    Wait and Stop; ``reason`` is ``success``, ``all_stopped``, ``max_steps`` or
    ``actions_exhausted`` (the submission ended before any of the others).
    """

    success: bool
    success_step: int | None
    lenient_success: bool
    steps: int
    actions_per_agent: tuple[int, ...]
    reason: str
    final_state: WorldState
    failed_actions: int


def replay_reference(
    world: World,
    starts: Sequence[tuple[int, int, int]],
    joint_actions: Iterable[Sequence[Action | None]],
    goal: Goal,
    max_steps: int,
    lenient_goal: Goal | None = None,
) -> ReplayResult:
    """Fold :func:`transition` over ``joint_actions`` until the episode ends (the
    definition :func:`replay` follows)."""
    state = world.initial_state(starts)
    n = len(starts)
    counts = [0] * n
    failed = 0
    lenient_ok = False
    reason = "actions_exhausted"
    success_step = None
    previous = state
    for joint in joint_actions:
        if state.step >= max_steps:
            reason = "max_steps"
            break
        state, info = transition(world, state, joint)
        results = info.results
        for idx in range(n):
            act = joint[idx]
            if act is not None and act[0] != WAIT and act[0] != STOP:
                counts[idx] += 1
            if results[idx] is not None and results[idx] != "ok":
                failed += 1
        if state.parent is previous.parent and state.flag_step is previous.flag_step:
            previous = state  # no interaction succeeded: the goals cannot have changed
            if all(a.stopped for a in state.agents):
                reason = "all_stopped"
                break
            continue
        previous = state
        if lenient_goal is not None and not lenient_ok and lenient_goal.holds(world, state, True):
            lenient_ok = True
        if goal.holds(world, state):
            success_step = state.step
            reason = "success"
            break
        if all(a.stopped for a in state.agents):
            reason = "all_stopped"
            break
    else:
        if state.step >= max_steps:
            reason = "max_steps"
    return ReplayResult(
        success=success_step is not None,
        success_step=success_step,
        lenient_success=lenient_ok or success_step is not None,
        steps=state.step,
        actions_per_agent=tuple(counts),
        reason=reason,
        final_state=state,
        failed_actions=failed,
    )


def replay(
    world: World,
    starts: Sequence[tuple[int, int, int]],
    joint_actions: Iterable[Sequence[Action | None]],
    goal: Goal,
    max_steps: int,
    lenient_goal: Goal | None = None,
) -> ReplayResult:
    """:func:`replay_reference` with an integer fast path: a joint step without an
    interaction moves the poses by the collision rule of :func:`transition` (a MoveAhead
    fails into a cell that is not navigable, was occupied at the start of the step, or is
    another mover's target); a step with one runs the full transition."""
    state = world.initial_state(starts)
    n = len(starts)
    poses = [a.pose for a in state.agents]
    held = [a.held for a in state.agents]
    stopped = [False] * n
    ahead, left, right = world.ahead, world.left, world.right
    counts = [0] * n
    failed = 0
    lenient_ok = False
    reason = "actions_exhausted"
    success_step = None
    step = 0
    move_to = [-1] * n
    for joint in joint_actions:
        if step >= max_steps:
            reason = "max_steps"
            break
        if len(joint) != n:
            raise MalformedActionError(f"expected {n} actions (one per agent), got {len(joint)}")
        interacts = False
        for idx in range(n):
            act = joint[idx]
            move_to[idx] = -1
            if stopped[idx]:
                if act is not None:
                    raise MalformedActionError(f"agent {idx} has stopped and cannot act")
                continue
            if act is None:
                raise MalformedActionError(f"agent {idx} has not stopped and must act")
            code = act[0]
            if code == MOVE_AHEAD:
                move_to[idx] = ahead[poses[idx]]
            elif code > STOP:
                if code > CLEAN:
                    raise MalformedActionError(f"agent {idx}: unknown action code {code}")
                interacts = True
            elif code < 0:
                raise MalformedActionError(f"agent {idx}: unknown action code {code}")
        if interacts:
            agents = tuple(AgentState(poses[i], held[i], stopped[i]) for i in range(n))
            before = state._replace(step=step, agents=agents)
            state, info = transition(world, before, joint)
            step = state.step
            for idx in range(n):
                act = joint[idx]
                if act is not None and act[0] != WAIT and act[0] != STOP:
                    counts[idx] += 1
                result = info.results[idx]
                if result is not None and result != "ok":
                    failed += 1
                agent = state.agents[idx]
                poses[idx], held[idx], stopped[idx] = agent.pose, agent.held, agent.stopped
            if not (state.parent is before.parent and state.flag_step is before.flag_step):
                if (
                    lenient_goal is not None
                    and not lenient_ok
                    and lenient_goal.holds(world, state, True)
                ):
                    lenient_ok = True
                if goal.holds(world, state):
                    success_step = state.step
                    reason = "success"
                    break
            if all(stopped):
                reason = "all_stopped"
                break
            continue
        occupied = {p >> 2 for p in poses}
        targets = [t >> 2 for t in move_to if t >= 0]
        for idx in range(n):
            if stopped[idx]:
                continue
            code = joint[idx][0]
            if code == MOVE_AHEAD:
                counts[idx] += 1
                nxt = move_to[idx]
                if nxt < 0 or (nxt >> 2) in occupied or targets.count(nxt >> 2) > 1:
                    failed += 1
                else:
                    poses[idx] = nxt
            elif code == ROTATE_LEFT:
                counts[idx] += 1
                poses[idx] = left[poses[idx]]
            elif code == ROTATE_RIGHT:
                counts[idx] += 1
                poses[idx] = right[poses[idx]]
            elif code == STOP:
                stopped[idx] = True
        step += 1
        if all(stopped):
            reason = "all_stopped"
            break
    else:
        if step >= max_steps:
            reason = "max_steps"
    final = state._replace(
        step=step, agents=tuple(AgentState(poses[i], held[i], stopped[i]) for i in range(n))
    )
    return ReplayResult(
        success=success_step is not None,
        success_step=success_step,
        lenient_success=lenient_ok or success_step is not None,
        steps=step,
        actions_per_agent=tuple(counts),
        reason=reason,
        final_state=final,
        failed_actions=failed,
    )
