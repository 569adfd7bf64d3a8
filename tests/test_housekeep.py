"""Housekeep human votes: the mapping, the reader's errors, the aggregation, the shipped table."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import jsonschema
import pandas as pd
import pytest
from click.testing import CliRunner
from parquet_files import assert_same_parquet

from emtp_bench.cli.main import cli
from emtp_bench.errors import InputError
from emtp_bench.io.parquet import read_table
from emtp_bench.kb.housekeep import (
    HousekeepMapping,
    coverage,
    coverage_counts,
    derive_from_housekeep,
    read_human_votes,
    read_votes,
    shipped_path,
    task_types,
)
from emtp_bench.kb.store import bundled_dir
from emtp_bench.kb.vocab import OBJECT_TYPES, PICKUPABLE, RECEPTACLES, ROOM_KINDS
from emtp_bench.records.kb import HumanVoteRow, TripleRow
from emtp_bench.schema import json_schema

HEADER = "object,room,receptacle,correct,misplaced,implausible,mean_correct_rank"
FAKE_PAIRS = [
    ("kitchen", "top_cabinet"),
    ("kitchen", "bottom_cabinet"),
    ("kitchen", "sink"),
    ("living_room", "bottom_cabinet"),
    ("bedroom", "bottom_cabinet"),
    ("bathroom", "sink"),
]
FAKE_MAPPING = {
    "objects": {
        "Pan": {"categories": ["pan", "skillet"], "match": "direct"},
        "PepperShaker": {"categories": ["salt_shaker"], "match": "proxy", "note": "kept together"},
        "Egg": {"categories": [], "note": "none in Housekeep"},
    },
    "receptacles": {
        "Cabinet": {"categories": ["top_cabinet", "bottom_cabinet"], "match": "direct"},
        "SinkBasin": {"categories": ["sink"], "match": "direct"},
    },
}


def write_votes(root: Path, votes: dict[tuple[str, str, str], tuple[int, int, int]]) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    lines = [HEADER] + [f"{o},{r},{c},{a},{b},{d},1.0" for (o, r, c), (a, b, d) in votes.items()]
    (root / "votes.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return root


def fake_votes() -> dict[tuple[str, str, str], tuple[int, int, int]]:
    """Every (object, room, receptacle) of the fake grid: 5 correct, 3 misplaced, 2 implausible."""
    objects = ["pan", "skillet", "salt_shaker"]
    return {(o, r, c): (5, 3, 2) for o, (r, c) in itertools.product(objects, FAKE_PAIRS)}


def error_of(root: Path) -> str:
    with pytest.raises(InputError) as info:
        read_votes(root)
    return str(info.value)


# --- without the data: the reader's errors -------------------------------------------------


def test_missing_directory_or_file_is_named(tmp_path):
    message = error_of(tmp_path / "nowhere")
    assert "votes.csv" in message and "expected an existing votes.csv" in message
    assert "votes.csv" in error_of(tmp_path)


def test_missing_column_is_named(tmp_path):
    (tmp_path / "votes.csv").write_text("object,room,receptacle,correct,misplaced\npan,a,b,5,5\n")
    message = error_of(tmp_path)
    assert "votes.csv: field 'implausible'" in message and "no such column" in message


def test_non_integer_vote_names_line_and_field(tmp_path):
    votes = fake_votes()
    path = write_votes(tmp_path, votes) / "votes.csv"
    lines = path.read_text().splitlines()
    lines[2] = lines[2].replace(",5,3,2,", ",x,3,2,")
    path.write_text("\n".join(lines) + "\n")
    message = error_of(tmp_path)
    assert "votes.csv:3: field 'correct'" in message and "got 'x'" in message


@pytest.mark.parametrize(
    "edit, expected",
    [
        (lambda v: v.update({next(iter(v)): (5, 3, 3)}), "correct + misplaced + implausible = 10"),
        (lambda v: v.update({next(iter(v)): (11, 0, 0)}), "integer vote count from 0 to 10"),
        (lambda v: v.pop(next(iter(v))), "a row for every object and (room, receptacle) pair"),
    ],
)
def test_malformed_votes_are_reported(tmp_path, edit, expected):
    votes = fake_votes()
    edit(votes)
    assert expected in error_of(write_votes(tmp_path, votes))


def test_repeated_row_is_reported(tmp_path):
    path = write_votes(tmp_path, fake_votes()) / "votes.csv"
    lines = path.read_text().splitlines()
    path.write_text("\n".join([*lines, lines[1]]) + "\n")
    assert "one row per (object, room, receptacle)" in error_of(tmp_path)


def test_cli_error_is_one_line(tmp_path):
    result = CliRunner().invoke(cli, ["kb", "housekeep", "--housekeep", str(tmp_path)])
    assert result.exit_code == 2
    assert result.output.strip().count("\n") == 0 and "Traceback" not in result.output
    assert "votes.csv" in result.output


# --- without the data: the mapping and the aggregation rule --------------------------------


def test_mapping_covers_the_vocabulary_and_the_task_types():
    mapping = HousekeepMapping.load()
    assert set(mapping.objects) == set(PICKUPABLE)
    assert set(mapping.receptacles) == set(RECEPTACLES)
    assert set(mapping.objects) | set(mapping.receptacles) <= OBJECT_TYPES
    task_objects, task_receptacles = task_types()
    assert task_objects <= set(mapping.objects)
    assert task_receptacles <= set(mapping.receptacles)
    for entry in [*mapping.objects.values(), *mapping.receptacles.values()]:
        assert (entry.match is None) == (not entry.categories)
        if entry.match != "direct":
            assert entry.note, entry.type


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda m: m["objects"].update({"Tomatoe": {"categories": []}}), "objects.Tomatoe"),
        (lambda m: m["objects"]["PepperShaker"].pop("note"), "objects.PepperShaker.note"),
        (lambda m: m["objects"]["Egg"].update({"match": "proxy"}), "objects.Egg.match"),
        (lambda m: m["receptacles"]["Cabinet"].update({"match": "maybe"}), "Cabinet.match"),
    ],
)
def test_malformed_mapping_is_reported(edit, field):
    body = {k: {t: dict(e) for t, e in v.items()} for k, v in FAKE_MAPPING.items()}
    edit(body)
    with pytest.raises(InputError) as info:
        HousekeepMapping.parse(body, "map.yaml")
    assert str(info.value).startswith("map.yaml: field '") and field in str(info.value)


def test_mapped_category_absent_from_votes_is_reported(tmp_path):
    votes = {k: v for k, v in fake_votes().items() if k[0] != "skillet"}
    write_votes(tmp_path, votes)
    mapping = HousekeepMapping.parse(FAKE_MAPPING, "map.yaml")
    with pytest.raises(InputError) as info:
        derive_from_housekeep(tmp_path, mapping)
    assert "objects.Pan.categories" in str(info.value) and "skillet" in str(info.value)


def test_aggregation_pools_objects_and_picks_one_receptacle(tmp_path):
    votes = fake_votes()
    votes[("pan", "kitchen", "top_cabinet")] = (9, 1, 0)  # top: 9 + 5 = 14 correct, 2 impl.
    votes[("skillet", "kitchen", "bottom_cabinet")] = (9, 0, 1)  # bottom: 5 + 9 = 14, 3 impl.
    votes[("salt_shaker", "kitchen", "top_cabinet")] = (4, 4, 2)  # tie on correct and
    votes[("salt_shaker", "kitchen", "bottom_cabinet")] = (4, 4, 2)  # implausible: by name
    mapping = HousekeepMapping.parse(FAKE_MAPPING, "map.yaml")
    rows = derive_from_housekeep(write_votes(tmp_path, votes), mapping)
    by_key = {(r.object, r.room, r.receptacle): r for r in rows}
    # Egg has no categories; sinks only in kitchen and bathroom; cabinets in all but bathroom.
    assert sorted(by_key) == sorted(
        [(o, "kitchen", "Cabinet") for o in ("Pan", "PepperShaker")]
        + [(o, "kitchen", "SinkBasin") for o in ("Pan", "PepperShaker")]
        + [(o, "bathroom", "SinkBasin") for o in ("Pan", "PepperShaker")]
        + [(o, r, "Cabinet") for o in ("Pan", "PepperShaker") for r in ("living_room", "bedroom")]
    )
    pan = by_key[("Pan", "kitchen", "Cabinet")]
    assert (pan.receptacle_category, pan.correct, pan.misplaced, pan.implausible) == (
        "top_cabinet",
        14,
        4,
        2,
    )
    assert pan.annotators == 20 and pan.object_categories == ["pan", "skillet"]
    assert pan.match == "direct" and pan.source == "housekeep"
    shaker = by_key[("PepperShaker", "kitchen", "Cabinet")]
    assert shaker.receptacle_category == "bottom_cabinet" and shaker.match == "proxy"
    assert shaker.annotators == 10
    assert rows == sorted(rows, key=lambda r: (r.object, r.room, r.receptacle))


def test_coverage_lists_every_object_type_of_the_bundled_triples():
    triples = read_table(bundled_dir() / "triples.parquet", TripleRow).to_pandas()
    cov = coverage()
    objects = {r.type: r for r in cov if r.kind == "object"}
    assert set(triples["object"]) <= set(objects)
    assert all(objects[t].used_by_tasks for t in set(triples["object"]))
    for r in cov:
        assert r.evidence in ("direct", "proxy", "none")
        if not r.categories:
            assert r.evidence == "none" and r.rows == 0
        else:
            assert r.evidence != "none" and set(r.rooms) <= set(ROOM_KINDS)
    counts = coverage_counts(cov, "object")
    assert sum(counts.values()) == len(set(triples["object"]))


def test_shipped_table_is_consistent():
    rows = read_human_votes()
    validator = jsonschema.Draft202012Validator(json_schema(HumanVoteRow))
    for row in rows[:50]:
        validator.validate(dataclasses.asdict(row))
    assert rows and all(r.correct + r.misplaced + r.implausible == r.annotators for r in rows)
    assert all(r.room in ROOM_KINDS and r.source == "housekeep" for r in rows)
    keys = [(r.object, r.room, r.receptacle) for r in rows]
    assert keys == sorted(set(keys))


# --- with the real data ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def real_votes(housekeep_root) -> pd.DataFrame:
    return pd.read_csv(housekeep_root / "votes.csv")


def expected_row(votes: pd.DataFrame, objects: list[str], room: str, receptacles: list[str]):
    """(category, correct, misplaced, implausible) by the documented rule, from votes.csv."""
    sub = votes[(votes.room == room) & votes.object.isin(objects)]
    pooled = sub.groupby("receptacle")[["correct", "misplaced", "implausible"]].sum()
    pooled = pooled.loc[[c for c in receptacles if c in pooled.index]].reset_index()
    best = pooled.sort_values(
        ["correct", "implausible", "receptacle"], ascending=[False, True, True]
    ).iloc[0]
    return (best.receptacle, int(best.correct), int(best.misplaced), int(best.implausible))


@pytest.mark.housekeep
def test_rederiving_reproduces_the_shipped_table(housekeep_root, tmp_path):
    out = tmp_path / "human_votes.parquet"
    result = CliRunner().invoke(
        cli, ["kb", "housekeep", "--housekeep", str(housekeep_root), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "rows" in result.output and "direct" in result.output
    assert_same_parquet(out, shipped_path())


@pytest.mark.housekeep
def test_mapping_categories_exist_in_housekeep(housekeep_root):
    objects = set((housekeep_root / "objects.txt").read_text().split())
    text = (housekeep_root / "room_receptacles.txt").read_text()
    pairs = {tuple(line.split("|")) for line in text.split()}
    receptacles = {c for _, c in pairs}
    mapping = HousekeepMapping.load()
    for entry in mapping.objects.values():
        assert set(entry.categories) <= objects, entry.type
    for entry in mapping.receptacles.values():
        assert set(entry.categories) <= receptacles, entry.type
        if entry.categories:  # some room of ours has it, or the mapping gives no evidence
            assert any((room, c) in pairs for room in ROOM_KINDS for c in entry.categories)
    assert {r for r, _ in pairs} >= set(ROOM_KINDS)


@pytest.mark.housekeep
@pytest.mark.parametrize(
    "obj, room, rec",
    [
        ("Pan", "kitchen", "StoveBurner"),
        ("Pan", "kitchen", "Cabinet"),
        ("Tomato", "kitchen", "Fridge"),
        ("Book", "living_room", "Shelf"),
        ("SoapBottle", "bathroom", "Cabinet"),
        ("RemoteControl", "bedroom", "SideTable"),
        ("Watch", "bedroom", "Drawer"),
    ],
)
def test_known_rows_follow_the_rule(housekeep_root, real_votes, obj, room, rec):
    mapping = HousekeepMapping.load()
    rows = {(r.object, r.room, r.receptacle): r for r in read_human_votes()}
    row = rows[(obj, room, rec)]
    cats = list(mapping.objects[obj].categories)
    expected = expected_row(real_votes, cats, room, list(mapping.receptacles[rec].categories))
    assert (row.receptacle_category, row.correct, row.misplaced, row.implausible) == expected
    assert row.annotators == 10 * len(cats) and row.object_categories == cats
    both_direct = mapping.objects[obj].match == mapping.receptacles[rec].match == "direct"
    assert row.match == ("direct" if both_direct else "proxy")


@pytest.mark.housekeep
def test_rows_exist_exactly_where_the_room_has_the_receptacle(housekeep_root, real_votes):
    mapping = HousekeepMapping.load()
    present = set(zip(real_votes.room, real_votes.receptacle, strict=True))
    expected = {
        (o.type, room, r.type)
        for o in mapping.objects.values()
        if o.categories
        for room in ROOM_KINDS
        for r in mapping.receptacles.values()
        if any((room, c) in present for c in r.categories)
    }
    got = {(r.object, r.room, r.receptacle) for r in derive_from_housekeep(housekeep_root)}
    assert got == expected
    assert ("Book", "living_room", "SinkBasin") not in got  # no sink in Housekeep's living room
    assert ("Book", "bedroom", "Sofa") not in got
