"""Type IV ("tidy up") needs a team: the expert's plans spread its chains over the agents.

Its objects start out of place (scattered far from where they belong), so every chain is a
carry. The expert minimises the makespan, then the total number of actions, so an agent
stays idle when a teammate can do two chains within the longest chain's time; the team quota
(emtp_bench/episodes/build.py, TEAM_DRAWS) redraws a Type IV episode's start poses while the
expert's plan leaves an agent idle, so that at least 80% of Type IV plans use all three
agents (docs/tasks_and_episodes.md), against none for Types I-III.
"""

from __future__ import annotations

import pandas as pd
import pytest
import yaml
from tiny_build import SPLITS, TINY, recipe_build

from emtp_bench.episodes import build as episode_build
from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.scoring.score import score


def _tidy_recipe(root):
    body = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    body["name"] = "tidy"
    body["scenes"]["per_kind"] = 6
    body["tasks"]["per_type"] = {"I": 0, "II": 0, "III": 0, "IV": 2}
    recipe = root / "tidy.yaml"
    recipe.write_text(yaml.safe_dump(body), encoding="utf-8")
    return load_recipe(recipe)


@pytest.fixture(scope="module")
def tidy_report(tmp_path_factory):
    root = tmp_path_factory.mktemp("tidy")
    report = build(_tidy_recipe(root), root / "out", workers=1)
    return root / "out" / "tidy", report


@pytest.fixture(scope="module")
def tidy_build(tidy_report):
    return tidy_report[0]


def _plans(root, task_type: str = "IV") -> pd.DataFrame:
    """Episodes of ``task_type`` with their demonstrations and agents used, every split."""
    frames = []
    for split in SPLITS:
        episodes = pd.read_parquet(root / split / "episodes.parquet")
        demos = pd.read_parquet(root / split / "demonstrations.parquet")
        frames.append(episodes.merge(demos, on="episode_id"))
    rows = pd.concat(frames)
    rows = rows[rows["task_type"] == task_type]
    used = rows["allocation"].map(lambda per_agent: sum(len(a) > 0 for a in per_agent))
    return rows.assign(used=used)


def test_tidy_up_expert_plans_use_every_agent(tidy_report):
    root, report = tidy_report
    rows = _plans(root)
    assert len(rows) >= 10 and len(rows) == sum(report.episodes.values())
    assert (rows["used"] >= 2).mean() >= 0.9, rows["used"].value_counts()
    assert (rows["used"] == 3).mean() >= 0.8, rows["used"].value_counts()
    team = report.episode_report.team
    assert team["episodes"] == len(rows)
    assert team["kept_all_agents"] == (rows["used"] == 3).sum()
    assert team["first_draw_all_agents"] <= team["kept_all_agents"]


def test_team_quota_reports_what_one_draw_gives(tidy_report, tmp_path, monkeypatch):
    """With a single draw the build is the unconstrained one: its share of plans using every
    agent is the quota build's first-draw share, the quota only ever raises it, and the
    episodes whose first draw already uses every agent are the same in both builds."""
    _root, report = tidy_report
    monkeypatch.setattr(episode_build, "TEAM_DRAWS", 1)
    one = build(_tidy_recipe(tmp_path), tmp_path / "out", workers=1)
    rows = _plans(tmp_path / "out" / "tidy")
    assert one.episode_report.team["redraws"] == 0
    first = report.episode_report.team["first_draw_all_agents"]
    assert (rows["used"] == 3).sum() == first == one.episode_report.team["kept_all_agents"]
    assert report.episode_report.team["kept_all_agents"] > first
    quota = _plans(_root).set_index("episode_id")
    full = rows[rows["used"] == 3].set_index("episode_id")
    columns = ["starts", "expert_steps", "expert_actions"]
    assert quota.loc[full.index, columns].astype(str).equals(full[columns].astype(str))


def test_default_build_tidy_up_plans_use_every_agent_and_replay_to_l(tmp_path_factory, tmp_path):
    """The default recipe: at least 80% of Type IV expert plans, on every split, give each
    of the three agents a chain, and every Type IV demonstration replays to its goal at L."""
    from click.testing import CliRunner

    from emtp_bench.cli.main import cli

    root, _report = recipe_build(tmp_path_factory, "default")
    rows = _plans(root)
    assert len(rows) >= 100
    for split, part in rows.groupby("split"):
        assert (part["used"] == 3).mean() >= 0.8, (split, part["used"].value_counts())
    for split in SPLITS:
        sub = tmp_path / f"{split}.jsonl"
        result = CliRunner().invoke(
            cli, ["expert", "--split", str(root / split), "--out", str(sub)]
        )
        assert result.exit_code == 0, result.output
        result = score(root / split, sub)
        tidy = [r for r in result.rows if r.task_type == "IV"]
        assert tidy and all(r.success and r.success_step == r.expert_steps for r in tidy)
    assert _plans(root, "I")["used"].max() == 1


def test_tidy_up_expert_replays_to_l_on_every_split(tidy_build, tmp_path):
    from click.testing import CliRunner

    from emtp_bench.cli.main import cli

    for split in ("train", "test_unseen"):
        sub = tmp_path / f"{split}.jsonl"
        result = CliRunner().invoke(
            cli, ["expert", "--split", str(tidy_build / split), "--out", str(sub)]
        )
        assert result.exit_code == 0, result.output
        overall = score(tidy_build / split, sub).scores["overall"]
        assert overall["SR"] == 1.0 and overall["SPL"] == 1.0


def test_tidy_up_objects_start_out_of_place(tidy_build):
    """Every instance of each object type is moved onto furniture that is not accepted for
    it, at least the last carry distance from every accepted instance, and the compiled
    world gives it the receptacle's poses and position."""
    import math

    from emtp_bench.scoring.split import SplitData
    from emtp_bench.tasks.tidy import TIDY_CARRY

    split = SplitData(tidy_build / "test_unseen")
    assert split.episodes
    for info in split.episodes.values():
        scene = split._scenes[info.scene_id]
        by_id = {o.object_id: o for o in scene.objects}
        world = split.world_of(info)
        clauses = {c.object_type: set(c.receptacle_types) for c in info.goal.clauses}
        moved = dict(info.scattered)
        assert moved, info.episode_id
        for obj_type in clauses:
            instances = [o for o in scene.objects if o.type == obj_type]
            assert {o.object_id for o in instances} <= set(moved), (info.episode_id, obj_type)
        for object_id, receptacle_id in info.scattered:
            obj, rec = by_id[object_id], by_id[receptacle_id]
            accepted = clauses[obj.type]
            assert rec.type not in accepted and rec.receptacle and rec.parent is None
            far = min(
                math.hypot(rec.x - o.x, rec.z - o.z) for o in scene.objects if o.type in accepted
            )
            assert far >= TIDY_CARRY[-1]
            k = world.object_index[object_id]
            assert world.poses[k] == world.poses[world.object_index[receptacle_id]]
            assert world.scene.objects[k].parent == receptacle_id
