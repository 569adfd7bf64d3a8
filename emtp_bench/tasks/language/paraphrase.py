"""Paraphrases of a task's instruction: synonyms, syntax and sentence patterns.

For one :class:`~emtp_bench.tasks.spec.TaskSpec` a candidate is drawn (all draws from
``make_rng(seed, "paraphrase", ...)``):

1. a template of the task's type and action (:mod:`.templates`);
2. the slot words: the action's verb phrase and the nouns of the object types and of the
   put receptacle, sampled from the mined lexicon weighted by how often people used them
   (:meth:`LanguageLexicon.verbs` / :meth:`LanguageLexicon.nouns`), plus WordNet synonyms
   the parser understands when NLTK's WordNet data is installed. A verb must fit every
   object (:func:`~.vocab.verb_fits`: no "cook the cup"); given the task's scene types, a
   noun must name no other type present (:class:`~.naming.NameTable`: "the towel" becomes
   "the hand towel" where a Towel lies too);
3. a sentence pattern: ``imperative`` ("Heat the bread."), ``polite`` ("Could you heat
   the bread?"), ``need`` ("I need the bread heated."), ``question`` ("Can the bread be
   heated?"), ``state`` ("The bread should be warm."), ``situation`` ("The bread is cold.
   Heat it.") and, for Type III, ``first_then`` ("First heat the bread, then put it on the
   counter.") and ``modifier`` ("Put the heated bread on the counter."); for Type IV,
   ``statement`` ("The book, the mug and the pen need putting away."). Some sentences take
   an adverb ("nice and warm", "wash the mug well") or an opening word ("Okay, ...").

The filled template is parsed with spaCy and the pattern is applied to the parse: the
action verbs, their particles, objects and destination phrases are located in the tree;
a Type III repetition of the object may become "it" (``+pronoun``); a particle moves
after its object ("put away the book" -> "put the book away"), always after a pronoun.
A Type IV candidate lists its objects in a drawn order and is built from its parts
(:mod:`.tidy`), not from the parse of its template.

Each candidate is parsed back with :class:`InstructionParser`; one whose actions, objects
or explicit receptacles differ from the task's is discarded, as is a repeat, and the
discards are counted by reason.
"""

from __future__ import annotations

import re
from collections import Counter, OrderedDict, deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from emtp_bench.errors import EmtpError
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.lru import lookup
from emtp_bench.rng import choice_cdf, draw_index, make_rng
from emtp_bench.scenes.fixtures import fixture_of
from emtp_bench.tasks.language.lexicon import LanguageLexicon, Word, language_lexicon
from emtp_bench.tasks.language.naming import NameTable, name_table
from emtp_bench.tasks.language.parser import PROMPT, InstructionParser, ParsedInstruction
from emtp_bench.tasks.language.templates import Template, templates_for
from emtp_bench.tasks.language.tidy import (
    STATEMENT_FRAMES,
    coordination,
    says_verb,
    tidy_sentence,
)
from emtp_bench.tasks.language.vocab import (
    APPLIANCE_VERBS,
    DEFINITE_ONLY,
    PLACE_VERBS,
    PUT_AWAY_VERBS,
    THROW_VERBS,
    participle,
    preposition_for,
    split_phrase,
    verb_fits,
)
from emtp_bench.tasks.language.wordnet import synonym_source
from emtp_bench.tasks.spec import TaskSpec

