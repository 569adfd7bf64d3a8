"""The reference agents (``reference_agents/``, outside the package): conformance of every
listed agent, determinism, a known ordering (oracle beats random), the CLI and the report,
and the import boundary (public API only; the core never imports the agents)."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.policy import SplitEpisodes, run_episode, submission_text
from emtp_bench.scoring.score import score
from emtp_bench.testing import AgentCheckError, check_agent
from reference_agents.allocation import Allocator
from reference_agents.cli import cli
from reference_agents.instruction import parse_rules
from reference_agents.messages import MESSAGE_LIMIT, Outbox, _dump, _dump_reference
from reference_agents.orderings import CLAIMS, orderings_table, tally
from reference_agents.registry import LISTED, UnknownAgentError, parse_agent
from reference_agents.runner import run_many, run_split
from reference_agents.team import make_policy

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """A build of recipes/tiny.yaml; returns its test_unseen split directory."""
    out = tmp_path_factory.mktemp("agents-tiny")
    build(load_recipe(REPO / "recipes" / "tiny.yaml"), out)
    return out / "tiny" / "test_unseen"


@pytest.mark.parametrize("name", LISTED)
def test_every_listed_agent_passes_check_agent(tiny: Path, name: str) -> None:
    result = check_agent(lambda: make_policy(name), tiny, n_episodes=3)
    assert len(result.episodes) == 3
    assert all(steps > 0 for steps in result.steps)


def test_check_agent_reports_bad_agents(tiny: Path) -> None:
    class Chatty:
        name = "chatty"
        communication = True

        def reset(self, context, env):
            self.n_actions = env.n_actions

        def act(self, observations):
            actions = {n: self.n_actions + 3 for n in observations}  # outside the space
            return actions, {n: "x" * 300 for n in observations}  # too long, not JSON

    with pytest.raises(AgentCheckError) as info:
        check_agent(Chatty, tiny, n_episodes=1)
    text = "\n".join(info.value.problems)
    assert "outside the action space" in text
    assert "> 256 characters" in text
    assert "not JSON" in text


def test_same_agent_twice_gives_identical_bytes(tiny: Path, tmp_path: Path) -> None:
    for name in ("dtd-dta", "dtd-random", "oracle-oracle_fta-nocomm", "random"):
        first = run_split(tiny, name, tmp_path / f"{name}-1.jsonl", progress=False)
        second = run_split(tiny, name, tmp_path / f"{name}-2.jsonl", progress=False)
        assert first.out.read_bytes() == second.out.read_bytes(), name


def test_worker_count_does_not_change_the_submission(tiny: Path, tmp_path: Path) -> None:
    one = run_split(tiny, "dtd-dta", tmp_path / "w1.jsonl", workers=1, progress=False)
    two = run_split(tiny, "dtd-dta", tmp_path / "w2.jsonl", workers=2, progress=False)
    assert one.out.read_bytes() == two.out.read_bytes()


def test_suite_equals_each_agent_run_alone(tiny: Path, tmp_path: Path) -> None:
    """The suite runs all agents of a group of episodes in one job, on teams sharing their
    common knowledge and allocations; each submission equals the agent's episodes rolled
    out one by one with unshared teams."""
    names = [
        "random",
        "dtd-dta",
        "dtd-fta",
        "dtd-init",
        "ftd-random",
        "oracle-oracle_dta",
        "oracle-oracle_fta",
        "dtd-dta-nocomm",
        "single-oracle",
    ]
    runs = [(name, tmp_path / f"{name}.jsonl") for name in names]
    run_many(tiny, runs, workers=2, progress=False)
    episodes = SplitEpisodes(tiny)
    for name, out in runs:
        alone = "".join(
            submission_text(run_episode(episodes.context(e), make_policy(name, shared=False)))
            for e in episodes.episode_ids
        )
        assert out.read_text() == alone, name


def test_suite_on_a_dask_cluster_equals_the_local_suite(tiny: Path, tmp_path: Path) -> None:
    """``emtp-agents suite --executor dask`` on a LocalCluster of one worker process writes
    the local suite's bytes."""
    pytest.importorskip("distributed")
    names = "dtd-dta,oracle-oracle_fta,random"
    for kind in ("local", "dask"):
        args = ["suite", "--split", str(tiny), "--runs", str(tmp_path / kind)]
        args += ["--agents", names, "--executor", kind, "--quiet"]
        result = CliRunner().invoke(cli, args)
        assert result.exit_code == 0, result.output
    for name in names.split(","):
        local = (tmp_path / "local" / f"{name}.jsonl").read_bytes()
        assert (tmp_path / "dask" / f"{name}.jsonl").read_bytes() == local, name
    result = CliRunner().invoke(
        cli, ["suite", "--split", str(tiny), "--runs", str(tmp_path / "x"), "--scheduler", "h:1"]
    )
    assert result.exit_code != 0 and "--scheduler h:1 needs --executor dask" in result.output


