"""Instruction language: templates, parser, paraphrases, diversity and the CLI command."""

from __future__ import annotations

import re

import pytest
from click.testing import CliRunner

from emtp_bench.cli.paraphrase import paraphrase_command
from emtp_bench.errors import EmtpError
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.tasks.language.diversity import diversity, words_of
from emtp_bench.tasks.language.evaluate import kb_specs
from emtp_bench.tasks.language.grammar import grammar_problems
from emtp_bench.tasks.language.lexicon import language_lexicon
from emtp_bench.tasks.language.paraphrase import (
    FIRST_THEN_FRAMES,
    MODIFIER_FRAMES,
    MODIFIER_WORDS,
    NEED_FRAMES,
    OPENERS,
    PATTERNS,
    POLITE_FRAMES,
    QUESTION_FRAMES,
    REQUEST_FRAMES,
    SITUATION_FRAMES,
    STATE_FRAMES,
    STATE_FRAMES_III,
    Paraphraser,
    expected_parse,
    paraphrase,
    roundtrip_reason,
)
from emtp_bench.tasks.language.parser import InstructionParser, ParsedInstruction
from emtp_bench.tasks.language.reading import spec_from_parse
from emtp_bench.tasks.language.templates import (
    ACTIONS_BY_TYPE,
    SLOTS,
    TEMPLATES,
    Template,
    TemplateError,
    templates_for,
)
from emtp_bench.tasks.language.vocab import participle, preposition_for
from emtp_bench.tasks.language.wordnet import synonym_source, wordnet_status
from emtp_bench.tasks.spec import TaskSpec, noun_of


@pytest.fixture(scope="module")
def kb() -> KnowledgeBase:
    return KnowledgeBase.bundled()


@pytest.fixture(scope="module")
def parser(kb) -> InstructionParser:
    return InstructionParser(kb)


@pytest.fixture(scope="module")
def paraphraser(kb, parser) -> Paraphraser:
    return Paraphraser(kb, parser=parser, wordnet="off")


BREAD_III = TaskSpec("III", "heat", ("Bread",), "Microwave", "CounterTop")
SPECS = [
    TaskSpec("I", "heat", ("Bread",), "Microwave"),
    TaskSpec("I", "put", ("Book",), "Shelf"),
    TaskSpec("I", "throw", ("Apple",), "GarbageCan"),
    TaskSpec("II", "cool", ("Tomato", "Apple"), "Fridge"),
    TaskSpec("II", "clean", ("Mug", "Plate"), "SinkBasin"),
    BREAD_III,
    TaskSpec("III", "clean", ("Apple",), "SinkBasin", "Fridge"),
]


# templates ----------------------------------------------------------------------------------
def test_every_type_and_action_has_three_templates():
    for task_type, actions in ACTIONS_BY_TYPE.items():
        for action in actions:
            templates = templates_for(task_type, action)
            assert len(templates) >= 3
            for template in templates:
                assert set(template.slots) <= set(SLOTS)
    assert "receptacle" not in SLOTS  # the implicit receptacle can never be said


def test_unknown_slot_is_a_clear_error():
    with pytest.raises(TemplateError) as info:
        Template("x", "I", "heat", "{verb} {object} in {receptacle}.")
    message = str(info.value)
    assert "{receptacle}" in message and "known slots" in message
    assert all("{" + slot + "}" in message for slot in SLOTS)
    assert isinstance(info.value, EmtpError)


def test_missing_slot_and_unknown_pair_are_errors():
    with pytest.raises(TemplateError, match="needs the slots"):
        Template("x", "III", "heat", "{verb} {object}.")
    with pytest.raises(TemplateError, match="no templates"):
        templates_for("III", "put")
    template = TEMPLATES[("I", "heat")][0]
    with pytest.raises(TemplateError, match="no value"):
        template.render({"verb": "heat"})
    assert template.render({"verb": "warm up", "object": "the bread"}) == "Warm up the bread."