PATTERNS: dict[str, tuple[str, ...]] = {
    "I": ("imperative", "polite", "need", "question", "state", "situation"),
    "II": ("imperative", "polite", "need", "question", "state", "situation"),
    "III": (
        "imperative",
        "polite",
        "need",
        "question",
        "state",
        "situation",
        "first_then",
        "modifier",
    ),
    "IV": ("imperative", "polite", "need", "statement"),
}
POLITE_FRAMES = (
    "Could you {s}?",
    "Can you {s}?",
    "Would you please {s}?",
    "Please {s}.",
    "Could you please {s}?",
    "I'd like you to {s}.",
    "Can you {s} for me?",
    "When you get a chance, {s}.",
    "{S}, please.",
    "Would you {s}?",
    "Hey, could you {s}?",
    "If you have a moment, {s}.",
    "Do me a favor and {s}.",
    "Go ahead and {s}.",
    "Kindly {s}.",
    "I'd appreciate it if you could {s}.",
    "It would help if you could {s}.",
    "Quick favor: {s}.",
    "I need you to {s}.",
    "Could I ask you to {s}?",
    "Do you think you could {s}?",
    "Would it be possible to {s}?",
    "Would you be able to {s}?",
    "Don't forget to {s}.",
    "Remember to {s}.",
    "Be sure to {s}.",
    "Your task: {s}.",
    "Your next job is to {s}.",
    "Next, {s}.",
    "Now {s}.",
    "Okay, {s}.",
    "Alright, {s}, please.",
    "Hi! Please {s}.",
    "{S}, thanks.",
    "{S}. Thank you!",
    "{S} when you can.",
    "{S} as soon as you can.",
    "{S} right away, please.",
    "Let's {s}.",
    "You should {s}.",
    "Help me out and {s}.",
    "Any chance you could {s}?",
    "Would you mind if I asked you to {s}?",
)
POLITE_FRAMES_IV = POLITE_FRAMES  # Type IV's sentences are built from their parts
#: {NP}/{np}: the object phrase; {vp}: the participle phrase; {is}/{needs}/{has}/{gets}
#: agree with one object or two
NEED_FRAMES = (
    "I need {np} {vp}.",
    "I would like {np} {vp}.",
    "I want {np} {vp}.",
    "I'd like {np} {vp}.",
    "{NP} {needs} to be {vp}.",
    "{NP} {has} to be {vp}.",
    "Please get {np} {vp}.",
    "Let's get {np} {vp}.",
    "We need {np} {vp}.",
    "It would be great to have {np} {vp}.",
    "I'm hoping to get {np} {vp}.",
    "I'd love to have {np} {vp}.",
    "{NP} must be {vp}.",
    "{NP} should get {vp}.",
    "{NP} still {needs} to be {vp}.",
    "{NP} {is} supposed to be {vp}.",
    "Have {np} {vp}, please.",
    "We'll need {np} {vp}.",
    "I'd prefer {np} {vp}.",
    "{NP} {is} waiting to be {vp}.",
)
NEED_FRAMES_IV = NEED_FRAMES
QUESTION_FRAMES = (
    "Can {np} be {vp}?",
    "Could {np} be {vp}, please?",
    "Could {np} get {vp}?",
    "Would you see that {np} {is} {vp}?",
    "Is it possible to get {np} {vp}?",
    "Any chance {np} could be {vp}?",
    "Could you make sure {np} {gets} {vp}?",
    "Would you get {np} {vp}?",
    "Can you have {np} {vp}?",
    "Could {np} please be {vp}?",
    "Will you see to it that {np} {is} {vp}?",
    "May I have {np} {vp}?",
    "Can I get {np} {vp}, please?",
    "Can we get {np} {vp}?",
    "Could we have {np} {vp}?",
    "Mind getting {np} {vp}?",
)
#: {adj}: a state of the action; {b}: Type III's put clause
STATE_FRAMES = (
    "{NP} should be {adj}.",
    "Make sure {np} {is} {adj}.",
    "I want {np} to be {adj}.",
    "I'd like {np} {adj}, please.",
    "{NP} {needs} to be {adj}.",
    "{NP} ought to be {adj}.",
    "Ideally, {np} should be {adj}.",
    "{NP} {has} to be {adj}.",
    "{NP} must be {adj}.",
    "Please make {np} {adj}.",
    "I need {np} to be {adj}.",
    "{NP} {is} supposed to be {adj}.",
    "Let's make {np} {adj}.",
)
STATE_FRAMES_III = (
    "Make sure {np} {is} {adj}, then {b}.",
    "{NP} should be {adj}; then {b}.",
    "I want {np} {adj}, so {b}.",
    "{NP} should be {adj}. Then {b}.",
    "{NP} {needs} to be {adj} before you {b}.",
    "Once {np} {is} {adj}, {b}.",
    "First make {np} {adj}, then {b}.",
    "{NP} {has} to be {adj}; after that, {b}.",
    "Make {np} {adj} and {b}.",
)
#: Predicative states of the processes, weighted by their uses in ALFRED's train task
#: descriptions (word counts, all senses): warm 368, hot 139; chilled 1246, cold 545, cool
#: 311; clean 1113, washed 345, rinsed 190.
STATE_WORDS: dict[str, tuple[tuple[str, int], ...]] = {
    "heat": (("warm", 368), ("hot", 139)),
    "cool": (("chilled", 1246), ("cold", 545), ("cool", 311)),
    "clean": (("clean", 1113), ("washed", 345), ("rinsed", 190)),
}
#: ``situation``: how things are, then the request ("The bread is cold. Warm it up, please.").
#: States opposite to a process's, weighted by their uses in ALFRED's train task and step
#: descriptions (word counts): cold 673; warm 530, hot 173; dirty 464. WordNet 3.0 lemmas
#: ALFRED does not use take a tenth of the attested word's weight: chilly (chilly.s.01),
#: lukewarm (lukewarm.s.02), grimy, grubby (grimy.s.01 'thoroughly dirty'), soiled
#: (dirty.a.01).
SITUATION_STATES: dict[str, tuple[tuple[str, int], ...]] = {
    "heat": (("cold", 673), ("chilly", 67)),
    "cool": (("warm", 530), ("hot", 173), ("lukewarm", 53)),
    "clean": (("dirty", 464), ("grimy", 46), ("grubby", 46), ("soiled", 46)),
}
SITUATION_FRAMES: dict[str, tuple[str, ...]] = {
    "process": (
        "{NP} {is} {adj}.",
        "{NP} {is} a bit {adj}.",
        "{NP} {is} too {adj}.",
        "Looks like {np} {is} {adj}.",
        "I noticed {np} {is} {adj}.",
        "{NP} {is} still {adj}.",
        "{NP} {is} way too {adj}.",
        "I think {np} {is} {adj}.",
        "Oh no, {np} {is} {adj}.",
        "It seems {np} {is} {adj}.",
        "{NP} {is} kind of {adj} right now.",
    ),
    "put": (
        "{NP} {is} lying around.",
        "{NP} {is} out of place.",
        "{NP} {is} in the way.",
        "{NP} {has} been left out.",
        "Someone left {np} out.",
        "{NP} {is} sitting out.",
        "{NP} {is} in the wrong spot.",
        "{NP} {is} cluttering things up.",
        "{NP} {is} not where {it} {belongs}.",
    ),
    "throw": (
        "{NP} {has} gone bad.",
        "{NP} {is} no good any more.",
        "Nobody needs {np} any more.",
        "We're done with {np}.",
        "{NP} {is} broken.",
        "{NP} {has} seen better days.",
        "{NP} {is} worn out.",
        "{NP} {is} useless now.",
        "{NP} {is} just taking up space.",
    ),
}
REQUEST_FRAMES = (
    "{R}.",
    "Please {r}.",
    "Could you {r}?",
    "Can you {r}?",
    "{R}, please.",
    "Go ahead and {r}.",
    "Would you {r}?",
    "Can you please {r}?",
    "Just {r}.",
    "{R} for me.",
    "{R}, would you?",
    "Time to {r}.",
    "Let's {r}.",
    "Please {r} when you can.",
    "{R}, thanks.",
)
#: Type III's {prep}: the receptacle's preposition (:func:`~emtp_bench.tasks.spec.preposition`)
#: or a variant of it, weighted by ALFRED's train task descriptions after a put verb: in 5211,
#: into 720, inside 337; on 6831, on top of 309, onto 180. Carrying verbs take "to" (move
#: 2136 times "to", 112 "into").
PREP_VARIANTS: dict[str, tuple[tuple[str, int], ...]] = {
    "in": (("in", 5211), ("into", 720), ("inside", 337)),
    "on": (("on", 6831), ("on top of", 309), ("onto", 180)),
}
TO_VERBS = frozenset(("move", "bring", "take", "carry"))
FIRST_THEN_FRAMES = (
    "First {a}, then {b}.",
    "{A} first, and then {b}.",
    "{A} first, then {b}.",
    "{A}. After that, {b}.",
    "{A}; once that's done, {b}.",
    "{A}, and once done, {b}.",
    "Step one: {a}. Step two: {b}.",
    "{A}. Next, {b}.",
    "{A}. When that's done, {b}.",
    "{A}. Afterwards, {b}.",
    "To begin, {a}; next, {b}.",
    "{A} before you {b}.",
    "{A}, and finally {b}.",
)
#: ``modifier`` (Type III): the process said before the object's noun, as most of ALFRED's
#: descriptions say it ("Put a heated apple on the table."); the words weighted by their uses
#: right after an article in ALFRED's train task descriptions of that process: heated 687,
#: cooked 443, warm 250, hot 126, warmed 105; chilled 1048, cold 449, cooled 187, cool 29;
#: clean 844, washed 274, cleaned 239, rinsed 173.
MODIFIER_WORDS: dict[str, tuple[tuple[str, int], ...]] = {
    "heat": (("heated", 687), ("cooked", 443), ("warm", 250), ("hot", 126), ("warmed", 105)),
    "cool": (("chilled", 1048), ("cold", 449), ("cooled", 187), ("cool", 29)),
    "clean": (("clean", 844), ("washed", 274), ("cleaned", 239), ("rinsed", 173)),
}
#: the verb a participle modifier says, which must fit the object (:func:`~.vocab.verb_fits`)
MODIFIER_VERBS = {"cooked": "cook", "rinsed": "rinse", "washed": "wash"}
MODIFIER_FRAMES = (
    "{S}.",
    "Please {s}.",
    "Could you {s}?",
    "Can you {s}?",
    "{S}, please.",
    "I need you to {s}.",
    "I'd like you to {s}.",
    "Go {s}.",
    "Your task is to {s}.",
    "Would you {s}?",
)
#: adverbs a state word may take ("nice and warm"), said in ADVERB_SHARE of state sentences
STATE_ADVERBS: dict[str, tuple[str, ...]] = {
    "warm": ("nice and", "really"),
    "hot": ("nice and", "really"),
    "cold": ("nice and", "really", "properly"),
    "cool": ("nice and",),
    "chilled": ("properly", "well"),
    "clean": ("nice and", "completely", "properly", "perfectly"),
    "washed": ("properly", "well"),
    "rinsed": ("properly", "well"),
}
ADVERB_SHARE = 0.3
SCENE_POOLS = 4096  # noun pools fitted to scene types, kept per paraphraser
#: the state words that are adjectives, not participles ("make the mug clean")
ADJECTIVES = frozenset(("warm", "hot", "cold", "cool", "clean"))
#: adverbs of the first action, said after its object in ADVERB_SHARE of imperative, polite
#: and first_then sentences ("wash the mug well and put it in the cabinet")
VERB_ADVERBS: dict[str, tuple[str, ...]] = {
    "heat": ("thoroughly", "for a bit", "for a minute", "a little"),
    "cool": ("for a while", "for a bit", "thoroughly", "well"),
    "clean": ("well", "thoroughly", "carefully", "properly"),
    "put": ("carefully", "properly", "neatly"),
    "throw": ("for good",),
}
PARTICLE_WORDS = frozenset(("away", "up", "down", "off", "out", "back"))
#: ``OPENERS``: a word to open a sentence with, said in OPENER_SHARE of sentences of the
#: patterns that have no opening of their own
OPENERS = ("Okay,", "Alright,", "So,", "Right,", "Hello!", "Hi there!", "Hey,", "Now,", "Next,")
OPENER_SHARE = 0.12
OPENED_ALREADY = re.compile(
    r"(?:Oh|Okay|Alright|So|Right|Hello|Hi|Hey|Now|Next|First|Step|To begin|Quick|Looks|"
    r"It seems|I noticed|I think|Ideally|Someone|Nobody|We're)\b"
)
OPENED = frozenset(("imperative", "need", "question", "state", "situation", "modifier"))
SEQUENCE_WORDS = frozenset(("then", "afterwards"))
JOINERS = SEQUENCE_WORDS | {",", ";", "and"}  # words between two clauses
KEEP_CASE = frozenset(("I", "TV", "CD"))
DISCARD_REASONS = (
    "duplicate",
    "unanalysable",
    "roundtrip_action",
    "roundtrip_object",
    "roundtrip_receptacle",
)
INDEFINITE_SHARE = 0.35  # share of single objects and put receptacles said with "a"/"an"
OXFORD_SHARE = 0.3  # Type IV lists with a comma before "and"
SHARED_SHARE = 0.2  # Type IV lists saying "the" once ("the book, mug and pen")
FRAME_DRAWS = 720720  # a frame index is drawn below this (divisible by every length to 16)
ROUNDS = 4  # batches of candidates tried before giving up on reaching n


