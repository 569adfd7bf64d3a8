"""Episodes and demonstrations for the tasks of one scene.

For each task: compile the (masked) world, build the chains and the expert's memoised
routes once, then for each episode place the agents (:mod:`emtp_bench.episodes.placement`,
recording the placement level), plan with the expert, whose plan has been replayed through
the simulator (once, by the expert): it must reach the goal in exactly ``L`` joint steps,
or the build stops with the episode id. ``max_steps = max(MAX_STEPS_MIN, MAX_STEPS_FACTOR * L)``.

The report counts dropped episodes by reason, plans repaired for collisions, episodes per
placement level, and names every scene that has tasks but no episode with the reasons.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

from emtp_bench.episodes.chains import build_chains
from emtp_bench.episodes.expert import plan_episode
from emtp_bench.episodes.paths import ExpertError
from emtp_bench.episodes.placement import placer
from emtp_bench.episodes.routes import Routes
from emtp_bench.errors import EmtpError
from emtp_bench.records.episode import DemonstrationRow, EpisodeRow
from emtp_bench.records.task import TaskRow
from emtp_bench.rng import make_rng
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.scatter import scattered_moves
from emtp_bench.sim.rules import Rules
from emtp_bench.sim.world import World
from emtp_bench.tasks.sampler import spec_of_row


class DemonstrationMismatch(EmtpError):
    """An expert demonstration did not replay to its goal in exactly L steps."""


@dataclass(frozen=True)
class EpisodeConfig:
    per_task: int = 5
    n_agents: int = 3
    max_steps_factor: int = 3
    max_steps_min: int = 100
    placement_attempts: int = 3


@dataclass
class EpisodeReport:
    episodes: int = 0
    dropped: Counter = field(default_factory=Counter)
    collision_repairs: int = 0
    placement_levels: Counter = field(default_factory=Counter)  # level -> episodes
    #: scene id -> "reason n, ..." for scenes with tasks but no episode
    scenes_without_episodes: dict = field(default_factory=dict)


def demonstration_text(world: World, joint_actions) -> list[list[str | None]]:
    return [
        [None if a is None else a.text(world.object_ids) for a in joint] for joint in joint_actions
    ]


def episodes_for_scene(
    scene: Scene,
    tasks: Sequence[TaskRow],
    rules: Rules,
    split: str,
    config: EpisodeConfig,
    seed: int,
    report: EpisodeReport,
) -> tuple[list[EpisodeRow], list[DemonstrationRow]]:
    """Episodes (and their demonstrations) of every task of ``scene``."""
    hard = scene.kind == "house"
    episodes: list[EpisodeRow] = []
    demos: list[DemonstrationRow] = []
    worlds: dict[tuple, World] = {}
    dropped: Counter = Counter()
    for task in tasks:
        spec = spec_of_row(task)
        removed = frozenset(task.removed_objects)
        scattered = scattered_moves(task.scattered)
        world = worlds.get((removed, scattered))
        if world is None:
            world = worlds[(removed, scattered)] = World(scene, rules, removed, scattered)
        chains = build_chains(world, spec)
        routes = Routes(world, chains)
        goal = spec.goal()
        lenient = spec.lenient_goal()
        place = placer(world, spec, [routes.single(c) for c in range(len(chains))], hard)
        rng = make_rng(seed, "episodes", task.task_id)
        for n in range(config.per_task):
            episode_id = f"{task.task_id}/e{n}"
            plan = placement = None
            for _attempt in range(config.placement_attempts):
                placement = place(config.n_agents, rng)
                if placement is None:
                    break
                try:
                    plan = plan_episode(world, chains, placement.starts, goal, routes)
                    break
                except ExpertError:
                    plan = None
            if placement is None:
                dropped["placement_impossible"] += 1
                continue
            if plan is None:
                dropped["expert_failed"] += 1
                continue
            starts = placement.starts
            poses = [world.decode(s) for s in starts]
            joint = plan.joint_actions()
            max_steps = max(config.max_steps_min, config.max_steps_factor * plan.makespan)
            check = plan.replayed  # the expert's replay, the goal first holding at L
            if check is None or not check.success or check.success_step != plan.makespan:
                got = "no replay" if check is None else f"{check.reason} after {check.steps} steps"
                raise DemonstrationMismatch(
                    f"episode {episode_id}: the expert demonstration reached {got}, "
                    f"expected success at L = {plan.makespan}"
                )
            if plan.makespan != plan.lower_bound:
                report.collision_repairs += 1
            report.placement_levels[placement.level] += 1
            episodes.append(
                EpisodeRow(
                    episode_id=episode_id,
                    task_id=task.task_id,
                    scene_id=scene.scene_id,
                    split=split,
                    setting="hard" if hard else "easy",
                    task_type=task.task_type,
                    mask_level=task.mask_level,
                    removed_objects=list(task.removed_objects),
                    scattered=list(task.scattered),
                    instruction=task.instruction,
                    n_agents=config.n_agents,
                    starts=[{"i": i, "j": j, "heading": h} for i, j, h in poses],
                    goal=goal.to_dict(),
                    lenient_goal=lenient.to_dict(),
                    max_steps=max_steps,
                    expert_steps=plan.makespan,
                    expert_lower_bound=plan.lower_bound,
                    expert_actions=plan.total_actions,
                    placement_level=placement.level,
                )
            )
            decomposition = spec.decomposition()
            allocation = [
                [
                    s.text()
                    for c in order
                    for s in decomposition.subtasks
                    if s.object == spec.objects[c]
                ]
                for order in plan.allocation
            ]
            demos.append(DemonstrationRow(episode_id, demonstration_text(world, joint), allocation))
            report.episodes += 1
    report.dropped.update(dropped)
    if tasks and not episodes:
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(dropped.items()))
        report.scenes_without_episodes[scene.scene_id] = reasons or "no episode"
    return episodes, demos
