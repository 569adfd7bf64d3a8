"""Naming: which types a phrase can name, scene-aware nouns, and the instructions of a build
checked against their scenes (every noun names one type present, no wrong synonym, verbs
that fit, right articles)."""

from __future__ import annotations

import pandas as pd
import pytest
from tiny_build import SPLITS, TINY, tiny_build

from emtp_bench.errors import EmtpError
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.kb.vocab import OBJECT_TYPES, PICKUPABLE
from emtp_bench.pipeline.build import BuildParaphraser
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.scenes.fixtures import fixture_of
from emtp_bench.scenes.store import read_scenes
from emtp_bench.tasks.language.audit import Problem, instruction_problems
from emtp_bench.tasks.language.grammar import grammar_problems
from emtp_bench.tasks.language.naming import name_table, unambiguous_noun
from emtp_bench.tasks.language.paraphrase import Paraphraser, expected_parse, roundtrip_reason
from emtp_bench.tasks.language.parser import InstructionParser
from emtp_bench.tasks.language.vocab import WRONG_NAMES, preposition_for, verb_fits
from emtp_bench.tasks.sampler import scene_types_after
from emtp_bench.tasks.spec import TaskSpec, noun_of

TABLES = {"DiningTable", "SideTable", "CoffeeTable"}
KITCHEN = frozenset(
    "CounterTop Cabinet Drawer Fridge Microwave SinkBasin Sink Mug Cup Pan Pot Knife "
    "ButterKnife Spoon Ladle DiningTable GarbageCan Apple Bread".split()
)


@pytest.fixture(scope="module")
def kb() -> KnowledgeBase:
    return KnowledgeBase.bundled()


@pytest.fixture(scope="module")
def names(kb):
    return name_table(kb)


@pytest.fixture(scope="module")
def parser(kb) -> InstructionParser:
    return InstructionParser(kb)


@pytest.fixture(scope="module")
def paraphraser(kb, parser) -> Paraphraser:
    return Paraphraser(kb, parser=parser, wordnet="off")


def task_types(kb) -> tuple[set[str], set[str]]:
    """(object types, explicit put receptacle types) that tasks of ``kb`` can name."""
    actions = ("heat", "cool", "clean", "put", "throw")
    objects = {o for a in actions for o in kb.objects_for(a, source=("alfred",))}
    receptacles = set(kb.tables["followups"].put_receptacle)
    return objects, receptacles


# the name table ------------------------------------------------------------------------------
def test_towel_and_hand_towel(names):
    assert {"Towel", "HandTowel"} <= names.types_named("towel")
    assert names.types_named("hand towel") == {"HandTowel"}
    assert names.names_only("towel", "HandTowel", {"HandTowel", "Sink"})
    assert not names.names_only("towel", "HandTowel", {"HandTowel", "Towel"})
    assert unambiguous_noun("HandTowel", {"HandTowel", "Towel"}) == "hand towel"
    assert unambiguous_noun("Towel", {"HandTowel", "Towel"}) == "bath towel"
    assert unambiguous_noun("Towel", {"Towel"}) == "towel"


def test_table_types(names):
    assert names.types_named("table") == TABLES
    assert names.names_only("table", "DiningTable", {"DiningTable", "CounterTop", "Desk"})
    for other in TABLES - {"DiningTable"}:
        assert not names.names_only("table", "DiningTable", {"DiningTable", other})
    for table in TABLES:
        assert unambiguous_noun(table, OBJECT_TYPES) == noun_of(table)
        assert names.names_only(noun_of(table), table, OBJECT_TYPES)
    assert names.types_named("night stand") == {"SideTable"}


def test_cabinets_drawers_and_fixtures(names):
    for phrase in ("cabinet", "cupboard", "kitchen cabinet"):
        assert names.names_only(phrase, "Cabinet", OBJECT_TYPES), phrase
    assert unambiguous_noun("Cabinet", OBJECT_TYPES) == "cabinet"
    assert names.names_only("drawer", "Drawer", {"Drawer", "Dresser", "Cabinet"})
    # a Sink and its SinkBasin are one fixture: "sink" names one thing
    assert names.names_only("sink", "SinkBasin", {"Sink", "SinkBasin", "Bathtub"})
    assert names.named_in_scene("sink", {"Sink", "SinkBasin"}) == {"SinkBasin"}
    assert names.names_only("bathtub", "BathtubBasin", {"Bathtub", "BathtubBasin"})


