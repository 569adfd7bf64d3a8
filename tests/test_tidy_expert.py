"""Type IV ("tidy up") needs a team: the expert's plans spread its chains over the agents.

Its objects start out of place (scattered far from where they belong), so every chain is a
carry. The expert minimises the makespan, then the total number of actions, so an agent
stays idle when a teammate can do two chains within the longest chain's time; on these small
procedural rooms 69% of Type IV plans use all three agents (docs/tasks_and_episodes.md),
against none for Types I-III.
"""

from __future__ import annotations

import pandas as pd
import pytest
import yaml
from tiny_build import TINY

from emtp_bench.pipeline.build import build
from emtp_bench.pipeline.recipe import load_recipe
from emtp_bench.scoring.score import score


@pytest.fixture(scope="module")
def tidy_build(tmp_path_factory):
    root = tmp_path_factory.mktemp("tidy")
    body = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    body["name"] = "tidy"
    body["scenes"]["per_kind"] = 6
    body["tasks"]["per_type"] = {"I": 0, "II": 0, "III": 0, "IV": 2}
    recipe = root / "tidy.yaml"
    recipe.write_text(yaml.safe_dump(body), encoding="utf-8")
    build(load_recipe(recipe), root / "out", workers=1)
    return root / "out" / "tidy"


def test_tidy_up_expert_plans_use_every_agent(tidy_build):
    frames = []
    for split in ("train", "valid_unseen", "test_unseen"):
        episodes = pd.read_parquet(tidy_build / split / "episodes.parquet")
        demos = pd.read_parquet(tidy_build / split / "demonstrations.parquet")
        frames.append(episodes.merge(demos, on="episode_id"))
    rows = pd.concat(frames)
    assert (rows["task_type"] == "IV").all() and len(rows) >= 10
    used = rows["allocation"].map(lambda per_agent: sum(len(a) > 0 for a in per_agent))
    assert (used >= 2).mean() >= 0.9, used.value_counts()
    assert (used == 3).mean() >= 0.6, used.value_counts()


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
