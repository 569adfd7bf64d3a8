"""Text observations (deterministic wording; docs/text.md shows examples).

An agent's observation, line by line::

    Instruction: Heat the potato and put it on the dining table.
    Step 12 of 100. You are agent_0, in the kitchen, holding nothing.
    Rooms: kitchen (you are here, 80% explored).
    You see: countertop 1, potato 1, microwave 1.
    Known objects: countertop 1; potato 1 (on countertop 1); microwave 1; ...
    Last command: go to potato 1 -> done: you are at potato 1
    Messages: agent_1: I take the potato
    Commands: go to countertop 1; pick up potato 1; ...; wait; stop; say <message>

An object is described by its name, then in brackets, comma-separated: where it is (``on``
or ``in`` its receptacle, by the receptacle's preposition; ``held by agent_1``), ``moved``
once an agent has put it somewhere, and its states (``hot``, ``cold``, ``clean``, each with
the type of what made it so): ``potato 1 (held by you, hot: microwave)``. Known objects,
in the order first seen, are separated by semicolons. The centralized planner's observation
has the instruction, the step, the rooms and the team's known objects once, then one block
per agent.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from emtp_bench.sim.observe import visible_mask
from emtp_bench.text.names import type_word

if TYPE_CHECKING:
    from emtp_bench.text.env import TextEnv

_STATE_WORDS = ("hot", "cold", "clean")


def describe(env: TextEnv, k: int, viewer: int) -> str:
    """An object's name with where it is and its states."""
    st = env.state
    parts = []
    holder = st.held_by[k]
    if holder >= 0:
        parts.append("held by you" if holder == viewer else f"held by agent_{holder}")
    else:
        p = st.parent[k]
        if p >= 0:
            parts.append(f"{env.preps[p]} {env.names[p]}")
        if st.put_step[k] >= 0:
            parts.append("moved")
    steps = st.flag_step[k]
    if steps[0] >= 0 or steps[1] >= 0 or steps[2] >= 0:
        sources = st.flag_source[k]
        for slot in range(3):
            if steps[slot] >= 0:
                parts.append(f"{_STATE_WORDS[slot]}: {type_word(sources[slot] or '')}")
    name = env.names[k]
    return f"{name} ({', '.join(parts)})" if parts else name


def _rooms(env: TextEnv, agent: int | None) -> str:
    memory = env.memory_of(0 if agent is None else agent)
    here = -1 if agent is None else env.room_of_cell[env.state.agents[agent].pose >> 2]
    shares = tuple(
        100 * seen // total if total else 100
        for seen, total in zip(memory.room_seen, env.room_cells, strict=True)
    )
    return env.cached(("rooms", shares, here), _rooms_text, env, shares, here)


def _rooms_text(env: TextEnv, shares: tuple[int, ...], here: int) -> str:
    out = []
    for r, name in enumerate(env.rooms):
        out.append(f"{name} ({'you are here, ' if r == here else ''}{shares[r]}% explored)")
    return "Rooms: " + ", ".join(out) + "."


def _where(env: TextEnv, agent: int) -> str:
    a = env.state.agents[agent]
    room = env.rooms[env.room_of_cell[a.pose >> 2]]
    held = "nothing" if a.held < 0 else describe(env, a.held, agent)
    return f"in the {room}, holding {held}"


def _known(env: TextEnv, agent: int) -> str:
    block = env.listing(agent).known_block
    return f"Known objects: {block or 'none'}."


def _sees(env: TextEnv, agent: int) -> str:
    pose = env.state.agents[agent].pose
    if not env.displaced():  # the world as it started: shared by its episodes
        sights = env.text.start_sights
        text = sights.get(pose)
        if text is None:
            text = sights[pose] = _sees_text(env, agent)
        return text
    return env.cached(("sees", pose, env.facts_version), _sees_text, env, agent)


def _sees_text(env: TextEnv, agent: int) -> str:
    names = env.text.name_array[visible_mask(env.world, env.state, agent)].tolist()
    return "You see: " + (", ".join(names) if names else "nothing") + "."


def _last(env: TextEnv, agent: int) -> str:
    command = env.commands[agent]
    if not command:
        return "Last command: none yet."
    if env.plans[agent] is not None:
        return f"Last command: {command} -> in progress (say continue to go on)."
    return f"Last command: {command} -> {env.results[agent]}."


def _commands(env: TextEnv, agent: int) -> str:
    return env.commands_line(agent)


def agent(env: TextEnv, i: int) -> str:
    """Agent ``i``'s observation in decentralized mode."""
    st = env.state
    lines = [
        f"Instruction: {env.instruction}",
        f"Step {st.step} of {env.episode.max_steps}. You are agent_{i}, {_where(env, i)}.",
        _rooms(env, i),
        _sees(env, i),
        _known(env, i),
        _last(env, i),
    ]
    if st.agents[i].stopped:
        lines.append("You have stopped.")
    else:
        messages = env.inbox[i]
        lines.append("Messages: " + (" | ".join(messages) if messages else "none") + ".")
        lines.append(_commands(env, i))
    return "\n".join(lines)


def team(env: TextEnv) -> str:
    """The centralized planner's observation: shared facts, then one block per agent."""
    st = env.state
    lines = [
        f"Instruction: {env.instruction}",
        f"Step {st.step} of {env.episode.max_steps}. You command {env.n} agents: "
        "answer with one line 'agent_<i>: <command>' per agent.",
        _rooms(env, None),
        _known(env, 0),
    ]
    for i in range(env.n):
        name = f"agent_{i}"
        if st.agents[i].stopped:
            lines.append(f"{name}: stopped.")
            continue
        lines.append(f"{name}: {_where(env, i)}.")
        lines.append("  " + _sees(env, i))
        lines.append("  " + _last(env, i))
        lines.append("  " + _commands(env, i))
    return "\n".join(lines)
