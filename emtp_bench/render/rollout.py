"""Any submission's rollout of one episode, drawn frame by frame or as one picture.

``render_rollout(split_dir, submission, episode_id, out)`` replays the submission's line
for the episode as the scorer does (stopping at success, when every agent has stopped,
or at ``max_steps``) and writes

* ``.gif``: one frame per joint step (matplotlib's ``PillowWriter``), the last frame
  held for a second; ``.mp4``: the same through ffmpeg, which must be on ``PATH``;
* ``.png``, ``.svg``, ``.pdf``, ``.jpg``: one picture of the whole rollout (start
  arrows, paths, interactions numbered by step).

Each frame shows the agents where they stand, their paths so far, the interactions so far
and every pickupable object where it is at that step (a carried one in its carrier's cell).
The static picture is drawn once; each frame draws the moving parts over a copy of it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from matplotlib import animation

from emtp_bench.errors import EmtpError, OutputError
from emtp_bench.io.atomic import publish_mode
from emtp_bench.render.agents import agent_label_style, draw_arrow, draw_interactions, draw_paths
from emtp_bench.render.episode import (
    episode_caption,
    episode_targets,
    episode_text,
    episode_title,
    trace_actions,
)
from emtp_bench.render.map import draw_pickupables
from emtp_bench.render.save import PICTURE_FORMATS, picture_format
from emtp_bench.render.scene import draw_scene, render_scene
from emtp_bench.render.style import agent_colour
from emtp_bench.render.trace import Trace
from emtp_bench.scenes.model import GRID, Pose
from emtp_bench.scoring.split import SplitData
from emtp_bench.scoring.submission import decode_line
from emtp_bench.sim.state import HELD, WorldState
from emtp_bench.sim.world import World, anchor, displaced_objects

ANIMATION_FORMATS = {".gif": "gif", ".mp4": "mp4"}
HOLD_SECONDS = 1.0  # the last frame stays this long
GIF_COLOURS = 255  # one palette for every frame of a GIF (index 255: transparent)
TRANSPARENT = 255  # the palette index of "as in the previous frame"


class SharedPaletteGifWriter(animation.PillowWriter):
    """matplotlib's PillowWriter, taking frames as RGBA arrays (:meth:`add_frame`) and
    storing each frame after the first as its change: every frame is mapped to one
    palette (from the last frame, without dithering) and the pixels equal to the previous
    frame's become transparent, which the GIF's compression reduces to almost nothing."""

    def add_frame(self, rgba: np.ndarray) -> None:
        from PIL import Image

        self._frames.append(Image.fromarray(np.ascontiguousarray(rgba[..., :3])))

    def finish(self) -> None:
        from PIL import Image

        palette = self._frames[-1].quantize(colors=GIF_COLOURS, method=Image.Quantize.MEDIANCUT)
        indexed = [
            np.asarray(f.quantize(palette=palette, dither=Image.Dither.NONE)) for f in self._frames
        ]
        frames = []
        for n, pixels in enumerate(indexed):
            if n:
                pixels = np.where(pixels == indexed[n - 1], TRANSPARENT, pixels).astype(np.uint8)
            frame = Image.fromarray(pixels, mode="P")
            frame.putpalette(palette.getpalette())
            frames.append(frame)
        frames[0].save(
            self.outfile,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=int(1000 / self.fps),
            loop=0,
            disposal=1,
            transparency=TRANSPARENT,
            optimize=False,
        )


class RawFrameFFMpegWriter(animation.FFMpegWriter):
    """matplotlib's FFMpegWriter, taking frames as RGBA arrays (:meth:`add_frame`) of the
    figure's size, piped to ffmpeg as raw RGBA (the writer's frame format)."""

    def add_frame(self, rgba: np.ndarray) -> None:
        self._proc.stdin.write(np.ascontiguousarray(rgba).tobytes())


def submission_actions(path: Path, episode_id: str) -> list:
    """The action rows of ``episode_id`` in the submission at ``path``."""
    path = Path(path)
    if not path.is_file():
        raise EmtpError(f"{path}: no submission file there")
    with open(path, "rb") as handle:
        for number, raw in enumerate(handle, start=1):
            if not raw.strip():
                continue
            try:
                body = decode_line(raw)
            except ValueError as exc:
                raise EmtpError(f"{path} line {number}: {exc}") from None
            if isinstance(body, dict) and body.get("episode_id") == episode_id:
                if not isinstance(body.get("actions"), list):
                    raise EmtpError(f"{path} line {number}: 'actions' must be a list")
                return body["actions"]
    raise EmtpError(f"{path}: no line for episode {episode_id}")


def object_places(world: World, state: WorldState) -> list[tuple[int, float, float]]:
    """(object index, x, z) of every pickupable object in ``state``: where it rests, or
    the cell of the agent carrying it (directly or on something it carries)."""
    objects = world.scene.objects
    out = []
    for k, pickupable in enumerate(world.pickupable):
        if not pickupable:
            continue
        rest = anchor(state, k)
        if rest is not None:
            out.append((k, objects[rest].x, objects[rest].z))
            continue
        top = k
        while state.parent[top] != HELD and state.parent[top] >= 0:
            top = state.parent[top]
        i, j, _h = world.decode(state.agents[state.held_by[top]].pose)
        out.append((k, i * GRID, j * GRID))
    return out


def render_rollout(
    split_dir: Path | str,
    submission: Path | str,
    episode_id: str,
    out: Path | str,
    *,
    dpi: int = 80,
    fps: int = 4,
) -> Path:
    """Draw the submission's rollout of ``episode_id`` into ``out`` (see the module
    docstring for the formats); return ``out``."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in ANIMATION_FORMATS:
        picture_format(out, {**PICTURE_FORMATS, **ANIMATION_FORMATS})
    if suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise EmtpError(
            f"{out}: writing .mp4 needs ffmpeg on PATH, which is not there; write a .gif"
        )
    split = SplitData(split_dir)
    if episode_id not in split.episodes:
        split.spec(episode_id)  # raises UnknownNameError with suggestions
    info = split.episodes[episode_id]
    world = split.world_of(info)
    replayed = trace_actions(
        split, info, submission_actions(submission, episode_id), str(submission)
    )
    outcome = _outcome(world, info, replayed)
    title = episode_title(info, outcome)
    caption = episode_caption(episode_text(split, info), info)
    targets = episode_targets(split, info)
    if suffix not in ANIMATION_FORMATS:
        return render_scene(
            world.scene,
            out,
            agents=list(info.starts),
            paths=replayed.paths,
            targets=targets,
            title=title,
            caption=caption,
            interactions=replayed.interactions,
            dpi=dpi,
        )
    drawn = draw_scene(
        world.scene,
        agents=list(info.starts),
        paths=replayed.paths,
        targets=targets,
        title=title,
        caption=caption,
        interactions=replayed.interactions,
        n_agents=info.n_agents,
        frames=True,
        dpi=dpi,
    )
    if suffix == ".gif":
        writer = SharedPaletteGifWriter(fps=fps)
    else:
        writer = RawFrameFFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"])
    return _write_frames(drawn, world, replayed, writer, out, dpi, title, fps)