def test_inflection_and_prepositions():
    assert participle("heat") == "heated"
    assert participle("warm up") == "warmed up"
    assert participle("throw away") == "thrown away"
    assert participle("store") == "stored"
    assert participle("put away") == "put away"
    assert preposition_for("Fridge") == "in"
    assert preposition_for("CounterTop") == "on"


# lexicon pools ------------------------------------------------------------------------------
def test_paraphrase_words_are_attested_and_denote(kb):
    lexicon = language_lexicon(kb)
    heat = {w.phrase: w for w in lexicon.verbs("heat")}
    assert {"heat", "cook", "warm up"} <= set(heat)
    assert not {"open", "take out", "turn on", "remove"} & set(heat)
    assert "microwave" not in heat  # it would name the implicit receptacle
    assert all(w.count >= 5 and w.source == "lexicon" for w in heat.values())
    counter = {w.phrase for w in lexicon.nouns("CounterTop", "receptacle")}
    assert "counter" in counter and "toaster" not in counter
    assert {w.phrase for w in lexicon.nouns("Fridge", "receptacle")} >= {"fridge", "refrigerator"}
    assert {w.phrase for w in lexicon.verbs("throw")} <= {"throw away", "throw out", "trash"}


# parser -------------------------------------------------------------------------------------
PARSES = [
    ("Heat the bread.", ("heat",), ("Bread",), ()),
    ("Warm the bread up.", ("heat",), ("Bread",), ()),
    ("Put the book away.", ("put",), ("Book",), ()),
    ("Put away the book.", ("put",), ("Book",), ()),
    ("Throw away the apple.", ("throw",), ("Apple",), ()),
    ("Trash the apple.", ("throw",), ("Apple",), ()),
    ("Discard the apple.", ("throw",), ("Apple",), ()),
    ("Heat the tomato and the bread.", ("heat",), ("Tomato", "Bread"), ()),
    ("Chill the tomato and chill the bread.", ("cool",), ("Tomato", "Bread"), ()),
    (
        "Heat the bread and put it on the countertop.",
        ("heat", "put"),
        ("Bread",),
        ("CounterTop",),
    ),
    ("I need the bread heated.", ("heat",), ("Bread",), ()),
    ("I need the apple washed and put in the fridge.", ("clean", "put"), ("Apple",), ("Fridge",)),
    ("First cool the apple, then put it in the fridge.", ("cool", "put"), ("Apple",), ("Fridge",)),
    ("Could you rinse the mug?", ("clean",), ("Mug",), ()),
    ("Put a heated apple on the table.", ("heat", "put"), ("Apple",), ("DiningTable",)),
    ("Move the pen to the desk.", ("put",), ("Pen",), ("Desk",)),
    ("Move the pen.", (), ("Pen",), ()),
    ("Open the fridge.", (), (), ()),
    ("Put two apples on the table.", ("put",), ("Apple", "Apple"), ("DiningTable",)),
    ("Place a slice of bread in the fridge.", ("put",), ("Bread",), ("Fridge",)),
    ("Put a bar of soap on the back of the toilet.", ("put",), ("SoapBar",), ("Toilet",)),
    ("Move the watch from the table to the safe.", ("put",), ("Watch",), ("Safe",)),
    ("Put the mug in the cabinet next to the fridge.", ("put",), ("Mug",), ("Cabinet",)),
    ("Place two vases on the kitchen shelf.", ("put",), ("Vase", "Vase"), ("Shelf",)),
    (
        "Warm up the cup on the coffee maker.",
        ("heat", "put"),
        ("Cup",),
        ("CoffeeMachine",),
    ),
]


@pytest.mark.parametrize(("text", "actions", "objects", "receptacles"), PARSES)
def test_parser_rules(parser, text, actions, objects, receptacles):
    parsed = parser.parse(text)
    assert parsed == ParsedInstruction(actions, objects, receptacles), text


