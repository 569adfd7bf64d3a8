"""Rebuild the 120 AI2-THOR floor plans from ALFRED's data at the semantic level.

Per floor plan:

* navigable cells: ``gen/layouts/FloorPlanN-layout.npy``;
* static receptacle instances: the ids in ``FloorPlanN-openable.json`` (with the recorded
  pose) and every non-pickupable receptacle id named by a plan step of any trajectory
  (PutObject's receptacle, the appliance of HeatObject/CoolObject/CleanObject), each with
  the ``GotoLocation`` pose that preceded the interaction as a recorded pose;
* pickupable objects: the ``object_poses`` of one trajectory, chosen deterministically as
  the one placing the most distinct types (ties: the smallest path). Each lies in or on
  the static receptacle that :func:`emtp_bench.scenes.support.supporting` finds from the
  positions (height within the type's assumed extent, horizontal distance within its
  footprint radius), or on none;
* interaction poses by geometry (:mod:`emtp_bench.scenes.geometry`) plus recorded poses.

The navigable cells are exactly the layout's; ten layouts are not 4-connected (small islands
one to three cells away from the rest). They are kept as they are and the coverage report
gives the number of components, so that episodes can keep agents and targets together.

Floor plans whose trajectories carry no plans (ALFRED's unseen test scenes) get no ids for
non-openable receptacles; the coverage report lists what is missing rather than inventing it.
"""

from __future__ import annotations

import contextlib
import gc
from collections import defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from emtp_bench.alfred.checkout import AlfredCheckout
from emtp_bench.alfred.layouts import FloorPlanLayout, read_layout
from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.alfred.reader import iter_trajectories
from emtp_bench.alfred.traj import Trajectory
from emtp_bench.errors import AlfredError
from emtp_bench.kb.vocab import OPENABLE, PICKUPABLE, RECEPTACLES, type_of_id
from emtp_bench.records.scene import CoverageRow
from emtp_bench.scenes.footprint import footprint_cells
from emtp_bench.scenes.geometry import with_interaction_poses
from emtp_bench.scenes.model import GRID, ObjectInstance, Pose, Room, Scene, format_object_id
from emtp_bench.scenes.support import Receptacle, supporting


@dataclass
class _ReceptacleSeen:
    object_id: str
    recorded: set[Pose] = field(default_factory=set)


def _id_position(object_id: str) -> tuple[float, float, float]:
    parts = object_id.split("|")
    return float(parts[1]), float(parts[2]), float(parts[3])


def _pose_from_location(location) -> Pose:
    x, z, rotation, _horizon = location
    return Pose(round(x / GRID), round(z / GRID), int(rotation) % 360)


def collect_receptacles(
    layout: FloorPlanLayout, trajectories: list[Trajectory]
) -> dict[str, _ReceptacleSeen]:
    """Static receptacle ids with their recorded poses (openable.json, GotoLocation targets).

    Movable receptacles (Bowl, Mug, Pot ...) move between trajectories; they come from the
    chosen trajectory's object_poses instead.
    """
    seen: dict[str, _ReceptacleSeen] = {}
    for object_id, pose in layout.openable.items():
        entry = seen.setdefault(object_id, _ReceptacleSeen(object_id))
        entry.recorded.add(_pose_from_location(pose))
    for traj in trajectories:
        for step in traj.plan or ():
            if step.receptacle_id and step.receptacle_id.count("|") == 4:
                whole = "|".join(step.receptacle_id.split("|")[:4])  # Sink of a SinkBasin
                seen.setdefault(whole, _ReceptacleSeen(whole))
    for traj in trajectories:
        last_goto = None
        for step in traj.plan or ():
            if step.location is not None:
                last_goto = _pose_from_location(step.location)
                continue
            if step.receptacle_id and type_of_id(step.receptacle_id).name not in PICKUPABLE:
                entry = seen.setdefault(step.receptacle_id, _ReceptacleSeen(step.receptacle_id))
                if last_goto is not None:
                    entry.recorded.add(last_goto)
    return seen


def choose_pose_trajectory(trajectories: list[Trajectory]) -> Trajectory | None:
    """The trajectory whose object_poses place the most distinct types (ties: smallest path)."""
    if not trajectories:
        return None
    return min(
        trajectories, key=lambda t: (-len({p.type.base for p in t.scene.object_poses}), t.path)
    )


