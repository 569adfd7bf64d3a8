"""Sizes of a picture in inches: the map from the scene's extent, the legend and the key.

The map is drawn at ``scale`` inches per metre (``MIN_SCALE`` .. ``MAX_SCALE``, as large as
fits ``MAX_MAP_WIDTH`` x ``MAX_MAP_HEIGHT`` and leaves the legend beside the map within
``MAX_FIGURE_WIDTH``). The key stands beside the map in one or two
columns of ``PANEL_INCHES``; when two columns beside the map would make the picture wider
than ``MAX_FIGURE_WIDTH``, the key goes below the map in as many columns as fit.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from emtp_bench.render.inventory import KeyEntry
from emtp_bench.scenes.model import GRID, Pose, Scene

PAD = 0.5  # metres of map around the drawn content
MAX_MAP_HEIGHT = 10.5  # inches
MAX_MAP_WIDTH = 11.0  # inches
MAX_FIGURE_WIDTH = 16.0  # inches: 2400 pixels at the default 150 dpi
MAX_SCALE = 1.6  # inches per metre
MIN_SCALE = 0.3
PANEL_INCHES = 4.1
KEY_FONT = 7.5
KEY_LINE = KEY_FONT * 1.32 / 72  # inches per key line
TITLE_FONT = 11.0
CAPTION_FONT = 8.5


class MapLayout:
    """Sizes in inches of the map and its margins, and the map's marker and font sizes."""

    left, right, bottom, gap, top = 0.65, 0.2, 0.5, 0.35, 0.55

    def __init__(self, bounds: tuple[float, ...], max_width: float = MAX_MAP_WIDTH) -> None:
        x0, x1, z0, z1 = bounds
        self.bounds = bounds
        fit = min(max_width / (x1 - x0), MAX_MAP_HEIGHT / (z1 - z0))
        self.scale = float(np.clip(fit, MIN_SCALE, MAX_SCALE))
        self.map_w = (x1 - x0) * self.scale
        self.map_h = (z1 - z0) * self.scale
        self.font = float(np.clip(3.4 + 2.8 * self.scale, 6.0, 8.0))
        self.marker = max(GRID * 0.55 * self.scale * 72, 4.0)
        self.dot = max(GRID * 0.3 * self.scale * 72, 2.5)

    @property
    def points_per_metre(self) -> float:
        return self.scale * 72


def bounds(scene: Scene, poses: Sequence[Pose], paths: Sequence[np.ndarray]) -> tuple[float, ...]:
    """(x0, x1, z0, z1) in metres around the scene, the agents and their paths."""
    points = [scene.footprint * GRID, scene.cells * GRID]
    points += [np.array([[o.x, o.z]]) for o in scene.objects]
    points += [np.array([[p.i * GRID, p.j * GRID]]) for p in poses]
    points += [p for p in paths if len(p)]
    stacked = np.vstack([p.reshape(-1, 2) for p in points if len(p)] or [np.zeros((1, 2))])
    lo = stacked.min(axis=0) - GRID / 2 - PAD
    hi = stacked.max(axis=0) + GRID / 2 + PAD
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def wrap(entries: Sequence[KeyEntry], width_inches: float) -> list[list[str]]:
    """Each key entry's text wrapped to lines that fit a column ``width_inches`` wide."""
    out = []
    for entry in entries:
        em = 0.63 if entry.highlight else 0.56  # mean glyph width (bold is wider), in ems
        chars = max(20, int((width_inches - 0.35) * 72 / (KEY_FONT * em)))
        out.append(textwrap.wrap(entry.text, chars, break_on_hyphens=False) or [""])
    return out


@dataclass
class KeyBlock:
    """A run of key lines kept together in one column: a room heading or an entry."""

    heading: str | None
    entry: int | None
    lines: int


def key_blocks(
    entries: Sequence[KeyEntry], wrapped: Sequence[list[str]], headings: dict[int, str] | None
) -> list[KeyBlock]:
    """The key as blocks in order; with ``headings`` (room -> text), a heading block
    before the first entry of each room."""
    blocks: list[KeyBlock] = []
    room = None
    for k, entry in enumerate(entries):
        if headings is not None and entry.room is not None and entry.room != room:
            room = entry.room
            blocks.append(KeyBlock(headings.get(room, f"room {room}"), None, 1))
        blocks.append(KeyBlock(None, k, len(wrapped[k])))
    return blocks


def split_columns(blocks: Sequence[KeyBlock], columns: int) -> list[list[KeyBlock]]:
    """The blocks per column, in order, each column about as long as the others; a room
    heading never ends a column."""
    if columns <= 1:
        return [list(blocks)]
    total = sum(b.lines for b in blocks)
    out: list[list[KeyBlock]] = [[] for _ in range(columns)]
    used = 0
    column = 0
    for block in blocks:
        wanted = min(columns - 1, int(used * columns / max(total, 1)))
        if wanted > column and not (out[column] and out[column][-1].heading is not None):
            column = wanted
        out[column].append(block)
        used += block.lines
    return [c for c in out if c] or [[]]


def column_lines(column: Sequence[KeyBlock]) -> int:
    return sum(b.lines for b in column)
