"""Top-down pictures of a scene: rooms, walls, doors, objects, agents and their paths.

The map is drawn in metres (x to the right, z up). Cells are 0.25 m squares: walls and
outside cells dark, navigable cells in a light colour per room, cells inside a room but not
navigable (under furniture) in a darker shade of the room's colour. Non-pickupable objects
(receptacles) are squares grouped by position and numbered; pickupable objects are dots.
A legend names every colour and marker; a key lists, per numbered receptacle, the
pickupable objects lying in or on it (in a house, room by room). The picture format
follows the output's extension (:mod:`emtp_bench.render.save`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from emtp_bench.render.agents import (
    LANE,
    PATH_WIDTH,
    draw_interactions,
    draw_paths,
    draw_starts,
    path_obstacles,
)
from emtp_bench.render.cells import room_colours, room_label
from emtp_bench.render.inventory import Inventory, inventory, is_house, key_entries
from emtp_bench.render.key import draw_key
from emtp_bench.render.labels import Label, Obstacle, place_labels
from emtp_bench.render.layout import (
    CAPTION_FONT,
    KEY_LINE,
    MAX_FIGURE_WIDTH,
    MAX_MAP_WIDTH,
    PANEL_INCHES,
    TITLE_FONT,
    MapLayout,
    bounds,
    column_lines,
    key_blocks,
    split_columns,
    wrap,
)
from emtp_bench.render.legend import draw_legend, legend_handles
from emtp_bench.render.map import draw_ground, draw_objects, object_labels, room_name_labels
from emtp_bench.render.save import picture_format, save_figure
from emtp_bench.render.trace import Interaction
from emtp_bench.scenes.model import GRID, Pose, Scene

AgentPose = Pose | tuple[int, int, int]
PathCells = Sequence[Sequence[int] | Pose]
CAPTION_LINE = CAPTION_FONT * 1.35 / 72  # inches per caption line


def _as_pose(agent: AgentPose) -> Pose:
    if isinstance(agent, Pose):
        pose = agent
    else:
        if len(agent) != 3:
            raise ValueError(f"an agent pose is (i, j, heading), got {agent!r}")
        pose = Pose(int(agent[0]), int(agent[1]), int(agent[2]))
    if pose.heading % 90 != 0:
        raise ValueError(f"heading must be 0, 90, 180 or 270 degrees, got {pose.heading}")
    return pose


def _as_cells(path: PathCells) -> np.ndarray:
    cells = [(c.i, c.j) if isinstance(c, Pose) else (int(c[0]), int(c[1])) for c in path]
    return np.asarray(cells, dtype=int).reshape(-1, 2)


@dataclass
class SceneFigure:
    """A drawn picture: the figure, its map axes and layout, and what the map holds."""

    fig: Figure
    ax: Axes
    layout: MapLayout
    inventory: Inventory
    title: object  # the matplotlib Text of the title line

    @property
    def lane(self) -> float:
        """Metres between two agents' lanes: enough to tell the lines apart at this scale."""
        return max(LANE, PATH_WIDTH * 1.4 / self.layout.points_per_metre)


def render_scene(
    scene: Scene,
    out_path: Path | str,
    *,
    agents: Sequence[AgentPose] | None = None,
    paths: Sequence[PathCells] | None = None,
    targets: Sequence[str] | None = None,
    title: str | None = None,
    caption: str | None = None,
    interactions: Sequence[Interaction] | None = None,
    dpi: int = 150,
) -> Path:
    """Draw ``scene`` from above into ``out_path`` (PNG, SVG, PDF or JPEG by extension).

    ``agents`` are start poses ``(i, j, heading)`` drawn as arrows labelled A0, A1 ...;
    ``paths`` are per-agent lists of cells ``(i, j)`` drawn as lines in the agent's colour,
    side by side where agents share cells, with an X at the end; ``interactions`` are
    drawn as markers numbered by step; ``targets`` are object ids to highlight (unknown
    ids raise ``UnknownNameError``); ``caption`` is wrapped under the title.
    """
    out_path = Path(out_path)
    picture_format(out_path)  # an unsupported extension fails before any drawing
    drawn = draw_scene(
        scene,
        agents=agents,
        paths=paths,
        targets=targets,
        title=title,
        caption=caption,
        interactions=interactions,
        dpi=dpi,
    )
    return save_figure(drawn.fig, out_path, dpi)


def draw_scene(
    scene: Scene,
    *,
    agents: Sequence[AgentPose] | None = None,
    paths: Sequence[PathCells] | None = None,
    targets: Sequence[str] | None = None,
    title: str | None = None,
    caption: str | None = None,
    interactions: Sequence[Interaction] | None = None,
    n_agents: int | None = None,
    frames: bool = False,
    dpi: int = 150,
) -> SceneFigure:
    """The figure of :func:`render_scene`, not yet saved. With ``frames`` the agents,
    paths, interactions and pickupable objects only size the map and fill the legend:
    the caller draws them at each step of a rollout. ``n_agents`` puts that many agents
    in the legend."""
    poses = [_as_pose(a) for a in agents or ()]
    cells = [_as_cells(p) for p in paths or ()]
    target_ids = {scene.get(t).object_id for t in targets or ()}
    events = list(interactions or ())
    found = inventory(scene)
    fig = Figure(figsize=(8, 6), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.1, 0.1, 0.6, 0.8))
    count = n_agents if n_agents is not None else max(len(poses), len(cells))
    handles = legend_handles(scene, target_ids, count, bool(cells), {e.kind for e in events})
    legend = draw_legend(fig, handles)
    legend_w = legend.get_window_extent(fig.canvas.get_renderer()).width / dpi + 0.1
    beside = MapLayout.left + MapLayout.gap + max(PANEL_INCHES, legend_w) + MapLayout.right
    layout = MapLayout(
        bounds(scene, poses, [c * GRID for c in cells]),
        max_width=min(MAX_MAP_WIDTH, MAX_FIGURE_WIDTH - beside),
    )
    heading = title or (
        f"{scene.scene_id} \u00b7 {scene.kind} \u00b7 {scene.n_cells} navigable cells "
        f"\u00b7 {len(scene.objects)} objects"
    )
    title_text = _arrange(fig, ax, scene, layout, found, target_ids, legend, heading, caption)
    drawn = SceneFigure(fig, ax, layout, found, title_text)
    if frames:
        poses, cells, events = [], [], []
    _draw_map(drawn, scene, poses, cells, target_ids, events, frames)
    return drawn