@dataclass(frozen=True)
class Substitution:
    """A slot's word: ``("verb", "heat", "warm up", "lexicon")``."""

    slot: str
    key: str
    phrase: str
    source: str


@dataclass(frozen=True)
class Paraphrase:
    text: str
    pattern: str
    template: str
    substitutions: tuple[Substitution, ...]


@dataclass
class ParaphraseResult:
    """Accepted paraphrases of one task (a list-like) and the discards by reason."""

    spec: TaskSpec
    paraphrases: list[Paraphrase] = field(default_factory=list)
    discarded: Counter = field(default_factory=Counter)
    rejected: list[tuple[str, str]] = field(default_factory=list)  # (text or base, reason)
    candidates: int = 0

    def __iter__(self) -> Iterator[Paraphrase]:
        return iter(self.paraphrases)

    def __len__(self) -> int:
        return len(self.paraphrases)

    def __getitem__(self, index: int) -> Paraphrase:
        return self.paraphrases[index]

    @property
    def texts(self) -> list[str]:
        return [p.text for p in self.paraphrases]


@dataclass
class _Candidate:
    template: Template
    pattern: str
    pronoun: bool
    shift: bool
    frame: int
    values: dict[str, str]
    substitutions: tuple[Substitution, ...]
    base: str = ""
    text: str | None = None
    choice: float = 0.0  # a uniform draw for the pattern's own choices (the state word)
    prep_choice: float = 0.0  # a uniform draw for the preposition variant
    extra: float = 0.0  # a uniform draw for an adverb of a state word
    obj: str = ""  # the (first) object's type
    opener: float = 1.0  # a uniform draw for an opening word (:data:`OPENERS`)


def expected_parse(spec: TaskSpec) -> ParsedInstruction:
    """What a faithful instruction of ``spec`` parses to (Type IV: the objects in any
    order)."""
    if spec.task_type == "III":
        return ParsedInstruction((spec.action, "put"), spec.objects, (spec.put_receptacle,))
    return ParsedInstruction((spec.action,), spec.objects, ())


