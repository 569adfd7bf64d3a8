"""Rule-based instruction parser: text -> actions, objects and explicit receptacles.

Rules, over spaCy's tagger, dependency parser and lemmatizer (details in docs/language.md):

* **Verbs.** A token is a verb if spaCy tags it VERB, or if it heads the sentence (or a
  conjunct) with a direct object or particle and its lemma starts a known verb phrase
  ("Warm the bread up" tags *warm* ADJ). Its phrase is the lemma plus particles and an
  "away"/"out"/"up"/"down"/"off"/"back" adverb; the verb map
  (:data:`~emtp_bench.tasks.language.vocab.ACTION_VERBS`) names its action, longest
  phrase first ("throw away" -> throw, "put away" -> put). Carrying verbs ("move",
  "bring", "take") mean put only with a destination or "away".
* **Destinations.** Prepositional objects of destination prepositions ("in", "on", "to",
  "into" ...) under a verb or its direct object, following chains ("on a plate on a
  counter"); the last one that names a receptacle type is the verb's receptacle. "from",
  "by", "next to", "with" ... never name a destination.
* **Objects.** Noun-phrase heads outside prepositional phrases (direct objects, subjects
  of "needs to be heated") that name a pickupable type; a portion word takes its "of"
  complement ("a slice of bread" -> Bread). Mentions of a type already seen and pronouns
  add nothing; "two"/"both" repeat the type.
* **States.** A state adjective or participle on an object ("a heated apple", "the bread
  heated") adds its action; before the noun it precedes the action of the governing verb
  ("Put a heated apple on the table" -> heat, put).
* **Process then put.** A heat/cool/clean verb whose destination is a receptacle the KB
  never uses for that action means "process, then put there" ("Warm up the cup on the
  coffee maker" -> heat, put on CoffeeMachine); a put into the KB's top appliance of a
  process followed by another put is that process ("put it in the fridge, then in the
  sink" -> cool, put).
* **Order and places.** A verb of an "after"/"once" clause precedes the verb it hangs on,
  one of a "before" clause follows it; places said in turn are each a put ("put it in the
  fridge, back in the microwave"); a put next to a fixture goes on the surface around it
  ("by the sink" -> CounterTop); part words name their modifier's place ("the desk top").
  The word lists with their sources are in :mod:`.parser_words`.
* Consecutive repeats of an action merge ("heat the tomato and heat the bread" -> heat);
  the last destination named wins. A task has one process, so a second, different one
  is a put into its KB appliance ("heat an apple and chill it" -> heat, put in Fridge).
* **Tidy up.** "tidy (up)" is put; "clean up" governing 3 to 5 object types is put too
  ("Clean up the book, the mug and the pen"), with one or two it stays clean ("clean up
  a rag"). :attr:`ParsedInstruction.task_type` says which task type a parse reads as.

Repairs for the small model's misparses: a sentence-initial imperative read as a noun is
parsed again behind "Please"; a noun right after a destination preposition is a
destination even when parsed as an object ("put on the night stand"); two adjacent nouns
with the same head are one name ("the tissue box"); "put washed ladle on counter" reads
*washed* as a state, not a verb.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Container, Iterable, Sequence
from dataclasses import dataclass, field, replace

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.lru import lookup_batch
from emtp_bench.scenes.fixtures import fixture_types
from emtp_bench.tasks.language.coordination import ListItem, ObjectList, find_object_list
from emtp_bench.tasks.language.lexicon import LanguageLexicon, language_lexicon
from emtp_bench.tasks.language.parser_words import (
    EXTRA_CARRY_VERBS,
    NOT_PLACES,
    OTHER_WORDS,
    PART_HEADS,
    RELATIVE_SURFACES,
    RELATIVE_WORDS,
    WATER_WORDS,
)
from emtp_bench.tasks.language.vocab import (
    CARRY_VERBS,
    DESTINATION_PREPS,
    NOT_NAMES_OF,
    NUMBER_WORDS,
    PIECE_WORDS,
    SPATIAL_WORDS,
    TIDY_PHRASES,
)
from emtp_bench.tasks.spec import TIDY_OBJECTS

#: nouns whose "of" complement is the place ("the top of the desk", "the base of the
#: coffee maker", "the door of the fridge")
OF_PARTS = SPATIAL_WORDS | PART_HEADS
#: words under which a destination preposition names no place of the put ("from")
NON_PLACE_HEADS = frozenset(("from", "off", "out"))
#: put verbs the small model tags as nouns in a list of steps ("..., place/NOUN on the desk")
BARE_PUT_VERBS = frozenset(("place", "put"))
#: verbs that mean put with a destination; the documented extra ones need a direct object
CARRIERS = CARRY_VERBS | frozenset(EXTRA_CARRY_VERBS)
#: "in one of the drawers", "on the second from the bottom shelf": the "of"/"from"
#: complement of these words is the place
SELECTORS = frozenset("one each any either some first second third last".split())
#: destination prepositions that only locate when a stronger one names the place ("inside
#: the drawer at the end of the counter")
WEAK_DESTINATIONS = frozenset(("at",))
PARTICLE_ADVERBS = frozenset("away out up down off back".split())
OBJECT_DEPS = frozenset("dobj nsubj nsubjpass attr oprd appos ROOT dep npadvmod obj".split())
MODIFIER_DEPS = frozenset(("compound", "amod", "nmod"))
VERBAL_DEPS = frozenset("ROOT conj xcomp ccomp advcl dep acl relcl pcomp".split())
#: prepositions that place a thing beneath a fixture; only UNDER_PLACES make it a destination
UNDER_PREPS = frozenset("under underneath beneath below".split())
#: what "under X" puts a thing into: the cabinet under the sink, the coffee machine's spout
UNDER_PLACES = {"SinkBasin": "Cabinet", "Sink": "Cabinet", "CoffeeMachine": "CoffeeMachine"}
#: a knife named beside another object in a sentence about cutting is the tool, not a target
#: prepositions that locate a destination rather than name another ("the drawer at the end
#: of the counter", "the bench in front of the couch")
LOCATORS = frozenset(
    "of at under underneath beneath below near by beside behind next above".split()
)
CUTTERS = frozenset(("Knife", "ButterKnife"))
CUTTING_WORDS = frozenset("slice cut chop dice sliced".split())
#: words under which "X is cold" asks for the state ("make sure the apple is cold")
REQUEST_GOVERNORS = frozenset("sure ensure certain check want need like".split())
PREDICATE_DEPS = frozenset("acomp oprd xcomp ccomp dobj".split())
PRONOUNS = frozenset("it them they this these".split())
PROMPT = "Please"
LEAD_WORDS = frozenset("please first then now just to and so".split())
PROCESS = ("heat", "cool", "clean")
PLACE = ("put", "throw")
THROW_RECEPTACLE = "GarbageCan"
PARSE_CACHE = 16_384  # parses kept per parser


@dataclass(frozen=True)
class Mention:
    """A noun phrase read as a type: ``Mention("kitchen counter", "receptacle", "CounterTop")``.

    ``phrase`` is the form found in the noun index (lower case, modifiers included);
    ``determiner`` the phrase's article or other determiner ("a", "the", "" for none)."""

    phrase: str
    role: str  # "object" or "receptacle"
    type: str
    index: int = field(default=-1, compare=False)  # the head token's position
    determiner: str = field(default="", compare=False)


