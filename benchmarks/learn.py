"""Speed of the learning pipeline: export, training and the learned agent.

Usage: python benchmarks/learn.py --build out/default --work DIR [--limit K] [--epochs N]
       [--episodes M] [--workers W] [--export-only] [--reference] [--train-split NAME]

Exports the sub-goal samples of the build's train split (or of the split NAME, e.g. the
Easy subsample ``train_easy`` of benchmarks/subsample_split.py; the first K episodes, all by
default) and of valid_unseen (with W worker processes, default 1; ``--reference`` times the
reference path of ``export_episode`` instead of the fast one), trains the learned planner
on the Easy train samples for N epochs (default 2, after one pre-training epoch), and runs
it on the first M episodes of test_unseen (default 50). Prints for each stage the wall
time, the CPU time of this process and of its finished workers, the rate (samples/s or
episodes/s by wall and by CPU time) and the peak resident memory so far of this process
and of its largest worker (``ru_maxrss``).
With ``--per-stratum K`` it then draws K episodes of test_unseen per (setting, task type)
(``make_rng(0, "learn", "subsample")``), runs the learned agent and ``--compare`` (a
reference agent, default dtd-dta) on them, scores both and prints SR and SPL with 95%
intervals (bootstrap clustered by task) over the subsample, by setting and type, as
Markdown. Needs the ``learn`` extra (pip install -e ".[learn]").
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import numpy as np

from emtp_bench.rng import make_rng
from emtp_bench.scoring.intervals import cluster_bootstrap_many
from emtp_bench.scoring.score import score
from emtp_bench.scoring.split import SplitData
from reference_agents.learned.export import export_split
from reference_agents.learned.run import run_learned
from reference_agents.learned.train import train


def _peak_mib(who: int = resource.RUSAGE_SELF) -> float:
    return resource.getrusage(who).ru_maxrss / 1024


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its finished child processes."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


class Stage:
    def __init__(self, name: str):
        self.name = name

    def __enter__(self):
        self.wall = time.perf_counter()
        self.cpu = _cpu_seconds()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.wall
        self.cpu = _cpu_seconds() - self.cpu
        return False

    def line(self, count: int, unit: str) -> str:
        workers = _peak_mib(resource.RUSAGE_CHILDREN)
        return (
            f"{self.name:<22} {count:>8} {unit:<9} wall {self.wall:8.1f} s "
            f"({count / self.wall:9.1f}/s)  cpu {self.cpu:8.1f} s ({count / self.cpu:9.1f}/s)  "
            f"peak {_peak_mib():7.0f} MiB" + (f" (workers {workers:.0f} MiB)" if workers else "")
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", required=True, type=Path, help="a built dataset (out/<recipe>)")
    p.add_argument("--work", required=True, type=Path, help="directory for samples and model")
    p.add_argument("--limit", type=int, default=None, help="train episodes to export")
    p.add_argument(
        "--train-split",
        default="train",
        help="the build's split to export and train on (e.g. train_easy, a subsample)",
    )
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--skip-training", action="store_true", help="reuse WORK/model and samples")
    p.add_argument("--episodes", type=int, default=50, help="test_unseen episodes to run")
    p.add_argument("--per-stratum", type=int, default=0, help="subsample size per stratum")
    p.add_argument("--compare", default="dtd-dta", help="reference agent on the subsample")
    p.add_argument("--workers", type=int, default=1, help="export worker processes")
    p.add_argument("--export-only", action="store_true", help="stop after the export")
    p.add_argument("--reference", action="store_true", help="time the reference export")
    args = p.parse_args()
    work = args.work
    if not args.skip_training:
        options = {"limit": args.limit, "progress": False, "workers": args.workers}
        options["reference"] = args.reference
        with Stage("export train") as stage:
            summary = export_split(args.build / args.train_split, work / "train", **options)
        print(stage.line(summary.samples, "samples"), f"({summary.episodes} episodes)")
        with Stage("export valid_unseen") as stage:
            valid = export_split(args.build / "valid_unseen", work / "valid", **options)
        print(stage.line(valid.samples, "samples"))
        if args.export_only:
            return
        with Stage("train") as stage:
            record = train(
                work / "train",
                work / "model",
                epochs=args.epochs,
                pretrain_epochs=1,
                valid_dir=work / "valid",
                progress=False,
            )
        seen = record["train_samples"] * (args.epochs + 1)
        print(
            stage.line(seen, "samples"),
            f"({record['train_samples']} Easy samples x {args.epochs + 1} epochs)",
        )
        print("valid_unseen:", record["history"][-1]["valid"])
    with Stage("learned agent") as stage:
        run = run_learned(
            args.build / "test_unseen",
            work / "model",
            work / "learned.jsonl",
            limit=args.episodes,
            progress=False,
        )
    print(stage.line(run.episodes, "episodes"))
    if args.per_stratum:
        subsample_table(args.build / "test_unseen", work, args.per_stratum, args.compare)


def subsample(split: SplitData, per_stratum: int) -> list[str]:
    """K episodes per (setting, task type), drawn with a seeded generator."""
    strata: dict[tuple[str, str], list[str]] = {}
    for episode_id, info in sorted(split.episodes.items()):
        strata.setdefault((info.setting, info.task_type), []).append(episode_id)
    rng = make_rng(0, "learn", "subsample")
    chosen = []
    for key in sorted(strata):
        ids = strata[key]
        picks = rng.choice(len(ids), size=min(per_stratum, len(ids)), replace=False)
        chosen += [ids[int(k)] for k in sorted(picks)]
    return chosen


def _figures(rows) -> str:
    if not len(rows):
        return "- | -"
    intervals = cluster_bootstrap_many(
        {"SR": rows["success"].astype(float), "SPL": rows["spl"]}, rows["task_id"].tolist()
    )
    cells = []
    for key, values in (("SR", rows["success"].astype(float)), ("SPL", rows["spl"])):
        low, high = intervals[key]
        cells.append(f"{100 * np.mean(values):.1f} [{100 * low:.1f}, {100 * high:.1f}]")
    return " | ".join(cells)


def subsample_table(split_dir: Path, work: Path, per_stratum: int, compare: str) -> None:
    import pandas as pd

    from reference_agents.runner import run_split

    split = SplitData(split_dir)
    ids = subsample(split, per_stratum)
    print(f"\nsubsample: {len(ids)} episodes of {split_dir} ({per_stratum} per setting x type)")
    runs = {}
    with Stage("learned (subsample)") as stage:
        run_learned(
            split_dir, work / "model", work / "sub-learned.jsonl", episode_ids=ids, progress=False
        )
    print(stage.line(len(ids), "episodes"))
    runs["learned"] = work / "sub-learned.jsonl"
    run_split(split_dir, compare, work / f"sub-{compare}.jsonl", episode_ids=ids, progress=False)
    runs[compare] = work / f"sub-{compare}.jsonl"
    print("\n| Agent | Setting | Type | n | SR | SPL |\n|---|---|---|---|---|---|")
    for name, path in runs.items():
        score(split_dir, path, work / f"scores-{name}")
        rows = pd.read_parquet(work / f"scores-{name}" / "results.parquet")
        rows = rows[rows["submitted"]]
        for setting in ("easy", "hard"):
            for task_type in sorted(rows["task_type"].unique()):
                part = rows[(rows["setting"] == setting) & (rows["task_type"] == task_type)]
                print(f"| {name} | {setting} | {task_type} | {len(part)} | {_figures(part)} |")
            part = rows[rows["setting"] == setting]
            print(f"| {name} | {setting} | all | {len(part)} | {_figures(part)} |")


if __name__ == "__main__":
    main()
