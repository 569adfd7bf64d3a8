"""Episodes and demonstrations for the tasks of one scene.

For each task: compile the (masked) world, build the chains and the expert's memoised
routes once, then for each episode place the agents (:mod:`emtp_bench.episodes.placement`,
recording the placement level), plan with the expert, whose plan has been replayed through
the simulator (once, by the expert): it must reach the goal in exactly ``L`` joint steps,
or the build stops with the episode id. ``max_steps = max(MAX_STEPS_MIN, MAX_STEPS_FACTOR * L)``.

**Team quota (Type IV).** A tidy-up task is one that needs a team, but the expert minimises
the makespan and breaks ties by the total number of actions, so a plan that leaves an agent
idle wins whenever a teammate can do two chains within the longest chain's time. A Type IV
episode therefore draws its start poses up to :data:`TEAM_DRAWS` times and keeps the first
draw whose expert plan gives every agent a chain; when no draw does, it keeps the first
draw. First draws come from the task's episode stream as for every type, redraws from a
stream of their own (``make_rng(seed, "team", task_id)``), so each first draw is exactly the
episode a build without the quota has. The expert itself is unchanged (each kept plan is still
its optimum for those starts). The report counts the Type IV episodes, how many of their
first draws (what a single uniform draw gives) and of their kept draws use every agent.

The report counts dropped episodes by reason, plans repaired for collisions, episodes per
placement level, the team quota's figures, and names every scene that has tasks but no
episode with the reasons.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

from emtp_bench.episodes.chains import build_chains
from emtp_bench.episodes.expert import ExpertPlan, plan_episode
from emtp_bench.episodes.paths import ExpertError
from emtp_bench.episodes.placement import Placement, placer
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

#: start-pose draws per Type IV episode while the expert's plan leaves an agent idle
TEAM_DRAWS = 4
TEAM_TYPES = ("IV",)  # task types under the team quota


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
    #: team quota: "episodes" (Type IV), "first_draw_all_agents", "kept_all_agents", "redraws"
    team: Counter = field(default_factory=Counter)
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
        team = task.task_type in TEAM_TYPES
        redraw_rng = make_rng(seed, "team", task.task_id)  # first draws stay those without it
        for n in range(config.per_task):
            episode_id = f"{task.task_id}/e{n}"
            placement, plan = _draw(world, chains, goal, routes, place, rng, config)
            if team and plan is not None:
                first_full = uses_every_agent(plan)
                for _ in range(TEAM_DRAWS - 1):
                    if uses_every_agent(plan):
                        break
                    report.team["redraws"] += 1
                    again = _draw(world, chains, goal, routes, place, redraw_rng, config)
                    if again[1] is not None and uses_every_agent(again[1]):
                        placement, plan = again
                report.team["episodes"] += 1
                report.team["first_draw_all_agents"] += first_full
                report.team["kept_all_agents"] += uses_every_agent(plan)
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


def uses_every_agent(plan: ExpertPlan) -> bool:
    """Whether the plan gives every agent at least one chain."""
    return all(plan.allocation)


def _draw(
    world: World, chains, goal, routes: Routes, place, rng, config: EpisodeConfig
) -> tuple[Placement | None, ExpertPlan | None]:
    """One seeded draw of start poses and the expert's plan for them: up to
    ``config.placement_attempts`` placements while the expert finds no plan; the placement
    is ``None`` when agents cannot be placed at all."""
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
    return placement, plan
