"""The scripted text agent: plays only through the text interface (it reads the text
observations and writes commands) with the knowledge base's rankings.

Its decision is a function of the current observation alone (the text carries the memory):

1. the instruction is read by the reference agents' reader and the implicit receptacle's
   candidates ranked by the knowledge base (:func:`reference_agents.decomposition.task_model`,
   the room kinds taken from the observation's room names);
2. per implicit slot, the receptacle is the best-ranked candidate with a known instance
   (DTD's rule): a better one seen later reopens the chain;
3. per chain (an object of the instruction): done when an instance carries the state the
   chosen receptacle gives (and, Type III, lies on the named receptacle), or lies in or on
   the chosen receptacle for put/throw; else the agent holding an instance carries on
   (heat/cool/clean with, put in, throw away), and an idle agent picks up a known instance
   (instances and receptacles in an agent's sight first: the nearest it knows);
   (a pick-up in progress keeps its agent and instance); when every free agent's hand is
   full, one puts its finished object down first;
4. agents with nothing to do explore while any room is not fully explored, then wait.

A command equal to the one in progress is sent as ``continue``. Centralized mode plans all
agents at once (pick-ups go to the free agents in index order); decentralized, each agent
plans for itself from its own observation and leaves a chain to the teammate known to hold
its object.
"""

from __future__ import annotations

from dataclasses import dataclass

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.sim.rules import Rules
from reference_agents.decomposition import TaskModel, task_model
from reference_agents.instruction import ParsedTask, parse_instruction
from reference_agents.text_view import AgentFacts, ObjectFacts, View, read

STATE_OF = {"heat": "hot", "cool": "cold", "clean": "clean"}
NAME = "text-scripted"


@dataclass(frozen=True)
class Chain:
    object_word: str
    slot: int


def _kind(room: str) -> str:
    words = room.split(" ")
    if words[-1].isdigit():
        words = words[:-1]
    return "_".join(words)