def roundtrip_reason(spec: TaskSpec, parsed: ParsedInstruction) -> str | None:
    """The discard reason of a parse of a paraphrase of ``spec``, or None if it is faithful."""
    expected = expected_parse(spec)
    if parsed.actions != expected.actions:
        return "roundtrip_action"
    objects = parsed.objects
    if spec.task_type == "IV":  # a list in any order, each type once
        objects = tuple(sorted(objects)) if len(set(objects)) == len(objects) else objects
        expected = ParsedInstruction(expected.actions, tuple(sorted(expected.objects)), ())
    if objects != expected.objects:
        return "roundtrip_object"
    said = tuple(fixture_of(r) for r in parsed.explicit_receptacles)
    if said != tuple(fixture_of(r) for r in expected.explicit_receptacles):
        return "roundtrip_receptacle"  # a Sink for a SinkBasin is the same fixture
    return None


class Paraphraser:
    """Generates round-trip-checked paraphrases over one knowledge base."""

    def __init__(
        self,
        kb: KnowledgeBase | None = None,
        parser: InstructionParser | None = None,
        wordnet: str | object = "auto",
    ):
        self.parser = parser if parser is not None else InstructionParser(kb)
        self.kb = self.parser.kb
        self.lexicon: LanguageLexicon = language_lexicon(self.kb)
        self.synonyms = synonym_source(wordnet) if isinstance(wordnet, str) else wordnet
        self.names: NameTable = name_table(self.kb)
        self._pools: dict[tuple[str, str], list[Word]] = {}
        self._fitted: dict[tuple, list[Word]] = {}
        #: noun pools fitted to a scene's types, the SCENE_POOLS used last (procedural
        #: rooms rarely share their types, so these would grow with the rooms)
        self._scene_fitted: OrderedDict[tuple, list[Word]] = OrderedDict()
        self._weights: dict[int, tuple[list[Word], np.ndarray]] = {}  # by id of a pool

    # pools ----------------------------------------------------------------------------------
    def _shares(self, words: list[Word]) -> np.ndarray:
        """The cumulative table (:func:`~emtp_bench.rng.choice_cdf`) of each word's count
        over the pool's total (the draw's probabilities), once per pool (pools are
        memoised lists, so the same list comes back)."""
        found = self._weights.get(id(words))
        if found is None or found[0] is not words:
            weights = np.array([w.count for w in words], dtype=float)
            found = self._weights[id(words)] = (words, choice_cdf(weights / weights.sum()))
        return found[1]

    def pool(self, slot: str, key: str) -> list[Word]:
        """Words for ``slot`` (verb, put_verb, object, put_receptacle) of ``key``."""
        cache_key = (slot, key)
        if cache_key in self._pools:
            return self._pools[cache_key]
        if slot == "verb":
            words = self.lexicon.verbs(key)
        elif slot == "put_verb":
            words = self.lexicon.place_verbs()
        elif slot in ("object", "object2", "objects"):
            words = self.lexicon.nouns(key, "object")
        else:
            words = self.lexicon.nouns(key, "receptacle")
        if not words:
            raise EmtpError(f"no words for the {slot} slot of {key!r} in the lexicon")
        words = words + self._wordnet_words(slot, key, words)
        self._pools[cache_key] = words
        return words

    def verb_pool(self, action: str, objects: Sequence[str]) -> list[Word]:
        """The {verb} words of ``action`` that fit every object ("cook" only for food)."""
        cache_key = ("verb", action, tuple(objects))
        if cache_key not in self._fitted:
            words = self.pool("verb", action)
            fitting = [w for w in words if all(verb_fits(w.phrase, o) for o in objects)]
            self._fitted[cache_key] = fitting or words
        return self._fitted[cache_key]

    def noun_pool(self, slot: str, key: str, scene: frozenset[str] | None = None) -> list[Word]:
        """The noun words of ``key`` that name no other type of ``scene``; when none does,
        the first documented name that does (:meth:`NameTable.candidates`); the whole pool
        when there is no scene or no such name."""
        words = self.pool(slot, key)
        if scene is None:
            return words
        return lookup(
            self._scene_fitted,
            (slot, key, scene),
            lambda _key: self._fit_to_scene(words, key, scene),
            SCENE_POOLS,
        )

    def _fit_to_scene(self, words: list[Word], key: str, scene: frozenset[str]) -> list[Word]:
        kept = [w for w in words if self.names.names_only(w.phrase, key, scene)]
        if not kept:
            weight = min(w.count for w in words)
            names = [n for n in self.names.candidates(key) if self.names.names_only(n, key, scene)]
            kept = [Word(n, weight, "name") for n in names[:1]]
        return kept or words

    def _wordnet_words(self, slot: str, key: str, words: list[Word]) -> list[Word]:
        if self.synonyms is None:
            return []
        known = {w.phrase for w in words}
        weight = min(w.count for w in words)
        found: dict[str, Word] = {}
        if slot in ("verb", "put_verb"):
            allowed = {"put": PUT_AWAY_VERBS, "throw": THROW_VERBS}.get(key)
            if slot == "put_verb":
                allowed, key = PLACE_VERBS, "put"
            for w in words:
                for phrase in self.synonyms.synonyms(w.phrase, "verb"):
                    ok = (
                        self.lexicon.verb_action(phrase) == key
                        and phrase not in APPLIANCE_VERBS
                        and (allowed is None or phrase in allowed)
                    )
                    if ok and phrase not in known:
                        found.setdefault(phrase, Word(phrase, weight, "wordnet"))
        else:
            role = "receptacle" if slot == "put_receptacle" else "object"
            for w in words:
                for phrase in self.synonyms.synonyms(w.phrase.lower(), "noun"):
                    if phrase not in known and self.lexicon.resolve_noun(phrase, role) == key:
                        found.setdefault(phrase, Word(phrase, weight, "wordnet"))
        return list(found.values())

    # generation -----------------------------------------------------------------------------
    def paraphrase(
        self,
        spec: TaskSpec,
        n: int = 5,
        seed: int = 0,
        scene_types: Iterable[str] | None = None,
    ) -> ParaphraseResult:
        """Up to ``n`` distinct faithful paraphrases of ``spec`` (deterministic per seed);
        with ``scene_types``, every noun names one type of that scene."""
        return self.paraphrase_many(
            [spec], n, seed, None if scene_types is None else [scene_types]
        )[0]

    def paraphrase_many(
        self,
        specs: Sequence[TaskSpec],
        n: int = 5,
        seed: int = 0,
        scene_types: Sequence[Iterable[str] | None] | None = None,
    ) -> list[ParaphraseResult]:
        """:meth:`paraphrase` for many specs, parsing candidates in shared batches.

        Candidates are drawn a round at a time and realised and parsed in waves, each
        spec's next ones up to the number of paraphrases it lacks, so none is parsed past
        the one that completes its spec.

        ``scene_types[i]`` are the object types present in spec i's scene (None: no scene
        constraint). Each spec's stream depends only on (seed, spec, its scene types), not
        on the other specs.
        """
        if n < 0:
            raise EmtpError(f"n must be non-negative, got {n}")
        if scene_types is not None and len(scene_types) != len(specs):
            raise EmtpError(f"scene_types has {len(scene_types)} entries for {len(specs)} specs")
        scenes = [
            None if scene_types is None or scene_types[i] is None else frozenset(scene_types[i])
            for i in range(len(specs))
        ]
        results = [ParaphraseResult(spec) for spec in specs]
        rngs = [_spec_rng(seed, spec, scene) for spec, scene in zip(specs, scenes, strict=True)]
        seen: list[set[str]] = [set() for _ in specs]
        for _round in range(ROUNDS):
            pending = [i for i, r in enumerate(results) if len(r) < n]
            if not pending:
                break
            queues: dict[int, deque[_Candidate]] = {}
            for i in pending:
                size = 2 * (n - len(results[i])) + 2
                queues[i] = deque(self._draw(specs[i], rngs[i], scenes[i]) for _ in range(size))
            while queues:  # in waves: each spec's next candidates up to the number it lacks
                wave = [
                    (i, queue.popleft())
                    for i, queue in queues.items()
                    for _ in range(min(n - len(results[i]), len(queue)))
                ]
                self._realise([c for _i, c in wave])
                parses = self.parser.parse_many([c.text or "" for _i, c in wave])
                for (i, cand), parsed in zip(wave, parses, strict=True):
                    self._judge(results[i], seen[i], cand, parsed)
                queues = {i: q for i, q in queues.items() if q and len(results[i]) < n}
        return results

    @staticmethod
    def _judge(result: ParaphraseResult, seen: set[str], cand: _Candidate, parsed) -> None:
        """Keep ``cand`` in ``result`` if it is new and faithful, else count its reason."""
        result.candidates += 1
        if cand.text is None:
            reason: str | None = "unanalysable"
        elif cand.text in seen:
            reason = "duplicate"
        else:
            seen.add(cand.text)
            reason = roundtrip_reason(result.spec, parsed)
        if reason is not None:
            result.discarded[reason] += 1
            if reason != "duplicate":
                result.rejected.append((cand.text or cand.base, reason))
            return
        pattern = cand.pattern + ("+pronoun" if cand.pronoun else "")
        result.paraphrases.append(
            Paraphrase(cand.text, pattern, cand.template.id, cand.substitutions)
        )

    def _draw(
        self, spec: TaskSpec, rng: np.random.Generator, scene: frozenset[str] | None = None
    ) -> _Candidate:
        """One candidate's choices; every candidate makes the same number of draws."""
        templates = templates_for(spec.task_type, spec.action)
        template = templates[int(rng.integers(len(templates)))]
        patterns = PATTERNS[spec.task_type]
        if spec.action not in STATE_WORDS:  # put and throw have no state to say
            patterns = tuple(p for p in patterns if p != "state")
        pattern = patterns[int(rng.integers(len(patterns)))]
        pronoun = bool(rng.random() < 0.5) and spec.task_type == "III" and pattern != "need"
        shift = bool(rng.random() < 0.5)
        frame = int(rng.integers(FRAME_DRAWS))
        choice = float(rng.random())
        prep_choice = float(rng.random())
        extra = float(rng.random())
        opener = float(rng.random())
        subs: list[Substitution] = []
        values: dict[str, str] = {}
        if spec.task_type == "IV":  # the task's objects lie in its scene: name each one only
            scene = frozenset(spec.objects) | (scene or frozenset())

        def pick(slot: str, key: str) -> str:
            if slot == "verb":
                words = self.verb_pool(key, spec.objects)
            elif slot == "put_verb":
                words = self.pool(slot, key)
            else:
                words = self.noun_pool(slot, key, scene)
            word = words[draw_index(rng, self._shares(words))]
            subs.append(Substitution(slot, key, word.phrase, word.source))
            return word.phrase

        indefinite = [bool(rng.random() < INDEFINITE_SHARE) for _ in range(2)]
        values["verb"] = pick("verb", spec.action)
        if spec.task_type == "IV":
            nouns = [pick("objects", o) for o in spec.objects]
            order = rng.permutation(len(nouns))
            oxford, shared = (bool(rng.random() < s) for s in (OXFORD_SHARE, SHARED_SHARE))
            values["objects"] = coordination([nouns[i] for i in order], oxford, shared)
            if not says_verb(template.text, pattern):
                subs = [s for s in subs if s.slot != "verb"]
            return _Candidate(
                template, pattern, False, shift, frame, values, tuple(subs), choice=choice
            )
        single = spec.task_type != "II"  # "both a tomato and an apple" reads badly
        values["object"] = _article(pick("object", spec.objects[0]), single and indefinite[0])
        if spec.task_type == "II":
            values["object2"] = "the " + pick("object2", spec.objects[1])
        if spec.task_type == "III":
            values["put_verb"] = pick("put_verb", "put")
            noun = pick("put_receptacle", spec.put_receptacle)
            values["put_receptacle"] = _article(noun, indefinite[1])
            prep = preposition_for(spec.put_receptacle)
            if split_phrase(values["put_verb"])[0] in TO_VERBS:
                prep = "to"
            values["prep"] = _weighted(PREP_VARIANTS.get(prep, ((prep, 1),)), prep_choice)
        used = set(template.slots)
        subs = [s for s in subs if s.slot in used]
        return _Candidate(
            template,
            pattern,
            pronoun,
            shift,
            frame,
            values,
            tuple(subs),
            choice=choice,
            prep_choice=prep_choice,
            extra=extra,
            obj=spec.objects[0],
            opener=opener,
        )

    # realisation ----------------------------------------------------------------------------
    def _realise(self, candidates: list[_Candidate]) -> None:
        """Fill, parse and convert each candidate (sets ``text``; None if unanalysable)."""
        bases = [c.template.render(c.values) for c in candidates]
        parsed = [b for c, b in zip(candidates, bases, strict=True) if c.template.task_type != "IV"]
        unique = list(dict.fromkeys(parsed))
        docs = dict(zip(unique, self.parser.docs(unique), strict=True))
        for cand, base in zip(candidates, bases, strict=True):
            cand.base = base
            if cand.template.task_type == "IV":
                cand.text = self._tidy(cand)
                continue
            if cand.pattern == "situation":
                cand.text = _situation(cand)
            elif cand.pattern == "modifier":
                cand.text = _modifier(cand)
            else:
                try:
                    cand.text = self._convert(cand, docs[base])
                except _Unanalysable:
                    cand.text = None
            if cand.text is not None and cand.opener < OPENER_SHARE and cand.pattern in OPENED:
                cand.text = _open(
                    cand.text, OPENERS[int(cand.opener / OPENER_SHARE * len(OPENERS))]
                )

    @staticmethod
    def _tidy(cand: _Candidate) -> str:
        """A Type IV candidate's sentence, built from its parts (:mod:`.tidy`)."""
        frames = {
            "polite": POLITE_FRAMES_IV,
            "need": NEED_FRAMES_IV,
            "statement": STATEMENT_FRAMES,
        }
        options = frames.get(cand.pattern, ("",))
        frame = options[cand.frame % len(options)]
        text = tidy_sentence(cand.template.text, cand.values, cand.pattern, cand.shift, frame)
        return _sentence(text)

    def _convert(self, cand: _Candidate, doc) -> str:
        start = 1 if len(doc) and doc[0].text == PROMPT and not cand.base.startswith(PROMPT) else 0
        verbs = [(v, a) for v, a in self.parser.action_verbs(doc) if v.i >= start]
        if not verbs:
            raise _Unanalysable
        words = _Words(doc, start)
        mentions = _mentions(doc, start)
        repeats = [m for m in mentions[1:] if mentions and _np_text(m) == _np_text(mentions[0])]
        for other in repeats:
            if cand.pronoun:
                words.replace(other, "it")
            else:  # a repeated "an apple" is "the apple"
                for det in (c for c in other.children if c.lower_ in ("a", "an")):
                    words.set(det.i, "the")
        cand.pronoun = bool(words.pronouns)  # labelled only if a repetition was replaced
        if cand.pattern in ("need", "question"):
            return self._need(cand, verbs, mentions)
        particles = {
            split_phrase(cand.values[slot])[1]
            for slot in ("verb", "put_verb")
            if slot in cand.values and " " in cand.values[slot]
        }
        for verb, _action in verbs:
            _shift_particle(words, verb, particles, cand.shift)
        adverbs = VERB_ADVERBS.get(verbs[0][1], ())
        if cand.pattern != "state" and adverbs and cand.extra < ADVERB_SHARE:
            _add_adverb(words, verbs[0][0], adverbs[int(cand.extra / ADVERB_SHARE * len(adverbs))])
        if cand.pattern == "imperative":
            return _sentence(words.text())
        if cand.pattern == "polite":
            frame = POLITE_FRAMES[cand.frame % len(POLITE_FRAMES)]
            said = _lower_first(words.text(strip_punct=True))
            if "for me" in frame and said.endswith(" for me"):  # not "... for me for me"
                said = said[: -len(" for me")]
            return _sentence(frame.format(s=said, S=_upper_first(said)))
        if cand.pattern == "state":
            return self._state(cand, verbs, mentions, words)
        if cand.pattern == "first_then":
            second = verbs[-1][0]
            if len(verbs) < 2 or verbs[-1][1] != "put":
                raise _Unanalysable
            a, b = words.split_before(second)
            frame = FIRST_THEN_FRAMES[cand.frame % len(FIRST_THEN_FRAMES)]
            a_text = _lower_first(a.rstrip(".;,"))  # "Heat the bread. Then ..." of a template
            return _sentence(frame.format(a=a_text, A=_upper_first(a_text), b=b))
        raise EmtpError(f"unknown sentence pattern {cand.pattern!r}")

    def _state(self, cand: _Candidate, verbs: list[tuple], mentions: list, words) -> str:
        """ "The bread should be warm." / "Make sure the bread is warm, then put it on the
        counter.": the object phrase, a state word of the action (weighted by ALFRED's use)
        and, for Type III, the put clause."""
        action = verbs[0][1]
        states = STATE_WORDS.get(action)
        noun_phrase, plural = self._noun_phrase(cand, mentions)
        if states is None:  # put and throw have no state: say what is needed
            cand.pattern = "need"
            return self._need(cand, verbs, mentions)
        frames = STATE_FRAMES_III if cand.template.task_type == "III" else STATE_FRAMES
        frame = frames[cand.frame % len(frames)]
        if "ake {np}" in frame:  # "make the mug clean", never "make the mug washed"
            states = tuple(w for w in states if w[0] in ADJECTIVES) or states
        adjective = _weighted(states, cand.choice)
        adverbs = STATE_ADVERBS.get(adjective, ())
        if adverbs and cand.extra < ADVERB_SHARE:  # "nice and warm", "properly washed"
            adjective = f"{adverbs[int(cand.extra / ADVERB_SHARE * len(adverbs))]} {adjective}"
        forms = _agreement(noun_phrase, plural)
        if cand.template.task_type == "III":
            second = verbs[-1][0]
            if len(verbs) < 2 or verbs[-1][1] != "put":
                raise _Unanalysable
            _a, b = words.split_before(second)
            return _sentence(frame.format(adj=adjective, b=b, **forms))
        return _sentence(frame.format(adj=adjective, **forms))

    def _noun_phrase(self, cand: _Candidate, mentions: list) -> tuple[str, bool]:
        """The object phrase of a need, question or state sentence, and whether it is plural
        (two objects)."""
        mentions = _noun_mentions(mentions)
        if not mentions:
            raise _Unanalysable
        texts = list(dict.fromkeys(_text(m) for m in mentions))
        if cand.template.task_type == "III":
            texts = texts[:1]
        texts = [_definite(t) for t in texts]  # "the tomato has to be", not "a tomato ..."
        phrase = " and ".join(texts).replace(" as well as ", " and ")  # "the pot and ... are"
        nouns = [cand.values[k].split(" ", 1)[1] for k in ("object", "object2") if k in cand.values]
        if not phrase.endswith(nouns[-1]) or not all(n in phrase for n in nouns):
            raise _Unanalysable  # a name misparsed ("the watering" of "the watering can")
        return phrase, cand.template.task_type == "II"

    def _need(self, cand: _Candidate, verbs: list[tuple], mentions: list) -> str:
        """ "I need {np} {participle phrase}": the object(s), then each action's participle
        (the ``question`` pattern asks it: "Can the bread be heated?")."""
        noun_phrase, plural = self._noun_phrase(cand, mentions)
        cand.pronoun = False  # built from the object phrase: no repetition to replace
        parts: list[str] = []
        for verb, action in verbs:
            phrase = self.parser.verb_phrase_candidates(verb)[0]
            part = participle(phrase)
            if action == "put" and cand.template.task_type == "III":
                dest = [c for c in verb.children if c.dep_ == "prep"]
                if not dest:
                    raise _Unanalysable
                part += " " + _text(dest[0])
            if part not in parts:
                parts.append(part)
        frames = QUESTION_FRAMES if cand.pattern == "question" else NEED_FRAMES
        frame = frames[cand.frame % len(frames)]
        forms = _agreement(noun_phrase, plural)
        return _sentence(frame.format(vp=" and ".join(parts), **forms))


