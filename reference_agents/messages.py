"""The agents' message format: one small JSON object per agent and step (<= 256 characters).

Keys (every value an integer or a short string):

* ``p`` the sender's pose (state id) when it observed, ``n`` the cell it moves to next,
  ``w`` the cell its path enters next (even while it waits for that cell to clear);
* ``h`` the held object index (-1 none), ``j`` its claimed job (``c0``, ``r`` ...),
  ``x`` its exploration target (state id, -1 none), ``z`` 1 once it stops;
* ``s`` newly seen task-relevant instances, ``g`` instances found missing,
  ``e`` its successful interactions since the last message as ``[code, object, target]``.

With ``keep_puts`` (Type IV, where an episode goes on after an object is put away) a
receiver that knows where an object was put ignores a report of it missing: every move is
reported as an event, so the sender, a step behind, looked at an older place. Types I-III
keep the plain rule (a report of a missing object always applies).

A receiver turns ``p`` into explored cells with the shared map prior, so maps are shared
without sending cells. Lists that do not fit wait for the next message.
"""

from __future__ import annotations

import json
from collections import deque
from json.encoder import c_make_encoder, encode_basestring_ascii  # type: ignore[attr-defined]
from typing import Any

from emtp_bench.sim.env import MESSAGE_LENGTH
from reference_agents.knowledge import Knowledge

MESSAGE_LIMIT = MESSAGE_LENGTH  # what the environment delivers


_COMPACT = json.JSONEncoder(separators=(",", ":"))  # what json.dumps(separators=...) builds
# the C encoder such an encoder makes on every call, made once (None without the C module);
# no circular check, as messages are built of fresh ints, strings and lists
_ITERENCODE = (
    None
    if c_make_encoder is None
    else c_make_encoder(
        None, _COMPACT.default, encode_basestring_ascii, None, ":", ",", False, False, True
    )
)


def _dump(body: Any) -> str:
    """``json.dumps(body, separators=(",", ":"))`` of a message's body or list."""
    if _ITERENCODE is None:
        return _COMPACT.encode(body)
    return "".join(_ITERENCODE(body, 0))


def _dump_reference(body: Any) -> str:
    """:func:`_dump` as ``json.dumps`` writes it (its plain definition)."""
    return json.dumps(body, separators=(",", ":"))


class Outbox:
    """Queued sightings and events of one agent, packed into messages that fit."""

    def __init__(self) -> None:
        self.events: deque[list[int]] = deque()
        self.seen: deque[int] = deque()
        self.gone: deque[int] = deque()

    def pack(self, base: dict[str, Any]) -> tuple[str, dict[str, Any]]:
        """The message text and the body it carries (what receivers will apply): each
        queue in turn gives the items that keep the text within MESSAGE_LIMIT characters
        (the lengths are added up as the compact JSON writes them, ``,"k":[a,b]``)."""
        body = dict(base)
        text = _dump(body)
        size = len(text)
        for key, queue in (("e", self.events), ("g", self.gone), ("s", self.seen)):
            items: list = []
            grown = size + (5 if body else 4) + 1  # ',"k":' (no comma if empty) and '['
            while queue:
                # ']' closes the list; a comma goes before every item but the first
                if grown + (1 if items else 0) + _length(queue[0]) + 1 > MESSAGE_LIMIT:
                    break
                grown += (1 if items else 0) + _length(queue[0])
                items.append(queue.popleft())
            if items:
                # the compact JSON of the body with the list appended as its last key
                entry = f'"{key}":{_dump(items)}'
                text = text[:-1] + ("," if body else "") + entry + "}"
                body[key] = items
                size = grown + 1
        return text, body

    def pack_reference(self, base: dict[str, Any]) -> tuple[str, dict[str, Any]]:
        """:meth:`pack` by dumping every trial body (its plain definition)."""
        body = dict(base)
        for key, queue in (("e", self.events), ("g", self.gone), ("s", self.seen)):
            items: list = []
            while queue:
                trial = dict(body)
                trial[key] = [*items, queue[0]]
                if len(_dump(trial)) > MESSAGE_LIMIT:
                    break
                items.append(queue.popleft())
            if items:
                body[key] = items
        return _dump(body), body


def _length(item: Any) -> int:
    """Characters of ``item`` in compact JSON (an int or a list of ints without dumping)."""
    if type(item) is int:
        return len(str(item))
    if type(item) is list and all(type(v) is int for v in item):
        return 1 + sum(len(str(v)) + 1 for v in item) if item else 2
    return len(_dump(item))


_DECODED: dict[str, dict[str, Any] | None] = {}
DECODED_KEPT = 4096  # message texts remembered (teammates decode the same texts)


def decode(text: str) -> dict[str, Any] | None:
    """The JSON object of a message or inbox text (None if it is none); remembered by
    text, so callers must not modify it."""
    if text in _DECODED:
        return _DECODED[text]
    try:
        body = json.loads(text)
    except ValueError:
        body = None
    body = body if isinstance(body, dict) else None
    if len(_DECODED) >= DECODED_KEPT:
        _DECODED.clear()
    _DECODED[text] = body
    return body


_SENDERS: dict[str, tuple[tuple[int, dict[str, Any]], ...]] = {}


def senders(text: str) -> tuple[tuple[int, dict[str, Any]], ...]:
    """(sender index, decoded body) of each readable message of an inbox text (a JSON
    object by agent name ``agent_<i>``), in the inbox's order; remembered by text like
    :func:`decode`, so callers must not modify the bodies."""
    found = _SENDERS.get(text)
    if found is None:
        found = tuple(_senders(decode(text) or {}))
        if len(_SENDERS) >= DECODED_KEPT:
            _SENDERS.clear()
        _SENDERS[text] = found
    return found


def _senders(inbox: dict[str, Any]) -> list[tuple[int, dict[str, Any]]]:
    out = []
    for name, message in inbox.items():
        try:
            sender = int(str(name).rsplit("_", 1)[1])
        except (IndexError, ValueError):
            continue
        body = decode(message) if isinstance(message, str) else None
        if body is not None:
            out.append((sender, body))
    return out


def apply(
    knowledge: Knowledge, sender: int, body: dict[str, Any], step: int, keep_puts: bool = False
) -> None:
    """Fold one message of agent ``sender`` into ``knowledge`` (``keep_puts``: see the
    module docstring)."""
    n = len(knowledge.agent_state)
    try:
        if "p" in body:
            state = int(body["p"])
            if 0 <= state < knowledge.prior.grid.n_states:
                knowledge.agent_state[sender] = state
                knowledge.look(state)
        if "n" in body:
            knowledge.agent_next[sender] = int(body["n"])
        if "w" in body:
            knowledge.agent_want[sender] = int(body["w"])
        if "h" in body:
            knowledge.agent_held[sender] = int(body["h"])
        if "j" in body:
            knowledge.agent_job[sender] = body["j"] or None
        if "x" in body:
            knowledge.agent_target[sender] = int(body["x"])
        if body.get("z"):
            knowledge.agent_stopped[sender] = True
        n_objects = len(knowledge.table.types)
        for k in body.get("s", ()):
            if 0 <= int(k) < n_objects:
                knowledge.see(int(k), step)
        for k in body.get("g", ()):
            if 0 <= int(k) < n_objects and not (keep_puts and int(k) in knowledge.placed):
                knowledge.mark_gone(int(k))
        for code, obj, target in body.get("e", ()):
            if 0 <= int(obj) < n_objects and 0 <= sender < n:
                knowledge.event(sender, int(code), int(obj), int(target))
    except (TypeError, ValueError):
        return
