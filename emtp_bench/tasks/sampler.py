"""Sample tasks from a knowledge base and a scene, with masking augmentation.

For each scene:

1. Present types are the types with at least one instance that has an interaction pose.
2. The implicit slot's ground truth comes from the KB's grades (:mod:`.answers`): every
   acceptable receptacle type present is accepted, each with its grade; equal evidence is
   one tie group, never split by name. Type I: an object type present whose slot has an
   acceptable type present. Type II: two such object types that belong together (their
   home room kinds, where the KB finds them most, overlap) and share an acceptable type
   present. Type III: heat/cool/clean on an object, then put on an explicit receptacle
   type present that ALFRED's pick-then-place tasks used after that processing of that
   object (not one of the processing candidates), drawn weighted by those counts.
3. Mask level k removes every instance of the first k tie groups of accepted types present
   (both types of a two-type fixture, and what lies in or on them); the accepted set is
   then recomputed in the masked scene. A variant is dropped, and counted, when no
   acceptable type is left, when a target object type loses every instance, when the
   explicit receptacle vanishes, when a target already lies in or on an accepted type
   (put/throw: its goal would hold at step 0), or when a target already lies in an accepted
   processing receptacle (heat/cool/clean: a degenerate start).
4. Balance: per scene, ``per_type[t]`` base tasks of each type, cycling through the
   actions in a fixed order so every action gets its share when it has candidates.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from itertools import combinations

from emtp_bench.errors import KnowledgeBaseError
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.kb.triples import ACTIONS
from emtp_bench.records.task import TaskRow
from emtp_bench.rng import make_rng
from emtp_bench.scenes.fixtures import BASIN_OF, fixture_of, fixture_types
from emtp_bench.scenes.model import Scene
from emtp_bench.scenes.scatter import Move, scatter
from emtp_bench.tasks import answers, tidy
from emtp_bench.tasks.answers import Candidate
from emtp_bench.tasks.masking import removed_instances
from emtp_bench.tasks.spec import PROCESS_ACTIONS, TIDY_OBJECTS, TaskSpec

#: (specs, seed, each spec's scene types after masking) -> paraphrases per spec
Paraphraser = Callable[[list[TaskSpec], int, list[frozenset[str]]], list[list[str]]]


@dataclass(frozen=True)
class SamplerConfig:
    """How many base tasks per scene and type, which mask levels, which KB sources."""

    per_type: dict[str, int] = field(default_factory=lambda: {"I": 4, "II": 2, "III": 4})
    mask_levels: tuple[int, ...] = (0, 1, 2, 3)
    sources: tuple[str, ...] = ("alfred", "prior")
    object_sources: tuple[str, ...] = ("alfred",)
    actions: tuple[str, ...] = ACTIONS
    put_needs_people: bool = True  # put tasks only for objects people judged in the room kind
    ambiguous_share: float = 0.75  # share of each type's quota drawn from ambiguous candidates


@dataclass(frozen=True)
class BaseTask:
    """A task before masking: the KB's ranking of the slot and its present candidates."""

    task_type: str
    action: str
    objects: tuple[str, ...]
    ranking: tuple[str, ...]
    present: tuple[Candidate, ...]
    put_receptacle: str | None = None
    object_present: tuple[tuple[Candidate, ...], ...] = ()  # Type IV: each object's slot
    scattered: tuple[Move, ...] = ()  # Type IV: (instance, receptacle) moves before step 0

    @property
    def groups(self) -> list[tuple[str, ...]]:
        """Tie groups of the accepted types present in the unmasked scene, best first."""
        return answers.tie_groups(answers.accepted(self.present))


@dataclass
class SampleReport:
    tasks: int = 0
    dropped: Counter = field(default_factory=Counter)
    by_type: Counter = field(default_factory=Counter)
    by_action: Counter = field(default_factory=Counter)
    by_level: Counter = field(default_factory=Counter)
    scenes_without_tasks: dict[str, str] = field(default_factory=dict)  # scene id -> why


def present_types(scene: Scene) -> tuple[set[str], set[str]]:
    """(pickupable types, receptacle types) with at least one reachable instance."""
    unreachable = set(scene.unreachable)
    pick, recep = set(), set()
    for o in scene.objects:
        if o.object_id in unreachable or not o.poses:
            continue
        if o.pickupable:
            pick.add(o.type)
        if o.receptacle:
            recep.add(o.type)
    return pick, recep