class _Unanalysable(Exception):
    """The parse of a filled template lacks the structure a pattern needs."""


class _Words:
    """The tokens of a doc as editable words, keeping each word's token index."""

    def __init__(self, doc, start: int = 0):
        self.items: list[tuple[int, str]] = [(t.i, t.text) for t in doc[start:]]
        self.pronouns: set[int] = set()  # heads whose subtree became a pronoun

    def _pos(self, index: int) -> int:
        for pos, (i, _w) in enumerate(self.items):
            if i == index:
                return pos
        raise _Unanalysable

    def replace(self, head, text: str) -> None:
        """Replace the noun phrase of ``head`` (its subtree up to the head) with ``text``."""
        span = sorted(t.i for t in head.subtree if t.i <= head.i)
        first = self._pos(span[0])
        self.items = [it for it in self.items if it[0] not in span[1:]]
        self.items[first] = (span[0], text)
        self.pronouns.add(head.i)

    def insert_after(self, index: int, text: str) -> None:
        """A new word after the word of token ``index`` (its own index is negative)."""
        self.items.insert(self._pos(index) + 1, (-len(self.items) - 1, text))

    def set(self, index: int, text: str) -> None:
        self.items[self._pos(index)] = (index, text)

    def move_after(self, index: int, after: int) -> None:
        item = self.items.pop(self._pos(index))
        self.items.insert(self._pos(after) + 1, item)

    def last_index_of(self, head) -> int:
        """The last word left of the phrase of ``head``, conjuncts included but not a
        destination hung on it ("the apple" of "the apple in the bin")."""
        present = {i for i, _w in self.items}
        hung = {t.i for c in head.rights if c.dep_ == "prep" for t in c.subtree}
        return max(t.i for t in head.subtree if t.i in present and t.i not in hung)

    def split_before(self, verb) -> tuple[str, str]:
        """The words before the clause of ``verb`` and the clause, without joiners."""
        pos = self._pos(verb.i)
        cut = pos
        while cut > 0 and self.items[cut - 1][1].lower() in JOINERS:
            cut -= 1
        head = [w for _i, w in self.items[:cut]]
        tail = [w for _i, w in self.items[pos:] if w.lower() not in SEQUENCE_WORDS]
        if not head:
            raise _Unanalysable
        return _join(head), _join(tail, strip_punct=True)

    def text(self, strip_punct: bool = False) -> str:
        return _join([w for _i, w in self.items], strip_punct)


