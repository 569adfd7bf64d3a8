"""Parser accuracy on ALFRED's human task descriptions, and paraphrase round trips.

For every annotation of a heat/cool/clean/place task the expected parse comes from the
trajectory's ``pddl_params``:

=================================  ===========================================================
ALFRED task type                   expected actions; objects; destination
=================================  ===========================================================
pick_heat/cool/clean_then_place..  (heat|cool|clean, put); {object}; parent
pick_and_place_simple,             (put,); {object}; parent
pick_two_obj_and_place
=================================  ===========================================================

A put into a GarbageCan reads as throw on both sides (the KB's convention), so "Throw the
apple in the bin" and "Put the apple in the bin" both match a pick-and-place into the bin.
Objects match when the set of parsed object types is exactly {object} (two-object tasks
say "two apples"); the destination matches when the receptacle of the last put/throw is
the parent (a throw without one means the GarbageCan); an exact match is all three.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.kb.triples import ACTIONS, PLACE_TASKS, PROCESS_TASKS, THROW_RECEPTACLE
from emtp_bench.kb.vocab import PICKUPABLE
from emtp_bench.rng import make_rng
from emtp_bench.scenes.fixtures import fixture_of
from emtp_bench.tasks.language.parser import InstructionParser, ParsedInstruction
from emtp_bench.tasks.spec import PROCESS_ACTIONS, TIDY_OBJECTS, TaskSpec

EVAL_TASKS: tuple[str, ...] = (*PROCESS_TASKS, *PLACE_TASKS)


@dataclass(frozen=True)
class AlfredExample:
    """One human task description and what it should parse to."""

    split: str
    task_id: str
    task_type: str
    text: str
    actions: tuple[str, ...]
    object: str
    receptacle: str
    scene_types: frozenset[str] = frozenset()  # types present in the trajectory's scene


@dataclass
class Accuracy:
    """Per-field and exact-match accuracy over a set of examples."""

    n: int = 0
    object: int = 0
    receptacle: int = 0
    action: int = 0
    exact: int = 0
    by_task: dict[str, Counter] = field(default_factory=dict)

    def rate(self, name: str) -> float:
        return getattr(self, name) / self.n if self.n else 0.0

    def as_dict(self) -> dict[str, float | int]:
        return {
            "n": self.n,
            **{k: round(self.rate(k), 4) for k in ("object", "receptacle", "action", "exact")},
        }


def expected_actions(task_type: str, parent: str) -> tuple[str, ...]:
    place = "throw" if parent == THROW_RECEPTACLE else "put"
    process = PROCESS_TASKS.get(task_type)
    return (process, place) if process else (place,)


def alfred_examples(
    root: Path | str, splits: Sequence[str] = ("valid_seen", "valid_unseen"), on_bad: str = "skip"
) -> list[AlfredExample]:
    """Task descriptions of the heat/cool/clean/place trajectories of ``splits``."""
    from emtp_bench.alfred import AlfredCheckout, BadInputPolicy
    from emtp_bench.alfred.layouts import read_layout
    from emtp_bench.alfred.reader import iter_trajectories

    checkout = AlfredCheckout(root)
    examples: list[AlfredExample] = []
    fixed: dict[str, frozenset[str]] = {}
    for traj in iter_trajectories(checkout, list(splits), BadInputPolicy(on_bad)):
        if traj.task_type not in EVAL_TASKS or traj.pddl is None or not traj.pddl.parent_target:
            continue
        parent = traj.pddl.parent_target
        actions = expected_actions(traj.task_type, parent)
        plan = traj.scene.floor_plan
        if plan not in fixed:
            layout = read_layout(checkout, traj.scene.scene_num)
            fixed[plan] = frozenset(t for t in layout.object_types if t not in PICKUPABLE)
        placed = frozenset(p.type.base for p in traj.scene.object_poses)
        scene = fixed[plan] | placed
        for ann in traj.annotations:
            text = ann.task_desc.strip()
            if text:
                examples.append(
                    AlfredExample(
                        traj.split,
                        traj.task_id,
                        traj.task_type,
                        text,
                        actions,
                        traj.pddl.object_target.base,
                        parent,
                        scene,
                    )
                )
    return examples


def score_example(example: AlfredExample, parsed: ParsedInstruction) -> dict[str, bool]:
    """Which fields of one parse are right."""
    obj = set(parsed.objects) == {example.object}
    destination = parsed.destination
    if destination is None and parsed.actions and parsed.actions[-1] == "throw":
        destination = THROW_RECEPTACLE  # "trash the potato": throwing names the bin
    # a Sink for a SinkBasin (a Bathtub for a BathtubBasin) is the same fixture
    receptacle = destination is not None and fixture_of(destination) == fixture_of(
        example.receptacle
    )
    action = parsed.canonical_actions() == example.actions
    return {
        "object": obj,
        "receptacle": receptacle,
        "action": action,
        "exact": obj and receptacle and action,
    }


def evaluate_parser(
    parser: InstructionParser, examples: Sequence[AlfredExample], grounded: bool = True
) -> tuple[Accuracy, list[tuple[AlfredExample, ParsedInstruction, dict[str, bool]]]]:
    """Accuracy over ``examples`` and every (example, parse, verdict); ``grounded`` parses
    each description with its scene's types (``False``: without any scene)."""
    acc = Accuracy()
    rows = []
    scenes = [e.scene_types or None for e in examples] if grounded else None
    parses = parser.parse_many([e.text for e in examples], scene_types=scenes)
    for example, parsed in zip(examples, parses, strict=True):
        verdict = score_example(example, parsed)
        acc.n += 1
        tally = acc.by_task.setdefault(example.task_type, Counter())
        tally["n"] += 1
        for name, ok in verdict.items():
            if ok:
                setattr(acc, name, getattr(acc, name) + 1)
                tally[name] += 1
        rows.append((example, parsed, verdict))
    return acc, rows