def home_rooms(kb: KnowledgeBase, obj: str) -> frozenset[str]:
    """Room kinds where the KB finds ``obj`` at least half as often as where it finds it most
    (``room_types.presence``); empty when the KB has no record of it."""
    return kb.home_rooms().get(obj, frozenset())


def scene_types_after(scene: Scene, removed: frozenset[str]) -> frozenset[str]:
    """Every object type of ``scene`` once the instances ``removed`` are gone."""
    return frozenset(o.type for o in scene.objects if o.object_id not in removed)


def check_kb(kb: KnowledgeBase) -> None:
    for name in ("triples", "affordances", "placement", "followups", "grades"):
        if name not in kb.tables or kb.tables[name].empty:
            raise KnowledgeBaseError(
                f"{kb.origin}: the task sampler needs a non-empty '{name}' table"
            )


def kb_ranking(
    kb: KnowledgeBase, action: str, objects: tuple[str, ...], kinds: frozenset[str]
) -> tuple[str, ...]:
    """The KB's candidates of the slot in room kinds ``kinds``, best evidence first
    (remembered per KB, :func:`~emtp_bench.tasks.answers.kb_memo`)."""
    memo = answers.kb_memo(kb, "ranking")
    key = (action, tuple(objects), frozenset(kinds))
    found = memo.get(key)
    if found is None:
        every = {g.receptacle for obj in objects for k in kinds for g in kb.graded(action, obj, k)}
        ranked = answers.candidates(kb, action, objects, {r: set(kinds) for r in every})
        found = memo[key] = tuple(c.receptacle for c in ranked)
    return found


def base_candidates(
    kb: KnowledgeBase, scene: Scene, config: SamplerConfig
) -> dict[tuple[str, str], list]:
    """Every unmasked candidate task of the scene, keyed by (type, action)."""
    pick, recep = present_types(scene)
    present = answers.present_receptacles(scene)
    kinds = frozenset(room.kind for room in scene.rooms) or frozenset((scene.kind,))
    out: dict[tuple[str, str], list] = {}

    processing_present = answers.present_receptacles(scene, action="heat")
    prepared = answers.prepare(present)  # the scene's slots share one grouping by room kinds
    processing_prepared = answers.prepare(processing_present)

    def base(task_type: str, action: str, objects: tuple[str, ...]) -> BaseTask | None:
        where = processing_prepared if action in PROCESS_ACTIONS else prepared
        cands = tuple(answers.ranked_candidates(kb, action, objects, where))
        if not answers.accepted(cands):
            return None
        ranking = kb_ranking(kb, action, objects, kinds)
        return BaseTask(task_type, action, objects, ranking, cands)

    for action in config.actions:
        objects = sorted(
            o for o in kb.objects_for(action, source=config.object_sources) if o in pick
        )
        singles = [b for b in (base("I", action, (o,)) for o in objects) if b is not None]
        out[("I", action)] = singles
        pairs = []
        # a pair's candidate is acceptable only where each object's is (same slot tables)
        acceptable = {
            b.objects: {c.receptacle for c in answers.accepted(b.present)} for b in singles
        }
        for a, b in combinations(singles, 2):
            if not home_rooms(kb, a.objects[0]) & home_rooms(kb, b.objects[0]):
                continue
            if acceptable[a.objects].isdisjoint(acceptable[b.objects]):
                continue  # base() would find no acceptable candidate
            pair = base("II", action, a.objects + b.objects)
            if pair is not None:
                pairs.append(pair)
        out[("II", action)] = pairs
        if action in PROCESS_ACTIONS:
            triples = []
            for single in singles:
                obj = single.objects[0]
                follow = dict(kb.followups(action, obj))
                processing = {c.receptacle for c in single.present}
                options = sorted(
                    r for r in recep if follow.get(r, 0) > 0 and fixture_of(r) not in processing
                )
                if options:
                    weights = [follow[r] for r in options]
                    triples.append((single, tuple(options), tuple(weights)))
            out[("III", action)] = triples
        if action == "put":
            placeable = set(
                zip(
                    kb.tables["placement"]["receptacle"],
                    kb.tables["placement"]["object"],
                    strict=True,
                )
            )
            tidy_pool = []
            for single in singles:
                accepted = _accepted_types(scene, single)
                options = tidy.destinations(scene, single.objects[0], accepted, placeable)
                if options is not None:
                    tidy_pool.append((single, options))
            out[("IV", "put")] = tidy_pool
    return out


