"""Task allocation: who does which open sub-task.

Open sub-tasks ("jobs") are the unfinished object chains (``c0``, ``c1``: find, pick, act
and put one object) and the receptacles nobody has found yet (``r`` for the implicit
receptacle, ``p`` for Type III's named one; Type IV has one find job ``r<c>`` per distinct
choice of its slots, named after the first chain ``c`` that needs it). Costs are path
lengths in moves:

* a known instance: the shortest path on the map prior from the agent's cell to the
  nearest cell from which the instance can be reached;
* an unknown target: the mean path length from the agent to the cells not yet observed
  (where the target must be, if it exists); ``HOPELESS`` once the map is explored;
* a chain whose object an agent holds costs that agent nothing and is closed to the others;
  an agent holding another chain's object cannot take a pick.

The oracle allocators see every instance of the task's types (a revealed map, see
:meth:`~reference_agents.knowledge.Knowledge.reveal`) and cost a chain as the expert does:
the actions (moves, turns, interactions) from the agent's pose through the chain's remaining
stages (:class:`~reference_agents.costs.StageFields`), a carrier included.

Allocators:

* **Random** draws an assignment every step (seeded per episode) and ignores costs and
  holdings;
* **Init** fixes a rule at step 0: job ``k`` of the full list (chains, then ``r``, then
  ``p``) goes to agent ``k mod N``, spare agents to job ``a mod K``;
* **FTA** solves the assignment once, at the first step with shared observations, with
  :func:`scipy.optimize.linear_sum_assignment` over the estimated costs;
* **DTA** re-solves it every step (a small bonus keeps an agent on its current job);
* **Oracle-FTA** / **Oracle-DTA** do the same with the true instances and the expert's
  costs; Oracle-FTA fixes its queues at step 0 (the revealed map is the same for everyone).

Every job gets at least one agent while agents last; spare agents take their cheapest
job; when jobs outnumber agents, further rounds queue them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from emtp_bench.sim.actions import PUT
from reference_agents.costs import (
    ChainCosts,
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
    Slots,
    TaskModel,
    chain_status,
)
from reference_agents.knowledge import Knowledge

ALLOCATIONS = ("random", "init", "fta", "dta", "oracle_fta", "oracle_dta")
FIXED = frozenset({"init", "fta", "oracle_fta"})
INF = 1e6
HOPELESS = 5_000.0
DROP_PENALTY = 6.0
STAY_BONUS = 3.0
RACE_MARGIN = 4.0  # a second agent races for a chain only if this much sooner


@dataclass(frozen=True)
class Job:
    label: str  # c0, c1, r, p (Type IV: r0, r1 ...)
    chain: int | None = None
    status: ChainStatus | None = None
    target: str | None = None  # the type to find (find jobs)


def chain_receptacles(task: TaskModel, slots: Slots, chain: int) -> tuple[str, ...]:
    """The receptacle types chain ``chain``'s slot takes now."""
    slot = task.slot_of(chain)
    return slots[slot] if slot < len(slots) else ()


def _find_job(knowledge: Knowledge, receptacles: tuple[str, ...], label: str) -> Job | None:
    """A job to find one of ``receptacles`` while none is known and one may turn up."""
    known = any(knowledge.knows_type(r) for r in receptacles)
    if not known and any(knowledge.may_appear(r) for r in receptacles):
        return Job(label, target=receptacles[0])
    return None


def open_jobs(
    task: TaskModel, knowledge: Knowledge, slots: Slots, me: int | None = None
) -> tuple[list[Job], list[ChainStatus]]:
    """The unfinished jobs in ``knowledge`` and every chain's status (as seen by ``me``)
    when the implicit slots take ``slots`` (kept in the knowledge's memo until it changes;
    callers must not modify the lists)."""
    memo = knowledge.memo()
    key = ("jobs", task.memo_key, slots, me)
    found = memo.get(key)
    if found is None:
        found = _open_jobs(task, knowledge, slots, me)
        memo[key] = found
    return found


def _open_jobs(
    task: TaskModel, knowledge: Knowledge, slots: Slots, me: int | None
) -> tuple[list[Job], list[ChainStatus]]:
    statuses = [
        chain_status(task, c, knowledge, chain_receptacles(task, slots, c), me)
        for c in range(len(task.objects))
    ]
    jobs = [Job(f"c{c}", chain=c, status=st) for c, st in enumerate(statuses) if st.stage != DONE]
    undone = [st for st in statuses if st.stage != DONE]
    if task.tidy:
        wanted: dict[tuple[str, ...], int] = {}
        for c, st in enumerate(statuses):
            receptacles = chain_receptacles(task, slots, c)
            if st.stage in (PICK, ACT) and receptacles:
                wanted.setdefault(receptacles, c)
        for receptacles, c in wanted.items():
            job = _find_job(knowledge, receptacles, f"r{c}")
            if job is not None:
                jobs.append(job)
    elif any(st.stage in (PICK, ACT) for st in undone):
        job = _find_job(knowledge, slots[0] if slots else (), "r")
        if job is not None:
            jobs.append(job)
    put = task.put_receptacle
    if put and undone and not knowledge.knows_type(put) and knowledge.may_appear(put):
        jobs.append(Job("p", target=put))
    return jobs, statuses


