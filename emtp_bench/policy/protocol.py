"""The policy protocol: one object drives every agent of an episode, seeing only the
observations of the agents still acting."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from emtp_bench.policy.context import EpisodeContext


class Policy(Protocol):
    """``reset`` is called once per episode after ``env.reset()``; ``act`` once per step
    with the observations of the acting agents and returns their action indices and, with
    ``communication``, a JSON message (at most 256 printable characters) per agent. A
    policy may also define ``diagnostics() -> dict`` (``predicted_receptacles``,
    ``allocation``: per step lists), merged into its submission lines."""

    name: str
    communication: bool

    def reset(self, context: EpisodeContext, env: Any) -> None: ...

    def act(
        self, observations: Mapping[str, Mapping[str, Any]]
    ) -> tuple[dict[str, int], dict[str, str]]: ...


PolicyFactory = Callable[[], Policy]