def _accepted_types(scene: Scene, base: BaseTask) -> set[str]:
    """Every present type (fixture types included) accepted for ``base`` unmasked."""
    types, _ = answers.expand_fixtures(answers.accepted(base.present), answers.present_types(scene))
    return set(types)


def _tidy_bases(rng, pool: list, quota: int) -> list[BaseTask]:
    """Type IV base tasks: as many objects as ``pool`` ((base, destinations) pairs) offers,
    3 to 5, drawn without reuse, each scattered onto destinations at least
    ``tidy.TIDY_SPREAD[0]`` from the others' (then the next spread if too few fit)."""
    low, high = TIDY_OBJECTS
    pool = list(pool)
    chosen = []
    while quota > 0 and len(pool) >= low:
        k = min(high, len(pool))  # as many chains as the scene offers: the team needs them
        members: list = []
        moves: list[tuple[str, object]] = []
        for spread in tidy.TIDY_SPREAD:
            members, moves, taken = [], [], []
            for i in (int(i) for i in rng.permutation(len(pool))):
                if len(members) == k:
                    break
                placed = tidy.place(rng, pool[i][1], taken, spread)
                if placed is None:
                    continue
                members.append(pool[i])
                moves += placed
                taken += [(r.x, r.z) for _, r in placed]
            if len(members) >= low:
                break
        if len(members) < low:
            break
        bases = sorted((b for b, _ in members), key=lambda b: b.objects[0])
        chosen.append(
            BaseTask(
                "IV",
                "put",
                tuple(b.objects[0] for b in bases),
                (),
                (),
                None,
                tuple(b.present for b in bases),
                tuple(sorted((o, r.object_id) for o, r in moves)),
            )
        )
        pool = [item for item in pool if item not in members]
        quota -= 1
    return chosen


def _choose_put(rng, options: Sequence[str], weights: Sequence[int]) -> str:
    total = float(sum(weights))
    return options[int(rng.choice(len(options), p=[w / total for w in weights]))]


def _acceptable_count(item) -> int:
    base = item[0] if isinstance(item, tuple) else item
    return len(answers.accepted(base.present))


def select_base_tasks(
    kb: KnowledgeBase, scene: Scene, config: SamplerConfig, seed: int
) -> list[BaseTask]:
    """Balanced, seeded choice of base tasks for one scene.

    Per type, the first ``ceil(ambiguous_share * quota)`` draws come from candidates with at
    least two acceptable types present (tasks that need the choice), while there are any;
    the rest from every candidate left. Each phase cycles through the actions. Type IV draws
    its objects among those with two acceptable types or more when there are enough.
    """
    rng = make_rng(seed, "tasks", scene.scene_id)
    candidates = base_candidates(kb, scene, config)
    chosen: list[BaseTask] = []
    for task_type in ("I", "II", "III"):  # Type IV draws its objects after these
        quota = config.per_type.get(task_type, 0)
        actions = [a for a in config.actions if candidates.get((task_type, a))]
        pools = {a: list(candidates[(task_type, a)]) for a in actions}
        ambiguous_quota = math.ceil(config.ambiguous_share * quota)
        for phase in ("ambiguous", "any"):
            wanted = ambiguous_quota if phase == "ambiguous" else quota
            eligible = {
                a: [
                    k
                    for k, item in enumerate(pool)
                    if phase == "any" or _acceptable_count(item) > 1
                ]
                for a, pool in pools.items()
            }
            while wanted > 0 and quota > 0 and any(eligible.values()):
                for action in actions:
                    if wanted == 0 or quota == 0 or not eligible[action]:
                        continue
                    index = eligible[action].pop(int(rng.integers(len(eligible[action]))))
                    pick = pools[action][index]
                    pools[action][index] = None
                    eligible = {
                        a: [k for k in ks if pools[a][k] is not None] for a, ks in eligible.items()
                    }
                    if task_type == "III":
                        single, options, weights = pick
                        put = _choose_put(rng, options, weights)
                        pick = BaseTask(
                            "III", action, single.objects, single.ranking, single.present, put
                        )
                    chosen.append(pick)
                    quota -= 1
                    wanted -= 1
            pools = {a: [item for item in pool if item is not None] for a, pool in pools.items()}
    tidy_pool = candidates.get(("IV", "put"), [])
    ambiguous = [item for item in tidy_pool if _acceptable_count(item[0]) > 1]
    low = TIDY_OBJECTS[0]
    pool = ambiguous if len(ambiguous) >= low and config.ambiguous_share > 0 else tidy_pool
    chosen += _tidy_bases(rng, pool, config.per_type.get("IV", 0))
    return chosen