def _outcome(world: World, info, replayed: Trace) -> str:
    """'success at step D of max_steps', 'failed after T of max_steps' or, on a public
    split without its key, 'T steps of max_steps'."""
    steps, limit = replayed.steps, info.max_steps
    if info.goal is None:
        return f"{steps} steps of {limit}"
    if info.goal.holds(world, replayed.states[-1]):
        return f"success at step {steps} of {limit}"
    return f"failed after {steps} steps of {limit}"


def _write_frames(
    drawn, world: World, replayed: Trace, writer, out: Path, dpi: int, title: str, fps: int
) -> Path:
    """One frame per joint step (and the last held HOLD_SECONDS), written atomically."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=out.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {out}: {exc.strerror or exc}") from None
    os.close(fd)
    tmp = Path(tmp_name)
    hold = max(1, int(round(HOLD_SECONDS * fps)))
    try:
        with writer.saving(drawn.fig, str(tmp), dpi):
            for step, rgba in enumerate(frames(drawn, world, replayed)):
                for _ in range(hold if step == replayed.steps else 1):
                    writer.add_frame(rgba)
        publish_mode(tmp)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def frames(drawn, world: World, replayed: Trace) -> Iterator[np.ndarray]:
    """The RGBA frame (H, W, 4) of each joint step 0 .. T of ``replayed``: the static
    picture is drawn once, then each step's moving parts are drawn over a copy of it."""
    ax, layout = drawn.ax, drawn.layout
    moving = set().union(*(displaced_objects(state) for state in replayed.states))
    objects = world.scene.objects
    still = [
        (objects[k], x, z)
        for k, x, z in object_places(world, replayed.states[0])
        if k not in moving
    ]
    draw_pickupables(ax, layout, still)  # under the labels, in the one full drawing
    canvas = drawn.fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(drawn.fig.bbox)
    for step in range(replayed.steps + 1):
        canvas.restore_region(background)
        artists = _draw_step(ax, layout, drawn.lane, world, replayed, step, moving)
        artists.append(
            ax.text(
                0.01,
                0.99,
                f"step {step} of {replayed.steps}",
                transform=ax.transAxes,
                ha="left",
                va="top",
                zorder=20,
                fontsize=layout.font * 1.2,
                fontweight="bold",
                bbox={"boxstyle": "round,pad=0.25", "facecolor": "white", "alpha": 0.9},
            )
        )
        for artist in sorted(artists, key=lambda a: a.get_zorder()):
            ax.draw_artist(artist)
        yield np.asarray(canvas.buffer_rgba()).copy()
        for artist in artists:
            artist.remove()


def _draw_step(
    ax, layout, lane: float, world: World, replayed: Trace, step: int, moving: set[int]
) -> list:
    """The moving parts at joint step ``step`` (``moving``: the objects that move at some
    step); returns the artists to remove after."""
    state = replayed.states[step]
    objects = world.scene.objects
    places = [(objects[k], x, z) for k, x, z in object_places(world, state) if k in moving]
    artists, _obstacles = draw_pickupables(ax, layout, places)
    for agent in state.agents:  # what an agent carries, drawn on top of its arrow
        if agent.held >= 0:
            i, j, _h = world.decode(agent.pose)
            carried = [(objects[agent.held], i * GRID, j * GRID)]
            drawn, _ = draw_pickupables(ax, layout, carried, zorder=14)
            artists += drawn
    artists += draw_paths(ax, replayed.paths_until(step), lane)
    done = [e for e in replayed.interactions if e.step <= step]
    artists += draw_interactions(ax, done, layout.marker * 0.95, layout.font)
    for k, (i, j, heading) in enumerate(replayed.cells[step]):
        colour = agent_colour(k)
        artists.append(draw_arrow(ax, Pose(i, j, heading), colour, zorder=12))
        artists.append(
            ax.text(
                i * GRID + GRID * 0.55,
                j * GRID + GRID * 0.55,
                f"A{k}",
                zorder=13,
                **agent_label_style(layout.font * 0.9, colour),
            )
        )
    return artists