def _sr(split: Path, path: Path) -> float:
    return score(split, path).scores["overall"]["SR"]


def test_oracle_agents_beat_random_on_the_tiny_test_split(tiny: Path, tmp_path: Path) -> None:
    base = _sr(tiny, run_split(tiny, "random", tmp_path / "random.jsonl", progress=False).out)
    for name in ("oracle-oracle_dta", "oracle-oracle_fta", "single-oracle"):
        sr = _sr(tiny, run_split(tiny, name, tmp_path / f"{name}.jsonl", progress=False).out)
        assert sr > base + 0.3, (name, sr, base)


def test_dynamic_decomposition_beats_fixed_on_masked_episodes(tiny: Path, tmp_path: Path) -> None:
    episodes = SplitEpisodes(tiny)
    masked = [e for e, info in episodes.split.episodes.items() if info.mask_level > 0]
    assert masked, "the tiny build has masked episodes"
    rates = {}
    for name in ("ftd-dta", "dtd-dta"):
        path = run_split(tiny, name, tmp_path / f"{name}.jsonl", episode_ids=masked, progress=False)
        rows = [r for r in score(tiny, path.out).rows if r.episode_id in set(masked)]
        rates[name] = sum(r.success for r in rows) / len(rows)
    assert rates["dtd-dta"] > rates["ftd-dta"], rates


def test_report_renders_both_tables_and_a_chart(tiny: Path, tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    for name in ("dtd-dta", "ftd-fta", "oracle-oracle_fta", "single-oracle"):
        out = str(runs / f"{name}.jsonl")
        args = ["run", "--agent", name, "--split", str(tiny), "--out", out, "--limit", "8"]
        result = CliRunner().invoke(cli, [*args, "--quiet"])
        assert result.exit_code == 0, result.output
        assert result.output.startswith(f"{name}: 8 episodes in ")
    result = CliRunner().invoke(cli, ["report", "--split", str(tiny), "--runs", str(runs)])
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert "## Table III" in text and "## Table IV" in text
    table_iii = text.split("## Table III")[1].split("## Table IV")[0]
    rows = [line for line in table_iii.splitlines() if line.startswith(("| Easy", "| Hard"))]
    assert len(rows) == 12  # 2 settings x 6 allocations
    header = table_iii.splitlines()[2]
    assert header.count("SR") == 9 and header.count("SPL") == 9  # 3 types x 3 decompositions
    assert any(c.strip().replace(".", "").isdigit() for r in rows for c in r.split("|"))
    assert "Single-Agent" in text and "w/o Com." in text
    assert "| multi-agent over single agent |" in text  # the orderings section
    assert (runs / "report.md").read_text() == text.split("written ")[0].rstrip("\n") + "\n"
    assert (runs / "report.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_list_and_unknown_names() -> None:
    result = CliRunner().invoke(cli, ["list"])
    assert result.exit_code == 0, result.output
    out = result.stdout
    for name in ("dtd-dta", "ftd-fta", "oracle-oracle_dta", "random", "single-oracle"):
        assert name in out
    with pytest.raises(UnknownAgentError, match="Did you mean 'dtd-dta'"):
        parse_agent("dtd-dtx")
    assert parse_agent("dtd-dta-nocomm").communication is False
    assert parse_agent("single-oracle").single is True


def test_messages_stay_within_the_limit() -> None:
    outbox = Outbox()
    outbox.seen.extend(range(100, 400))
    outbox.events.extend([[5, 123, -1], [7, 123, 250]])
    base = {"p": 2811, "n": 702, "w": 701, "h": 123, "j": "c0", "x": 2000}
    sent = []
    while outbox.seen:
        text, body = outbox.pack(base)
        assert len(text) <= MESSAGE_LIMIT
        assert json.loads(text) == body
        sent += body.get("s", [])
    assert sent == list(range(100, 400))


ints = st.integers(min_value=-1, max_value=10**6)


@settings(max_examples=200, deadline=None)
@given(
    events=st.lists(st.lists(ints, min_size=3, max_size=3), max_size=30),
    gone=st.lists(ints, max_size=60),
    seen=st.lists(ints, max_size=120),
    base=st.dictionaries(st.sampled_from("pnwhxz"), ints, max_size=6),
    job=st.one_of(st.none(), st.text("cpr0123456789", max_size=4)),
)
def test_pack_fills_messages_as_its_plain_definition(events, gone, seen, base, job) -> None:
    if job is not None:
        base = {**base, "j": job}
    fast, plain = Outbox(), Outbox()
    for box in (fast, plain):
        box.events.extend([list(e) for e in events])
        box.gone.extend(gone)
        box.seen.extend(seen)
    for _ in range(4):
        assert fast.pack(base) == plain.pack_reference(base)
        assert (list(fast.events), list(fast.gone), list(fast.seen)) == (
            list(plain.events),
            list(plain.gone),
            list(plain.seen),
        )


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(), inner, max_size=5),
    max_leaves=20,
)


