"""The learned agents: the trained planner driving the learnable sub-goal environment.

A variant is ``learned[-single][-<td>-<ta>][-nocomm]`` (:func:`parse_variant`; ``learned``
alone is ``learned-dtd-dta``), the paper's Table III and IV methods built from the learned
parts, with the project's meaning of the names (docs/agents.md):

1. task decomposition fills each instruction object's implicit receptacle; the chain of an
   object is pick X, heat/cool/clean/put X on its receptacle and, for Type III, put X on the
   named receptacle (:func:`decompose`).

   * **FTD** takes the knowledge base's top candidate for (action, objects) in the scene's
     room kinds (:func:`reference_agents.decomposition.candidate_ranking`), once, from the
     language alone;
   * **DTD** runs the learned receptacle predictor on the agents' current semantic-map
     features every step, over the knowledge base's candidates (all types when the KB has
     none), so the choice moves with what the agents have seen;

2. task allocation gives every open chain an agent by a Hungarian assignment
   (``scipy.optimize.linear_sum_assignment``) of chains to agents, in rounds when chains
   outnumber agents, over the learned distance predictor's steps from each agent to the
   chain's next target type; agents left over race for their cheapest chain; a chain whose
   object an agent carries stays with it (:func:`allocate`).

   * **FTA** solves it once, at the first step, and each agent works through its queue;
   * **DTA** re-solves it every step with the distances predicted from the current maps
     (``STAY_BONUS`` steps favour an agent's current chain);

3. every step, each agent with a chain interacts with its sub-task's target when the
   action mask says the interaction succeeds now, and otherwise takes the sub-goal
   predictor's most likely move (dx, dy, rotation) among those not aimed at a cell its map
   shows as wall and not the empty move; after a failed sub-goal, or when it stands where
   it stood at one of its last ``RECENT`` steps (in place, or going back and forth), the
   move is drawn from the predicted distribution instead (from
   ``make_rng(episode_seed, "learned")``). An agent without a chain stops.

Communication is the sub-goal predictor's multi-head attention over the agents' fused
features; ``-nocomm`` lets each agent attend to itself only (the same weights; no
teammate's features reach its sub-goal). ``-single`` lets agent 0 act alone (the others
stop at the first step). The submission is the executed low-level joint actions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.learnable import LearnableParallelEnv, make_learnable_env
from emtp_bench.learnable.semantic_map import RADIUS, WALL
from emtp_bench.learnable.spaces import N_TYPES
from emtp_bench.learnable.vocab import INSTRUCTION_ACTIONS, MAX_OBJECTS, TYPE_IDS, TYPES
from emtp_bench.policy import episode_seed
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.rng import make_rng
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.subgoal import FIRST_INTERACTION, REACH, SubgoalParallelEnv
from emtp_bench.sim.transition import RESULT_CODES
from reference_agents.decomposition import candidate_ranking
from reference_agents.learned.model import DISTANCE_SCALE, Planner
from reference_agents.learned.samples import NO_SUBGOAL
from reference_agents.learned.variants import Variant, parse_variant

PICK, PUT = 1, 2  # sub-task verbs: interaction kind + 1
VERB_OF_ACTION = {"heat": 3, "cool": 4, "clean": 5, "put": 2, "throw": 2}
STAY = (REACH, REACH, 0)
FAILED = RESULT_CODES.index("subgoal_failed") + 1
INF = 1e6
RECENT = 4  # sub-goal steps: back at a pose held this recently counts as stuck
STAY_BONUS = 3.0  # steps: DTA keeps an agent on its chain unless another is this much nearer
Subtask = tuple[int, int, int]  # verb, object type id, receptacle type id


def decompose(instruction: np.ndarray, receptacles: list[int]) -> list[list[Subtask]]:
    """Chains of (verb, object type id, receptacle type id), one per instruction object."""
    task_type = TASK_TYPES[int(instruction[0]) - 1]
    verb = VERB_OF_ACTION[INSTRUCTION_ACTIONS[int(instruction[1]) - 1]]
    chains = []
    for slot in range(MAX_OBJECTS):
        obj = int(instruction[2 + slot])
        if obj == 0:
            continue
        chain = [(PICK, obj, 0), (verb, obj, receptacles[slot])]
        if task_type == "III" and int(instruction[-1]):
            chain.append((PUT, obj, int(instruction[-1])))
        chains.append(chain)
    return chains


def allocate(cost: np.ndarray, spare: bool = False) -> list[list[int]]:
    """Chains per agent: Hungarian rounds over ``cost`` (agents x chains; ``INF`` closed)
    until every chain has an agent; with ``spare`` an agent left without one takes its
    cheapest open chain."""
    n_agents, n_chains = cost.shape
    queues: list[list[int]] = [[] for _ in range(n_agents)]
    left = list(range(n_chains))
    while left:
        rows, cols = linear_sum_assignment(cost[:, left])
        taken = set()
        for r, c in sorted(zip(rows.tolist(), cols.tolist(), strict=True)):
            if cost[r, left[c]] < INF:
                queues[r].append(left[c])
                taken.add(c)
        if not taken:
            break  # the rest are closed to every agent
        left = [c for k, c in enumerate(left) if k not in taken]
    if spare and n_chains:
        for r in range(n_agents):
            if not queues[r] and cost[r].min() < INF:
                queues[r].append(int(cost[r].argmin()))
    return queues


def interaction_index(subtask: Subtask) -> int | None:
    """The sub-goal index of a sub-task's interaction (None without a target type)."""
    verb, obj, receptacle = subtask
    target = obj if verb == PICK else receptacle
    if not verb or not target:
        return None
    return FIRST_INTERACTION + (verb - 1) * N_TYPES + target - 1


