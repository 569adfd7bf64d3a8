"""``emtp-agents learn``: export training samples (and, with the ``learn`` extra, train).

* ``learn export --split DIR --out DIR [--shard-size N] [--limit K] [--quiet]``: sub-goal
  samples of every expert demonstration of a split (:mod:`reference_agents.learned.export`).
"""

from __future__ import annotations

import sys

import click

from emtp_bench import EmtpError


def _fail(exc: EmtpError) -> None:
    click.echo(f"error: {exc}", err=True)
    raise SystemExit(getattr(exc, "exit_code", 2))


@click.group(name="learn", help="Training data and the learned planner.")
def learn() -> None:
    pass


@learn.command(name="export")
@click.option("--split", "split_dir", required=True, help="a built split directory")
@click.option("--out", required=True, help="directory for the shards and manifest.json")
@click.option("--shard-size", default=2048, show_default=True, type=int, help="samples a shard")
@click.option("--limit", default=None, type=int, help="only the first K episodes")
@click.option("--quiet", is_flag=True, help="no progress bar")
def export_command(split_dir: str, out: str, shard_size: int, limit: int | None, quiet: bool):
    """Replay every expert demonstration of a split into sub-goal training samples."""
    from reference_agents.learned.export import export_split

    try:
        s = export_split(split_dir, out, shard_size=shard_size, limit=limit, progress=not quiet)
    except EmtpError as exc:
        _fail(exc)
    click.echo(
        f"{s.samples} samples of {s.episodes} episodes in {s.shards} shards, "
        f"{s.seconds:.1f} s ({s.samples_per_second:.0f} samples/s); re-executed sub-goals "
        f"reach the goal within L in {s.reached}/{s.episodes} -> {s.out}"
    )


def main(argv: list[str]) -> None:
    """Run the ``learn`` group on ``argv`` (the arguments after ``learn``)."""
    learn.main(args=argv, prog_name="emtp-agents learn", standalone_mode=True)
    sys.exit(0)