def test_parse_many_matches_parse_and_garbage_can_reads_as_throw(parser):
    texts = [t for t, *_ in PARSES]
    assert parser.parse_many(texts) == [parser.parse(t) for t in texts]
    parsed = parser.parse("Put the apple in the trash can.")
    assert parsed.actions == ("put",) and parsed.destination == "GarbageCan"
    assert parsed.canonical_actions() == ("throw",)


def test_parses_are_remembered_per_text_and_scene(kb, parser):
    texts = [t for t, *_ in PARSES]
    scene = ["Apple", "Fridge", "CounterTop", "Sink"]
    fresh = InstructionParser(kb, nlp=parser.nlp)
    first = fresh.parse_many(texts + texts[:3])
    assert first == fresh.parse_many(texts + texts[:3])
    assert first[len(texts) :] == first[:3]
    in_scene = [fresh.parse(t, scene) for t in texts]
    other = InstructionParser(kb, nlp=parser.nlp)
    assert in_scene == [other.parse(t, scene) for t in texts]
    assert first[: len(texts)] == [other.parse(t) for t in texts]
    assert len(fresh._parses) == 2 * len(set(texts))  # keyed by the scene too


# paraphrases --------------------------------------------------------------------------------
def test_paraphrases_are_deterministic_and_faithful(paraphraser, parser):
    first = paraphraser.paraphrase_many(SPECS, n=6, seed=0)
    again = paraphraser.paraphrase_many(SPECS, n=6, seed=0)
    assert [r.paraphrases for r in first] == [r.paraphrases for r in again]
    alone = paraphraser.paraphrase(SPECS[3], n=6, seed=0)
    assert alone.paraphrases == first[3].paraphrases  # independent of the batch
    other = paraphraser.paraphrase_many(SPECS, n=6, seed=1)
    assert [r.texts for r in other] != [r.texts for r in first]
    for result in first:
        spec = result.spec
        assert len(result) == 6
        assert len(set(result.texts)) == 6
        for p, parsed in zip(result, parser.parse_many(result.texts), strict=True):
            assert roundtrip_reason(spec, parsed) is None, p.text
            assert noun_of(spec.receptacle).lower() not in p.text.lower(), p.text
        assert sum(result.discarded.values()) == result.candidates - len(result)


def _frame_pattern(frames, end: str = "") -> re.Pattern:
    """A regex matching a sentence of any of ``frames`` (each slot: one or more words),
    then ``end``."""
    parts = [re.sub(r"\\\{[A-Za-z]+\\\}", ".+", re.escape(f)) + end for f in frames]
    opener = "|".join(re.escape(o) for o in OPENERS)  # an opening word may come first
    return re.compile(f"(?:(?:{opener}) )?(?:" + "|".join(parts) + ")", re.IGNORECASE)


def _sentence_frames() -> dict[str, re.Pattern]:
    request = [r.rstrip(".?") for r in REQUEST_FRAMES]
    situation = [
        f"{state} {r}" for frames in SITUATION_FRAMES.values() for state in frames for r in request
    ]
    return {
        "polite": _frame_pattern(POLITE_FRAMES),
        "need": _frame_pattern(NEED_FRAMES),
        "question": _frame_pattern(QUESTION_FRAMES),
        "state": _frame_pattern(STATE_FRAMES + STATE_FRAMES_III),
        "situation": _frame_pattern(situation, "[.?]"),
        "first_then": _frame_pattern(FIRST_THEN_FRAMES),
        "modifier": _frame_pattern(MODIFIER_FRAMES),
    }


