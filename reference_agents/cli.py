"""Command line: ``python -m reference_agents {list,run,suite,report}``.

* ``list``: the agent names with what each does;
* ``run --agent NAME --split DIR --out FILE [--workers N] [--limit K]``: a submission;
* ``suite --split DIR --runs DIR [--agents A,B] [--workers N] [--limit K]``: every listed
  agent (or those named) into ``DIR/<agent>.jsonl``;
* ``report --split DIR --runs DIR [--out FILE] [--chart FILE]``: Tables III and IV as
  Markdown (printed and written to ``report.md``) and a bar chart (``report.png``);
* ``learn ...``: training data and the learned planner (:mod:`reference_agents.learned.cli`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from emtp_bench import EmtpError
from reference_agents.instruction import PARSERS
from reference_agents.registry import LISTED, describe, parse_agent


def _run(args: argparse.Namespace) -> None:
    from reference_agents.runner import run_split

    if args.agent == "learned" or args.model:
        summary = _run_learned(args)
    else:
        summary = run_split(
            args.split,
            args.agent,
            args.out,
            workers=args.workers,
            limit=args.limit,
            reader=args.reader,
            progress=not args.quiet,
        )
    print(
        f"{summary.agent}: {summary.episodes} episodes in {summary.seconds:.1f} s "
        f"({summary.episodes_per_second:.1f} episodes/s) -> {summary.out}"
    )
    if args.score:
        from emtp_bench.scoring.score import score

        report = score(Path(args.split), summary.out, Path(args.score))
        o = report.scores["overall"]
        print(f"SR {100 * o['SR']:.1f}  SPL {100 * o['SPL']:.1f}  (scores in {args.score})")


def _run_learned(args: argparse.Namespace):
    if args.agent != "learned" or not args.model:
        raise EmtpError("--agent learned and --model MODEL_DIR go together")
    try:
        import torch  # noqa: F401
    except ImportError:
        raise EmtpError("--agent learned needs PyTorch: pip install 'emtp-bench[learn]'") from None
    from reference_agents.learned.run import run_learned

    return run_learned(args.split, args.model, args.out, limit=args.limit, progress=not args.quiet)


def _suite(args: argparse.Namespace) -> None:
    from reference_agents.runner import RunSummary, run_many

    names = [n.strip() for n in args.agents.split(",")] if args.agents else list(LISTED)
    for name in names:
        parse_agent(name)
    runs = Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)

    def report(summary: RunSummary) -> None:
        print(
            f"{summary.agent}: {summary.episodes} episodes in {summary.seconds:.1f} s "
            f"({summary.episodes_per_second:.1f}/s)",
            flush=True,
        )

    summaries = run_many(
        args.split,
        [(name, runs / f"{name}.jsonl") for name in names],
        workers=args.workers,
        limit=args.limit,
        reader=args.reader,
        progress=not args.quiet,
        report=report,
    )
    print(f"{len(names)} agents in {sum(s.seconds for s in summaries):.0f} s")


def _report(args: argparse.Namespace) -> None:
    from reference_agents.report import bar_chart, render

    runs = Path(args.runs)
    text = render(Path(args.split), runs)
    out = Path(args.out) if args.out else runs / "report.md"
    out.write_text(text, encoding="utf-8")
    chart = bar_chart(
        Path(args.split), runs, Path(args.chart) if args.chart else runs / "report.png"
    )
    print(text)
    print(f"written {out} and {chart}")


def _list(args: argparse.Namespace) -> None:
    width = max(len(n) for n in LISTED)
    for name in LISTED:
        print(f"{name:<{width}}  {describe(parse_agent(name))}")
    print(
        "\nAny <ftd|dtd|oracle>-<random|init|fta|dta|oracle_fta|oracle_dta>[-nocomm] "
        "and single-<td>[-<ta>] also parse."
    )


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m reference_agents", description=__doc__.split("\n")[0]
    )
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="agent names").set_defaults(func=_list)
    sub.add_parser("learn", help="training data and the learned planner (learn --help)")

    def common(q: argparse.ArgumentParser) -> None:
        q.add_argument("--split", required=True, help="a built split directory")
        q.add_argument("--workers", type=int, default=1, help="worker processes")
        q.add_argument("--limit", type=int, default=None, help="only the first K episodes")
        q.add_argument("--reader", choices=PARSERS, default="auto", help="instruction reader")
        q.add_argument("--quiet", action="store_true", help="no progress bar")

    run = sub.add_parser("run", help="run one agent on a split")
    run.add_argument("--agent", required=True)
    run.add_argument("--out", required=True, help="submission JSONL to write")
    run.add_argument("--score", default=None, help="also score into this directory")
    run.add_argument("--model", default=None, help="--agent learned: a 'learn train' directory")
    common(run)
    run.set_defaults(func=_run)

    suite = sub.add_parser("suite", help="run several agents into a directory")
    suite.add_argument("--runs", required=True)
    suite.add_argument("--agents", default=None, help="comma-separated names (default: list)")
    common(suite)
    suite.set_defaults(func=_suite)

    report = sub.add_parser("report", help="Tables III and IV from a directory of runs")
    report.add_argument("--split", required=True)
    report.add_argument("--runs", required=True)
    report.add_argument("--out", default=None, help="Markdown file (default RUNS/report.md)")
    report.add_argument("--chart", default=None, help="PNG file (default RUNS/report.png)")
    report.set_defaults(func=_report)
    return p


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["learn"]:
        from reference_agents.learned.cli import main as learn_main

        learn_main(argv[1:])
    args = parser().parse_args(argv)
    try:
        args.func(args)
    except EmtpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(getattr(exc, "exit_code", 2)) from None