@settings(max_examples=300, deadline=None)
@given(value=json_values)
def test_message_dump_equals_json_dumps(value) -> None:
    assert _dump(value) == _dump_reference(value)


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    step=st.integers(min_value=0, max_value=500),
    agents=st.lists(st.integers(min_value=0, max_value=5), min_size=1, max_size=5, unique=True),
    n_labels=st.integers(min_value=0, max_value=8),
)
def test_random_allocation_equals_its_plain_definition(seed, step, agents, n_labels) -> None:
    labels = [f"c{c}" for c in range(n_labels)]
    allocator = Allocator("random", seed)
    for _ in range(2):  # the second call reads the kept draws
        assert allocator._random(labels, agents, step) == allocator._random_reference(
            labels, agents, step
        )


@pytest.mark.parametrize(
    "text, expected",
    [
        ("Heat the bread.", ("I", "heat", ("Bread",), None)),
        ("Put the book and the pen away.", ("II", "put", ("Book", "Pen"), None)),
        ("Throw away the pen.", ("I", "throw", ("Pen",), None)),
        ("Clean the plate and put it on the desk.", ("III", "clean", ("Plate",), "Desk")),
        ("Heat the tomato and put it in the sink.", ("III", "heat", ("Tomato",), "SinkBasin")),
    ],
)
def test_rule_reader_reads_the_templates(text: str, expected: tuple) -> None:
    from emtp_bench.kb.store import KnowledgeBase

    parsed = parse_rules(text, KnowledgeBase.bundled())
    assert parsed is not None
    assert (parsed.task_type, parsed.action, parsed.objects, parsed.put_receptacle) == expected


ALLOWED = (
    "emtp_bench",  # only `from emtp_bench import make_env, load, EmtpError`
    "emtp_bench.cli.common",  # the shared CLI style (errors, options, path types)
    "emtp_bench.processes",  # worker pools that leave Ctrl-C to the parent
    "emtp_bench.executors",  # the same jobs on local worker pools or a dask cluster
    "emtp_bench.scoring.split",
    "emtp_bench.scoring.submission",
    "emtp_bench.scoring.score",
    "emtp_bench.scoring.intervals",
    "emtp_bench.scoring.report",
    "emtp_bench.sim",
    "emtp_bench.nav",
    "emtp_bench.kb.store",
    "emtp_bench.tasks",
    "emtp_bench.policy",
    "emtp_bench.text",  # the text interface (the scripted text agent and the LLM agent)
)


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.module, [a.name for a in node.names]))
    return out


def test_reference_agents_import_only_the_public_api() -> None:
    for path in sorted((REPO / "reference_agents").glob("*.py")):
        for module, names in _imports(path):
            if not module.startswith("emtp_bench"):
                continue
            if module == "emtp_bench":
                assert set(names) <= {"make_env", "load", "EmtpError"}, (path.name, names)
                continue
            assert any(module == a or module.startswith(a + ".") for a in ALLOWED[1:]), (
                f"{path.name} imports {module}"
            )


