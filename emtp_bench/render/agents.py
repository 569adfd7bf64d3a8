"""Agents on the map: start arrows, paths in lanes where agents share cells, end markers,
and interaction markers numbered by step."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.patches import FancyArrow

from emtp_bench.render.labels import Label, Obstacle
from emtp_bench.render.style import INTERACTION_MARKERS, agent_colour
from emtp_bench.render.trace import Interaction
from emtp_bench.scenes.model import GRID, Pose

LANE = GRID * 0.3  # metres between the lanes of two agents on one cell
LANE_DIRECTION = np.array([1.0, -1.0]) / np.sqrt(2.0)  # across both horizontal and vertical moves
PATH_WIDTH = 2.2  # points
END_MARKER = 10.0  # points
TOWARD_OBJECT = GRID * 0.3  # metres from the agent's cell centre toward what it acts on
REPEAT_SHIFT = GRID * 0.4  # metres between markers of interactions from one pose


def lane_offsets(paths: Sequence[np.ndarray], lane: float = LANE) -> list[np.ndarray]:
    """Per path, an (n, 2) offset in metres for each of its cells: zero on a cell no other
    path visits; on a cell that ``m`` paths visit, the ``r``-th of them (in path order) is
    moved by ``(r - (m - 1) / 2) * lane`` along ``LANE_DIRECTION``, so shared stretches
    are drawn side by side."""
    visitors: dict[tuple[int, int], list[int]] = {}
    for k, cells in enumerate(paths):
        for cell in {(int(i), int(j)) for i, j in np.asarray(cells).reshape(-1, 2)}:
            visitors.setdefault(cell, []).append(k)
    out = []
    for k, cells in enumerate(paths):
        offsets = np.zeros((len(cells), 2))
        for n, (i, j) in enumerate(np.asarray(cells).reshape(-1, 2)):
            who = visitors[(int(i), int(j))]
            if len(who) > 1:
                offsets[n] = (who.index(k) - (len(who) - 1) / 2) * lane * LANE_DIRECTION
        out.append(offsets)
    return out


def draw_paths(ax, paths: Sequence[np.ndarray], lane: float, zorder: float = 6) -> list:
    """Each agent's path (cells as (n, 2) grid indices) as a line in its colour, in lanes
    where paths share cells, with an X at its end above the start arrows; a path of one
    cell is its end marker alone. Returns the artists."""
    artists = []
    for k, (cells, offset) in enumerate(zip(paths, lane_offsets(paths, lane), strict=True)):
        if not len(cells):
            continue
        points = np.asarray(cells, dtype=float).reshape(-1, 2) * GRID + offset
        colour = agent_colour(k)
        if len(points) > 1:
            artists += ax.plot(
                points[:, 0],
                points[:, 1],
                color=colour,
                linewidth=PATH_WIDTH,
                solid_joinstyle="round",
                solid_capstyle="round",
                zorder=zorder,
            )
        artists += ax.plot(
            points[-1, 0],
            points[-1, 1],
            marker="X",
            markersize=END_MARKER,
            markerfacecolor=colour,
            markeredgecolor="white",
            markeredgewidth=0.9,
            linestyle="none",
            zorder=zorder + 3,
        )
    return artists


def path_obstacles(paths: Sequence[np.ndarray], lane: float) -> list[Obstacle]:
    """Boxes that labels should keep off: each path's cells (lightly) and its end marker."""
    out = []
    for cells, offset in zip(paths, lane_offsets(paths, lane), strict=True):
        points = np.asarray(cells, dtype=float).reshape(-1, 2) * GRID + offset
        half = GRID * 0.3
        for n, (x, z) in enumerate(points):
            weight = 3.0 if n == len(points) - 1 else 0.5
            out.append(Obstacle(x - half, z - half, x + half, z + half, weight))
    return out


