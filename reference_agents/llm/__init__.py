"""The LLM agent: a language model behind any OpenAI-compatible chat-completions server
plays through the text interface (``emtp_bench.text``). Requests and responses are recorded
per episode (JSONL transcripts) and cached by the request's hash, so a run replays offline
byte for byte. Needs the optional ``openai`` client (``pip install -e ".[llm]"``)."""

from reference_agents.llm.agent import LLMAgent
from reference_agents.llm.client import ChatClient, ChatResponse, LLMError, ReplayClient
from reference_agents.llm.transcripts import request_hash

__all__ = ["ChatClient", "ChatResponse", "LLMAgent", "LLMError", "ReplayClient", "request_hash"]