def _join(words: list[str], strip_punct: bool = False) -> str:
    text = " ".join(words)
    text = re.sub(r" ([,.?!;])", r"\1", text)
    text = re.sub(r" (n't|'s)", r"\1", text)
    return text.rstrip(".?!").rstrip() if strip_punct else text


def _text(tok) -> str:
    """The words of a token's subtree."""
    return _join([t.text for t in tok.subtree])


def _np_text(tok) -> str:
    """The words of a noun phrase up to its head ("an apple" of "an apple in the bin")."""
    return _join([t.text for t in tok.subtree if t.i <= tok.i])


def _mentions(doc, start: int) -> list:
    """Direct objects of the verbs, in order (the object mentions of a filled template)."""
    return [
        t
        for t in doc[start:]
        if t.pos_ in ("NOUN", "PROPN", "PRON")
        and (t.dep_ == "dobj" or (t.dep_ == "pobj" and t.head.dep_ == "prt"))
    ]


def _noun_mentions(mentions: list) -> list:
    return [m for m in mentions if m.pos_ != "PRON"]


def _shift_particle(words: _Words, verb, particles: set[str], optional: bool) -> None:
    """Move a particle ("away", "up", "off") from right after the verb to after its object;
    always when the object is a pronoun ("throw away it" -> "throw it away")."""
    doc = verb.doc
    if verb.i + 1 >= len(doc) or doc[verb.i + 1].lower_ not in particles:
        return
    particle = doc[verb.i + 1]
    objects = [c for c in verb.children if c.dep_ == "dobj" and c.i > particle.i]
    objects += [c for c in particle.children if c.dep_ == "pobj"]  # "off" read as a preposition
    if not objects:
        return
    obj = objects[0]
    pronoun = obj.pos_ == "PRON" or obj.i in words.pronouns
    if pronoun or optional:
        words.move_after(particle.i, words.last_index_of(obj))


