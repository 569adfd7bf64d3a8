"""The learned agents' episode loop in its plain form: :func:`run_reference` calls every
model part every step and gives the same submission as
:meth:`~reference_agents.learned.agent.LearnedAgent.run` (the tests compare them)."""

from __future__ import annotations

import numpy as np
import torch

from emtp_bench.learnable.spaces import N_TYPES
from reference_agents.learned.agent import (
    INF,
    RECENT,
    LearnedAgent,
    Subtask,
    advance,
    current_subtasks,
    decompose,
    holdings,
    interaction_index,
    joint_scores,
)
from reference_agents.learned.model import DISTANCE_SCALE


@torch.no_grad()
def _features(agent: LearnedAgent, observations, names):
    maps = np.stack([observations[n]["map"] for n in names]).astype(np.float32)
    return agent.model.encode(torch.from_numpy(maps))


# decomposition ---------------------------------------------------------------------------
def _receptacles(agent: LearnedAgent, sm, instruction, candidates: list[list[int]]) -> list[int]:
    if agent.variant.decomposition == "ftd":
        return [c[0] if c else 0 for c in candidates]
    present = torch.ones(1, sm.shape[0], dtype=torch.bool)
    logits = agent.model.receptacles(
        sm.unsqueeze(0), torch.as_tensor(instruction).unsqueeze(0), present
    )[0]
    logits[:, 0] = -1e9  # a receptacle is a type
    for slot, types in enumerate(candidates):
        if types:
            allowed = torch.zeros(N_TYPES + 1, dtype=torch.bool)
            allowed[types] = True
            logits[slot] = logits[slot].masked_fill(~allowed, -1e9)
    return logits.argmax(-1).tolist()


@torch.no_grad()
def run_reference(agent: LearnedAgent, episode_id: str) -> dict:
    """:meth:`LearnedAgent.run` as one plain loop (every model call every step)."""
    start = agent.start(episode_id)
    env, observations, names = start.env, start.observations, start.names
    instruction, candidates, state = start.instruction, start.candidates, start.state
    team, rng, prev, recent = start.team, start.rng, start.prev, start.recent
    n = len(names)
    model = agent.model
    first = True
    while env.agents:
        live = [a for a, name in enumerate(names) if name in env.agents]
        actions: dict[str, int] = {}
        for a in live:
            if a not in team:
                actions[names[a]] = 0  # Stop: single-agent runs
        live = [a for a in live if a in team]
        if not live:
            env.step(actions)
            continue
        sm, spatial = _features(agent, observations, [names[a] for a in live])
        if first or agent.variant.decomposition == "dtd":
            state.receptacles = _receptacles(agent, sm, instruction, candidates)
        receptacles = state.receptacles
        plans = decompose(instruction, receptacles)
        plans = [plans[k] for k in range(len(state.chains))]
        needed = sorted({t for plan in plans for _, o, r in plan for t in (o, r) if t})
        distances = np.full((len(live), N_TYPES), INF)
        if needed and (first or agent.variant.allocation == "dta"):
            channels = torch.tensor([t - 1 for t in needed])
            near = model.distances(sm, spatial, channels).numpy() * DISTANCE_SCALE
            distances[:, channels.numpy()] = near
        agent._assign(state, plans, distances, live, holdings(state, n), first)
        first = False
        subtasks = current_subtasks(state, plans, live)
        dx, dy, rot, _ = model.subgoals(
            sm.unsqueeze(0),
            spatial.unsqueeze(0),
            torch.tensor([subtasks]),
            torch.tensor([[prev[a] for a in live]]),
            torch.tensor([[int(observations[names[a]]["held"]) for a in live]]),
            torch.tensor([[int(observations[names[a]]["last_result"]) for a in live]]),
            torch.ones(1, len(live), dtype=torch.bool),
            communicate=agent.variant.communication,
        )
        scores = joint_scores(dx, dy, rot)
        acting: dict[str, tuple[int, Subtask]] = {}
        for row, a in enumerate(live):
            name = names[a]
            obs = observations[name]
            pose = env.world_state.agents[a].pose
            act = interaction_index(subtasks[row])
            if state.current[a] is None:
                move = 0
            elif act is not None and obs["action_mask"][act]:
                move = act
                acting[name] = (a, subtasks[row])
                recent[a] = []  # an interaction is progress, not a loop
            else:
                stuck = pose in recent[a]
                move = agent._move(scores[row], obs["map"], obs, stuck, rng)
                recent[a] = (recent[a] + [pose])[-RECENT:]
            actions[name] = move
            prev[a] = move
        observations, _, _, _, infos = env.step(actions)
        advance(state, acting, infos)
    return {"episode_id": episode_id, "actions": env.low_level_actions}