def test_kitchenware_look_alikes(names):
    assert not names.names_only("cup", "Cup", KITCHEN)  # a mug is a cup too
    assert unambiguous_noun("Cup", KITCHEN) == "glass"
    assert unambiguous_noun("Mug", KITCHEN) == "mug"
    assert unambiguous_noun("Knife", KITCHEN) == "kitchen knife"
    assert unambiguous_noun("ButterKnife", KITCHEN) == "butter knife"
    assert unambiguous_noun("Spoon", KITCHEN) == "teaspoon"
    assert unambiguous_noun("Pan", KITCHEN) == "frying pan"
    assert unambiguous_noun("Pot", KITCHEN) == "pot"
    assert unambiguous_noun("Cup", {"Cup", "Fridge"}) == "cup"
    assert names.names_only("salt shaker", "SaltShaker", {"SaltShaker", "PepperShaker"})
    assert not names.names_only("shaker", "PepperShaker", {"SaltShaker", "PepperShaker"})


def test_wrong_names_are_never_paraphrase_nouns(paraphraser, names):
    assert names.is_wrong("cabbage", "Lettuce") and names.is_wrong("chain", "KeyChain")
    assert names.is_wrong("wine glass", "Cup") and not names.is_wrong("glass", "Cup")
    for object_type, wrong in WRONG_NAMES.items():
        role = "object" if object_type in PICKUPABLE else "receptacle"
        pool = {w.phrase for w in paraphraser.lexicon.nouns(object_type, role)}
        assert not pool & wrong, object_type


def test_every_task_type_has_a_name_the_parser_reads_in_any_scene(kb, parser, names):
    objects, receptacles = task_types(kb)
    texts, expected = [], []
    for object_type in sorted(objects):
        noun = unambiguous_noun(object_type, OBJECT_TYPES, kb)
        assert names.names_only(noun, object_type, OBJECT_TYPES), (object_type, noun)
        texts.append(f"Put the {noun} away.")
        expected.append(((object_type,), ()))
    for receptacle in sorted(receptacles):
        noun = unambiguous_noun(receptacle, OBJECT_TYPES, kb)
        assert names.names_only(noun, receptacle, OBJECT_TYPES), (receptacle, noun)
        texts.append(f"Heat the apple and put it {preposition_for(receptacle)} the {noun}.")
        expected.append((("Apple",), (fixture_of(receptacle),)))
    for text, parsed, (objs, receps) in zip(texts, parser.parse_many(texts), expected, strict=True):
        said = tuple(fixture_of(r) for r in parsed.explicit_receptacles)
        assert (parsed.objects, said) == (objs, receps), text


# verbs, articles and the audit ---------------------------------------------------------------
def test_verbs_fit_their_objects(paraphraser):
    assert verb_fits("cook", "Potato") and not verb_fits("cook", "Cup")
    assert not verb_fits("rinse out", "Apple") and verb_fits("rinse out", "Mug")
    assert verb_fits("heat", "Cup")
    assert "cook" in {w.phrase for w in paraphraser.verb_pool("heat", ("Bread",))}
    for objects in (("Cup",), ("Mug",), ("Plate",), ("Bread", "Mug")):
        pool = {w.phrase for w in paraphraser.verb_pool("heat", objects)}
        assert "cook" not in pool and "heat" in pool, objects
    result = paraphraser.paraphrase(TaskSpec("I", "heat", ("Mug",), "Microwave"), n=20, seed=0)
    assert len(result) == 20 and not any("cook" in t.lower() for t in result.texts)


