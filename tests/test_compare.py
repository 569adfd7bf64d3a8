"""Leaderboard-grade scores: ``scores.json`` follows its schema (one definition of the
figures), carries intervals overall and per cell, and ``emtp-bench compare`` ranks
reports with paired differences on shared episodes."""

from __future__ import annotations

import csv
import io
import json

import jsonschema
import pytest
from click.testing import CliRunner
from tiny_build import tiny_build

from emtp_bench.cli.main import cli
from emtp_bench.errors import InputError
from emtp_bench.records.scores import FIGURES, SCORES_JSON_SCHEMA
from emtp_bench.resources import data_dir
from emtp_bench.scoring.compare import leaderboard, read_report
from emtp_bench.scoring.score import check_scores, per_episode_figures, score


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """Score reports of the tiny test split: the expert, and the expert with every other
    episode left out (missing episodes fail)."""
    dataset = tiny_build(tmp_path_factory)[0]
    root = tmp_path_factory.mktemp("compare")
    expert = root / "expert.jsonl"
    result = CliRunner().invoke(
        cli, ["expert", "--split", str(dataset / "test_unseen"), "--out", str(expert)]
    )
    assert result.exit_code == 0, result.output
    lines = expert.read_text().splitlines(keepends=True)
    half = root / "half.jsonl"
    half.write_text("".join(lines[::2]))
    out = {}
    for name, sub in (("expert", expert), ("half", half)):
        score(dataset / "test_unseen", sub, root / name)
        out[name] = root / name
    return out, len(lines)


def test_figures_have_one_definition():
    assert list(per_episode_figures([])) == list(FIGURES)


def test_committed_schema_is_the_definition():
    committed = json.loads((data_dir("schemas") / "scores.schema.json").read_text())
    assert committed == json.loads(json.dumps(SCORES_JSON_SCHEMA))


def test_scores_json_follows_its_schema_with_intervals_per_cell(reports):
    paths, _ = reports
    scores = json.loads((paths["expert"] / "scores.json").read_text())
    jsonschema.Draft202012Validator(SCORES_JSON_SCHEMA).validate(scores)
    cells = scores["by_setting_and_type"]
    assert cells
    for group in [scores["overall"], *cells.values(), *scores["by_mask_level"].values()]:
        for figure in ("SR", "SPL"):
            ci = group["ci95"][figure]
            if group["tasks"] >= 2:
                assert ci[0] <= group[figure] <= ci[1]
            else:
                assert ci is None


def test_a_malformed_report_is_refused_in_one_line(reports):
    paths, _ = reports
    scores = json.loads((paths["expert"] / "scores.json").read_text())
    scores["overall"]["SR"] = 1.5
    with pytest.raises(InputError, match=r"field 'overall/SR'.*1\.5 is greater than"):
        check_scores(scores)


def test_leaderboard_ranks_and_pairs_on_shared_episodes(reports):
    paths, n = reports
    board = leaderboard([read_report(paths["half"]), read_report(paths["expert"])])
    assert [r.name for r in board.reports] == ["expert", "half"]
    pair = board.to_next[0]
    assert pair.episodes == n
    missing = n - len(range(0, n, 2))
    assert pair.difference == pytest.approx(missing / n)  # the expert is within 2 L everywhere
    assert pair.low <= pair.difference <= pair.high
    assert pair.significant
    assert board.to_next[1] is None


def test_compare_prints_markdown_and_csv(reports, tmp_path):
    paths, n = reports
    runner = CliRunner()
    md = runner.invoke(cli, ["compare", str(paths["half"]), str(paths["expert"])])
    assert md.exit_code == 0, md.output
    lines = md.output.splitlines()
    assert lines[0].startswith("| Rank | Submission | Episodes | SR@2L | SR | SPL")
    assert lines[2].startswith("| 1 | expert | ") and lines[3].startswith("| 2 | half | ")
    assert lines[2].endswith(" * |")
    out = tmp_path / "board.csv"
    text = runner.invoke(
        cli,
        ["compare", str(paths["expert"]), str(paths["half"]), "--format", "csv", "--out", str(out)],
    )
    assert text.exit_code == 0, text.output
    rows = list(csv.DictReader(io.StringIO(text.output)))
    assert [r["submission"] for r in rows] == ["expert", "half"]
    assert rows[0]["to_next_significant"] == "true"
    assert int(rows[0]["to_next_episodes"]) == n
    assert float(rows[0]["SR"]) == 1.0
    assert out.read_text() == text.output
    again = runner.invoke(
        cli, ["compare", str(paths["half"]), str(paths["expert"]), "--format", "csv"]
    )
    assert again.output == text.output  # seeded: the same reports give the same table


def test_compare_refuses_a_directory_without_scores(tmp_path):
    result = CliRunner().invoke(cli, ["compare", str(tmp_path)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "a score report directory holding scores.json" in result.output
