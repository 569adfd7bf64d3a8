"""Entry point of the ``emtp-bench`` command."""

from __future__ import annotations

import click

import emtp_bench
from emtp_bench.cli.audit import audit_command
from emtp_bench.cli.build import build_command, expert_command, validate_command
from emtp_bench.cli.common import CONTEXT_SETTINGS, EmtpGroup
from emtp_bench.cli.compare import compare_command
from emtp_bench.cli.kb import kb_group
from emtp_bench.cli.mine import mine_command
from emtp_bench.cli.paraphrase import paraphrase_command
from emtp_bench.cli.release import release_command
from emtp_bench.cli.render import render_group
from emtp_bench.cli.scenes import scenes_group
from emtp_bench.cli.schemas import schemas_group
from emtp_bench.cli.score import score_command
from emtp_bench.cli.tasks import tasks_command


@click.group(cls=EmtpGroup, context_settings=CONTEXT_SETTINGS)
@click.version_option(emtp_bench.__version__, prog_name="emtp-bench")
def cli() -> None:
    """Build and score a benchmark for embodied multi-agent task planning.

    Example: emtp-bench build --recipe recipes/default.yaml --out out
    """


cli.add_command(mine_command)
cli.add_command(kb_group)
cli.add_command(schemas_group)
cli.add_command(scenes_group)
cli.add_command(score_command)
cli.add_command(render_group)
cli.add_command(tasks_command)
cli.add_command(build_command)
cli.add_command(validate_command)
cli.add_command(audit_command)
cli.add_command(expert_command)
cli.add_command(paraphrase_command)
cli.add_command(release_command)
cli.add_command(compare_command)


def main() -> None:
    cli(prog_name="emtp-bench")


if __name__ == "__main__":
    main()
