"""Policies: what the runner drives. A policy receives each step the observations of the
agents still acting and returns their action indices and (with communication) messages.

``PlannerTeam`` holds one :class:`~reference_agents.controller.AgentController` per agent;
each controller sees only its own observation (and the messages in it), so the team is
decentralised even though one object drives it. ``RandomActions`` is the floor baseline.

The oracles read the episode's ground truth here, at reset: Oracle-TD the goal's accepted
receptacle types (Type IV: each object's own clause for its own slot); Oracle-FTA/DTA the
true places of every instance of the task's types (the objects, the candidate and accepted
receptacles, the named one), which every agent's map starts with.
"""

from __future__ import annotations

import weakref

import numpy as np

from emtp_bench import EmtpError
from emtp_bench.policy import EpisodeContext, Policy
from reference_agents.controller import AgentController, Setup, TeamState
from reference_agents.costs import StageFields
from reference_agents.decomposition import TaskModel, goal_slots, task_model
from reference_agents.instruction import ParsedTask, parse_instruction
from reference_agents.knowledge import Knowledge
from reference_agents.prior import instances_of, prior_of
from reference_agents.registry import AgentConfig, parse_agent

_FIELDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def stage_fields_of(world) -> StageFields:
    """The (cached) staged cost fields of a compiled world's grid."""
    fields = _FIELDS.get(world)
    if fields is None:
        fields = StageFields(world.grid)
        _FIELDS[world] = fields
    return fields


def revealed_types(task: TaskModel, accepted: tuple[str, ...]) -> tuple[str, ...]:
    """The types an oracle allocation knows every instance of."""
    types = [*task.objects, *task.ranking, *accepted]
    if task.put_receptacle:
        types.append(task.put_receptacle)
    return tuple(dict.fromkeys(types))


class OracleNeedsAnswersError(EmtpError):
    """An Oracle-TD agent on a public split: it reads the goal, which the release withholds."""

    def __init__(self, agent: str, episode_id: str):
        super().__init__(
            f"agent '{agent}' uses Oracle-TD, which reads the episode's goal, and episode "
            f"{episode_id} is on a public split whose answers are withheld: run it on the full "
            "build, or give it the release's private answer key (SplitEpisodes(..., answers=KEY))"
        )


class PlannerTeam:
    """The heuristic planners (any decomposition x allocation x communication)."""

    def __init__(self, config: AgentConfig, reader: str = "auto", shared: bool = True):
        self.config = config
        self.shared = shared  # one common knowledge and allocation per team (else per agent)
        self.name = config.name
        self.communication = config.communication
        self.reader = reader
        self.parsed: ParsedTask | None = None
        self.controllers: list[AgentController] = []
        self.trace_jobs: list[list[str | None]] = []
        self.trace_receptacles: list[list[str | None]] = []

    def reset(self, context: EpisodeContext, env) -> None:
        world = context.world
        spec = context.spec
        parsed = parse_instruction(context.instruction, context.kb, self.reader)
        if parsed is None:  # unreadable: act on nothing, explore, stop
            parsed = ParsedTask("I", "put", (), None, "none")
        self.parsed = parsed
        kinds = tuple(sorted({room.kind for room in world.scene.rooms})) or (world.scene.kind,)
        task = task_model(parsed, context.kb, world.rules, kinds)
        starts = tuple(world.grid.state(i, j, h) for i, j, h in spec.starts)
        active = (0,) if self.config.single else tuple(range(spec.n_agents))
        oracle_td = self.config.decomposition == "oracle"
        if oracle_td and spec.goal is None:
            raise OracleNeedsAnswersError(self.name, context.episode_id)
        slots = goal_slots(spec.goal, world.rules, task) if oracle_td else ()
        accepted = tuple(dict.fromkeys(r for slot in slots for r in slot))
        oracle_ta = self.config.allocation.startswith("oracle")
        prior = prior_of(world)
        table = instances_of(world)
        common = Knowledge(prior, table, starts) if self.communication and self.shared else None
        setup = Setup(
            world=world,
            prior=prior,
            table=table,
            task=task,
            starts=starts,
            active=active,
            communication=self.communication,
            decomposition=self.config.decomposition,
            allocation=self.config.allocation,
            oracle_receptacles=accepted,
            seed=context.seed,
            holder_rule=self.config.allocation != "random",
            revealed=revealed_types(task, accepted) if oracle_ta else (),
            stage_fields=stage_fields_of(world) if oracle_ta else None,
            oracle_slots=slots,
            team=TeamState(common) if self.shared else None,
        )
        self.controllers = [AgentController(a, setup, env) for a in range(spec.n_agents)]
        self.names = list(env.possible_agents)
        self.step = 0
        self.trace_jobs = []
        self.trace_receptacles = []

    def act(self, observations):
        actions: dict[str, int] = {}
        messages: dict[str, str] = {}
        jobs: list[str | None] = [None] * len(self.names)
        receptacles: list[str | None] = [None] * len(self.names)
        for a, name in enumerate(self.names):
            if name not in observations:
                continue
            controller = self.controllers[a]
            action, message = controller.act(observations[name], self.step)
            actions[name] = action
            if message is not None:
                messages[name] = message
            jobs[a] = controller.job
            receptacles[a] = controller.receptacle
        self.trace_jobs.append(jobs)
        self.trace_receptacles.append(receptacles)
        self.step += 1
        return actions, messages

    def diagnostics(self) -> dict[str, list]:
        return {"allocation": self.trace_jobs, "predicted_receptacles": self.trace_receptacles}


class RandomActions:
    """Uniform random actions among navigation and the interactions the mask allows."""

    communication = False

    def __init__(self, name: str = "random"):
        self.name = name

    def reset(self, context: EpisodeContext, env) -> None:
        self.rng = np.random.default_rng([context.seed, 99])
        self.n_nav = 4  # MoveAhead, RotateLeft, RotateRight, Wait (never Stop)

    def act(self, observations):
        actions = {}
        for name in sorted(observations):
            mask = np.asarray(observations[name]["action_mask"])
            options = np.concatenate([np.arange(self.n_nav), np.flatnonzero(mask[5:]) + 5]).astype(
                np.int64
            )
            actions[name] = int(options[int(self.rng.integers(len(options)))])
        return actions, {}


def make_policy(name: str, reader: str = "auto", shared: bool = True) -> Policy:
    """A fresh policy for an agent name (see :mod:`reference_agents.registry`);
    ``shared=False`` gives every planner its own common knowledge and allocations (the
    plain definition the shared team must equal)."""
    config = parse_agent(name)
    if config.kind == "random":
        return RandomActions(config.name)
    return PlannerTeam(config, reader=reader, shared=shared)


__all__ = ["OracleNeedsAnswersError", "PlannerTeam", "RandomActions", "make_policy"]