def test_patterns_cover_the_sentence_kinds(paraphraser):
    result = paraphraser.paraphrase(BREAD_III, n=40, seed=0)
    patterns = {p.pattern.split("+")[0] for p in result}
    assert patterns == set(PATTERNS["III"])
    assert any(p.pattern.endswith("+pronoun") and " it " in p.text for p in result)
    frames = _sentence_frames()
    for p in result:
        lower = p.text.lower()
        kind = p.pattern.split("+")[0]
        if kind in frames:  # every sentence is one of its pattern's frames
            assert frames[kind].fullmatch(p.text), p.text
        if kind == "question":
            assert p.text.endswith("?"), p.text
        if kind == "state":
            assert any(w in lower for w in ("warm", "hot")), p.text
        if kind == "situation":  # how the bread is, then the request
            assert any(w in lower for w in ("cold", "chilly")) and " it " in p.text, p.text
        if kind == "modifier":  # "put a heated bread ..." never: bread takes "the"
            assert re.search(r"\bthe (heated|cooked|warm|hot|warmed) bread\b", lower), p.text
    verbs = {s.phrase for p in result for s in p.substitutions if s.slot == "verb"}
    assert len(verbs) >= 2
    simple = paraphraser.paraphrase(TaskSpec("I", "put", ("Book",), "Shelf"), n=10, seed=0)
    assert {"first_then", "modifier"}.isdisjoint({p.pattern for p in simple})


def test_new_sentence_patterns_parse_back(paraphraser, parser):
    """Each frame of each pattern, forced on tasks of every type, reads back to its task in
    at least 90 % of candidates, and every kept one is faithful."""
    import numpy as np

    specs = [*SPECS, TaskSpec("III", "cool", ("Apple",), "Fridge", "DiningTable")]
    lengths = {
        "polite": len(POLITE_FRAMES),
        "need": len(NEED_FRAMES),
        "question": len(QUESTION_FRAMES),
        "state": len(STATE_FRAMES),
        "first_then": len(FIRST_THEN_FRAMES),
        "modifier": len(MODIFIER_FRAMES),
    }
    cands = []
    for spec in specs:
        rng = np.random.default_rng(7)
        for pattern, count in lengths.items():
            if pattern not in PATTERNS[spec.task_type]:
                continue
            for frame in range(count):
                cand = paraphraser._draw(spec, rng)
                cand.pattern, cand.frame = pattern, frame
                cands.append((spec, cand))
    paraphraser._realise([c for _s, c in cands])
    parses = parser.parse_many([c.text or "" for _s, c in cands])
    failed = [
        (c.pattern, c.text)
        for (spec, c), parsed in zip(cands, parses, strict=True)
        if c.text is None or roundtrip_reason(spec, parsed) is not None
    ]
    assert len(failed) <= 0.1 * len(cands), failed


def test_failed_round_trips_are_discarded_and_counted(kb, parser):
    class Deaf(InstructionParser):
        def parse_many(self, texts, batch_size=256):
            return [ParsedInstruction((), (), ()) for _ in texts]

    deaf = Deaf.__new__(Deaf)
    deaf.__dict__.update(parser.__dict__)
    result = Paraphraser(kb, parser=deaf, wordnet="off").paraphrase(SPECS[0], n=3, seed=0)
    assert len(result) == 0
    assert result.candidates > 0
    assert (
        result.discarded["roundtrip_action"]
        + result.discarded["duplicate"]
        + (result.discarded["unanalysable"])
        == result.candidates
    )
    assert all(reason != "duplicate" for _text, reason in result.rejected)


def test_roundtrip_reason_names_the_field():
    spec = BREAD_III
    assert roundtrip_reason(spec, expected_parse(spec)) is None
    wrong = ParsedInstruction(("heat", "put"), ("Bread",), ())
    assert roundtrip_reason(spec, wrong) == "roundtrip_receptacle"
    assert roundtrip_reason(spec, ParsedInstruction(("heat",), ("Bread",), ())) == (
        "roundtrip_action"
    )


def test_template_sentences_parse_back(kb, parser):
    specs = kb_specs(kb)[::3]
    parses = parser.parse_many([s.template_sentence() for s in specs])
    assert all(roundtrip_reason(s, p) is None for s, p in zip(specs, parses, strict=True))


