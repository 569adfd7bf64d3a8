"""``emtp-bench mine`` and ``kb show`` on small fixture checkouts, good and bad.

Every failure must be one ``Error: ...`` line naming the problem and a non-zero exit code,
never a traceback.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import alfred_fixtures as af
import pandas as pd
import pytest
from click.testing import CliRunner, Result

from emtp_bench.cli.main import cli
from emtp_bench.kb.build import source_digest

ANSI_RESET = "\x1b[0m"
KB_FILES = [
    "triples.parquet",
    "followups.parquet",
    "affordances.parquet",
    "placement.parquet",
    "lexicon.parquet",
    "room_types.parquet",
    "room_sizes.parquet",
    "manifest.json",
]


def run(*args: str) -> Result:
    return CliRunner().invoke(cli, list(args))


def run_mine(alfred: Path, out: Path, *extra: str) -> Result:
    return run(
        "mine", "--alfred", str(alfred), "--out", str(out), "--quiet", "--workers", "1", *extra
    )


def squash(text: str) -> str:
    """Output with runs of whitespace made single (tables wrap to the console width)."""
    return re.sub(r"\s+", " ", text)


def assert_one_error_line(result: Result, *fragments: str) -> str:
    """A clean failure: SystemExit with code 2 and exactly one 'Error: ...' line."""
    assert "Traceback" not in result.output
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    line = lines[0]
    assert ANSI_RESET not in line
    assert line.startswith("Error: ")
    for fragment in fragments:
        assert fragment in line
    return line


def split_row(output: str, split: str) -> tuple[int, int, int]:
    """(files, kept, dropped) of ``split`` in the 'Trajectories read' table."""
    match = re.search(rf"│ {split}\s+│\s+(\d+) │\s+(\d+) │\s+(\d+) │", output)
    assert match, output
    return tuple(int(g) for g in match.groups())


# ---------------------------------------------------------------------------------------
# a good checkout (mined once for the module)


@pytest.fixture(scope="module")
def mined(tmp_path_factory):
    root = tmp_path_factory.mktemp("alfred")
    af.build_checkout(root)
    out = tmp_path_factory.mktemp("kb") / "kb"
    result = run_mine(root, out)
    return root, out, result


def test_mine_succeeds_on_a_fixture_checkout(mined):
    _root, out, result = mined
    assert result.exit_code == 0, result.output
    assert result.exception is None
    assert "Traceback" not in result.output
    assert split_row(result.output, "train") == (5, 5, 0)
    assert split_row(result.output, "valid_seen") == (1, 1, 0)
    assert split_row(result.output, "tests_seen") == (1, 1, 0)
    assert "Dropped: none" in result.output
    n_triples = len(pd.read_parquet(out / "triples.parquet"))
    assert (
        f"Trajectories with a plan: 6; triples: {n_triples} (9 attested, {n_triples - 9} prior); "
        "floor plans: 2; sentences parsed: 8"
    ) in result.output
    assert result.output.rstrip().endswith(f"Knowledge base written to {out}")
    for name in KB_FILES:
        assert (out / name).is_file(), name


def test_mined_triples_are_the_task_level_ones(mined):
    _root, out, _result = mined
    triples = pd.read_parquet(out / "triples.parquet")
    attested = triples[triples["source"] == "alfred"]
    got = {
        (r.action, r.object, r.receptacle): (int(r.count), int(r.count_sliced))
        for r in attested.itertuples(index=False)
    }
    assert got == af.EXPECTED_TRIPLES
    # the auxiliary knife put and the thrown apple are not put triples
    assert attested[attested["object"] == "Knife"].empty
    assert attested[(attested["action"] == "put") & (attested["object"] == "Apple")].empty
    # attested receptacles rank first, ties broken by name
    mug = attested[(attested["action"] == "put") & (attested["object"] == "Mug")]
    assert list(zip(mug["receptacle"], mug["rank"], strict=True)) == [("Cabinet", 1), ("Desk", 2)]
    prior = triples[triples["source"] == "prior"]
    assert (prior["count"] == 0).all() and (prior["count_sliced"] == 0).all()
    heat_bread = triples[(triples["action"] == "heat") & (triples["object"] == "Bread")]
    assert heat_bread.iloc[0][["receptacle", "count", "rank", "source"]].tolist() == [
        "Microwave",
        1,
        1,
        "alfred",
    ]
    assert (heat_bread[heat_bread["source"] == "prior"]["rank"] > 1).all()


def test_mined_followups_placement_rooms_and_manifest(mined):
    root, out, _result = mined
    followups = pd.read_parquet(out / "followups.parquet")
    got = {
        (r.process_action, r.object, r.process_receptacle, r.put_receptacle): int(r.count)
        for r in followups.itertuples(index=False)
    }
    assert got == af.EXPECTED_FOLLOWUPS
    placement = pd.read_parquet(out / "placement.parquet")
    attested = placement[placement["source"] == "alfred"]
    got = {(r.receptacle, r.object): int(r.count) for r in attested.itertuples(index=False)}
    assert got == af.EXPECTED_PLACEMENT
    sizes = pd.read_parquet(out / "room_sizes.parquet")
    assert sizes.to_dict("records") == [
        {
            "floor_plan": "FloorPlan1",
            "room_kind": "kitchen",
            "reachable_cells": 4,
            "width_cells": 3,
            "depth_cells": 2,
        },
        {
            "floor_plan": "FloorPlan301",
            "room_kind": "bedroom",
            "reachable_cells": 2,
            "width_cells": 2,
            "depth_cells": 1,
        },
    ]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["provenance"] == {
        "source": "alfred",
        "splits": ["train", "valid_seen", "tests_seen"],
        "trajectories_read": {"train": 5, "valid_seen": 1, "tests_seen": 1},
        "trajectories_with_plan": 6,
        "dropped": {},
        "floor_plans": 2,
        "sentences_parsed": 8,
        "floor_plans_mined": ["FloorPlan1", "FloorPlan301"],
        "trajectories_skipped_by_floor_plan": 0,
        "sources_sha256": source_digest(root, ["train", "valid_seen", "tests_seen"], None),
        "human_evidence": "Housekeep (Kant et al., ECCV 2022; MIT), see human_votes",
    }


def test_kb_show_on_the_mined_kb(mined):
    _root, out, _result = mined
    result = run("kb", "show", "heat", "Bread", "--kb", str(out))
    assert result.exit_code == 0, result.output
    assert result.output.startswith("heat Bread\n")
    rows = re.findall(r"│\s+(\d+) │ (\w+)\s+│\s+(\d+) │ (\w+)\s+│", result.output)
    triples = pd.read_parquet(out / "triples.parquet")
    expected = triples[(triples["action"] == "heat") & (triples["object"] == "Bread")]
    assert rows == [
        (str(r.rank), r.receptacle, str(r.count), r.source)
        for r in expected.sort_values("rank").itertuples(index=False)
    ]
    assert rows[0] == ("1", "Microwave", "1", "alfred")


def test_kb_show_unknown_object_type_suggests(mined):
    _root, out, _result = mined
    result = run("kb", "show", "heat", "Bred", "--kb", str(out))
    assert_one_error_line(result, "unknown AI2-THOR object type 'Bred'", "Did you mean 'Bread'")


def test_kb_show_unknown_action_suggests(mined):
    _root, out, _result = mined
    result = run("kb", "show", "haet", "Bread", "--kb", str(out))
    assert_one_error_line(result, "unknown action 'haet'", "Did you mean 'heat'")


def test_mine_only_the_requested_splits(mined, tmp_path):
    root, _out, _result = mined
    result = run_mine(root, tmp_path / "kb", "--splits", "valid_seen, tests_seen")
    assert result.exit_code == 0, result.output
    assert split_row(result.output, "valid_seen") == (1, 1, 0)
    assert split_row(result.output, "tests_seen") == (1, 1, 0)
    assert "│ train" not in result.output
    assert "Trajectories with a plan: 1;" in result.output
    assert "(0 attested," in result.output


# ---------------------------------------------------------------------------------------
# bad trajectory files


@pytest.fixture
def checkout(tmp_path) -> tuple[Path, dict[str, Path]]:
    root = tmp_path / "alfred"
    return root, af.build_checkout(root)


def _truncate(path: Path) -> None:
    text = path.read_text()
    path.write_text(text[: len(text) // 2])


def _rel(root: Path, path: Path) -> str:
    return path.relative_to(root).as_posix()


def test_truncated_json_stops_with_one_error_line(checkout, tmp_path):
    root, files = checkout
    _truncate(files["clean"])
    out = tmp_path / "kb"
    result = run_mine(root, out)
    assert_one_error_line(result, _rel(root, files["clean"]), "expected valid UTF-8 JSON")
    assert not (out / "manifest.json").exists()


@pytest.mark.parametrize("mode", ["skip", "warn"])
def test_truncated_json_is_dropped_and_counted(checkout, tmp_path, mode):
    root, files = checkout
    _truncate(files["clean"])
    out = tmp_path / "kb"
    result = run_mine(root, out, "--on-bad", mode)
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    assert split_row(result.output, "train") == (5, 4, 1)
    assert f"Dropped by reason (--on-bad {mode})" in result.output
    assert re.search(r"│ invalid_json\s+│\s+1 │", result.output), result.output
    # the clean task's two triples and two sentences are gone
    assert "Trajectories with a plan: 5;" in result.output
    assert "(7 attested," in result.output
    assert "sentences parsed: 6" in result.output
    warning = f"warning: {_rel(root, files['clean'])}: expected valid UTF-8 JSON"
    assert (warning in result.output) == (mode == "warn")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["provenance"]["dropped"] == {"invalid_json": 1}
    assert manifest["provenance"]["trajectories_read"] == {
        "train": 4,
        "valid_seen": 1,
        "tests_seen": 1,
    }
    triples = pd.read_parquet(out / "triples.parquet")
    assert triples[(triples["object"] == "Mug") & (triples["source"] == "alfred")][
        ["action", "receptacle"]
    ].values.tolist() == [["put", "Desk"]]


def test_wrong_type_in_pddl_params_stops_with_one_error_line(checkout, tmp_path):
    root, files = checkout
    data = json.loads(files["heat"].read_text())
    data["pddl_params"]["object_target"] = 3
    files["heat"].write_text(json.dumps(data))
    result = run_mine(root, tmp_path / "kb")
    line = assert_one_error_line(result)
    assert line == (
        f"Error: {_rel(root, files['heat'])}: "
        "field 'pddl_params.object_target': expected a string (object type), got int 3"
    )


def test_wrong_type_in_pddl_params_under_skip(checkout, tmp_path):
    root, files = checkout
    data = json.loads(files["heat"].read_text())
    data["pddl_params"]["object_target"] = 3
    files["heat"].write_text(json.dumps(data))
    result = run_mine(root, tmp_path / "kb", "--on-bad", "skip")
    assert result.exit_code == 0, result.output
    assert re.search(r"│ wrong_type:pddl_params\s+│\s+1 │", result.output), result.output
    assert split_row(result.output, "train") == (5, 4, 1)


def test_missing_scene_stops_with_one_error_line(checkout, tmp_path):
    root, files = checkout
    data = json.loads(files["look"].read_text())
    del data["scene"]
    files["look"].write_text(json.dumps(data))
    result = run_mine(root, tmp_path / "kb")
    assert_one_error_line(
        result, _rel(root, files["look"]), "field 'scene'", "got nothing (field missing)"
    )


def test_unknown_object_pose_under_skip_keeps_the_file(checkout, tmp_path):
    root, files = checkout
    data = json.loads(files["heat"].read_text())
    data["scene"]["object_poses"].append(af.pose("Bredd_0000aaaa", 1.0, 0.9, -1.0))
    files["heat"].write_text(json.dumps(data))
    strict = run_mine(root, tmp_path / "kb1")
    assert_one_error_line(strict, "field 'scene.object_poses[1].objectName'", "'Bredd'")
    result = run_mine(root, tmp_path / "kb2", "--on-bad", "skip")
    assert result.exit_code == 0, result.output
    assert split_row(result.output, "train") == (5, 5, 0)
    assert re.search(r"│ object_pose_unknown_type\s+│\s+1 │", result.output), result.output
    assert "(9 attested," in result.output


# ---------------------------------------------------------------------------------------
# bad layouts


def test_malformed_openable_json_stops_with_one_error_line(checkout, tmp_path):
    root, _files = checkout
    _truncate(root / af.LAYOUT_DIR / "FloorPlan301-openable.json")
    result = run_mine(root, tmp_path / "kb")
    assert_one_error_line(result, "gen/layouts/FloorPlan301-openable.json", "valid UTF-8 JSON")


def test_bad_layout_shape_under_skip_is_counted(checkout, tmp_path):
    root, _files = checkout
    af.write_layout(root, 301, reachable=[[1.0, 2.0, 3.0]])
    strict = run_mine(root, tmp_path / "kb1")
    assert_one_error_line(strict, "gen/layouts/FloorPlan301-layout.npy", "got shape (1, 3)")
    result = run_mine(root, tmp_path / "kb2", "--on-bad", "skip")
    assert result.exit_code == 0, result.output
    assert re.search(r"│ layout_unreadable\s+│\s+1 │", result.output), result.output
    assert "floor plans: 1;" in result.output
    sizes = pd.read_parquet(tmp_path / "kb2" / "room_sizes.parquet")
    assert sizes["floor_plan"].tolist() == ["FloorPlan1"]


def test_empty_layout_file_stops_with_one_error_line(checkout, tmp_path):
    root, _files = checkout
    (root / af.LAYOUT_DIR / "FloorPlan1-layout.npy").write_bytes(b"")
    result = run_mine(root, tmp_path / "kb")
    assert_one_error_line(result, "gen/layouts/FloorPlan1-layout.npy")


# ---------------------------------------------------------------------------------------
# not a checkout, bad options


def test_empty_directory_is_not_a_checkout(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    result = run_mine(empty, tmp_path / "kb")
    assert_one_error_line(
        result,
        f"{empty}: not an ALFRED checkout: neither data/json_2.1.0/ nor gen/layouts/ exists",
    )
    assert not (tmp_path / "kb").exists()


def test_checkout_without_split_directories(tmp_path):
    root = tmp_path / "alfred"
    (root / af.JSON_DIR).mkdir(parents=True)
    result = run_mine(root, tmp_path / "kb")
    assert_one_error_line(
        result, f"{root / af.JSON_DIR}: expected at least one split directory with trajectories"
    )


def test_path_that_is_not_an_alfred_checkout(tmp_path):
    other = tmp_path / "project"
    (other / "src").mkdir(parents=True)
    (other / "README.md").write_text("# not ALFRED\n")
    result = run_mine(other, tmp_path / "kb")
    assert_one_error_line(result, f"{other}: not an ALFRED checkout")


def test_file_path_is_not_a_checkout(tmp_path):
    path = tmp_path / "traj_data.json"
    path.write_text("{}")
    result = run_mine(path, tmp_path / "kb")
    assert_one_error_line(result, f"{path}: not a directory (expected an ALFRED checkout)")


def test_nonexistent_path(tmp_path):
    missing = tmp_path / "no" / "such" / "alfred"
    result = run_mine(missing, tmp_path / "kb")
    assert_one_error_line(result, f"{missing}: not a directory (expected an ALFRED checkout)")


def test_unknown_split_name_suggests_the_close_one(checkout, tmp_path):
    root, _files = checkout
    result = run_mine(root, tmp_path / "kb", "--splits", "trian")
    line = assert_one_error_line(result)
    assert line == "Error: unknown ALFRED split 'trian'. Did you mean 'train'?"


def test_known_split_missing_from_the_checkout(checkout, tmp_path):
    root, _files = checkout
    result = run_mine(root, tmp_path / "kb", "--splits", "train,valid_unseen")
    assert_one_error_line(result, "split directory data/json_2.1.0/valid_unseen/ is missing")


def test_unknown_on_bad_mode_is_a_usage_error(checkout, tmp_path):
    root, _files = checkout
    result = run_mine(root, tmp_path / "kb", "--on-bad", "ignore")
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "Invalid value for '--on-bad'" in result.output


def test_error_line_has_no_escape_codes(tmp_path):
    result = run_mine(tmp_path / "missing", tmp_path / "kb")
    assert result.exit_code == 2
    assert "\x1b" not in result.output