def _add_adverb(words: _Words, verb, adverb: str) -> None:
    """Say ``adverb`` after the object of ``verb`` and its moved particle ("warm the bread
    up a little"); nothing when the verb has no object in the parse."""
    objects = [c for c in verb.children if c.dep_ == "dobj"]
    objects += [c for p in verb.children if p.dep_ == "prt" for c in p.children if c.dep_ == "pobj"]
    if not objects:
        return
    last = words.last_index_of(objects[0])
    pos = words._pos(last)
    if pos + 1 < len(words.items) and words.items[pos + 1][1].lower() in PARTICLE_WORDS:
        last = words.items[pos + 1][0]
    words.insert_after(last, adverb)


def _open(text: str, opener: str) -> str:
    """ "Okay, heat the bread." / "Hello! Heat the bread."; a sentence that opens with a
    word of its own ("Oh no, ...", "Looks like ...") stays as it is."""
    if OPENED_ALREADY.match(text):
        return text
    return f"{opener} {text if opener.endswith('!') else _lower_first(text)}"


def _article(noun: str, indefinite: bool) -> str:
    """ "the bread", or "a counter" / "an apple" (mass nouns keep "the": "the trash")."""
    if not indefinite or noun.lower() in DEFINITE_ONLY:
        return f"the {noun}"
    return f"{'an' if noun[:1].lower() in 'aeiou' else 'a'} {noun}"


