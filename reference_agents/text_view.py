"""Reading the text environment's observations back into facts (what a scripted planner
needs): the instruction, rooms, known objects with places and states, and per agent what
it holds, whether a command is in progress and which commands are admissible."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

_AGENT_HEAD = re.compile(r"^(agent_\d+): in the (.+?), holding (.+)\.$")
_SELF_HEAD = re.compile(
    r"^Step (\d+) of (\d+)\. You are (agent_\d+), in the (.+?), holding (.+)\.$"
)
_LAST = re.compile(r"^Last command: (.*?) -> (.*)\.$")


@dataclass
class ObjectFacts:
    name: str
    word: str  # the type word: "countertop" of "countertop 2"
    holder: str | None = None  # "you", "agent_1"
    on: str | None = None  # receptacle name
    states: dict[str, str] = field(default_factory=dict)  # hot/cold/clean -> type word
    moved: bool = False  # an agent has put it where it is


@dataclass
class AgentFacts:
    name: str
    holding: str | None
    busy: bool
    command: str
    result: str
    commands: list[str]
    sees: frozenset[str] = frozenset()  # names in its 'You see:' line


@dataclass
class View:
    instruction: str
    rooms: list[tuple[str, int]]  # (room name, percent explored)
    known: dict[str, ObjectFacts]
    agents: dict[str, AgentFacts]
    messages: list[str]

    @property
    def explored(self) -> bool:
        return all(p >= 100 for _, p in self.rooms)

    def of_word(self, word: str) -> list[ObjectFacts]:
        return [o for o in self.known.values() if o.word == word]


def parse_object(item: str) -> ObjectFacts:
    name, _, rest = item.partition(" (")
    name = name.strip()
    facts = ObjectFacts(name, name.rsplit(" ", 1)[0])
    for part in rest.rstrip(")").split(", ") if rest else ():
        if part.startswith("held by "):
            facts.holder = part[8:]
        elif part.startswith("in ") or part.startswith("on "):
            facts.on = part[3:]
        elif part == "moved":
            facts.moved = True
        elif ": " in part:
            state, _, source = part.partition(": ")
            facts.states[state] = source
    return facts


def _rooms(line: str) -> list[tuple[str, int]]:
    body = line[len("Rooms: ") :].rstrip(".")
    out = []
    for m in re.finditer(r"([a-z0-9 ]+?) \((?:you are here, )?(\d+)% explored\)", body):
        out.append((m.group(1).strip(), int(m.group(2))))
    return out


def _commands(line: str) -> list[str]:
    body = line.strip()[len("Commands: ") :].rstrip(".")
    return [c for c in body.split("; ") if c and c != "say <message>"]


def read(text: str) -> View:
    """The facts of an observation (either mode)."""
    lines = text.split("\n")
    instruction = lines[0][len("Instruction: ") :]
    rooms: list[tuple[str, int]] = []
    known: dict[str, ObjectFacts] = {}
    agents: dict[str, AgentFacts] = {}
    messages: list[str] = []
    current: dict | None = None

    def close() -> None:
        if current is not None:
            agents[current["name"]] = AgentFacts(**current)

    for line in lines[1:]:
        s = line.strip()
        m = _SELF_HEAD.match(s)
        if m:
            close()
            current = dict(
                name=m.group(3),
                holding=_held(m.group(5)),
                busy=False,
                command="",
                result="",
                commands=[],
            )
            continue
        m = _AGENT_HEAD.match(s)
        if m and not line.startswith(" "):
            close()
            current = dict(
                name=m.group(1),
                holding=_held(m.group(3)),
                busy=False,
                command="",
                result="",
                commands=[],
            )
            continue
        if s.startswith("Rooms: "):
            rooms = _rooms(s)
        elif s.startswith("Known objects: "):
            body = s[len("Known objects: ") :].rstrip(".")
            if body != "none":
                for item in body.split("; "):
                    o = parse_object(item)
                    known[o.name] = o
        elif s.startswith("Last command: ") and current is not None:
            m = _LAST.match(s)
            if m:
                current["command"] = m.group(1)
                current["result"] = m.group(2)
                current["busy"] = m.group(2).startswith("in progress")
        elif s.startswith("You see: ") and current is not None:
            body = s[len("You see: ") :].rstrip(".")
            current["sees"] = frozenset() if body == "nothing" else frozenset(body.split(", "))
        elif s.startswith("Commands: ") and current is not None:
            current["commands"] = _commands(s)
        elif s.startswith("Messages: ") and s != "Messages: none.":
            messages = s[len("Messages: ") :].rstrip(".").split(" | ")
    close()
    return View(instruction, rooms, known, agents, messages)


def _held(text: str) -> str | None:
    return None if text == "nothing" else text.partition(" (")[0]