def kb_candidates(kb: KnowledgeBase, world, instruction: np.ndarray) -> list[list[int]]:
    """Per instruction object slot, the knowledge base's receptacle candidates (type ids,
    best first) in the scene's room kinds; Type IV ranks each object on its own."""
    rules = world.rules
    kinds = tuple(sorted({room.kind for room in world.scene.rooms})) or (world.scene.kind,)
    action = INSTRUCTION_ACTIONS[int(instruction[1]) - 1]
    objects = tuple(TYPES[int(t) - 1] for t in instruction[2 : 2 + MAX_OBJECTS] if t)
    tidy = TASK_TYPES[int(instruction[0]) - 1] == "IV"
    shared = () if tidy else candidate_ranking(kb, rules, action, objects, kinds)
    out = []
    for slot in range(MAX_OBJECTS):
        if slot >= len(objects):
            out.append([])
            continue
        ranking = candidate_ranking(kb, rules, action, (objects[slot],), kinds) if tidy else shared
        out.append([TYPE_IDS[r] for r in ranking if r in TYPE_IDS])
    return out


@dataclass
class Chain:
    """One instruction object's progress: ``stage`` indexes its sub-tasks."""

    slot: int
    obj: int
    stage: int = 0
    holder: int | None = None
    length: int = 2

    @property
    def done(self) -> bool:
        return self.stage >= self.length


@dataclass
class Episode:
    """The per-episode state of a learned team."""

    chains: list[Chain]
    receptacles: list[int]
    queues: list[list[int]] = field(default_factory=list)
    current: list[int | None] = field(default_factory=list)


def holdings(state: Episode, n: int) -> list[int | None]:
    """Per agent, the chain whose object it carries (None when its hands are empty)."""
    holding: list[int | None] = [None] * n
    for c, chain in enumerate(state.chains):
        if chain.holder is not None and not chain.done:
            holding[chain.holder] = c
    return holding


def current_subtasks(state: Episode, plans, live: list[int]) -> list[Subtask]:
    """Each live agent's sub-task now: its chain's stage, or (0, 0, 0) without a chain."""
    return [
        plans[state.current[a]][state.chains[state.current[a]].stage]
        if state.current[a] is not None
        else (0, 0, 0)
        for a in live
    ]


def joint_scores(dx: torch.Tensor, dy: torch.Tensor, rot: torch.Tensor) -> torch.Tensor:
    """(agents, 9, 9, 4) log-probabilities of every sub-goal move, staying put excluded."""
    scores = (
        torch.log_softmax(dx, -1)[:, :, None, None]
        + torch.log_softmax(dy, -1)[:, None, :, None]
        + torch.log_softmax(rot, -1)[:, None, None, :]
    )
    scores[:, STAY[0], STAY[1], STAY[2]] = -1e9
    return scores


def advance(state: Episode, acting: dict[str, tuple[int, Subtask]], infos: dict) -> None:
    """Move each chain whose interaction succeeded to its next stage (and its holder)."""
    for name, (a, subtask) in acting.items():
        if infos[name]["result"] == "ok":
            chain = state.chains[state.current[a]]
            chain.stage += 1
            released = chain.done or subtask[0] == PUT
            chain.holder = None if released else a


@dataclass
class EpisodeStart:
    """What an episode's loop starts from: the env after ``reset()``, the instruction's
    knowledge-base candidates, the team's state, the episode's rng, and per agent the last
    sub-goal and the poses before its last steps (``recent``)."""

    env: LearnableParallelEnv
    observations: dict
    names: list[str]
    instruction: np.ndarray
    candidates: list[list[int]]
    state: Episode
    team: set[int]
    rng: np.random.Generator
    prev: list[int]
    recent: list[list[int]]


