"""A build whose tables are partitioned datasets (``NAME.parquet/part-*.parquet``) is
validated, scored, run by the reference agents, opened by ``make_env``, released,
audited and drawn as the single-file build is, with the same outputs."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from tiny_build import TINY, tiny_build

import emtp_bench
import emtp_bench.pipeline.build as pipeline_build
from emtp_bench.cli.main import cli
from emtp_bench.errors import InputError
from emtp_bench.io.manifest import sha256_file, table_sha256
from emtp_bench.io.parquet import read_table, table_exists, table_rows, table_schema
from emtp_bench.io.stream import part_files
from emtp_bench.pipeline.audit import audit
from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.policy import SplitEpisodes
from emtp_bench.scoring.split import SplitData
from reference_agents.cli import cli as agents_cli

#: provenance naming the files scored, which differ between the two layouts
FILE_DIGESTS = ("split_manifest_sha256", "episodes_sha256")


@pytest.fixture(scope="module")
def builds(tmp_path_factory) -> tuple[Path, Path]:
    """(single-file build, partitioned build) of recipes/tiny.yaml: row groups of 4 rows
    and 2 groups per file make every table of more than 8 rows a partitioned dataset."""
    single = tiny_build(tmp_path_factory)[0]
    with pytest.MonkeyPatch.context() as patch:
        groups = {name: 4 for name in pipeline_build.ROW_GROUP_ROWS}
        patch.setattr(pipeline_build, "ROW_GROUP_ROWS", groups)
        patch.setattr(pipeline_build, "FILE_ROW_GROUPS", 2)
        report = build(load_recipe(TINY), tmp_path_factory.mktemp("partitioned"))
    parted = report.out
    for table in ("episodes", "tasks", "demonstrations"):
        assert (parted / "test_unseen" / f"{table}.parquet").is_dir()
    assert (parted / "scenes.parquet").is_dir()
    return single, parted


def invoke(group, *args) -> str:
    result = CliRunner().invoke(group, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result.output


def test_table_helpers_read_files_and_partitioned_datasets(builds):
    single, parted = builds
    for split in ("train", "test_unseen"):
        one, parts = single / split / "episodes.parquet", parted / split / "episodes.parquet"
        assert table_exists(one) and table_exists(parts)
        assert table_rows(parts) == table_rows(one) == read_table(one).num_rows
        assert table_schema(parts) == table_schema(one)
        assert table_schema(parts).metadata == table_schema(one).metadata
        columns = ["episode_id", "instruction"]
        assert read_table(parts, columns=columns).equals(read_table(one, columns=columns))
        assert table_sha256(one) == sha256_file(one)
        digests = "".join(sha256_file(p) for p in part_files(parts))
        assert table_sha256(parts) == hashlib.sha256(digests.encode()).hexdigest()
    assert not table_exists(parted / "test_unseen" / "missing.parquet")


def test_the_partitioned_build_validates(builds):
    _single, parted = builds
    assert "match the manifest" in invoke(cli, "validate", parted)


def test_expert_scores_equal_the_single_file_builds(builds, tmp_path):
    """``emtp-bench expert`` and ``score`` give the same submission, results and table;
    scores.json differs only in the digests of the files scored."""
    reports = {}
    for name, dataset in zip(("single", "parted"), builds, strict=True):
        split = dataset / "test_unseen"
        submission = tmp_path / name / "expert.jsonl"
        invoke(cli, "expert", "--split", split, "--out", submission)
        invoke(cli, "score", "--split", split, "--submission", submission, "--out", tmp_path / name)
        reports[name] = tmp_path / name
    single, parted = reports["single"], reports["parted"]
    for file in ("expert.jsonl", "results.parquet", "table.md"):
        assert (single / file).read_bytes() == (parted / file).read_bytes(), file
    scores = {k: json.loads((v / "scores.json").read_text()) for k, v in reports.items()}
    assert scores["parted"]["provenance"]["episodes_sha256"] == table_sha256(
        builds[1] / "test_unseen" / "episodes.parquet"
    )
    for body in scores.values():
        for key in FILE_DIGESTS:
            body["provenance"].pop(key)
    assert scores["single"] == scores["parted"]


def test_agents_run_and_suite_give_the_single_file_builds_bytes(builds, tmp_path):
    names = ("random", "dtd-dta")
    for name, dataset in zip(("single", "parted"), builds, strict=True):
        split = dataset / "test_unseen"
        out = tmp_path / name
        run = ("run", "--agent", "dtd-dta", "--split", split, "--out", out / "run.jsonl")
        invoke(agents_cli, *run, "--limit", 8, "--quiet")
        invoke(
            agents_cli,
            "suite",
            "--agents",
            ",".join(names),
            "--split",
            split,
            "--runs",
            out / "suite",
            "--limit",
            8,
            "--quiet",
        )
    single, parted = tmp_path / "single", tmp_path / "parted"
    assert (single / "run.jsonl").read_bytes() == (parted / "run.jsonl").read_bytes()
    for name in names:
        path = Path("suite") / f"{name}.jsonl"
        assert (single / path).read_bytes() == (parted / path).read_bytes(), name


def test_make_env_and_split_episodes_read_the_partitioned_split(builds):
    single, parted = builds
    split = parted / "test_unseen"
    episodes = SplitEpisodes(split)
    assert episodes.instructions == SplitEpisodes(single / "test_unseen").instructions
    episode_id = episodes.episode_ids[0]
    env = emtp_bench.make_env(episode_id, split=split)
    observations, _infos = env.reset(seed=0)
    assert len(observations) == episodes.context(episode_id).n_agents
    row = emtp_bench.load(parted, "test_unseen", "episodes").iloc[0]
    learnable = emtp_bench.make_env(row, interface="learnable")
    learnable.reset(seed=0)


def test_release_audit_and_render_read_the_partitioned_build(builds, tmp_path):
    from emtp_bench.release.export import release
    from emtp_bench.render.episode import render_episode

    single, parted = builds
    report = release(parted, tmp_path / "public", tmp_path / "answers.parquet")
    invoke(cli, "validate", report.out)
    assert (report.out / "train" / "episodes.parquet").is_dir()
    assert report.episodes == {
        s: table_rows(single / s / "episodes.parquet")
        for s in ("train", "valid_unseen", "test_unseen")
    }
    public = SplitData(report.out / "test_unseen", tmp_path / "answers.parquet")
    assert public.scorable and len(public.episodes) == report.episodes["test_unseen"]
    assert audit(parted) == audit(single)
    episode_id = min(SplitData(parted / "test_unseen").episodes)
    out = render_episode(parted / "test_unseen", episode_id, tmp_path / "e.png", dpi=30)
    assert out.read_bytes().startswith(b"\x89PNG")


def test_a_split_without_episodes_is_one_clear_error(builds, tmp_path):
    _single, parted = builds
    empty = tmp_path / "split"
    (empty / "episodes.parquet").mkdir(parents=True)  # a directory without parts
    for where in (empty, tmp_path):
        with pytest.raises(InputError, match="a split directory holding episodes.parquet"):
            SplitData(where)
    result = CliRunner().invoke(cli, ["expert", "--split", str(parted), "--out", "x.jsonl"])
    assert result.exit_code == 2
    assert "holds no episodes.parquet" in result.output
    assert "it holds the splits test_unseen, train, valid_unseen" in result.output


def test_an_unknown_id_names_the_partitioned_sibling_split_holding_it(builds, tmp_path):
    _single, parted = builds
    submission = tmp_path / "train.jsonl"
    invoke(cli, "expert", "--split", parted / "train", "--out", submission)
    result = CliRunner().invoke(
        cli,
        [
            "score",
            "--split",
            str(parted / "test_unseen"),
            "--submission",
            str(submission),
            "--out",
            str(tmp_path / "scores"),
            "--quiet",
        ],
    )
    assert result.exit_code != 0
    assert f"did you mean --split {parted / 'train'}?" in result.output
