"""The ``emtp-agents`` command line (also ``python -m reference_agents``):

* ``list``: the agent names with what each does;
* ``run --agent NAME --split DIR --out FILE``: one agent's submission (``--score DIR`` also
  scores it);
* ``suite --split DIR --runs DIR [--agents A,B]``: every listed agent (or those named) into
  ``DIR/<agent>.jsonl``;
* ``report --split DIR --runs DIR``: Tables III and IV as Markdown (printed and written to
  ``RUNS/report.md``) and a bar chart (``RUNS/report.png``);
* ``learn ...``: training data and the learned planner (:mod:`reference_agents.learned.cli`).

Same style as ``emtp-bench``: one line per error, defaults shown in every help.
"""

from __future__ import annotations

import os
from importlib import metadata
from pathlib import Path
from typing import Any

import click

from emtp_bench import EmtpError
from emtp_bench.cli.common import (
    CONTEXT_SETTINGS,
    EmtpGroup,
    InputDirectory,
    InputFile,
    OutputPath,
    SplitDirectory,
    console,
    executor_options,
    quiet_option,
)
from reference_agents.instruction import PARSERS
from reference_agents.learned.cli import learn as learn_group
from reference_agents.learned.variants import LEARNED_VARIANTS
from reference_agents.registry import LISTED, UnknownAgentError, describe, parse_agent
from reference_agents.text_agents import TEXT_AGENTS, is_text_agent

NAMES_HELP = (
    "an agent name (see 'emtp-agents list'), or learned[-single][-<td>-<ta>][-nocomm] with --model"
)
LEARNED = "learned"  # the learned planner, run from a 'learn train' model directory
CHART_FORMATS = (".png", ".svg", ".pdf")


def _is_learned(name: str) -> bool:
    return name.strip().lower().split("-")[0] == LEARNED


class AgentName(click.ParamType):
    """One agent name that parses (:func:`reference_agents.registry.parse_agent`)."""

    name = "agent"

    def convert(self, value: Any, param, ctx) -> str:
        if _is_learned(str(value)):
            from reference_agents.learned.variants import UnknownVariantError, parse_variant

            try:
                return parse_variant(str(value)).name
            except UnknownVariantError as exc:
                self.fail(str(exc), param, ctx)
        if is_text_agent(str(value)):
            return str(value).strip().lower()
        try:
            parse_agent(str(value))
        except UnknownAgentError as exc:
            self.fail(str(exc), param, ctx)
        return str(value)


class AgentNames(click.ParamType):
    """Comma-separated agent names, each of which parses; no repeats."""

    name = "agents"

    def convert(self, value: Any, param, ctx) -> tuple[str, ...]:
        if isinstance(value, tuple):
            return value
        names = tuple(n.strip() for n in str(value).split(","))
        if not all(names):
            self.fail(f"expected comma-separated agent names, got '{value}'", param, ctx)
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            self.fail(f"agent(s) named twice: {', '.join(repeated)}", param, ctx)
        for name in names:
            try:
                parse_agent(name)
            except UnknownAgentError as exc:
                self.fail(str(exc), param, ctx)
        return names


def _version() -> str:
    try:
        return metadata.version("emtp-bench")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


def run_options(command):
    """Options shared by ``run`` and ``suite``."""
    for option in reversed(
        (
            click.option(
                "--split",
                "split_dir",
                required=True,
                type=SplitDirectory(),
                help="A built split directory (holding episodes.parquet).",
            ),
            click.option(
                "--workers",
                type=click.IntRange(1, 64),
                default=1,
                help="Worker processes (the submission does not depend on it).",
            ),
            click.option(
                "--limit",
                type=click.IntRange(min=1),
                default=None,
                help="Only the first K episodes by id [default: all].",
            ),
            click.option(
                "--reader",
                type=click.Choice(PARSERS),
                default="auto",
                help="Instruction reader: the language parser, the template rules, or "
                "the parser with the rules as fallback (auto).",
            ),
            click.option(
                "--answers",
                type=InputFile(),
                default=None,
                help="Private answer key of a public split (emtp-bench release): only the "
                "Oracle-TD agents need it, and scoring a public split does.",
            ),
            quiet_option(),
        )
    ):
        command = option(command)
    return command


