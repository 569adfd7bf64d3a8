"""The agents that play through the text interface (docs/text.md): the scripted text agent
(``text-scripted``, centralized; ``text-scripted-decentralized``) and the LLM agent
(``llm``), and one entry point that runs any of them on a split."""

from __future__ import annotations

from pathlib import Path

from emtp_bench import EmtpError
from reference_agents.text_runner import TextRunSummary, run_text_split

TEXT_AGENTS: dict[str, str] = {
    "text-scripted": "the scripted text agent, centralized: reads the text observations, "
    "writes commands, knowledge-base rankings (DTD's rule)",
    "text-scripted-decentralized": "the scripted text agent, one planner per agent",
    "llm": "a language model behind an OpenAI-compatible server (--base-url, --model), "
    "through the text interface",
}
MODES = ("centralized", "decentralized")


def is_text_agent(name: str) -> bool:
    return name.strip().lower() in TEXT_AGENTS


def run_text_agent(
    split_dir: Path | str,
    agent: str,
    out: Path | str,
    *,
    mode: str = "centralized",
    base_url: str | None = None,
    model: str | None = None,
    max_tokens: int = 256,
    concurrency: int = 1,
    replay: Path | str | None = None,
    transcripts: Path | str | None = None,
    timeout_s: float = 60.0,
    retries: int = 3,
    api_key: str | None = None,
    limit: int | None = None,
    reader: str = "auto",
) -> TextRunSummary:
    """Run a text agent on a split into the submission ``out``. The LLM agent's calls go
    to ``transcripts`` (default ``<out>.transcripts``); with ``replay`` it answers from
    recorded transcripts only."""
    name = agent.strip().lower()
    if name not in TEXT_AGENTS:
        raise EmtpError(f"unknown text agent '{agent}': expected one of {', '.join(TEXT_AGENTS)}")
    if mode not in MODES:
        raise EmtpError(f"--mode must be centralized or decentralized, got '{mode}'")
    if name.startswith("text-scripted"):
        from reference_agents.text_agent import ScriptedTextAgent

        scripted_mode = "decentralized" if name.endswith("decentralized") else "centralized"
        return run_text_split(
            split_dir,
            lambda: ScriptedTextAgent(scripted_mode, reader=reader),
            out,
            concurrency=concurrency,
            limit=limit,
        )
    from reference_agents.llm import ChatClient, LLMAgent, ReplayClient
    from reference_agents.llm.transcripts import load_cache

    if not model:
        raise EmtpError("--model is required for --agent llm (the name the server knows)")
    if max_tokens < 1:
        raise EmtpError(f"--max-tokens must be at least 1, got {max_tokens}")
    if replay is not None:
        client = ReplayClient(load_cache(Path(replay)), str(replay))
    elif not base_url:
        raise EmtpError("--base-url is required for --agent llm (e.g. http://127.0.0.1:8000/v1)")
    else:
        client = ChatClient(base_url, api_key=api_key, timeout_s=timeout_s, retries=retries)
    out = Path(out)
    where = Path(transcripts) if transcripts else out.with_name(out.name + ".transcripts")
    return run_text_split(
        split_dir,
        lambda: LLMAgent(client, model, mode, max_tokens=max_tokens),
        out,
        concurrency=concurrency,
        limit=limit,
        transcripts=where,
    )