def task_id(scene_id: str, base: BaseTask, level: int) -> str:
    tail = f"-{base.put_receptacle}" if base.put_receptacle else ""
    return f"{scene_id}/{base.task_type}-{base.action}-{'+'.join(base.objects)}{tail}/m{level}"


@dataclass(frozen=True)
class Variant:
    """One solvable mask level of a base task."""

    level: int
    spec: TaskSpec
    masked: tuple[str, ...]  # canonical receptacle types masked, best first
    removed: frozenset[str]
    candidates: tuple[Candidate, ...]  # present candidates after masking, best first
    answers: tuple[str, ...]  # the reference answer's tie group (every fixture type)


def _lies_on(scene: Scene, removed: frozenset[str], objects, receptacle_types: set[str]) -> bool:
    """Whether an instance of any of ``objects`` lies in or on one of ``receptacle_types``."""
    kept = {o.object_id: o for o in scene.objects if o.object_id not in removed}
    return any(
        o.type in objects and o.parent in kept and kept[o.parent].type in receptacle_types
        for o in kept.values()
    )


def _masked_scenes(
    scene: Scene,
    groups: Sequence[Sequence[str]],
    levels: Iterable[int],
    objects: Sequence[str],
    report: SampleReport,
) -> Iterator[tuple[int, tuple[str, ...], frozenset[str], set[str]]]:
    """(level, masked types, removed ids, types left) for each level whose masking leaves
    an acceptable group and every target object type; the others are counted as dropped."""
    reachable = {o.object_id for o in scene.objects if o.poses} - set(scene.unreachable)
    for level in levels:
        if level >= len(groups):
            report.dropped["no_acceptable_left"] += 1
            continue
        masked = tuple(t for group in groups[:level] for t in group)
        removed = frozenset(removed_instances(scene, fixture_types(masked)) if masked else ())
        left = {
            o.type for o in scene.objects if o.object_id in reachable and o.object_id not in removed
        }
        if any(obj not in left for obj in objects):
            report.dropped["target_vanished"] += 1
            continue
        yield level, masked, removed, left


def _reference(acc: Sequence[Candidate], types_left: set[str]) -> tuple[str, ...]:
    """Every present type of the first tie group of ``acc``: the reference answer."""
    top = answers.tie_groups(acc)[0]
    return answers.expand_fixtures([c for c in acc if c.receptacle in top], types_left)[0]


def _lenient(
    kb, action: str, objects, present, types_left: set[str]
) -> tuple[tuple[str, ...], ...]:
    """Per object, the present types with some evidence and no human veto."""
    out = []
    for obj in objects:
        own = [c for c in answers.candidates(kb, action, (obj,), present) if c.plausible]
        out.append(answers.expand_fixtures(own, types_left)[0])
    return tuple(out)


def tidy_variants(
    kb: KnowledgeBase, scene: Scene, base: BaseTask, levels: Iterable[int], report: SampleReport
) -> list[Variant]:
    """Every solvable mask level of a Type IV task. The accepted types of all its objects are
    ranked by (best grade for any object, number of objects accepting them); level k masks
    the first k tie groups of that ranking. Every object must keep an acceptable type and
    lie on none of them. Masking applies to the scene with the objects scattered."""
    scene = scatter(scene, base.scattered)
    out = []
    best: dict[str, tuple[float, int]] = {}
    for present in base.object_present:
        for c in answers.accepted(present):
            grade, n = best.get(c.receptacle, (0.0, 0))
            best[c.receptacle] = (max(grade, c.grade), n + 1)
    ordered = sorted(best, key=lambda r: (-best[r][0], -best[r][1], r))
    groups: list[list[str]] = []
    for r in ordered:
        if groups and best[groups[-1][0]] == best[r]:
            groups[-1].append(r)
        else:
            groups.append([r])
    for level, masked, removed, _left in _masked_scenes(
        scene, groups, levels, base.objects, report
    ):
        present = answers.present_receptacles(scene, removed)
        types_left = answers.present_types(scene, removed)
        slots = []
        for obj in base.objects:
            acc = answers.accepted(answers.candidates(kb, "put", (obj,), present))
            slots.append(acc)
        if any(not acc for acc in slots):
            report.dropped["no_acceptable_left"] += 1
            continue
        expanded = [answers.expand_fixtures(acc, types_left) for acc in slots]
        if any(
            _lies_on(scene, removed, (obj,), set(types))
            for obj, (types, _) in zip(base.objects, expanded, strict=True)
        ):
            report.dropped["goal_holds_at_start"] += 1
            continue
        references = [_reference(acc, types_left) for acc in slots]
        lenient = _lenient(kb, "put", base.objects, present, types_left)
        spec = TaskSpec(
            task_type="IV",
            action="put",
            objects=base.objects,
            receptacle=references[0][0],
            lenient_receptacles=lenient,
            object_receptacles=tuple(r[0] for r in references),
            object_accepted=tuple(types for types, _ in expanded),
            object_grades=tuple(grades for _, grades in expanded),
        )
        union = tuple(dict.fromkeys(t for r in references for t in r))
        cands = tuple(c for acc in slots for c in acc)
        out.append(Variant(level, spec, masked, removed, cands, union))
    return out


