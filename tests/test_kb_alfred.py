"""Mining the real ALFRED data: figures checked against counts computed here from the JSON."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from parquet_files import assert_same_parquet

from emtp_bench.io.manifest import Manifest
from emtp_bench.kb.build import mine
from emtp_bench.kb.store import TABLES, KnowledgeBase, bundled_dir

SPLIT_FILE = Path(__file__).resolve().parents[1] / "splits" / "ai2thor.json"
TRAIN_PLANS = set(json.loads(SPLIT_FILE.read_text(encoding="utf-8"))["train"])

pytestmark = pytest.mark.alfred

SPLITS = ["train", "valid_seen", "valid_unseen", "tests_seen", "tests_unseen"]
PROCESS = {
    "pick_heat_then_place_in_recep": ("heat", "HeatObject"),
    "pick_cool_then_place_in_recep": ("cool", "CoolObject"),
    "pick_clean_then_place_in_recep": ("clean", "CleanObject"),
}


def _files(root: Path, split: str) -> list[Path]:
    base = root / "data" / "json_2.1.0" / split
    return sorted(base.glob("*/traj_data.json")) + sorted(base.glob("*/*/traj_data.json"))


def _receptacle_type(object_id: str) -> str:
    parts = object_id.split("|")
    return parts[4].split("_")[0] if len(parts) == 5 else parts[0]


def independent_triples(root: Path, splits: list[str]) -> Counter:
    """Task-level triples counted straight from the JSON, by the documented rule."""
    counts: Counter = Counter()
    for split in splits:
        for path in _files(root, split):
            data = json.loads(path.read_text())
            task = data.get("task_type")
            if task is None or task == "look_at_obj_in_light":
                continue
            p = data["pddl_params"]
            obj, parent, mrecep = p["object_target"], p["parent_target"], p["mrecep_target"]

            def place(o, r):
                counts[("throw" if r == "GarbageCan" else "put", o, r)] += 1

            if task in PROCESS:
                action, step = PROCESS[task]
                recep = next(
                    _receptacle_type(h["planner_action"]["objectId"])
                    for h in data["plan"]["high_pddl"]
                    if h["planner_action"]["action"] == step
                )
                counts[(action, obj, recep)] += 1
                place(obj, parent)
            elif task == "pick_and_place_with_movable_recep":
                place(obj, mrecep)
                place(mrecep, parent)
            else:
                place(obj, parent)
    return counts


@pytest.fixture(scope="module")
def mined_all(alfred_root, tmp_path_factory):
    out = tmp_path_factory.mktemp("kb_all")
    report = mine(alfred_root, out, SPLITS, on_bad="error", workers=2)
    return report, KnowledgeBase.load(out), out


def test_all_five_splits_are_read(mined_all, alfred_root):
    report, _kb, _out = mined_all
    for split in SPLITS:
        n = len(_files(alfred_root, split))
        assert report.stats.files[split] == n
        assert report.stats.kept[split] == n
    assert sum(report.stats.kept.values()) == 8051
    assert report.trajectories_with_plan == 7080
    assert report.policy.total_dropped == 0
    assert report.floor_plans == 120


def test_attested_triples_equal_independent_counts(mined_all, alfred_root):
    _report, kb, _out = mined_all
    expected = independent_triples(alfred_root, SPLITS)
    t = kb.tables["triples"]
    attested = t[t["source"] == "alfred"]
    got = Counter(
        {(r.action, r.object, r.receptacle): int(r.count) for r in attested.itertuples(index=False)}
    )
    assert got == expected


def test_alfred_uses_one_receptacle_each_for_heat_cool_clean(mined_all):
    _report, kb, _out = mined_all
    t = kb.tables["triples"]
    attested = t[t["source"] == "alfred"]
    for action, only in (("heat", {"Microwave"}), ("cool", {"Fridge"})):
        assert set(attested[attested["action"] == action]["receptacle"]) == only
    assert set(attested[attested["action"] == "clean"]["receptacle"]) <= {
        "SinkBasin",
        "BathtubBasin",
    }
    assert [r.receptacle for r in kb.ranked_receptacles("heat", "Potato")][:2] == [
        "Microwave",
        "StoveBurner",
    ]
    assert kb.ranked_receptacles("heat", "Potato")[1].source == "prior"


def test_ranking_orders_by_count_then_prior(mined_all):
    _report, kb, _out = mined_all
    for (_action, _obj), group in kb.tables["triples"].groupby(["action", "object"]):
        group = group.sort_values("rank")
        assert list(group["rank"]) == list(range(1, len(group) + 1))
        sources = list(group["source"])
        assert sources == sorted(sources)  # 'alfred' rows before 'prior' rows
        attested = group[group["source"] == "alfred"]["count"].tolist()
        assert attested == sorted(attested, reverse=True)


def test_followups_match_process_tasks(mined_all, alfred_root):
    _report, kb, _out = mined_all
    expected = Counter()
    for split in SPLITS:
        for path in _files(alfred_root, split):
            data = json.loads(path.read_text())
            if data.get("task_type") in PROCESS:
                action, _ = PROCESS[data["task_type"]]
                expected[action] += 1
    f = kb.tables["followups"]
    assert f.groupby("process_action")["count"].sum().to_dict() == dict(expected)


def test_placement_counts_every_put_step(mined_all, alfred_root):
    _report, kb, _out = mined_all
    expected: Counter = Counter()
    for split in SPLITS:
        for path in _files(alfred_root, split):
            data = json.loads(path.read_text())
            for h in data.get("plan", {}).get("high_pddl", []):
                pa_ = h["planner_action"]
                if pa_["action"] == "PutObject":
                    held = _receptacle_type(pa_["objectId"]).replace("Sliced", "")
                    expected[(_receptacle_type(pa_["receptacleObjectId"]), held)] += 1
    p = kb.tables["placement"]
    attested = p[p["source"] == "alfred"]
    got = {(r.receptacle, r.object): int(r.count) for r in attested.itertuples(index=False)}
    assert got == dict(expected)
    assert kb.accepts("CounterTop", "Knife") and not kb.accepts("Toilet", "Pan")


def test_room_statistics_match_layout_files(mined_all, alfred_root):
    _report, kb, _out = mined_all
    layouts = alfred_root / "gen" / "layouts"
    kitchens = [
        json.loads((layouts / f"FloorPlan{n}-objects.json").read_text()) for n in range(1, 31)
    ]
    rt = kb.tables["room_types"]
    row = rt[(rt["room_kind"] == "kitchen") & (rt["object_type"] == "Microwave")].iloc[0]
    assert row["floor_plans_with"] == sum("Microwave" in k for k in kitchens)
    assert row["floor_plans_total"] == 30
    sizes = kb.tables["room_sizes"].set_index("floor_plan")
    for n in (1, 201, 301, 401, 430):
        cells = np.load(layouts / f"FloorPlan{n}-layout.npy")
        assert sizes.loc[f"FloorPlan{n}", "reachable_cells"] == len(cells)


def test_lexicon_holds_human_words(mined_all):
    _report, kb, _out = mined_all
    heat = {w for w, _ in kb.words_for("heat")}
    assert {"heat", "cook", "microwave"} <= heat
    assert "open" not in heat  # used around heating, but mostly for other actions
    assert {"chill", "cool"} <= {w for w, _ in kb.words_for("cool")}
    assert {"wash", "rinse", "clean"} <= {w for w, _ in kb.words_for("clean")}
    assert {"put", "place"} <= {w for w, _ in kb.words_for("put")}
    assert "throw away" in {w for w, _ in kb.words_for("throw", min_count=2)}
    assert {"counter", "kitchen counter"} <= {w for w, _ in kb.words_for("CounterTop")}
    assert {"trash can", "garbage can"} <= {w for w, _ in kb.words_for("GarbageCan")}


def test_bundled_kb_is_reproduced_table_for_table(alfred_root, tmp_path):
    """The KB shipped in the package is exactly what mining ALFRED's train split, on the
    train floor plans of splits/ai2thor.json, gives: every table's schema, rows and row
    groups (its bytes also depend on the pyarrow version that wrote it)."""
    mine(alfred_root, tmp_path, ["train"], on_bad="error", workers=2, floor_plans=TRAIN_PLANS)
    shipped = Manifest.read(bundled_dir())
    fresh = Manifest.read(tmp_path)
    assert shipped.provenance == fresh.provenance
    for name in TABLES:
        assert_same_parquet(tmp_path / f"{name}.parquet", bundled_dir() / f"{name}.parquet")


def test_mining_with_floor_plans_reads_only_those(alfred_root, tmp_path):
    """Every trajectory and layout mined comes from the floor plans asked for."""
    wanted = {"FloorPlan1", "FloorPlan201", "FloorPlan301", "FloorPlan401"}
    report = mine(alfred_root, tmp_path, ["train"], on_bad="error", workers=1, floor_plans=wanted)
    provenance = Manifest.read(tmp_path).provenance
    assert set(provenance["floor_plans_mined"]) == wanted == set(report.mined_floor_plans)
    assert report.floor_plans == 4  # layouts of the four only
    assert provenance["trajectories_skipped_by_floor_plan"] > 6000
    sizes = KnowledgeBase.load(tmp_path).tables["room_sizes"]
    assert set(sizes["floor_plan"]) == wanted