class ScriptedPlanner:
    """Commands from observations (see the module docstring)."""

    def __init__(self, kb: KnowledgeBase, rules: Rules, reader: str = "auto"):
        self.kb = kb
        self.rules = rules
        self.reader = reader
        self._tasks: dict[tuple[str, tuple[str, ...]], TaskModel] = {}

    def task(self, view: View) -> TaskModel:
        kinds = tuple(sorted({_kind(r) for r, _ in view.rooms}))
        key = (view.instruction, kinds)
        task = self._tasks.get(key)
        if task is None:
            parsed = parse_instruction(view.instruction, self.kb, self.reader)
            if parsed is None:
                parsed = ParsedTask("I", "put", (), None, "none")
            task = task_model(parsed, self.kb, self.rules, kinds)
            self._tasks[key] = task
        return task

    # the decision --------------------------------------------------------------------------
    def decide(self, text: str) -> dict[str, str]:
        """Each listed agent's command for an observation (team or single agent)."""
        view = read(text)
        task = self.task(view)
        receptacles = [self._receptacle(view, task, s) for s in range(task.n_slots)]
        chains = [Chain(o.lower(), task.slot_of(c)) for c, o in enumerate(task.objects)]
        order = sorted(view.agents)
        commands: dict[str, str] = {}
        free = list(order)
        claimed: set[str] = set()
        picks: list[str] = []
        for chain in chains:
            if self._done(view, task, chain, receptacles[chain.slot]):
                continue
            holder = self._holder(view, chain)
            if holder is not None:
                obj, who = holder
                if who in view.agents:
                    commands[who] = self._carry(
                        view, task, chain, obj, receptacles[chain.slot], who
                    )
                    free.remove(who)
                claimed.add(obj)
                continue
            options = [
                o.name
                for o in view.of_word(chain.object_word)
                if o.holder is None
                and not self._placed_right(view, task, chain, o, receptacles[chain.slot])
            ]
            if not options:
                continue
            keeping = [
                w
                for w in free
                if view.agents[w].busy
                and view.agents[w].command in {f"pick up {n}" for n in options}
            ]
            if keeping:  # a pick-up in progress keeps its agent and its instance
                commands[keeping[0]] = view.agents[keeping[0]].command
                free.remove(keeping[0])
            else:
                picks.append(options)
        for options in picks:
            taken = self._taker(view, free, options)
            if taken is not None:
                who, name = taken
                commands[who] = f"pick up {name}"
                free.remove(who)
                continue
            for who in free:  # only hands full: put down a finished object first
                agent = view.agents[who]
                if agent.holding is not None and agent.holding not in claimed:
                    commands[who] = self._drop(agent)
                    free.remove(who)
                    break
        for who in free:
            agent = view.agents[who]
            commands[who] = "explore" if "explore" in agent.commands else "wait"
        for who, cmd in commands.items():
            agent = view.agents[who]
            if agent.busy and cmd == agent.command:
                commands[who] = "continue"
        return commands

    def _taker(self, view: View, free: list[str], options: list[str]) -> tuple[str, str] | None:
        """Who picks up which instance: a free agent that sees one (the nearest known
        instances are the ones in sight), else the first free agent that can."""
        for who in free:
            agent = view.agents[who]
            for name in options:
                if name in agent.sees and f"pick up {name}" in agent.commands:
                    return who, name
        for who in free:
            for name in options:
                if f"pick up {name}" in view.agents[who].commands:
                    return who, name
        return None

    def _receptacle(self, view: View, task: TaskModel, slot: int) -> str | None:
        for r in task.slot_ranking(slot):
            if view.of_word(r.lower()):
                return r.lower()
        return None

    def _holder(self, view: View, chain: Chain) -> tuple[str, str] | None:
        for o in view.of_word(chain.object_word):
            if o.holder is not None:
                who = next(iter(view.agents)) if o.holder == "you" else o.holder
                return o.name, who
        return None

    def _done(self, view: View, task: TaskModel, chain: Chain, receptacle: str | None) -> bool:
        if receptacle is None:
            return False
        return any(
            self._placed_right(view, task, chain, o, receptacle)
            for o in view.of_word(chain.object_word)
        )

    def _placed_right(self, view, task, chain, o: ObjectFacts, receptacle: str | None) -> bool:
        if receptacle is None:
            return False
        if task.processing:
            if o.states.get(STATE_OF[task.action]) != receptacle:
                return False
            if task.put_receptacle is None:
                return True
            target = task.put_receptacle.lower()
            return o.holder is None and o.moved and self._on_type(view, o, target)
        return o.holder is None and o.moved and self._on_type(view, o, receptacle)

    def _on_type(self, view: View, o: ObjectFacts, word: str) -> bool:
        return o.on is not None and o.on.rsplit(" ", 1)[0] == word

    def _carry(self, view, task, chain, obj: str, receptacle: str | None, who: str) -> str:
        agent = view.agents[who]
        o = view.known[obj]
        if task.processing:
            state = STATE_OF[task.action]
            if o.states.get(state) != receptacle:
                cmd = self._with(agent, f"{task.action} {obj} with ", receptacle)
                return cmd or self._explore(agent)
            target = task.put_receptacle.lower() if task.put_receptacle else None
            if target is None:
                return "wait"
            return self._into(agent, obj, target) or self._explore(agent)
        if task.action == "throw" and f"throw away {obj}" in agent.commands:
            return f"throw away {obj}"
        return self._into(agent, obj, receptacle) or self._explore(agent)

    def _with(self, agent: AgentFacts, prefix: str, receptacle: str | None) -> str | None:
        """The listed command ``prefix`` + an instance of ``receptacle``, preferring one
        the agent sees."""
        if receptacle is None:
            return None
        found = [
            c
            for c in agent.commands
            if c.startswith(prefix) and c[len(prefix) :].rsplit(" ", 1)[0] == receptacle
        ]
        seen = [c for c in found if c[len(prefix) :] in agent.sees]
        return (seen or found or [None])[0]

    def _into(self, agent: AgentFacts, obj: str, receptacle: str | None) -> str | None:
        if receptacle is None:
            return None
        for prep in ("in", "on"):
            cmd = self._with(agent, f"put {obj} {prep} ", receptacle)
            if cmd:
                return cmd
        return None

    def _explore(self, agent: AgentFacts) -> str:
        return "explore" if "explore" in agent.commands else "wait"

    def _drop(self, agent: AgentFacts) -> str:
        for c in agent.commands:
            if c.startswith(f"put {agent.holding} "):
                return c
        return "wait"


class ScriptedTextAgent:
    """The scripted planner as a text policy (``emtp_bench.text.rollout.TextPolicy``)."""

    def __init__(self, mode: str = "centralized", reader: str = "auto"):
        self.mode = mode
        self.reader = reader
        self.name = NAME if mode == "centralized" else f"{NAME}-decentralized"
        self.communication = False

    def reset(self, context, env) -> None:
        self.planner = ScriptedPlanner(context.kb, context.world.rules, self.reader)

    def act(self, observations):
        out: dict[str, str] = {}
        for name, text in observations.items():
            commands = self.planner.decide(text)
            if self.mode == "centralized":
                out[name] = "\n".join(f"{who}: {cmd}" for who, cmd in sorted(commands.items()))
            else:
                out[name] = commands.get(name, "wait")
        return out
