"""Transcripts and the response cache.

A request is the JSON body sent to ``/chat/completions`` (``model``, ``messages``,
``max_tokens``, ``temperature``); its hash is the SHA-256 of its canonical JSON (sorted keys,
no spaces, ASCII). Each episode's calls go to ``<dir>/<episode id with / as __>.jsonl``, one
line per call::

    {"episode_id": ..., "call": 0, "agent": "planner", "step": 12,
     "request_hash": "<sha256>", "request": {...},
     "response": {"content": "...", "finish_reason": "stop",
                  "usage": {"prompt_tokens": 812, "completion_tokens": 9, "total_tokens": 821}},
     "latency_s": 0.412, "attempts": 1, "replayed": false}

:func:`load_cache` reads every transcript of a directory into ``{request_hash: response}``.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from emtp_bench.errors import EmtpError


def canonical(body: dict[str, Any]) -> str:
    return json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def request_hash(body: dict[str, Any]) -> str:
    """SHA-256 (hex) of a request's canonical JSON."""
    return hashlib.sha256(canonical(body).encode("ascii")).hexdigest()


def transcript_path(directory: Path, episode_id: str) -> Path:
    return Path(directory) / (episode_id.replace("/", "__") + ".jsonl")


def write_transcript(directory: Path, episode_id: str, records: list[dict[str, Any]]) -> Path:
    """Write one episode's calls atomically (temp file, then rename)."""
    path = transcript_path(directory, episode_id)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with open(tmp, "w", encoding="ascii", newline="\n") as handle:
        for record in records:
            handle.write(json.dumps(record, sort_keys=True, ensure_ascii=True) + "\n")
    tmp.replace(path)
    return path


def load_cache(directory: Path) -> dict[str, dict[str, Any]]:
    """``{request_hash: response}`` from every ``*.jsonl`` transcript in ``directory``."""
    directory = Path(directory)
    if not directory.is_dir():
        raise EmtpError(f"--replay {directory}: not a directory of transcripts")
    cache: dict[str, dict[str, Any]] = {}
    files = sorted(directory.glob("*.jsonl"))
    if not files:
        raise EmtpError(f"--replay {directory}: no *.jsonl transcripts in it")
    for path in files:
        for number, line in enumerate(path.read_text(encoding="ascii").splitlines(), 1):
            try:
                record = json.loads(line)
                key = record["request_hash"]
                response = record["response"]
                if not isinstance(response.get("content"), str):
                    raise TypeError("response.content is not a string")
            except (ValueError, KeyError, TypeError, AttributeError) as exc:
                raise EmtpError(
                    f"{path}: line {number}: expected a transcript record with request_hash "
                    f"and response.content ({exc})"
                ) from None
            cache[key] = response
    return cache
