"""The grammar check of generated instructions, and the generated instructions against it."""

from __future__ import annotations

import pytest

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.tasks.language.evaluate import kb_specs
from emtp_bench.tasks.language.grammar import grammar_problems, grammar_report
from emtp_bench.tasks.language.paraphrase import Paraphraser


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("Throw away it.", "particle_after_pronoun"),
        ("The apple and the egg needs to be warm.", "agreement"),
        ("Make sure the knife and the tomato is clean.", "agreement"),
        ("Heat the the apple.", "doubled_word"),
        ("Heat a apple.", "article_sound"),
        ("Rinse an mug.", "article_sound"),
        ("heat the apple.", "lower_case_start"),
        ("Put the bread on the counter", "final_punctuation"),
        ("Could you heat the bread , please?", "punctuation"),
        ("Heat {object}.", "slot"),
        ("Heat the bread for me for me.", "doubled_phrase"),
        ("Cool a bowl and afterwards. Afterwards, place it on the shelf.", "dangling_conjunction"),
        ("Wash the mug and.", "dangling_conjunction"),
        ("Put a heated bread on the table.", "mass_article"),
        ("Throw a trash away.", "mass_article"),
        ("Put a cold lettuce in the sink.", "mass_article"),
    ],
)
def test_each_rule_finds_its_fault(text, rule):
    assert rule in grammar_problems(text)


@pytest.mark.parametrize(
    "text",
    [
        "Heat an apple.",
        "Put a used mug away.",
        "Both the apple and the egg need to be warm.",
        "Heat the apple and the egg.",
        "I need the mug and the cup heated.",
        "Throw it away.",
        "Could you rinse the mug, please?",
        "Put the heated bread on the table.",
        "Put a soap bottle away.",
        "Place a soap container on a counter.",
        "Wash the mug. Afterwards, put it in the cabinet.",
        "Step one: heat the bread. Step two: put it on the counter.",
        "Heat it and then put it on the counter.",
    ],
)
def test_good_sentences_pass(text):
    assert grammar_problems(text) == []


def test_generated_paraphrases_pass_the_grammar_check():
    kb = KnowledgeBase.bundled()
    specs = kb_specs(kb)[::3]
    results = Paraphraser(kb, wordnet="off").paraphrase_many(specs, n=3, seed=0)
    texts = [t for r in results for t in r.texts]
    n, counts = grammar_report(texts)
    assert n == len(texts) > 300
    assert sum(counts.values()) == 0, counts
