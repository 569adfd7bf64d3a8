"""One agent's controller: perception, messages, decomposition, allocation and the
sub-task state machine, down to one low-level action per step.

Each step an agent

1. learns from the result of its last action (a failed move marks the cell ahead as
   blocked for a while; a successful interaction becomes an event it will report);
2. updates its semantic map from its observation (explored cells of its pose, visible
   instances, instances missing from where they were seen);
3. folds in the teammates' messages (communication on);
4. picks its job: the chain of the object it holds, else its allocation;
5. runs the job's state machine: **find** (explore the frontier until an instance of the
   target type is seen), **pick** (go to an interaction pose of the nearest known instance
   and pick it up), **act** (heat/cool/clean/put on the current receptacle) and, for
   Type III, **put** (on the named receptacle). It re-plans every step, so a newly seen
   target or a failed move changes the path at once;
6. moves along a shortest path on the grid (ties: MoveAhead, RotateLeft, RotateRight),
   around the cells of teammates it knows about.

The pieces live beside this module: :mod:`~reference_agents.perception` (steps 1-3),
:mod:`~reference_agents.motion` (step 6 and stepping aside),
:mod:`~reference_agents.exploration` (the find stage's frontier) and
:mod:`~reference_agents.parking` (where to stop); this module holds the decisions (4-5).

When every chain is done and the decomposition cannot change, or when a fixed
allocation has nothing left for it, the agent moves off doorways and target poses and
sends ``Stop``.

In a Type IV task each chain acts on its own object's implicit slot, and an agent may work
through several chains one after the other (see docs/agents.md, "Type IV").

Under an oracle allocation the map is revealed from step 0 (every instance of the task's
types at its true place), so nothing is explored: the agent walks straight to its targets
along the expert's staged fields (:class:`~reference_agents.costs.StageFields`), which pick
the instance and the pose that make the rest of the chain shortest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from emtp_bench.sim.actions import MOVE_AHEAD, PICKUP, PUT, STOP, WAIT, Action
from emtp_bench.sim.transition import RESULT_CODES
from reference_agents.allocation import Allocator, chain_receptacles, chain_stages, open_jobs
from reference_agents.costs import (
    StageFields,
    chain_costs,
    drop_pool,
    goal_states,
    usable_of,
)
from reference_agents.decomposition import (
    ACT,
    DONE,
    PICK,
    ChainStatus,
    Decomposer,
    Slots,
    TaskModel,
)
from reference_agents.exploration import Explorer
from reference_agents.knowledge import Knowledge
from reference_agents.messages import Outbox
from reference_agents.motion import Motion
from reference_agents.parking import Parking
from reference_agents.perception import Perception
from reference_agents.prior import InstanceTable, MapPrior


class TeamState:
    """What the controllers of one team hold together: with communication the common
    knowledge (built from messages only, the same for every agent at every step, so the
    first agent to act in a step folds that step's messages in) and the allocations
    computed on it in the current step, keyed by everything else they depend on."""

    def __init__(self, common: Knowledge | None):
        self.common = common
        self._step = -1
        self._allocations: dict[tuple, tuple[dict[int, str | None], Any]] = {}

    def allocations(self, step: int) -> dict[tuple, tuple[dict[int, str | None], Any]]:
        """The allocations made on the common knowledge at ``step`` (emptied each step)."""
        if step != self._step:
            self._allocations = {}
            self._step = step
        return self._allocations


@dataclass(frozen=True)
class Setup:
    """What the agents of one episode share before step 0."""

    world: Any  # emtp_bench.sim.World (static tables only are read)
    prior: MapPrior
    table: InstanceTable
    task: TaskModel
    starts: tuple[int, ...]  # start state ids
    active: tuple[int, ...]  # indices of the agents that act
    communication: bool
    decomposition: str
    allocation: str
    oracle_receptacles: tuple[str, ...]  # Oracle-TD's accepted types, every slot's together
    seed: int
    holder_rule: bool = True
    revealed: tuple[str, ...] = ()  # types whose instances oracle allocations know
    stage_fields: StageFields | None = None  # the oracles' cost fields, shared by the team
    oracle_slots: Slots = ()  # Oracle-TD's accepted set per implicit slot (empty otherwise)
    team: TeamState | None = None  # shared by the team's controllers (one per agent if None)


class AgentController:
    """The decision loop of agent ``index`` (see the module docstring)."""

    def __init__(self, index: int, setup: Setup, env):
        self.i = index
        self.setup = setup
        self.env = env
        self.world = setup.world
        self.prior = setup.prior
        self.table = setup.table
        self.task = setup.task
        self.comm = setup.communication
        self.private = Knowledge(setup.prior, setup.table, setup.starts)
        team = setup.team
        if team is None or (self.comm and team.common is None):
            common = Knowledge(setup.prior, setup.table, setup.starts) if self.comm else None
            team = TeamState(common)
        self.team = team
        self.common = team.common if self.comm else None
        for k in (self.private, self.common):
            if k is not None:
                for a in range(len(setup.starts)):
                    if a not in setup.active:
                        k.agent_stopped[a] = True
                if setup.revealed:
                    k.reveal(setup.revealed)
        self.decomposer = Decomposer(setup.decomposition, setup.task, setup.oracle_slots)
        self.allocator = Allocator(setup.allocation, setup.seed)
        self.fields = setup.stage_fields if self.allocator.oracle else None
        self.fix_step = 1 if (setup.allocation == "fta" and self.comm) else 0
        self.outbox = Outbox()
        rng = np.random.default_rng([setup.seed, index, 17])
        self.relevant = set(setup.task.objects) | set(setup.task.ranking)
        if setup.task.put_receptacle:
            self.relevant.add(setup.task.put_receptacle)
        self.relevant |= set(setup.oracle_receptacles)
        self.motion = Motion(
            index, self.world, self.prior, self.private, self.comm, rng, self.fields
        )
        self.explorer = Explorer(index, self.prior, self.private, self.comm, self.motion)
        self.parking = Parking(
            index, self.prior, self.private, self.task, self.relevant, self.motion
        )
        self.senses = Perception(
            index,
            self.table,
            self.task,
            self.relevant,
            self.private,
            self.common,
            self.outbox,
            self.motion,
        )
        self.last_action: Action | None = None
        self.last_held = -1
        self.job: str | None = None
        self.receptacle: str | None = None
        self.stopped = False
        self.acting = index in setup.active

    # ------------------------------------------------------------------------------------
    def act(self, obs: dict[str, Any], step: int) -> tuple[int, str | None]:
        """The action index for this step and the message to send (None without comm)."""
        pose = obs["pose"]
        i, j, heading = pose.tolist() if isinstance(pose, np.ndarray) else (int(v) for v in pose)
        state = self.world.state_of(i, j, heading)
        held = int(obs["held"]) - 1
        code = int(obs["last_result"])
        result = RESULT_CODES[code - 1] if code > 0 else None
        self.senses.learn(self.last_action, self.last_held, result, state, step)
        self.senses.perceive(obs, state, held, step)
        if self.comm:
            self.senses.read_messages(obs.get("messages", "{}"), step)
        action = self._decide(obs, state, held, step)
        self.last_action = action
        self.last_held = held
        if action.code == STOP:
            self.stopped = True
        message = None
        if self.comm:
            nxt = state >> 2
            if action.code == MOVE_AHEAD and self.world.ahead[state] >= 0:
                nxt = self.world.ahead[state] >> 2
            base = {
                "p": state,
                "n": nxt,
                "w": self.motion.want,
                "h": held,
                "j": self.job or "",
                "x": self.explorer.target,
            }
            if action.code == STOP:
                base["z"] = 1
            message, body = self.outbox.pack(base)
            self.senses.pending_own = body
        return self.env.encode_action(action), message

    # decisions ----------------------------------------------------------------------------
    def _decide(self, obs: dict[str, Any], state: int, held: int, step: int) -> Action:
        if not self.acting:
            self.job = None
            return Action(STOP)
        self.motion.want = -1
        if self.comm:
            aside = self.motion.step_aside(state, held, self.job, step)
            if aside is not None:
                return aside
        k = self.private
        slots = self.decomposer.slots(k)
        self.receptacle = slots[0][0] if slots[0] else None
        jobs, statuses = open_jobs(self.task, k, slots, me=self.i)
        if all(st.stage == DONE for st in statuses) and self.decomposer.final(k):
            self.job = None
            return self.parking.park(state, step, STOP)
        own = next((c for c, st in enumerate(statuses) if st.holder == self.i), None)
        if own is not None and self.setup.holder_rule:
            self.job = f"c{own}"
            if self.task.tidy and self.allocator.is_fixed and self.allocator.fixed is None:
                self._allocate(step)  # Type IV: a carrier fixes its queue with the team
        else:
            self.job = self._allocate(step)
        if self.job is None:
            return self._idle(state, step)
        if self.job.startswith("c"):
            c = int(self.job[1:])
            if c >= len(statuses) or statuses[c].stage == DONE:
                return self._idle(state, step, exhausted=False)
            receptacles = chain_receptacles(self.task, slots, c)
            if self.task.tidy:
                self.receptacle = receptacles[0] if receptacles else None
            return self._chain(c, statuses[c], receptacles, obs, state, held, step)
        if self.job == "p":
            targets: tuple[str | None, ...] = (self.task.put_receptacle,)
        else:
            targets = chain_receptacles(self.task, slots, int(self.job[1:] or 0))
        if not targets or not all(targets) or any(k.knows_type(t) for t in targets):
            return self._idle(state, step, exhausted=False)
        return self.explorer.explore(state, step) or self._idle(state, step)

    def _allocate(self, step: int) -> str | None:
        shared = self.comm and step >= 1  # on the common knowledge: the team's allocation
        view = self.common if shared else self.private
        slots = self.decomposer.slots(view)
        jobs, _ = open_jobs(self.task, view, slots)
        agents = [a for a in self.setup.active if not view.agent_stopped[a] or a == self.i]
        current = {a: view.agent_job[a] for a in agents}
        if not self.comm:
            current[self.i] = self.job
        allocator = self.allocator
        unfixed = allocator.fixed is None
        freeze = allocator.is_fixed and unfixed and step >= self.fix_step
        key = (tuple(agents), tuple(current.items()), freeze)
        memo = self.team.allocations(step) if shared and unfixed else None
        if memo is not None and key in memo:
            assignment, fixed = memo[key]
            if fixed is not None:
                allocator.fixed = {a: list(queue) for a, queue in fixed.items()}
            return assignment.get(self.i)
        if allocator.is_fixed and unfixed and not freeze:
            allocator = Allocator(self.allocator.kind, self.allocator.seed)  # provisional
        assignment = allocator.assign(
            self.task, view, jobs, agents, step, current, freeze, slots, self.fields
        )
        if memo is not None:
            fixed = self.allocator.fixed
            frozen = None if fixed is None else {a: list(q) for a, q in fixed.items()}
            memo[key] = (assignment, frozen)
        return assignment.get(self.i)

    def _idle(self, state: int, step: int, exhausted: bool = True) -> Action:
        """Nothing assigned: a fixed allocation whose jobs are done stops once the
        decomposition is final; otherwise explore while there is map left, then stop."""
        fixed_done = exhausted and self.allocator.is_fixed and self.allocator.fixed is not None
        if fixed_done and self.decomposer.final(self.private):
            return self.parking.park(state, step, STOP)
        if not self.private.map_explored():
            move = self.explorer.explore(state, step)
            if move is not None:
                return move
        return self.parking.park(state, step, STOP if exhausted else WAIT)

    def _chain(
        self,
        c: int,
        st: ChainStatus,
        receptacles: tuple[str, ...],
        obs: dict[str, Any],
        state: int,
        held: int,
        step: int,
    ) -> Action:
        k = self.private
        if self.fields is not None:
            return self._oracle_chain(c, st, receptacles, obs, state, held, step)
        costs = chain_costs(self.task, k, receptacles, slot=self.task.slot_of(c))
        drow = self.prior.dist[state >> 2]
        if st.stage == PICK or st.holder != self.i:  # a pick, or a race for a second instance
            if held >= 0:
                return self._drop(held, obs, state, step)
            if st.specific and st.holder is None:
                pool = [st.instance]
            else:
                pool = k.pickable(self.task.objects[c])
            _, best = costs.best_pick(drow, pool)
            move = self._go_interact([best], PICKUP, obs, state, step) if best is not None else None
            return move or self.explorer.explore(state, step) or self._idle(state, step, False)
        targets = receptacles if st.stage == ACT else (self.task.put_receptacle,)
        if not targets or not all(targets):
            return self.explorer.explore(state, step) or self._idle(state, step, False)
        code = self.task.act_code if st.stage == ACT else PUT
        pool = usable_of(k, targets, code, self.table.types[held] if held >= 0 else None)
        then_put = st.stage == ACT and self.task.task_type == "III"
        _, best = costs.best_target(drow, pool, then_put)
        if best is not None and st.stage == ACT:
            self.receptacle = self.table.types[best]  # the type it heads for
        move = self._go_interact([best], code, obs, state, step) if best is not None else None
        return move or self.explorer.explore(state, step) or self._idle(state, step, False)

    def _oracle_chain(
        self,
        c: int,
        st: ChainStatus,
        receptacles: tuple[str, ...],
        obs: dict[str, Any],
        state: int,
        held: int,
        step: int,
    ) -> Action:
        """A chain on the revealed map: straight along the staged fields, no exploring."""
        k = self.private
        if st.stage == PICK or st.holder != self.i:
            if held >= 0:
                return self._drop(held, obs, state, step)
            if st.specific and st.holder is None:
                pool = [st.instance]
                stages = chain_stages(self.task, k, receptacles, st, c)
            else:
                pool = k.pickable(self.task.objects[c])
                stages = chain_stages(self.task, k, receptacles, st, c, pick_pool=pool)
            code = PICKUP
        else:
            stages = chain_stages(self.task, k, receptacles, st, c)
            code = self.task.act_code if st.stage == ACT else PUT
            targets = receptacles if st.stage == ACT else (self.task.put_receptacle,)
            held_type = self.table.types[held] if held >= 0 else None
            pool = usable_of(k, [t for t in targets if t], code, held_type)
        if any(not s.size for s in stages[1:]):
            stages = stages[:1]  # the rest cannot be done: just the next interaction
        move = self._go_interact(pool, code, obs, state, step, rest=stages[1:])
        if move is not None and st.stage == ACT and move.code == code and code != PICKUP:
            self.receptacle = self.table.types[move.target]
        return move or self.explorer.explore(state, step) or self._idle(state, step, False)

    def _drop(self, held: int, obs: dict[str, Any], state: int, step: int) -> Action:
        """Put a finished object down on the nearest known receptacle that takes it."""
        pool = drop_pool(self.private, self.table.types[held])
        move = self._go_interact(pool, PUT, obs, state, step)
        return move or self.explorer.explore(state, step) or self._idle(state, step, False)

    # low level ----------------------------------------------------------------------------
    def _go_interact(
        self,
        pool: list[int],
        code: int,
        obs: dict[str, Any],
        state: int,
        step: int,
        rest: tuple[np.ndarray, ...] = (),
    ) -> Action | None:
        """Walk to the nearest interaction pose of an instance in ``pool`` and act on it;
        with ``rest`` (the goal states of the stages after this one), to the pose that makes
        the whole remainder shortest, acting on the way only where that is no detour."""
        k = self.private
        pool = [x for x in pool if x is not None]
        if not pool:
            return None
        mask = obs["action_mask"]
        here = [x for x in pool if k.acts_from(x, state)]
        if here and rest and self.fields is not None:
            whole = self.fields.chain((self._goals(pool), *rest))
            if int(whole[state]) < int(self.fields.initial((self._goals(pool), *rest))[state]):
                here = []  # acting here is not on a shortest way through the rest
        for x in here:
            action = Action(code, x)
            if mask[self.env.encode_action(action)]:
                return action
        for x in here:  # at its pose but the simulator says no: it is not as believed
            if code == PICKUP:
                k.mark_gone(x)
            else:
                k.mark_unusable(x)
        pool = [x for x in pool if x not in here]
        goals = self._goals(pool)
        if not goals.size:
            return None
        return self.motion.navigate(goals, state, step, rest)

    def _goals(self, pool: list[int]) -> np.ndarray:
        return goal_states(self.private, pool)
