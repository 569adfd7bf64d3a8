"""Run policies on a split's episodes through the PettingZoo environment and write one
submission per agent (JSONL, one line per episode, sorted by episode id, byte-identical
across runs and worker counts). Episodes come from :class:`emtp_bench.policy.SplitEpisodes`
and are rolled out by :func:`emtp_bench.policy.run_episode`.

Several agents run episode by episode: a job is a group of episodes of one world (scene,
removed instances and scattered moves), and the worker that takes it runs every agent on
each of them in turn, so the compiled world, its visibility tables, the map prior and the
parsed instruction are built once for all the agents (:mod:`reference_agents.team`). Lines
come back in job order and are spooled to one file per agent; each submission is then
written in episode id order and validated."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from emtp_bench import EmtpError
from emtp_bench.executors import check_executor, open_executor
from emtp_bench.policy import SplitEpisodes, run_episode, submission_text
from emtp_bench.scoring.submission import validate
from reference_agents.instruction import parse_instruction
from reference_agents.prior import instances_of, prior_of
from reference_agents.registry import parse_agent
from reference_agents.team import OracleNeedsAnswersError, make_policy

CHUNK = 6  # episodes of one world per job

# workers -------------------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(split_dir: str, reader: str, answers: str | None = None) -> None:
    _WORKER["episodes"] = SplitEpisodes(split_dir, answers)
    _WORKER["reader"] = reader


#: one job's result: per agent, its (episode id, line) pairs and the seconds they took
#: (wall clock and the worker's CPU)
JobResult = list[tuple[str, list[tuple[str, str]], float, float]]


def run_job(task: tuple[Sequence[str], Sequence[str]]) -> JobResult:
    """Run every agent of ``task = (agents, episode_ids)`` on each episode in turn, in the
    worker's split (:func:`_init_worker`)."""
    agents, episode_ids = task
    episodes: SplitEpisodes = _WORKER["episodes"]
    reader = _WORKER["reader"]
    lines: dict[str, list[tuple[str, str]]] = {agent: [] for agent in agents}
    seconds = dict.fromkeys(agents, 0.0)
    cpu = dict.fromkeys(agents, 0.0)
    for episode_id in episode_ids:
        context = episodes.context(episode_id)
        _warm_up(context, reader)
        for agent in agents:
            start, start_cpu = time.perf_counter(), time.process_time()
            policy = make_policy(agent, reader=reader)
            text = submission_text(run_episode(context, policy))
            lines[agent].append((episode_id, text))
            seconds[agent] += time.perf_counter() - start
            cpu[agent] += time.process_time() - start_cpu
    return [(agent, lines[agent], seconds[agent], cpu[agent]) for agent in agents]


def _warm_up(context, reader: str) -> None:
    """Build what every agent of an episode shares (the instruction's reading, the map
    prior and instance table of its world) before the agents' rollouts are timed."""
    parse_instruction(context.instruction, context.kb, reader)
    prior_of(context.world)
    instances_of(context.world)


def _chunks(episodes: SplitEpisodes, ids: Sequence[str], size: int = CHUNK) -> list[list[str]]:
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
    """One agent's run: ``seconds`` is the time its rollouts took and ``cpu_seconds`` the
    CPU time of the processes that ran them (each summed over workers; what the agents of
    an episode share is built before they are timed, the world's compilation aside)."""

    agent: str
    episodes: int
    seconds: float
    out: Path
    cpu_seconds: float = 0.0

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


Mapper = Callable[[Callable[[Any], Any], Iterable[Any]], Iterator[Any]]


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
    executor: str = "local",
    scheduler: str | None = None,
) -> list[RunSummary]:
    """Run every ``(agent, out)`` of ``runs`` on the split's episodes, all agents of a
    group of episodes in one job (see the module docstring), on ``workers`` local
    processes or a dask cluster (``executor="dask"``, on ``scheduler`` or a LocalCluster
    of ``workers``: :mod:`emtp_bench.executors`); every submission is validated, and its
    bytes do not depend on where the jobs ran. On a public split, ``answers`` (the
    release's private key) is what Oracle-TD agents need."""
    check_executor(executor, scheduler)
    episodes, ids = _prepare(split_dir, runs, workers, limit, reader, episode_ids, answers)
    if executor == "local" and workers <= 1:
        _WORKER.update(episodes=episodes, reader=reader)
        return run_jobs(episodes, ids, runs, map, progress, report)
    initargs = (str(Path(split_dir).resolve()), reader)
    initargs += (None if answers is None else str(Path(answers).resolve()),)
    kind: Any = executor
    with open_executor(kind, workers, scheduler, _init_worker, initargs, "spawn") as pool:
        # workers ignore Ctrl-C; on any error they are stopped
        return run_jobs(episodes, ids, runs, pool.map, progress, report)


