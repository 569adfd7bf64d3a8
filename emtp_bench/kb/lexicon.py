"""The language lexicon: words people use for actions and object types.

Sentences parsed (with spaCy's tagger, parser and lemmatizer only, in batches):

* every ``task_desc`` of a trajectory with a plan ("Put a heated apple on the table"), and
* every ``high_descs[i]`` aligned to a HeatObject/CoolObject/CleanObject plan step
  ("Warm the potato up in the microwave").

Extraction rules (documented in docs/knowledge_base.md):

* Verb phrases are a verb's lemma plus its particles ("warm up", "throw away").
  In a step description every verb counts for the step's action. In a task description
  of a place task every verb counts for put (throw when the parent is a GarbageCan); in a
  heat/cool/clean task description the last verb governing a locative preposition counts
  for put and the other verbs for the processing action.
* Noun phrases are a noun chunk's compound modifiers plus its root lemma, lower case
  ("kitchen counter", "apple"). The direct object of the first verb names the task's
  object (for "slice of X", X); locative prepositional objects name the receptacles, in
  order (movable receptacle first, parent last); in a step description the locative object
  names the step's appliance.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from emtp_bench.alfred.traj import Trajectory
from emtp_bench.kb.triples import MOVABLE_TASK, PROCESS_ACTIONS, PROCESS_TASKS, THROW_RECEPTACLE
from emtp_bench.processes import worker_pool
from emtp_bench.records.kb import LexiconRow

LOCATIVE_PREPS = frozenset(
    [
        "in",
        "on",
        "into",
        "onto",
        "inside",
        "at",
        "to",
        "under",
        "beneath",
        "near",
        "beside",
        "by",
        "atop",
        "within",
        "over",
    ]
)
PIECE_WORDS = frozenset(["slice", "piece", "half", "wedge", "chunk", "bit", "loaf"])
SPATIAL_NOUNS = frozenset(
    [
        "front",
        "right",
        "left",
        "side",
        "top",
        "bottom",
        "edge",
        "corner",
        "middle",
        "back",
        "end",
        "room",
        "area",
        "center",
        "centre",
        "inside",
        "outside",
        "part",
        "spot",
        "place",
        "way",
    ]
)
MIN_COUNT = 2  # phrases seen fewer times are not kept


@dataclass(frozen=True)
class LexContext:
    """What a sentence is known to talk about.

    ``actions`` lists the action of each verb role: for a step description one action; for a
    task description (process action or None, put action). ``objects`` are the object types
    in mention order: the object first, then receptacles.
    """

    source: str  # "step" or "task"
    movable: bool  # a pick_and_place_with_movable_recep task: its first object is ambiguous
    process_action: str | None
    place_action: str | None
    object_type: str
    receptacles: tuple[str, ...]


@dataclass(frozen=True)
class LexItem:
    text: str
    context: LexContext


def lexicon_items(trajectories: Iterable[Trajectory]) -> list[LexItem]:
    """The sentences to parse, with what each is known to describe."""
    items: list[LexItem] = []
    for traj in trajectories:
        if traj.pddl is None or traj.plan is None or traj.task_type is None:
            continue
        obj = traj.pddl.object_target.base
        parent = traj.pddl.parent_target
        task = traj.task_type
        if parent is None or task == "look_at_obj_in_light":
            continue
        place = "throw" if parent == THROW_RECEPTACLE else "put"
        process = PROCESS_TASKS.get(task)
        receptacles = tuple(r for r in (traj.pddl.mrecep_target, parent) if r)
        task_ctx = LexContext("task", task == MOVABLE_TASK, process, place, obj, receptacles)
        for ann in traj.annotations:
            if ann.task_desc.strip():
                items.append(LexItem(ann.task_desc.strip(), task_ctx))
        if process is None:
            continue
        step_name = PROCESS_ACTIONS[process]
        for step_pos, step in enumerate(traj.plan):
            if step.planner_action != step_name or step.receptacle_type is None:
                continue
            step_ctx = LexContext("step", False, process, None, obj, (step.receptacle_type,))
            for ann in traj.annotations:
                if step_pos < len(ann.high_descs) and ann.high_descs[step_pos].strip():
                    items.append(LexItem(ann.high_descs[step_pos].strip(), step_ctx))
    return items


def _verb_phrase(tok) -> str:
    particles = [c.lemma_.lower() for c in tok.children if c.dep_ == "prt"]
    return " ".join([tok.lemma_.lower(), *particles])


def _noun_phrase(tok) -> str | None:
    """Compounds plus the root lemma of the noun chunk headed by ``tok``."""
    if tok.pos_ not in ("NOUN", "PROPN"):
        return None
    if tok.lemma_.lower() in PIECE_WORDS:
        for child in tok.children:
            if child.dep_ == "prep" and child.lemma_.lower() == "of":
                objs = [g for g in child.children if g.dep_ == "pobj"]
                if objs:
                    return _noun_phrase(objs[0])
    parts = [c.lemma_.lower() for c in tok.lefts if c.dep_ == "compound" and c.is_alpha]
    parts.append(tok.lemma_.lower())
    phrase = " ".join(p for p in parts if p.isalpha())
    return phrase or None


def _locative_objects(verb) -> list:
    """Prepositional objects of locative prepositions under ``verb``, in sentence order."""
    found = []
    stack = [verb]
    while stack:
        node = stack.pop()
        for child in node.children:
            if child.dep_ == "prep" and child.lemma_.lower() in LOCATIVE_PREPS:
                found.extend(g for g in child.children if g.dep_ == "pobj")
            if child.dep_ in ("prep", "pobj", "advmod", "prt", "dobj"):
                stack.append(child)
    return sorted(found, key=lambda t: t.i)


def extract(doc, ctx: LexContext) -> list[tuple[str, str, str]]:
    """(kind, key, phrase) uses found in one parsed sentence."""
    out: list[tuple[str, str, str]] = []
    verbs = [t for t in doc if t.pos_ == "VERB" and t.is_alpha]
    if not verbs:
        return out
    if ctx.source == "step":
        for v in verbs:
            out.append(("action", ctx.process_action, _verb_phrase(v)))
    else:
        locative = [v for v in verbs if _locative_objects(v)]
        put_verb = locative[-1] if locative else None
        for v in verbs:
            if ctx.process_action is None or (
                v is put_verb and (len(verbs) > 1 or _has_state_modifier(doc))
            ):
                out.append(("action", ctx.place_action, _verb_phrase(v)))
            else:
                out.append(("action", ctx.process_action, _verb_phrase(v)))
    first = verbs[0]
    dobjs = [c for c in first.children if c.dep_ == "dobj"]
    if dobjs and not ctx.movable:
        phrase = _noun_phrase(dobjs[0])
        if phrase:
            out.append(("object", ctx.object_type, phrase))
    targets: list = []
    for v in verbs:
        targets.extend(_locative_objects(v))
    targets = [
        t
        for t in sorted(set(targets), key=lambda t: t.i)
        if t.pos_ in ("NOUN", "PROPN") and t.lemma_.lower() not in SPATIAL_NOUNS
    ]
    if ctx.receptacles and targets:
        if len(ctx.receptacles) == 1 or ctx.movable:
            pairs = [(ctx.receptacles[-1], targets[-1])]
        else:
            pairs = list(zip(ctx.receptacles, targets[-len(ctx.receptacles) :], strict=False))
        for receptacle, tok in pairs:
            phrase = _noun_phrase(tok)
            if phrase:
                out.append(("object", receptacle, phrase))
    return out


def _has_state_modifier(doc) -> bool:
    return any(t.dep_ == "amod" and t.tag_ in ("VBN", "JJ") for t in doc)


def _parse_chunk(
    groups: Sequence[tuple[str, tuple[LexContext, ...]]],
) -> list[tuple[str, str, str]]:
    """Parse each distinct text once and extract its uses for every context it has."""
    from emtp_bench.nlp import load_english

    nlp = load_english().nlp  # every text is distinct here: no doc cache
    found: list[tuple[str, str, str]] = []
    docs = nlp.pipe([g[0] for g in groups], batch_size=256)
    for doc, (_text, contexts) in zip(docs, groups, strict=True):
        for ctx in contexts:
            found.extend(extract(doc, ctx))
    return found


def _init_worker() -> None:
    os.environ["OPENBLAS_NUM_THREADS"] = "1"


def group_by_text(items: Sequence[LexItem]) -> list[tuple[str, tuple[LexContext, ...]]]:
    """Distinct texts in first-seen order, each with the contexts it occurs in."""
    grouped: dict[str, list[LexContext]] = {}
    for item in items:
        grouped.setdefault(item.text, []).append(item.context)
    return [(text, tuple(ctxs)) for text, ctxs in grouped.items()]


def count_uses(items: Sequence[LexItem], workers: int = 1, on_progress=None) -> Counter:
    """Parse ``items`` (in ``workers`` processes) and count (kind, key, phrase) uses.

    The count does not depend on ``workers``: chunks are merged in input order.
    ``on_progress`` receives the number of distinct sentences parsed per chunk.
    """
    groups = group_by_text(items)
    chunk_size = 1000
    chunks = [groups[i : i + chunk_size] for i in range(0, len(groups), chunk_size)]
    counts: Counter = Counter()
    if workers <= 1 or len(chunks) <= 1:
        for chunk in chunks:
            counts.update(_parse_chunk(chunk))
            if on_progress:
                on_progress(len(chunk))
        return counts
    with worker_pool(workers, "fork", _init_worker) as pool:  # Ctrl-C is the parent's
        for chunk, found in zip(chunks, pool.imap(_parse_chunk, chunks), strict=True):
            counts.update(found)
            if on_progress:
                on_progress(len(chunk))
    return counts


def lexicon_rows(counts: Counter, min_count: int = MIN_COUNT) -> list[LexiconRow]:
    """Rows with shares, keeping phrases used at least ``min_count`` times for a key."""
    key_totals: Counter = Counter()
    phrase_totals: Counter = Counter()
    for (kind, key, phrase), n in counts.items():
        key_totals[(kind, key)] += n
        phrase_totals[(kind, phrase)] += n
    rows = [
        LexiconRow(
            kind,
            key,
            phrase,
            n,
            n / key_totals[(kind, key)],
            n / phrase_totals[(kind, phrase)],
        )
        for (kind, key, phrase), n in counts.items()
        if n >= min_count
    ]
    return sorted(rows, key=lambda r: (r.kind, r.key, -r.count, r.phrase))