def llm_options(command):
    """The LLM agent's options (docs/text.md)."""
    for option in reversed(
        (
            click.option(
                "--base-url",
                default=None,
                help="With --agent llm: the OpenAI-compatible server, e.g. "
                "http://127.0.0.1:8000/v1.",
            ),
            click.option(
                "--mode",
                type=click.Choice(("centralized", "decentralized")),
                default="centralized",
                help="With --agent llm: one planner for the team, or one per agent.",
            ),
            click.option(
                "--max-tokens",
                type=click.IntRange(min=1),
                default=256,
                help="With --agent llm: the largest reply, in tokens.",
            ),
            click.option(
                "--concurrency",
                type=click.IntRange(1, 256),
                default=1,
                help="Text agents: episodes run at once (the submission does not depend on it).",
            ),
            click.option(
                "--replay",
                type=InputDirectory(),
                default=None,
                help="With --agent llm: answer from these transcripts only, offline.",
            ),
            click.option(
                "--transcripts",
                type=OutputPath("dir"),
                default=None,
                help="With --agent llm: where each episode's calls go [default: OUT.transcripts].",
            ),
            click.option(
                "--timeout",
                type=click.FloatRange(min=0, min_open=True),
                default=60.0,
                help="With --agent llm: seconds per request.",
            ),
            click.option(
                "--retries",
                type=click.IntRange(0, 20),
                default=3,
                help="With --agent llm: retries of a failed request (backoff 0.5 s, doubling).",
            ),
            click.option(
                "--api-key",
                envvar="OPENAI_API_KEY",
                default=None,
                show_envvar=True,
                help="With --agent llm: the server's API key (local servers need none).",
            ),
        )
    ):
        command = option(command)
    return command


@click.group(cls=EmtpGroup, context_settings=CONTEXT_SETTINGS)
@click.version_option(_version(), prog_name="emtp-agents")
def cli() -> None:
    """Reference agents for emtp_bench: run them on a built split, score them, and report
    the paper's Tables III and IV.

    Example: emtp-agents run --agent dtd-dta --split out/default/test_unseen --out dtd-dta.jsonl
    """


@cli.command("list")
def list_command() -> None:
    """The agent names, each with what it does.

    Example: emtp-agents list
    """
    width = max(len(n) for n in (*LISTED, *TEXT_AGENTS))
    for name in LISTED:
        console.print(f"{name:<{width}}  {describe(parse_agent(name))}")
    for name, what in TEXT_AGENTS.items():
        console.print(f"{name:<{width}}  {what} (docs/text.md)")
    console.print(
        "\nAny <ftd|dtd|oracle>-<random|init|fta|dta|oracle_fta|oracle_dta>[-nocomm] "
        "and single-<td>[-<ta>] also parse."
    )
    console.print(
        "\nWith --model MODEL_DIR (a 'learn train' model): learned[-single][-<ftd|dtd>-<fta|dta>]"
        "[-nocomm], e.g. " + ", ".join(LEARNED_VARIANTS) + " (docs/environment.md)."
    )


def _summary_line(summary) -> str:
    return (
        f"{summary.agent}: {summary.episodes} episodes in {summary.seconds:.1f} s "
        f"({summary.episodes_per_second:.1f} episodes/s, {summary.cpu_seconds:.1f} CPU-s)"
    )


@cli.command("run")
@click.option("--agent", required=True, type=AgentName(), help=NAMES_HELP.capitalize() + ".")
@run_options
@click.option("--out", required=True, type=OutputPath("file"), help="Submission JSONL to write.")
@click.option(
    "--score",
    "score_dir",
    type=OutputPath("dir"),
    default=None,
    help="Also score the submission into this report directory.",
)
@click.option(
    "--model",
    default=None,
    help="With --agent learned: a model directory written by 'emtp-agents learn train'; "
    "with --agent llm: the model's name on the server.",
)
@llm_options
def run_command(
    agent: str,
    split_dir: Path,
    workers: int,
    limit: int | None,
    reader: str,
    answers: Path | None,
    quiet: bool,
    out: Path,
    score_dir: Path | None,
    model: str | None,
    **llm: Any,
) -> None:
    """Run one agent on a split's episodes and write its submission (JSONL).

    Example: emtp-agents run --agent dtd-dta --split out/default/test_unseen --out dtd-dta.jsonl
    --score scores/dtd-dta

    Example: emtp-agents run --agent llm --base-url http://127.0.0.1:8000/v1 --model
    Qwen/Qwen2.5-7B-Instruct --split out/default/test_unseen --out llm.jsonl
    """
    from reference_agents.runner import run_split

    if is_text_agent(agent):
        summary = _run_text(agent, split_dir, out, model, limit, reader, llm)
    elif _is_learned(agent) or model is not None:
        summary = _run_learned(
            agent, split_dir, Path(model) if model else None, out, limit, quiet, workers
        )
    else:
        summary = run_split(
            split_dir,
            agent,
            out,
            workers=workers,
            limit=limit,
            reader=reader,
            progress=not quiet,
            answers=answers,
        )
    console.print(f"{_summary_line(summary)} -> {summary.out}")
    if score_dir is not None:
        from emtp_bench.scoring.score import score

        report = score(split_dir, summary.out, score_dir, answers=answers)
        o = report.scores["overall"]
        console.print(
            f"SR {100 * o['SR']:.1f}  SPL {100 * o['SPL']:.1f}  (percent; scores in {score_dir})"
        )