def _prepare(
    split_dir: Path | str,
    runs: Sequence[tuple[str, Path | str]],
    workers: int,
    limit: int | None,
    reader: str,
    episode_ids: Sequence[str] | None,
    answers: Path | str | None,
) -> tuple[SplitEpisodes, list[str]]:
    """The split's episodes and the ids to run, after checking the arguments."""
    for agent, _ in runs:
        make_policy(agent, reader=reader)  # fail early on a bad name
    if int(workers) < 1:
        raise EmtpError(f"workers must be a positive number of processes, got {workers!r}")
    if limit is not None and int(limit) < 1:
        raise EmtpError(f"limit must be a positive number of episodes, got {limit!r}")
    agents = [agent for agent, _ in runs]
    if len(set(agents)) != len(agents):
        raise EmtpError(f"an agent is listed twice: {', '.join(agents)}")
    episodes = SplitEpisodes(Path(split_dir), answers)
    if episodes.split.public and episodes.split.answers is None:
        for agent in agents:
            if parse_agent(agent).decomposition == "oracle" and parse_agent(agent).kind != "random":
                first = episodes.episode_ids[0] if episodes.episode_ids else "-"
                raise OracleNeedsAnswersError(agent, first)
    ids = list(episode_ids) if episode_ids is not None else episodes.episode_ids
    if limit is not None:
        ids = ids[:limit]
    return episodes, ids


def run_jobs(
    episodes: SplitEpisodes,
    ids: Sequence[str],
    runs: Sequence[tuple[str, Path | str]],
    mapper: Mapper,
    progress: bool = True,
    report: Callable[[RunSummary], None] | None = None,
) -> list[RunSummary]:
    """Map :func:`run_job` over the episode groups of ``ids`` with ``mapper`` (an ordered
    map: the built-in one, a pool's ``imap``), spool each agent's lines, then write and
    validate every submission."""
    agents = [agent for agent, _ in runs]
    outs = {agent: Path(out) for agent, out in runs}
    tasks = [(agents, chunk) for chunk in _chunks(episodes, ids)]
    seconds = dict.fromkeys(agents, 0.0)
    cpu = dict.fromkeys(agents, 0.0)
    order: dict[str, list[str]] = {agent: [] for agent in agents}
    label = agents[0] if len(agents) == 1 else f"{len(agents)} agents"
    with contextlib.ExitStack() as stack:
        spools = {}
        for agent in agents:
            outs[agent].parent.mkdir(parents=True, exist_ok=True)
            path = outs[agent].with_name(outs[agent].name + f".spool{os.getpid()}")
            spools[agent] = stack.enter_context(_Spool(path))
        with _progress_bar(progress, label, len(ids) * len(agents)) as advance:
            for result in mapper(run_job, tasks):
                for agent, pairs, took, took_cpu in result:
                    seconds[agent] += took
                    cpu[agent] += took_cpu
                    order[agent] += [episode_id for episode_id, _ in pairs]
                    spools[agent].write("".join(text for _, text in pairs))
                    advance(len(pairs))
        summaries = []
        for agent in agents:
            lines = dict(zip(order[agent], spools[agent].lines(), strict=True))
            write_submission(outs[agent], lines, episodes)
            summary = RunSummary(agent, len(ids), seconds[agent], outs[agent], cpu[agent])
            summaries.append(summary)
            if report is not None:
                report(summary)
    return summaries


class _Spool:
    """An append-only temporary file of submission lines, removed on leaving."""

    def __init__(self, path: Path):
        self.path = path
        self.handle = open(path, "w+", encoding="ascii", newline="\n")  # noqa: SIM115

    def __enter__(self) -> _Spool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.handle.close()
        self.path.unlink(missing_ok=True)

    def write(self, text: str) -> None:
        self.handle.write(text)

    def lines(self) -> list[str]:
        self.handle.flush()
        self.handle.seek(0)
        return self.handle.readlines()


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
