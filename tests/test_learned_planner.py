"""The learned planner (PyTorch, the ``learn`` extra): a model overfits one batch, training
is deterministic for a seed, and a tiny train-then-run gives a valid submission. The core
package never imports torch. Under CI (``CI`` set) a missing torch fails instead of
skipping."""

from __future__ import annotations

import ast
import json
import os
from pathlib import Path

import numpy as np
import pytest
from tiny_build import tiny_build

if os.environ.get("CI"):
    import torch
else:
    torch = pytest.importorskip("torch")

from emtp_bench.scoring.split import SplitData  # noqa: E402
from emtp_bench.scoring.submission import validate  # noqa: E402
from reference_agents.cli import main as agents_main  # noqa: E402
from reference_agents.learned.agent import allocate, decompose  # noqa: E402
from reference_agents.learned.data import SampleSet  # noqa: E402
from reference_agents.learned.export import export_split  # noqa: E402
from reference_agents.learned.model import Planner  # noqa: E402
from reference_agents.learned.train import Groups, losses, seed_everything, train  # noqa: E402
from reference_agents.learned.variants import (  # noqa: E402
    LEARNED_VARIANTS,
    UnknownVariantError,
    parse_variant,
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


@pytest.fixture(scope="module")
def samples(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("learn-samples")
    export_split(dataset / "train", out / "train", progress=False)
    export_split(dataset / "valid_unseen", out / "valid", progress=False)
    return out


def test_the_core_package_never_imports_torch():
    for path in (ROOT / "emtp_bench").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            assert not any(n.split(".")[0] == "torch" for n in names), path


def test_a_model_overfits_one_batch(samples):
    groups = Groups.of(SampleSet(samples / "train"), "easy")
    seed_everything(0)
    model = Planner()
    batch = groups.batch(np.arange(min(8, len(groups))))
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = None
    for _ in range(150):
        total = losses(model, batch)["total"]
        first = float(total.detach()) if first is None else first
        optimiser.zero_grad()
        total.backward()
        optimiser.step()
    assert float(losses(model, batch)["total"].detach()) < first / 10


def test_training_is_deterministic_for_a_seed(samples, tmp_path):
    records = []
    for name in ("a", "b", "c"):
        seed = 1 if name == "c" else 0
        train(
            samples / "train",
            tmp_path / name,
            epochs=1,
            pretrain_epochs=1,
            seed=seed,
            progress=False,
        )
        records.append((tmp_path / name / "model.pt").read_bytes())
    assert records[0] == records[1]
    assert records[0] != records[2]
    config = json.loads((tmp_path / "a" / "config.json").read_text())
    assert config["loss_weights"] == {
        "alpha": 1.0,
        "beta": 1.0,
        "lambda": 0.1,
        "gamma": 1.0,
        "delta": 1.0,
        "theta": 1.0,
        "phi": 1.0,
    }
    assert config["data_manifest_sha256"] == SampleSet(samples / "train").sha256
    assert config["train_setting"] == "easy"


def test_decomposition_and_allocation():
    # Type III, clean (action 3) object 7, explicit receptacle 9, predicted receptacle 5
    chains = decompose(np.array([3, 3, 7, 0, 0, 0, 0, 9]), [5, 0, 0, 0, 0])
    assert chains == [[(1, 7, 0), (5, 7, 5), (2, 7, 9)]]
    queues = allocate(np.array([[5.0, 1.0, 9.0, 2.0], [1.0, 8.0, 9.0, 3.0]]))
    assert sorted(c for q in queues for c in q) == [0, 1, 2, 3]  # every chain has an agent
    assert queues[0][0] == 1 and queues[1][0] == 0
    # a chain closed to everyone is left out; a spare agent races for its cheapest chain
    closed = allocate(np.array([[1.0, 1e6], [2.0, 1e6], [4.0, 1e6]]), spare=True)
    assert closed == [[0], [0], [0]]
    assert allocate(np.array([[1.0, 1e6], [2.0, 1e6]])) == [[0], []]


def test_variant_names_parse():
    fields = lambda v: (v.decomposition, v.allocation, v.communication, v.single)  # noqa: E731
    assert fields(parse_variant("learned")) == fields(parse_variant("learned-dtd-dta"))
    v = parse_variant("learned-ftd-fta-nocomm")
    assert (v.decomposition, v.allocation, v.communication, v.single) == (
        "ftd",
        "fta",
        False,
        False,
    )
    s = parse_variant("learned-single")
    assert s.single and not s.communication and s.allocation == "dta"
    assert len(set(LEARNED_VARIANTS)) == 9
    for bad in ("learned-dtd", "learned-oracle-dta", "learned-dtd-dta-x"):
        with pytest.raises(UnknownVariantError, match="expected learned"):
            parse_variant(bad)


@pytest.fixture(scope="module")
def model_dir(samples, tmp_path_factory):
    out = tmp_path_factory.mktemp("learned-model")
    train(samples / "train", out, epochs=1, pretrain_epochs=1, progress=False)
    return out


@pytest.mark.parametrize("variant", LEARNED_VARIANTS)
def test_every_variant_gives_a_valid_submission(dataset, model_dir, variant, tmp_path):
    out = tmp_path / f"{variant}.jsonl"
    with pytest.raises(SystemExit) as ran:
        agents_main(
            [
                "run",
                "--agent",
                variant,
                "--model",
                str(model_dir),
                "--split",
                str(dataset / "test_unseen"),
                "--out",
                str(out),
                "--limit",
                "3",
                "--quiet",
            ]
        )
    assert ran.value.code == 0
    assert validate(out, SplitData(dataset / "test_unseen")).problems == []
    assert len(out.read_text().splitlines()) == 3
    if variant == "learned-single":  # agents 1 and 2 stop at the first step
        for line in out.read_text().splitlines():
            actions = json.loads(line)["actions"]
            assert all(step[1] in (None, "Stop") for step in actions[1:])
            assert actions[0][1] == "Stop"


def test_workers_do_not_change_the_submission(dataset, model_dir, tmp_path):
    from reference_agents.learned.run import run_learned

    texts = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}.jsonl"
        run_learned(
            dataset / "test_unseen", model_dir, out, limit=4, progress=False, workers=workers
        )
        texts.append(out.read_bytes())
    assert texts[0] == texts[1]


@pytest.mark.parametrize("variant", LEARNED_VARIANTS)
def test_the_episode_loop_equals_its_plain_form(dataset, model_dir, variant):
    from emtp_bench.policy import SplitEpisodes, submission_text
    from reference_agents.learned.agent import LearnedAgent
    from reference_agents.learned.agent_reference import run_reference
    from reference_agents.learned.train import load_model

    model, _ = load_model(model_dir)
    episodes = SplitEpisodes(dataset / "test_unseen")
    agent = LearnedAgent(model, episodes.split, variant)
    for episode_id in episodes.episode_ids[:6]:
        fast = submission_text(agent.run(episode_id))
        assert fast == submission_text(run_reference(agent, episode_id)), episode_id


def test_train_then_run_on_the_tiny_build_gives_a_valid_submission(
    dataset, samples, tmp_path, capsys
):
    model_dir = tmp_path / "model"
    with pytest.raises(SystemExit) as done:
        agents_main(
            [
                "learn",
                "train",
                "--data",
                str(samples / "train"),
                "--valid",
                str(samples / "valid"),
                "--out",
                str(model_dir),
                "--epochs",
                "2",
                "--pretrain-epochs",
                "1",
                "--quiet",
            ]
        )
    assert done.value.code == 0
    assert "valid receptacle_accuracy" in capsys.readouterr().out
    out = tmp_path / "learned.jsonl"
    with pytest.raises(SystemExit) as ran:  # a click command exits, 0 on success
        agents_main(
            [
                "run",
                "--agent",
                "learned",
                "--model",
                str(model_dir),
                "--split",
                str(dataset / "test_unseen"),
                "--out",
                str(out),
                "--limit",
                "6",
                "--quiet",
            ]
        )
    assert ran.value.code == 0
    checked = validate(out, SplitData(dataset / "test_unseen"))
    assert checked.problems == []
    assert len(out.read_text().splitlines()) == 6
    with pytest.raises(SystemExit) as failed:
        agents_main(
            [
                "run",
                "--agent",
                "learned",
                "--model",
                str(tmp_path / "none"),
                "--split",
                str(dataset / "test_unseen"),
                "--out",
                str(out),
            ]
        )
    assert failed.value.code != 0
    assert "expected model.pt and config.json" in capsys.readouterr().err
    with pytest.raises(SystemExit) as bad:
        agents_main(
            [
                "run",
                "--agent",
                "learned-dtd",
                "--model",
                str(model_dir),
                "--split",
                str(dataset / "test_unseen"),
                "--out",
                str(out),
            ]
        )
    assert bad.value.code != 0
    assert "expected learned[-single]" in capsys.readouterr().err


def test_the_report_gains_the_learned_section(dataset, model_dir, tmp_path):
    from reference_agents.learned.run import run_learned
    from reference_agents.report import bar_chart, render

    runs = tmp_path / "runs"
    for variant in ("learned-dtd-dta", "learned-ftd-dta"):
        run_learned(
            dataset / "test_unseen",
            model_dir,
            runs / f"{variant}.jsonl",
            progress=False,
            variant=variant,
            workers=2,
        )
    text = render(dataset / "test_unseen", runs)
    chart = bar_chart(dataset / "test_unseen", runs, tmp_path / "report.png")
    assert chart.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    section = text[text.index("## The learned planner: Table III (FTD/DTD x FTA/DTA)") :]
    easy_dta = next(line for line in section.splitlines() if line.startswith("| Easy | DTA |"))
    assert "45.1 / 10.3" in easy_dta  # the paper's DTD-DTA Type I figure beside ours
    assert easy_dta.count(" - ") < easy_dta.count("|") - 3  # our cells are filled
    assert "| DTD over FTD |" in section


def test_the_chart_draws_learned_runs_beside_their_heuristic_counterparts():
    from reference_agents.learned.report import heuristic_counterpart, learned_bars

    assert heuristic_counterpart("learned-dtd-fta-nocomm") == "dtd-fta-nocomm"
    assert heuristic_counterpart("learned-single") == "single-dtd"
    scores = {
        "learned-single": {"overall": {"SPL": 0.1}},
        "learned-dtd-dta": {"overall": {"SPL": 0.25}},
        "dtd-dta": {"overall": {"SPL": 0.75}},
    }
    rows = learned_bars(scores, "SPL")
    assert [name for name, _, _ in rows] == ["learned-dtd-dta", "learned-single"]
    assert rows[0][1:] == (25.0, 75.0)
    assert rows[1][1] == 10.0 and rows[1][2] != rows[1][2]  # no single-dtd run: NaN
