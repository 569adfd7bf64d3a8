"""The parser on constructions people use beyond ALFRED's wording, one test per construction.

The cases are the committed labelled set ``tests/data/instructions.tsv`` (instructions
written for this project, not in ALFRED): state adjectives, phrasal verbs, compound nouns,
coordination, pronouns, nouns used as verbs, instructions of several sentences and places
(relative phrases, part words, "one of the", a place the small model parses as a verb). Rows
the parser is known to misread are strict expected failures, so a fix shows up as a
failing test.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.tasks.language.lexicon import language_lexicon
from emtp_bench.tasks.language.parser import InstructionParser
from emtp_bench.tasks.language.vocab import STATE_SYNONYMS, VERB_SYNONYMS

DATA = Path(__file__).parent / "data" / "instructions.tsv"

#: rows misread today, with why
KNOWN_MISREADS = {
    "The tomato has to be chilled and then go on the counter.": "'go on' is no put verb",
    "I need a clean cup on the dining table.": "a destination without a verb",
    "Throw away the paper towel roll.": "the lexicon reads 'paper towel roll' as ToiletPaper",
}


def labelled_rows() -> list[tuple[str, str, tuple[str, ...], tuple[str, ...], str | None]]:
    """(construction, text, actions, objects, destination) of every labelled instruction."""
    rows = []
    lines = [line for line in DATA.read_text().splitlines() if line and not line.startswith("#")]
    for line in lines[1:]:
        construction, text, actions, objects, destination = line.split("\t")
        rows.append(
            (
                construction,
                text,
                tuple(actions.split()),
                tuple(objects.split()),
                None if destination == "-" else destination,
            )
        )
    return rows


ROWS = labelled_rows()


@pytest.fixture(scope="module")
def parser() -> InstructionParser:
    return InstructionParser(KnowledgeBase.bundled())


def reading(parser: InstructionParser, text: str):
    parsed = parser.parse(text)
    return parsed.canonical_actions(), parsed.objects, parsed.destination


def cases(construction: str):
    return [
        pytest.param(
            text,
            (actions, objects, destination),
            id=text[:40],
            marks=[pytest.mark.xfail(strict=True, reason=KNOWN_MISREADS[text])]
            if text in KNOWN_MISREADS
            else [],
        )
        for kind, text, actions, objects, destination in ROWS
        if kind == construction
    ]


def test_the_labelled_set_covers_every_construction():
    kinds = {row[0] for row in ROWS}
    assert kinds == {
        "state_adjective",
        "phrasal_verb",
        "compound_noun",
        "coordination",
        "pronoun",
        "sentences",
        "noun_verb",
        "places",
    }
    assert len(ROWS) == 89
    assert set(KNOWN_MISREADS) <= {row[1] for row in ROWS}


@pytest.mark.parametrize(("text", "expected"), cases("state_adjective"))
def test_state_adjectives(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("phrasal_verb"))
def test_phrasal_verbs(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("compound_noun"))
def test_compound_nouns(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("coordination"))
def test_coordination(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("pronoun"))
def test_pronouns(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("noun_verb"))
def test_nouns_used_as_verbs(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("sentences"))
def test_every_sentence_is_read(parser, text, expected):
    assert reading(parser, text) == expected


@pytest.mark.parametrize(("text", "expected"), cases("places"))
def test_places(parser, text, expected):
    assert reading(parser, text) == expected


def test_a_thing_beside_a_fixture_goes_on_the_surface_a_scene_has(parser):
    text = "Put the knife next to the sink."
    assert parser.parse(text).destination == "CounterTop"
    kitchen = {"Knife", "SinkBasin", "Sink", "CounterTop"}
    assert parser.parse(text, scene_types=kitchen).destination == "CounterTop"
    # no counter in the scene: the relative phrase names no destination
    assert parser.parse(text, scene_types={"Knife", "SinkBasin", "Sink"}).destination is None
    # a process beside a fixture is done there, not a put on the counter
    assert parser.parse("Wash the fork by the sink.").canonical_actions() == ("clean",)
    # next to something that names no surface: no destination
    assert parser.parse("Put the watch on the floor by the bed.").destination is None


def test_rooms_floors_and_ordinals_name_no_destination(parser):
    parsed = parser.parse("Put a heated potato in the garbage can on the floor.")
    assert parsed.canonical_actions() == ("heat", "throw")
    assert parser.parse("Put the mug on the second from the bottom shelf.").destination == "Shelf"


def test_a_vessel_of_water_was_cleaned(parser):
    assert reading(parser, "Put a mug full of water in the coffee machine.") == (
        ("clean", "put"),
        ("Mug",),
        "CoffeeMachine",
    )
    assert reading(parser, "Put the bowl on the table.")[0] == ("put",)


def test_after_and_before_clauses_order_the_actions(parser):
    assert reading(parser, "Dispose of the egg after rinsing it off.")[0] == ("clean", "throw")
    assert reading(parser, "Before putting the apple on the table, heat it.")[0] == (
        "heat",
        "put",
    )
    # without a clause the order is the text's
    assert reading(parser, "Put the apple on the table and heat it.")[0][0] == "put"


def test_places_said_in_turn_are_each_a_put(parser):
    # the fridge first: the place of cooling, then the counter
    parsed = parser.parse("Take the glass from the table, to the fridge, to the sink.")
    assert (parsed.canonical_actions(), parsed.destination) == (("cool", "put"), "SinkBasin")
    # where the things are is no step ("the apples in the sink")
    parsed = parser.parse("Bring two apples in the sink to the counter.")
    assert (parsed.canonical_actions(), parsed.destination) == (("put",), "CounterTop")


def test_a_process_word_inside_the_object_phrase_is_a_state(parser):
    assert reading(parser, "Put the cooked piece of apple on the counter.")[0] == ("heat", "put")
    # a name that holds a process word is no state ("wash cloth")
    assert reading(parser, "Put the wash cloth on the counter.")[0] == ("put",)


def test_parts_and_neighbours_are_no_names_in_a_scene(parser):
    # "rack" was mined for the Fridge's racks: in a room with a shelf it is the shelf
    scene = {"Bowl", "Shelf", "Fridge"}
    assert parser.parse("Put the bowl on the rack.", scene_types=scene).destination == "Shelf"


def test_a_put_verb_finds_its_place_in_the_words_when_the_parse_loses_it(parser):
    parsed = parser.parse("put washed mug inside coffee maker")
    assert (parsed.canonical_actions(), parsed.destination) == (("clean", "put"), "CoffeeMachine")
    # a carrying verb does not: "take the apple from the fridge to eat" puts nothing
    assert parser.parse("Take the apple from the fridge to eat it.").actions == ()


def test_a_class_word_names_a_place_of_the_scene(parser):
    scene = {"ToiletPaper", "ToiletPaperHanger", "Toilet"}
    text = "Put the toilet paper on the dispenser."
    assert parser.parse(text, scene_types=scene).destination == "ToiletPaperHanger"
    assert parser.parse(text).destination is None  # without a scene "dispenser" is no place


def test_extra_carry_verbs_need_an_object(parser):
    assert reading(parser, "Stand the pillow on the chair.")[0] == ("put",)
    assert parser.parse("Stand at the counter.").actions == ()


def test_the_parser_word_lists_have_sources():
    from emtp_bench.kb.vocab import RECEPTACLES
    from emtp_bench.tasks.language import parser_words as words

    for table in (words.EXTRA_NAMES, words.EXTRA_STATES, words.EXTRA_VERBS):
        for phrase, (value, source) in table.items():
            assert source.split(":")[0] in ("alfred", "wordnet"), phrase
            assert value in RECEPTACLES or value in ("heat", "cool", "clean", "throw"), phrase
    for verb, source in words.EXTRA_CARRY_VERBS.items():
        assert source.split(":")[0] in ("alfred", "wordnet"), verb
    lexicon = language_lexicon(KnowledgeBase.bundled())
    for phrase, (object_type, _source) in words.EXTRA_NAMES.items():
        assert lexicon.resolve_noun(phrase, "receptacle") == object_type, phrase


def test_a_state_of_how_things_are_is_no_request(parser):
    assert reading(parser, "The egg is cold. Heat it.") == (("heat",), ("Egg",), None)
    assert reading(parser, "The egg should be cold.") == (("cool",), ("Egg",), None)


def test_scene_types_choose_among_the_types_a_word_names(parser):
    text = "Put the watch on the table."
    assert parser.parse(text).destination == "DiningTable"
    bedroom = {"Watch", "SideTable", "Bed", "Dresser"}
    assert parser.parse(text, scene_types=bedroom).destination == "SideTable"
    tv = "Put the mug on the TV stand."
    assert parser.parse(tv, scene_types={"Mug", "Dresser", "Sofa"}).destination == "Dresser"
    # a word naming no present type keeps its reading without a scene
    assert parser.parse(text, scene_types={"Watch", "Bed"}).destination == "DiningTable"


def test_under_the_sink_is_the_cabinet_and_locators_name_no_destination(parser):
    assert parser.parse("Put the plunger under the sink.").destination == "Cabinet"
    assert parser.parse("Put the pen under the table.").destination is None
    drawer = "Put two CDs in the bottom drawer of the desk at the foot of the bed."
    assert parser.parse(drawer).destination == "Drawer"


def test_put_back_returns_the_thing_where_it_came_from(parser):
    parsed = parser.parse("Wash the cloth from the cabinet, put it back.")
    assert parsed.canonical_actions() == ("clean", "put")
    assert parsed.destination == "Cabinet"


def test_a_knife_that_slices_is_no_object(parser):
    parsed = parser.parse("Put a knife and a cold tomato slice on the counter.")
    assert parsed.objects == ("Tomato",)
    assert parser.parse("Put a knife and a fork in the drawer.").objects == ("Knife", "Fork")


def test_synonyms_have_sources_and_the_mined_ones_are_in_the_lexicon():
    kb = KnowledgeBase.bundled()
    lexicon = language_lexicon(kb)
    for table in (VERB_SYNONYMS, STATE_SYNONYMS):
        for phrase, (action, source) in table.items():
            assert source.split(":")[0] in ("alfred", "wordnet"), phrase
            assert action in ("heat", "cool", "clean", "put", "throw")
    for phrase, (action, source) in VERB_SYNONYMS.items():
        assert lexicon.verb_action(phrase) is not None, phrase
        if source.startswith("alfred"):
            assert lexicon.action_count(action, phrase) > 0, phrase
            counts = {a: lexicon.action_count(a, phrase) for a in ("heat", "cool", "clean", "put")}
            assert max(counts, key=counts.get) == action, phrase