def masked_variants(
    kb: KnowledgeBase,
    scene: Scene,
    base: BaseTask,
    levels: Iterable[int],
    report: SampleReport,
) -> list[Variant]:
    """Every solvable mask level of ``base``."""
    out = []
    for level, masked, removed, left in _masked_scenes(
        scene, base.groups, levels, base.objects, report
    ):
        if base.put_receptacle and base.put_receptacle not in left:
            report.dropped["put_receptacle_vanished"] += 1
            continue
        present = answers.present_receptacles(scene, removed, base.action)
        cands = tuple(answers.candidates(kb, base.action, base.objects, present))
        acc = answers.accepted(cands)
        if not acc:  # the remaining candidates lay in masked receptacles
            report.dropped["no_acceptable_left"] += 1
            continue
        types_left = answers.present_types(scene, removed)
        if base.action in PROCESS_ACTIONS:  # only a basin heats, cools or cleans, not its whole
            types_left -= set(BASIN_OF.values())
        accepted, grades = answers.expand_fixtures(acc, types_left)
        if base.action in PROCESS_ACTIONS:
            if _lies_on(scene, removed, base.objects, set(accepted)):
                report.dropped["target_in_processing_receptacle"] += 1
                continue
        elif _lies_on(scene, removed, base.objects, set(accepted)):
            report.dropped["goal_holds_at_start"] += 1
            continue
        reference = _reference(acc, types_left)
        lenient = _lenient(kb, base.action, base.objects, present, types_left)
        spec = TaskSpec(
            task_type=base.task_type,
            action=base.action,
            objects=base.objects,
            receptacle=reference[0],
            put_receptacle=base.put_receptacle,
            lenient_receptacles=lenient,
            accepted=accepted,
            grades=grades,
        )
        out.append(Variant(level, spec, masked, removed, cands, reference))
    return out


def ranked_above(ranking: Sequence[str], reference: Sequence[str]) -> int:
    """How many of the KB's candidates (in the scene's room kinds) rank above the reference
    answer: what an agent that trusts the KB without looking would try first."""
    canonical = {fixture_of(r) for r in reference}
    for n, receptacle in enumerate(ranking):
        if fixture_of(receptacle) in canonical:
            return n
    return len(ranking)


