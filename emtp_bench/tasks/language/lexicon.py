"""The word tables the parser and the paraphraser share, built from a knowledge base.

* **Verb map**: every phrase of :data:`~emtp_bench.tasks.language.vocab.ACTION_VERBS` -> its
  action; participles and state adjectives -> the action they report ("heated" -> heat).
* **Noun index**: a noun phrase -> candidate object types with weights. Candidates are the
  lexicon's object rows whose phrase is used for the type in at least 20 % of its uses
  (``share_of_phrase``), weighted by count, and the type's own names (``noun_of``, the
  lower-cased type name and :data:`~.vocab.ALTERNATE_NAMES`) with weight
  ``max(count, NAME_WEIGHT)``.
* **Paraphrase pools**: the verb and noun phrases a paraphrase may use, each with its
  human count: denoting verbs the lexicon attests for the action, and lexicon nouns that
  people use for the type often enough, that name no other thing
  (:data:`~.vocab.WRONG_NAMES`) and that the noun index resolves back to it.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.kb.vocab import OBJECT_TYPES, PICKUPABLE, RECEPTACLES
from emtp_bench.scenes.fixtures import fixture_of
from emtp_bench.tasks.language.parser_words import EXTRA_NAMES, EXTRA_STATES, EXTRA_VERBS
from emtp_bench.tasks.language.vocab import (
    ACTION_VERBS,
    ALTERNATE_NAMES,
    APPLIANCE_VERBS,
    ATTESTED_MIN_COUNT,
    ATTESTED_NAMES,
    CLASS_WORDS,
    NOT_A_NAME,
    NOT_NAMES_OF,
    PIECE_WORDS,
    PLACE_VERBS,
    PUT_AWAY_VERBS,
    SPATIAL_WORDS,
    STATE_ADJECTIVES,
    STATE_SYNONYMS,
    THROW_VERBS,
    VERB_SYNONYMS,
    WRONG_NAMES,
    gerund,
    participle,
)
from emtp_bench.tasks.spec import noun_of

NAME_WEIGHT = 50  # a type's own name outweighs a phrase seen fewer times for another type
INDEX_MIN_SHARE = 0.2  # P(type | phrase) a lexicon row needs to enter the noun index
GROUNDED_MIN_SHARE = 0.02  # P(type | phrase) a row needs to name the type in a given scene
GROUNDED_MIN_COUNT = 3
VERB_MIN_SHARE = 0.3  # P(action | phrase) a verb needs to enter a paraphrase pool
VERB_MIN_COUNT = 5
NOUN_MIN_SHARE = 0.6  # P(type | phrase) a noun needs to enter a paraphrase pool
NOUN_MIN_KEY_SHARE = 0.02  # P(phrase | type): rare names for a type are left out
NOUN_MIN_COUNT = 10

ROLE_TYPES: dict[str, frozenset[str]] = {
    "object": PICKUPABLE,
    "receptacle": RECEPTACLES,
    "any": OBJECT_TYPES,
}


@dataclass(frozen=True)
class Word:
    """A phrase a paraphrase may use for a slot, with its weight and where it came from."""

    phrase: str
    count: int
    source: str  # "lexicon", "name" or "wordnet"


def type_names(object_type: str) -> tuple[str, ...]:
    """The names a type goes by without the lexicon: ``noun_of``, its lower-cased name and
    its documented specific names (``Knife``: "kitchen knife")."""
    noun = noun_of(object_type).lower()
    names = (
        noun,
        noun.replace(" ", ""),
        object_type.lower(),
        *ALTERNATE_NAMES.get(object_type, ()),
    )
    return tuple(dict.fromkeys(names))


class LanguageLexicon:
    """Verb map, noun index and paraphrase pools of one knowledge base."""

    def __init__(self, kb: KnowledgeBase):
        self.kb = kb
        lex = kb.tables["lexicon"]
        self._lex_counts: dict[tuple[str, str, str], int] = {}
        self._lex_shares: dict[tuple[str, str, str], tuple[float, float]] = {}
        for row in lex.itertuples(index=False):
            key = (row.kind, row.key, row.phrase)
            self._lex_counts[key] = int(row.count)
            self._lex_shares[key] = (float(row.share_of_key), float(row.share_of_phrase))
        self._nouns: dict[tuple[str, str], tuple[Word, ...]] = {}  # :meth:`nouns`, memoised
        self.verb_actions: dict[str, str] = {}
        for action, phrases in ACTION_VERBS.items():
            for phrase in phrases:
                self.verb_actions.setdefault(phrase, action)
        for phrase, (action, _source) in (*VERB_SYNONYMS.items(), *EXTRA_VERBS.items()):
            self.verb_actions.setdefault(phrase, action)
        self.verb_heads = frozenset(p.split()[0] for p in self.verb_actions)
        self.state_actions: dict[str, str] = dict(STATE_ADJECTIVES)
        for word, (action, _source) in (*STATE_SYNONYMS.items(), *EXTRA_STATES.items()):
            self.state_actions.setdefault(word, action)
        for action in ("heat", "cool", "clean"):
            for phrase in ACTION_VERBS[action]:
                if " " not in phrase:
                    self.state_actions.setdefault(participle(phrase), action)
        #: -ing forms of the process verbs: what an object needs ("it needs washing")
        self.gerunds: dict[str, str] = {
            gerund(phrase): action
            for action in ("heat", "cool", "clean")
            for phrase in ACTION_VERBS[action]
            if " " not in phrase
        }
        self._index: dict[str, dict[str, int]] = {}
        for (kind, key, phrase), (_share_key, share_phrase) in self._lex_shares.items():
            if (phrase, key) in NOT_NAMES_OF:  # a part, a neighbour, a look-alike's name
                continue
            if kind == "object" and share_phrase >= INDEX_MIN_SHARE and key in OBJECT_TYPES:
                self._index.setdefault(phrase, {})[key] = self._lex_counts[(kind, key, phrase)]
        self._names: dict[str, set[str]] = {}
        for object_type in sorted(OBJECT_TYPES):
            for name in type_names(object_type):
                weights = self._index.setdefault(name, {})
                weights[object_type] = max(weights.get(object_type, 0), NAME_WEIGHT)
                self._names.setdefault(name, set()).add(object_type)
        for name, (object_type, _source) in EXTRA_NAMES.items():  # names the lexicon lacks
            self._index.setdefault(name, {}).setdefault(object_type, NAME_WEIGHT)
        self.max_phrase_words = max(len(p.split()) for p in self._index)
        self.known_phrases = frozenset(self._index)
        # every type a phrase is used for often enough: the choices a scene narrows down
        self._grounded: dict[str, dict[str, int]] = {}
        for (kind, key, phrase), (_share_key, share_phrase) in self._lex_shares.items():
            count = self._lex_counts[(kind, key, phrase)]
            usable = share_phrase >= GROUNDED_MIN_SHARE and count >= GROUNDED_MIN_COUNT
            usable = usable and (phrase, key) not in NOT_NAMES_OF
            if kind == "object" and key in OBJECT_TYPES and usable:
                self._grounded.setdefault(phrase, {})[key] = count
        for word, types in CLASS_WORDS.items():
            for object_type in types:
                self._grounded.setdefault(word, {}).setdefault(object_type, 1)

    # lookups --------------------------------------------------------------------------------
    def verb_action(self, phrase: str) -> str | None:
        """The action a verb phrase names (``warm up`` -> heat), or None."""
        return self.verb_actions.get(phrase)

    def state_action(self, word: str) -> str | None:
        """The action a state word reports (``chilled`` -> cool), or None."""
        return self.state_actions.get(word)

    def noun_candidates(self, phrase: str, role: str = "any") -> dict[str, int]:
        """Types a noun phrase may name in ``role`` (object / receptacle / any), with weights."""
        allowed = ROLE_TYPES[role]
        return {t: w for t, w in self._index.get(phrase, {}).items() if t in allowed}

    def resolve_noun(self, phrase: str, role: str = "any") -> str | None:
        """The heaviest type a noun phrase names in ``role``, or None.

        Ties go to the type the phrase is a name of ("salt shaker" -> SaltShaker), then
        alphabetically."""
        candidates = self.noun_candidates(phrase, role)
        if not candidates:
            return None
        named = self._names.get(phrase, set())
        return min(candidates, key=lambda t: (-candidates[t], t not in named, t))

    def resolve_in_scene(self, phrase: str, role: str, scene: frozenset[str] | None) -> str | None:
        """:meth:`resolve_noun` given the types present in a scene (None: no scene).

        The heaviest type of the noun index that is present wins; when none is, the
        heaviest present type people used the phrase for (at least GROUNDED_MIN_COUNT times
        and GROUNDED_MIN_SHARE of its uses) or that the phrase's class word covers ("table"
        in a bedroom with a side table and no dining table is the side table; "TV stand"
        where only a Dresser stands is the dresser). A phrase that names no present type
        keeps its scene-free reading. A receptacle phrase the index lacks may still name
        a present type through the lexicon or its class word ("the dispenser" where a
        toilet paper hanger hangs)."""
        best = self.resolve_noun(phrase, role)
        if scene is None or best in scene or (best is None and role != "receptacle"):
            return best  # a place the index lacks may still be a class word's ("dispenser")
        allowed = ROLE_TYPES[role]
        for table in (self._index, self._grounded):
            weights = {
                t: w for t, w in table.get(phrase, {}).items() if t in allowed and t in scene
            }
            if weights:
                return min(weights, key=lambda t: (-weights[t], t))
        return best

    def object_rows(self) -> list[tuple[str, str, int, float]]:
        """``(phrase, type, count, share_of_phrase)`` of every object row of the lexicon."""
        return [
            (phrase, key, self._lex_counts[(kind, key, phrase)], share_phrase)
            for (kind, key, phrase), (_share_key, share_phrase) in self._lex_shares.items()
            if kind == "object"
        ]

    # paraphrase pools -----------------------------------------------------------------------
    def action_count(self, action: str, phrase: str) -> int:
        return self._lex_counts.get(("action", action, phrase), 0)

    def _attested(self, action: str, phrases: tuple[str, ...]) -> list[Word]:
        kept = {w for w, _n in self.kb.words_for(action, VERB_MIN_SHARE, VERB_MIN_COUNT)}
        kept -= APPLIANCE_VERBS
        words = [Word(p, self.action_count(action, p), "lexicon") for p in phrases if p in kept]
        return sorted(words, key=lambda w: (-w.count, w.phrase))

    def verbs(self, action: str) -> list[Word]:
        """Verb phrases for the {verb} slot of ``action``, most used first.

        heat/cool/clean: the denoting verbs the lexicon attests, except those naming an
        appliance ("microwave", "refrigerate" would say the implicit receptacle).
        put: the attested "put away" phrases (the receptacle stays implicit).
        throw: the attested complete throw phrases ("throw away", "trash").
        """
        if action == "put":
            return self._attested("put", PUT_AWAY_VERBS)
        if action == "throw":
            return self._attested("throw", THROW_VERBS)
        return self._attested(action, ACTION_VERBS[action])

    def place_verbs(self) -> list[Word]:
        """Verb phrases for the {put_verb} slot (the explicit put of Type III)."""
        return self._attested("put", PLACE_VERBS)

    def nouns(self, object_type: str, role: str = "object") -> list[Word]:
        """:meth:`nouns_of` (a fresh list, computed once per type and role)."""
        key = (object_type, role)
        found = self._nouns.get(key)
        if found is None:
            found = self._nouns[key] = tuple(self.nouns_of(object_type, role))
        return list(found)

    def nouns_of(self, object_type: str, role: str = "object") -> list[Word]:
        """Noun phrases for a type, most used first: its name and well-attested lexicon names.

        A lexicon phrase is kept when people use it for the type at least NOUN_MIN_COUNT
        times and in NOUN_MIN_KEY_SHARE of the type's mentions, when the phrase mostly names
        this type (share_of_phrase >= NOUN_MIN_SHARE), when it is no partitive, mass noun or
        place word nor a name of another thing (``WRONG_NAMES``: "cabbage" for Lettuce), and
        when the noun index resolves it back to the type in ``role`` (or the other type of
        its fixture: "bathtub" reads as Bathtub, one fixture with BathtubBasin).
        """
        words: dict[str, Word] = {}
        name = noun_of(object_type)  # keeps "TV stand" and "CD" capitalised
        name_count = self._lex_counts.get(("object", object_type, name.lower()), 0)
        name_word = Word(name, max(name_count, NOUN_MIN_COUNT), "name")
        if fixture_of(self.resolve_noun(name.lower(), role) or "") == fixture_of(object_type):
            words[name] = name_word
        for (kind, key, phrase), (share_key, share_phrase) in self._lex_shares.items():
            if kind != "object" or key != object_type or phrase == name.lower():
                continue
            count = self._lex_counts[(kind, key, phrase)]
            if count < NOUN_MIN_COUNT or share_key < NOUN_MIN_KEY_SHARE:
                continue
            if share_phrase < NOUN_MIN_SHARE or not nameable(phrase):
                continue
            if phrase in WRONG_NAMES.get(object_type, ()):
                continue
            if fixture_of(self.resolve_noun(phrase, role) or "") != fixture_of(object_type):
                continue
            words[phrase] = Word(phrase, count, "lexicon")
        for phrase in ATTESTED_NAMES.get(object_type, ()):
            count = self._lex_counts.get(("object", object_type, phrase), 0)
            resolved = fixture_of(self.resolve_noun(phrase, role) or "")
            if count >= ATTESTED_MIN_COUNT and resolved == fixture_of(object_type):
                words.setdefault(phrase, Word(phrase, count, "lexicon"))
        if not words:  # the name at least, even if it reads as another type
            words[name] = name_word
        return sorted(words.values(), key=lambda w: (-w.count, w.phrase))


def nameable(phrase: str) -> bool:
    """Whether a lexicon phrase can stand for a type: not a partitive, mass or place word."""
    parts = phrase.split()
    return (
        phrase not in NOT_A_NAME
        and not set(parts) & PIECE_WORDS
        and parts[-1] not in (SPATIAL_WORDS)
    )


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def language_lexicon(kb: KnowledgeBase) -> LanguageLexicon:
    """The (cached) :class:`LanguageLexicon` of ``kb``."""
    lexicon = _CACHE.get(kb)
    if lexicon is None:
        lexicon = LanguageLexicon(kb)
        _CACHE[kb] = lexicon
    return lexicon
