"""The map of a picture: cells, grid lines, doors, room names, objects and targets, and
the labels of receptacle groups and loose objects (placed so that none overlap)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from matplotlib.patches import Rectangle
from matplotlib.ticker import MultipleLocator

from emtp_bench.render.cells import raster
from emtp_bench.render.inventory import Group, Inventory
from emtp_bench.render.labels import Label, Obstacle
from emtp_bench.render.layout import MapLayout
from emtp_bench.render.style import (
    DOOR_COLOUR,
    TARGET_COLOUR,
    UNREACHABLE_COLOUR,
    pickupable_colour,
    receptacle_colour,
)
from emtp_bench.scenes.model import GRID, ObjectInstance, Scene


def draw_ground(ax, scene: Scene, layout: MapLayout) -> None:
    """Cells, axes in metres, faint grid lines and hatched doors."""
    x0, x1, z0, z1 = layout.bounds
    image, extent = raster(scene, layout.bounds)
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest", zorder=0)
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0, z1)
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MultipleLocator(1.0))
    ax.yaxis.set_major_locator(MultipleLocator(1.0))
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("z (m)", fontsize=8)
    edges_x = np.arange(extent[0], extent[1] + 1e-9, GRID)
    edges_z = np.arange(extent[2], extent[3] + 1e-9, GRID)
    ax.vlines(edges_x, z0, z1, colors="white", linewidth=0.25, alpha=0.35, zorder=1)
    ax.hlines(edges_z, x0, x1, colors="white", linewidth=0.25, alpha=0.35, zorder=1)
    for door in scene.doors:
        ax.add_patch(
            Rectangle(
                ((door.i - 0.5) * GRID, (door.j - 0.5) * GRID),
                GRID,
                GRID,
                facecolor="none",
                edgecolor=DOOR_COLOUR,
                hatch="////",
                linewidth=1.6,
                zorder=2,
            )
        )


def room_name_labels(scene: Scene, font: float) -> list[Label]:
    """Large faint room names at each room's centre (houses only)."""
    labels = []
    if len(scene.rooms) <= 1:
        return labels
    for r in sorted(scene.rooms, key=lambda r: r.room):
        cells = scene.footprint[scene.footprint_room == r.room]
        if len(cells) == 0:
            continue
        cx, cz = cells.mean(axis=0) * GRID
        labels.append(
            Label(
                float(cx),
                float(cz),
                f"{r.room} \u00b7 {r.kind}",
                fixed=True,
                style={
                    "fontsize": font * 1.9,
                    "color": "#333333",
                    "alpha": 0.45,
                    "fontweight": "bold",
                    "zorder": 3,
                },
            )
        )
    return labels


def draw_pickupables(
    ax,
    layout: MapLayout,
    places: Iterable[tuple[ObjectInstance, float, float]],
    zorder: float = 5,
) -> tuple[list, list[Obstacle]]:
    """Pickupable objects as dots at ``(x, z)``; the artists and the obstacles for labels."""
    half_dot = layout.dot / layout.points_per_metre / 2
    artists, obstacles = [], []
    for obj, x, z in places:
        artists += ax.plot(
            x,
            z,
            marker="o",
            markersize=layout.dot,
            markerfacecolor=pickupable_colour(obj.type),
            markeredgecolor="#222222",
            markeredgewidth=0.4,
            linestyle="none",
            zorder=zorder,
        )
        obstacles.append(Obstacle(x - half_dot, z - half_dot, x + half_dot, z + half_dot, 0.3))
    return artists, obstacles