def task_rows(
    kb: KnowledgeBase,
    scene: Scene,
    config: SamplerConfig,
    seed: int,
    report: SampleReport,
    paraphraser: Paraphraser | None = None,
) -> list[TaskRow]:
    """Every task of one scene (base tasks and their masked variants)."""
    variants = []
    for base in select_base_tasks(kb, scene, config, seed):
        expand = tidy_variants if base.task_type == "IV" else masked_variants
        for variant in expand(kb, scene, base, config.mask_levels, report):
            variants.append((base, variant))
    if paraphraser:
        contexts = [scene_types_after(scene, v.removed) for _, v in variants]
        texts = paraphraser([v.spec for _, v in variants], seed, contexts)
    else:
        texts = [[]] * len(variants)
    rows = []
    # the template names each type unambiguously in the unmasked scene, so it is the same
    # at every mask level (masking only removes types)
    unmasked_types = scene_types_after(scene, frozenset())
    for (base, variant), paraphrases in zip(variants, texts, strict=True):
        spec = variant.spec
        decomposition = spec.decomposition()
        slots = range(len(spec.objects))
        if base.task_type == "IV":
            present = sorted(
                {c.receptacle: c for per in base.object_present for c in per}.values(),
                key=lambda c: (-c.grade, c.receptacle),
            )
            unmasked = min(len(answers.accepted(per)) for per in base.object_present)
            acceptable = min(len({fixture_of(t) for t in spec.accepted_for(v)}) for v in slots)
        else:
            present = list(base.present)
            unmasked = len(answers.accepted(base.present))
            acceptable = len(answers.accepted(variant.candidates))
        best_grade: dict[str, float] = {}
        for v in slots:
            for t, g in zip(spec.accepted_for(v), spec.grades_for(v), strict=True):
                best_grade[t] = max(best_grade.get(t, 0.0), g)
        rows.append(
            TaskRow(
                task_id=task_id(scene.scene_id, base, variant.level),
                scene_id=scene.scene_id,
                task_type=spec.task_type,
                action=spec.action,
                objects=list(spec.objects),
                receptacle=spec.receptacle,
                answers=list(variant.answers),
                accepted_receptacles=list(best_grade),
                accepted_grades=list(best_grade.values()),
                object_answers=[spec.reference_for(v) for v in slots],
                object_accepted=[list(spec.accepted_for(v)) for v in slots],
                object_grades=[list(spec.grades_for(v)) for v in slots],
                put_receptacle=spec.put_receptacle,
                mask_level=variant.level,
                masked_types=list(variant.masked),
                removed_objects=sorted(variant.removed),
                scattered=[{"object_id": o, "receptacle_id": r} for o, r in base.scattered],
                ranking=list(base.ranking),
                lenient_receptacles=[list(r) for r in spec.lenient_receptacles],
                present_ranking=[c.receptacle for c in present],
                present_grades=[c.grade for c in present],
                acceptable_present=acceptable,
                ranked_above_answer=ranked_above(base.ranking, variant.answers),
                unmasked_acceptable=unmasked,
                instruction=spec.template_sentence(unmasked_types),
                paraphrases=list(paraphrases),
                goal=spec.goal().to_dict(),
                lenient_goal=spec.lenient_goal().to_dict(),
                subtasks=[
                    {"verb": s.verb, "object": s.object, "receptacle": s.receptacle}
                    for s in decomposition.subtasks
                ],
                edges=[list(e) for e in decomposition.edges],
            )
        )
        report.tasks += 1
        report.by_type[spec.task_type] += 1
        report.by_action[spec.action] += 1
        report.by_level[variant.level] += 1
    return rows


def sample_tasks(
    kb: KnowledgeBase,
    scenes: Iterable[Scene],
    config: SamplerConfig,
    seed: int,
    paraphraser: Paraphraser | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> tuple[list[TaskRow], SampleReport]:
    check_kb(kb)
    report = SampleReport()
    scenes = list(scenes)
    rows: list[TaskRow] = []
    for scene in scenes:
        found = task_rows(kb, scene, config, seed, report, paraphraser)
        if not found:
            pick, recep = present_types(scene)
            if not recep:
                why = "no reachable receptacle"
            elif not pick:
                why = "no reachable pickupable object"
            else:
                why = "no (action, object) pair of the KB with an acceptable receptacle present"
            report.scenes_without_tasks[scene.scene_id] = why
        rows.extend(found)
        if progress:
            progress("tasks", 1, len(scenes))
    return rows, report


def spec_of_row(row: TaskRow | dict) -> TaskSpec:
    get = row.get if isinstance(row, dict) else lambda k: getattr(row, k)
    return TaskSpec(
        task_type=get("task_type"),
        action=get("action"),
        objects=tuple(get("objects")),
        receptacle=get("receptacle"),
        put_receptacle=get("put_receptacle"),
        lenient_receptacles=tuple(tuple(r) for r in get("lenient_receptacles")),
        accepted=tuple(get("accepted_receptacles")),
        grades=tuple(float(g) for g in get("accepted_grades")),
        **(
            dict(
                object_receptacles=tuple(get("object_answers")),
                object_accepted=tuple(tuple(a) for a in get("object_accepted")),
                object_grades=tuple(tuple(float(g) for g in gs) for gs in get("object_grades")),
            )
            if get("task_type") == "IV"
            else {}
        ),
    )
