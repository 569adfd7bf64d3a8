"""Episode pictures: agent starts, targets, and the expert's paths and interactions.

The title names the episode, its setting, agents and expert length; the caption gives the
instruction, the reference answer of its implicit slot and the receptacle types masked out.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from emtp_bench.errors import EmtpError
from emtp_bench.io.parquet import read_table, table_exists
from emtp_bench.records.episode import DemonstrationRow
from emtp_bench.render.save import picture_format
from emtp_bench.render.scene import render_scene
from emtp_bench.render.trace import Trace, trace
from emtp_bench.scoring.split import EpisodeInfo, SplitData
from emtp_bench.scoring.submission import parse_actions


@dataclass(frozen=True)
class EpisodeText:
    """What a picture says about an episode besides the map."""

    instruction: str
    answers: tuple[str, ...]
    masked_types: tuple[str, ...]


def episode_text(split: SplitData, info: EpisodeInfo) -> EpisodeText:
    """The instruction (episodes.parquet), the reference answer and the masked types
    (tasks.parquet beside it; without one, the goal's receptacle types and the types of
    the removed instances)."""
    episodes = read_table(split.episodes_path, columns=["episode_id", "instruction"]).to_pylist()
    instruction = next(r["instruction"] for r in episodes if r["episode_id"] == info.episode_id)
    tasks_path = split.path / "tasks.parquet"
    if table_exists(tasks_path):
        columns = ["task_id", "answers", "masked_types"]
        for row in read_table(tasks_path, columns=columns).to_pylist():
            if row["task_id"] == info.task_id:
                return EpisodeText(instruction, tuple(row["answers"]), tuple(row["masked_types"]))
    clauses = info.goal.clauses if info.goal is not None else ()
    answers = tuple(sorted({r for c in clauses for r in c.receptacle_types}))
    masked = tuple(sorted({oid.split("|")[0] for oid in info.removed_objects}))
    return EpisodeText(instruction, answers, masked)


def episode_title(info: EpisodeInfo, steps_label: str) -> str:
    return (
        f"{info.episode_id} \u00b7 {info.setting} \u00b7 {info.n_agents} agents \u00b7 "
        f"{steps_label}"
    )


def episode_caption(text: EpisodeText, info: EpisodeInfo) -> str:
    """'"Heat the mug." · answer: Microwave · masked (level 1): StoveBurner' (a public
    split without its answer key says that the answer and the mask are withheld)."""
    if info.goal is None:
        return f"\u201c{text.instruction}\u201d \u00b7 answer and masking withheld (public split)"
    answer = " or ".join(text.answers) or "\u2014"
    masked = ", ".join(text.masked_types) if text.masked_types else "none"
    return (
        f"\u201c{text.instruction}\u201d \u00b7 answer: {answer} \u00b7 "
        f"masked (level {info.mask_level}): {masked}"
    )


def episode_targets(split: SplitData, info: EpisodeInfo) -> list[str]:
    """Instances of the goal's object and receptacle types present in the episode."""
    if info.goal is None:
        return []
    world = split.world_of(info)
    goal_types = {c.object_type for c in info.goal.clauses}
    receptacles = {r for c in info.goal.clauses for r in c.receptacle_types}
    return [o.object_id for o in world.scene.objects if o.type in goal_types | receptacles]


def trace_actions(split: SplitData, info: EpisodeInfo, actions: list, source: str) -> Trace:
    """Replay submitted action rows (text) of episode ``info``; a malformed row is an
    error naming ``source`` and the step."""
    world = split.world_of(info)
    limit = info.submission_max_steps
    joint, problems = parse_actions({"actions": actions}, world, info.n_agents, limit)
    if problems:
        raise EmtpError(f"{source}, episode {info.episode_id}: {problems[0]}")
    return trace(world, info.starts, joint, info.goal, info.max_steps)


def render_episode(split_dir: Path, episode_id: str, out: Path, dpi: int = 150) -> Path:
    """Draw episode ``episode_id`` of a built split with its expert demonstration."""
    picture_format(out)
    split = SplitData(split_dir)
    spec = split.spec(episode_id)
    info = split.episodes[episode_id]
    demos_path = Path(split_dir) / "demonstrations.parquet"
    if not table_exists(demos_path):
        raise EmtpError(
            f"{demos_path}: no expert demonstrations there (a public split has none); "
            "draw a submission with 'render rollout'"
        )
    demos = read_table(demos_path, DemonstrationRow)
    ids = demos.column("episode_id").to_pylist()
    if episode_id not in ids:
        raise EmtpError(f"{demos_path}: no demonstration of episode {episode_id}")
    actions = demos.column("actions")[ids.index(episode_id)].as_py()
    replayed = trace_actions(split, info, actions, str(demos_path))
    world = split.world_of(info)
    return render_scene(
        world.scene,
        out,
        agents=list(spec.starts),
        paths=replayed.paths,
        targets=episode_targets(split, info),
        title=episode_title(info, f"expert L = {info.expert_steps}"),
        caption=episode_caption(episode_text(split, info), info),
        interactions=replayed.interactions,
        dpi=dpi,
    )
