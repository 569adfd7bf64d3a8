"""``emtp-agents learn``: export training samples (and, with the ``learn`` extra, train).

* ``learn export --split DIR --out DIR [--shard-size N] [--limit K] [--workers W]
  [--quiet]``: sub-goal samples of every expert demonstration of a split
  (:mod:`reference_agents.learned.export`; the shards do not depend on ``W``);
* ``learn train --data DIR --out MODEL_DIR [--valid DIR] [--epochs N] [--seed S]``: the
  learned planner on the Easy samples (:mod:`reference_agents.learned.train`; needs the
  ``learn`` extra, PyTorch).
"""

from __future__ import annotations

import click

from emtp_bench import EmtpError


def _fail(exc: EmtpError) -> None:
    click.echo(f"Error: {exc}", err=True)
    raise SystemExit(getattr(exc, "exit_code", 2))


@click.group(
    name="learn",
    help="Training data and the learned planner.\n\nExample: emtp-agents learn export "
    "--split out/default/train --out samples/train",
)
def learn() -> None:
    pass


@learn.command(name="export")
@click.option("--split", "split_dir", required=True, help="a built split directory")
@click.option("--out", required=True, help="directory for the shards and manifest.json")
@click.option("--shard-size", default=2048, show_default=True, type=int, help="samples a shard")
@click.option("--limit", default=None, type=int, help="only the first K episodes")
@click.option(
    "--workers",
    default=1,
    show_default=True,
    type=int,
    help="worker processes (the shards do not depend on it)",
)
@click.option("--quiet", is_flag=True, help="no progress bar")
def export_command(
    split_dir: str, out: str, shard_size: int, limit: int | None, workers: int, quiet: bool
):
    """Replay every expert demonstration of a split into sub-goal training samples.

    Example: emtp-agents learn export --split out/default/train --out samples/train --workers 2
    """
    from reference_agents.learned.export import export_split

    try:
        s = export_split(
            split_dir,
            out,
            shard_size=shard_size,
            limit=limit,
            progress=not quiet,
            workers=workers,
        )
    except EmtpError as exc:
        _fail(exc)
    click.echo(
        f"{s.samples} samples of {s.episodes} episodes in {s.shards} shards, "
        f"{s.seconds:.1f} s ({s.samples_per_second:.0f} samples/s); re-executed sub-goals "
        f"reach the goal within L in {s.reached}/{s.episodes} -> {s.out}"
    )


@learn.command(name="train")
@click.option(
    "--data",
    "data_dir",
    required=True,
    multiple=True,
    help="samples from 'learn export' (train); repeat for several exports",
)
@click.option("--out", required=True, help="model directory to write")
@click.option("--valid", "valid_dir", default=None, help="samples of valid_unseen to evaluate")
@click.option("--epochs", default=10, show_default=True, type=int)
@click.option("--pretrain-epochs", default=2, show_default=True, type=int, help="encoder only")
@click.option("--seed", default=0, show_default=True, type=int)
@click.option(
    "--threads",
    default=1,
    show_default=True,
    type=int,
    help="PyTorch CPU threads (a run is deterministic for a seed and a thread count)",
)
@click.option("--quiet", is_flag=True, help="no progress")
def train_command(data_dir, out, valid_dir, epochs, pretrain_epochs, seed, threads, quiet):
    """Train the learned planner on exported samples (Easy episodes only).

    Example: emtp-agents learn train --data samples/train --out models/learned --epochs 10
    """
    try:
        import torch  # noqa: F401
    except ImportError:
        _fail(EmtpError("learn train needs PyTorch: pip install 'emtp-bench[learn]'"))
    from reference_agents.learned.train import train

    try:
        record = train(
            list(data_dir),
            out,
            epochs=epochs,
            seed=seed,
            valid_dir=valid_dir,
            pretrain_epochs=pretrain_epochs,
            progress=not quiet,
            threads=threads,
        )
    except EmtpError as exc:
        _fail(exc)
    last = record["history"][-1]
    valid = last.get("valid") or {}
    extra = "".join(f", valid {k} {v:.3f}" for k, v in valid.items() if isinstance(v, float))
    click.echo(
        f"trained {record['parameters']} parameters on {record['train_samples']} samples in "
        f"{record['seconds']:.1f} s, {record['cpu_seconds']:.1f} CPU-s "
        f"({record['samples_per_second']} samples/s); "
        f"loss {last['total']:.3f}{extra} -> {out}"
    )


@learn.command(name="evaluate")
@click.option("--model", "model_dir", required=True, help="a model directory from 'learn train'")
@click.option("--data", "data_dir", required=True, help="samples from 'learn export'")
@click.option("--setting", type=click.Choice(["easy", "hard"]), default=None, help="only these")
def evaluate_command(model_dir: str, data_dir: str, setting: str | None):
    """Receptacle accuracy, distance error, sub-goal move and stop accuracy on samples.

    Example: emtp-agents learn evaluate --model models/learned --data samples/valid
    """
    try:
        import torch  # noqa: F401
    except ImportError:
        _fail(EmtpError("learn evaluate needs PyTorch: pip install 'emtp-bench[learn]'"))
    from reference_agents.learned.data import SampleSet
    from reference_agents.learned.train import Groups, evaluate, load_model

    try:
        model, _ = load_model(model_dir)
        groups = Groups.of(SampleSet(data_dir), setting)
    except EmtpError as exc:
        _fail(exc)
    metrics = evaluate(model, groups)
    click.echo(", ".join(f"{k} {v:.4g}" for k, v in metrics.items()))
