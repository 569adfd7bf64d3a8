"""The prompt: the rules, the command grammar, the answer format, then the last few
observations with the answers given to them, ending with the current observation."""

from __future__ import annotations

RULES = """You plan for household robots in a simulated home. Each turn you read an \
observation and answer with commands. The episode is won as soon as the instruction is \
fulfilled; it is lost at the step limit. The receptacle the instruction needs is often not \
named: choose the one people would use (heat in a microwave, cool in a fridge, clean in a \
sink basin, put things away where they belong). A robot holds one object at a time; \
heating, cooling and cleaning leave the object in its hand.

Commands (only those listed under 'Commands:' are possible right now):
  go to <object> | explore | explore <room> | pick up <object>
  put <object> in <receptacle> | heat|cool|clean <object> with <receptacle>
  throw away <object> | wait | stop | continue (go on with the command in progress)"""

DECENTRALIZED = """You control one robot; teammates control the others. Messages from \
them appear under 'Messages:'; 'say <message>' sends one (it costs a step). Answer with \
exactly one command on one line and nothing else."""

CENTRALIZED = """You control every robot. Answer with one line per robot that is not \
stopped, exactly 'agent_<i>: <command>', and nothing else."""

HISTORY = 2  # earlier (observation, answer) pairs kept in the prompt


def system_prompt(mode: str) -> str:
    return RULES + "\n\n" + (CENTRALIZED if mode == "centralized" else DECENTRALIZED)


def messages(mode: str, history: list[tuple[str, str]], observation: str) -> list[dict[str, str]]:
    """The chat messages of one request."""
    out = [{"role": "system", "content": system_prompt(mode)}]
    for seen, answer in history[-HISTORY:]:
        out.append({"role": "user", "content": seen})
        out.append({"role": "assistant", "content": answer})
    out.append({"role": "user", "content": observation})
    return out


def command_of(reply: str) -> str:
    """A decentralized answer's command: its first non-empty line without quotes, list
    marks or a 'Command:' prefix."""
    for line in reply.splitlines():
        text = line.strip().strip("`'\"").strip()
        if text.lower().startswith("command:"):
            text = text[len("command:") :].strip()
        text = text.lstrip("-* ").strip()
        if text:
            return text
    return reply.strip()
