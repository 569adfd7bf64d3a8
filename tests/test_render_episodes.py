"""Episode pictures and rollouts drawn from a tiny build: captions, formats, GIF frames."""

from __future__ import annotations

import json
from pathlib import Path

import click
import pytest
from click.testing import CliRunner
from PIL import Image
from tiny_build import tiny_build

import emtp_bench
from emtp_bench.cli.common import EmtpGroup
from emtp_bench.cli.render import render_group
from emtp_bench.errors import EmtpError
from emtp_bench.io.parquet import read_table
from emtp_bench.records.episode import DemonstrationRow
from emtp_bench.render import rollout as rollout_module
from emtp_bench.render.episode import episode_caption, episode_text, render_episode, trace_actions
from emtp_bench.render.rollout import HOLD_SECONDS, render_rollout
from emtp_bench.scoring.split import SplitData


@pytest.fixture(scope="module")
def split_dir(tmp_path_factory) -> Path:
    dataset, _ = tiny_build(tmp_path_factory)
    return dataset / "test_unseen"


def _demonstrations(split_dir: Path) -> dict[str, list]:
    table = read_table(split_dir / "demonstrations.parquet", DemonstrationRow)
    ids, actions = table.column("episode_id").to_pylist(), table.column("actions").to_pylist()
    return dict(zip(ids, actions, strict=True))


def _masked_room_episode(split: SplitData) -> str:
    return min(
        e.episode_id for e in split.episodes.values() if e.setting == "easy" and e.mask_level
    )


def _expert_submission(split_dir: Path, tmp_path: Path, episode_id: str) -> Path:
    path = tmp_path / "expert.jsonl"
    actions = _demonstrations(split_dir)[episode_id]
    path.write_text(json.dumps({"episode_id": episode_id, "actions": actions}) + "\n")
    return path


def test_caption_gives_the_instruction_answer_and_masked_types(split_dir: Path) -> None:
    split = SplitData(split_dir)
    info = split.episodes[_masked_room_episode(split)]
    episodes = emtp_bench.load(split_dir.parent, "test_unseen", "episodes").set_index("episode_id")
    tasks = emtp_bench.load(split_dir.parent, "test_unseen", "tasks").set_index("task_id")
    task = tasks.loc[info.task_id]
    text = episode_text(split, info)
    assert text.instruction == episodes.loc[info.episode_id, "instruction"]
    assert text.answers == tuple(task["answers"]) and text.answers
    assert text.masked_types == tuple(task["masked_types"]) and text.masked_types
    caption = episode_caption(text, info)
    assert caption.startswith(f"\u201c{text.instruction}\u201d")
    assert f"answer: {' or '.join(text.answers)}" in caption
    assert f"masked (level {info.mask_level}): {', '.join(text.masked_types)}" in caption


def test_the_expert_trace_has_interactions_with_steps(split_dir: Path) -> None:
    split = SplitData(split_dir)
    episode_id = _masked_room_episode(split)
    info = split.episodes[episode_id]
    replayed = trace_actions(split, info, _demonstrations(split_dir)[episode_id], "demos")
    assert replayed.steps == info.expert_steps
    kinds = [e.kind for e in replayed.interactions]
    assert kinds and kinds[0] == "pick" and {"pick"} < set(kinds)
    steps = [e.step for e in replayed.interactions]
    assert steps == sorted(steps) and steps[0] >= 1 and steps[-1] <= replayed.steps
    assert all(p[0] == tuple(s[:2]) for p, s in zip(replayed.paths, info.starts, strict=True))


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".jpg", b"\xff\xd8\xff")])
def test_episode_pictures_follow_the_extension(
    split_dir: Path, tmp_path: Path, suffix: str, magic: bytes
) -> None:
    split = SplitData(split_dir)
    out = render_episode(split_dir, _masked_room_episode(split), tmp_path / f"e{suffix}", dpi=40)
    assert out.read_bytes().startswith(magic)


def test_rollout_gif_has_one_frame_per_step_and_holds_the_last(
    split_dir: Path, tmp_path: Path
) -> None:
    split = SplitData(split_dir)
    episode_id = _masked_room_episode(split)
    submission = _expert_submission(split_dir, tmp_path, episode_id)
    fps = 5
    out = render_rollout(split_dir, submission, episode_id, tmp_path / "r.gif", dpi=40, fps=fps)
    steps = split.episodes[episode_id].expert_steps
    with Image.open(out) as gif:
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
        first_size = gif.size
    hold = round(HOLD_SECONDS * fps)
    assert sum(durations) == (steps + hold) * 1000 // fps
    assert first_size[0] > 200 and first_size[1] > 150
    assert out.stat().st_mode & 0o044  # readable by others, like any other output
    still = render_rollout(split_dir, submission, episode_id, tmp_path / "r.png", dpi=40)
    assert still.read_bytes().startswith(b"\x89PNG")


def test_rollout_input_errors_are_one_clear_line(
    split_dir: Path, tmp_path: Path, monkeypatch
) -> None:
    split = SplitData(split_dir)
    episode_id = _masked_room_episode(split)
    submission = _expert_submission(split_dir, tmp_path, episode_id)
    other = next(e for e in split.episodes if e != episode_id)
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps({"episode_id": episode_id, "actions": [["Fly", "Wait", "Wait"]]}))
    cases = [
        ((split_dir, submission, episode_id + "x", tmp_path / "a.gif"), "Did you mean"),
        ((split_dir, submission, other, tmp_path / "a.gif"), f"no line for episode {other}"),
        ((split_dir, tmp_path / "none.jsonl", episode_id, tmp_path / "a.gif"), "no submission"),
        ((split_dir, bad, episode_id, tmp_path / "a.gif"), "step 0, agent 0: unknown action"),
        (
            (split_dir, submission, episode_id, tmp_path / "a.bmp"),
            "cannot write pictures with '.bmp'; use one of .gif, .jpeg, .jpg, .mp4, .pdf",
        ),
    ]
    for args, message in cases:
        with pytest.raises(EmtpError, match=message) as caught:
            render_rollout(*args, dpi=30)
        assert "\n" not in str(caught.value)
    monkeypatch.setattr(rollout_module.animation.writers, "is_available", lambda name: False)
    with pytest.raises(EmtpError, match="writing .mp4 needs ffmpeg on PATH"):
        render_rollout(split_dir, submission, episode_id, tmp_path / "a.mp4")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.jsonl", "expert.jsonl"]


def _cli() -> click.Group:
    @click.group(cls=EmtpGroup)
    def cli() -> None:
        """Test entry point."""

    cli.add_command(render_group)
    return cli


def test_cli_render_rollout(split_dir: Path, tmp_path: Path) -> None:
    split = SplitData(split_dir)
    episode_id = _masked_room_episode(split)
    submission = _expert_submission(split_dir, tmp_path, episode_id)
    base = ["render", "rollout", "--split", str(split_dir), "--submission", str(submission)]
    out = tmp_path / "pics" / "rollout.gif"
    result = CliRunner().invoke(
        _cli(), [*base, "--episode", episode_id, "--out", str(out), "--dpi", "30"]
    )
    assert result.exit_code == 0, result.output
    assert out.is_file() and f"Wrote {out}" in result.output
    result = CliRunner().invoke(
        _cli(), [*base, "--episode", episode_id, "--out", str(tmp_path / "x.webm")]
    )
    assert result.exit_code != 0 and "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "cannot write pictures with '.webm'" in lines[0], result.output