@dataclass(frozen=True)
class ParsedInstruction:
    """What an instruction asks for.

    ``actions`` in execution order; ``objects`` the object types (a type twice for "two
    apples"); ``explicit_receptacles`` the destinations named, in order;
    ``action_receptacles`` the destination of each action (None where none is named);
    ``mentions`` every noun phrase read as an object or a destination, in text order.
    """

    actions: tuple[str, ...]
    objects: tuple[str, ...]
    explicit_receptacles: tuple[str, ...]
    action_receptacles: tuple[str | None, ...] = field(default=(), compare=False)
    mentions: tuple[Mention, ...] = field(default=(), compare=False, repr=False)

    @property
    def destination(self) -> str | None:
        """The receptacle named for the last put/throw action, if any."""
        for action, receptacle in zip(
            reversed(self.actions), reversed(self.action_receptacles), strict=False
        ):
            if action in PLACE:
                return receptacle
        return None

    @property
    def task_type(self) -> str | None:
        """The task type the parse reads as: I or II (one action, one or two object types),
        III (heat/cool/clean then put, one object type), IV (put, 3 to 5 object types), or
        None for no task of the benchmark."""
        kinds = len(dict.fromkeys(self.objects))
        actions = self.canonical_actions()
        if len(actions) == 2 and actions[0] in PROCESS and actions[1] in PLACE:
            return "III" if kinds == 1 else None
        if len(actions) != 1 or not kinds:
            return None
        if kinds <= 2:
            return "I" if kinds == 1 else "II"
        low, high = TIDY_OBJECTS
        return "IV" if actions == ("put",) and low <= kinds <= high else None

    def canonical_actions(self) -> tuple[str, ...]:
        """Actions with a put into the garbage can read as throw (the KB's convention)."""
        return tuple(
            "throw" if a == "put" and r == THROW_RECEPTACLE else a
            for a, r in zip(self.actions, self.action_receptacles, strict=False)
        )


@dataclass
class _Action:
    key: float
    action: str
    receptacle: str | None
    tidy: bool = False  # said with a TIDY_PHRASES verb ("clean up")


