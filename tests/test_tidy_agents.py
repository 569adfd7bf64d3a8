"""The reference agents on Type IV ("tidy up"): reading the instruction, one implicit slot
per object for every decomposition, chains spread over the agents, and runs on a small
build with Type IV tasks only (a copy of recipes/tiny.yaml)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.policy import SplitEpisodes
from emtp_bench.scoring.score import score
from emtp_bench.sim.actions import PUT
from emtp_bench.sim.env import EmtpParallelEnv
from emtp_bench.sim.goals import Clause, Goal
from emtp_bench.sim.rules import Rules
from emtp_bench.testing import check_agent
from reference_agents.allocation import full_job_labels, open_jobs
from reference_agents.decomposition import (
    Decomposer,
    TaskModel,
    candidate_ranking,
    goal_accepted,
    goal_slots,
)
from reference_agents.instruction import ParsedTask, parse_instruction, parse_rules
from reference_agents.registry import LISTED
from reference_agents.runner import run_split
from reference_agents.team import make_policy

REPO = Path(__file__).resolve().parents[1]
TIDY_FORMS = (
    "Tidy up: put the book, the mug and the pen away.",
    "Put away the book, the mug and the pen.",
    "Could you tidy up the book, the mug and the pen?",
)


@pytest.fixture(scope="module")
def kb() -> KnowledgeBase:
    return KnowledgeBase.bundled()


@pytest.fixture(scope="module")
def tidy(tmp_path_factory) -> Path:
    """A build of recipes/tiny.yaml with Type IV tasks only; its test_unseen split."""
    out = tmp_path_factory.mktemp("agents-tidy")
    recipe = yaml.safe_load((REPO / "recipes" / "tiny.yaml").read_text(encoding="utf-8"))
    recipe["tasks"]["per_type"] = {"I": 0, "II": 0, "III": 0, "IV": 2}
    recipe["tasks"]["paraphrases"] = 0
    path = out / "tidy.yaml"
    path.write_text(yaml.safe_dump(recipe), encoding="utf-8")
    build(load_recipe(path), out)
    split = out / "tiny" / "test_unseen"
    assert SplitEpisodes(split).episode_ids, "the build has no Type IV episode"
    return split


def _tidy_task(rankings: tuple[tuple[str, ...], ...]) -> TaskModel:
    objects = ("Book", "Mug", "Pen")
    union = tuple(dict.fromkeys(r for slot in rankings for r in slot))
    return TaskModel("IV", "put", objects, None, union, PUT, rankings)


def _fresh_knowledge(split: Path):
    """The private map of agent 0 of the split's first episode before its first step."""
    episodes = SplitEpisodes(split)
    context = episodes.context(episodes.episode_ids[0])
    env = EmtpParallelEnv(context.spec, communication=True, world=context.world)
    env.reset()
    policy = make_policy("dtd-dta")
    policy.reset(context, env)
    return context, policy


# reading --------------------------------------------------------------------------------
@pytest.mark.parametrize("text", TIDY_FORMS)
def test_rules_read_the_tidy_forms(kb, text: str) -> None:
    parsed = parse_rules(text, kb)
    assert parsed == ParsedTask("IV", "put", ("Book", "Mug", "Pen"), None, "rules")
    assert parsed.well_formed
    read = parse_instruction(text, kb)
    assert read is not None and read.task_type == "IV" and read.objects == parsed.objects


def test_rules_keep_types_one_to_three(kb) -> None:
    assert parse_rules("Put the book and the pen away.", kb).task_type == "II"
    assert parse_rules("Heat the bread.", kb).objects == ("Bread",)
    third = parse_rules("Clean the plate and put it on the desk.", kb)
    assert (third.task_type, third.put_receptacle) == ("III", "Desk")
    assert parse_rules("Throw away the apple, the bread and the egg.", kb) is None
    assert not ParsedTask("IV", "put", ("Book", "Mug"), None, "rules").well_formed


def test_every_built_instruction_reads_as_its_task(tidy: Path) -> None:
    episodes = SplitEpisodes(tidy)
    for episode_id in episodes.episode_ids:
        context = episodes.context(episode_id)
        objects = tuple(dict.fromkeys(c.object_type for c in context.spec.goal.clauses))
        for reader in ("rules", "language"):
            parsed = parse_instruction(context.instruction, context.kb, reader)
            assert parsed is not None, (reader, context.instruction)
            assert (parsed.task_type, parsed.objects) == ("IV", objects), reader


# one slot per object ----------------------------------------------------------------------
def test_each_object_gets_its_own_candidates(tidy: Path) -> None:
    context, policy = _fresh_knowledge(tidy)
    task = policy.controllers[0].task
    world = context.world
    kinds = tuple(sorted({room.kind for room in world.scene.rooms})) or (world.scene.kind,)
    assert task.tidy and task.n_slots == len(task.objects) >= 3
    for c, obj in enumerate(task.objects):
        expected = candidate_ranking(context.kb, world.rules, "put", (obj,), kinds)
        assert task.slot_ranking(c) == expected
        assert task.slot_of(c) == c and task.slot_object(c) == obj


