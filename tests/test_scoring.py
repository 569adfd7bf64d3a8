"""The scorer: known answers, and adversarial submissions named for the attack they stop."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from split_fixture import (
    BREAD,
    FRIDGE,
    OPTIMAL,
    build_split,
    episode_row,
)

from emtp_bench.cli.main import cli
from emtp_bench.scoring.metrics import balance, spl, success_rate
from emtp_bench.scoring.score import score
from emtp_bench.scoring.submission import MAX_LINE_BYTES, SubmissionError


def line(episode_id: str, steps, **extra) -> str:
    return json.dumps({"episode_id": episode_id, "actions": steps, **extra}) + "\n"


def one_agent(actions):
    return [[a] for a in actions]


@pytest.fixture
def split(tmp_path):
    return build_split(tmp_path / "data")


def run(split, tmp_path, text: str | bytes):
    sub = tmp_path / "sub.jsonl"
    if isinstance(text, str):
        sub.write_text(text)
    else:
        sub.write_bytes(text)
    return score(split, sub, tmp_path / "out")


# known answers --------------------------------------------------------------------------------
def test_optimal_actions_score_one(split, tmp_path):
    report = run(split, tmp_path, line("heat-bread", one_agent(OPTIMAL)))
    assert report.scores["overall"]["SR"] == 1.0
    assert report.scores["overall"]["SPL"] == 1.0
    assert report.rows[0].success_step == len(OPTIMAL) == 10


def test_one_wait_prepended_scores_l_over_l_plus_one(split, tmp_path):
    report = run(split, tmp_path, line("heat-bread", one_agent(["Wait", *OPTIMAL])))
    assert report.scores["overall"]["SR"] == 1.0
    assert report.scores["overall"]["SPL"] == pytest.approx(10 / 11)


def test_last_action_dropped_fails(split, tmp_path):
    report = run(split, tmp_path, line("heat-bread", one_agent(OPTIMAL[:-1])))
    assert report.scores["overall"]["SR"] == 0.0
    assert report.rows[0].reason == "actions_exhausted"
    assert report.rows[0].detail == "Bread heated by Microwave"


def test_reports_are_written_and_loadable(split, tmp_path):
    run(split, tmp_path, line("heat-bread", one_agent(OPTIMAL)))
    results = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert results.loc[0, "success"] and results.loc[0, "spl"] == 1.0
    scores = json.loads((tmp_path / "out" / "scores.json").read_text())
    assert scores["by_task_type"]["I"]["SR"] == 1.0
    assert len(scores["provenance"]["submission_sha256"]) == 64
    assert "| Easy | 100.0 | 100.0 |" in (tmp_path / "out" / "table.md").read_text()


def test_missing_episode_counts_as_failure_and_is_listed(tmp_path):
    rows = [
        episode_row("heat-bread", [(0, 0, 0)], 10),
        episode_row("heat-bread-2", [(0, 0, 0)], 10),
    ]
    split = build_split(tmp_path / "data", rows)
    report = run(split, tmp_path, line("heat-bread", one_agent(OPTIMAL)))
    assert report.scores["overall"]["SR"] == 0.5
    assert report.missing == ["heat-bread-2"]
    assert report.scores["missing_episodes"] == ["heat-bread-2"]


def test_wrong_appliance_fails_and_credits_nothing(tmp_path):
    split = build_split(tmp_path / "data")
    # the Fridge cannot heat: the action fails; nothing counts
    report = run(
        split,
        tmp_path,
        line("heat-bread", one_agent([f"PickupObject {BREAD}", f"HeatObject {FRIDGE}"])),
    )
    assert not report.rows[0].success and not report.rows[0].lenient_success
    assert report.rows[0].failed_actions == 1


# metrics ----------------------------------------------------------------------------------------
def test_spl_guards_zero_and_follows_the_paper():
    assert spl(True, 10, 10) == 1.0
    assert spl(True, 10, 20) == 0.5
    assert spl(False, 10, 5) == 0.0
    assert spl(True, 0, 0) == 1.0
    assert spl(True, 10, 5) == 1.0  # D < L cannot beat the expert's bound
    assert success_rate([]) == 0.0
    assert balance([4, 2, 0]) == 0.0 and balance([4, 2, 2]) == 0.5 and balance([0, 0]) == 0.0


# adversarial submissions -------------------------------------------------------------------------
def _problems(split, tmp_path, text) -> str:
    with pytest.raises(SubmissionError) as info:
        run(split, tmp_path, text)
    return str(info.value)


def test_attack_claimed_success_is_rejected(split, tmp_path):
    text = _problems(split, tmp_path, line("heat-bread", [], success=True, spl=1.0))
    assert "unknown key(s) 'spl', 'success'" in text


def test_diagnostics_are_kept_when_well_formed_and_named_per_step_when_not(split, tmp_path):
    steps = one_agent(OPTIMAL)
    good = line(
        "heat-bread",
        steps,
        allocation=[["c0"]] * len(steps),
        predicted_receptacles=["Microwave", None, ["StoveBurner"]],
    )
    assert run(split, tmp_path, good).scores["overall"]["SR"] == 1.0
    bad = line("heat-bread", steps, allocation=[["c0"], "c1"], predicted_receptacles=[3])
    text = _problems(split, tmp_path, bad)
    assert "'allocation'[1]: expected a list of 1 strings/nulls (one per agent), got 'c1'" in text
    assert "'predicted_receptacles'[0]: expected a string, null or a list of 1" in text
    two = line("heat-bread", steps, allocation=[["c0", "c1"]])
    assert "'allocation'[0]: expected a list of 1" in _problems(split, tmp_path, two)
    text = _problems(split, tmp_path, line("heat-bread", steps, allocation="c0"))
    assert "'allocation' must be a list (per step), got str" in text


def test_attack_actions_for_a_nonexistent_agent(split, tmp_path):
    text = _problems(split, tmp_path, line("heat-bread", [["Wait", "Wait"]]))
    assert "line 1 (episode heat-bread): step 0: expected a list of 1 actions" in text


def test_attack_episode_repeated_twice(split, tmp_path):
    good = line("heat-bread", one_agent(OPTIMAL))
    text = _problems(split, tmp_path, good + line("heat-bread", one_agent(["Wait"])))
    assert "line 2 (episode heat-bread): repeats the episode of line 1" in text


def test_attack_10_mb_line(split, tmp_path):
    huge = line("heat-bread", one_agent(["Wait"] * (10 * MAX_LINE_BYTES // 8)))
    assert len(huge) > 10_000_000
    text = _problems(split, tmp_path, huge + line("heat-bread", one_agent(OPTIMAL)))
    assert f"line 1: longer than {MAX_LINE_BYTES} bytes" in text
    assert "line 2" not in text  # the next line is read and valid


def test_attack_non_utf8_bytes(split, tmp_path):
    text = _problems(split, tmp_path, b'{"episode_id": "heat-bread\xff", "actions": []}\n')
    assert "line 1: not UTF-8" in text


def test_attack_nan_in_numbers(split, tmp_path):
    text = _problems(split, tmp_path, '{"episode_id": "heat-bread", "actions": [], "x": NaN}\n')
    assert "NaN is not a valid JSON number" in text


def test_attack_object_from_another_scene(split, tmp_path):
    foreign = "Apple|+01.00|+00.90|+01.00"
    text = _problems(split, tmp_path, line("heat-bread", one_agent([f"PickupObject {foreign}"])))
    assert f"unknown object in this scene '{foreign}'" in text


def test_attack_unknown_episode_id_suggests(split, tmp_path):
    text = _problems(split, tmp_path, line("heat-bred", one_agent(OPTIMAL)))
    assert "unknown episode id 'heat-bred'. Did you mean 'heat-bread'?" in text


def test_attack_actions_after_stop_and_beyond_max_steps(split, tmp_path):
    text = _problems(split, tmp_path, line("heat-bread", one_agent(["Stop", "MoveAhead"])))
    assert "an action after Stop (use null)" in text
    text = _problems(split, tmp_path, line("heat-bread", one_agent(["Wait"] * 41)))
    assert "more than the episode's max_steps 40" in text


def test_every_problem_is_reported_at_once(split, tmp_path):
    bad = line("nope", []) + "not json\n" + line("heat-bread", [["Fly"]])
    text = _problems(split, tmp_path, bad)
    assert "3 problem(s)" in text
    assert "line 1" in text and "line 2: not valid JSON" in text and "unknown action 'Fly'" in text


def test_attack_success_never_credited_without_goal(split, tmp_path):
    # moving around and stopping never scores, whatever the submission says elsewhere
    report = run(split, tmp_path, line("heat-bread", one_agent(["MoveAhead", "Stop"])))
    assert report.rows[0].reason == "all_stopped"
    assert report.scores["overall"]["SPL"] == 0.0 and not math.isnan(report.rows[0].spl)


def test_score_cli_prints_table_and_errors_cleanly(split, tmp_path):
    sub = tmp_path / "sub.jsonl"
    sub.write_text(line("heat-bread", one_agent(OPTIMAL)))
    args = ["score", "--split", str(split), "--submission", str(sub), "--out", str(tmp_path / "o")]
    result = CliRunner().invoke(cli, [*args, "--quiet"])
    assert result.exit_code == 0, result.output
    assert "| Easy | 100.0 | 100.0 |" in result.output
    sub.write_text(line("heat-bread", [], claimed="yes"))
    result = CliRunner().invoke(cli, [*args, "--quiet"])
    assert result.exit_code == 2
    assert "Traceback" not in result.output and "unknown key(s) 'claimed'" in result.output
    missing = CliRunner().invoke(
        cli, ["score", "--split", str(tmp_path), "--submission", str(sub), "--out", "x"]
    )
    assert missing.exit_code == 2 and "episodes.parquet" in missing.output


# one spelling per action, masking, grouped problems, provenance ---------------------------------
@pytest.mark.parametrize(
    "variant",
    [
        f"PickupObject  {BREAD}",  # two spaces
        f"PickupObject\u00a0{BREAD}",  # a no-break space
        f"PickupObject\t{BREAD}",
        f" PickupObject {BREAD}",
        f"PickupObject {BREAD} ",
        "MoveAhead\n",
    ],
    ids=["double-space", "no-break-space", "tab", "leading", "trailing", "newline"],
)
def test_attack_whitespace_variants_of_an_action_are_problems(split, tmp_path, variant):
    steps = one_agent(OPTIMAL)
    steps[0 if "Pickup" in variant else 1] = [variant]
    text = _problems(split, tmp_path, line("heat-bread", steps))
    step = 0 if "Pickup" in variant else 1
    assert f"line 1 (episode heat-bread): step {step}, agent 0: " in text
    assert "1 problem in the submission" in text and "\n" not in text
    canonical = f"PickupObject {BREAD}" if "Pickup" in variant else "MoveAhead"
    assert f"{variant!r} is not the action's spelling; write {canonical!r}" in text


def test_attack_a_masked_object_is_named_as_removed_by_masking(tmp_path):
    rows = [episode_row("heat-bread-masked", [(0, 0, 0)], 10, removed_objects=[FRIDGE])]
    split = build_split(tmp_path / "data", rows)
    steps = one_agent([f"PickupObject {BREAD}", f"CoolObject {FRIDGE}"])
    text = _problems(split, tmp_path, line("heat-bread-masked", steps))
    assert f"step 1, agent 0: object '{FRIDGE}' was removed from this episode by masking" in text
    assert "unknown object" not in text


def test_attack_a_submission_for_another_split_is_one_grouped_problem(tmp_path):
    root = tmp_path / "data"
    test_split = build_split(root)
    valid = root / "valid_unseen"
    valid.mkdir()
    rows = [episode_row(f"valid-{n}", [(0, 0, 0)], 10, split="valid_unseen") for n in range(5)]
    from emtp_bench.io.parquet import write_records
    from emtp_bench.records.episode import EpisodeRow

    write_records(EpisodeRow, rows, valid / "episodes.parquet")
    text = "".join(line(f"valid-{n}", one_agent(OPTIMAL)) for n in range(5))
    problems = _problems(test_split, tmp_path, text)
    assert "1 problem in the submission: 5 unknown episode ids (lines 1-5)" in problems
    assert "e.g. 'valid-0', 'valid-1', 'valid-2'" in problems
    assert f"5 of them are episodes of {valid}: did you mean --split {valid}?" in problems


def test_success_at_exactly_max_steps_counts(tmp_path):
    split = build_split(tmp_path / "data", [episode_row("heat-bread", [(0, 0, 0)], 10, 10)])
    report = run(split, tmp_path, line("heat-bread", one_agent(OPTIMAL)))
    assert report.rows[0].success and report.rows[0].success_step == 10 == len(OPTIMAL)
    late = run(split, tmp_path, line("heat-bread", one_agent(["Wait", *OPTIMAL[:-1]])))
    assert not late.rows[0].success and late.rows[0].reason == "max_steps"


def test_scores_record_content_hashes_so_another_path_gives_the_same_bytes(
    split, tmp_path, monkeypatch
):
    sub = tmp_path / "sub.jsonl"
    sub.write_text(line("heat-bread", one_agent(OPTIMAL)))
    score(split, sub, tmp_path / "a")
    monkeypatch.chdir(split)
    score(Path("."), Path(os.path.relpath(sub)), tmp_path / "b")  # the same files, typed anew
    for name in ("scores.json", "table.md", "results.parquet"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    provenance = json.loads((tmp_path / "a" / "scores.json").read_text())["provenance"]
    assert str(tmp_path) not in json.dumps(provenance)
    assert provenance["split_name"] == split.name
    assert set(provenance) == {
        "split_name",
        "split_manifest_sha256",
        "episodes_sha256",
        "submission_sha256",
        "versions",
    }


def test_table_md_has_the_title_the_command_prints(split, tmp_path):
    sub = tmp_path / "my-agent.jsonl"
    sub.write_text(line("heat-bread", one_agent(OPTIMAL)))
    out = tmp_path / "o"
    args = ["score", "--split", str(split), "--submission", str(sub), "--out", str(out)]
    result = CliRunner().invoke(cli, [*args, "--quiet"])
    assert result.exit_code == 0, result.output
    table = (out / "table.md").read_text()
    assert table.startswith("### my-agent.jsonl\n")
    assert table in result.output