def group_texts(examples: Iterable[AlfredExample]) -> dict[str, list[str]]:
    """Descriptions grouped by trajectory (one ALFRED task instance)."""
    groups: dict[str, list[str]] = {}
    for e in examples:
        groups.setdefault(f"{e.split}/{e.task_id}", []).append(e.text)
    return groups


def kb_specs(kb: KnowledgeBase, seed: int = 0, per_action: int = 12) -> list[TaskSpec]:
    """A spread of tasks over the KB for measuring paraphrases: every attested (action,
    object) as Type I, up to ``per_action`` Type II pairs sharing their top receptacle per
    action, and every attested Type III follow-up (object, put receptacle) of heat/cool/clean.
    Receptacles are the KB's top candidates. Type IV tasks come from :func:`tidy_specs`."""
    specs: list[TaskSpec] = []
    for action in ACTIONS:
        objects = kb.objects_for(action, source="alfred")
        top = {}
        for obj in objects:
            ranked = kb.ranked_receptacles(action, obj, source="alfred")
            if ranked:
                top[obj] = ranked[0].receptacle
                specs.append(TaskSpec("I", action, (obj,), top[obj]))
        pairs = [(a, b) for a, b in combinations(sorted(top), 2) if top[a] == top[b]]
        rng = make_rng(seed, "kb_specs", action)
        chosen = sorted(rng.permutation(len(pairs))[:per_action].tolist()) if pairs else []
        for index in chosen:
            a, b = pairs[index]
            specs.append(TaskSpec("II", action, (a, b), top[a]))
        if action in PROCESS_ACTIONS:
            for obj in sorted(top):
                for put_receptacle, _count in kb.followups(action, obj):
                    if put_receptacle != top[obj]:
                        specs.append(TaskSpec("III", action, (obj,), top[obj], put_receptacle))
    return specs


def tidy_specs(kb: KnowledgeBase, seed: int = 0, count: int = 60) -> list[TaskSpec]:
    """``count`` Type IV tasks for measuring paraphrases: 3 to 5 distinct objects drawn
    from those ALFRED attests for put (sorted, as the sampler lists them), each with the
    KB's top receptacle for putting it away."""
    objects = kb.objects_for("put", source="alfred")
    top = {}
    for obj in objects:
        ranked = kb.ranked_receptacles("put", obj, source="alfred")
        if ranked:
            top[obj] = ranked[0].receptacle
    pool = sorted(top)
    rng = make_rng(seed, "tidy_specs")
    low, high = TIDY_OBJECTS
    specs = []
    for _ in range(count if len(pool) >= low else 0):
        k = int(rng.integers(low, min(high, len(pool)) + 1))
        chosen = tuple(sorted(pool[int(i)] for i in rng.choice(len(pool), size=k, replace=False)))
        receptacles = tuple(top[o] for o in chosen)
        specs.append(
            TaskSpec(
                "IV",
                "put",
                chosen,
                receptacles[0],
                object_receptacles=receptacles,
                object_accepted=tuple((r,) for r in receptacles),
            )
        )
    return specs
