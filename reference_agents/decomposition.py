"""Task decomposition: the implicit receptacle, the sub-task chains and their progress.

The decomposition of a task is the paper's: per object ``(find, o)``, ``(pick, o)``,
``(act, o, R)`` and, for Type III, ``(put, o, P)``, where ``R`` is the implicit receptacle
and ``P`` the named one. The decomposers differ only in how they fill ``R``:

* **FTD** takes the knowledge base's top candidate for (action, object) and never revises it;
* **DTD** re-ranks the candidates as agents perceive: a candidate with a seen instance
  outranks an unseen one (by KB rank among the seen), an unseen one outranks a candidate
  not seen once the map is explored, and a candidate whose action failed goes last. Its
  choice is *final* when nothing ranked above it can still turn up;
* **Oracle-TD** uses the ground truth: every receptacle type the episode's goal accepts
  for the implicit slot (minus those the rules say cannot do the action), and agents use
  whichever accepted instance is cheapest for them.

Candidates are the KB's graded receptacles for the pair in the room kinds of the scene
(for Type II the receptacles both objects share, graded by the lower of the two grades),
ordered by evidence (grade, ALFRED count, prior), minus those with grade 0 (human veto or
no evidence), the object's own type and types the placement/processing rules say cannot
do the action.

Types I-III have one implicit slot that every chain shares. Type IV ("tidy up") gives each
object its own: slot ``c`` belongs to chain ``c``, with the single-object candidates of
its object, and each decomposer fills every slot on its own (Oracle-TD: the goal clause
of that object). A *slot list* (:data:`Slots`) holds the receptacle types each slot takes
now; :meth:`TaskModel.slot_of` maps a chain to its slot.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.sim.actions import CLEAN, COOL, HEAT, PICKUP, PUT
from emtp_bench.sim.goals import Clause, Goal
from emtp_bench.sim.rules import Rules
from reference_agents.instruction import ParsedTask
from reference_agents.knowledge import Knowledge

ACT_CODE = {"heat": HEAT, "cool": COOL, "clean": CLEAN, "put": PUT, "throw": PUT}
DECOMPOSITIONS = ("ftd", "dtd", "oracle")

PICK, ACT, PUT_STAGE, DONE = "pick", "act", "put", "done"

Slots = tuple[tuple[str, ...], ...]  # per implicit slot, the receptacle types it takes now


@dataclass(frozen=True)
class TaskModel:
    """The parsed task with its receptacle candidates."""

    task_type: str
    action: str
    objects: tuple[str, ...]
    put_receptacle: str | None
    ranking: tuple[str, ...]  # Type IV: every slot's candidates together
    act_code: int
    slot_rankings: tuple[tuple[str, ...], ...] = ()  # Type IV: each object's own candidates

    @functools.cached_property
    def processing(self) -> bool:
        return self.act_code != PUT

    @functools.cached_property
    def tidy(self) -> bool:
        """Type IV: one implicit slot per object."""
        return self.task_type == "IV"

    @functools.cached_property
    def n_slots(self) -> int:
        return len(self.objects) if self.tidy else 1

    @functools.cached_property
    def memo_key(self) -> str:
        """The fields written out (equal exactly when the tasks are equal), what memo keys
        hold for the task: a string keeps its hash, so a lookup calls no ``__hash__``."""
        return repr(tuple(getattr(self, f.name) for f in fields(self)))

    def slot_of(self, chain: int) -> int:
        """The implicit slot chain ``chain`` acts on."""
        return chain if self.tidy else 0

    def slot_ranking(self, slot: int) -> tuple[str, ...]:
        return self.slot_rankings[slot] if self.tidy else self.ranking

    def slot_object(self, slot: int) -> str | None:
        """The object type a slot's receptacles are checked against (Types I-III: the
        first object's, for every chain)."""
        if not self.objects:
            return None
        return self.objects[slot] if self.tidy else self.objects[0]

    def __hash__(self) -> int:
        """The hash of the fields, computed once (memo keys hash the task every step);
        not pickled, as string hashes differ between processes."""
        found = self.__dict__.get("_hash")
        if found is None:
            found = hash(tuple(getattr(self, f.name) for f in fields(self)))
            object.__setattr__(self, "_hash", found)
        return found

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "_hash"}


def candidate_ranking(
    kb: KnowledgeBase,
    rules: Rules,
    action: str,
    objects: tuple[str, ...],
    room_kinds: tuple[str, ...],
) -> tuple[str, ...]:
    """The implicit slot's candidate receptacle types, best first."""
    if not objects:
        return ()
    keys: list[dict[str, tuple]] = []
    for obj in objects:
        best: dict[str, tuple] = {}
        for kind in room_kinds:
            for g in kb.graded(action, obj, kind):
                if g.grade > 0 and g.receptacle != obj and g.key > best.get(g.receptacle, ()):
                    best[g.receptacle] = g.key
        keys.append(best)
    common = set(keys[0]).intersection(*keys[1:])
    weakest = {r: min(k[r] for k in keys) for r in common}
    ordered = sorted(common, key=lambda r: (tuple(-v for v in weakest[r]), r))

    def workable(r: str) -> bool:
        if action in ("put", "throw"):
            return all(rules.accepts(r, o) for o in objects)
        return rules.performs(action, r)

    return tuple(r for r in ordered if workable(r))