def test_roundtrip_over_kb_tasks(kb, paraphraser):
    specs = kb_specs(kb)[::8]
    results = paraphraser.paraphrase_many(specs, n=3, seed=0)
    candidates = sum(r.candidates for r in results)
    failed = sum(
        sum(k for reason, k in r.discarded.items() if reason != "duplicate") for r in results
    )
    assert all(len(r) == 3 for r in results)
    assert failed / candidates < 0.05


def test_module_level_paraphrase(kb):
    result = paraphrase(SPECS[0], kb, n=2, seed=4, wordnet="off")
    assert len(result) == 2 and result[0].text


# WordNet ------------------------------------------------------------------------------------
def test_wordnet_is_detected_without_downloading():
    status = wordnet_status()
    assert isinstance(status.available, bool) and status.message
    if not status.available:
        assert "not installed" in status.message or "NLTK" in status.message
        assert synonym_source("auto") is None
        with pytest.raises(EmtpError, match="WordNet"):
            synonym_source("on")
    with pytest.raises(EmtpError, match="mode"):
        synonym_source("maybe")


def test_wordnet_synonyms_join_only_when_the_parser_knows_them(kb, parser):
    class FakeWordNet:
        def synonyms(self, word: str, pos: str) -> tuple[str, ...]:
            table = {("heat", "verb"): ("reheat", "ignite", "microwave"), ("bread", "noun"): ()}
            return table.get((word, pos), ())

    p = Paraphraser(kb, parser=parser, wordnet=FakeWordNet())
    pool = {w.phrase: w.source for w in p.pool("verb", "heat")}
    assert pool["reheat"] == "wordnet"
    assert "ignite" not in pool and "microwave" not in pool


# diversity ----------------------------------------------------------------------------------
def test_diversity_figures():
    groups = {"a": ["Put the book away.", "Put the book away."], "b": ["Heat the bread."]}
    d = diversity(groups)
    assert d.tasks == 2 and d.sentences == 3 and d.tokens == 11
    assert d.distinct_words == 6  # put the book away heat bread
    assert d.distinct_2 == pytest.approx(5 / 8)  # put-the the-book book-away heat-the the-bread
    assert d.mean_per_task == pytest.approx(1.0)
    assert words_of("Don't heat it!") == ["don't", "heat", "it"]
    assert diversity([]).distinct_2 == 0.0


# reading a task and the CLI -----------------------------------------------------------------
def test_spec_from_parse(kb, parser):
    read = spec_from_parse(parser.parse("Heat the bread and put it on the countertop."), kb)
    assert read.spec.task_type == "III" and read.spec.put_receptacle == "CounterTop"
    assert read.spec.receptacle == kb.ranked_receptacles("heat", "Bread")[0].receptacle
    two = spec_from_parse(parser.parse("Put away the book and the pen."), kb).spec
    assert two.task_type == "II" and two.objects == ("Book", "Pen")
    with pytest.raises(EmtpError, match="no action verb"):
        spec_from_parse(parser.parse("Open the fridge."), kb, "Open the fridge.")


def test_cli_prints_parse_paraphrases_and_discards():
    runner = CliRunner()
    result = runner.invoke(
        paraphrase_command, ["Heat the bread and put it on the countertop", "--n", "4"]
    )
    assert result.exit_code == 0, result.output
    out = result.output
    assert "Parse: actions heat, put; objects Bread; explicit receptacles CounterTop" in out
    assert "Type III" in out and "Discarded:" in out and "WordNet" in out
    assert out.count("│") >= 4 * 3
    again = runner.invoke(
        paraphrase_command, ["Heat the bread and put it on the countertop", "--n", "4"]
    )
    assert again.output == out
    bad = runner.invoke(paraphrase_command, ["Open the door"])
    assert bad.exit_code != 0 and isinstance(bad.exception, EmtpError)


