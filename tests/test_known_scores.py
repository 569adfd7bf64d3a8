"""Known answers: the expert scores 1.0; a fixed-seed random submission scores a constant.

Ledger of intended changes to the random constants (newest last). Any change to scene
generation, task sampling, placement or the simulator moves them; when that is intended,
add a line here with the new values and why.

1. First recorded: tiny recipe v1, seed 0 random policy over masked-in actions:
   (0.043478, 0.013043, 0.086957, 5500).
2. Lenient goals of Type II use each object's own KB ranking, not only the receptacles
   common to both: lenient SR 0.086957 -> 0.130435.
3. Each split's houses get their own random stream (they repeated across splits): the
   test house changes, agent actions 5500 -> 5961.
4. Heat, cool and clean work only for the (receptacle, object) pairs the KB lists (a
   Toaster heats Bread only): action masks change, (0.043478, 0.013043, 0.130435, 5961)
   -> (0.086957, 0.015564, 0.130435, 5877).
5. Graded ground truth (Housekeep votes, KB mined from train floor plans only, every
   acceptable type accepted, masking by tie groups, degenerate starts dropped), geometric
   support and the expert's joint allocation and placement relaxation: the tiny test split
   now holds 20 episodes instead of 23, (0.086957, 0.015564, 0.130435, 5877) ->
   (0.15, 0.019414, 0.25, 4556).
6. One definition of a receptacle's preposition (tasks/spec.py CONTAINERS, used by
   templates and paraphrases): Dresser takes "on" (ALFRED says "on the dresser" 998 times,
   "in" 41), Pan and Toaster "in". Only instructions of tasks putting something on a
   dresser or in a pan or toaster change; none of the tiny or default recipe's tasks does,
   and the random submission never reads instructions: constants unchanged,
   (0.15, 0.019414, 0.25, 4556).
7. Exact geometry (docs/scenes.md, "Geometry"): sight lines by an exact grid traversal
   instead of samples every 0.05 m, and every heading a pose on an instance's own cell.
   Interaction poses and observations change (the tiny build's towel and toilet-paper
   holders gain own-cell headings), so the random agents' action masks and pickups do:
   (0.15, 0.019414, 0.25, 4556) -> (0.2, 0.020993, 0.3, 4534).
8. Team quota for Type IV (episodes/build.py, TEAM_DRAWS): a tidy-up episode whose expert
   plan leaves an agent idle redraws its start poses (up to 4 draws, from a stream of its
   own), so Type IV episodes of the default and paper builds change where the first draw
   left an agent idle (default: plans using every agent 74.2% -> 89.1% of 624), and the
   manifest's provenance gains `team_quota`. Types I-III are byte-identical and the tiny
   recipe has no Type IV: constants unchanged, (0.2, 0.020993, 0.3, 4534).
9. Paraphrases say more (docs/language.md, "Paraphrases"): new sentence patterns and frames,
   adverbs and openers, more templates, and a task's paraphrase stream keyed by its scene's
   types as well as the task, so the same task in two scenes or at two mask levels is said
   in other words. Every paraphrase of the default and paper builds changes (templates do
   not); episodes and demonstrations do not, the tiny recipe writes no paraphrases and the
   random submission never reads instructions: constants unchanged, (0.2, 0.020993, 0.3,
   4534).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from tiny_build import tiny_build

from emtp_bench import make_env
from emtp_bench.scoring.score import score
from emtp_bench.scoring.split import SplitData

RANDOM_SEED = 0
# (SR, SPL, lenient SR, total agent actions) of the random submission on tiny/test_unseen
RANDOM_SCORES = (0.2, 0.020993, 0.3, 4534)


def random_submission(split: SplitData, path, seed: int) -> None:
    """Each agent draws uniformly among its masked-in actions (never Stop) every step."""
    lines = []
    for episode_id in sorted(split.episodes):
        info = split.episodes[episode_id]
        env = make_env(split.spec(episode_id), communication=False, world=split.world_of(info))
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng([seed, len(lines)])
        steps = []
        while env.agents:
            joint = {}
            for agent in env.agents:
                mask = np.asarray(obs[agent]["action_mask"]).copy()
                mask[4] = 0  # never Stop
                joint[agent] = int(rng.choice(np.flatnonzero(mask)))
            row = [
                None
                if name not in joint
                else env.decode_action(joint[name]).text(env.world.object_ids)
                for name in env.possible_agents
            ]
            obs, *_ = env.step(joint)
            steps.append(row)
        lines.append(json.dumps({"episode_id": episode_id, "actions": steps}))
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def split(tmp_path_factory):
    dataset, _ = tiny_build(tmp_path_factory)
    return SplitData(dataset / "test_unseen")


def test_random_submission_scores_its_recorded_constant(split, tmp_path):
    sub = tmp_path / "random.jsonl"
    random_submission(split, sub, RANDOM_SEED)
    overall = score(split.path, sub).scores["overall"]
    got = (
        round(overall["SR"], 6),
        round(overall["SPL"], 6),
        round(overall["lenient_SR"], 6),
        overall["total_actions"],
    )
    assert got == RANDOM_SCORES


def test_random_submission_is_deterministic(split, tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    random_submission(split, a, RANDOM_SEED)
    random_submission(split, b, RANDOM_SEED)
    assert a.read_bytes() == b.read_bytes()


def test_score_on_workers_and_a_dask_cluster_writes_the_local_reports(split, tmp_path):
    """``emtp-bench score --workers 2`` and ``--executor dask`` (a LocalCluster of one
    worker process) replay on workers and write the same report bytes as the local scorer."""
    pytest.importorskip("distributed")
    from click.testing import CliRunner

    from emtp_bench.cli.main import cli

    sub = tmp_path / "random.jsonl"
    random_submission(split, sub, RANDOM_SEED)
    base = ["score", "--split", str(split.path), "--submission", str(sub), "--quiet"]
    runs = {
        "local": [],
        "workers": ["--workers", "2"],
        "dask": ["--executor", "dask", "--workers", "1"],
    }
    for name, extra in runs.items():
        result = CliRunner().invoke(cli, [*base, "--out", str(tmp_path / name), *extra])
        assert result.exit_code == 0, result.output
    for name in ("scores.json", "table.md", "results.parquet"):
        local = (tmp_path / "local" / name).read_bytes()
        for run in ("workers", "dask"):
            assert (tmp_path / run / name).read_bytes() == local, (run, name)
    result = CliRunner().invoke(cli, [*base, "--out", str(tmp_path / "x"), "--scheduler", "h:1"])
    assert result.exit_code == 2 and "--scheduler h:1 needs --executor dask" in result.output