def task_model(
    parsed: ParsedTask, kb: KnowledgeBase, rules: Rules, room_kinds: tuple[str, ...]
) -> TaskModel:
    slots: tuple[tuple[str, ...], ...] = ()
    if parsed.task_type == "IV":
        slots = tuple(
            candidate_ranking(kb, rules, parsed.action, (o,), room_kinds) for o in parsed.objects
        )
        ranking = tuple(dict.fromkeys(r for slot in slots for r in slot))
    else:
        ranking = candidate_ranking(kb, rules, parsed.action, parsed.objects, room_kinds)
    return TaskModel(
        task_type=parsed.task_type,
        action=parsed.action,
        objects=parsed.objects,
        put_receptacle=parsed.put_receptacle,
        ranking=ranking,
        act_code=ACT_CODE[parsed.action],
        slot_rankings=slots,
    )


def goal_receptacle(goal: Goal) -> str | None:
    """The ground-truth implicit receptacle type in a goal (the first clause's)."""
    for clause in goal.clauses:
        if clause.var == 0:
            return clause.receptacle_types[0] if clause.receptacle_types else None
    return None


def goal_accepted(goal: Goal, rules: Rules) -> tuple[str, ...]:
    """Every receptacle type the goal accepts for the implicit slot of all its objects (the
    first clause of each variable), best-graded first, minus types the rules say cannot do
    the action on the objects (a Sink does not clean, its SinkBasin does)."""
    first: dict[int, object] = {}
    for clause in goal.clauses:
        first.setdefault(clause.var, clause)
    if not first:
        return ()
    slots = [first[v] for v in sorted(first)]

    def workable(r: str) -> bool:
        for clause in slots:
            if clause.kind == "processed":
                if not rules.performs(clause.action, r, clause.object_type):
                    return False
            elif not rules.accepts(r, clause.object_type):
                return False
        return True

    def ordered(clause) -> list[str]:
        grades = clause.grades or (1.0,) * len(clause.receptacle_types)
        pairs = sorted(zip(clause.receptacle_types, grades, strict=True), key=lambda p: -p[1])
        return [r for r, _ in pairs]

    common = set.intersection(*(set(c.receptacle_types) for c in slots))
    types = [r for r in ordered(slots[0]) if r in common] or [r for c in slots for r in ordered(c)]
    return tuple(r for r in dict.fromkeys(types) if workable(r))


def goal_slots(goal: Goal, rules: Rules, task: TaskModel) -> Slots:
    """Oracle-TD's accepted types per implicit slot: Types I-III one slot,
    :func:`goal_accepted`; Type IV each object's own clause (the clause of the object's
    type, else the one whose ``var`` is the object's index)."""
    if not task.tidy:
        return (goal_accepted(goal, rules),)
    first: dict[int, Clause] = {}
    for clause in goal.clauses:
        first.setdefault(clause.var, clause)
    by_type = {c.object_type: c for c in reversed(list(first.values()))}
    out = []
    for var, otype in enumerate(task.objects):
        clause = by_type.get(otype, first.get(var))
        out.append(goal_accepted(Goal((clause,)), rules) if clause is not None else ())
    return tuple(out)


