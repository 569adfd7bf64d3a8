"""Parser accuracy on ALFRED's human task descriptions (needs --alfred PATH).

A fixed quarter of the valid_seen + valid_unseen descriptions of heat/cool/clean/place
tasks (every fourth) is parsed with its scene's types and scored against the trajectories'
pddl_params. That quarter is held out: the parser's rules were developed on the other three
quarters (and on the project's own labelled instructions), never on its errors. The floors
sit a few points under the figures measured on it (object 88.9 %, receptacle 88.9 %,
action 91.7 %, exact 77.4 %; `python benchmarks/language.py --alfred ../shared/alfred`
gives the figures on every description).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from emtp_bench.tasks.language.diversity import diversity
from emtp_bench.tasks.language.evaluate import (
    EVAL_TASKS,
    alfred_examples,
    evaluate_parser,
    group_texts,
)
from emtp_bench.tasks.language.parser import InstructionParser

FLOORS = {"object": 0.86, "receptacle": 0.86, "action": 0.89, "exact": 0.74}


@pytest.fixture(scope="module")
def examples(alfred_root: Path):
    return alfred_examples(alfred_root, ("valid_seen", "valid_unseen"))


@pytest.mark.alfred
def test_examples_cover_the_task_types(examples):
    assert len(examples) > 500
    assert {e.task_type for e in examples} == set(EVAL_TASKS)
    heat = next(e for e in examples if e.task_type == "pick_heat_then_place_in_recep")
    assert heat.actions[0] == "heat" and heat.actions[1] in ("put", "throw")


@pytest.mark.alfred
def test_parser_accuracy_on_human_descriptions(examples):
    subset = examples[::4]
    accuracy, rows = evaluate_parser(InstructionParser(), subset)
    assert accuracy.n == len(subset) >= 250
    figures = accuracy.as_dict()
    for name, floor in FLOORS.items():
        assert figures[name] >= floor, f"{name} accuracy {figures[name]:.3f} < {floor}"
    for task, tally in accuracy.by_task.items():
        assert tally["object"] / tally["n"] > 0.75, task


@pytest.mark.alfred
def test_human_descriptions_diversity(examples):
    stats = diversity(group_texts(examples))
    assert 2.5 < stats.mean_per_task <= 3.5
    assert stats.distinct_2 > 0.15 and stats.distinct_words > 300