class InstructionParser:
    """Parses instructions with spaCy and the KB's lexicon (see the module docstring)."""

    def __init__(self, kb: KnowledgeBase | None = None, nlp=None):
        from emtp_bench.nlp import load_english

        self.kb = kb if kb is not None else KnowledgeBase.bundled()
        self.lexicon: LanguageLexicon = language_lexicon(self.kb)
        self.nlp = nlp if nlp is not None else load_english()
        self._ranked_cache: dict[tuple, list[str]] = {}
        self._scene: frozenset[str] | None = None  # the scene of the text being read
        self._demoted: set[int] = set()  # participles of the doc being read that are states
        self._parses: OrderedDict[tuple, ParsedInstruction] = OrderedDict()

    # API ------------------------------------------------------------------------------------
    def parse(self, text: str, scene_types: Iterable[str] | None = None) -> ParsedInstruction:
        """Parse one instruction; with ``scene_types`` (the types present where it is
        said) a noun names a present type where it can
        (:meth:`~.lexicon.LanguageLexicon.resolve_in_scene`)."""
        scenes = None if scene_types is None else [scene_types]
        return self.parse_many([text], scene_types=scenes)[0]

    def parse_many(
        self,
        texts: Iterable[str],
        batch_size: int = 256,
        scene_types: Sequence[Iterable[str] | None] | None = None,
    ) -> list[ParsedInstruction]:
        """Parse many instructions in batches (``nlp.pipe``); ``scene_types[i]`` are the
        types present in text i's scene (None: no scene).

        spaCy's small model often reads a sentence-initial imperative ("Place two vases on
        the shelf") as a noun; such sentences are parsed again behind "Please", which
        steers it to the imperative, and the better-tagged parse is kept. A sentence with a
        list of object names is read again with the list replaced by a pronoun
        (:mod:`.coordination`).

        A parse depends only on the text and its scene types, so each distinct pair is
        read once per parser while it is among the ``PARSE_CACHE`` pairs used last.
        """
        texts = list(texts)
        if scene_types is not None and len(scene_types) != len(texts):
            raise ValueError(f"scene_types has {len(scene_types)} entries for {len(texts)} texts")
        given = scene_types if scene_types is not None else [None] * len(texts)
        keys = [(text, _scene(types)) for text, types in zip(texts, given, strict=True)]
        return lookup_batch(
            self._parses, keys, lambda missing: self._parse_fresh(missing, batch_size), PARSE_CACHE
        )[0]

    def _parse_fresh(self, keys: list[tuple], batch_size: int) -> list[ParsedInstruction]:
        """:meth:`parse_many` of ``(text, scene)`` pairs, without the memo."""
        if not keys:
            return []
        texts = [text for text, _scene_types in keys]
        scenes = [scene for _text, scene in keys]
        docs = self.docs(texts, batch_size)
        lists = {i: found for i, d in enumerate(docs) if (found := self._list(d)) is not None}
        subs = {i: found.substitute(docs[i]) for i, found in lists.items()}
        listed = self.docs([text for text, _offset in subs.values()], batch_size)
        sub_docs = dict(zip(subs, listed, strict=True))
        parsed = []
        for i, d in enumerate(docs):
            self._scene = scenes[i]
            try:
                if i in lists:
                    parsed.append(self._read_listed(lists[i], *subs[i], sub_docs[i]))
                else:
                    parsed.append(self._read(d))
            finally:
                self._scene = None
        return parsed

    def docs(self, texts: Iterable[str], batch_size: int = 256) -> list:
        """The spaCy docs :meth:`parse_many` reads: a doc whose first word is a misread
        imperative is replaced by the parse of ``"Please " + text`` when that reads it as a
        verb (its first token is then the added "Please")."""
        texts = list(texts)
        docs = list(self.nlp.pipe(texts, batch_size=batch_size))
        retry = [i for i, doc in enumerate(docs) if self._misread_imperative(doc)]
        if retry:
            prompted = [f"{PROMPT} {texts[i][:1].lower()}{texts[i][1:]}" for i in retry]
            for i, doc in zip(retry, self.nlp.pipe(prompted, batch_size=batch_size), strict=True):
                if len(doc) > 1 and doc[1].pos_ == "VERB":
                    docs[i] = doc
        return docs

    def _misread_imperative(self, doc) -> bool:
        if not len(doc) or doc[0].pos_ == "VERB":
            return False
        return self._verb_head(doc[0])

    def _verb_head(self, tok) -> bool:
        heads = self.lexicon.verb_heads
        return (tok.lower_ in heads or tok.lemma_.lower() in heads) or (
            tok.lower_ in CARRIERS or tok.lemma_.lower() in CARRIERS
        )

    def action_verbs(self, doc) -> list[tuple]:
        """``(token, action)`` for every verb of ``doc`` that names an action, in order."""
        verbs, states = self._verbs(doc)
        outer, self._demoted = self._demoted, {t.i for t in states}
        try:
            found = []
            for verb in verbs:
                action = self._verb_action(verb)
                if action is not None:
                    found.append((verb, action))
        finally:
            self._demoted = outer
        return found

    def _verbs(self, doc) -> tuple[list, list]:
        """Verb tokens, and participles that report a state ("put washed ladle on counter")."""
        verbs = [t for t in doc if self._is_verb(t)]
        for sent in _sentences(doc):  # every sentence's first word may be a misread imperative
            lead = next((t for t in sent if t.is_alpha and t.lower_ not in LEAD_WORDS), None)
            if lead is not None and lead.i not in {v.i for v in verbs} and self._verb_head(lead):
                verbs.append(lead)
        states = []
        for verb in list(verbs):
            prev = doc[verb.i - 1] if verb.i > 0 else None
            if (
                prev is not None
                and verb.tag_ in ("VBN", "VBD", "JJ")
                and self.lexicon.state_action(verb.lower_)
                and self._verb_head(prev)
            ):
                verbs.remove(verb)
                states.append(verb)
                if prev.i not in {v.i for v in verbs}:
                    verbs.append(prev)
            elif (
                prev is not None
                and verb.tag_ in ("VBN", "VBD")
                and self.lexicon.state_action(verb.lower_)
                and prev.lower_ in ("and", ",", "a", "an", "the")
                and verb.i + 1 < len(doc)
                and doc[verb.i + 1].pos_ in ("NOUN", "PROPN")
                and doc[verb.i + 1].dep_ in ("compound", "amod", "nmod")
            ):  # "put a knife and microwaved/VBD apple slice in the sink"
                verbs.remove(verb)
                states.append(verb)
            elif (
                verb.dep_ == "acl"
                and verb.tag_ == "VBN"
                and verb.head.pos_ in ("NOUN", "PROPN")
                and self.lexicon.state_action(verb.lower_)
            ):  # "place a bowl filled/acl with water in the cabinet": how the object is
                verbs.remove(verb)
                states.append(verb)
        verbs.sort(key=lambda t: t.i)
        return verbs, states

    def parse_doc(self, doc) -> ParsedInstruction:
        """Parse a spaCy ``Doc`` of one instruction."""
        found = self._list(doc)
        if found is None:
            return self._read(doc)
        text, offset = found.substitute(doc)
        return self._read_listed(found, text, offset, self.docs([text])[0])

    def _list(self, doc) -> ObjectList | None:
        return find_object_list(doc, self.lexicon)

    def _read_listed(self, found: ObjectList, text: str, offset: int, doc) -> ParsedInstruction:
        """The parse of ``doc``, the text with ``found`` replaced by a pronoun at character
        ``offset``; the list's items are the objects at the pronoun and mention indices are
        those of the original doc."""
        prefix = len(doc.text) - len(text)  # "Please " added by :meth:`docs`
        at = offset + prefix
        pronoun = next(t.i for t in doc if t.idx <= at < t.idx + len(t.text))
        width = found.end - found.start - 1
        lead = 1 if prefix else 0

        def original(i: int) -> int:
            return i - lead + (width if i > pronoun else 0)

        parsed = self._read(doc, (pronoun, found.items))
        mentions = [replace(m, index=original(m.index)) for m in parsed.mentions]
        mentions += [
            Mention(t.phrase, "object", t.type, t.index, t.determiner) for t in found.items
        ]
        return replace(parsed, mentions=tuple(sorted(mentions, key=lambda m: m.index)))

    def _read(
        self, doc, listed: tuple[int, tuple[ListItem, ...]] | None = None
    ) -> ParsedInstruction:
        """The rules over one doc; ``listed`` is a pronoun's token index and the list items
        it stands for."""
        verbs, demoted = self._verbs(doc)
        verb_ids = {t.i for t in verbs}
        demoted_ids = {t.i for t in demoted}
        self._demoted = demoted_ids
        entries: list[_Action] = []
        objects: list[tuple[str, int]] = []  # (type, multiplicity)
        object_tokens: list = []
        mentions: dict[int, Mention] = {}
        for head in doc:
            if listed is not None and head.i == listed[0]:
                object_tokens.append(head)
                for item in listed[1]:
                    if item.type not in (o for o, _n in objects):
                        objects.append((item.type, 1))
                continue
            if not _is_noun_head(head, self.lexicon.known_phrases):
                continue
            if self._role(head) != "object":
                continue
            found = self._resolve_mention(head, "object")
            if found is None:
                continue
            mentions[head.i] = found
            obj_type = found.type
            object_tokens.append(head)
            if obj_type not in (o for o, _n in objects):
                objects.append((obj_type, self._multiplicity(head)))
        if len(objects) > 1 and any(t.lemma_.lower() in CUTTING_WORDS for t in doc):
            # "put a knife and a cold tomato slice on the counter": the knife slices
            kept = [o for o in objects if o[0] not in CUTTERS]
            if kept:
                objects = kept
                object_tokens = [
                    t
                    for t in object_tokens
                    if mentions.get(t.i) is None or mentions[t.i].type not in CUTTERS
                ]
        object_ids = {t.i for t in object_tokens}
        for verb in verbs:
            action = self._verb_action(verb)
            if action is None:
                continue
            root = verb.sent.root if doc.has_annotation("DEP") else None  # its own sentence's
            place = self._destination_mention(verb, relative=action in PLACE)
            if (
                place is None
                and root is not None
                and root.i != verb.i
                and (root.i not in verb_ids or self._verb_action(root) is None)
            ):  # a misparse hung the phrases on another head
                place = self._destination_mention(root, relative=action in PLACE)
            if place is None and action in PLACE and self._plain_put(verb):
                place = self._place_after(verb)  # "put washed mug inside/amod coffee maker"
            if place is None and action == "put" and _says_back(verb):
                place = self._source_mention(doc)  # "take it from the cabinet, put it back"
            receptacle = place.type if place is not None else None
            if place is not None:
                mentions.setdefault(place.index, place)
            tidy = self.verb_phrase_candidates(verb)[0] in TIDY_PHRASES
            if action in PROCESS and receptacle is not None:
                obj = objects[0][0] if objects else None
                if obj is not None and not self._processes_in(action, obj, receptacle):
                    entries.append(_Action(verb.i, action, None, tidy))
                    entries.append(_Action(verb.i + 0.25, "put", receptacle))
                    continue
            if action == "put" and receptacle is not None:
                # "put it in the fridge, back in the microwave": each place in turn
                places = self._sibling_places(verb)
                last = places[-1][1] if places else ""
                for key, (earlier, word) in enumerate(places[:-1]):
                    # "bring the apples in the sink to the counter": where they are
                    if earlier != receptacle and (word == "to" or last != "to"):
                        entries.append(_Action(verb.i - 0.2 + key * 0.01, "put", earlier))
            entries.append(_Action(_clause_key(verb), action, receptacle, tidy))
        for noun in (t for t in object_tokens if listed is None or t.i != listed[0]):
            mods = [t for t in noun.subtree if t.i < noun.i and t.dep_ == "amod"]
            named = set(mentions[noun.i].phrase.split()) if noun.i in mentions else set()
            mods += [  # "a rinse/compound off bar of soap": a process said of the object
                t
                for t in noun.lefts
                if t.dep_ in ("compound", "nmod")
                and t.lower_ not in named
                and self.lexicon.verb_action(t.lemma_.lower()) in PROCESS
            ]
            mods += [t for t in noun.rights if t.dep_ in ("amod", "acomp", "advmod", "acl")]
            for mod in mods:
                if mod.i in verb_ids:
                    continue
                state = self.lexicon.state_action(mod.lower_)
                if state is None and mod.dep_ in ("compound", "nmod"):
                    state = self.lexicon.verb_action(mod.lemma_.lower())
                if state not in PROCESS:
                    continue
                governor = _governing_verb(noun, verb_ids)
                if governor is None and mod.i < noun.i:  # "Put/amod cooked piece of apple"
                    earlier = [v for v in verbs if v.i < mod.i]
                    governor = earlier[-1] if earlier else None
                before = mod.i < noun.i or mod.dep_ == "acl"  # "a bowl filled/acl with water"
                key = governor.i - 0.5 if before and governor is not None else mod.i
                entries.append(_Action(key, state, None))
            if _holds_water(noun):  # "a bowl of water": filled at the sink, cleaned
                governor = _governing_verb(noun, verb_ids)
                key = governor.i - 0.5 if governor is not None else noun.i
                entries.append(_Action(key, "clean", None))
        # "it/them" refer back to the objects: a state said of a pronoun is the objects'
        refs = object_ids | ({t.i for t in doc if t.lower_ in PRONOUNS} if objects else set())
        for tok in doc:  # "I want the egg heated/ADJ", "the bread should be warm"
            if tok.i in verb_ids or tok.i in demoted_ids or tok.dep_ == "amod":
                continue
            state = self.lexicon.state_action(tok.lower_)
            if state is None and tok.lower_ in self.lexicon.gerunds:  # "it needs washing"
                state = self.lexicon.gerunds[tok.lower_] if _needed(tok) else None
                done = _finished(tok)
                if done is not None and objects:  # "put it back when done heating"
                    entries.append(_Action(done.i - 0.4, self.lexicon.gerunds[tok.lower_], None))
                    continue
            if state and (any(c.i in object_ids for c in tok.children) or _predicated(tok, refs)):
                entries.append(_Action(tok.i, state, None))
        for state_verb in demoted:
            action = self.lexicon.state_action(state_verb.lower_)
            before = [v.i for v in verbs if v.i < state_verb.i]
            key = max(before) - 0.5 if before else state_verb.i - 1.5
            entries.append(_Action(key, action, None))
        entries.sort(key=lambda e: e.key)
        if TIDY_OBJECTS[0] <= len(objects) <= TIDY_OBJECTS[1]:  # "clean up" a list: tidy up
            for entry in entries:
                entry.action = "put" if entry.tidy else entry.action
        if objects:
            self._appliance_puts(entries, objects[0][0])
            entries = self._put_in_then_process(entries, objects[0][0])
        merged = _merge(entries)
        if objects and self._second_process(merged, objects[0][0]):
            merged = _merge(merged)
        receptacles = tuple(dict.fromkeys(e.receptacle for e in merged if e.receptacle))
        object_list = tuple(o for o, n in objects for _ in range(n))
        return ParsedInstruction(
            tuple(e.action for e in merged),
            object_list,
            receptacles,
            tuple(e.receptacle for e in merged),
            tuple(mentions[i] for i in sorted(mentions)),
        )

    # verbs ----------------------------------------------------------------------------------
    def _is_verb(self, tok) -> bool:
        if tok.dep_ in ("amod", "compound"):
            return False
        if tok.pos_ == "VERB":
            return True
        if self._bare_process_verb(tok):
            return True
        if tok.pos_ in ("ADJ", "NOUN", "PROPN", "ADV", "ADP") and tok.dep_ in VERBAL_DEPS:
            has_args = any(c.dep_ in ("dobj", "prt") for c in tok.children)
            return has_args and tok.lemma_.lower() in self.lexicon.verb_heads
        return False

    def _bare_process_verb(self, tok) -> bool:
        """A heat/cool/clean verb in a list of steps, tagged as a noun ("pick up the mug,
        chill/NOUN, put it in the coffee maker"): after a comma or "and", no determiner."""
        if tok.pos_ not in ("NOUN", "PROPN") or tok.i == 0:
            return False
        action = self.lexicon.verb_action(tok.lower_)
        put = action == "put" and tok.lower_ in BARE_PUT_VERBS
        if action not in PROCESS and not put:
            return False
        after_joiner = tok.doc[tok.i - 1].lower_ in (",", "and", "then", ";")
        bare = not any(c.dep_ in ("det", "amod", "compound", "poss") for c in tok.children)
        deps = ("conj", "prep", "appos", "dep", "npadvmod")
        if put:  # "pick up the cards and place/NOUN on the couch", ", place/ROOT onto desk"
            deps = (*deps, "ROOT")
        return after_joiner and bare and tok.dep_ in deps

    def verb_phrase_candidates(self, tok) -> list[str]:
        """Phrases to look up for a verb token, longest first ("throw away", "throw")."""
        lemma = tok.lemma_.lower()
        if tok.lower_ in self.lexicon.verb_heads:
            lemma = lemma if lemma in self.lexicon.verb_heads else tok.lower_
        particles = [
            c.lower_
            for c in tok.children
            if c.dep_ == "prt"
            or (c.dep_ in ("advmod", "prep") and c.lower_ in PARTICLE_ADVERBS)
            or (c.dep_ in ("acomp", "oprd", "dobj") and c.lower_ == "rid")  # "get rid of"
        ]
        particles += [c.lower_ for c in tok.children if c.dep_ == "prep" and c.lower_ == "of"]
        return [f"{lemma} {p}" for p in particles] + [lemma]

    def _verb_action(self, tok) -> str | None:
        candidates = self.verb_phrase_candidates(tok)
        lemma = candidates[-1]
        for phrase in candidates:
            action = self.lexicon.verb_action(phrase)
            if action is not None:
                return action
        if lemma in CARRIERS:
            if lemma not in CARRY_VERBS and not any(c.dep_ == "dobj" for c in tok.children):
                return None  # "stand at the counter" puts nothing; "stand the bat up" does
            away = len(candidates) > 1 and any(p.endswith(" away") for p in candidates)
            if away or self._destination(tok, relative=True) is not None:
                return "put"
        return None

    def _destination(self, verb, relative: bool = False) -> str | None:
        """The last receptacle named by a destination phrase under ``verb``."""
        place = self._destination_mention(verb, relative)
        return place.type if place is not None else None

    def _destination_mention(self, verb, relative: bool = False) -> Mention | None:
        """The mention of :meth:`_destination`'s receptacle. With ``relative`` (a put), a
        thing put next to a fixture and nowhere else goes on the surface around it
        (:data:`~.parser_words.RELATIVE_SURFACES`: "put the knife by the sink" -> CounterTop).
        """
        found: list = []  # (noun, preposition)
        under: set[int] = set()  # nouns after "under" ("under the sink": the cabinet there)
        beside: list = []  # nouns of relative phrases ("next to the sink")
        holders = [verb]
        if verb.dep_ in ("amod", "nmod", "compound") and verb.head.pos_ in ("NOUN", "PROPN"):
            holders.append(verb.head)  # "Put/amod cabbage in the refrigerator"
        objects = [c for c in verb.children if c.dep_ == "dobj"]
        holders += [  # "place a bowl filled/acl with water on the counter"
            c for o in objects for c in o.children if c.i in self._demoted and c.dep_ == "acl"
        ]
        holders += [  # "put a knife and microwaved/conj apple slice in the sink"
            c
            for c in verb.children
            if (c.i in self._demoted and c.dep_ == "conj")
            or (  # "place two cut/advcl up apples on the counter"
                c.dep_ in ("advcl", "acl")
                and c.tag_ in ("VBD", "VBN")
                and c.lemma_.lower() in CUTTING_WORDS
            )
        ]
        stack: list[tuple] = []  # (preposition, said relative to something)
        for holder in holders:
            for c in holder.children:
                if c.dep_ in ("prep", "dative", "agent") or (
                    c.dep_ in ("prt", "advmod") and _is_dest(c)
                ):  # "agent": "set it down by/agent the sink"
                    stack.append((c, False))
                elif c.dep_ in ("advmod", "amod", "prt") and c.lower_ in RELATIVE_WORDS:
                    stack.extend((p, True) for p in c.children if p.dep_ == "prep")
                elif c.dep_ in ("oprd", "acomp") and c.pos_ == "ADJ":  # "put a mug full of"
                    stack.extend((p, False) for p in c.children if p.dep_ == "prep")
                elif _misread_to_place(c):  # "move the book to desk/VERB"
                    found.append((c, "to"))
        for adverb in (
            c for c in verb.children if c.dep_ in ("advmod", "prt") and c.lower_ in PARTICLE_ADVERBS
        ):
            stack.extend((c, False) for c in adverb.children if c.dep_ == "prep")  # "back in"
        for obj in (c for c in verb.children if c.dep_ == "dobj"):
            stack.extend((c, False) for c in obj.children if c.dep_ == "prep")
            # "place a cup inside/advmod of the microwave"
            stack.extend((c, False) for c in obj.children if c.dep_ == "advmod" and _is_dest(c))
            before = _word_before(obj)
            if (
                before is not None
                and before.lower_ in DESTINATION_PREPS
                and not _place_follows(obj)
            ):
                found.append((obj, before.lower_))  # "put on/RP the night stand/dobj"
        seen = set()
        while stack:
            prep, rel = stack.pop()
            if prep.i in seen:
                continue
            seen.add(prep.i)
            word = prep.lower_
            below = word in UNDER_PREPS
            inside_of = word == "of" and prep.i > 0 and prep.doc[prep.i - 1].lower_ == "inside"
            destination = not rel and (word in DESTINATION_PREPS or below or inside_of)
            relation = rel or word in RELATIVE_WORDS or word == "between"
            pobjs = [c for c in prep.children if c.dep_ == "pobj"]
            if destination and not pobjs:  # "inside of the cupboard"
                for of in (c for c in prep.children if c.dep_ == "prep" and c.lower_ == "of"):
                    pobjs.extend(c for c in of.children if c.dep_ == "pobj")
            if destination and not pobjs:  # "secure watch in safe/amod"
                pobjs = [c for c in prep.children if c.dep_ in ("amod", "compound", "npadvmod")]
            # "in to the bin", "from the counter to the sink"
            stack.extend((c, False) for c in prep.children if c.dep_ == "prep")
            for pobj in (_selected(p) for p in pobjs):
                for noun in (pobj, *(c for c in pobj.children if c.dep_ == "conj")):
                    near = _beside(prep, noun)
                    named = destination and not near
                    if named:
                        found.append((noun, word))
                        if below:
                            under.add(noun.i)
                    elif relation:
                        beside.append(noun)
                    for child in (c for c in noun.children if c.dep_ == "prep"):
                        if near and child.lower_ == "of":  # "to the left of the sink"
                            stack.append((child, True))
                        # "in the drawer under the sink", "in the bottom drawer of the desk":
                        # a phrase that locates a destination names no other one
                        elif not (named and child.lower_ in LOCATORS):
                            stack.append((child, False))
        if any(w not in WEAK_DESTINATIONS for _n, w in found):
            found = [(n, w) for n, w in found if w not in WEAK_DESTINATIONS]
        places = []
        for noun, _word in sorted(found, key=lambda f: f[0].i):
            place = self._place_mention(noun)
            if place is not None and noun.i in under:
                if place.type not in UNDER_PLACES:
                    continue  # "under the table" names no receptacle
                place = replace(place, type=UNDER_PLACES[place.type])
            if place is None:
                continue
            if any((place.phrase, earlier.type) in NOT_NAMES_OF for earlier in places):
                continue  # "into the fridge on the bottom shelf": a part of the fridge
            places.append(place)
        if places:
            return places[-1]
        if relative:
            for noun in sorted(beside, key=lambda t: t.i, reverse=True):
                place = self._place_mention(noun)
                surface = RELATIVE_SURFACES.get(place.type) if place is not None else None
                if surface is not None and (self._scene is None or surface in self._scene):
                    return replace(place, type=surface)
        return None

    def _plain_put(self, verb) -> bool:
        """A put or throw verb that names its action without a destination (not a carrying
        verb such as "take", whose place may be where the thing is)."""
        lemma = self.verb_phrase_candidates(verb)[-1]
        return lemma not in CARRIERS and self.lexicon.verb_action(lemma) in PLACE

    def _place_after(self, verb) -> Mention | None:
        """The receptacle named right after the last destination preposition of the verb's
        sentence that follows it, read from the words when the parse hangs it elsewhere."""
        sent = verb.sent
        for tok in reversed(list(verb.doc[verb.i + 1 : sent.end])):
            if tok.lower_ not in DESTINATION_PREPS or tok.lower_ in WEAK_DESTINATIONS:
                continue
            if tok.head.lower_ in NON_PLACE_HEADS | RELATIVE_WORDS:  # "next to the sink"
                continue
            j = tok.i + 1
            while j < sent.end and verb.doc[j].dep_ in ("det", "amod", "poss", "nummod"):
                j += 1
            while j + 1 < sent.end and verb.doc[j + 1].pos_ in ("NOUN", "PROPN"):
                j += 1
            if j >= sent.end or verb.doc[j].pos_ not in ("NOUN", "PROPN"):
                continue
            if _beside(tok, verb.doc[j]):  # "to the left of the stove"
                continue
            place = self._resolve_mention(verb.doc[j], "receptacle")
            if place is not None:
                return place
        return None

    def _sibling_places(self, verb) -> list[tuple[str, str]]:
        """(receptacle, preposition) of the destination phrases hung on ``verb`` itself (or
        on its "back"), in text order: "take a glass to the fridge, to the sink"."""
        preps = [c for c in verb.children if c.dep_ == "prep"]
        for adverb in (c for c in verb.children if c.lower_ in PARTICLE_ADVERBS):
            preps += [c for c in adverb.children if c.dep_ == "prep"]
        places = []
        doc = verb.doc
        previous = None  # the end of the last phrase read
        for prep in sorted(preps, key=lambda t: t.i):
            if prep.lower_ not in DESTINATION_PREPS or prep.lower_ in WEAK_DESTINATIONS:
                continue
            # a sequence says each place after a comma, "then" or "back" ("in the fridge
            # on the top shelf" is one place)
            between = {t.lower_ for t in doc[previous : prep.i]} if previous is not None else set()
            if previous is not None and not between & {",", ";", "then", "back", "and"}:
                places = places[:-1]
            for pobj in (c for c in prep.children if c.dep_ == "pobj"):
                place = self._place_mention(_selected(pobj))
                if place is not None:
                    places.append((place.type, prep.lower_))
            pobjs = [c for c in prep.children if c.dep_ == "pobj"]
            previous = (pobjs[-1] if pobjs else prep).right_edge.i + 1
        return places

    def _place_mention(self, noun) -> Mention | None:
        """The receptacle a destination noun names; a verb-tagged one may complete a name
        with its object ("to end/VERB table/dobj"), a part word may be followed by the
        noun it is part of ("on the right side/pobj counter/dobj")."""
        if noun.pos_ in ("VERB", "AUX"):
            for obj in (c for c in noun.children if c.dep_ == "dobj"):
                phrase = f"{noun.lower_} {obj.lemma_.lower()}"
                found = self.lexicon.resolve_in_scene(phrase, "receptacle", self._scene)
                if found is not None:
                    return Mention(phrase, "receptacle", found, obj.i, _determiner(noun))
        place = self._resolve_mention(noun, "receptacle")
        doc = noun.doc
        lemma = noun.lemma_.lower()
        if place is None and (
            noun.lower_ in OTHER_WORDS or any(c.lower_ in OTHER_WORDS for c in noun.children)
        ):  # "from one desk to the other/another (one)": the source's type
            return self._source_mention(doc)
        tail = doc[noun.i + 1] if noun.i + 1 < len(doc) else None
        if place is None and tail is not None and tail.is_alpha and tail.head.i != noun.i:
            for form in (f"{noun.lower_} {tail.lower_}", f"{noun.lower_} {tail.lemma_.lower()}"):
                for phrase in (form, _singular(form)):  # "the bathroom/pobj sinks/VERB"
                    found = self.lexicon.resolve_in_scene(phrase, "receptacle", self._scene)
                    if found is not None:
                        return Mention(phrase, "receptacle", found, tail.i, _determiner(noun))
        if (
            (place is None or (place.phrase == lemma and lemma in PART_HEADS))
            and noun.i + 1 < len(doc)
            and doc[noun.i + 1].pos_ in ("NOUN", "PROPN")
            and doc[noun.i + 1].head.i != noun.i
        ):  # "in the bathroom/pobj sink/compound cabinet/npadvmod": the run's last noun
            tail = doc[noun.i + 1]
            while tail.dep_ == "compound" and tail.head.i == tail.i + 1:
                tail = tail.head
            return self._resolve_mention(tail, "receptacle") or place
        return place

    def _source_mention(self, doc) -> Mention | None:
        """The last receptacle named after "from" in ``doc``: where "put it back" puts."""
        for tok in reversed(doc):
            if tok.dep_ == "pobj" and tok.head.lower_ == "from":
                place = self._resolve_mention(tok, "receptacle")
                if place is not None:
                    return place
        return None

    def _ranked(self, action: str, obj: str, source: str | tuple[str, ...]) -> list[str]:
        key = (action, obj, source)
        if key not in self._ranked_cache:
            ranked = self.kb.ranked_receptacles(action, obj, source=source)
            self._ranked_cache[key] = [r.receptacle for r in ranked]
        return self._ranked_cache[key]

    def _appliance_puts(self, entries: list[_Action], obj: str) -> None:
        """A put into an appliance followed by another put is the appliance's process:
        "put it in the fridge, then in the sink" -> cool, put (in place)."""
        for pos, entry in enumerate(entries):
            later = any(e.action in PLACE and e.receptacle for e in entries[pos + 1 :])
            if entry.action != "put" or entry.receptacle is None or not later:
                continue
            for action in PROCESS:
                ranked = self._ranked(action, obj, "alfred")
                if ranked and ranked[0] == entry.receptacle:
                    entry.action = action
                    break

    def _put_in_then_process(self, entries: list[_Action], obj: str) -> list[_Action]:
        """A put into a process's appliance followed by the process is the process there:
        "put it in the microwave and heat it" -> heat (in the microwave)."""
        out: list[_Action] = []
        for entry in entries:
            last = out[-1] if out else None
            if (
                last is not None
                and last.action == "put"
                and last.receptacle is not None
                and entry.action in PROCESS
                and entry.receptacle is None
                and self._ranked(entry.action, obj, "alfred")[:1] == [last.receptacle]
            ):
                out[-1] = replace(entry, key=last.key)
                continue
            out.append(entry)
        return out

    def _second_process(self, merged: list[_Action], obj: str) -> bool:
        """A task has one process: a second, different one ("heat it, then chill it") is a
        put into the KB's top appliance for it. Whether anything changed."""
        seen = changed = False
        for entry in merged:
            if entry.action not in PROCESS:
                continue
            if seen:
                ranked = self._ranked(entry.action, obj, "alfred")
                if ranked:
                    entry.receptacle = entry.receptacle or ranked[0]
                    entry.action = "put"
                    changed = True
            seen = True
        return changed

    def _processes_in(self, action: str, obj: str, receptacle: str) -> bool:
        ranked = self._ranked(action, obj, ("alfred", "prior"))
        if not ranked:  # an object the KB has no row for: any receptacle of the action
            ranked = [
                r for o in self.kb.objects_for(action) for r in self._ranked(action, o, "alfred")
            ]
        return receptacle in ranked

    # nouns ----------------------------------------------------------------------------------
    def _role(self, head) -> str | None:
        """``object``, ``receptacle`` or None (a noun in a non-destination phrase)."""
        tok = head
        while tok.dep_ == "conj" and tok.head.i != tok.i:
            tok = tok.head
        before = _word_before(head)
        if (
            before is not None
            and before.lower_ in DESTINATION_PREPS
            and before.dep_ != "pobj"
            and not _place_follows(head)
        ):
            return "receptacle"  # "put on the night stand" misparsed with "stand" as object
        if tok.dep_ == "compound":  # "I want the tomato/compound washed/VERB"
            return "object"
        if tok.dep_ == "pobj":
            prep = tok.head
            owner = prep.head
            if prep.lower_ == "of" and owner.lemma_.lower() in PIECE_WORDS | OF_PARTS:
                return self._role(owner)
            if prep.lower_ == "of" and (
                owner.lower_ == "rid" or self.lexicon.verb_action(f"{owner.lemma_.lower()} of")
            ):  # "get rid of the apple", "dispose of the egg"
                return "object"
            if prep.lower_ in PARTICLE_ADVERBS and owner.pos_ == "VERB":  # "cool down the cup"
                return "object"
            return "receptacle" if prep.lower_ in DESTINATION_PREPS else None
        if tok.dep_ in OBJECT_DEPS:
            return "object"
        return None

    @staticmethod
    def _of_object(tok):
        for prep in tok.children:
            if prep.dep_ == "prep" and prep.lower_ == "of":
                for pobj in prep.children:
                    if pobj.dep_ == "pobj":
                        return pobj
        return None

    def _of_complement(self, tok):
        """The "of" complement of a portion or place word ("slice of bread", "top of")."""
        if tok.lemma_.lower() not in PIECE_WORDS | OF_PARTS:
            return None
        return self._of_object(tok)

    def _resolve(self, tok, role: str) -> str | None:
        """The type a noun-phrase head names in ``role`` (following "a slice of ...")."""
        found = self._resolve_mention(tok, role)
        return found.type if found is not None else None

    def _resolve_mention(self, tok, role: str) -> Mention | None:
        """:meth:`_resolve` with the phrase that named the type."""
        known = self.lexicon.known_phrases
        of_object = self._of_object(tok)
        if of_object is not None:  # "a box of tissues" -> "tissue box"
            head = tok.lemma_.lower()
            for form in noun_forms(of_object, self.lexicon.max_phrase_words, known):
                phrase = f"{form} {head}"
                found = self.lexicon.resolve_in_scene(phrase, role, self._scene)
                if found is not None:
                    return Mention(phrase, role, found, tok.i, _determiner(tok))
        inner = self._of_complement(tok)
        if inner is not None:
            mention = self._resolve_mention(inner, role)
            if mention is not None:
                return mention
        elif tok.lemma_.lower() in PIECE_WORDS and not any(
            c.dep_ in MODIFIER_DEPS for c in tok.lefts
        ):  # "cool a slice": a portion of something already mentioned
            return None
        forms = noun_forms(tok, self.lexicon.max_phrase_words, known)
        following = _misread_tail(tok, known)
        if following is not None:  # "the frying/NOUN pan/VERB away"
            forms = [f"{tok.lower_} {following}", *forms]
        if role == "receptacle":
            forms = _part_forms(tok, forms)
        for form in forms + [_singular(f) for f in forms if f.endswith("s")]:
            if role == "receptacle" and form in NOT_PLACES:
                continue  # "the can on the floor": rooms and floors hold nothing
            found = self.lexicon.resolve_in_scene(form, role, self._scene)
            if found is not None:
                return Mention(form, role, found, tok.i, _determiner(tok))
        return None

    @staticmethod
    def _multiplicity(tok) -> int:
        if any(c.dep_ == "conj" for c in tok.children):
            return 1  # "both the mug and the plate"
        for child in tok.children:
            if child.dep_ in ("nummod", "det", "predet", "quantmod") and (
                child.lower_ in NUMBER_WORDS
            ):
                return NUMBER_WORDS[child.lower_]
        return 1