def test_the_same_task_in_two_scenes_is_said_in_other_words(paraphraser):
    """A task's stream is keyed by its scene's types too: the same task in two scenes (or at
    two mask levels) gets other sentences; the same task and scene always the same."""
    kitchen = frozenset({"Bread", "Microwave", "CounterTop", "Fridge", "SinkBasin"})
    other = kitchen | {"Toaster"}
    a = paraphraser.paraphrase(BREAD_III, n=5, seed=0, scene_types=kitchen).texts
    again = paraphraser.paraphrase(BREAD_III, n=5, seed=0, scene_types=kitchen).texts
    b = paraphraser.paraphrase(BREAD_III, n=5, seed=0, scene_types=other).texts
    assert a == again
    assert a != b


def test_modifier_sentences_say_the_process_before_the_noun(paraphraser, parser):
    """ "Put a heated apple on the table": "a"/"an" by the modifier's sound, "the" for a
    mass noun, no "cooked" for what is not food; each reads back to its task."""
    import numpy as np

    cases = [
        (TaskSpec("III", "heat", ("Apple",), "Microwave", "DiningTable"), "heat"),
        (TaskSpec("III", "heat", ("Mug",), "Microwave", "CounterTop"), "heat"),
        (TaskSpec("III", "heat", ("Bread",), "Microwave", "CounterTop"), "heat"),
        (TaskSpec("III", "cool", ("Tomato",), "Fridge", "CounterTop"), "cool"),
        (TaskSpec("III", "clean", ("Plate",), "SinkBasin", "Cabinet"), "clean"),
    ]
    cands = []
    for spec, _action in cases:
        rng = np.random.default_rng(3)
        for _ in range(12):
            cand = paraphraser._draw(spec, rng)
            cand.pattern = "modifier"
            cands.append((spec, cand))
    paraphraser._realise([c for _s, c in cands])
    parses = parser.parse_many([c.text for _s, c in cands])
    words = {w for ws in MODIFIER_WORDS.values() for w, _n in ws}
    kept = 0
    for (spec, cand), parsed in zip(cands, parses, strict=True):
        lower = cand.text.lower()
        said = re.search(
            r"\b(a|an|the) (\w+) (?:\w+ )?" + r"(?:apple|mug|cup|bread|tomato|plate)", lower
        )
        assert said and said.group(2) in words, cand.text
        if said.group(1) != "the":
            assert said.group(1) == ("an" if said.group(2)[0] in "aeiou" else "a"), cand.text
        if spec.objects == ("Bread",):
            assert said.group(1) == "the", cand.text
        if spec.objects == ("Mug",):
            assert "cooked" not in lower, cand.text
        assert grammar_problems(cand.text) == [], cand.text
        kept += roundtrip_reason(spec, parsed) is None
    assert kept >= 0.9 * len(cands)


def test_openers_and_adverbs_keep_case_and_place():
    from emtp_bench.tasks.language.paraphrase import _open

    assert _open("Heat the bread.", "Okay,") == "Okay, heat the bread."
    assert _open("I'd like the bread warm.", "So,") == "So, I'd like the bread warm."
    assert _open("Heat the bread.", "Hello!") == "Hello! Heat the bread."
    assert _open("Oh no, the bread is cold. Heat it.", "Now,").startswith("Oh no")


def test_adverbs_follow_the_object_and_its_particle(paraphraser, parser):
    import numpy as np

    spec = TaskSpec("I", "heat", ("Bread",), "Microwave")
    rng = np.random.default_rng(5)
    cands = []
    for _ in range(40):
        cand = paraphraser._draw(spec, rng)
        cand.pattern, cand.extra, cand.opener = "imperative", 0.01, 1.0
        cands.append(cand)
    paraphraser._realise(cands)
    texts = [c.text for c in cands if c.text]
    assert texts and all("thoroughly" in t for t in texts)
    for text in texts:  # "warm the bread up thoroughly", never "warm up thoroughly the bread"
        assert not re.search(r"\b(up|down|off) thoroughly the\b", text), text
        assert grammar_problems(text) == [], text
    parses = parser.parse_many(texts)
    assert sum(roundtrip_reason(spec, p) is None for p in parses) >= 0.9 * len(texts)
