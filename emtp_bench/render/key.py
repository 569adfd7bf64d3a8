"""The key of a picture: numbered receptacles and what lies in or on them, in columns."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure

from emtp_bench.render.inventory import KeyEntry
from emtp_bench.render.layout import KEY_FONT, KEY_LINE, KeyBlock
from emtp_bench.render.style import TARGET_COLOUR

KEY_TITLE = "Receptacles by map number: what lies in or on them (\u2605 target)"


def draw_key(
    fig: Figure,
    entries: Sequence[KeyEntry],
    wrapped: Sequence[list[str]],
    columns: Sequence[Sequence[KeyBlock]],
    x: float,
    top: float,
    column_width: float,
) -> None:
    """Draw the key with its title at (x, top) inches from the figure's lower left."""
    fig.text(
        x,
        top,
        KEY_TITLE,
        fontsize=KEY_FONT,
        fontweight="bold",
        va="top",
        transform=fig.dpi_scale_trans,
    )
    for c, column in enumerate(columns):
        y = top - 1.5 * KEY_LINE
        cx = x + c * column_width
        for block in column:
            if block.heading is not None:
                fig.text(
                    cx,
                    y,
                    block.heading,
                    fontsize=KEY_FONT,
                    fontweight="bold",
                    fontstyle="italic",
                    color="#333333",
                    va="top",
                    transform=fig.dpi_scale_trans,
                )
                y -= KEY_LINE
                continue
            y = _draw_entry(fig, entries[block.entry], wrapped[block.entry], cx, y)


def _draw_entry(fig: Figure, entry: KeyEntry, lines: list[str], x: float, y: float) -> float:
    fig.text(
        x + 0.22,
        y,
        entry.number,
        fontsize=KEY_FONT,
        fontweight="bold",
        color=entry.colour,
        ha="right",
        va="top",
        transform=fig.dpi_scale_trans,
    )
    for line in lines:
        style = {"fontweight": "bold"} if entry.highlight else {}
        if entry.highlight:
            style["bbox"] = {
                "boxstyle": "square,pad=0.1",
                "facecolor": TARGET_COLOUR,
                "alpha": 0.45,
                "linewidth": 0,
            }
        fig.text(
            x + 0.28, y, line, fontsize=KEY_FONT, va="top", transform=fig.dpi_scale_trans, **style
        )
        y -= KEY_LINE
    return y
