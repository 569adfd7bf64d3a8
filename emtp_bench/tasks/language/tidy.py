"""Type IV ("tidy up") sentences: a list of 3 to 5 noun phrases and its sentence patterns.

A Type IV template holds the list in one slot, ``{objects}`` ("the book, the mug and the
pen"). spaCy's small model parses a long list unreliably (a conjunct hangs on the verb as
an adverbial, a third noun becomes an apposition), so the patterns of a Type IV candidate
are applied to its parts, the verb phrase and the list, instead of to the parse of the
filled template; the paraphraser still parses every sentence back (the round trip).

==============  ====================================================================
pattern         example
==============  ====================================================================
``imperative``  Put the book, the mug and the pen away. / Tidy up the book, the mug ...
``polite``      Could you tidy up the book, the mug and the pen? / Please tidy up: ...
``need``        I need the book, the mug and the pen put away.
``statement``   The book, the mug and the pen need putting away.
==============  ====================================================================
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from emtp_bench.tasks.language.vocab import gerund, participle, split_phrase

#: Tidy phrases a Type IV template may say itself; "clean up" also means wash, so a need
#: or statement sentence says the template's {verb} in its place.
TEMPLATE_PHRASES = ("tidy up", "clean up")
STATEMENT_FRAMES = ("{np} need {ing}.", "{np} need to be {ed}.", "{np} should be {ed}.")
#: the verbs of a need frame ("{NP} {has} to be {vp}") agreeing with a list
PLURAL = {"is": "are", "needs": "need", "has": "have", "gets": "get"}
COLON_FRAME = "Please {s}."  # "Could you tidy up: put ..." reads badly


def coordination(nouns: Sequence[str], oxford: bool = False, shared: bool = False) -> str:
    """The list of ``nouns`` with "the": "the book, the mug and the pen"; ``oxford`` puts a
    comma before "and", ``shared`` says "the" once ("the book, mug and pen")."""
    if len(nouns) < 2:
        raise ValueError("a list needs two nouns or more")
    phrases = [n if shared and i else f"the {n}" for i, n in enumerate(nouns)]
    head = ", ".join(phrases[:-1])
    return f"{head}{',' if oxford and len(phrases) > 2 else ''} and {phrases[-1]}"


def tidy_phrase(text: str, values: Mapping[str, str]) -> str:
    """The verb phrase of a Type IV template: its {verb}, else the tidy phrase it says
    ("tidy up"); for "clean up" the {verb}, as a need or a statement would read as washing."""
    lower = text.lower()
    if "{verb}" in text or "clean up" in lower:
        return values["verb"]
    return next(p for p in TEMPLATE_PHRASES if p in lower)


def says_verb(text: str, pattern: str) -> bool:
    """Whether a Type IV sentence of template ``text`` in ``pattern`` says the {verb}."""
    return "{verb}" in text or (pattern in ("need", "statement") and "clean up" in text.lower())


def imperative(text: str, values: Mapping[str, str], shift: bool) -> str:
    """The filled template; a particle moves after a pronoun ("put them away") always and
    after the list when ``shift`` ("put the book, the mug and the pen away")."""
    verb, particle = split_phrase(values["verb"]) if "verb" in values else ("", "")
    if particle:
        text = text.replace("{verb} them", f"{verb} them {particle}")
        if shift:
            text = text.replace("{verb} {objects}", f"{verb} {{objects}} {particle}")
    filled = text.format(**{k: v for k, v in values.items() if "{" + k + "}" in text})
    return filled[:1].upper() + filled[1:]


def tidy_sentence(
    text: str, values: Mapping[str, str], pattern: str, shift: bool, frame: str
) -> str:
    """A Type IV sentence of template ``text`` in ``pattern``; ``frame`` is the pattern's
    frame ("Could you {s}?", "I need {np} {vp}.", "{np} need {ing}.")."""
    if pattern == "imperative":
        return imperative(text, values, shift)
    if pattern == "polite":
        s = imperative(text, values, shift).rstrip(".")
        if ":" in s:
            frame = COLON_FRAME
        return frame.format(s=s[:1].lower() + s[1:], S=s)
    phrase = tidy_phrase(text, values)
    if pattern == "need":
        np = values["objects"]
        return frame.format(np=np, NP=np[:1].upper() + np[1:], vp=participle(phrase), **PLURAL)
    if pattern == "statement":
        np = values["objects"]
        sentence = frame.format(np=np, ing=gerund(phrase), ed=participle(phrase))
        return re.sub(r"\s+", " ", sentence[:1].upper() + sentence[1:])
    raise ValueError(f"unknown Type IV sentence pattern {pattern!r}")
