"""Entry point of the ``emtp-bench`` command.

Each command's module is imported only when the command is looked up (inside click's
invocation), so starting the command is quick and a Ctrl-C while the heavy modules load
(matplotlib, spaCy, pyarrow) still ends in "Aborted!" and exit code 130.
"""

from __future__ import annotations

import importlib

import click

import emtp_bench
from emtp_bench.cli.common import CONTEXT_SETTINGS, EmtpGroup

#: command name -> "module:attribute" of its click command
COMMANDS = {
    "audit": "emtp_bench.cli.audit:audit_command",
    "build": "emtp_bench.cli.build:build_command",
    "compare": "emtp_bench.cli.compare:compare_command",
    "expert": "emtp_bench.cli.build:expert_command",
    "kb": "emtp_bench.cli.kb:kb_group",
    "mine": "emtp_bench.cli.mine:mine_command",
    "paraphrase": "emtp_bench.cli.paraphrase:paraphrase_command",
    "release": "emtp_bench.cli.release:release_command",
    "render": "emtp_bench.cli.render:render_group",
    "scenes": "emtp_bench.cli.scenes:scenes_group",
    "schemas": "emtp_bench.cli.schemas:schemas_group",
    "score": "emtp_bench.cli.score:score_command",
    "tasks": "emtp_bench.cli.tasks:tasks_command",
    "validate": "emtp_bench.cli.build:validate_command",
}


class LazyGroup(EmtpGroup):
    """An :class:`EmtpGroup` whose commands are imported when first looked up."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*super().list_commands(ctx), *COMMANDS})

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in self.commands and name in COMMANDS:
            module, attribute = COMMANDS[name].split(":")
            self.add_command(getattr(importlib.import_module(module), attribute), name)
        return super().get_command(ctx, name)


@click.group(cls=LazyGroup, context_settings=CONTEXT_SETTINGS)
@click.version_option(emtp_bench.__version__, prog_name="emtp-bench")
def cli() -> None:
    """Build and score a benchmark for embodied multi-agent task planning.

    Example: emtp-bench build --recipe recipes/default.yaml --out out
    """


def main() -> None:
    cli(prog_name="emtp-bench")


if __name__ == "__main__":
    main()
