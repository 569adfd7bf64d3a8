"""``emtp-bench render``: top-down pictures of scenes, episodes and rollouts."""

from __future__ import annotations

from pathlib import Path

import click

from emtp_bench.cli.common import console
from emtp_bench.render import render_scene
from emtp_bench.render.save import picture_format
from emtp_bench.scenes.store import read_scenes


@click.group("render")
def render_group() -> None:
    """Draw pictures of scenes, episodes and any submission's rollouts.

    Example: emtp-bench render scene proc-kitchen-0-0003 --scenes out/default/scenes.parquet
    """


@render_group.command("scene")
@click.argument("scene_id")
@click.option(
    "--scenes",
    "scenes_path",
    required=True,
    type=click.Path(path_type=Path, dir_okay=False),
    help="scenes.parquet holding the scene.",
)
@click.option(
    "--out",
    default=Path("scene.png"),
    show_default=True,
    type=click.Path(path_type=Path, dir_okay=False),
    help="Picture to write: .png, .svg, .pdf or .jpg (the extension sets the format).",
)
@click.option(
    "--dpi", default=150, show_default=True, type=click.IntRange(30, 600), help="Resolution."
)
def scene_command(scene_id: str, scenes_path: Path, out: Path, dpi: int) -> None:
    """Draw scene SCENE_ID from above: rooms, walls, doors, receptacles and objects.

    \b
    Example:
      emtp-bench render scene proc-kitchen-0-0003 \\
          --scenes out/default/scenes.parquet --out kitchen.svg
    """
    picture_format(out)
    (scene,) = read_scenes(scenes_path, [scene_id])
    render_scene(scene, out, dpi=dpi)
    console.print(f"Wrote {out}")


@render_group.command("episode")
@click.argument("episode_id")
@click.option(
    "--split",
    "split_dir",
    required=True,
    type=click.Path(path_type=Path, file_okay=False),
    help="Split directory of a built dataset.",
)
@click.option(
    "--out",
    default=Path("episode.png"),
    show_default=True,
    type=click.Path(path_type=Path, dir_okay=False),
    help="Picture to write: .png, .svg, .pdf or .jpg (the extension sets the format).",
)
@click.option(
    "--dpi", default=150, show_default=True, type=click.IntRange(30, 600), help="Resolution."
)
def episode_command(episode_id: str, split_dir: Path, out: Path, dpi: int) -> None:
    """Draw episode EPISODE_ID: the instruction, answer and masked types, agent starts,
    targets, and the expert's path and interactions per agent.

    \b
    Example:
      emtp-bench render episode proc-kitchen-0-0003/I-heat-Bread/m1/e0 \\
          --split out/default/test_unseen --out episode.png
    """
    from emtp_bench.render.episode import render_episode

    render_episode(split_dir, episode_id, out, dpi=dpi)
    console.print(f"Wrote {out}")


@render_group.command("rollout")
@click.option(
    "--split",
    "split_dir",
    required=True,
    type=click.Path(path_type=Path, file_okay=False),
    help="Split directory of a built dataset.",
)
@click.option(
    "--submission",
    required=True,
    type=click.Path(path_type=Path, dir_okay=False),
    help="Submission (JSONL of joint actions) holding a line for the episode.",
)
@click.option("--episode", "episode_id", required=True, help="Episode id to draw.")
@click.option(
    "--out",
    default=Path("rollout.gif"),
    show_default=True,
    type=click.Path(path_type=Path, dir_okay=False),
    help="Animation (.gif; .mp4 with ffmpeg on PATH) or one picture (.png, .svg, .pdf, .jpg).",
)
@click.option(
    "--dpi", default=80, show_default=True, type=click.IntRange(30, 600), help="Resolution."
)
@click.option(
    "--fps", default=4, show_default=True, type=click.IntRange(1, 60), help="Frames per second."
)
def rollout_command(
    split_dir: Path, submission: Path, episode_id: str, out: Path, dpi: int, fps: int
) -> None:
    """Draw a submission's rollout of one episode, one frame per joint step.

    \b
    Example:
      emtp-bench render rollout --split out/default/test_unseen \\
          --submission runs/random.jsonl \\
          --episode proc-kitchen-0-0003/I-heat-Bread/m1/e0 --out rollout.gif
    """
    from emtp_bench.render.rollout import render_rollout

    render_rollout(split_dir, submission, episode_id, out, dpi=dpi, fps=fps)
    console.print(f"Wrote {out}")