def draw_objects(
    ax, scene: Scene, layout: MapLayout, found: Inventory, targets: set[str], pickupables: bool
) -> list[Obstacle]:
    """Receptacle groups as squares, unreachable objects crossed, targets ringed, and
    (when ``pickupables``) the pickupable objects where they start."""
    half_marker = layout.marker / layout.points_per_metre / 2
    obstacles: list[Obstacle] = []
    if pickupables:
        places = [(o, o.x, o.z) for o in scene.objects if o.pickupable]
        obstacles += draw_pickupables(ax, layout, places)[1]
    for group in found.groups:
        ax.plot(
            group.x,
            group.z,
            marker="s",
            markersize=layout.marker,
            markerfacecolor=receptacle_colour(group.members[0].type),
            markeredgecolor="#111111",
            markeredgewidth=0.7,
            linestyle="none",
            zorder=4,
        )
        obstacles.append(
            Obstacle(
                group.x - half_marker,
                group.z - half_marker,
                group.x + half_marker,
                group.z + half_marker,
            )
        )
    for u in scene.unreachable:
        obj = scene.object_by_id.get(u)
        if obj is None:
            continue
        ax.plot(
            obj.x,
            obj.z,
            marker="x",
            markersize=layout.dot * 1.6,
            color=UNREACHABLE_COLOUR,
            markeredgewidth=1.2,
            linestyle="none",
            zorder=7,
        )
    for target in sorted(targets):
        obj = scene.object_by_id[target]
        for colour, width in (("#111111", 3.8), (TARGET_COLOUR, 2.2)):
            ax.plot(
                obj.x,
                obj.z,
                marker="o",
                markersize=layout.marker * 2.1,
                markerfacecolor="none",
                markeredgecolor=colour,
                markeredgewidth=width,
                linestyle="none",
                zorder=9,
            )
    return obstacles


def object_labels(
    scene: Scene, layout: MapLayout, found: Inventory, targets: set[str]
) -> list[Label]:
    """Labels of targets, then receptacle groups (crowded ones first), then loose objects."""
    half_marker = layout.marker / layout.points_per_metre / 2
    half_dot = layout.dot / layout.points_per_metre / 2
    font = layout.font
    labels = []
    for target in sorted(targets):
        obj = scene.object_by_id[target]
        if obj.pickupable:
            labels.append(
                Label(
                    obj.x,
                    obj.z,
                    f"\u2605 {obj.type}",
                    radius=half_marker * 2.1,
                    style=label_style(font, weight="bold", edge=TARGET_COLOUR, lw=1.5),
                )
            )
    crowding = _crowding(found.groups)
    for group in sorted(found.groups, key=lambda g: (-crowding[g.number], g.number)):
        hit = any(m.object_id in targets for m in group.members)
        labels.append(
            Label(
                group.x,
                group.z,
                f"{group.number} {group.types}",
                radius=half_marker * (2.1 if hit else 1.2),
                style=label_style(
                    font,
                    weight="bold" if hit else "normal",
                    edge=TARGET_COLOUR if hit else receptacle_colour(group.members[0].type),
                    lw=1.5 if hit else 0.6,
                ),
            )
        )
    for obj in found.loose:
        if obj.object_id in targets:
            continue
        labels.append(
            Label(
                obj.x,
                obj.z,
                obj.type,
                radius=half_dot * 1.3,
                style=label_style(
                    font * 0.92, style="italic", edge=pickupable_colour(obj.type), lw=0.5
                ),
            )
        )
    return labels


def label_style(
    font: float,
    *,
    weight: str = "normal",
    style: str = "normal",
    edge: str = "#777777",
    lw: float = 0.6,
) -> dict:
    return {
        "fontsize": font,
        "fontweight": weight,
        "fontstyle": style,
        "color": "#111111",
        "bbox": {
            "boxstyle": "round,pad=0.18",
            "facecolor": "white",
            "alpha": 0.88,
            "edgecolor": edge,
            "linewidth": lw,
        },
    }


def _crowding(groups: list[Group]) -> dict[int, int]:
    """Per group number, how many other groups lie within 1 m."""
    return {
        g.number: sum(1 for h in groups if h is not g and np.hypot(g.x - h.x, g.z - h.z) < 1.0)
        for g in groups
    }