class LearnedAgent:
    """Runs episodes of a split with a trained :class:`Planner` as one :class:`Variant`."""

    def __init__(self, model: Planner, split: SplitData, variant: Variant | str = "learned"):
        """``variant``: a :class:`Variant` or its name."""
        self.model = model
        self.split = split
        self.variant = parse_variant(variant) if isinstance(variant, str) else variant
        self.name = self.variant.name
        kb_dir = split.path.parent / "kb"
        self.kb = KnowledgeBase.load(kb_dir) if kb_dir.is_dir() else KnowledgeBase.bundled()

    # allocation ------------------------------------------------------------------------------
    @staticmethod
    def _target(chain: Chain, subtasks: list[Subtask]) -> int:
        verb, obj, receptacle = subtasks[chain.stage]
        return obj if verb == PICK else receptacle

    def _costs(self, state: Episode, plans, distances, live: list[int], holding) -> np.ndarray:
        cost = np.full((len(live), len(state.chains)), INF)
        for row, a in enumerate(live):
            for c, chain in enumerate(state.chains):
                if chain.done or (chain.holder is not None and chain.holder != a):
                    continue
                if chain.holder == a:
                    cost[row, c] = 0.0
                elif holding[a] is None:
                    target = self._target(chain, plans[c])
                    cost[row, c] = distances[row, target - 1] if target else INF
        return cost

    def _assign(self, state: Episode, plans, distances, live, holding, first: bool) -> None:
        """Update ``state.current`` (each agent's chain or None) for this step."""
        n = len(state.current)
        if self.variant.allocation == "fta":
            if first:
                cost = self._costs(state, plans, distances, live, holding)
                queues = allocate(cost, spare=True)
                state.queues = [[] for _ in range(n)]
                for row, a in enumerate(live):
                    state.queues[a] = queues[row]
            for a in live:
                queue = state.queues[a]
                while queue and (
                    state.chains[queue[0]].done
                    or state.chains[queue[0]].holder not in (None, a)
                    or (holding[a] is not None and holding[a] != queue[0])
                ):
                    queue.pop(0)
                state.current[a] = queue[0] if queue else None
            return
        cost = self._costs(state, plans, distances, live, holding)
        for row, a in enumerate(live):
            c = state.current[a]
            if c is not None and cost[row, c] < INF:
                cost[row, c] = max(0.0, cost[row, c] - STAY_BONUS)
        queues = allocate(cost, spare=True)
        for row, a in enumerate(live):
            state.current[a] = queues[row][0] if queues[row] else None

    # an episode ------------------------------------------------------------------------------
    def _blocked(self, candidates: list[list[int]]) -> torch.Tensor:
        """bool (MAX_OBJECTS, N_TYPES + 1): receptacle logits DTD never picks (type id 0, and
        the types outside a slot's knowledge-base candidates when it has some)."""
        blocked = torch.zeros(MAX_OBJECTS, N_TYPES + 1, dtype=torch.bool)
        for slot, types in enumerate(candidates):
            if types:
                blocked[slot] = True
                blocked[slot, types] = False
        blocked[:, 0] = True
        return blocked

    def start(self, episode_id: str) -> EpisodeStart:
        """A fresh sub-goal env on ``episode_id``, reset, and the team's initial state."""
        env = make_learnable_env(
            self.split, episode_id, communication=False, action_space="subgoal"
        )
        observations, _ = env.reset()
        names = list(env.possible_agents)
        n = len(names)
        instruction = observations[names[0]]["instruction"]
        task_type = TASK_TYPES[int(instruction[0]) - 1]
        slots = [s for s in range(MAX_OBJECTS) if int(instruction[2 + s])]
        length = 3 if task_type == "III" and int(instruction[-1]) else 2
        return EpisodeStart(
            env=env,
            observations=observations,
            names=names,
            instruction=instruction,
            candidates=kb_candidates(self.kb, env.world, instruction),
            state=Episode(
                chains=[Chain(s, int(instruction[2 + s]), length=length) for s in slots],
                receptacles=[],
                current=[None] * n,
            ),
            team=set([0] if self.variant.single else range(n)),
            rng=make_rng(episode_seed(episode_id), "learned"),
            prev=[NO_SUBGOAL] * n,
            recent=[[] for _ in range(n)],
        )

    @torch.inference_mode()
    def run(self, episode_id: str) -> dict:
        """One episode's submission line (a dict of ``episode_id`` and ``actions``)."""
        start = self.start(episode_id)
        env, observations, names = start.env, start.observations, start.names
        instruction, candidates, state = start.instruction, start.candidates, start.state
        team, rng, prev, recent = start.team, start.rng, start.prev, start.recent
        model = self.model
        variant = self.variant
        dtd, dta = variant.decomposition == "dtd", variant.allocation == "dta"
        n = len(names)
        instruction_t = torch.as_tensor(instruction).unsqueeze(0)
        blocked = self._blocked(candidates)
        present: dict[int, torch.Tensor] = {}
        first = True
        while env.agents:
            active = set(env.agents)
            actions: dict[str, int] = {}
            live = []
            for a, name in enumerate(names):
                if name in active:
                    if a in team:
                        live.append(a)
                    else:
                        actions[name] = 0  # Stop: single-agent runs
            if not live:
                env.step(actions)
                continue
            k = len(live)
            if k not in present:
                present[k] = torch.ones(1, k, dtype=torch.bool)
            obs_live = [observations[names[a]] for a in live]
            maps = np.stack([obs["map"] for obs in obs_live]).astype(np.float32)
            sm, spatial = model.encode(torch.from_numpy(maps))
            if first or dtd:
                if dtd:
                    logits = model.receptacles(sm.unsqueeze(0), instruction_t, present[k])[0]
                    state.receptacles = logits.masked_fill(blocked, -1e9).argmax(-1).tolist()
                else:
                    state.receptacles = [c[0] if c else 0 for c in candidates]
            plans = decompose(instruction, state.receptacles)
            plans = plans[: len(state.chains)]
            distances = np.full((k, N_TYPES), INF)
            if first or dta:
                needed = sorted({t for plan in plans for _, o, r in plan for t in (o, r) if t})
                if needed:
                    channels = np.array(needed) - 1
                    near = model.distances(sm, spatial, torch.from_numpy(channels)).numpy()
                    distances[:, channels] = near * DISTANCE_SCALE
            self._assign(state, plans, distances, live, holdings(state, n), first)
            first = False
            subtasks = current_subtasks(state, plans, live)
            # each agent's move: Stop without a chain, else its interaction when the mask
            # says it succeeds now, else a sub-goal move (None until the scores are known)
            moves: list[int | None] = []
            for row, a in enumerate(live):
                act = interaction_index(subtasks[row])
                if state.current[a] is None:
                    moves.append(0)
                elif act is not None and obs_live[row]["action_mask"][act]:
                    moves.append(act)
                else:
                    moves.append(None)
            scores = None
            if None in moves:
                dx, dy, rot, _ = model.subgoals(
                    sm.unsqueeze(0),
                    spatial.unsqueeze(0),
                    torch.tensor([subtasks]),
                    torch.tensor([[prev[a] for a in live]]),
                    torch.tensor([[int(obs["held"]) for obs in obs_live]]),
                    torch.tensor([[int(obs["last_result"]) for obs in obs_live]]),
                    present[k],
                    communicate=variant.communication,
                )
                scores = joint_scores(dx, dy, rot)
            agents = env.world_state.agents
            acting: dict[str, tuple[int, Subtask]] = {}
            for row, a in enumerate(live):
                name = names[a]
                move = moves[row]
                if move is None:
                    obs = obs_live[row]
                    pose = agents[a].pose
                    stuck = pose in recent[a]
                    move = self._move(scores[row], obs["map"], obs, stuck, rng)
                    recent[a] = (recent[a] + [pose])[-RECENT:]
                elif move:
                    acting[name] = (a, subtasks[row])
                    recent[a] = []  # an interaction is progress, not a loop
                actions[name] = move
                prev[a] = move
            observations, _, _, _, infos = env.step(actions)
            advance(state, acting, infos)
        return {"episode_id": episode_id, "actions": env.low_level_actions}

    @staticmethod
    def _move(scores: torch.Tensor, sem_map: np.ndarray, obs, stuck: bool, rng) -> int:
        """The sub-goal move: the best-scoring one not aimed at a seen wall (drawn from the
        scores after a failure or when the agent did not move)."""
        near = slice(RADIUS - REACH, RADIUS + REACH + 1)
        wall = sem_map[WALL, near, near]
        # grid row RADIUS - dy is dy cells ahead, column RADIUS + dx is dx cells to the right
        blocked = torch.from_numpy(np.ascontiguousarray(wall[::-1].T.astype(bool)))  # [dx, dy]
        scores = scores.masked_fill(blocked[:, :, None], -1e9)
        flat = scores.reshape(-1)
        if obs["last_result"] == FAILED or stuck:
            p = torch.softmax(flat, -1).double().numpy()
            choice = int(rng.choice(len(p), p=p / p.sum()))
        else:
            choice = int(flat.argmax())
        i, rest = divmod(choice, 36)
        j, r = divmod(rest, 4)
        return SubgoalParallelEnv.move_index(i - REACH, j - REACH, r)
