"""``emtp-agents run --agent learned --model MODEL_DIR --split DIR --out FILE``."""

from __future__ import annotations

import time
from pathlib import Path

from reference_agents.runner import RunSummary, _progress_bar, write_submission


def run_learned(
    split_dir: Path | str,
    model_dir: Path | str,
    out: Path | str,
    limit: int | None = None,
    progress: bool = True,
    episode_ids: list[str] | None = None,
) -> RunSummary:
    """A validated submission of the learned agent on the split's episodes (``episode_ids``,
    else all; the first ``limit``), sorted by episode id."""
    import torch

    from emtp_bench.policy import SplitEpisodes, submission_text
    from reference_agents.learned.agent import LearnedAgent
    from reference_agents.learned.train import load_model

    torch.set_num_threads(1)
    model, _ = load_model(model_dir)
    episodes = SplitEpisodes(split_dir)
    agent = LearnedAgent(model, episodes.split)
    ids = sorted(episode_ids) if episode_ids is not None else episodes.episode_ids
    ids = ids[:limit] if limit is not None else ids
    lines = {}
    start = time.perf_counter()
    with _progress_bar(progress, "learned", len(ids)) as advance:
        for episode_id in ids:
            lines[episode_id] = submission_text(agent.run(episode_id))
            advance(1)
    seconds = time.perf_counter() - start
    out = Path(out)
    write_submission(out, lines, episodes)
    return RunSummary("learned", len(ids), seconds, out)