def _arrange(
    fig: Figure,
    ax: Axes,
    scene: Scene,
    layout: MapLayout,
    found: Inventory,
    targets: set[str],
    legend,
    heading: str,
    caption: str | None,
):
    """Size the figure, place the map, the legend, the key and the title; return the title."""
    entries = key_entries(found, targets)
    wrapped = wrap(entries, PANEL_INCHES)
    headings = (
        {room: room_label(scene, room) for room in room_colours(scene)} if is_house(scene) else None
    )
    blocks = key_blocks(entries, wrapped, headings)
    extent = legend.get_window_extent(fig.canvas.get_renderer())
    legend_h = extent.height / fig.dpi
    legend_w = extent.width / fig.dpi + 0.1
    n_lines = sum(b.lines for b in blocks) + 1.5
    beside = max(layout.map_h + layout.bottom, 4.0) - legend_h - 0.25
    columns = 1
    if n_lines * KEY_LINE > beside * 1.25 and n_lines * KEY_LINE > 5.0:
        columns = 2
    panel = max(PANEL_INCHES * columns, legend_w)
    side_width = layout.left + layout.map_w + layout.gap + panel + layout.right
    below = columns == 2 and side_width > MAX_FIGURE_WIDTH
    if below:  # the key under the map, as many columns as the figure's width holds
        width = max(
            layout.left + layout.map_w + layout.gap + max(PANEL_INCHES, legend_w) + layout.right,
            layout.left + 2 * PANEL_INCHES + layout.right,
        )
        columns = max(2, int((width - layout.left - layout.right) / PANEL_INCHES))
        per_column = split_columns(blocks, columns)
    else:
        width = side_width
        per_column = split_columns(blocks, columns)
    key_h = (max(column_lines(c) for c in per_column) + 1.5) * KEY_LINE
    caption_lines = _caption_lines(caption, width - layout.left - layout.right)
    top = layout.top + len(caption_lines) * CAPTION_LINE
    if below:
        map_block = max(layout.map_h, legend_h) + layout.bottom + 0.25
        height = top + map_block + key_h + 0.15
    else:
        height = top + max(layout.map_h + layout.bottom, legend_h + 0.2 + key_h) + 0.15
    fig.set_size_inches(width, height)
    ax.set_position(
        (
            layout.left / width,
            (height - top - layout.map_h) / height,
            layout.map_w / width,
            layout.map_h / height,
        )
    )
    panel_x = layout.left + layout.map_w + layout.gap
    legend.set_bbox_to_anchor((panel_x, height - top), transform=fig.dpi_scale_trans)
    if below:
        key_top = height - top - map_block
        draw_key(fig, entries, wrapped, per_column, layout.left, key_top, PANEL_INCHES)
    else:
        key_top = height - top - legend_h - 0.2
        draw_key(fig, entries, wrapped, per_column, panel_x, key_top, PANEL_INCHES)
    title_text = fig.text(
        layout.left / width,
        1 - 0.2 / height,
        heading,
        fontsize=TITLE_FONT,
        fontweight="bold",
        va="top",
        ha="left",
    )
    for n, line in enumerate(caption_lines):
        fig.text(
            layout.left,
            height - 0.2 - TITLE_FONT * 1.45 / 72 - n * CAPTION_LINE,
            line,
            fontsize=CAPTION_FONT,
            va="top",
            ha="left",
            transform=fig.dpi_scale_trans,
        )
    return title_text


def _caption_lines(caption: str | None, width_inches: float) -> list[str]:
    if not caption:
        return []
    chars = max(40, int(width_inches * 72 / (CAPTION_FONT * 0.55)))
    lines: list[str] = []
    for paragraph in caption.splitlines():
        lines += textwrap.wrap(paragraph, chars, break_on_hyphens=False) or [""]
    return lines


def _draw_map(
    drawn: SceneFigure,
    scene: Scene,
    poses: list[Pose],
    cells: list[np.ndarray],
    targets: set[str],
    events: list[Interaction],
    frames: bool,
) -> None:
    ax, layout = drawn.ax, drawn.layout
    draw_ground(ax, scene, layout)
    labels: list[Label] = room_name_labels(scene, layout.font)
    obstacles: list[Obstacle] = draw_objects(
        ax, scene, layout, drawn.inventory, targets, pickupables=not frames
    )
    draw_paths(ax, cells, drawn.lane)
    obstacles += path_obstacles(cells, drawn.lane)
    draw_starts(ax, poses, labels, obstacles, layout.font)
    draw_interactions(ax, events, layout.marker * 0.95, layout.font, labels)
    labels += object_labels(scene, layout, drawn.inventory, targets)
    place_labels(ax, labels, obstacles, step=GRID * 0.5, margin=GRID * 0.04)