def _place_follows(obj) -> bool:
    """Whether a destination phrase follows a direct object on its verb: then a particle
    before the object is no preposition ("put in the apple in the bin")."""
    verb = obj.head
    return obj.dep_ == "dobj" and any(
        c.dep_ == "prep" and c.lower_ in DESTINATION_PREPS and c.i > obj.i for c in verb.children
    )


def _misread_to_place(tok) -> bool:
    """A place after "to" parsed as a clause: "move the book to/PART desk/VERB"."""
    if tok.dep_ not in ("advcl", "xcomp", "ccomp", "dep", "conj") or tok.pos_ == "AUX":
        return False
    if not any(c.dep_ == "aux" and c.tag_ == "TO" and c.i == tok.i - 1 for c in tok.children):
        return False
    return not any(c.dep_ in ("prep", "prt", "advmod") for c in tok.children)


def _holds_water(noun) -> bool:
    """ "a bowl of water", "a pot full of water", "a mug with water in it"."""
    doc = noun.doc
    after = doc[noun.i + 1] if noun.i + 1 < len(doc) else None
    holders = [noun, *(c for c in noun.children if c.dep_ == "amod" and c.lower_ == "full")]
    if after is not None and after.lower_ == "full":  # "a mug full/oprd of water"
        holders.append(after)
    return any(
        prep.dep_ == "prep"
        and prep.lower_ in ("of", "with")
        and any(c.dep_ == "pobj" and c.lemma_.lower() in WATER_WORDS for c in prep.children)
        for holder in holders
        for prep in holder.children
    )