def draw_arrow(ax, pose: Pose, colour: str, zorder: float = 8):
    """The agent at ``pose`` as an arrow along its heading."""
    x, z = pose.i * GRID, pose.j * GRID
    dx, dz = np.sin(np.deg2rad(pose.heading)), np.cos(np.deg2rad(pose.heading))
    length = GRID * 0.85
    return ax.add_patch(
        FancyArrow(
            x - dx * length / 2,
            z - dz * length / 2,
            dx * length,
            dz * length,
            width=GRID * 0.22,
            head_width=GRID * 0.62,
            head_length=GRID * 0.42,
            length_includes_head=True,
            facecolor=colour,
            edgecolor="white",
            linewidth=0.9,
            zorder=zorder,
        )
    )


def agent_label_style(font: float, colour: str) -> dict:
    return {
        "fontsize": font * 1.15,
        "fontweight": "bold",
        "color": "white",
        "bbox": {
            "boxstyle": "round,pad=0.2",
            "facecolor": colour,
            "edgecolor": "white",
            "linewidth": 0.8,
        },
    }


def draw_starts(
    ax, poses: Sequence[Pose], labels: list[Label], obstacles: list[Obstacle], font: float
) -> None:
    """Start arrows, with an 'A<k>' label each (placed later with the map's labels)."""
    for k, pose in enumerate(poses):
        colour = agent_colour(k)
        draw_arrow(ax, pose, colour)
        x, z = pose.i * GRID, pose.j * GRID
        half = GRID * 0.45
        obstacles.append(Obstacle(x - half, z - half, x + half, z + half, 2.0))
        labels.append(
            Label(
                x,
                z,
                f"A{k}",
                radius=half,
                style=agent_label_style(font, colour),
                leader_colour=colour,
            )
        )


def interaction_points(interactions: Sequence[Interaction]) -> list[tuple[float, float]]:
    """Where each interaction's marker goes: from the agent's cell toward the object it
    faced, moved sideways (alternately right and left, ``REPEAT_SHIFT`` apart) when
    earlier markers took the spot."""
    taken: dict[tuple[int, int, int, int], int] = {}
    out = []
    for event in interactions:
        key = (event.agent, event.i, event.j, event.heading)
        repeat = taken.get(key, 0)
        taken[key] = repeat + 1
        dx, dz = np.sin(np.deg2rad(event.heading)), np.cos(np.deg2rad(event.heading))
        side = (repeat + 1) // 2 * (1 if repeat % 2 else -1) * REPEAT_SHIFT  # 0, +, -, ++ ...
        x = event.i * GRID + dx * TOWARD_OBJECT + dz * side
        z = event.j * GRID + dz * TOWARD_OBJECT - dx * side
        out.append((float(x), float(z)))
    return out


def draw_interactions(
    ax,
    interactions: Sequence[Interaction],
    size: float,
    font: float,
    labels: list[Label] | None = None,
    zorder: float = 10,
) -> list:
    """A marker per interaction (shape by kind, colour by agent), a dotted line to the
    object acted on, and its step number: a label to place when ``labels`` is given,
    else text beside the marker. Returns the artists drawn."""
    artists = []
    for event, (x, z) in zip(interactions, interaction_points(interactions), strict=True):
        shape, _text = INTERACTION_MARKERS[event.kind]
        colour = agent_colour(event.agent)
        artists += ax.plot(
            [x, event.x],
            [z, event.z],
            color=colour,
            linewidth=0.9,
            linestyle=(0, (1.5, 1.5)),
            zorder=zorder - 0.5,
        )
        artists += ax.plot(
            x,
            z,
            marker=shape,
            markersize=size,
            markerfacecolor=colour,
            markeredgecolor="#111111",
            markeredgewidth=0.8,
            linestyle="none",
            zorder=zorder,
        )
        style = {
            "fontsize": font * 0.95,
            "fontweight": "bold",
            "color": colour,
            "bbox": {
                "boxstyle": "round,pad=0.12",
                "facecolor": "white",
                "alpha": 0.9,
                "edgecolor": colour,
                "linewidth": 0.6,
            },
        }
        if labels is not None:
            labels.append(
                Label(x, z, str(event.step), radius=GRID * 0.2, style=style, leader_colour=colour)
            )
        else:
            artists.append(
                ax.text(x + GRID * 0.3, z + GRID * 0.3, str(event.step), zorder=zorder + 1, **style)
            )
    return artists
