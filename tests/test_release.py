"""``emtp-bench release`` and scoring a public split against its private answer key.

The leak tests name what they stop: an answer column, an answer value (goal, removed
instance, L through the step limit), or an id that says which task, scene or mask an
episode has.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner
from tiny_build import tiny_build, tree_digest

import emtp_bench
from emtp_bench.cli.main import cli
from emtp_bench.errors import EmtpError, InputError, OutputError
from emtp_bench.io.manifest import Manifest, sha256_file
from emtp_bench.policy import SplitEpisodes
from emtp_bench.records.release import AnswerRow, PublicEpisodeRow
from emtp_bench.release.export import release
from emtp_bench.scenes.store import read_scenes
from emtp_bench.schema import arrow_schema
from emtp_bench.scoring.score import score
from reference_agents.runner import run_split
from reference_agents.team import OracleNeedsAnswersError

WITHHELD = ("valid_unseen", "test_unseen")
PUBLIC_COLUMNS = {
    "episode_id",
    "scene_id",
    "split",
    "setting",
    "task_type",
    "instruction",
    "n_agents",
    "starts",
    "max_steps",
}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_build(tmp_path_factory)[0]


@pytest.fixture(scope="module")
def released(dataset, tmp_path_factory):
    root = tmp_path_factory.mktemp("release")
    report = release(dataset, root / "public", root / "private" / "answers.parquet")
    return report.out, report.answers


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def full_episodes(dataset: Path, split: str) -> pd.DataFrame:
    return emtp_bench.load(dataset, split, "episodes")


def key_frame(answers: Path) -> pd.DataFrame:
    return pd.read_parquet(answers)


def public_strings(public: Path, with_scenes: bool = True) -> str:
    """Every string of the public files that describe withheld splits: their episodes and
    (``with_scenes``) scenes as JSON text, the manifest, the splits file and the card."""
    texts = [(public / name).read_text(encoding="utf-8") for name in ("manifest.json", "README.md")]
    texts.append((public / "splits.json").read_text(encoding="utf-8"))
    for split in WITHHELD:
        texts.append(pd.read_parquet(public / split / "episodes.parquet").to_json())
    if with_scenes:
        scenes = pq.read_table(public / "scenes.parquet").to_pylist()
        texts += [json.dumps(s) for s in scenes if s["scene_id"].startswith(WITHHELD)]
    return "\n".join(texts)


# what the public copy holds ---------------------------------------------------------------
def test_withheld_splits_hold_only_public_episode_columns(released):
    public, _ = released
    for split in WITHHELD:
        assert sorted(p.name for p in (public / split).iterdir()) == ["episodes.parquet"]
        schema = pq.read_schema(public / split / "episodes.parquet")
        assert set(schema.names) == PUBLIC_COLUMNS
        assert set(PublicEpisodeRow.__dataclass_fields__) == PUBLIC_COLUMNS


def test_train_is_copied_byte_for_byte(dataset, released):
    public, _ = released
    for table in ("tasks", "episodes", "demonstrations"):
        rel = f"train/{table}.parquet"
        assert sha256_file(public / rel) == sha256_file(dataset / rel)


def test_no_goal_removed_instance_or_build_id_leaks(dataset, released):
    """Stops: reading goals, masked instances or task/scene/mask ids from public files."""
    public, answers = released
    text = public_strings(public)
    outside_scenes = public_strings(public, with_scenes=False)
    key = key_frame(answers)
    assert len(key) == sum(len(full_episodes(dataset, s)) for s in WITHHELD)
    for row in key.itertuples():
        assert row.source_episode_id not in text
        assert row.task_id not in text
        assert row.source_scene_id not in text
        for object_id in row.removed_objects:  # its own scene: test_public_scenes_are_...
            assert object_id not in outside_scenes, f"removed {object_id} is named in public"
    assert "/m0" not in text and "/m1" not in text  # the build's task ids carry the mask level


def test_step_limit_does_not_reveal_l(dataset, released):
    """Stops: reading L off max_steps (the build's limit is max(100, 3 L))."""
    public, answers = released
    key = key_frame(answers)
    for split in WITHHELD:
        limits = set(pd.read_parquet(public / split / "episodes.parquet")["max_steps"])
        assert limits == {int(full_episodes(dataset, split)["max_steps"].max())}
        own = key[key["split"] == split]
        assert set(own["max_steps"]) == set(full_episodes(dataset, split)["max_steps"])


def test_public_scenes_are_the_masked_worlds(dataset, released):
    """Each episode's public scene is its build scene without the removed instances, and
    nothing in it still refers to one."""
    public, answers = released
    key = key_frame(answers).set_index("episode_id")
    scenes = {s.scene_id: s for s in read_scenes(dataset / "scenes.parquet")}
    released_scenes = {s.scene_id: s for s in read_scenes(public / "scenes.parquet")}
    masked = 0
    for split in WITHHELD:
        for row in pd.read_parquet(public / split / "episodes.parquet").itertuples():
            answer = key.loc[row.episode_id]
            removed = set(answer.removed_objects)
            base = scenes[answer.source_scene_id]
            world = released_scenes[row.scene_id]
            assert [o.object_id for o in world.objects] == [
                o.object_id for o in base.objects if o.object_id not in removed
            ]
            assert not removed & {o.parent for o in world.objects}
            assert not removed & set(world.unreachable)
            assert (world.cells == base.cells).all()
            masked += bool(removed)
    assert masked > 0  # the tiny build has masked episodes, so the check bites


def test_manifest_records_the_key_and_validates(released):
    public, answers = released
    manifest = Manifest.read(public)
    assert manifest.kind == "release"
    assert manifest.provenance["answers_sha256"] == sha256_file(answers)
    assert manifest.versions["emtp_bench"] == emtp_bench.__version__
    result = invoke("validate", public)
    assert result.exit_code == 0, result.output


def test_release_is_deterministic(dataset, released, tmp_path):
    public, answers = released
    again = release(dataset, tmp_path / "public", tmp_path / "answers.parquet")
    assert tree_digest(again.out) == tree_digest(public)
    assert sha256_file(again.answers) == sha256_file(answers)


def test_answer_key_has_its_schema(released):
    _, answers = released
    assert pq.read_schema(answers).names == arrow_schema(AnswerRow).names


# refusals -------------------------------------------------------------------------------------
def test_key_inside_the_release_is_refused(dataset, tmp_path):
    result = invoke(
        "release", "--dataset", dataset, "--out", tmp_path / "pub", "--answers",
        tmp_path / "pub" / "key.parquet",
    )  # fmt: skip
    assert result.exit_code == 2
    assert "must not lie inside the release" in result.output
    assert not (tmp_path / "pub").exists()


def test_a_non_empty_out_is_refused(dataset, tmp_path):
    (tmp_path / "pub").mkdir()
    (tmp_path / "pub" / "x").write_text("x")
    with pytest.raises(OutputError, match="exists and is not empty"):
        release(dataset, tmp_path / "pub", tmp_path / "key.parquet")


def test_a_release_cannot_be_released_again(released, tmp_path):
    public, _ = released
    with pytest.raises(InputError, match="a full build"):
        release(public, tmp_path / "again", tmp_path / "key.parquet")


# scoring against the key --------------------------------------------------------------------
def public_submission(source: Path, answers: Path, out: Path) -> Path:
    """A submission of the full split renamed to the public ids (the host's mapping)."""
    key = key_frame(answers)
    rename = dict(zip(key["source_episode_id"], key["episode_id"], strict=True))
    with open(out, "w", encoding="ascii") as handle:
        for line in source.read_text().splitlines():
            body = json.loads(line)
            body["episode_id"] = rename[body["episode_id"]]
            handle.write(json.dumps(body) + "\n")
    return out


def metrics(scores: dict) -> dict:
    return {k: v for k, v in scores.items() if k not in ("provenance", "missing_episodes")}


@pytest.mark.parametrize("agent", ["expert", "random"])
def test_public_split_with_key_scores_as_the_full_split(dataset, released, tmp_path, agent):
    public, answers = released
    full = tmp_path / "full.jsonl"
    if agent == "expert":
        assert invoke("expert", "--split", dataset / "test_unseen", "--out", full).exit_code == 0
    else:
        run_split(dataset / "test_unseen", agent, full, progress=False)
    renamed = public_submission(full, answers, tmp_path / "public.jsonl")
    a = score(dataset / "test_unseen", full, tmp_path / "a")
    result = invoke(
        "score", "--split", public / "test_unseen", "--submission", renamed, "--out",
        tmp_path / "b", "--answers", answers, "--quiet",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    b = json.loads((tmp_path / "b" / "scores.json").read_text())
    assert metrics(b) == metrics(json.loads(json.dumps(a.scores)))
    assert b["provenance"]["answers_sha256"] == sha256_file(answers)
    if agent == "expert":
        assert b["overall"]["SR"] == 1.0
    rows_a = pd.read_parquet(tmp_path / "a" / "results.parquet").drop(columns="episode_id")
    rows_b = pd.read_parquet(tmp_path / "b" / "results.parquet").drop(columns="episode_id")
    pd.testing.assert_frame_equal(rows_a, rows_b)


def test_public_split_without_key_is_refused_in_one_line(released, tmp_path):
    public, _ = released
    sub = tmp_path / "empty.jsonl"
    sub.write_text("")
    result = invoke(
        "score", "--split", public / "test_unseen", "--submission", sub, "--out", tmp_path / "o"
    )
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "--answers PRIVATE_FILE" in result.output


def test_a_key_of_another_release_is_refused(released, tmp_path):
    public, answers = released
    table = pq.read_table(answers)
    forged = tmp_path / "forged.parquet"
    pq.write_table(table.slice(0, table.num_rows - 1), forged)
    sub = tmp_path / "empty.jsonl"
    sub.write_text("")
    with pytest.raises(InputError, match="the answer key of the release"):
        score(public / "test_unseen", sub, answers=forged)


def test_a_key_on_a_full_split_is_refused(dataset, released, tmp_path):
    _, answers = released
    sub = tmp_path / "empty.jsonl"
    sub.write_text("")
    with pytest.raises(InputError, match="--answers only with a public split"):
        score(dataset / "test_unseen", sub, answers=answers)


# the environment and the agents on a public split --------------------------------------------
def test_environment_runs_a_public_episode_without_its_goal(released):
    public, _ = released
    episodes = SplitEpisodes(public / "test_unseen")
    context = episodes.context(episodes.episode_ids[0])
    assert context.spec.goal is None
    env = emtp_bench.make_env(context.spec, world=context.world)
    env.reset()
    steps = 0
    while env.agents:
        _, rewards, _, _, _ = env.step({name: 3 for name in env.agents})  # Wait
        assert set(rewards.values()) == {0.0}
        steps += 1
    assert steps == context.spec.max_steps  # no goal: it ends only at the step limit


def test_planner_runs_on_the_public_split_and_scores_with_the_key(released, tmp_path):
    public, answers = released
    out = tmp_path / "dtd.jsonl"
    run_split(public / "test_unseen", "dtd-dta", out, limit=6, progress=False)
    report = score(public / "test_unseen", out, answers=answers)
    assert report.scores["overall"]["episodes"] == len(
        key_frame(answers).query("split == 'test_unseen'")
    )
    assert report.scores["overall"]["SR"] > 0


def test_oracle_decomposition_says_it_needs_the_key(released, tmp_path):
    public, answers = released
    with pytest.raises(OracleNeedsAnswersError, match="answers are withheld"):
        run_split(public / "test_unseen", "oracle-dta", tmp_path / "o.jsonl", progress=False)
    assert isinstance(OracleNeedsAnswersError("a", "b"), EmtpError)
    out = tmp_path / "o.jsonl"
    run_split(public / "test_unseen", "oracle-dta", out, limit=4, progress=False, answers=answers)
    assert score(public / "test_unseen", out, answers=answers).scores["overall"]["SR"] > 0


def test_load_reads_a_public_split(released):
    public, _ = released
    frame = emtp_bench.load(public, "test_unseen", "episodes")
    assert set(frame.columns) == PUBLIC_COLUMNS
    assert len(emtp_bench.load(public, "train", "tasks")) > 0


def test_report_scores_public_runs_against_the_key(dataset, released, tmp_path):
    from reference_agents.report import load_scores

    public, answers = released
    runs = tmp_path / "runs"
    runs.mkdir()
    expert = tmp_path / "expert.jsonl"
    assert invoke("expert", "--split", dataset / "test_unseen", "--out", expert).exit_code == 0
    public_submission(expert, answers, runs / "expert.jsonl")
    scores = load_scores(public / "test_unseen", runs, answers)
    assert scores["expert"]["overall"]["SR"] == 1.0
    assert load_scores(public / "test_unseen", runs, answers) == scores  # cached


def test_audit_refuses_a_release_in_one_line(released):
    public, _ = released
    result = invoke("audit", public)
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "a release withholds the answers the audit measures" in result.output


def test_instructions_say_nothing_of_the_mask(released):
    """Stops: telling the mask level from the public instruction (it is the same at every
    level of a task)."""
    public, answers = released
    key = key_frame(answers)
    texts = {}
    for split in WITHHELD:
        frame = pd.read_parquet(public / split / "episodes.parquet")
        texts.update(dict(zip(frame["episode_id"], frame["instruction"], strict=True)))
    by_task: dict[str, set[str]] = {}
    levels: dict[str, set[int]] = {}
    for row in key.itertuples():
        task = row.task_id.rsplit("/m", 1)[0]
        by_task.setdefault(task, set()).add(texts[row.episode_id])
        levels.setdefault(task, set()).add(row.mask_level)
    assert any(len(v) > 1 for v in levels.values())  # some task appears at several levels
    assert all(len(v) == 1 for v in by_task.values())


def test_runs_to_the_public_limit_are_replayed_to_each_episodes_own(released, tmp_path):
    """A random run on the public split lasts the split's largest step limit; the scorer
    accepts it and stops each replay at the episode's own limit from the key."""
    public, answers = released
    out = tmp_path / "random.jsonl"
    run_split(public / "test_unseen", "random", out, limit=3, progress=False)
    limit = int(pd.read_parquet(public / "test_unseen" / "episodes.parquet")["max_steps"].max())
    lengths = [len(json.loads(line)["actions"]) for line in out.read_text().splitlines()]
    own = key_frame(answers).set_index("episode_id")["max_steps"]
    report = score(public / "test_unseen", out, answers=answers)
    replayed = [r for r in report.rows if r.submitted]
    assert len(replayed) == 3 and all(r.reason != "malformed" for r in replayed)
    assert max(lengths) == limit > min(own[r.episode_id] for r in replayed)
    for r in replayed:
        assert r.steps <= own[r.episode_id]


def test_validate_names_a_public_episode_whose_scene_is_missing(released, tmp_path):
    public, _ = released
    copy = Path(shutil.copytree(public, tmp_path / "public"))
    scenes = pq.read_table(copy / "scenes.parquet")
    ids = scenes.column("scene_id").to_pylist()
    gone = pd.read_parquet(copy / "test_unseen" / "episodes.parquet")["scene_id"].iloc[0]
    kept = scenes.take([k for k, s in enumerate(ids) if s != gone])
    pq.write_table(kept, copy / "scenes.parquet")
    result = invoke("validate", copy)
    assert result.exit_code == 2
    assert f"test_unseen: episode scene {gone} is not in scenes.parquet" in result.output


def test_agents_cli_runs_oracles_and_reports_on_a_public_split_with_the_key(released, tmp_path):
    """emtp-agents run/report take --answers: without it Oracle-TD stops in one line."""
    from click.testing import CliRunner

    from reference_agents.cli import cli

    public, answers = released
    split = str(public / "test_unseen")
    runs = tmp_path / "runs"
    base = ["run", "--agent", "oracle-dta", "--split", split, "--limit", "3", "--quiet"]
    refused = CliRunner().invoke(cli, [*base, "--out", str(runs / "oracle-dta.jsonl")])
    assert refused.exit_code != 0 and "answers are withheld" in refused.output
    assert "Traceback" not in refused.output
    ran = CliRunner().invoke(
        cli, [*base, "--out", str(runs / "oracle-dta.jsonl"), "--answers", str(answers)]
    )
    assert ran.exit_code == 0, ran.output
    report = CliRunner().invoke(
        cli, ["report", "--split", split, "--runs", str(runs), "--answers", str(answers)]
    )
    assert report.exit_code == 0, report.output
    assert "oracle-dta" in report.output
