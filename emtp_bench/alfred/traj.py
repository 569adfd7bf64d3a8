"""Typed records of one ALFRED ``traj_data.json`` and the parser that builds them.

Both published forms are accepted: the full file (with ``images`` and
``plan.low_actions``) and the stripped one (without them). Files of the two test splits
carry no ``task_type``, ``pddl_params`` or ``plan``; those fields are then ``None``.

The parser raises :class:`~emtp_bench.errors.AlfredError` naming the file and the field for
anything that makes the whole file unusable, and reports element-level problems (one bad
annotation, one object pose of an unknown type) through a callback so the reader's
bad-input policy can count them.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from emtp_bench.errors import AlfredError, UnknownNameError
from emtp_bench.kb.vocab import ObjectName, normalize_type, type_of_id

Pose = tuple[float, float, int, int]  # x (m), z (m), rotation (deg), horizon (deg)
DropFn = Callable[[str, AlfredError], None]
_LOCATION_RE = re.compile(r"^loc\|-?\d{1,6}\|-?\d{1,6}\|-?\d{1,6}\|-?\d{1,6}$")
#: ``got`` text of an error about an absent field (the drop reason keys on it).
MISSING = "nothing (field missing)"


@dataclass(frozen=True)
class ObjectPose:
    """A pickupable object's position at the start of a trajectory (metres)."""

    object_name: str
    type: ObjectName
    x: float
    y: float
    z: float


@dataclass(frozen=True)
class SceneInfo:
    floor_plan: str
    scene_num: int
    init_pose: Pose
    object_poses: tuple[ObjectPose, ...]


@dataclass(frozen=True)
class PddlParams:
    object_target: ObjectName
    parent_target: str | None
    mrecep_target: str | None
    toggle_target: str | None
    object_sliced: bool


@dataclass(frozen=True)
class HighStep:
    """One high-level plan step (``plan.high_pddl[i]``).

    ``target_id`` is the instance acted on (picked, put, sliced, cleaned, toggled);
    ``receptacle_id``/``receptacle_type`` is where it goes (PutObject) or the appliance
    that processes the held object (HeatObject, CoolObject, CleanObject). ``location`` is
    the pose of a GotoLocation, converted from grid units to metres and degrees.
    """

    high_idx: int
    action: str
    args: tuple[str, ...]
    planner_action: str
    target_id: str | None
    receptacle_id: str | None
    receptacle_type: str | None
    location: Pose | None


@dataclass(frozen=True)
class Annotation:
    task_desc: str
    high_descs: tuple[str, ...]


@dataclass(frozen=True)
class Trajectory:
    split: str
    path: str
    task_id: str
    form: str  # "full" (images and low_actions present) or "stripped"
    task_type: str | None
    scene: SceneInfo
    pddl: PddlParams | None
    plan: tuple[HighStep, ...] | None
    annotations: tuple[Annotation, ...]


