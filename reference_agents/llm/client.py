"""Chat-completions clients: :class:`ChatClient` talks to an OpenAI-compatible server through
the ``openai`` package (timeouts, retries with exponential backoff, a clear error when the
server cannot be reached); :class:`ReplayClient` answers from recorded transcripts only.
Both return :class:`ChatResponse` and look up their cache first."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from emtp_bench.errors import EmtpError
from reference_agents.llm.transcripts import request_hash

RETRY_BASE_S = 0.5  # first backoff; doubles per attempt


class LLMError(EmtpError):
    """The model server could not answer (unreachable, refused, or a replay miss)."""


@dataclass(frozen=True)
class ChatResponse:
    content: str
    finish_reason: str
    usage: dict[str, int]
    latency_s: float  # wall time of the successful call (0 when cached)
    attempts: int
    replayed: bool

    def record(self) -> dict[str, Any]:
        return {"content": self.content, "finish_reason": self.finish_reason, "usage": self.usage}


def _usage(raw: Any) -> dict[str, int]:
    if raw is None:
        return {"prompt_tokens": 0, "completion_tokens": 0, "total_tokens": 0}
    get = raw.get if isinstance(raw, dict) else lambda k, d=0: getattr(raw, k, d)
    p = int(get("prompt_tokens", 0) or 0)
    c = int(get("completion_tokens", 0) or 0)
    return {
        "prompt_tokens": p,
        "completion_tokens": c,
        "total_tokens": int(get("total_tokens", p + c) or p + c),
    }


def _cached(cache: dict[str, dict[str, Any]] | None, key: str) -> ChatResponse | None:
    if cache is None or key not in cache:
        return None
    r = cache[key]
    return ChatResponse(
        str(r["content"]), str(r.get("finish_reason", "stop")), _usage(r.get("usage")), 0.0, 0, True
    )


class ChatClient:
    """An OpenAI-compatible chat-completions client (``base_url`` like
    ``http://127.0.0.1:8000/v1``)."""

    def __init__(
        self,
        base_url: str,
        api_key: str | None = None,
        timeout_s: float = 60.0,
        retries: int = 3,
        cache: dict[str, dict[str, Any]] | None = None,
    ):
        try:
            import openai
        except ImportError:
            raise LLMError(
                'the LLM agent needs the openai client: pip install -e ".[llm]"'
            ) from None
        self._openai = openai
        self.base_url = base_url
        self.retries = max(0, int(retries))
        self.cache = cache
        self.client = openai.OpenAI(
            base_url=base_url, api_key=api_key or "EMPTY", timeout=timeout_s, max_retries=0
        )

    def complete(self, body: dict[str, Any]) -> ChatResponse:
        """The response to a request body (from the cache if it holds the request)."""
        hit = _cached(self.cache, request_hash(body))
        if hit is not None:
            return hit
        openai = self._openai
        last: Exception | None = None
        for attempt in range(1, self.retries + 2):
            start = time.perf_counter()
            try:
                raw = self.client.chat.completions.create(**body)
            except openai.APIConnectionError as exc:  # includes timeouts
                last = exc
            except openai.APIStatusError as exc:
                if exc.status_code < 500 and exc.status_code != 429:
                    raise LLMError(
                        f"the model server at {self.base_url} refused the request "
                        f"(HTTP {exc.status_code}): {exc.message}"
                    ) from None
                last = exc
            else:
                latency = time.perf_counter() - start
                choice = raw.choices[0] if raw.choices else None
                content = (choice.message.content if choice and choice.message else None) or ""
                reason = (choice.finish_reason if choice else None) or "stop"
                return ChatResponse(
                    content, str(reason), _usage(raw.usage), latency, attempt, False
                )
            if attempt <= self.retries:
                time.sleep(RETRY_BASE_S * 2 ** (attempt - 1))
        raise LLMError(
            f"cannot reach the model server at {self.base_url} after {self.retries + 1} "
            f"attempts ({type(last).__name__}: {last}); is it running? "
            "(see docs/text.md, 'A local model server')"
        )


class ReplayClient:
    """Answers only from recorded transcripts; a request they do not hold is an error."""

    def __init__(self, cache: dict[str, dict[str, Any]], source: str):
        self.cache = cache
        self.source = source

    def complete(self, body: dict[str, Any]) -> ChatResponse:
        key = request_hash(body)
        hit = _cached(self.cache, key)
        if hit is None:
            raise LLMError(
                f"--replay {self.source}: no recorded response for request {key[:12]} "
                "(the prompt differs from the recorded run: same split, model, mode and "
                "max tokens?)"
            )
        return hit