def _situation(cand: _Candidate) -> str:
    """ "The bread is cold. Warm it up, please.": how the object is, then the request with
    a pronoun, built from the candidate's slot words."""
    values = cand.values
    two = cand.template.task_type == "II"
    first = _definite(values["object"])
    noun_phrase = f"{first} and {values['object2']}" if two else first
    action = cand.template.action
    pronoun = "them" if two else "it"

    def said(phrase: str) -> str:
        head, particle = split_phrase(phrase)
        return f"{head} {pronoun} {particle}".strip()

    request = said(values["verb"])
    if cand.template.task_type == "III":
        put = said(values["put_verb"])
        request += f" and {put} {values['prep']} {values['put_receptacle']}"
        cand.pronoun = True
    kind = "process" if action in SITUATION_STATES else action
    frames = SITUATION_FRAMES[kind]
    states = SITUATION_STATES.get(action, (("", 1),))
    forms = _agreement(noun_phrase, two)
    state = frames[cand.frame % len(frames)].format(adj=_weighted(states, cand.choice), **forms)
    frame = REQUEST_FRAMES[(cand.frame // len(frames)) % len(REQUEST_FRAMES)]
    return f"{state} {_sentence(frame.format(r=request, R=_upper_first(request)))}"


def _modifier(cand: _Candidate) -> str:
    """ "Put a heated apple on the table.": the process said by a word before the object's
    noun, then the put clause, built from the candidate's slot words."""
    values = cand.values
    action = cand.template.action
    words = tuple((w, c) for w, c in MODIFIER_WORDS[action] if _modifier_fits(w, cand.obj))
    word = _weighted(words, cand.choice)
    det, _, noun = values["object"].partition(" ")
    if noun.lower() not in DEFINITE_ONLY:  # "a heated apple", as ALFRED says; "the heated bread"
        det = "an" if word[:1] in "aeiou" else "a"
    put = values["put_verb"]
    clause = f"{put} {det} {word} {noun} {values['prep']} {values['put_receptacle']}"
    frame = MODIFIER_FRAMES[cand.frame % len(MODIFIER_FRAMES)]
    cand.pronoun = False
    return _sentence(frame.format(s=clause, S=_upper_first(clause)))


def _modifier_fits(word: str, object_type: str) -> bool:
    """Whether a modifier's verb fits the object ("cooked" only food)."""
    verb = MODIFIER_VERBS.get(word)
    return verb is None or verb_fits(verb, object_type)


def _definite(noun_phrase: str) -> str:
    """ "a counter" -> "the counter"."""
    head, _, rest = noun_phrase.partition(" ")
    return f"the {rest}" if head.lower() in ("a", "an") else noun_phrase


def _agreement(noun_phrase: str, plural: bool) -> dict[str, str]:
    """The frame fields of an object phrase: itself, capitalised, and verbs agreeing with it."""
    return {
        "np": noun_phrase,
        "NP": _upper_first(noun_phrase),
        "is": "are" if plural else "is",
        "needs": "need" if plural else "needs",
        "has": "have" if plural else "has",
        "gets": "get" if plural else "gets",
        "belongs": "belong" if plural else "belongs",
        "it": "they" if plural else "it",
    }


def _weighted(words: tuple[tuple[str, int], ...], u: float) -> str:
    """The word whose share of the total weight covers ``u`` (a uniform draw in [0, 1))."""
    total = sum(w for _word, w in words)
    edge = 0.0
    for word, weight in words:
        edge += weight / total
        if u < edge:
            return word
    return words[-1][0]


def _lower_first(text: str) -> str:
    first = text.split(" ", 1)[0]
    keep = first in KEEP_CASE or first.startswith("I'")  # "I'd like", "I'm hoping"
    return text if keep else text[:1].lower() + text[1:]


def _upper_first(text: str) -> str:
    return text[:1].upper() + text[1:]


def _sentence(text: str) -> str:
    text = re.sub(r"\s+", " ", text).strip()
    text = _upper_first(text)
    return text if text[-1:] in ".?!" else text + "."


def _spec_rng(
    seed: int, spec: TaskSpec, scene: frozenset[str] | None = None
) -> np.random.Generator:
    """A task's stream: (seed, task) and, given, its scene's types, so the same task in two
    scenes (or at two mask levels) is said in different words."""
    keys: tuple = (spec.task_type, spec.action, spec.objects, spec.put_receptacle)
    if scene is not None:
        keys += (tuple(sorted(scene)),)
    return make_rng(seed, "paraphrase", *keys)


_PARAPHRASERS: dict[tuple[int, str], tuple[KnowledgeBase, Paraphraser]] = {}
_BUNDLED: list[KnowledgeBase] = []


def paraphraser_for(kb: KnowledgeBase | None = None, wordnet: str = "auto") -> Paraphraser:
    """A shared :class:`Paraphraser` for ``kb`` (the bundled KB by default) and WordNet mode."""
    if kb is None:
        if not _BUNDLED:
            _BUNDLED.append(KnowledgeBase.bundled())
        kb = _BUNDLED[0]
    key = (id(kb), wordnet)
    cached = _PARAPHRASERS.get(key)
    if cached is None or cached[0] is not kb:
        cached = (kb, Paraphraser(kb, wordnet=wordnet))
        _PARAPHRASERS[key] = cached
    return cached[1]


def paraphrase(
    spec: TaskSpec,
    kb: KnowledgeBase | None = None,
    n: int = 5,
    seed: int = 0,
    wordnet: str = "auto",
) -> ParaphraseResult:
    """Up to ``n`` round-trip-checked paraphrases of ``spec`` and the discard counts."""
    return paraphraser_for(kb, wordnet).paraphrase(spec, n, seed)