def test_audit_flags_each_kind_of_fault(parser, names):
    cases = [
        ("Throw away the towel.", TaskSpec("I", "throw", ("HandTowel",), "GarbageCan"), "towel"),
        ("Cool the cabbage.", TaskSpec("I", "cool", ("Lettuce",), "Fridge"), "cabbage"),
        ("Cook the cup.", TaskSpec("I", "heat", ("Cup",), "Microwave"), "cook"),
        (
            "Heat the bread and put it in a trash.",
            TaskSpec("III", "heat", ("Bread",), "Microwave", "GarbageCan"),
            "a trash",
        ),
        (
            "Chill the potato and put it on the table.",
            TaskSpec("III", "cool", ("Potato",), "Fridge", "DiningTable"),
            "table",
        ),
    ]
    scene = {"HandTowel", "Towel", "Lettuce", "Cup", "Bread", "Potato", "SideTable"}
    scene |= {"DiningTable", "GarbageCan", "Fridge", "Microwave"}
    kinds = ["ambiguous", "wrong_name", "verb", "article", "ambiguous"]
    for (text, spec, word), kind in zip(cases, kinds, strict=True):
        problems = instruction_problems(text, parser.parse(text), spec, scene, names)
        assert Problem(kind, word) in problems, (text, problems)
    ok = "Throw away the hand towel."
    spec = cases[0][1]
    assert instruction_problems(ok, parser.parse(ok), spec, scene, names) == []


def test_parser_reads_names_split_by_the_tagger(parser):
    assert parser.parse("Put the plunger and the tissue box away.").objects == (
        "Plunger",
        "TissueBox",
    )
    assert parser.parse("Put the candle and the hand towel away.").objects == (
        "Candle",
        "HandTowel",
    )
    parsed = parser.parse("Put the frying pan away.")
    assert parsed.objects == ("Pan",) and parsed.mentions[0].phrase == "frying pan"


# the scene-aware paraphraser -----------------------------------------------------------------
def test_paraphrases_name_one_type_of_their_scene(paraphraser, names):
    spec = TaskSpec("III", "clean", ("HandTowel",), "SinkBasin", "DiningTable")
    scene = frozenset({"HandTowel", "Towel", "Cloth", "SinkBasin", "DiningTable", "SideTable"})
    result = paraphraser.paraphrase(spec, n=12, seed=0, scene_types=scene)
    again = paraphraser.paraphrase(spec, n=12, seed=0, scene_types=scene)
    assert result.texts == again.texts and len(result) == 12
    parses = paraphraser.parser.parse_many(result.texts)
    for text, parsed in zip(result.texts, parses, strict=True):
        assert parsed == expected_parse(spec), text
        assert instruction_problems(text, parsed, spec, scene, names) == [], text
    assert all("hand towel" in t for t in result.texts)
    free = paraphraser.paraphrase(spec, n=12, seed=0)  # no scene: any attested name
    assert any(s.phrase == "table" for p in free for s in p.substitutions)


def test_scene_types_are_checked_per_spec(paraphraser):
    spec = TaskSpec("I", "put", ("Knife",), "Drawer")
    results = paraphraser.paraphrase_many(
        [spec, spec], n=4, seed=0, scene_types=[{"Knife", "ButterKnife"}, None]
    )
    assert all("kitchen knife" in t for t in results[0].texts)
    assert results[1].texts == paraphraser.paraphrase(spec, n=4, seed=0).texts
    with pytest.raises(EmtpError, match="scene_types"):
        paraphraser.paraphrase_many([spec], n=1, seed=0, scene_types=[None, None])


# every instruction of a build ----------------------------------------------------------------
@pytest.fixture(scope="module")
def build_rows(tmp_path_factory):
    """(task rows, scene types after masking, KB) of the shared tiny build."""
    dataset = tiny_build(tmp_path_factory)[0]
    scenes = {s.scene_id: s for s in read_scenes(dataset / "scenes.parquet")}
    tables = [pd.read_parquet(dataset / s / "tasks.parquet") for s in SPLITS]
    rows = pd.concat(tables, ignore_index=True)
    types = [
        scene_types_after(scenes[r.scene_id], frozenset(r.removed_objects))
        for r in rows.itertuples()
    ]
    return rows, types, KnowledgeBase.load(dataset / "kb")


def _spec(row) -> TaskSpec:
    put = row.put_receptacle if isinstance(row.put_receptacle, str) else None
    return TaskSpec(row.task_type, row.action, tuple(row.objects), row.receptacle, put)


def _faults(items, kb) -> list[tuple[str, str, list[Problem]]]:
    """(task id, text, problems) of every faulty (task id, text, spec, scene types) item."""
    parser = InstructionParser(kb)
    names = name_table(kb)
    faults = []
    parses = parser.parse_many([text for _id, text, _spec, _types in items])
    for (task_id, text, spec, types), parsed in zip(items, parses, strict=True):
        problems = instruction_problems(text, parsed, spec, types, names)
        if roundtrip_reason(spec, parsed) is not None:
            problems.append(Problem("wrong_type", f"parsed as {parsed}"))
        if problems:
            faults.append((task_id, text, problems))
    return faults


