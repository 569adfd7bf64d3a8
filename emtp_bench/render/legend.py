"""The legend of a picture: every colour and marker drawn on the map, and only those."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from emtp_bench.render.cells import room_colours, room_label
from emtp_bench.render.layout import KEY_FONT
from emtp_bench.render.style import (
    DOOR_COLOUR,
    INTERACTION_MARKERS,
    PICKUPABLE_CATEGORIES,
    RECEPTACLE_CATEGORIES,
    TARGET_COLOUR,
    UNREACHABLE_COLOUR,
    WALL_COLOUR,
    agent_colour,
    pickupable_category,
    receptacle_category,
)
from emtp_bench.scenes.model import ObjectInstance, Scene

NEUTRAL = "#555555"  # colour of the marker shapes shared by all agents


def legend_handles(
    scene: Scene,
    targets: set[str],
    n_agents: int,
    has_paths: bool,
    interaction_kinds: Sequence[str] = (),
) -> list:
    """Handles for rooms, cells, doors, object categories present, targets, unreachable
    objects, each agent's colour, the start and end markers and the interaction kinds."""
    static = [o for o in scene.objects if not o.pickupable]
    pickupables = [o for o in scene.objects if o.pickupable]
    colours = room_colours(scene)
    handles: list = []
    for room, (nav, _furniture) in colours.items():
        handles.append(Patch(facecolor=nav, edgecolor="#777777", label=room_label(scene, room)))
    first = next(iter(colours.values()))[1] if colours else (0.7, 0.7, 0.7)
    handles.append(Patch(facecolor=first, edgecolor="#777777", label="not navigable (furniture)"))
    handles.append(Patch(facecolor=WALL_COLOUR, label="wall / outside"))
    if scene.doors:
        handles.append(
            Patch(facecolor="none", edgecolor=DOOR_COLOUR, hatch="////", label="door", lw=1.5)
        )
    handles += _object_handles(static, pickupables)
    if targets:
        handles.append(
            Line2D(
                [],
                [],
                linestyle="none",
                marker="o",
                markersize=10,
                markerfacecolor="none",
                markeredgecolor=TARGET_COLOUR,
                markeredgewidth=2.5,
                label="target",
            )
        )
    if scene.unreachable:
        handles.append(
            Line2D(
                [],
                [],
                linestyle="none",
                marker="x",
                color=UNREACHABLE_COLOUR,
                markersize=6,
                label="no interaction pose",
            )
        )
    handles += agent_handles(n_agents, has_paths, interaction_kinds)
    return handles


def _object_handles(static: list[ObjectInstance], pickupables: list[ObjectInstance]) -> list:
    handles = []
    present = {receptacle_category(o.type) for o in static}
    for category, (colour, _types) in RECEPTACLE_CATEGORIES.items():
        if category in present:
            handles.append(marker("s", colour, f"receptacle: {category}", 7))
    present = {pickupable_category(o.type) for o in pickupables}
    for category, (colour, _types) in PICKUPABLE_CATEGORIES.items():
        if category in present:
            handles.append(marker("o", colour, f"pickupable: {category}", 5))
    return handles


def agent_handles(n_agents: int, has_paths: bool, interaction_kinds: Sequence[str]) -> list:
    """One colour per agent, then the shapes: start arrow, end of path, interactions."""
    if n_agents == 0:
        return []
    handles: list = [
        Line2D(
            [],
            [],
            color=agent_colour(k),
            linewidth=2.2,
            label=f"A{k}" + (" path" if has_paths else ""),
        )
        for k in range(n_agents)
    ]
    handles.append(marker(">", NEUTRAL, "start, facing its heading", 8))
    if has_paths:
        handles.append(marker("X", NEUTRAL, "end of path", 8))
    for kind in INTERACTION_MARKERS:
        if kind in interaction_kinds:
            shape, label = INTERACTION_MARKERS[kind]
            handles.append(marker(shape, NEUTRAL, f"{label} (number: step)", 7))
    return handles


def marker(shape: str, colour: str, label: str, size: float) -> Line2D:
    return Line2D(
        [],
        [],
        linestyle="none",
        marker=shape,
        markersize=size,
        markerfacecolor=colour,
        markeredgecolor="#222222",
        markeredgewidth=0.6,
        label=label,
    )


def draw_legend(fig: Figure, handles: list):
    return fig.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(0, 1),
        fontsize=KEY_FONT,
        ncol=2,
        frameon=False,
        handlelength=1.6,
        columnspacing=1.2,
        borderaxespad=0.0,
        borderpad=0.0,
    )