def build_floor_plan(
    layout: FloorPlanLayout, trajectories: list[Trajectory]
) -> tuple[Scene, CoverageRow]:
    """The scene of one floor plan and its coverage report."""
    receptacles = collect_receptacles(layout, trajectories)
    objects: dict[str, ObjectInstance] = {}
    static: list[Receptacle] = []
    for rid in sorted(receptacles):
        otype = type_of_id(rid).name
        x, y, z = _id_position(rid)
        objects[rid] = ObjectInstance(
            object_id=rid,
            type=otype,
            x=x,
            y=y,
            z=z,
            pickupable=otype in PICKUPABLE,
            receptacle=otype in RECEPTACLES,
            openable=otype in OPENABLE,
            parent=None,
            room=0,
            recorded_poses=tuple(sorted(receptacles[rid].recorded)),
        )
        if otype not in PICKUPABLE:
            static.append(Receptacle(rid, otype, x, y, z))
    chosen = choose_pose_trajectory(trajectories)
    picked_goto: dict[str, set[Pose]] = defaultdict(set)
    if chosen is not None:
        last_goto = None
        for step in chosen.plan or ():
            if step.location is not None:
                last_goto = _pose_from_location(step.location)
            elif step.planner_action == "PickupObject" and step.target_id and last_goto:
                picked_goto["|".join(step.target_id.split("|")[:4])].add(last_goto)
        for pose in chosen.scene.object_poses:
            otype = pose.type.base
            oid = format_object_id(otype, pose.x, pose.y, pose.z)
            if oid in objects:
                continue
            objects[oid] = ObjectInstance(
                object_id=oid,
                type=otype,
                x=pose.x,
                y=pose.y,
                z=pose.z,
                pickupable=True,
                receptacle=otype in RECEPTACLES,
                openable=otype in OPENABLE,
                parent=supporting(pose.x, pose.y, pose.z, static),
                room=0,
                recorded_poses=tuple(sorted(picked_goto.get(oid, ()))),
            )
    cells = np.rint(layout.reachable / GRID).astype(np.int32)
    cells = np.unique(cells, axis=0)
    instance_cells = np.array([o.cell for o in objects.values()], dtype=np.int32).reshape(-1, 2)
    footprint = footprint_cells(cells, instance_cells)
    scene = Scene(
        scene_id=layout.name,
        kind=layout.room_kind,
        source="ai2thor",
        cells=cells,
        cell_room=np.zeros(len(cells), dtype=np.int16),
        footprint=footprint,
        footprint_room=np.zeros(len(footprint), dtype=np.int16),
        rooms=(Room(0, layout.room_kind, layout.room_kind),),
        objects=tuple(objects[k] for k in sorted(objects)),
    )
    scene = with_interaction_poses(scene)
    listed = sorted(set(layout.object_types))
    built = sorted(scene.types())
    coverage = CoverageRow(
        scene_id=layout.name,
        trajectories=len(trajectories),
        pose_trajectory=None if chosen is None else chosen.task_id,
        listed_types=listed,
        reconstructed_types=built,
        missing_types=sorted(set(listed) - set(built)),
        instances=len(scene.objects),
        unreachable=len(scene.unreachable),
        components=int(scene.nav_grid.components().max()) + 1 if scene.n_cells else 0,
    )
    return scene, coverage


Progress = Callable[[str, int, int], None]


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """The cyclic garbage collector off for the block (it would scan the growing records
    again and again while the trajectories are read)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def import_floor_plans(
    alfred,
    policy: BadInputPolicy,
    floor_plans: list[int] | None = None,
    progress: Progress | None = None,
) -> tuple[list[Scene], list[CoverageRow]]:
    """Import floor plans (default: every layout present) from an ALFRED checkout."""
    checkout = AlfredCheckout(alfred)
    numbers = checkout.floor_plans() if floor_plans is None else list(floor_plans)
    if not numbers:
        raise AlfredError(checkout.layout_dir, None, "FloorPlanN-layout.npy files", "none found")
    by_plan: dict[str, list[Trajectory]] = defaultdict(list)
    splits = checkout.available_splits()
    with _collector_paused():  # the records only grow here; they hold no cycles to free
        for traj in iter_trajectories(checkout, splits, policy):
            by_plan[traj.scene.floor_plan].append(traj)
    scenes, coverage = [], []
    for number in numbers:
        layout = read_layout(checkout, number)
        trajectories = by_plan.get(layout.name, [])
        if not trajectories:
            raise AlfredError(
                checkout.json_dir,
                None,
                f"at least one trajectory of {layout.name}",
                "none in any split",
            )
        scene, cov = build_floor_plan(layout, trajectories)
        scenes.append(scene)
        coverage.append(cov)
        if progress:
            progress("floor plans", 1, len(numbers))
    return scenes, coverage
