"""Training data export: shards and manifest, the iterator, and sub-goal targets that,
re-executed from the shards, reach the goal within the expert's L."""

from __future__ import annotations

import json

import numpy as np
import pytest
from tiny_build import tiny_build

from emtp_bench.errors import EmtpError
from emtp_bench.learnable import make_learnable_env
from emtp_bench.learnable.semantic_map import AGENT, RADIUS
from emtp_bench.scoring.split import SplitData
from reference_agents.cli import main as agents_main
from reference_agents.learned.data import SampleSet
from reference_agents.learned.export import MANIFEST, export_split
from reference_agents.learned.samples import FIELDS


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


@pytest.fixture(scope="module")
def exported(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("learn-export")
    summary = export_split(dataset / "train", out, shard_size=40, progress=False)
    return out, summary


def test_shards_hold_every_sample_with_a_manifest(exported):
    out, summary = exported
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["samples"] == summary.samples == sum(s["samples"] for s in manifest["shards"])
    assert summary.shards == len(manifest["shards"]) > 1
    assert all(s["samples"] <= 40 for s in manifest["shards"])  # one shard in memory at a time
    assert set(manifest["fields"]) == set(FIELDS)
    assert manifest["split_manifest_sha256"]
    samples = SampleSet(out)
    batches = list(samples.batches(32))
    assert sum(len(b["subgoal"]) for b in batches) == len(samples)
    first = batches[0]
    assert first["map"].shape[1:] == (126, 33, 33) and first["action_mask"].shape[1:] == (935,)
    assert np.all(first["map"][:, AGENT, RADIUS, RADIUS] == 1)
    # targets: the receptacle is a type id, distances are steps (or -1), stop marks ends
    assert np.all(first["receptacle"] > 0)
    assert np.all((first["distance"] >= 0) | (first["distance"] == -1))
    moves = first["dx"] >= 0
    assert np.all(first["stop"][moves] == 0) and np.all(first["rot"][moves] >= 0)


def test_the_fast_path_writes_the_reference_samples(dataset, exported, tmp_path):
    out, summary = exported
    fast = SampleSet(out).arrays()
    for split in ("train", "valid_unseen"):
        where = tmp_path / f"ref-{split}"
        reference = export_split(dataset / split, where, 40, progress=False, reference=True)
        expected = SampleSet(where).arrays()
        if split == "train":
            got = fast
            assert reference.samples == summary.samples
        else:
            export_split(dataset / split, tmp_path / "fast", shard_size=40, progress=False)
            got = SampleSet(tmp_path / "fast").arrays()
        assert set(got) == set(expected) == set(FIELDS)
        for key in FIELDS:
            assert got[key].dtype == expected[key].dtype, key
            assert np.array_equal(got[key], expected[key]), (split, key)
        assert len(expected["episode"]) > 100


def test_workers_write_the_same_shards(dataset, exported, tmp_path):
    out, _ = exported
    export_split(dataset / "train", tmp_path / "two", shard_size=40, progress=False, workers=2)
    one = json.loads((out / MANIFEST).read_text())
    two = json.loads((tmp_path / "two" / MANIFEST).read_text())
    assert [s["sha256"] for s in one["shards"]] == [s["sha256"] for s in two["shards"]]
    assert one["episodes"] == two["episodes"]


def test_shuffled_batches_are_seeded_and_easy_selects_easy(exported):
    out, _ = exported
    samples = SampleSet(out)
    a = [b["subgoal"].tolist() for b in samples.batches(16, seed=3)]
    b = [b["subgoal"].tolist() for b in samples.batches(16, seed=3)]
    assert a == b
    easy = list(samples.batches(1000, setting="easy"))
    assert all(np.all(batch["setting"] == 0) for batch in easy)
    manifest = samples.manifest
    n_easy = sum(e["samples"] for e in manifest["episodes"] if e["setting"] == "easy")
    assert sum(len(batch["setting"]) for batch in easy) == n_easy


def test_exported_subgoal_targets_re_executed_reach_the_goal_within_l(dataset, exported):
    out, summary = exported
    samples = SampleSet(out)
    arrays = samples.arrays()
    data = SplitData(dataset / "train")
    episodes = samples.manifest["episodes"]
    assert summary.reached == len(episodes) == len(data.episodes)
    for index, entry in enumerate(episodes):
        mine = arrays["episode"] == index
        env = make_learnable_env(
            data, entry["episode_id"], communication=False, action_space="subgoal"
        )
        env.reset()
        for w in sorted(set(arrays["window"][mine].tolist())):
            rows = np.flatnonzero(mine & (arrays["window"] == w))
            actions = {f"agent_{arrays['agent'][r]}": int(arrays["subgoal"][r]) for r in rows}
            assert set(actions) == set(env.agents)
            env.step(actions)
        expert = data.episodes[entry["episode_id"]].expert_steps
        assert env.success_step is not None and env.success_step <= expert, entry


def test_the_cli_exports_and_bad_input_is_one_line(dataset, tmp_path, capsys):
    with pytest.raises(SystemExit) as done:
        agents_main(
            [
                "learn",
                "export",
                "--split",
                str(dataset / "valid_unseen"),
                "--out",
                str(tmp_path / "v"),
                "--quiet",
                "--limit",
                "3",
            ]
        )
    assert done.value.code == 0
    printed = capsys.readouterr().out
    assert "samples of 3 episodes" in printed and "within L in 3/3" in printed
    with pytest.raises(SystemExit) as failed:
        agents_main(["learn", "export", "--split", str(tmp_path / "none"), "--out", str(tmp_path)])
    assert failed.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "episodes.parquet" in err[0]
    with pytest.raises(EmtpError, match="no manifest.json"):
        SampleSet(tmp_path / "none")


def test_the_cli_takes_workers_and_writes_the_same_shards(dataset, exported, tmp_path, capsys):
    out, _ = exported
    args = ["learn", "export", "--split", str(dataset / "train"), "--shard-size", "40"]
    with pytest.raises(SystemExit) as done:
        agents_main([*args, "--out", str(tmp_path / "two"), "--workers", "2", "--quiet"])
    assert done.value.code == 0
    one = json.loads((out / MANIFEST).read_text())
    two = json.loads((tmp_path / "two" / MANIFEST).read_text())
    assert [s["sha256"] for s in one["shards"]] == [s["sha256"] for s in two["shards"]]
    capsys.readouterr()
    with pytest.raises(SystemExit) as failed:
        agents_main([*args, "--out", str(tmp_path / "none"), "--workers", "0"])
    assert failed.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--workers must be at least 1" in err[0]
