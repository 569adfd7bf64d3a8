"""Agent start poses (docs/tasks_and_episodes.md, "Episodes").

Agents start on navigable cells pairwise more than ``agent_gap`` apart (cell centres), each
more than ``target_gap`` horizontally from every instance of a target type, on a cell from
which every chain can be done. The target types are the task's objects, **every accepted
receptacle type** of the implicit slot (the goal and the expert accept any of them, so an
agent next to a lower-graded accepted receptacle would start next to an answer) and the
explicit put receptacle. Easy (a single room): anywhere in the room. Hard (a house): only
in rooms holding no instance of a target object type. Headings are drawn from the four
headings. Seeded.

The gaps follow :data:`LEVELS`: level 0 is the rule of the benchmark (1 m and 1 m); an
episode that cannot be placed at one level is placed at the next, which first relaxes the
distance to targets, then the distance between agents, down to the floor of 0.5 m each
(two cells: agents never start side by side, nor beside a target). The level is stored
with the episode (``placement_level``). Small rooms (bathrooms of 25-30 cells) need it.
At each level the search is exact: a greedy pass over a seeded shuffle of the candidate
cells, then, if that fails, a depth-first search over the same order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from emtp_bench.nav.paths import UNREACHABLE
from emtp_bench.scenes.model import GRID
from emtp_bench.sim.world import World
from emtp_bench.tasks.spec import TaskSpec

#: (agent_gap, target_gap) in metres per placement level; 0 is the strict rule
LEVELS: tuple[tuple[float, float], ...] = (
    (1.0, 1.0),
    (1.0, 0.75),
    (1.0, 0.5),
    (0.75, 0.5),
    (0.5, 0.5),
)
MIN_AGENT_GAP, MIN_TARGET_GAP = LEVELS[0]  # metres


@dataclass(frozen=True)
class Placement:
    starts: tuple[int, ...]  # navigation state ids
    level: int  # index into LEVELS


def target_types(spec: TaskSpec) -> set[str]:
    """Types agents keep away from: the objects, every accepted type, the put receptacle."""
    types = set(spec.objects) | set(spec.accepted_receptacles)
    if spec.put_receptacle:
        types.add(spec.put_receptacle)
    return types


def candidate_cells(
    world: World,
    spec: TaskSpec,
    chain_costs: Sequence[np.ndarray],
    hard: bool,
    target_gap: float = MIN_TARGET_GAP,
) -> np.ndarray:
    """Cell indices where an agent may start; ``chain_costs[c][state]`` is the cost of
    doing chain ``c`` alone from ``state``."""
    scene = world.scene
    cells = world.grid.cells.astype(np.float64) * GRID
    types = target_types(spec)
    ok = np.ones(len(cells), dtype=bool)
    for o in scene.objects:
        if o.type in types:
            d = np.hypot(cells[:, 0] - o.x, cells[:, 1] - o.z)
            ok &= d > target_gap
    for cost in chain_costs:
        ok &= cost.reshape(-1, 4).min(axis=1) < UNREACHABLE
    if hard:
        target_rooms = {o.room for o in scene.objects if o.type in spec.objects}
        room_of_cell = np.asarray(scene.cell_room)
        ok &= ~np.isin(room_of_cell, sorted(target_rooms))
    return np.flatnonzero(ok)


def _spread(centres: np.ndarray, order: np.ndarray, n: int, gap: float) -> list[int] | None:
    """``n`` cells of ``order`` pairwise more than ``gap`` apart: the greedy pick over
    ``order`` if it succeeds, else the first set found depth-first in that order (with
    ``C`` candidates: an ``C x C`` distance table and at most ``C ** (n - 1)`` masks).
    ``centres``: (cells, 2) metres."""
    points = centres[order]
    picked = _greedy(points, n, gap)
    if picked is not None:
        return [int(order[k]) for k in picked]
    found = _depth_first(points, n, gap)
    return None if found is None else [int(order[k]) for k in found]


def _greedy(points: np.ndarray, n: int, gap: float) -> list[int] | None:
    """Indices of the first ``n`` points (metres), in order, each more than ``gap`` from
    those taken before it; None if fewer remain."""
    allowed = np.ones(len(points), dtype=bool)
    picked: list[int] = []
    k = 0
    while len(picked) < n:
        rest = np.flatnonzero(allowed[k:])
        if not rest.size:
            return None
        k += int(rest[0])
        picked.append(k)
        allowed &= np.hypot(points[:, 0] - points[k, 0], points[:, 1] - points[k, 1]) > gap
        k += 1
    return picked


def _depth_first(points: np.ndarray, n: int, gap: float) -> list[int] | None:
    """The first ``n`` indices of ``points`` (metres) pairwise more than ``gap`` apart in
    depth-first order, or None."""
    diff = points[:, None, :] - points[None, :, :]
    far = np.hypot(diff[..., 0], diff[..., 1]) > gap
    later = np.triu(np.ones((len(points), len(points)), dtype=bool), 1)

    def search(allowed: np.ndarray, picked: list[int]) -> list[int] | None:
        if len(picked) == n:
            return picked
        if np.count_nonzero(allowed) < n - len(picked):
            return None
        for k in np.flatnonzero(allowed):
            found = search(allowed & far[k] & later[k], [*picked, int(k)])
            if found is not None:
                return found
        return None

    return search(np.ones(len(points), dtype=bool), [])


def _spread_reference(
    centres: np.ndarray, order: np.ndarray, n: int, gap: float
) -> list[int] | None:
    """:func:`_spread` with the greedy pick tested pair by pair (the plain definition)."""
    chosen: list[int] = []
    for cell in order:
        if all(np.hypot(*(centres[cell] - centres[o])) > gap for o in chosen):
            chosen.append(int(cell))
            if len(chosen) == n:
                return chosen
    found = _depth_first(centres[order], n, gap)
    return None if found is None else [int(order[k]) for k in found]


def place_agents(
    world: World, candidates: np.ndarray, n_agents: int, rng: np.random.Generator, gap: float
) -> list[int] | None:
    """Start navigation states for ``n_agents`` on ``candidates`` pairwise more than
    ``gap`` m apart, or ``None`` if there are none."""
    if len(candidates) < n_agents:
        return None
    order = rng.permutation(candidates)
    centres = world.grid.cells.astype(np.float64) * GRID
    chosen = _spread(centres, order, n_agents, gap)
    if chosen is None:
        return None
    headings = rng.integers(0, 4, size=n_agents)
    return [cell * 4 + int(h) for cell, h in zip(chosen, headings, strict=True)]


def placer(
    world: World, spec: TaskSpec, chain_costs: Sequence[np.ndarray], hard: bool
) -> Callable[[int, np.random.Generator], Placement | None]:
    """``place(n_agents, rng)``: the first level of :data:`LEVELS` where agents can be
    placed, with their starts (``None`` if none can). Candidate cells are computed once
    per target gap."""
    candidates: dict[float, np.ndarray] = {}

    def place(n_agents: int, rng: np.random.Generator) -> Placement | None:
        for level, (agent_gap, target_gap) in enumerate(LEVELS):
            if target_gap not in candidates:
                candidates[target_gap] = candidate_cells(world, spec, chain_costs, hard, target_gap)
            starts = place_agents(world, candidates[target_gap], n_agents, rng, agent_gap)
            if starts is not None:
                return Placement(tuple(starts), level)
        return None

    return place