class Decomposer:
    """Fills the implicit receptacle slots (see the module docstring). ``oracle`` holds
    Oracle-TD's accepted types per slot."""

    def __init__(self, kind: str, task: TaskModel, oracle: Slots = ()):
        if kind not in DECOMPOSITIONS:
            raise ValueError(f"decomposition must be one of {DECOMPOSITIONS}, got {kind!r}")
        self.kind = kind
        self.task = task
        self.oracle = tuple(tuple(s) for s in oracle)
        self._slots_key = ("slots", kind, task.memo_key, self.oracle)
        self._final_key = ("final", kind, task.memo_key, self.oracle)

    def _key(self, knowledge: Knowledge, rank: int, rtype: str, slot: int) -> tuple[int, int]:
        held = self.task.slot_object(slot)
        if (self.task.act_code, held, rtype) in knowledge.failed:
            return (3, rank)
        if knowledge.knows_type(rtype):
            return (0, rank)
        if not knowledge.may_appear(rtype):
            return (2, rank)
        return (1, rank)

    def slots(self, knowledge: Knowledge) -> Slots:
        """The receptacle types every slot may use now (see :meth:`receptacles`); kept in
        the knowledge's memo until it changes."""
        memo = knowledge.memo()
        key = self._slots_key
        slots = memo.get(key)
        if slots is None:
            slots = tuple(self.receptacles(knowledge, s) for s in range(self.task.n_slots))
            memo[key] = slots
        return slots

    def receptacles(self, knowledge: Knowledge, slot: int = 0) -> tuple[str, ...]:
        """The receptacle types slot ``slot`` may use now: Oracle-TD's accepted set (minus
        types whose action failed, unless that leaves none), else the one choice."""
        if self.kind == "oracle":
            accepted = self.oracle[slot] if slot < len(self.oracle) else ()
            held = self.task.slot_object(slot)
            code = self.task.act_code
            working = tuple(r for r in accepted if (code, held, r) not in knowledge.failed)
            return working or accepted
        choice = self.receptacle(knowledge, slot)
        return (choice,) if choice is not None else ()

    def receptacle(self, knowledge: Knowledge, slot: int = 0) -> str | None:
        """The receptacle type slot ``slot`` should use now (Oracle-TD: its best-graded)."""
        if self.kind == "oracle":
            types = self.receptacles(knowledge, slot)
            return types[0] if types else None
        ranking = self.task.slot_ranking(slot)
        if not ranking:
            return None
        if self.kind == "ftd":
            return ranking[0]
        keyed = sorted((self._key(knowledge, n, r, slot), r) for n, r in enumerate(ranking))
        return keyed[0][1]

    def final(self, knowledge: Knowledge) -> bool:
        """True when no slot's choice can change any more (memoised like :meth:`slots`)."""
        memo = knowledge.memo()
        key = self._final_key
        done = memo.get(key)
        if done is None:
            done = all(self._final(knowledge, s) for s in range(self.task.n_slots))
            memo[key] = done
        return done

    def _final(self, knowledge: Knowledge, slot: int) -> bool:
        if self.kind != "dtd":
            return True
        ranking = self.task.slot_ranking(slot)
        choice = self.receptacle(knowledge, slot)
        if choice is None:
            return True
        keys = {r: self._key(knowledge, n, r, slot) for n, r in enumerate(ranking)}
        if keys[choice][0] != 0:
            return not knowledge.may_appear(choice)
        above = ranking[: ranking.index(choice)]
        return all(keys[r][0] >= 2 for r in above)


@dataclass(frozen=True)
class ChainStatus:
    """Where one object's chain stands: its stage, the instance and who holds it."""

    stage: str  # pick, act, put, done
    instance: int | None = None
    holder: int | None = None
    specific: bool = False  # the pick must take this instance (it is half done)

    def target_types(
        self, task: TaskModel, receptacles: tuple[str, ...], chain: int
    ) -> tuple[str, ...]:
        if self.stage == PICK:
            return (task.objects[chain],)
        if self.stage == ACT:
            return receptacles
        if self.stage == PUT_STAGE and task.put_receptacle:
            return (task.put_receptacle,)
        return ()

    def code(self, task: TaskModel) -> int | None:
        return {PICK: PICKUP, ACT: task.act_code, PUT_STAGE: PUT}.get(self.stage)


def _satisfied(task: TaskModel, knowledge: Knowledge, k: int, receptacles: tuple[str, ...]) -> bool:
    types = knowledge.table.types
    if task.processing:
        done = knowledge.processed.get(k, {}).get(task.action)
        if done is None or done[0] not in receptacles:
            return False
        if task.task_type != "III":
            return True
        put = knowledge.placed.get(k)
        return (
            k not in knowledge.holder
            and put is not None
            and types[put[0]] == task.put_receptacle
            and put[1] > done[1]
        )
    put = knowledge.placed.get(k)
    return k not in knowledge.holder and put is not None and types[put[0]] in receptacles


def chain_status(
    task: TaskModel,
    chain: int,
    knowledge: Knowledge,
    receptacles: tuple[str, ...],
    me: int | None = None,
) -> ChainStatus:
    """The status of chain ``chain`` (object ``task.objects[chain]``) in ``knowledge`` when
    the implicit slot takes ``receptacles``; when several agents carry an instance of the
    type, agent ``me``'s own one comes first."""
    otype = task.objects[chain]
    instances = knowledge.seen_types.get(otype, ())
    for k in instances:
        if _satisfied(task, knowledge, k, receptacles):
            return ChainStatus(DONE, k)
    held = sorted(
        (knowledge.holder[k] != me, knowledge.holder[k], k)
        for k in instances
        if k in knowledge.holder
    )
    for _, h, k in held:
        if task.processing:
            done = knowledge.processed.get(k, {}).get(task.action)
            stage = PUT_STAGE if done is not None and done[0] in receptacles else ACT
        else:
            stage = ACT
        return ChainStatus(stage, k, h)
    if task.processing and task.task_type == "III":
        for k in instances:
            done = knowledge.processed.get(k, {}).get(task.action)
            if done is not None and done[0] in receptacles and knowledge.location(k).size:
                return ChainStatus(PICK, k, None, specific=True)
    return ChainStatus(PICK)