def _selected(pobj):
    """ "one of the drawers" -> "drawers": the place a selector word picks from."""
    if pobj.lower_ not in SELECTORS:
        return pobj
    for prep in (c for c in pobj.children if c.dep_ == "prep" and c.lower_ in ("of", "from")):
        for inner in (c for c in prep.children if c.dep_ == "pobj"):
            return inner
    return pobj


def _says_back(verb) -> bool:
    """ "put it back": a particle or adverb "back" on the verb (or on its adverb: "put it
    back/advmod afterwards/advmod")."""
    adverbs = [c for c in verb.children if c.dep_ in ("prt", "advmod")]
    adverbs += [g for c in adverbs for g in c.children if g.dep_ in ("prt", "advmod")]
    return any(c.lower_ == "back" for c in adverbs)


def _predicated(tok, refs: set[int]) -> bool:
    """Whether a state word is said of a referent: the complement of a clause whose
    subject or object is one ("the bread should be warm/acomp", "keep the bottle cold/oprd",
    "make sure the apple is cold", "get the potato nice and hot/conj")."""
    node = tok
    while node.dep_ == "conj" and node.head.i != node.i:
        node = node.head
    if node.dep_ not in PREDICATE_DEPS:
        return False
    head = node.head
    present = head.lemma_.lower() == "be" and head.tag_ in ("VBZ", "VBP")
    if present and not any(c.dep_ in ("aux", "auxpass") for c in head.children):
        asked = any(a.lemma_.lower() in REQUEST_GOVERNORS for a in head.ancestors) or any(
            c.dep_ == "mark" and c.lower_ in ("once", "until", "till") for c in head.children
        )
        if not asked:  # "the egg is cold", "I noticed the mug is cold": how it is now
            return False
    holders = [node, head]
    if head.dep_ in ("xcomp", "ccomp") and head.head.i != head.i:  # "it needs to be cold"
        holders.append(head.head)
    said_of = ("nsubj", "nsubjpass", "dobj")
    return any(c.i in refs and c.dep_ in said_of for h in holders for c in h.children)


