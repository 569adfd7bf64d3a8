"""Run a text policy (the scripted text agent or the LLM agent) on a split's episodes and
write a submission: one line per episode sorted by id, the same bytes for any concurrency.

``concurrency`` episodes run at once in threads; the environment work is serialised by one
lock and only the policies' ``act`` (a model call) overlaps. With ``transcripts``, each
episode's model calls are written to ``<transcripts>/<episode>.jsonl``."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from emtp_bench import EmtpError
from emtp_bench.policy import SplitEpisodes, submission_text
from emtp_bench.text.rollout import run_text_episode
from reference_agents.runner import write_submission

TOTAL_KEYS = (
    "calls",
    "replayed",
    "prompt_tokens",
    "completion_tokens",
    "total_tokens",
    "latency_s",
)


@dataclass
class TextRunSummary:
    agent: str
    episodes: int
    seconds: float
    out: Path
    totals: dict[str, float] = field(default_factory=dict)
    cpu_seconds: float = 0.0  # CPU seconds of this process (all its threads) for the run

    @property
    def episodes_per_second(self) -> float:
        return self.episodes / self.seconds if self.seconds > 0 else float("inf")

    def lines(self) -> list[str]:
        """The summary as printed by the CLI."""
        out = [
            f"{self.agent}: {self.episodes} episodes in {self.seconds:.1f} s -> {self.out}",
        ]
        t = self.totals
        if t.get("calls"):
            live = t["calls"] - t["replayed"]
            mean = t["latency_s"] / live if live else 0.0
            out.append(
                f"model calls {int(t['calls'])} ({int(t['replayed'])} replayed), tokens "
                f"{int(t['prompt_tokens'])} prompt + {int(t['completion_tokens'])} completion "
                f"= {int(t['total_tokens'])}, latency {t['latency_s']:.2f} s "
                f"({mean:.3f} s per live call)"
            )
        return out


def run_text_split(
    split_dir: Path | str,
    make_policy: Callable[[], Any],
    out: Path | str,
    concurrency: int = 1,
    limit: int | None = None,
    episode_ids: Sequence[str] | None = None,
    transcripts: Path | str | None = None,
) -> TextRunSummary:
    """Run a fresh ``make_policy()`` per episode into the submission ``out``."""
    if concurrency < 1:
        raise EmtpError(f"--concurrency must be at least 1, got {concurrency}")
    episodes = SplitEpisodes(split_dir)
    ids = list(episode_ids) if episode_ids is not None else episodes.episode_ids
    if limit is not None:
        ids = ids[: max(0, limit)]
    lock = threading.Lock()
    totals = dict.fromkeys(TOTAL_KEYS, 0.0)
    name = getattr(make_policy(), "name", "text")

    def one(episode_id: str) -> tuple[str, str]:
        with lock:
            context = episodes.context(episode_id)
        policy = make_policy()
        line = run_text_episode(context, policy, lock=lock)
        calls = getattr(policy, "calls", None)
        with lock:
            if transcripts is not None and calls is not None:
                from reference_agents.llm.transcripts import write_transcript

                write_transcript(Path(transcripts), episode_id, calls)
            if hasattr(policy, "totals"):
                for key, value in policy.totals().items():
                    totals[key] += value
        return episode_id, submission_text(line)

    start, start_cpu = time.perf_counter(), time.process_time()
    if concurrency == 1:
        lines = dict(map(one, ids))
    else:
        with ThreadPoolExecutor(max_workers=concurrency) as pool:
            lines = dict(pool.map(one, ids))
    seconds, cpu = time.perf_counter() - start, time.process_time() - start_cpu
    out = Path(out)
    write_submission(out, lines, episodes)
    return TextRunSummary(name, len(ids), seconds, out, totals, cpu)