def full_job_labels(task: TaskModel) -> list[str]:
    """Init's knowledge-free job list."""
    chains = range(len(task.objects))
    if task.tidy:
        return [f"c{c}" for c in chains] + [f"r{c}" for c in chains]
    labels = [f"c{c}" for c in chains] + ["r"]
    if task.put_receptacle:
        labels.append("p")
    return labels


def chain_stages(
    task: TaskModel,
    knowledge: Knowledge,
    receptacles: tuple[str, ...],
    status: ChainStatus,
    chain: int,
    pick_pool: Sequence[int] | None = None,
) -> tuple[np.ndarray, ...]:
    """The goal states of a chain's remaining stages: what its carrier still does, else
    the pick (of ``pick_pool`` if given, else of the pickable instances), the act (on
    ``receptacles``, the chain's slot) and Type III's put."""
    held_type = task.slot_object(task.slot_of(chain))
    act = goal_states(knowledge, usable_of(knowledge, receptacles, task.act_code, held_type))
    put = ()
    if task.task_type == "III" and task.put_receptacle:
        put = (goal_states(knowledge, knowledge.usable(task.put_receptacle, PUT, held_type)),)
    if pick_pool is not None:  # another instance, from the start
        return (goal_states(knowledge, pick_pool), act, *put)
    if status.holder is not None:
        return (act, *put) if status.stage == ACT else put
    if status.specific and status.instance is not None:  # processed: pick it up, put it on P
        return (goal_states(knowledge, [status.instance]), *put)
    return (goal_states(knowledge, knowledge.pickable(task.objects[chain])), act, *put)


def cost_matrix(
    task: TaskModel,
    knowledge: Knowledge,
    jobs: Sequence[Job],
    agents: Sequence[int],
    slots: Slots,
    fields: StageFields | None = None,
) -> np.ndarray:
    """(len(agents), len(jobs)) costs: estimated moves, or with ``fields`` (the oracles)
    the expert's actions through the remaining stages; each chain acts on its slot."""
    if fields is not None:
        return _oracle_costs(task, knowledge, jobs, agents, slots, fields)
    prior = knowledge.prior
    chains: dict[int, ChainCosts] = {}

    def chain_of(c: int) -> ChainCosts:
        slot = task.slot_of(c)
        if slot not in chains:
            receptacles = chain_receptacles(task, slots, c)
            chains[slot] = chain_costs(task, knowledge, receptacles, slot=slot)
        return chains[slot]

    costs = np.zeros((len(agents), len(jobs)), dtype=np.float64)
    locked = {
        j.status.instance for j in jobs if j.status is not None and j.status.holder is not None
    }
    cells = [s >> 2 for s in knowledge.agent_state]
    rows = {a: prior.dist[cell] for a, cell in enumerate(cells)}

    def unknown_of(a: int) -> float:
        return unknown_cost(knowledge, cells[a])

    def pick_cost(drow: np.ndarray, job: Job, unknown: float) -> float:
        otype = task.objects[job.chain]
        st = job.status
        if st.specific and st.instance is not None:
            pool = [st.instance]
        else:
            pool = knowledge.pickable(otype)
        cost, _ = chain_of(job.chain).best_pick(drow, pool)
        return unknown if cost >= INF else cost

    def remaining(holder: int, job: Job) -> float:
        """What the carrier still has to walk."""
        drow = rows[holder]
        if job.status.stage == PICK:
            return 0.0
        then_put = job.status.stage == "act" and task.task_type == "III"
        chain = chain_of(job.chain)
        pool = chain.r_pool if job.status.stage == "act" else chain.p_pool
        cost, _ = chain.best_target(drow, pool, then_put)
        return unknown_of(holder) if cost >= INF else cost

    for row, a in enumerate(agents):
        drow = rows[a]
        unknown = unknown_of(a)
        held = knowledge.agent_held[a]
        held_type = knowledge.table.types[held] if held >= 0 else None
        for col, job in enumerate(jobs):
            st = job.status
            if st is None:  # find a receptacle type
                costs[row, col] = unknown
                continue
            if held_type == task.objects[job.chain]:
                costs[row, col] = 0.0  # it carries an instance of this chain's object
                continue
            cost = pick_cost(drow, job, unknown)
            if held >= 0:  # must finish its own chain, or first put the thing down
                cost = INF if held in locked else cost + DROP_PENALTY
            if st.holder is not None and cost + RACE_MARGIN >= remaining(st.holder, job):
                cost = INF  # the carrier will be done sooner than a second instance
            costs[row, col] = cost
    return costs


