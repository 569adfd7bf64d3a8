"""The learned agent: the trained planner driving the learnable sub-goal environment.

Per episode, from the first observations of all agents:

1. task decomposition: the receptacle predictor names each instruction object's
   receptacle type; the instruction's type then gives each object's chain of sub-tasks
   (pick X; heat/cool/clean/put X on the receptacle; Type III then puts X on its explicit
   receptacle);
2. task allocation: the distance predictor's distance from every agent to every chain's
   object type is the cost of a Hungarian assignment (``scipy.optimize.linear_sum_assignment``)
   of chains to agents, in rounds when there are more chains than agents, so that every
   chain has an agent; agents left without a chain stop;
3. each sub-goal step, every acting agent interacts with its sub-task's target when the
   action mask says the interaction succeeds now, stops once its chains are done, and
   otherwise takes the sub-goal predictor's most likely move (dx, dy, rotation; never the
   empty move), drawn from the predicted distribution instead after a failed sub-goal or a
   step that left it where it was (from ``make_rng(episode_seed, "learned")``).

Decomposition and allocation are made once, at the first step (the paper re-plans every
step). The submission is the executed low-level joint actions.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from emtp_bench.learnable import make_learnable_env
from emtp_bench.learnable.spaces import N_TYPES
from emtp_bench.learnable.vocab import INSTRUCTION_ACTIONS, MAX_OBJECTS
from emtp_bench.policy import episode_seed
from emtp_bench.records.task import TASK_TYPES
from emtp_bench.rng import make_rng
from emtp_bench.scoring.split import SplitData
from emtp_bench.sim.subgoal import FIRST_INTERACTION, REACH, SubgoalParallelEnv
from emtp_bench.sim.transition import RESULT_CODES
from reference_agents.learned.model import DISTANCE_SCALE, Planner
from reference_agents.learned.samples import NO_SUBGOAL

PICK, PUT = 1, 2  # sub-task verbs: interaction kind + 1
VERB_OF_ACTION = {"heat": 3, "cool": 4, "clean": 5, "put": 2, "throw": 2}
STAY = (REACH, REACH, 0)
FAILED = RESULT_CODES.index("subgoal_failed") + 1


def decompose(instruction: np.ndarray, receptacles: list[int]) -> list[list[tuple[int, int, int]]]:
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


def allocate(cost: np.ndarray) -> list[list[int]]:
    """Chains per agent: Hungarian rounds over ``cost`` (agents x chains) until every chain
    has an agent."""
    n_agents, n_chains = cost.shape
    queues: list[list[int]] = [[] for _ in range(n_agents)]
    left = list(range(n_chains))
    while left:
        rows, cols = linear_sum_assignment(cost[:, left])
        for r, c in sorted(zip(rows.tolist(), cols.tolist(), strict=True)):
            queues[r].append(left[c])
        left = [c for k, c in enumerate(left) if k not in set(cols.tolist())]
    return queues


def interaction_index(subtask: tuple[int, int, int]) -> int:
    verb, obj, receptacle = subtask
    target = obj if verb == PICK else receptacle
    return FIRST_INTERACTION + (verb - 1) * N_TYPES + target - 1


class LearnedAgent:
    """Runs episodes of a split with a trained :class:`Planner`."""

    name = "learned"

    def __init__(self, model: Planner, split: SplitData):
        self.model = model
        self.split = split

    @torch.no_grad()
    def _features(self, observations, names):
        maps = np.stack([observations[n]["map"] for n in names]).astype(np.float32)
        return self.model.encode(torch.from_numpy(maps))

    @torch.no_grad()
    def run(self, episode_id: str) -> dict:
        env = make_learnable_env(
            self.split, episode_id, communication=False, action_space="subgoal"
        )
        observations, _ = env.reset()
        names = list(env.possible_agents)
        n = len(names)
        model = self.model
        sm, spatial = self._features(observations, names)
        instruction = observations[names[0]]["instruction"]
        present = torch.ones(1, n, dtype=torch.bool)
        logits = model.receptacles(
            sm.unsqueeze(0), torch.as_tensor(instruction).unsqueeze(0), present
        )
        logits[..., 0] = -1e9  # a receptacle is a type
        receptacles = logits[0].argmax(-1).tolist()
        chains = decompose(instruction, receptacles)
        distances = model.distances(sm, spatial).numpy() * DISTANCE_SCALE  # (n, C)
        cost = np.array([[distances[a, chain[0][1] - 1] for chain in chains] for a in range(n)])
        queues = [[s for c in chain_ids for s in chains[c]] for chain_ids in allocate(cost)]
        rng = make_rng(episode_seed(episode_id), "learned")
        prev = [NO_SUBGOAL] * n
        last_pose = [None] * n
        while env.agents:
            active = [a for a, name in enumerate(names) if name in env.agents]
            sm, spatial = self._features(observations, [names[a] for a in active])
            subtasks = [queues[a][0] if queues[a] else (0, 0, 0) for a in active]
            dx, dy, rot, _ = model.subgoals(
                sm.unsqueeze(0),
                spatial.unsqueeze(0),
                torch.tensor([subtasks]),
                torch.tensor([[prev[a] for a in active]]),
                torch.tensor([[observations[names[a]]["held"] for a in active]]),
                torch.tensor([[observations[names[a]]["last_result"] for a in active]]),
                torch.ones(1, len(active), dtype=torch.bool),
            )
            scores = (
                torch.log_softmax(dx, -1)[:, :, None, None]
                + torch.log_softmax(dy, -1)[:, None, :, None]
                + torch.log_softmax(rot, -1)[:, None, None, :]
            )  # (agents, 9, 9, 4)
            scores[:, STAY[0], STAY[1], STAY[2]] = -1e9
            actions, acting = {}, {}
            for row, a in enumerate(active):
                name = names[a]
                obs = observations[name]
                pose = env.world_state.agents[a].pose
                if not queues[a]:
                    move = 0
                elif obs["action_mask"][interaction_index(queues[a][0])]:
                    move = interaction_index(queues[a][0])
                    acting[name] = a
                else:
                    flat = scores[row].reshape(-1)
                    if obs["last_result"] == FAILED or last_pose[a] == pose:
                        p = torch.softmax(flat, -1).double().numpy()
                        choice = int(rng.choice(len(p), p=p / p.sum()))
                    else:
                        choice = int(flat.argmax())
                    i, rest = divmod(choice, 36)
                    j, r = divmod(rest, 4)
                    move = SubgoalParallelEnv.move_index(i - REACH, j - REACH, r)
                actions[name] = move
                prev[a] = move
                last_pose[a] = pose
            observations, _, _, _, infos = env.step(actions)
            for name, a in acting.items():
                if infos[name]["result"] == "ok":
                    queues[a].pop(0)
        return {"episode_id": episode_id, "actions": env.low_level_actions}