def test_decomposers_fill_each_slot_on_its_own(tidy: Path) -> None:
    task = _tidy_task((("Shelf", "Desk"), ("Cabinet",), ("Drawer", "Desk")))
    knowledge = _fresh_knowledge(tidy)[1].controllers[0].private  # nothing seen yet
    assert Decomposer("ftd", task).slots(knowledge) == (("Shelf",), ("Cabinet",), ("Drawer",))
    assert Decomposer("dtd", task).slots(knowledge) == (("Shelf",), ("Cabinet",), ("Drawer",))
    knowledge.mark_failed(PUT, "Book", "Shelf")  # a put of the book on a shelf failed
    assert Decomposer("dtd", task).slots(knowledge) == (("Desk",), ("Cabinet",), ("Drawer",))
    assert Decomposer("ftd", task).slots(knowledge)[0] == ("Shelf",)  # FTD never revises
    oracle = Decomposer("oracle", task, (("Desk",), ("Cabinet", "Drawer"), ("Shelf",)))
    assert oracle.slots(knowledge) == (("Desk",), ("Cabinet", "Drawer"), ("Shelf",))


def test_oracle_td_takes_each_clause_of_the_goal() -> None:
    placement = {("Shelf", "Book"), ("Desk", "Book"), ("Cabinet", "Mug")}
    rules = Rules(frozenset(placement | {("Drawer", "Pen"), ("Desk", "Pen")}))
    goal = Goal(
        (
            Clause(0, "placed", "Book", ("Shelf", "Desk"), None, (0.5, 0.9)),
            Clause(1, "placed", "Mug", ("Cabinet",), None, (0.8,)),
            Clause(2, "placed", "Pen", ("Drawer", "Desk"), None, (0.7, 0.7)),
        )
    )
    task = _tidy_task(((), (), ()))
    assert goal_slots(goal, rules, task) == (("Desk", "Shelf"), ("Cabinet",), ("Drawer", "Desk"))
    one = TaskModel("I", "put", ("Book",), None, (), 6)
    assert goal_slots(goal, rules, one) == (goal_accepted(goal, rules),)


def test_jobs_are_one_chain_per_object_and_a_find_per_choice(tidy: Path) -> None:
    task = _tidy_task((("Shelf",), ("Cabinet",), ("Shelf",)))
    assert full_job_labels(task) == ["c0", "c1", "c2", "r0", "r1", "r2"]
    knowledge = _fresh_knowledge(tidy)[1].controllers[0].private
    jobs, statuses = open_jobs(task, knowledge, (("Shelf",), ("Cabinet",), ("Shelf",)))
    assert [j.label for j in jobs[:3]] == ["c0", "c1", "c2"] and len(statuses) == 3
    finds = {j.label: j.target for j in jobs[3:]}
    assert finds == {"r0": "Shelf", "r1": "Cabinet"}  # one find job for both shelves


# runs on the build ------------------------------------------------------------------------
@pytest.mark.parametrize("name", LISTED)
def test_every_listed_agent_passes_check_agent_on_type_iv(tidy: Path, name: str) -> None:
    result = check_agent(lambda: make_policy(name), tidy, n_episodes=3)
    assert len(result.episodes) == 3


@pytest.fixture(scope="module")
def runs(tidy: Path, tmp_path_factory) -> dict[str, tuple[Path, list]]:
    out = tmp_path_factory.mktemp("tidy-runs")
    done = {}
    for name in ("oracle-oracle_dta", "dtd-dta"):
        path = run_split(tidy, name, out / f"{name}.jsonl", progress=False).out
        done[name] = (path, score(tidy, path).rows)
    return done


def test_oracle_succeeds_on_most_tidy_episodes(runs) -> None:
    rows = runs["oracle-oracle_dta"][1]
    assert rows and all(r.task_type == "IV" for r in rows)
    assert sum(r.success for r in rows) >= 0.8 * len(rows)


def test_tidy_work_is_spread_over_the_agents(runs) -> None:
    path, rows = runs["dtd-dta"]
    assert sum(r.balance > 0 for r in rows) >= 0.8 * len(rows)
    several = 0  # episodes where one agent worked on two chains or more
    for line in path.read_text(encoding="utf-8").splitlines():
        steps = json.loads(line)["allocation"]
        for agent in range(len(steps[0])):
            chains = {s[agent] for s in steps if (s[agent] or "").startswith("c")}
            several += len(chains) >= 2
    assert several > 0


def test_both_readers_give_the_same_run(tidy: Path, tmp_path: Path) -> None:
    ids = SplitEpisodes(tidy).episode_ids[:2]
    texts = []
    for reader in ("rules", "language"):
        out = tmp_path / f"{reader}.jsonl"
        run_split(tidy, "dtd-dta", out, reader=reader, progress=False, episode_ids=ids)
        texts.append(out.read_bytes())
    assert texts[0] == texts[1]