def test_every_paraphrase_of_a_build_names_one_type_of_its_scene(build_rows):
    """The tiny recipe writes no paraphrases (``paraphrases: 0``): the build's paraphraser
    (BuildParaphraser) gives 3 to every task of the build as the sampler calls it, one
    scene's tasks at a time with the recipe's seed and their scene types."""
    rows, types, kb = build_rows
    engine = BuildParaphraser(kb, 3)
    seed = load_recipe(TINY).seed
    items = []
    for _scene, group in rows.groupby("scene_id", sort=False):
        specs = [_spec(r) for r in group.itertuples()]
        scene_types = [types[k] for k in group.index]
        for row, spec, st, texts in zip(
            group.itertuples(), specs, scene_types, engine(specs, seed, scene_types), strict=True
        ):
            assert len(texts) == 3, row.task_id
            items.extend((row.task_id, text, spec, st) for text in texts)
    assert len(items) == 3 * len(rows) > 0
    faults = _faults(items, kb)
    assert not faults, "\n".join(f"{i}: {t} {p}" for i, t, p in faults)


def test_every_template_instruction_of_a_build_names_one_type_of_its_scene(build_rows):
    rows, types, kb = build_rows
    items = [
        (r.task_id, r.instruction, _spec(r), types[k]) for k, r in enumerate(rows.itertuples())
    ]
    faults = _faults(items, kb)
    assert not faults, "\n".join(f"{i}: {t} {p}" for i, t, p in faults)


def test_every_paraphrase_of_a_build_parses_back_to_its_task(build_rows):
    """Each paraphrase the build's paraphraser gives a task of the tiny build reads back as
    that task, parsed alone and parsed with its scene's types (a grounded reading must not
    change what a faithful instruction says)."""
    rows, types, kb = build_rows
    engine = BuildParaphraser(kb, 3)
    seed = load_recipe(TINY).seed
    items = []
    for _scene, group in rows.groupby("scene_id", sort=False):
        specs = [_spec(r) for r in group.itertuples()]
        scene_types = [types[k] for k in group.index]
        for spec, st, texts in zip(
            specs, scene_types, engine(specs, seed, scene_types), strict=True
        ):
            items.extend((spec, st, text) for text in texts)
    parser = InstructionParser(kb)
    texts = [text for _spec, _types, text in items]
    alone = parser.parse_many(texts)
    grounded = parser.parse_many(texts, scene_types=[st for _spec, st, _text in items])
    assert len(items) == 3 * len(rows) > 0
    for (spec, _types, text), a, g in zip(items, alone, grounded, strict=True):
        assert roundtrip_reason(spec, a) is None, (text, a)
        assert roundtrip_reason(spec, g) is None, (text, g)
    assert [t for t in texts if grammar_problems(t)] == []  # and each passes the grammar check


def test_build_paraphrases_do_not_depend_on_the_memos_bounds(build_rows, monkeypatch):
    """The build's paraphrase memo and the paraphraser's scene-fitted noun pools forget
    their least recently used entries past their bounds; the paraphrases stay the same."""
    import importlib

    from emtp_bench.pipeline import build as pipeline_build

    paraphrase = importlib.import_module("emtp_bench.tasks.language.paraphrase")
    rows, types, kb = build_rows
    seed = load_recipe(TINY).seed
    groups = [
        ([_spec(r) for r in g.itertuples()], [types[k] for k in g.index])
        for _scene, g in rows.groupby("scene_id", sort=False)
    ]

    def paraphrases(engine):
        return [engine(specs, seed, scene_types) for specs, scene_types in groups]

    roomy = paraphrases(BuildParaphraser(kb, 3))
    monkeypatch.setattr(pipeline_build, "PARAPHRASE_MEMO", 2)
    monkeypatch.setattr(paraphrase, "SCENE_POOLS", 3)
    small = BuildParaphraser(kb, 3)
    tight = paraphrases(small) + paraphrases(small)
    assert tight == roomy + roomy
    assert len(small._memo) <= 2 and len(small._engine._scene_fitted) <= 3