def _run_text(agent: str, split_dir: Path, out: Path, model, limit, reader, llm: dict):
    """A text agent's run (docs/text.md); prints the model calls' totals."""
    from reference_agents.text_agents import run_text_agent

    if agent != "llm":
        used = [f"--{k.replace('_', '-')}" for k in ("base_url", "replay") if llm.get(k)]
        if model or used:
            raise click.UsageError(f"{', '.join(used or ['--model'])}: only with --agent llm")
    summary = run_text_agent(
        split_dir,
        agent,
        out,
        mode=llm["mode"],
        base_url=llm["base_url"],
        model=model,
        max_tokens=llm["max_tokens"],
        concurrency=llm["concurrency"],
        replay=llm["replay"],
        transcripts=llm["transcripts"],
        timeout_s=llm["timeout"],
        retries=llm["retries"],
        api_key=llm["api_key"],
        limit=limit,
        reader=reader,
    )
    for line in summary.lines()[1:]:
        console.print(line)
    return summary


def _run_learned(
    agent: str, split_dir: Path, model: Path | None, out: Path, limit, quiet: bool, workers: int
):
    if not _is_learned(agent) or model is None:
        raise click.UsageError("--agent learned[-...] and --model MODEL_DIR go together")
    try:
        import torch  # noqa: F401
    except ImportError:
        raise EmtpError("--agent learned needs PyTorch: pip install 'emtp-bench[learn]'") from None
    from reference_agents.learned.run import run_learned

    return run_learned(
        split_dir, model, out, limit=limit, progress=not quiet, variant=agent, workers=workers
    )


@cli.command("suite")
@executor_options
@click.option(
    "--runs",
    required=True,
    type=OutputPath("dir"),
    help="Directory to write <agent>.jsonl into (created if missing).",
)
@click.option(
    "--agents",
    type=AgentNames(),
    default=None,
    help="Comma-separated agent names [default: every name of 'emtp-agents list'].",
)
@run_options
def suite_command(
    executor: str,
    scheduler: str | None,
    runs: Path,
    agents: tuple[str, ...] | None,
    split_dir: Path,
    workers: int,
    limit: int | None,
    reader: str,
    answers: Path | None,
    quiet: bool,
) -> None:
    """Run several agents on a split, one submission each: a job runs every agent on a
    group of episodes of one world, on local workers or a dask cluster.

    Example: emtp-agents suite --split out/default/test_unseen --runs runs/default
    --agents dtd-dta,random --workers 2 (on a dask cluster: --executor dask --scheduler
    HOST:8786)
    """
    from reference_agents.runner import run_many

    names = list(agents) if agents else list(LISTED)
    runs.mkdir(parents=True, exist_ok=True)
    summaries = run_many(
        split_dir,
        [(name, runs / f"{name}.jsonl") for name in names],
        workers=workers,
        limit=limit,
        reader=reader,
        progress=not quiet,
        report=lambda summary: console.print(_summary_line(summary)),
        answers=answers,
        executor=executor,
        scheduler=scheduler,
    )
    console.print(f"{len(names)} agents in {sum(s.seconds for s in summaries):.0f} s -> {runs}")


@cli.command("report")
@click.option(
    "--split",
    "split_dir",
    required=True,
    type=SplitDirectory(),
    help="The split the runs were made on.",
)
@click.option(
    "--runs",
    required=True,
    type=InputDirectory(),
    help="Directory of <agent>.jsonl submissions (as 'suite' writes).",
)
@click.option(
    "--out",
    type=OutputPath("file"),
    default=None,
    help="Markdown file to write [default: RUNS/report.md].",
)
@click.option(
    "--chart",
    type=OutputPath("file"),
    default=None,
    help="Bar chart to write, PNG, SVG or PDF by extension [default: RUNS/report.png].",
)
@click.option(
    "--answers",
    type=InputFile(),
    default=None,
    help="Private answer key when --split is a public split (emtp-bench release).",
)
def report_command(
    split_dir: Path, runs: Path, out: Path | None, chart: Path | None, answers: Path | None
) -> None:
    """Tables III and IV, the paper's orderings and every run overall, as Markdown (printed
    and written), and a bar chart. Scores are cached beside each submission.

    Example: emtp-agents report --split out/default/test_unseen --runs runs/default
    """
    from reference_agents.report import bar_chart, render

    if chart is not None and chart.suffix.lower() not in CHART_FORMATS:
        raise click.BadParameter(
            f"expected a file ending in {', '.join(CHART_FORMATS)}, got '{chart}'",
            param_hint="'--chart'",
        )
    if not any(runs.glob("*.jsonl")):
        raise click.BadParameter(
            f"'{runs}' holds no submissions (*.jsonl); write some with 'emtp-agents suite'",
            param_hint="'--runs'",
        )
    text = render(split_dir, runs, answers)
    out = out or runs / "report.md"
    _write_text(out, text)
    written = bar_chart(split_dir, runs, chart or runs / "report.png", answers)
    click.echo(text)
    console.print(f"written {out} and {written}")


def _write_text(path: Path, text: str) -> None:
    """Write ``text`` through a temporary file beside ``path``, then rename it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


cli.add_command(learn_group)


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``emtp-agents`` and ``python -m reference_agents``."""
    cli.main(args=argv, prog_name="emtp-agents")


if __name__ == "__main__":
    main()
