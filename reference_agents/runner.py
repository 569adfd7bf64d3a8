"""Run a policy on a split's episodes through the PettingZoo environment and write a
submission (JSONL, one line per episode, sorted by episode id, byte-identical across runs
and worker counts). Episodes come from :class:`emtp_bench.policy.SplitEpisodes` and are
rolled out by :func:`emtp_bench.policy.run_episode`."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from emtp_bench import EmtpError
from emtp_bench.policy import SplitEpisodes, run_episode, submission_text
from emtp_bench.processes import worker_pool
from emtp_bench.scoring.submission import validate
from reference_agents.registry import parse_agent
from reference_agents.team import OracleNeedsAnswersError, make_policy

# workers -------------------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(split_dir: str, reader: str, answers: str | None = None) -> None:
    _WORKER["episodes"] = SplitEpisodes(split_dir, answers)
    _WORKER["reader"] = reader


def _run_chunk(task: tuple[str, Sequence[str]]) -> list[tuple[str, str]]:
    agent, episode_ids = task
    episodes: SplitEpisodes = _WORKER["episodes"]
    out = []
    for episode_id in episode_ids:
        policy = make_policy(agent, reader=_WORKER["reader"])
        out.append((episode_id, submission_text(run_episode(episodes.context(episode_id), policy))))
    return out


def _chunks(episodes: SplitEpisodes, ids: Sequence[str], size: int = 6) -> list[list[str]]:
    """Episodes grouped by world (scene, removed instances and scattered moves), at most
    ``size`` per chunk."""
    groups: dict[tuple, list[str]] = {}
    for episode_id in ids:
        info = episodes.split.episodes[episode_id]
        key = (info.scene_id, tuple(sorted(info.removed_objects)), info.scattered)
        groups.setdefault(key, []).append(episode_id)
    out = []
    for key in sorted(groups):
        members = groups[key]
        out += [members[n : n + size] for n in range(0, len(members), size)]
    return out


@dataclass(frozen=True)
class RunSummary:
    agent: str
    episodes: int
    seconds: float
    out: Path

    @property
    def episodes_per_second(self) -> float:
        return self.episodes / self.seconds if self.seconds > 0 else float("inf")


def run_split(
    split_dir: Path | str,
    agent: str,
    out: Path | str,
    workers: int = 1,
    limit: int | None = None,
    reader: str = "auto",
    progress: bool = True,
    episode_ids: Sequence[str] | None = None,
    answers: Path | str | None = None,
) -> RunSummary:
    """Run ``agent`` on the split's episodes (the first ``limit`` by id) into ``out``."""
    return run_many(
        split_dir, [(agent, out)], workers, limit, reader, progress, episode_ids, answers=answers
    )[0]


def run_many(
    split_dir: Path | str,
    runs: Sequence[tuple[str, Path | str]],
    workers: int = 1,
    limit: int | None = None,
    reader: str = "auto",
    progress: bool = True,
    episode_ids: Sequence[str] | None = None,
    report: Callable[[RunSummary], None] | None = None,
    answers: Path | str | None = None,
) -> list[RunSummary]:
    """Run each ``(agent, out)`` of ``runs`` in turn, sharing one pool of ``workers``
    processes; each submission is validated before the next agent starts. On a public
    split, ``answers`` (the release's private key) is what Oracle-TD agents need."""
    for agent, _ in runs:
        make_policy(agent, reader=reader)  # fail early on a bad name
    if int(workers) < 1:
        raise EmtpError(f"workers must be a positive number of processes, got {workers!r}")
    if limit is not None and int(limit) < 1:
        raise EmtpError(f"limit must be a positive number of episodes, got {limit!r}")
    split_dir = Path(split_dir)
    episodes = SplitEpisodes(split_dir, answers)
    if episodes.split.public and episodes.split.answers is None:
        for agent, _ in runs:
            if parse_agent(agent).decomposition == "oracle" and parse_agent(agent).kind != "random":
                first = episodes.episode_ids[0] if episodes.episode_ids else "-"
                raise OracleNeedsAnswersError(agent, first)
    ids = list(episode_ids) if episode_ids is not None else episodes.episode_ids
    if limit is not None:
        ids = ids[:limit]
    chunks = _chunks(episodes, ids)
    summaries = []
    with contextlib.ExitStack() as stack:
        pool = None
        if workers > 1:  # workers ignore Ctrl-C; on any error the pool is terminated
            initargs = (str(split_dir), reader, None if answers is None else str(answers))
            pool = stack.enter_context(worker_pool(workers, "spawn", _init_worker, initargs))
        else:
            _WORKER.update(episodes=episodes, reader=reader)
        for agent, out in runs:
            out = Path(out)
            lines: dict[str, str] = {}
            start = time.perf_counter()
            with _progress_bar(progress, agent, len(ids)) as advance:
                tasks = [(agent, chunk) for chunk in chunks]
                results = pool.imap(_run_chunk, tasks) if pool else map(_run_chunk, tasks)
                for result in results:
                    lines.update(result)
                    advance(len(result))
            seconds = time.perf_counter() - start
            write_submission(out, lines, episodes)
            summary = RunSummary(agent, len(ids), seconds, out)
            summaries.append(summary)
            if report is not None:
                report(summary)
    return summaries


def write_submission(out: Path, lines: dict[str, str], episodes: SplitEpisodes) -> None:
    """Write the submission lines (in episode id order) atomically, then validate them."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + f".tmp{os.getpid()}")
    with open(tmp, "w", encoding="ascii", newline="\n") as handle:
        for episode_id in sorted(lines):
            handle.write(lines[episode_id])
    tmp.replace(out)
    checked = validate(out, episodes.split)
    if checked.problems:
        raise EmtpError(f"{out}: the agent wrote an invalid submission: {checked.problems[:5]}")


class _NoBar:
    def __enter__(self):
        return lambda n: None

    def __exit__(self, *exc):
        return False


class _RichBar:
    def __init__(self, label: str, total: int):
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        self.label = label
        self.total = total

    def __enter__(self):
        self.progress.__enter__()
        task = self.progress.add_task(self.label, total=self.total)
        return lambda n: self.progress.advance(task, n)

    def __exit__(self, *exc):
        return self.progress.__exit__(*exc)


def _progress_bar(show: bool, label: str, total: int):
    return _RichBar(label, total) if show else _NoBar()