def _clause_key(verb) -> float:
    """Where a verb's action falls in the order of execution: its position, but a verb of
    an "after"/"once" clause comes before the verb it hangs on and one of a "before" clause
    after it ("dispose of it after rinsing it", "before putting it away, heat it")."""
    node = verb
    while node.dep_ == "conj" and node.head.i != node.i:
        node = node.head
    marker = node.head if node.dep_ == "pcomp" else None
    if marker is None:
        marker = next((c for c in node.children if c.dep_ == "mark"), None)
        main = node.head if marker is not None and node.dep_ == "advcl" else None
    else:
        main = marker.head
    if marker is None or main is None or main.i == node.i:
        return float(verb.i)
    shift = (verb.i - node.i) * 0.01
    if marker.lower_ in ("after", "once"):
        return main.i - 0.4 + shift
    if marker.lower_ == "before" and verb.i < main.i:
        return main.i + 0.4 + shift
    return float(verb.i)


def _finished(tok):
    """The verb a finished process is said under ("put it back when done heating/NOUN"):
    a gerund that is the object of "done"/"finished"; that clause's head, else None."""
    head = tok.head
    if tok.dep_ not in ("dobj", "xcomp", "pcomp") or head.lemma_.lower() not in ("do", "finish"):
        return None
    main = head.head if head.dep_ in ("advcl", "conj") and head.head.i != head.i else None
    return main


