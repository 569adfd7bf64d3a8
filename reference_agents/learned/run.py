"""``emtp-agents run --agent learned[-...] --model MODEL_DIR --split DIR --out FILE``."""

from __future__ import annotations

import multiprocessing
import resource
import time
from pathlib import Path

from reference_agents.runner import RunSummary, _progress_bar, write_submission

_WORKER: dict = {}


def _load(split_dir: str, model_dir: str, variant: str):
    import torch

    from emtp_bench.policy import SplitEpisodes
    from reference_agents.learned.agent import LearnedAgent
    from reference_agents.learned.train import load_model

    torch.set_num_threads(1)
    model, _ = load_model(model_dir)
    episodes = SplitEpisodes(split_dir)
    return episodes, LearnedAgent(model, episodes.split, variant)


def _cpu_seconds() -> float:
    """CPU seconds (user + system) of this process and of its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _init(split_dir: str, model_dir: str, variant: str) -> None:
    _WORKER["agent"] = _load(split_dir, model_dir, variant)[1]


def _run_one(episode_id: str) -> tuple[str, str]:
    from emtp_bench.policy import submission_text

    return episode_id, submission_text(_WORKER["agent"].run(episode_id))


def run_learned(
    split_dir: Path | str,
    model_dir: Path | str,
    out: Path | str,
    limit: int | None = None,
    progress: bool = True,
    episode_ids: list[str] | None = None,
    variant: str = "learned",
    workers: int = 1,
) -> RunSummary:
    """A validated submission of a learned agent (:func:`~.agent.parse_variant`) on the
    split's episodes (``episode_ids``, else all; the first ``limit``), sorted by episode id;
    ``workers`` processes share the episodes (the output does not depend on them)."""
    from emtp_bench.policy import submission_text
    from reference_agents.learned.agent import parse_variant

    name = parse_variant(variant).name
    episodes, agent = _load(str(split_dir), str(model_dir), name)
    ids = sorted(episode_ids) if episode_ids is not None else episodes.episode_ids
    ids = ids[:limit] if limit is not None else ids
    lines = {}
    start, start_cpu = time.perf_counter(), _cpu_seconds()
    with _progress_bar(progress, name, len(ids)) as advance:
        if workers > 1 and len(ids) > 1:
            context = multiprocessing.get_context("fork")
            args = (str(split_dir), str(model_dir), name)
            with context.Pool(workers, initializer=_init, initargs=args) as pool:
                for episode_id, text in pool.imap_unordered(_run_one, ids, chunksize=4):
                    lines[episode_id] = text
                    advance(1)
        else:
            for episode_id in ids:
                lines[episode_id] = submission_text(agent.run(episode_id))
                advance(1)
    seconds, cpu = time.perf_counter() - start, _cpu_seconds() - start_cpu
    out = Path(out)
    write_submission(out, lines, episodes)
    return RunSummary(name, len(ids), seconds, out, cpu)