def _describe(value: Any) -> str:
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _field(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


@functools.lru_cache(maxsize=4096)
def _known_type(name: str) -> ObjectName | None:
    """:func:`normalize_type` of ``name``, or None for a name that is not a type."""
    try:
        return normalize_type(name)
    except UnknownNameError:
        return None


def _object_pose(raw: Any) -> ObjectPose | None:
    """The pose of ``raw`` when it is well formed with float coordinates and a known type;
    None otherwise (the checked reading then names the problem)."""
    if type(raw) is not dict:
        return None
    name = raw.get("objectName")
    position = raw.get("position")
    if type(name) is not str or type(position) is not dict:
        return None
    x, y, z = position.get("x"), position.get("y"), position.get("z")
    if type(x) is not float or type(y) is not float or type(z) is not float:
        return None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        return None
    otype = _known_type(name.split("_")[0])
    return None if otype is None else ObjectPose(name, otype, x, y, z)


class _Fields:
    """Typed access to a JSON object that raises AlfredError naming the field."""

    def __init__(self, path: str):
        self.path = path

    def get(self, obj: Any, key: str, kind: type | tuple[type, ...], where: str, expected: str):
        if not isinstance(obj, dict):
            raise AlfredError(self.path, where or "<root>", "a JSON object", _describe(obj))
        if key not in obj:
            raise AlfredError(self.path, _field(where, key), expected, MISSING)
        value = obj[key]
        if kind is float or kind == (int, float):
            if type(value) is float and math.isfinite(value):
                return value
            return self.number(value, _field(where, key), expected, integral=kind is not float)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise AlfredError(self.path, _field(where, key), expected, _describe(value))
        return value

    def number(self, value: Any, name: str, expected: str, integral: bool = False) -> float:
        """A finite number (NaN, infinities and overflowing literals are rejected)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise AlfredError(self.path, name, expected, _describe(value))
        try:
            number = float(value)
        except OverflowError:
            raise AlfredError(
                self.path, name, f"{expected} (finite)", "a number too large"
            ) from None
        if not math.isfinite(number):
            raise AlfredError(self.path, name, f"{expected} (finite)", repr(value))
        return number

    def object_type(self, name: str, field: str) -> ObjectName:
        known = _known_type(name)
        if known is not None:
            return known
        try:
            return normalize_type(name)
        except UnknownNameError as exc:
            raise AlfredError(
                self.path, field, "an AI2-THOR object type", f"'{name}' ({exc})"
            ) from None

    def id_type(self, object_id: str, field: str) -> ObjectName:
        try:
            return type_of_id(object_id)
        except ValueError:
            raise AlfredError(
                self.path, field, "an object id 'Type|x|y|z'", repr(object_id)
            ) from None
        except UnknownNameError as exc:
            raise AlfredError(
                self.path, field, "an id of a known AI2-THOR type", str(exc)
            ) from None


def parse_location(text: str, path: str, field: str) -> Pose:
    """``loc|X|Z|R|H`` in grid units -> (x m, z m, rotation deg, horizon deg)."""
    if not _LOCATION_RE.match(text):
        raise AlfredError(path, field, "a location 'loc|X|Z|R|H' of integers", repr(text))
    gx, gz, rot, hor = (int(p) for p in text.split("|")[1:])
    return (gx * 0.25, gz * 0.25, (rot * 90) % 360, hor)


def _parse_scene(data: dict, f: _Fields, drop: DropFn) -> SceneInfo:
    scene = f.get(data, "scene", dict, "", "an object with floor_plan and object_poses")
    floor_plan = f.get(scene, "floor_plan", str, "scene", "a string 'FloorPlanN'")
    if not floor_plan.startswith("FloorPlan") or not floor_plan[9:].isdigit():
        raise AlfredError(f.path, "scene.floor_plan", "a string 'FloorPlanN'", repr(floor_plan))
    scene_num = f.get(scene, "scene_num", int, "scene", "an integer")
    init = f.get(scene, "init_action", dict, "scene", "an object")
    init_pose: Pose = (
        f.get(init, "x", float, "scene.init_action", "a number"),
        f.get(init, "z", float, "scene.init_action", "a number"),
        int(f.get(init, "rotation", (int, float), "scene.init_action", "a number")) % 360,
        int(f.get(init, "horizon", (int, float), "scene.init_action", "a number")),
    )
    poses_raw = f.get(scene, "object_poses", list, "scene", "a list of object poses")
    poses = []
    for i, raw in enumerate(poses_raw):
        pose = _object_pose(raw)
        if pose is not None:
            poses.append(pose)
            continue
        where = f"scene.object_poses[{i}]"
        try:
            name = f.get(raw, "objectName", str, where, "a string 'Type_hash'")
            position = f.get(raw, "position", dict, where, "an object with x, y, z")
            xyz = [f.get(position, k, float, f"{where}.position", "a number") for k in "xyz"]
        except AlfredError as exc:
            drop("object_pose_malformed", exc)
            continue
        try:
            otype = f.object_type(name.split("_")[0], f"{where}.objectName")
        except AlfredError as exc:
            drop("object_pose_unknown_type", exc)
            continue
        poses.append(ObjectPose(name, otype, *xyz))
    return SceneInfo(floor_plan, scene_num, init_pose, tuple(poses))


def _parse_pddl(data: dict, f: _Fields) -> PddlParams:
    pddl = f.get(data, "pddl_params", dict, "", "an object")
    where = "pddl_params"
    target = f.get(pddl, "object_target", str, where, "a string (object type)")
    optional: dict[str, str | None] = {}
    for key in ("parent_target", "mrecep_target", "toggle_target"):
        value = f.get(pddl, key, str, where, "a string (object type or empty)")
        if value:
            f.object_type(value, f"{where}.{key}")
        optional[key] = value or None
    sliced = f.get(pddl, "object_sliced", bool, where, "a boolean")
    return PddlParams(
        f.object_type(target, f"{where}.object_target"), object_sliced=sliced, **optional
    )


def _parse_step(raw: Any, i: int, f: _Fields) -> HighStep:
    where = f"plan.high_pddl[{i}]"
    discrete = f.get(raw, "discrete_action", dict, where, "an object")
    action = f.get(discrete, "action", str, f"{where}.discrete_action", "an action name")
    args = f.get(discrete, "args", list, f"{where}.discrete_action", "a list of strings")
    planner = f.get(raw, "planner_action", dict, where, "an object")
    p_where = f"{where}.planner_action"
    p_action = f.get(planner, "action", str, p_where, "an action name")
    high_idx = f.get(raw, "high_idx", int, where, "an integer")
    target_id = receptacle_id = receptacle_type = None
    location = None
    if p_action == "GotoLocation":
        location = parse_location(
            f.get(planner, "location", str, p_where, "a string"), f.path, f"{p_where}.location"
        )
    elif p_action in ("PickupObject", "SliceObject", "ToggleObject", "PutObject"):
        target_id = f.get(planner, "objectId", str, p_where, "an object id")
        f.id_type(target_id, f"{p_where}.objectId")
        if p_action == "PutObject":
            receptacle_id = f.get(planner, "receptacleObjectId", str, p_where, "an object id")
    elif p_action in ("HeatObject", "CoolObject", "CleanObject"):
        receptacle_id = f.get(planner, "objectId", str, p_where, "the appliance's object id")
        if p_action == "CleanObject":
            target_id = f.get(planner, "cleanObjectId", str, p_where, "an object id")
            f.id_type(target_id, f"{p_where}.cleanObjectId")
    if receptacle_id is not None:
        field = f"{p_where}.{'receptacleObjectId' if p_action == 'PutObject' else 'objectId'}"
        receptacle_type = f.id_type(receptacle_id, field).name
    return HighStep(
        high_idx=high_idx,
        action=action,
        args=tuple(str(a) for a in args),
        planner_action=p_action,
        target_id=target_id,
        receptacle_id=receptacle_id,
        receptacle_type=receptacle_type,
        location=location,
    )


def _parse_annotations(data: dict, f: _Fields, drop: DropFn) -> tuple[Annotation, ...]:
    turk = f.get(data, "turk_annotations", dict, "", "an object with 'anns'")
    anns = f.get(turk, "anns", list, "turk_annotations", "a list of annotations")
    out = []
    for i, raw in enumerate(anns):
        where = f"turk_annotations.anns[{i}]"
        try:
            desc = f.get(raw, "task_desc", str, where, "a string")
            highs = f.get(raw, "high_descs", list, where, "a list of strings")
            for j, h in enumerate(highs):
                if not isinstance(h, str):
                    raise AlfredError(f.path, f"{where}.high_descs[{j}]", "a string", _describe(h))
        except AlfredError as exc:
            drop("annotation_malformed", exc)
            continue
        out.append(Annotation(desc, tuple(highs)))
    return tuple(out)


def parse_trajectory(data: Any, path: str, split: str, drop: DropFn) -> Trajectory:
    """Build a :class:`Trajectory` from decoded JSON; ``drop`` receives element-level problems.

    Files of the test splits (``tests_seen``, ``tests_unseen``) may lack ``task_type``,
    ``pddl_params`` and ``plan``; in every other split they are required.
    """
    f = _Fields(path)
    if not isinstance(data, dict):
        raise AlfredError(path, None, "a JSON object at the top level", _describe(data))
    task_id = f.get(data, "task_id", str, "", "a string")
    scene = _parse_scene(data, f, drop)
    annotations = _parse_annotations(data, f, drop)
    has_plan_fields = any(k in data for k in ("task_type", "pddl_params", "plan"))
    if not has_plan_fields and not split.startswith("tests"):
        f.get(data, "task_type", str, "", f"a string (ALFRED task type; {split} files have plans)")
    task_type = pddl = plan = None
    form = "stripped"
    if has_plan_fields:
        task_type = f.get(data, "task_type", str, "", "a string (ALFRED task type)")
        pddl = _parse_pddl(data, f)
        plan_obj = f.get(data, "plan", dict, "", "an object with high_pddl")
        steps = f.get(plan_obj, "high_pddl", list, "plan", "a list of plan steps")
        plan = tuple(_parse_step(raw, i, f) for i, raw in enumerate(steps))
        if "low_actions" in plan_obj:
            form = "full"
    if "images" in data:
        form = "full"
    return Trajectory(split, path, task_id, form, task_type, scene, pddl, plan, annotations)