def test_the_core_never_imports_reference_agents() -> None:
    for path in sorted((REPO / "emtp_bench").rglob("*.py")):
        for module, _ in _imports(path):
            assert not module.startswith("reference_agents"), f"{path} imports {module}"


def _results(cells: dict[str, list[bool]], missing: bool = False) -> pd.DataFrame:
    """A results table: per cell ``setting/type``, one episode per value, 2 per task."""
    rows = []
    for cell, values in cells.items():
        setting, task_type = cell.split("/")
        for n, ok in enumerate(values):
            rows.append(
                {
                    "episode_id": f"{cell}/e{n}",
                    "task_id": f"{cell}/t{n // 2}",
                    "setting": setting,
                    "task_type": task_type,
                    "submitted": not missing,
                    "success": ok,
                    "success_step": 10 if ok else None,
                    "expert_steps": 10,
                    "spl": 1.0 if ok else 0.0,
                    "graded_credit": 1.0 if ok else 0.0,
                }
            )
    return pd.DataFrame(rows)


def test_orderings_count_holds_ties_and_failures_per_cell() -> None:
    """A cell holds or fails only where the paired interval excludes zero."""
    claim = next(c for c in CLAIMS if c.text == "DTD over FTD")
    many = 40
    results = {
        "dtd-dta": _results(
            {"easy/I": [True] * many, "easy/II": [True, False] * 20, "hard/I": [False] * many}
        ),
        "ftd-dta": _results(
            {"easy/I": [False] * many, "easy/II": [False, True] * 20, "hard/I": [True] * many}
        ),
        "dtd-fta": _results({"easy/I": [True]}),  # ftd-fta missing: skipped
        "dtd-init": _results({"easy/I": [True]}, missing=True),  # a partial run: skipped
        "ftd-init": _results({"easy/I": [False]}),
    }
    verdicts = {c.label: c.verdict for c in tally(claim, results, "SR")}
    assert verdicts == {
        "dtd-dta vs ftd-dta easy/I": "holds",
        "dtd-dta vs ftd-dta easy/II": "tie",  # as many wins as losses
        "dtd-dta vs ftd-dta hard/I": "fails",
    }
    one_task = {
        "dtd-dta": _results({"easy/I": [True, False]}),
        "ftd-dta": _results({"easy/I": [False, False]}),
    }
    assert [c.verdict for c in tally(claim, one_task, "SR")] == ["tie"]  # one task: no evidence
    table = orderings_table(results)
    assert "| DTD over FTD | 1 / 1 / 1 | 1 / 1 / 1 | dtd-dta vs ftd-dta hard/I (-100.0" in table
    assert "FTA over Init" not in table


def test_gains_kept_up_to_date_equal_the_plain_counts() -> None:
    import numpy as np
    import sim_scenes as sc

    from emtp_bench.sim.world import World
    from reference_agents.exploration import Explorer
    from reference_agents.knowledge import Knowledge
    from reference_agents.prior import instances_of, prior_of

    world = World(sc.house(), sc.KITCHEN_RULES)
    prior = prior_of(world)
    knowledge = Knowledge(prior, instances_of(world), [0])
    explorer = Explorer(0, prior, knowledge, False, None)
    rng = np.random.default_rng(5)
    for state in rng.permutation(prior.grid.n_states)[:60].tolist():
        knowledge.look(state)
        unexplored = (prior.observable & ~knowledge.explored).astype(np.float32)
        plain = prior.view @ unexplored
        kept = knowledge.view_gains()
        assert np.array_equal(kept, plain)
        assert knowledge.unexplored_count() == int(np.count_nonzero(unexplored))
        dist = np.arange(len(plain), dtype=np.float64) % 7 + 3.0
        assert np.array_equal(kept / dist, plain / dist)  # the same scores
        for target in rng.integers(0, prior.grid.n_states, 5).tolist():
            idx = prior.seen_from(target)
            count = int(np.count_nonzero(prior.observable[idx] & ~knowledge.explored[idx]))
            assert explorer.gain(target) == count
