"""A grammar check of generated instructions: known-bad patterns and agreement rules.

:func:`grammar_problems` lists the rules a sentence breaks:

* ``doubled_word``: a word said twice in a row ("the the", "it it");
* ``doubled_phrase``: two words said twice in a row ("heat it for me for me");
* ``dangling_conjunction``: a clause ending in a joiner ("cool it and afterwards.");
* ``mass_article``: "a"/"an" before a mass noun (:data:`~.vocab.DEFINITE_ONLY`: "a bread",
  "a heated bread"; "a soap bottle" names a bottle and passes);
* ``article_sound``: "a" before a vowel letter or "an" before a consonant letter (names that
  break the letter rule, "a used mug", "an hour", are not generated);
* ``particle_after_pronoun``: a particle between a verb and its pronoun ("throw away it");
* ``agreement``: two things joined by "and" with a singular verb ("the apple and the egg
  needs", "... is", "... has", "... gets");
* ``lower_case_start``: a sentence starting in lower case;
* ``final_punctuation``: no final ".", "?" or "!";
* ``punctuation``: doubled or misplaced punctuation (",,", ",.", " ,", "?.");
* ``slot``: a template slot left unfilled ("{object}").

Each rule is a pattern over the text: the check needs no parser, so it runs over every
instruction of a build.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable

from emtp_bench.tasks.language.vocab import DEFINITE_ONLY

PARTICLES = "away|up|down|off|out|back"
#: nouns after a mass noun that make it a compound naming a count thing ("a soap bottle")
COMPOUND_HEADS = "|".join(
    """bottle bar dispenser container holder dish shaker can bin bag knife loaf slice glass
    head box""".split()
)
SINGULAR_VERBS = "is|has|needs|gets|was"
_VOWEL_SOUND = re.compile(r"\ba ([aeiou]\w*)", re.IGNORECASE)
_CONSONANT_SOUND = re.compile(r"\ban ([b-df-hj-np-tv-z]\w*)", re.IGNORECASE)
RULES: dict[str, re.Pattern] = {
    "doubled_word": re.compile(r"\b(\w+) \1\b", re.IGNORECASE),
    "doubled_phrase": re.compile(r"\b(\w+ \w+) \1\b", re.IGNORECASE),
    "dangling_conjunction": re.compile(r"\band(?: then| afterwards)?[.?!;]|\bthen[.?!;]", re.I),
    "mass_article": re.compile(
        rf"\ban? (?:\w+ )?(?:{'|'.join(sorted(w for w in DEFINITE_ONLY if ' ' not in w))})\b"
        rf"(?! (?:{COMPOUND_HEADS})\b)",
        re.IGNORECASE,
    ),
    "particle_after_pronoun": re.compile(rf"\b\w+ (?:{PARTICLES}) (?:it|them)\b", re.IGNORECASE),
    "agreement": re.compile(
        rf"\b(?:the|a|an) [\w ]+? and (?:the|a|an) [\w ]+? (?:{SINGULAR_VERBS})\b", re.IGNORECASE
    ),
    "punctuation": re.compile(r",,|,\.|\s[,.?!;]|\?\.|\.\.|;;"),
    "slot": re.compile(r"[{}]"),
}
#: words after "an" that start with a consonant letter and a vowel sound, and after "a"
#: that start with a vowel letter and a consonant sound
AN_EXCEPTIONS = frozenset(("hour", "honest"))
A_EXCEPTIONS = frozenset(("one", "used", "usb", "unit", "uniform"))


def grammar_problems(text: str) -> list[str]:
    """The names of the rules ``text`` breaks (empty when none), in :data:`RULES` order,
    then the article, case and final punctuation rules."""
    found = [name for name, pattern in RULES.items() if _breaks(name, pattern, text)]
    a_vowel = any(m.group(1).lower() not in A_EXCEPTIONS for m in _VOWEL_SOUND.finditer(text))
    an_consonant = any(
        m.group(1).lower() not in AN_EXCEPTIONS for m in _CONSONANT_SOUND.finditer(text)
    )
    if a_vowel or an_consonant:
        found.append("article_sound")
    stripped = text.strip()
    if stripped[:1].islower():
        found.append("lower_case_start")
    if stripped[-1:] not in (".", "?", "!"):
        found.append("final_punctuation")
    return found


def _breaks(name: str, pattern: re.Pattern, text: str) -> bool:
    if name != "agreement":
        return pattern.search(text) is not None
    # "both the apple and the egg need" is fine; "the apple and the egg needs" is not, but
    # "put the apple and the egg where it is" has no such subject: only a clause that the
    # pair opens (sentence start or after "make sure" / "that" / "once") counts
    for match in pattern.finditer(text):
        before = text[: match.start()].rstrip().lower()
        if not before or before.endswith(("both", "sure", "that", "once", ".", ";", "?")):
            return True
    return False


def grammar_report(texts: Iterable[str]) -> tuple[int, Counter]:
    """(sentences checked, problems by rule) over ``texts``."""
    counts: Counter = Counter()
    n = 0
    for text in texts:
        n += 1
        counts.update(grammar_problems(text))
    return n, counts
