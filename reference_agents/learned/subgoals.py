"""Sub-goal demonstrations from the expert's low-level ones.

The expert's joint actions are cut into windows of joint steps that every agent can cover
with one sub-goal of the paper's action space:

* a step in which some agent interacts or stops is a window of its own (that agent's
  sub-goal is the interaction or Stop; the others move one step, or stay);
* otherwise a window grows while every acting agent's pose at its end stays within 4 cells
  on each egocentric axis of its pose at the window's start; each agent's sub-goal is
  "go to my pose at the window's end".

Executed by the sub-goal environment (shortest paths, all agents synchronised per
window), the windows take at most the expert's number of joint steps.
"""

from __future__ import annotations

from dataclasses import dataclass

from emtp_bench.learnable.spaces import N_TYPES
from emtp_bench.learnable.vocab import TYPE_IDS
from emtp_bench.nav.grid import HEADING_STEPS
from emtp_bench.sim.actions import PICKUP, STOP, parse_action
from emtp_bench.sim.subgoal import FIRST_INTERACTION, REACH, SubgoalParallelEnv
from emtp_bench.sim.transition import transition
from emtp_bench.sim.world import World

Pose = tuple[int, int, int]  # i, j, heading index


@dataclass(frozen=True)
class Subgoal:
    """One agent's sub-goal in one window: ``kind`` is move, act, stop or stay."""

    kind: str
    pose: Pose | None = None  # move: the absolute pose to reach
    interaction: int = -1  # act: 0-4 (PickupObject .. CleanObject)
    target: int = -1  # act: object index


@dataclass(frozen=True)
class Window:
    start: int  # first joint step
    end: int  # one past the last joint step
    subgoals: tuple[Subgoal | None, ...]  # per agent (None: already stopped)


def egocentric(origin: Pose, target: Pose) -> tuple[int, int, int]:
    """(dx, dy, r): ``target`` in the frame of ``origin`` (dx to the right, dy ahead, r
    quarter turns clockwise)."""
    i, j, h = origin
    di, dj = target[0] - i, target[1] - j
    fi, fj = HEADING_STEPS[h]
    ri, rj = HEADING_STEPS[(h + 1) % 4]
    return int(di * ri + dj * rj), int(di * fi + dj * fj), (target[2] - h) % 4


def within_reach(origin: Pose, target: Pose) -> bool:
    dx, dy, _ = egocentric(origin, target)
    return abs(dx) <= REACH and abs(dy) <= REACH


def expert_poses(world: World, starts, actions) -> list[list[Pose]]:
    """Per joint step ``t`` (0..T), every agent's pose before step ``t``."""
    state = world.initial_state(starts)
    out = []
    cache = world.parsed_actions  # action text -> Action, shared by the world's users
    for joint in actions:
        out.append([_pose(world, a.pose) for a in state.agents])
        parsed = []
        for text in joint:
            if text is None:
                parsed.append(None)
                continue
            action = cache.get(text)
            if action is None:
                action = cache[text] = parse_action(text, world.object_index)
            parsed.append(action)
        state, _ = transition(world, state, parsed)
    out.append([_pose(world, a.pose) for a in state.agents])
    return out


def _pose(world: World, state: int) -> Pose:
    i, j, heading = world.decode(state)
    return int(i), int(j), heading // 90


def _is_event(text: str | None) -> bool:
    return text is not None and text.split(" ", 1)[0] not in (
        "MoveAhead",
        "RotateLeft",
        "RotateRight",
        "Wait",
    )


def windows(world: World, starts, actions) -> list[Window]:
    """The expert's demonstration as sub-goal windows (see the module docstring)."""
    poses = expert_poses(world, starts, actions)
    n_agents = len(starts)
    spans: list[tuple[int, int]] = []
    t0 = t = 0
    while t < len(actions):
        if any(_is_event(a) for a in actions[t]):
            if t > t0:
                spans.append((t0, t))
            spans.append((t, t + 1))
            t += 1
            t0 = t
            continue
        acting = [n for n in range(n_agents) if actions[t0][n] is not None]
        if all(within_reach(poses[t0][n], poses[t + 1][n]) for n in acting):
            t += 1
        else:
            spans.append((t0, t))
            t0 = t
    if t > t0:
        spans.append((t0, t))
    out = []
    for start, end in spans:
        subgoals: list[Subgoal | None] = []
        for n in range(n_agents):
            text = actions[start][n]
            if text is None:
                subgoals.append(None)
                continue
            if end - start == 1 and _is_event(text):
                action = parse_action(text, world.object_index)
                if action.code == STOP:
                    subgoals.append(Subgoal("stop"))
                else:
                    subgoals.append(Subgoal("act", None, action.code - PICKUP, action.target))
                continue
            target = poses[end][n]
            if target == poses[start][n]:
                subgoals.append(Subgoal("stay", target))
            else:
                subgoals.append(Subgoal("move", target))
        out.append(Window(start, end, tuple(subgoals)))
    return out


def subgoal_index(current: tuple[int, int, int], sub: Subgoal, types: tuple[str, ...]):
    """(index, dx + 4, dy + 4, rot, stop) of a sub-goal for an agent at ``current``."""
    if sub.kind == "stop":
        return 0, -1, -1, -1, 1
    if sub.kind == "act":
        channel = TYPE_IDS[types[sub.target]] - 1
        return FIRST_INTERACTION + sub.interaction * N_TYPES + channel, -1, -1, -1, 1
    dx, dy, rot = egocentric(current, sub.pose)
    dx, dy = max(-REACH, min(REACH, dx)), max(-REACH, min(REACH, dy))
    return SubgoalParallelEnv.move_index(dx, dy, rot), dx + REACH, dy + REACH, rot, 0


def next_interactions(wins, world) -> list[list[tuple[int, int, int]]]:
    """Per window and agent, (kind + 1, object type id, receptacle type id) of the agent's
    next interaction from that window on (zeros when none is left)."""
    n = len(wins[0].subgoals) if wins else 0
    out = [[(0, 0, 0)] * n for _ in wins]
    held = [0] * n  # type id each agent will carry when that interaction comes
    upcoming: list[tuple[int, int, int]] = [(0, 0, 0)] * n
    for w in range(len(wins) - 1, -1, -1):
        for a, sub in enumerate(wins[w].subgoals):
            if sub is not None and sub.kind == "act":
                target = TYPE_IDS[world.types[sub.target]]
                upcoming[a] = (sub.interaction + 1, target, 0)
            out[w][a] = upcoming[a]
    # fill the carried object of put/process interactions walking forwards
    for w, win in enumerate(wins):
        for a, sub in enumerate(win.subgoals):
            kind, target, _ = out[w][a]
            if kind > 1:
                out[w][a] = (kind, held[a], target)
            if sub is not None and sub.kind == "act":
                held[a] = TYPE_IDS[world.types[sub.target]] if sub.interaction == 0 else 0
    return out


__all__ = [
    "Subgoal",
    "Window",
    "egocentric",
    "expert_poses",
    "next_interactions",
    "subgoal_index",
    "windows",
    "within_reach",
]