def unknown_cost(knowledge: Knowledge, cell: int) -> float:
    """Moves from ``cell`` to an unexplored navigable cell, on average over the reachable
    ones (HOPELESS if none); kept until cells are newly explored."""
    memo = knowledge.explored_memo()
    key = ("unknown", cell)
    value = memo.get(key)
    if value is None:
        unexplored = memo.get("unexplored")
        if unexplored is None:
            unexplored = memo["unexplored"] = knowledge.unexplored_nav_cells()
        value = memo[key] = _unknown_cost(knowledge, cell, unexplored)
    return value


def _unknown_cost(knowledge: Knowledge, cell: int, unexplored: np.ndarray) -> float:
    if not unexplored.size:
        return HOPELESS
    reach = knowledge.prior.dist[cell][unexplored]
    reach = reach[reach < INF]
    return float(reach.mean()) if reach.size else HOPELESS


def _locked(jobs: Sequence[Job]) -> set[int]:
    return {j.status.instance for j in jobs if j.status is not None and j.status.holder is not None}


def _oracle_costs(
    task: TaskModel,
    knowledge: Knowledge,
    jobs: Sequence[Job],
    agents: Sequence[int],
    slots: Slots,
    fields: StageFields,
) -> np.ndarray:
    """The oracles' costs: the expert's actions from each agent's pose through the chain's
    remaining stages; an agent holding a finished object first puts it down (one stage)."""
    table = knowledge.table
    costs = np.zeros((len(agents), len(jobs)), dtype=np.float64)
    locked = _locked(jobs)

    def capped(value: float) -> float:
        return HOPELESS if value >= INF else value

    for row, a in enumerate(agents):
        state = knowledge.agent_state[a]
        held = knowledge.agent_held[a]
        held_type = table.types[held] if held >= 0 else None
        for col, job in enumerate(jobs):
            st = job.status
            if st is None:  # a find job: nothing of the type exists on the revealed map
                costs[row, col] = HOPELESS
                continue
            if held_type == task.objects[job.chain]:
                costs[row, col] = 0.0  # it carries an instance of this chain's object
                continue
            c = job.chain
            receptacles = chain_receptacles(task, slots, c)
            if st.holder is not None:  # race for another instance
                pool = knowledge.pickable(task.objects[c])
                stages = chain_stages(task, knowledge, receptacles, st, c, pick_pool=pool)
            else:
                stages = chain_stages(task, knowledge, receptacles, st, c)
            if held >= 0:  # must finish its own chain, or first put the thing down
                if held in locked:
                    costs[row, col] = INF
                    continue
                stages = (goal_states(knowledge, drop_pool(knowledge, held_type)), *stages)
            cost = capped(fields.cost(state, stages))
            if st.holder is not None:
                carrier = chain_stages(task, knowledge, receptacles, st, c)
                remaining = fields.cost(knowledge.agent_state[st.holder], carrier)
                if cost + RACE_MARGIN >= remaining:
                    cost = INF  # the carrier will be done sooner than a second instance
            costs[row, col] = cost
    return costs


def solve(costs: np.ndarray) -> list[list[int]]:
    """Per agent (row), the queue of job columns: rounds of optimal assignment until every
    job has an agent, then spare agents take their cheapest feasible job."""
    n_agents, n_jobs = costs.shape
    queues: list[list[int]] = [[] for _ in range(n_agents)]
    if n_jobs == 0 or n_agents == 0:
        return queues
    remaining = list(range(n_jobs))
    for _ in range(n_jobs):
        if not remaining:
            break
        sub = costs[:, remaining]
        rows, cols = linear_sum_assignment(sub)
        taken = []
        for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
            if sub[r, c] < INF:
                queues[r].append(remaining[c])
                taken.append(remaining[c])
        if not taken:
            break
        remaining = [j for j in remaining if j not in taken]
    for r in range(n_agents):
        if not queues[r]:
            row = costs[r]
            best = int(np.argmin(row))
            if row[best] < INF:
                queues[r].append(best)
    return queues


