"""The command grammar of the text view: parsing, and what "admissible" means.

Commands (case-insensitive, spaces collapsed, a final period ignored)::

    go to <object>                 walk to an interaction pose of the object
    explore [<room>]               walk to where most unseen floor shows, until a new
                                   object type is seen or nothing is left to explore
    pick up <object>               walk to the object and pick it up
    put <held> in|on <receptacle>  walk to the receptacle and put the held object there
    heat|cool|clean <held> with <receptacle>
    throw away <held>              put it in the nearest known garbage can that takes it
    wait                           one step
    stop                           stop for the rest of the episode
    say <message>                  one step; teammates read the message next (decentralized)
    continue                       go on with the command in progress

A parsed command is a :class:`Command`; its ``key`` (verb and names) is what the admissible
set holds, so ``put apple 1 in fridge 1`` and ``put apple 1 on fridge 1`` are one command.
"""

from __future__ import annotations

import difflib
import re
from typing import NamedTuple

VERBS = ("go", "explore", "pick", "put", "heat", "cool", "clean", "throw", "wait", "stop")
PROCESS_VERBS = ("heat", "cool", "clean")
MESSAGE_LIMIT = 256

_SPACES = re.compile(r"\s+")
_PATTERNS: tuple[tuple[str, re.Pattern[str]], ...] = (
    ("go", re.compile(r"^go to (?P<obj>.+)$")),
    ("explore", re.compile(r"^explore(?: (?P<room>.+))?$")),
    ("pick", re.compile(r"^pick up (?P<obj>.+)$")),
    ("put", re.compile(r"^put (?P<obj>.+?) (?:in|on|into|onto) (?P<rec>.+)$")),
    ("process", re.compile(r"^(?P<verb>heat|cool|clean) (?P<obj>.+?) with (?P<rec>.+)$")),
    ("throw", re.compile(r"^throw away (?P<obj>.+)$")),
    ("wait", re.compile(r"^wait$")),
    ("stop", re.compile(r"^stop$")),
    ("continue", re.compile(r"^continue$")),
)
GRAMMAR_HINT = (
    "commands look like 'go to <object>', 'explore [<room>]', 'pick up <object>', "
    "'put <object> in <receptacle>', 'heat <object> with <receptacle>', "
    "'throw away <object>', 'wait', 'stop', 'say <message>'"
)


class Command(NamedTuple):
    """A parsed command: ``verb`` one of go, explore, pick, put, heat, cool, clean, throw,
    wait, stop, say, continue; ``obj``/``rec``/``room`` the names it mentions ('' if none)."""

    verb: str
    obj: str = ""
    rec: str = ""
    room: str = ""
    message: str = ""

    @property
    def key(self) -> tuple[str, str, str, str]:
        return (self.verb, self.obj, self.rec, self.room)


class ParseError(ValueError):
    """Text that is not a command (its message says why, in words)."""


def normalise(text: str) -> str:
    """Lower case, single spaces, no surrounding spaces or final period."""
    text = _SPACES.sub(" ", text.strip().lower())
    return text[:-1].rstrip() if text.endswith(".") else text


def parse(text: object) -> Command:
    """The command written in ``text``; :class:`ParseError` if it is none."""
    if not isinstance(text, str):
        raise ParseError(f"a command is text, got {type(text).__name__}")
    raw = text.strip()
    if raw[:4].lower() == "say " or raw.lower() == "say":
        message = "".join(ch for ch in raw[4:] if ch.isprintable()).strip()
        if not message:
            raise ParseError("say needs a message, e.g. 'say I take the apple'")
        return Command("say", message=message[:MESSAGE_LIMIT])
    line = normalise(raw)
    if not line:
        raise ParseError(f"empty command; {GRAMMAR_HINT}")
    for kind, pattern in _PATTERNS:
        m = pattern.match(line)
        if m is None:
            continue
        groups = m.groupdict()
        verb = groups.get("verb") or kind
        return Command(
            verb, groups.get("obj") or "", groups.get("rec") or "", groups.get("room") or ""
        )
    first = line.split(" ", 1)[0]
    close = difflib.get_close_matches(first, (*VERBS, "say", "continue"), n=1, cutoff=0.6)
    hint = f" (did you mean '{close[0]}'?)" if close and close[0] != first else ""
    shown = line if len(line) <= 60 else line[:57] + "..."
    raise ParseError(f"'{shown}' is not a command{hint}; {GRAMMAR_HINT}")


def command_text(verb: str, obj: str = "", rec: str = "", room: str = "", prep: str = "in") -> str:
    """The canonical text of a command (as listed in observations)."""
    if verb == "go":
        return f"go to {obj}"
    if verb == "explore":
        return f"explore {room}" if room else "explore"
    if verb == "pick":
        return f"pick up {obj}"
    if verb == "put":
        return f"put {obj} {prep} {rec}"
    if verb in PROCESS_VERBS:
        return f"{verb} {obj} with {rec}"
    if verb == "throw":
        return f"throw away {obj}"
    return verb