def _needed(tok) -> bool:
    """A gerund that is what something needs or wants ("it needs washing")."""
    return tok.dep_ in ("dobj", "xcomp") and tok.head.lemma_.lower() in ("need", "want", "require")


def _scene(types: Iterable[str] | None) -> frozenset[str] | None:
    """The scene's types with both parts of each fixture (a Sink brings its SinkBasin)."""
    if types is None:
        return None
    return frozenset(fixture_types(types))


def _sentences(doc) -> list:
    """The sentences of a parsed doc (the doc itself when it has no parse)."""
    return list(doc.sents) if doc.has_annotation("DEP") else [doc[:]]


def _merge(entries: list[_Action]) -> list[_Action]:
    """Merge consecutive repeats of an action; the last destination named wins."""
    merged: list[_Action] = []
    for entry in entries:
        if merged and merged[-1].action == entry.action:
            if entry.receptacle is not None:
                merged[-1].receptacle = entry.receptacle
            continue
        merged.append(entry)
    return merged


def noun_forms(tok, max_words: int = 4, known: Container[str] = ()) -> list[str]:
    """Phrases to look up for a noun head, longest first: with its compound and adjective
    modifiers, joined with and without spaces ("counter top" -> "countertop"), then alone.
    A noun right before the head joins it when the two make a ``known`` phrase, however
    they are parsed ("the hand/nsubj towel/conj")."""
    mods: list[str] = []
    expected = tok.i - 1
    doc = tok.doc
    while expected >= 0:
        left = doc[expected]
        if not left.is_alpha or not (
            (left.dep_ in MODIFIER_DEPS and left.head.i == tok.i)
            or _split_noun(left, tok)
            or (not mods and _known_pair(left, tok, known))
        ):
            break
        mods.insert(0, left.lower_)
        expected -= 1
    # a misparsed head: "the kitchen/NOUN counter/ADJ" hangs "counter" on "kitchen"
    trailing: list = []
    expected = tok.i + 1
    for right in tok.rights:
        if right.i != expected or right.dep_ not in MODIFIER_DEPS or not right.is_alpha:
            break
        trailing.append(right)
        expected += 1
    forms: list[str] = []
    if trailing:
        last = trailing[-1]
        words = [*mods, tok.lower_, *(t.lower_ for t in trailing[:-1])]
        for start in range(max(0, len(words) - max_words + 1), len(words)):
            for head in dict.fromkeys((last.lemma_.lower(), last.lower_)):
                forms.append(" ".join([*words[start:], head]))
                forms.append("".join([*words[start:], head]))
    head_forms = list(dict.fromkeys((tok.lemma_.lower(), tok.lower_)))
    for start in range(max(0, len(mods) - max_words + 1), len(mods)):
        for head in head_forms:
            words = [*mods[start:], head]
            forms.append(" ".join(words))
            forms.append("".join(words))
    forms.extend(head_forms)
    return list(dict.fromkeys(forms))