class Allocator:
    """Assigns jobs to agents; fixed allocators keep, by label, the queues of the step at
    which they were fixed."""

    def __init__(self, kind: str, seed: int):
        if kind not in ALLOCATIONS:
            raise ValueError(f"allocation must be one of {ALLOCATIONS}, got {kind!r}")
        self.kind = kind
        self.seed = seed
        self.fixed: dict[int, list[str]] | None = None

    @property
    def is_fixed(self) -> bool:
        return self.kind in FIXED

    @property
    def oracle(self) -> bool:
        return self.kind.startswith("oracle")

    def assign(
        self,
        task: TaskModel,
        knowledge: Knowledge,
        jobs: Sequence[Job],
        agents: Sequence[int],
        step: int,
        current: dict[int, str | None],
        freeze: bool,
        slots: Slots = ((),),
        fields: StageFields | None = None,
    ) -> dict[int, str | None]:
        """Agent -> job label (None: nothing assigned). ``freeze`` fixes a fixed
        allocator's queues with this call's result; chains act on ``slots``; the oracle
        allocators cost with ``fields``."""
        if not agents:
            return {}
        labels = [j.label for j in jobs]
        open_labels = set(labels)
        if self.is_fixed and self.fixed is not None:
            return {
                a: next((x for x in self.fixed.get(a, []) if x in open_labels), None)
                for a in agents
            }
        if self.kind == "random":
            return self._random(labels, agents, step)
        if self.kind == "init":
            full = full_job_labels(task)
            queues = {a: [] for a in agents}
            for k, label in enumerate(full):
                queues[agents[k % len(agents)]].append(label)
            for n, a in enumerate(agents):
                if not queues[a]:
                    queues[a].append(full[n % len(full)])
            if freeze:
                self.fixed = queues
            return {a: next((x for x in queues[a] if x in open_labels), None) for a in agents}
        oracle_fields = fields if self.oracle else None
        if self.oracle and oracle_fields is None:
            oracle_fields = StageFields(knowledge.prior.grid)
        costs = cost_matrix(task, knowledge, jobs, agents, slots, oracle_fields)
        if self.kind in ("dta", "oracle_dta"):
            for row, a in enumerate(agents):
                if current.get(a) in open_labels:
                    col = labels.index(current[a])
                    if costs[row, col] < INF:
                        costs[row, col] = max(0.0, costs[row, col] - STAY_BONUS)
        queues_idx = solve(costs)
        queues = {a: [labels[c] for c in queues_idx[row]] for row, a in enumerate(agents)}
        if self.is_fixed and freeze:
            self.fixed = queues
        return {a: (q[0] if q else None) for a, q in queues.items()}

    def _random(self, labels: list[str], agents: Sequence[int], step: int) -> dict[int, str | None]:
        """Random's assignment at ``step``: the draws of :meth:`_random_reference`, kept
        by their sizes (the agents of a team draw the same ones)."""
        if not labels:
            return {a: None for a in agents}
        order, perm, extra = random_draws(self.seed, step, len(agents), len(labels))
        out: dict[int, str | None] = {}
        for n, i in enumerate(order):
            out[agents[i]] = (
                labels[perm[n]] if n < len(perm) else labels[perm[extra[n - len(perm)]]]
            )
        return out

    def _random_reference(
        self, labels: list[str], agents: Sequence[int], step: int
    ) -> dict[int, str | None]:
        """:meth:`_random` drawing from a fresh generator (its plain definition)."""
        if not labels:
            return {a: None for a in agents}
        rng = np.random.default_rng([self.seed, step])
        order = [agents[i] for i in rng.permutation(len(agents))]
        jobs = [labels[i] for i in rng.permutation(len(labels))]
        out: dict[int, str | None] = {}
        for n, a in enumerate(order):
            out[a] = jobs[n] if n < len(jobs) else jobs[int(rng.integers(len(jobs)))]
        return out


_DRAWS: dict[tuple[int, int, int, int], tuple[list[int], list[int], list[int]]] = {}
DRAWS_KEPT = 4096  # (seed, step, agents, labels) draws remembered


def random_draws(
    seed: int, step: int, n_agents: int, n_labels: int
) -> tuple[list[int], list[int], list[int]]:
    """The generator ``default_rng([seed, step])``'s draws for random allocation: the
    agents' order, the labels' order and the extra label picks (positions in the labels'
    order) of the agents beyond the labels; remembered, so callers must not modify them."""
    key = (seed, step, n_agents, n_labels)
    found = _DRAWS.get(key)
    if found is None:
        rng = np.random.default_rng([seed, step])
        order = rng.permutation(n_agents).tolist()
        perm = rng.permutation(n_labels).tolist()
        extra = [int(rng.integers(n_labels)) for _ in range(n_agents - n_labels)]
        if len(_DRAWS) >= DRAWS_KEPT:
            _DRAWS.clear()
        found = _DRAWS[key] = (order, perm, extra)
    return found
