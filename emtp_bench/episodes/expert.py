"""The full-knowledge multi-agent expert.

1. **Allocation (exact, ignoring collisions).** Each target object's chain (pick, act,
   [put]) goes to one agent, and an agent may do several chains in any order; a chain
   ending in heat, cool or clean is followed by a park (PutObject on a receptacle that
   accepts the object) before the agent's next chain. Every allocation is costed with the
   joint cost fields of each agent's chain order (:mod:`emtp_bench.episodes.routes`), and
   the best minimises the makespan (joint steps until the goal holds), then the total
   number of actions, then the allocation tuple (:mod:`emtp_bench.episodes.allocation`).
2. **Paths.** Each agent follows its route's fields greedily (shortest paths over
   (cell, heading) states); agents with nothing to do send ``Stop`` at once, finished
   agents send ``Stop`` at the next step. The makespan of the best allocation's
   independent paths is the collision-ignoring lower bound.
3. **Collisions.** If replaying the independent plan in the simulator makes any action
   fail, the plan is rebuilt by prioritized planning in space and time
   (:mod:`emtp_bench.episodes.spacetime`), trying every priority order of the moving
   agents, and over every allocation whose independent key ``(makespan, total)`` is below
   the best collision-free plan found (at most ``REPAIR_LIMIT`` repairs, so an episode
   where every allocation collides stays cheap). ``L`` is the makespan of the
   collision-free plan.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

from emtp_bench.episodes.allocation import Allocation, allocations
from emtp_bench.episodes.chains import Chain
from emtp_bench.episodes.paths import ExpertError, descend
from emtp_bench.episodes.routes import Routes
from emtp_bench.episodes.spacetime import Reservations, plan_agent
from emtp_bench.sim.actions import (
    MOVE_AHEAD,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    STOP,
    WAIT,
    Action,
)
from emtp_bench.sim.episode import ReplayResult, replay
from emtp_bench.sim.goals import Goal
from emtp_bench.sim.world import World

HORIZON_SLACK = 60  # extra joint steps the space-time search may use beyond the lower bound
REPAIR_LIMIT = 32  # allocations whose collision repair is tried before giving up
#: one agent's space-time plan: its actions, its cells over time, its actions but Wait
Planned = tuple[tuple[Action, ...], tuple[int, ...], int]


@dataclass(frozen=True)
class ExpertPlan:
    """Per-agent action lists (before Stop padding), the allocation and the figures."""

    per_agent: tuple[tuple[Action, ...], ...]
    allocation: tuple[tuple[int, ...], ...]  # chain indices per agent, in execution order
    makespan: int  # L
    lower_bound: int
    total_actions: int  # actions other than Wait and Stop
    #: the simulator's replay of the plan (goal first holding at the makespan, no failed
    #: action), kept by :func:`plan_episode` so the plan is replayed once
    replayed: ReplayResult | None = field(default=None, compare=False, repr=False)

    def joint_actions(self) -> list[tuple[Action | None, ...]]:
        """Joint steps until the makespan: idle or finished agents Stop, then null."""
        n = len(self.per_agent)
        steps = []
        for t in range(self.makespan):
            joint: list[Action | None] = []
            for a in range(n):
                own = self.per_agent[a]
                if t < len(own):
                    joint.append(own[t])
                elif t == len(own):
                    joint.append(Action(STOP))
                else:
                    joint.append(None)
            steps.append(tuple(joint))
        return steps


def _independent(world: World, routes: Routes, starts: Sequence[int], allocation: Allocation):
    """Each agent's actions along its route's fields (shortest paths, no collisions)."""
    per_agent = []
    for agent, order in enumerate(allocation):
        actions = descend(world, routes.route(order), starts[agent])[0] if order else []
        per_agent.append(tuple(actions))
    return per_agent


def _count(per_agent) -> int:
    return sum(1 for acts in per_agent for a in acts if a.code not in (WAIT, STOP))


def _tracks_collide(world: World, starts: Sequence[int], plan: ExpertPlan) -> bool:
    """Whether the plan's cells over time, each action assumed to succeed, break the
    simulator's collision rule within its makespan (joint steps).

    At the first step where they do, the replay either failed an action before or has
    every agent on its assumed cell, so the MoveAhead there fails (its target cell was
    occupied at the start of the step or is another mover's target): a plan this rejects
    cannot replay cleanly. Finished and idle agents stay on their last cell."""
    span = plan.makespan
    tracks = []
    for a, own in enumerate(plan.per_agent):
        cells = _track(world, starts[a], own[:span])
        if -1 in cells:
            return True  # a MoveAhead into a cell that is not navigable
        tracks.append(cells + [cells[-1]] * (span + 1 - len(cells)))
    n = len(tracks)
    for a in range(n):
        mine = tracks[a]
        others = [tracks[b] for b in range(n) if b != a]
        for t in range(span):
            nxt = mine[t + 1]
            if nxt != mine[t]:
                for other in others:
                    if other[t] == nxt or other[t + 1] == nxt:
                        return True
    return False


def _replays_cleanly(world: World, starts, plan: ExpertPlan, goal: Goal) -> ReplayResult | None:
    """The plan's replay if in the simulator every action succeeds and the goal first
    holds at exactly its makespan, else None."""
    poses = [world.decode(s) for s in starts]
    result = replay(world, poses, plan.joint_actions(), goal, plan.makespan + 1)
    clean = result.success and result.success_step == plan.makespan
    return result if clean and result.failed_actions == 0 else None


def _prioritized(
    world: World,
    routes: Routes,
    starts: Sequence[int],
    allocation: Allocation,
    lower: int,
    above: tuple[int, int] | None = None,
) -> ExpertPlan | None:
    """The best plan over every priority order of the moving agents (fewest joint steps,
    then fewest actions); ``None`` if no order yields one within the horizon.

    With ``above`` (joint steps, actions), an order is given up as soon as it cannot end
    below it: the result is the same whenever the best plan is below ``above``.

    An agent's plan depends only on the agents planned before it, in their order, so each
    prefix of the priority orders is planned once (the orders share their first agents);
    a plan also depends only on the agent's start and chain order, the cells over time of
    the agents before it and the horizon, so it is remembered under those in
    ``routes.plans`` for the task's other allocations and episodes."""
    movers = [a for a, order in enumerate(allocation) if order]
    idle = [a for a, order in enumerate(allocation) if not order]
    idle_tracks = tuple((starts[a] >> 2,) for a in idle)
    horizon = lower + HORIZON_SLACK
    planned: dict[tuple[int, ...], Planned | None] = {}

    def plan_last(prefix: tuple[int, ...]) -> Planned | None:
        """(actions, cells over time, action count) of ``prefix[-1]`` after the agents
        before it."""
        if prefix not in planned:
            tracks = idle_tracks + tuple(planned[prefix[:k]][1] for k in range(1, len(prefix)))
            a = prefix[-1]
            planned[prefix] = _plan_one(world, routes, starts[a], allocation[a], tracks, horizon)
        return planned[prefix]

    best = None
    floor = {a: routes.cost(allocation[a], starts[a]) for a in movers}
    for priority in itertools.permutations(movers):
        per_agent: list[tuple[Action, ...]] = [()] * len(starts)
        # what an order must end below: the best order so far, and ``above``
        kept = None if best is None else (best.makespan, best.total_actions)
        bound = min((b for b in (above, kept) if b is not None), default=None)
        span = actions = 0  # joint steps and actions of the agents planned so far
        rest = sum(floor.values())  # fewest actions of the agents not planned yet
        for k, a in enumerate(priority):
            found = plan_last(priority[: k + 1])
            if found is None:
                break
            per_agent[a] = found[0]
            span = max(span, len(found[0]))
            actions += found[2]
            rest -= floor[a]
            if bound is not None and _cannot_beat(
                span, actions, rest, priority[k + 1 :], floor, bound
            ):
                break
        else:  # every agent of this order has a plan
            plan = ExpertPlan(tuple(per_agent), allocation, span, lower, actions)
            if best is None or _beats(plan, best):
                best = plan
    return best


def _cannot_beat(
    span: int, actions: int, rest: int, later, floor: dict, best: tuple[int, int]
) -> bool:
    """Whether an order whose first agents take ``span`` joint steps and ``actions``
    actions, with agents ``later`` still to plan, must end at or above ``best`` (joint
    steps, actions): each later agent takes at least its route's cost ``floor[a]`` in
    steps and in actions (its actions but Wait are a route through its stages)."""
    low_span = max([span, *(floor[a] for a in later)])
    return (low_span, actions + rest) >= best


def _plan_one(
    world: World,
    routes: Routes,
    start: int,
    order: tuple[int, ...],
    tracks: tuple[tuple[int, ...], ...],
    horizon: int,
) -> Planned | None:
    """(actions, cells over time, actions other than Wait) of the agent at ``start`` doing
    ``order`` while the cells over time ``tracks`` are held, within ``horizon`` joint steps
    (``None``: no plan); remembered in ``routes.plans``."""
    plans = routes.plans
    key = (start, order, tracks, horizon)
    if key in plans:
        return plans[key]
    reserved = Reservations(world.grid.n_cells)
    for track in tracks:
        reserved.add(list(track))
    try:
        actions = plan_agent(world, start, routes.route(order).stages, reserved, horizon)
    except ExpertError:
        found = None
    else:
        found = (tuple(actions), tuple(_track(world, start, actions)), _count([actions]))
    plans[key] = found
    return found


def _track(world: World, start: int, actions: Sequence[Action]) -> list[int]:
    """The agent's cell at each time 0..len(actions) (moves are collision-free here)."""
    state = start
    cells = [state >> 2]
    for a in actions:
        if a.code == MOVE_AHEAD:
            state = world.ahead[state]
        elif a.code == ROTATE_LEFT:
            state = world.left[state]
        elif a.code == ROTATE_RIGHT:
            state = world.right[state]
        cells.append(state >> 2)
    return cells


def _beats(plan: ExpertPlan, best: ExpertPlan) -> bool:
    """Whether ``plan`` has fewer joint steps than ``best``, or as many and fewer actions."""
    return (plan.makespan, plan.total_actions) < (best.makespan, best.total_actions)


def plan_episode(
    world: World,
    chains: Sequence[Chain],
    starts: Sequence[int],
    goal: Goal,
    routes: Routes | None = None,
) -> ExpertPlan:
    """The expert's collision-free plan for agents at ``starts`` (navigation state ids).

    ``routes`` (built from ``chains``) may be shared by the episodes of one task."""
    routes = routes if routes is not None else Routes(world, chains)
    best: ExpertPlan | None = None
    lower = None
    repairs = 0
    for makespan, total, allocation in allocations(routes, starts):
        if lower is None:
            lower = makespan
        if best is not None and (makespan, total) >= (best.makespan, best.total_actions):
            break
        per_agent = _independent(world, routes, starts, allocation)
        plan = ExpertPlan(tuple(per_agent), allocation, makespan, makespan, total)
        collides = _tracks_collide(world, starts, plan)
        replayed = None if collides else _replays_cleanly(world, starts, plan, goal)
        if replayed is None:
            if repairs == REPAIR_LIMIT:
                break
            repairs += 1
            above = None if best is None else (best.makespan, best.total_actions)
            repaired = _prioritized(world, routes, starts, allocation, makespan, above)
            if repaired is None or (best is not None and not _beats(repaired, best)):
                continue  # not kept whatever its replay shows
            replayed = _replays_cleanly(world, starts, repaired, goal)
            if replayed is None:
                continue
            plan = repaired
        plan = dataclasses.replace(plan, replayed=replayed)
        if best is None or _beats(plan, best):
            best = plan
    if lower is None:
        raise ExpertError("some target cannot be reached from any agent")
    if best is None:
        raise ExpertError("no collision-free plan found")
    return ExpertPlan(
        best.per_agent, best.allocation, best.makespan, lower, best.total_actions, best.replayed
    )