def _part_forms(tok, forms: list[str]) -> list[str]:
    """Forms of a receptacle phrase whose head names a part ("the desk top", "the toilet
    tank", "the coffee maker mug location"): the whole phrase, then runs of its modifiers
    as the name (longest first), then the part word alone."""
    head = tok.lemma_.lower()
    if head not in PART_HEADS:
        return forms
    mods = [t for t in tok.subtree if t.i < tok.i and t.dep_ in ("compound", "nmod") and t.is_alpha]
    mods = [t for t in mods if t.pos_ in ("NOUN", "PROPN")] or mods
    bare = {head, tok.lower_}
    whole = [f for f in forms if f not in bare]
    inner = []
    for size in range(len(mods), 0, -1):
        for start in range(len(mods) - size + 1):
            run = mods[start : start + size]
            inner.append(" ".join([*(t.lower_ for t in run[:-1]), run[-1].lemma_.lower()]))
            inner.append(" ".join(t.lower_ for t in run))
    return list(dict.fromkeys([*whole, *inner, *(f for f in forms if f in bare)]))


def _split_noun(left, tok) -> bool:
    """Two adjacent nouns given the same head and role ("put the tissue/dobj box/dobj")."""
    return (
        left.i == tok.i - 1
        and left.pos_ in ("NOUN", "PROPN")
        and tok.pos_ in ("NOUN", "PROPN")
        and tok.is_alpha
        and left.dep_ == tok.dep_
        and left.head.i == tok.head.i
    )


def _known_pair(left, tok, known: Container[str]) -> bool:
    """Two adjacent nouns that make a known name ("tissue box", "hand towel")."""
    return (
        left.i == tok.i - 1
        and left.pos_ in ("NOUN", "PROPN", "ADJ")
        and tok.pos_ in ("NOUN", "PROPN")
        and any(f"{left.lower_} {h}" in known for h in (tok.lemma_.lower(), tok.lower_))
    )


def _misread_tail(tok, known: Container[str]) -> str | None:
    """The word after a noun that completes a known name though tagged otherwise
    ("pan" in "the frying/NOUN pan/VERB away"), or None."""
    doc = tok.doc
    if tok.i + 1 >= len(doc) or tok.pos_ not in ("NOUN", "PROPN"):
        return None
    nxt = doc[tok.i + 1]
    if nxt.pos_ in ("NOUN", "PROPN") or not nxt.is_alpha:
        return None
    return next((w for w in (nxt.lower_, nxt.lemma_.lower()) if f"{tok.lower_} {w}" in known), None)


def _is_noun_head(tok, known: Container[str] = ()) -> bool:
    """Whether a token heads a noun phrase (so it may name an object)."""
    doc = tok.doc
    if tok.i + 1 < len(doc) and (
        _split_noun(tok, doc[tok.i + 1]) or _known_pair(tok, doc[tok.i + 1], known)
    ):
        return False
    if tok.dep_ == "amod":
        return False
    if tok.dep_ == "compound":
        return tok.pos_ in ("NOUN", "PROPN") and tok.head.pos_ not in ("NOUN", "PROPN")
    if tok.pos_ in ("NOUN", "PROPN"):
        return True
    return tok.pos_ == "ADJ" and tok.dep_ in ("dobj", "acomp", "conj", "appos")


def _word_before(head):
    """The token before a noun phrase's determiner and modifiers ("on" in "on the red mug")."""
    i = min([head.i, *(t.i for t in head.lefts)])
    while i > 0 and head.doc[i - 1].dep_ in ("det", "amod", "compound", "nummod", "poss"):
        i -= 1
    return head.doc[i - 1] if i > 0 else None


def _determiner(tok) -> str:
    """The determiner before a noun-phrase head and its modifiers, lower case ("" if none)."""
    i = tok.i - 1
    while i >= 0 and tok.i - i <= 4:
        left = tok.doc[i]
        if left.pos_ == "DET" or left.dep_ in ("det", "poss"):
            return left.lower_
        modifier = left.pos_ in ("NOUN", "PROPN", "ADJ", "NUM") or left.dep_ in MODIFIER_DEPS
        if not modifier or not left.is_alpha:
            return ""
        i -= 1
    return ""


def _singular(form: str) -> str:
    """A crude singular for plurals the lemmatizer missed ("cds" -> "cd")."""
    return form[:-2] if form.endswith(("xes", "ches", "shes")) else form[:-1]


RELATIVE_PLACES = frozenset(
    [(prep, side) for prep in ("to", "at") for side in ("left", "right", "front")]
    + [("in", "front")]
)


def _beside(prep, noun) -> bool:
    """ "to the left of the stove", "in front of the toaster" locate; they name no destination."""
    return (prep.lower_, noun.lemma_.lower()) in RELATIVE_PLACES


def _is_dest(tok) -> bool:
    return tok.lower_ in DESTINATION_PREPS


def _governing_verb(tok, verb_ids: set[int]):
    node = tok
    while node.head.i != node.i:
        node = node.head
        if node.i in verb_ids:
            return node
    return None


def parse_instructions(
    texts: Sequence[str], kb: KnowledgeBase | None = None
) -> list[ParsedInstruction]:
    """Parse ``texts`` with a parser over ``kb`` (the bundled KB by default)."""
    return InstructionParser(kb).parse_many(texts)
