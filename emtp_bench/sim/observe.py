"""Observations (docs/rules.md, "Observations"): pose, held object, last result, and the
instances within 4 m, inside the 90-degree field of view and not behind a wall."""

from __future__ import annotations

from typing import Any

import numpy as np

from emtp_bench.sim.state import WorldState
from emtp_bench.sim.world import World, anchor, moved_anchors


def visible_mask(world: World, state: WorldState, agent: int) -> np.ndarray:
    """(n_objects,) bool: instances agent ``agent`` observes in ``state`` (carried objects
    are not listed; a moved object is seen where it now rests)."""
    row = world.visibility[state.agents[agent].pose]
    moved = moved_anchors(state)
    if not moved:
        return row
    mask = row.copy()
    for k, a in moved.items():
        mask[k] = False if a is None else row[a]
    return mask


def observation(
    world: World, state: WorldState, agent: int, last_result: str | None
) -> dict[str, Any]:
    """A plain-data observation (ids, types, positions in metres)."""
    a = state.agents[agent]
    i, j, heading = world.grid.decode(a.pose)
    visible = []
    for k in np.flatnonzero(visible_mask(world, state, agent)):
        o = world.scene.objects[anchor(state, int(k))]  # visible objects are not carried
        visible.append(
            {"object_id": world.object_ids[k], "type": world.types[k], "x": o.x, "y": o.y, "z": o.z}
        )
    return {
        "pose": (int(i), int(j), int(heading)),
        "held": None if a.held < 0 else world.object_ids[a.held],
        "last_result": last_result,
        "visible": visible,
    }
