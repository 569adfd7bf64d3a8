"""A hand-made built split: one corridor kitchen and a few episodes with known answers.

The corridor runs along +z over cells (0, 0) .. (0, 11) (x = 0, z = 0 .. 2.75 m). A
CounterTop at z = 1.5 m holds a Bread; a Microwave stands at z = 2.75 m beside the
corridor's end; a Fridge at z = 0 m. The hand-written optimal plan of episode
``heat-bread`` for one agent starting at (0, 0) facing +z:

* the Bread (z 1.5) is within 1.5 m from z >= 0 facing +z: pick it up at once (1 action);
* the Microwave at (0.5, 2.75) is within 1.5 m and 45 degrees from cells with
  z >= 2.0 facing +z (dx 0.5 <= dz): move 8 cells (8 actions), heat (1 action).

So L = 10: PickupObject, MoveAhead x 8, HeatObject.
"""

from __future__ import annotations

from pathlib import Path

from sim_scenes import make_scene, obj, rect

from emtp_bench.io.parquet import write_records
from emtp_bench.records.episode import EpisodeRow
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.store import write_scenes
from emtp_bench.sim.goals import Clause, Goal
from emtp_bench.sim.rules import Rules

BREAD = "Bread|+00.00|+00.95|+01.50"
COUNTER = "CounterTop|+00.00|+00.90|+01.50"
MICROWAVE = "Microwave|+00.50|+01.10|+02.75"
FRIDGE = "Fridge|+00.50|+01.00|+00.00"
OPTIMAL = [f"PickupObject {BREAD}"] + ["MoveAhead"] * 8 + [f"HeatObject {MICROWAVE}"]

RULES = Rules(
    frozenset({("CounterTop", "Bread"), ("Microwave", "Bread"), ("Fridge", "Bread")}),
)


def corridor_scene() -> Scene:
    counter = obj("CounterTop", 0.0, 1.5, receptacle=True)
    objects = (
        obj("Bread", 0.0, 1.5, y=0.95, pickupable=True, parent=counter),
        counter,
        obj("Microwave", 0.5, 2.75, y=1.1, receptacle=True, openable=True),
        obj("Fridge", 0.5, 0.0, y=1.0, receptacle=True, openable=True),
    )
    cells = [(0, j) for j in range(12)]
    return make_scene("corridor-kitchen", cells, rect(-1, 2, -1, 12), objects)


def heat_goal(receptacles=("Microwave",)) -> Goal:
    return Goal((Clause(0, "processed", "Bread", tuple(receptacles), "heat"),))


def episode_row(
    episode_id: str, starts, expert_steps: int, max_steps: int = 40, **kw
) -> EpisodeRow:
    goal = heat_goal()
    defaults = dict(
        episode_id=episode_id,
        task_id="task-heat-bread",
        scene_id="corridor-kitchen",
        split="test_unseen",
        setting="easy",
        task_type="I",
        mask_level=0,
        removed_objects=[],
        instruction="Heat the bread.",
        n_agents=len(starts),
        starts=[{"i": i, "j": j, "heading": h} for i, j, h in starts],
        goal=goal.to_dict(),
        lenient_goal=heat_goal(("Microwave", "StoveBurner")).to_dict(),
        max_steps=max_steps,
        expert_steps=expert_steps,
        expert_lower_bound=expert_steps,
        expert_actions=expert_steps,
    )
    defaults.update(kw)
    return EpisodeRow(**defaults)


def build_split(root: Path, rows: list[EpisodeRow] | None = None) -> Path:
    """Write ``root/scenes.parquet``, ``root/rules.json`` and ``root/test_unseen/``."""
    rows = rows or [episode_row("heat-bread", [(0, 0, 0)], len(OPTIMAL))]
    root.mkdir(parents=True, exist_ok=True)
    write_scenes([corridor_scene()], root / "scenes.parquet")
    (root / "rules.json").write_text(RULES.to_json())
    split = root / "test_unseen"
    split.mkdir(exist_ok=True)
    write_records(EpisodeRow, rows, split / "episodes.parquet")
    return split
