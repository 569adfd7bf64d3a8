"""Tests of the top-down scene renderer and the ``render scene`` command."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import click
import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.image import imread
from matplotlib.patches import FancyArrow
from scene_builders import instance as _obj
from scene_builders import rooms_scene as _scene

from emtp_bench.alfred.policy import BadInputPolicy
from emtp_bench.cli.common import EmtpGroup
from emtp_bench.cli.render import render_group
from emtp_bench.errors import UnknownNameError
from emtp_bench.render import draw_scene, render_scene, room_colours, scene_key
from emtp_bench.render.agents import lane_offsets
from emtp_bench.render.inventory import inventory, key_entries
from emtp_bench.render.labels import Label, place_labels
from emtp_bench.render.layout import MAX_FIGURE_WIDTH, key_blocks, wrap
from emtp_bench.render.save import PictureFormatError
from emtp_bench.render.style import WALL_COLOUR, agent_colour
from emtp_bench.render.trace import Interaction
from emtp_bench.scenes.model import Door, Pose, Scene
from emtp_bench.scenes.store import write_scenes


def kitchen_room() -> Scene:
    """A 4 x 3.5 m procedural-style kitchen with a crowded counter."""
    counter = _obj("CounterTop", 0.5, 2.75, receptacle=True)
    fridge = _obj("Fridge", 3.5, 2.75, receptacle=True)
    sink = _obj("Sink", 1.5, 2.75, receptacle=True)
    basin = _obj("SinkBasin", 1.52, 2.73, receptacle=True)
    microwave = _obj("Microwave", 0.6, 2.8, receptacle=True, y=1.6)
    cabinets = [
        _obj("Cabinet", 2.25 + 0.02 * k, 2.75, receptacle=True, y=0.3 * k) for k in range(3)
    ]
    table = _obj("DiningTable", 2.0, 1.0, receptacle=True)
    plate = _obj("Plate", 2.1, 1.05, pickupable=True, receptacle=True, parent=table)
    small = [
        _obj("Apple", 2.12, 1.07, pickupable=True, parent=plate),
        _obj("Bread", 0.4, 2.7, pickupable=True, parent=counter),
        _obj("Bread", 0.55, 2.8, pickupable=True, parent=counter),
        _obj("Knife", 0.65, 2.7, pickupable=True, parent=counter),
        _obj("Mug", 3.45, 2.7, pickupable=True, receptacle=True, parent=fridge),
        _obj("Tomato", 3.55, 2.8, pickupable=True, parent=fridge),
        _obj("Egg", 0.62, 2.82, pickupable=True, parent=microwave),
        _obj("DishSponge", 1.5, 2.7, pickupable=True, parent=basin),
        _obj("Potato", 1.9, 0.9, pickupable=True, parent=table),
        _obj("SoapBottle", 3.0, 0.25, pickupable=True),
    ]
    furniture = {(i, j) for i in range(0, 16) for j in range(11, 13)}
    furniture |= {(i, j) for i in range(7, 10) for j in range(3, 6)}
    objects = [counter, fridge, sink, basin, microwave, *cabinets, table, plate, *small]
    return _scene("proc_kitchen", "kitchen", {0: (range(0, 16), range(0, 13))}, furniture, objects)


def two_room_house() -> Scene:
    """Rooms 0 (kitchen) and 1 (living room) joined by the door cell (10, 4)."""
    counter = _obj("CounterTop", 0.5, 2.0, receptacle=True)
    microwave = _obj("Microwave", 0.5, 1.0, receptacle=True)
    sofa = _obj("Sofa", 4.5, 2.0, receptacle=True, room=1)
    table = _obj("CoffeeTable", 4.0, 0.75, receptacle=True, room=1)
    objects = [
        counter,
        microwave,
        sofa,
        table,
        _obj("Bread", 0.55, 2.05, pickupable=True, parent=counter),
        _obj("Apple", 0.45, 1.9, pickupable=True, parent=counter),
        _obj("RemoteControl", 4.4, 1.95, pickupable=True, parent=sofa, room=1),
        _obj("Book", 4.1, 0.8, pickupable=True, parent=table, room=1),
    ]
    furniture = {(1, j) for j in range(2, 10)} | {(18, j) for j in range(5, 10)}
    return _scene(
        "synthetic_house",
        "house",
        {0: (range(0, 10), range(0, 10)), 1: (range(11, 22), range(0, 10))},
        furniture,
        objects,
        doors=(Door(10, 4, 0, 1),),
        room_kinds={0: "kitchen", 1: "living_room"},
    )


def _pixels(path: Path) -> np.ndarray:
    image = imread(path)
    return image[..., :3].reshape(-1, 3)


def _count(pixels: np.ndarray, colour) -> int:
    return int((np.abs(pixels - np.asarray(to_rgb(colour))).max(axis=1) < 2.5 / 255).sum())


def test_house_png_has_a_colour_per_room(tmp_path: Path) -> None:
    scene = two_room_house()
    out = render_scene(scene, tmp_path / "house.png", dpi=80)
    assert out == tmp_path / "house.png"
    assert out.stat().st_size > 20_000
    pixels = _pixels(out)
    colours = room_colours(scene)
    assert set(colours) == {0, 1}
    (nav0, furn0), (nav1, furn1) = colours[0], colours[1]
    assert nav0 != nav1
    for colour in (nav0, nav1, furn0, furn1, WALL_COLOUR):
        assert _count(pixels, colour) > 500, colour
    for nav, furniture in colours.values():
        assert sum(nav) > sum(furniture)


def test_agents_paths_and_targets_are_drawn(tmp_path: Path) -> None:
    scene = two_room_house()
    bread = next(o for o in scene.objects if o.type == "Bread")
    sofa = next(o for o in scene.objects if o.type == "Sofa")
    agents = [Pose(3, 3, 90), (15, 6, 270), (20, 1, 0)]
    paths = [
        [(3, 3), (4, 3), (5, 3), (6, 4), (7, 4), (8, 4), (9, 4), (10, 4), (11, 4), (12, 4)],
        [(15, 6), (14, 6), (13, 5), (12, 4), (11, 4), (10, 4), (9, 4)],
        [(20, 1), (20, 2), (20, 3)],
    ]
    plain = render_scene(scene, tmp_path / "plain.png", dpi=80)
    out = render_scene(
        scene,
        tmp_path / "episode.png",
        agents=agents,
        paths=paths,
        targets=[bread.object_id, sofa.object_id],
        title="Heat the bread",
        dpi=80,
    )
    pixels, plain_pixels = _pixels(out), _pixels(plain)
    for k in range(3):
        assert _count(pixels, agent_colour(k)) > 50, k
        assert _count(plain_pixels, agent_colour(k)) < _count(pixels, agent_colour(k))
    assert len(set(agent_colour(k) for k in range(3))) == 3


def test_unknown_target_and_bad_heading(tmp_path: Path) -> None:
    scene = two_room_house()
    with pytest.raises(UnknownNameError, match="Did you mean"):
        render_scene(scene, tmp_path / "x.png", targets=["Bread|+00.55|+00.90|+02.06"])
    with pytest.raises(ValueError, match="heading"):
        render_scene(scene, tmp_path / "x.png", agents=[(3, 3, 45)])
    assert not (tmp_path / "x.png").exists()


def test_procedural_room_renders(tmp_path: Path) -> None:
    scene = kitchen_room()
    out = render_scene(scene, tmp_path / "kitchen.png", agents=[(4, 4, 180)], dpi=80)
    pixels = _pixels(out)
    nav, furniture = room_colours(scene)[0]
    assert _count(pixels, nav) > 1000
    assert _count(pixels, furniture) > 300


def test_key_groups_pickupables_by_receptacle() -> None:
    scene = kitchen_room()
    egg, fridge = (next(o for o in scene.objects if o.type == t) for t in ("Egg", "Fridge"))
    rows = dict(scene_key(scene, targets=[egg.object_id, fridge.object_id]))
    assert rows["1"] == "Cabinet\u00d73: \u2014"
    assert rows["2"] == "CounterTop, Microwave: Bread\u00d72, Egg \u2605, Knife"
    assert rows["3"] == "DiningTable: Plate [Apple], Potato"
    assert rows["4"] == "Fridge \u2605: Mug, Tomato"
    assert rows["5"] == "Sink, SinkBasin: DishSponge"
    assert rows["\u2013"] == "on no receptacle: SoapBottle"


def test_key_lists_objects_in_a_parent_cycle() -> None:
    scene = two_room_house()
    a = _obj("Bowl", 3.0, 1.0, pickupable=True, receptacle=True)
    b = _obj("Cup", 3.1, 1.0, pickupable=True, receptacle=True, parent=a)
    a = dataclasses.replace(a, parent=b.object_id)
    rows = dict(scene_key(scene.replace(objects=(*scene.objects, a, b))))
    assert rows["\u2013"] == "on no receptacle: Bowl, Cup"


def test_labels_never_overlap() -> None:
    fig = Figure(figsize=(4, 4), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-2, 2)
    ax.set_ylim(-2, 2)
    rng = np.random.default_rng(0)
    labels = [
        Label(float(x), float(y), f"Label {k}", radius=0.03, style={"fontsize": 7})
        for k, (x, y) in enumerate(rng.normal(0, 0.15, size=(30, 2)))
    ]
    texts = place_labels(ax, labels, [], step=0.1)
    renderer = fig.canvas.get_renderer()
    boxes = [t.get_window_extent(renderer) for t in texts]
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            assert not boxes[a].overlaps(boxes[b]), (texts[a].get_text(), texts[b].get_text())


def _cli() -> click.Group:
    @click.group(cls=EmtpGroup)
    def cli() -> None:
        """Test entry point."""

    cli.add_command(render_group)
    return cli


def test_cli_renders_a_scene(tmp_path: Path) -> None:
    scenes = tmp_path / "scenes.parquet"
    write_scenes([two_room_house(), kitchen_room()], scenes)
    out = tmp_path / "pics" / "house.png"
    args = ["render", "scene", "synthetic_house", "--scenes", str(scenes), "--out", str(out)]
    result = CliRunner().invoke(_cli(), [*args, "--dpi", "60"])
    assert result.exit_code == 0, result.output
    assert out.is_file() and out.stat().st_size > 10_000
    assert str(out) in result.output


def test_cli_unknown_scene_is_one_line(tmp_path: Path) -> None:
    scenes = tmp_path / "scenes.parquet"
    write_scenes([two_room_house()], scenes)
    args = ["render", "scene", "synthetic_hous", "--scenes", str(scenes), "--out", "x.png"]
    result = CliRunner().invoke(_cli(), args)
    assert result.exit_code != 0
    assert isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert "unknown scene" in lines[0] and "Did you mean 'synthetic_house'?" in lines[0]


@pytest.mark.alfred
def test_floor_plan_render(alfred_root: Path, tmp_path: Path) -> None:
    from emtp_bench.scenes.thor import import_floor_plans

    (scene,), _coverage = import_floor_plans(alfred_root, BadInputPolicy("error"), [1])
    apple = scene.instances_of("Apple")[0]
    start = tuple(int(v) for v in scene.cells[0])
    out = render_scene(
        scene,
        tmp_path / "FloorPlan1.png",
        agents=[(*start, 0)],
        paths=[[start, (start[0], start[1] + 1)]],
        targets=[apple.object_id],
    )
    pixels = _pixels(out)
    nav, furniture = room_colours(scene)[0]
    assert out.stat().st_size > 100_000
    assert _count(pixels, nav) > 5000 and _count(pixels, furniture) > 5000
    assert _count(pixels, WALL_COLOUR) > 5000


# ------------------------------------------------------------------ formats, lanes, markers
@pytest.mark.parametrize(
    "name, magic",
    [
        ("x.png", b"\x89PNG"),
        ("x.PNG", b"\x89PNG"),
        ("x.svg", b"<?xml"),
        ("x.pdf", b"%PDF"),
        ("x.jpg", b"\xff\xd8\xff"),
        ("x.jpeg", b"\xff\xd8\xff"),
    ],
)
def test_the_extension_sets_the_picture_format(tmp_path: Path, name: str, magic: bytes) -> None:
    out = render_scene(two_room_house(), tmp_path / name, dpi=40)
    assert out.read_bytes().startswith(magic)
    again = render_scene(two_room_house(), tmp_path / f"again{out.suffix}", dpi=40)
    assert again.read_bytes() == out.read_bytes()  # no dates or random ids inside


@pytest.mark.parametrize("name", ["x.bmp", "x.gif", "x"])
def test_unsupported_picture_formats_are_one_clear_error(tmp_path: Path, name: str) -> None:
    with pytest.raises(PictureFormatError, match="use one of .jpeg, .jpg, .pdf, .png, .svg"):
        render_scene(two_room_house(), tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_paths_sharing_cells_are_drawn_side_by_side() -> None:
    a = np.array([(3, 3), (4, 3), (5, 3), (5, 4)])
    b = np.array([(6, 3), (5, 3), (4, 3), (4, 2)])
    c = np.array([(9, 9), (9, 8)])
    oa, ob, oc = lane_offsets([a, b, c], lane=0.1)
    assert np.allclose(oc, 0) and np.allclose(oa[[0, 3]], 0) and np.allclose(ob[[0, 3]], 0)
    shared_a, shared_b = oa[1:3], ob[1:3]  # cells (4, 3) and (5, 3), used by both
    assert np.allclose(shared_a, -shared_b)
    assert np.allclose(np.linalg.norm(shared_a - shared_b, axis=1), 0.1)
    # the offset is across both axes, so horizontal and vertical stretches separate
    assert np.all(np.abs(shared_a[:, 0]) > 0) and np.all(np.abs(shared_a[:, 1]) > 0)


def _marker_lines(ax, marker: str) -> list:
    return [line for line in ax.lines if line.get_marker() == marker]


def _interaction(step, agent, kind, i, j, heading, obj):
    action = {"pick": "PickupObject", "put": "PutObject", "process": "HeatObject"}[kind]
    return Interaction(step, agent, kind, action, obj.object_id, i, j, heading, obj.x, obj.z)


def test_interactions_ends_and_short_paths_are_drawn_and_in_the_legend() -> None:
    scene = two_room_house()
    bread, counter, microwave = (
        next(o for o in scene.objects if o.type == t) for t in ("Bread", "CounterTop", "Microwave")
    )
    events = [
        _interaction(3, 0, "pick", 3, 8, 270, bread),
        _interaction(9, 0, "process", 3, 4, 270, microwave),
        _interaction(12, 1, "put", 4, 8, 270, counter),
    ]
    drawn = draw_scene(
        scene,
        agents=[(3, 3, 90), (15, 6, 270)],
        paths=[[(3, 3), (4, 3)], [(15, 6)]],  # a path of two cells and one of one cell
        interactions=events,
        dpi=60,
    )
    ax = drawn.ax
    ends = _marker_lines(ax, "X")
    assert [tuple(np.round(e.get_xydata()[0], 3)) for e in ends] == [(1.0, 0.75), (3.75, 1.5)]
    arrows = [p for p in ax.patches if isinstance(p, FancyArrow)]
    assert len(arrows) == 2 and min(e.get_zorder() for e in ends) > max(
        a.get_zorder() for a in arrows
    )
    two_cells = [
        line for line in ax.lines if len(line.get_xydata()) == 2 and line.get_marker() == "None"
    ]
    assert any(line.get_color() == agent_colour(0) for line in two_cells)
    for marker, colour in (("^", agent_colour(0)), ("D", agent_colour(0)), ("v", agent_colour(1))):
        (line,) = _marker_lines(ax, marker)
        assert line.get_markerfacecolor() == colour
    assert {t.get_text() for t in ax.texts} >= {"3", "9", "12", "A0", "A1"}
    labels = [t.get_text() for t in drawn.fig.legends[0].get_texts()]
    for wanted in (
        "A0 path",
        "A1 path",
        "start, facing its heading",
        "end of path",
        "pick up (number: step)",
        "put (number: step)",
        "heat / cool / clean (number: step)",
    ):
        assert wanted in labels, wanted


def test_a_short_path_shows_its_end_beside_the_start(tmp_path: Path) -> None:
    scene = two_room_house()
    start = render_scene(scene, tmp_path / "a.png", agents=[(3, 3, 90)], dpi=80)
    moved = render_scene(
        scene, tmp_path / "b.png", agents=[(3, 3, 90)], paths=[[(3, 3), (4, 3)]], dpi=80
    )
    extra = _count(_pixels(moved), agent_colour(0)) - _count(_pixels(start), agent_colour(0))
    assert extra > 40  # the line and the end marker, not hidden under the arrow


def wide_house(n_per_room: int = 40) -> Scene:
    """Two 8 x 5 m rooms side by side, each with a row of many receptacles."""
    objects = []
    for room, i0 in ((0, 0), (1, 33)):
        for k in range(n_per_room):
            x, z = (i0 + 1 + (k % 30)) * 0.25, (1 + 4 * (k // 30)) * 0.25
            kind = ("Cabinet", "Drawer", "Shelf", "SideTable")[k % 4]
            holder = _obj(kind, x, z, receptacle=True, room=room)
            objects += [
                holder,
                _obj("Book", x + 0.01, z + 0.01, pickupable=True, parent=holder, room=room),
            ]
    return _scene(
        "wide_house",
        "house",
        {0: (range(0, 32), range(0, 20)), 1: (range(33, 65), range(0, 20))},
        set(),
        objects,
        doors=(Door(32, 10, 0, 1),),
        room_kinds={0: "kitchen", 1: "living_room"},
    )


def test_houses_number_and_key_room_by_room_at_a_readable_width(tmp_path: Path) -> None:
    scene = wide_house()
    rows = scene_key(scene)
    numbers = [int(n) for n, _ in rows if n.isdigit()]
    assert numbers == list(range(1, 81))
    rooms = [
        next(o.room for o in scene.objects if o.object_id == m.object_id)
        for g in inventory(scene).groups
        for m in g.members[:1]
    ]
    assert rooms == sorted(rooms) and rooms[0] == 0 and rooms[-1] == 1
    found = inventory(scene)
    entries = key_entries(found, set())
    blocks = key_blocks(
        entries, wrap(entries, 4.1), {0: "room 0: kitchen", 1: "room 1: living_room"}
    )
    headings = [b.heading for b in blocks if b.heading]
    assert headings == ["room 0: kitchen", "room 1: living_room"]
    dpi = 60
    out = render_scene(scene, tmp_path / "wide.png", dpi=dpi)
    height, width = imread(out).shape[:2]
    assert width <= MAX_FIGURE_WIDTH * dpi + 1, width
    drawn = draw_scene(scene, dpi=dpi)
    texts = {t.get_text() for t in drawn.fig.texts}
    assert {"room 0: kitchen", "room 1: living_room"} <= texts
