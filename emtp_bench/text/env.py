"""The text environment: PettingZoo-style parallel ``reset``/``step`` with text observations
and text commands over the simulator's pure transition.

``TextEnv(spec, instruction, mode="decentralized")``: agents ``agent_0 .. agent_{N-1}``, one
observation each (its own memory; teammates' words arrive through ``say``).
``mode="centralized"``: one agent, ``planner``, sees the whole team (one shared memory) and
commands every agent in one message, one ``agent_<i>: <command>`` line per agent.

One :meth:`TextEnv.step` runs low-level joint steps until some agent's command is over (its
result is in its next observation) or the episode ends; agents whose command is still in
progress say ``continue`` to go on (or give a new command, which replaces it). Every command
executes at least one low-level step; a command that does not parse or is not admissible
costs one step (a Wait) and its result reads ``not possible: <why>``; nothing a planner
writes raises. ``low_level_actions`` holds the joint actions executed, the rows of a
submission, so text agents are scored like any other. The episode ends when the goal holds
(reward 1.0), when every agent has stopped, or at ``max_steps`` low-level steps.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from emtp_bench.nav.paths import field_cache
from emtp_bench.rng import make_rng
from emtp_bench.sim.actions import (
    CLEAN,
    COOL,
    HEAT,
    MOVE_AHEAD,
    PICKUP,
    PUT,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    STOP,
    WAIT,
    Action,
)
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.observe import visible_mask
from emtp_bench.sim.rules import THROW_RECEPTACLE
from emtp_bench.sim.transition import transition
from emtp_bench.sim.world import World, displaced_objects, moved_anchors
from emtp_bench.text import render
from emtp_bench.text.commands import Command, ParseError, command_text, parse
from emtp_bench.text.listing import Listing
from emtp_bench.text.memory import Memory
from emtp_bench.text.names import room_names, type_word
from emtp_bench.text.plans import Explore, GoTo, Plan, Single, Waiting
from emtp_bench.text.tables import world_text
from emtp_bench.text.views import FAR, cell_views

MODES = ("centralized", "decentralized")
PROCESS_CODE = {"heat": HEAT, "cool": COOL, "clean": CLEAN}
PROCESS_WORDS = {"heat": "heated", "cool": "cooled", "clean": "cleaned"}
_MISSING = object()  # a centralized answer without a line for an idle agent
_LINE = re.compile(r"^\s*(agent_\d+)\s*[:>-]\s*(.*)$")


class TextEnv:
    """The text view of one episode (see the module docstring)."""

    metadata = {"name": "emtp_bench_text_v0"}

    def __init__(
        self,
        episode: EpisodeSpec,
        instruction: str,
        mode: str = "decentralized",
        world: World | None = None,
        seed: int = 0,
    ):
        if mode not in MODES:
            from emtp_bench.errors import EmtpError

            raise EmtpError(f"mode must be one of {', '.join(MODES)}, got '{mode}'")
        self.episode = episode
        self.instruction = instruction
        self.mode = mode
        self.seed = seed
        self.world = world or World(episode.scene, episode.rules)
        self.n = episode.n_agents
        self.agent_names = [f"agent_{i}" for i in range(self.n)]
        self.possible_agents = ["planner"] if mode == "centralized" else list(self.agent_names)
        self.agents: list[str] = []
        w = self.world
        self.text = world_text(w)
        self.names = self.text.names
        self.name_index = {name: k for k, name in enumerate(self.names)}
        self.words = tuple(type_word(t) for t in w.types)
        self.preps = self.text.preps
        self.views = cell_views(w)
        self.fields = field_cache(w.grid)
        rooms = w.scene.rooms
        self.rooms = room_names([r.kind for r in rooms])
        self.room_index = {name: r for r, name in enumerate(self.rooms)}
        self.room_of_room_id = {r.room: n for n, r in enumerate(rooms)}
        room_ids = np.array([self.room_of_room_id.get(int(r), 0) for r in self.views.room])
        self.cell_room = room_ids
        self.room_of_cell: list[int] = room_ids.tolist()
        self.room_masks = [room_ids == r for r in range(len(rooms))]
        self.room_cells = [int(m.sum()) for m in self.room_masks]
        self.everywhere = np.ones(self.views.n_cells, dtype=bool)
        self._poses: dict[int, np.ndarray] = {}
        self._has_poses = tuple(bool(p) for p in w.poses)
        self.garbage = tuple(k for k, t in enumerate(w.types) if t == THROW_RECEPTACLE)

    # state helpers used by plans and rendering ----------------------------------------------
    def memory_of(self, agent: int) -> Memory:
        return self.memories[0 if self.mode == "centralized" else agent]

    def cached(self, key: tuple, make, *args):
        """A text piece from the per-episode cache, else ``make(*args)`` (keys carry the
        versions they depend on: memory, explored rooms, object facts)."""
        value = self._text.get(key)
        if value is None:
            if len(self._text) > 20_000:
                self._text.clear()
            value = make(*args)
            self._text[key] = value
        return value

    def displaced_set(self) -> frozenset[int]:
        return self.cached(("displaced-set", self.facts_version), frozenset, self.displaced())

    def free_list(self) -> list[bool]:
        """:meth:`free_now` as a list (fast to index one by one)."""
        return self.cached(("free-list", self.facts_version), lambda: self.free_now().tolist())

    def displaced(self) -> tuple[int, ...]:
        """Objects carried or no longer where they started (per object facts)."""
        if self._displaced[0] != self.facts_version:
            self._displaced = (self.facts_version, displaced_objects(self.state))
        return self._displaced[1]

    def poses_of(self, k: int) -> np.ndarray:
        """Interaction poses of object ``k`` where it is now (empty while carried)."""
        from emtp_bench.sim.world import anchor

        a = anchor(self.state, k)
        if a is None:
            return np.zeros(0, dtype=np.int64)
        arr = self._poses.get(a)
        if arr is None:
            arr = np.array(sorted(self.world.poses[a]), dtype=np.int64)
            self._poses[a] = arr
        return arr

    def stopped_cells(self, agent: int) -> list[int]:
        return sorted(
            a.pose >> 2 for i, a in enumerate(self.state.agents) if i != agent and a.stopped
        )

    def agent_cells(self, agent: int) -> set[int]:
        return {a.pose >> 2 for i, a in enumerate(self.state.agents) if i != agent}

    def sidestep(self, agent: int) -> Action:
        """Wait, or, when a teammate's walk wants this agent's cell, turn to or move into a
        free neighbouring cell (the one farthest from that teammate)."""
        pose = self.state.agents[agent].pose
        cell = pose >> 2
        wanting = [i for i, c in enumerate(self.wants) if c == cell and i != agent]
        if not wanting:
            return Action(WAIT)
        taken = self.agent_cells(agent) | {c for c in self.wants if c >= 0}
        other = self.state.agents[wanting[0]].pose >> 2
        nb = self.world.grid.neighbours[cell]
        options = [
            (int(self.views.dist[other, int(c)]), -h)
            for h, c in enumerate(nb.tolist())
            if c >= 0 and c not in taken
        ]
        if not options:
            return Action(WAIT)
        heading = -max(options)[1]
        now = pose & 3
        if heading == now:
            return Action(MOVE_AHEAD)
        return Action(ROTATE_RIGHT if (heading - now) % 4 == 1 else ROTATE_LEFT)

    def explore_target(self, agent: int, scope: np.ndarray) -> int:
        """The pose with the most unexplored ``scope`` cells per step of travel, -1 if none."""
        memory = self.memory_of(agent)
        unexplored = scope & ~memory.explored
        if not unexplored.any():
            return -1
        gains = self.views.view_sparse @ unexplored.astype(np.float32)
        pose = self.state.agents[agent].pose
        dist = np.repeat(self.views.dist[pose >> 2], 4).astype(np.float64)
        score = gains / (dist + 3.0)
        score[dist >= FAR] = 0.0
        for c in self.agent_cells(agent):
            score[c * 4 : c * 4 + 4] = 0.0
        score[pose] = 0.0
        best = int(np.argmax(score))
        return best if score[best] > 0 else -1

    # PettingZoo-style API -------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        w = self.world
        self.state = w.initial_state(self.episode.starts)
        self.rng = make_rng(self.seed if seed is None else seed, "text-env")
        shared = self.mode == "centralized"
        count = 1 if shared else self.n
        self.memories = [
            Memory(len(w.object_ids), self.cell_room, self.room_cells) for _ in range(count)
        ]
        self._listings = [
            Listing(self, m, -1 if shared else i) for i, m in enumerate(self.memories)
        ]
        self.plans: list[Plan | None] = [None] * self.n
        self.wants: list[int] = [-1] * self.n  # the cell each blocked walker waits to enter
        self.results: list[str] = ["none yet"] * self.n
        self.commands: list[str] = [""] * self.n
        self.inbox: list[list[str]] = [[] for _ in range(self.n)]
        self.low_level_actions: list[list[str | None]] = []
        self.success_step: int | None = None
        self.executed: list[list[str | None]] = []  # per env step: each agent's command text
        self.facts_version = 0  # bumped whenever an object's place, holder or state changes
        self._text: dict[tuple, object] = {}
        self._displaced: tuple[int, tuple[int, ...]] = (-1, ())
        self._perceive()
        self.agents = list(self.possible_agents)
        return self._observations(), {name: {} for name in self.agents}

    def _perceive(self) -> None:
        for i in range(self.n):
            memory = self.memory_of(i)
            memory.see(
                visible_mask(self.world, self.state, i),
                self.views.view[self.state.agents[i].pose],
                self.world.types,
            )

    def acting(self) -> list[int]:
        return [i for i, a in enumerate(self.state.agents) if not a.stopped]

    def busy(self, agent: int) -> bool:
        return self.plans[agent] is not None

    # admissible commands ----------------------------------------------------------------------
    def admissible(self, agent: int) -> dict[tuple, str]:
        """Command key -> canonical text of every command agent ``agent`` may give now, in
        the order the observation lists them."""
        texts = self.entries(agent)
        key_of = self.text.key_of
        return self.cached(("admissible", id(texts)), lambda: {key_of[t]: t for t in texts})

    def listing(self, agent: int) -> Listing:
        """The known objects and go/pick commands of agent ``agent``'s memory, up to date."""
        index = 0 if self.mode == "centralized" else agent
        return self._listings[index].update()

    def entries(self, agent: int) -> list[str]:
        """The admissible commands' texts, in the order the observation lists them."""
        listing = self.listing(agent)
        held = self.state.agents[agent].held
        busy = self.plans[agent] is not None
        memory = listing.memory
        key = (
            "entries",
            id(listing),
            memory.version,
            memory.open_rooms,
            self.facts_version,
            held,
            busy,
        )
        return self.cached(key, self._entries, listing, held, busy)

    def _entries(self, listing: Listing, held: int, busy: bool) -> list[str]:
        texts: list[str] = ["continue"] if busy else []
        texts += listing.go
        texts += listing.pick if held < 0 else self._held_texts(listing, held)
        texts += self._explore_items(listing.memory)
        texts += ["wait", "stop"]
        return texts

    def commands_line(self, agent: int) -> str:
        """The observation's 'Commands:' line (the texts of :meth:`entries`, joined)."""
        listing = self.listing(agent)
        held = self.state.agents[agent].held
        parts = ["continue"] if self.plans[agent] is not None else []
        parts.append(listing.go_block)
        if held < 0:
            parts.append(listing.pick_block)
        else:
            parts.append("; ".join(self._held_texts(listing, held)))
        parts.append("; ".join(self._explore_items(listing.memory)))
        parts.append("wait; stop; say <message>" if self.mode == "decentralized" else "wait; stop")
        return "Commands: " + "; ".join(p for p in parts if p) + "."

    def _held_texts(self, listing: Listing, held: int) -> list[str]:
        key = ("held-texts", id(listing), listing.memory.version, self.facts_version, held)
        return self.cached(key, self._make_held_texts, listing, held)

    def _make_held_texts(self, listing: Listing, held: int) -> list[str]:
        """Put/heat/cool/clean commands for the held object on the known free receptacles
        (first-seen order), then throw away when a known garbage can takes it."""
        index, item_texts, garbage = self.text.held_items(held)
        position = {k: n for n, k in enumerate(index.tolist())}
        free = self.free_list()
        texts: list[str] = []
        throw = False
        for k in listing.memory.order:
            n = position.get(k)
            if n is None or k == held or not free[k]:
                continue
            texts += item_texts[n]
            throw = throw or garbage[n]
        if throw:
            texts.append(self.text.register(f"throw away {self.names[held]}"))
        return texts

    def _allowed(self, agent: int) -> frozenset[str]:
        texts = self.entries(agent)
        return self.cached(("allowed", id(texts)), frozenset, texts)

    def describe(self, k: int, viewer: int) -> str:
        from emtp_bench.text.render import describe

        return describe(self, k, viewer)

    def _canonical(self, cmd: Command) -> str | None:
        """The text an admissible command with ``cmd``'s key is listed as."""
        if cmd.verb == "put":
            rec = self.name_index.get(cmd.rec)
            return None if rec is None else f"put {cmd.obj} {self.preps[rec]} {cmd.rec}"
        return command_text(cmd.verb, cmd.obj, cmd.rec, cmd.room)

    def free_now(self) -> np.ndarray:
        """Objects not carried that can be reached where they are now (per object facts)."""

        def make() -> np.ndarray:
            st = self.state
            free = (np.asarray(st.held_by) < 0) & np.asarray(self._has_poses, dtype=bool)
            for k in moved_anchors(st):
                free[k] = st.held_by[k] < 0 and self._placed(k)
            return free

        return self.cached(("free", self.facts_version), make)

    def _explore_items(self, memory: Memory) -> list[str]:
        open_rooms = memory.open_rooms

        def make() -> list[str]:
            if not open_rooms:
                return []
            named = [self.text.register(f"explore {self.rooms[r]}") for r in open_rooms]
            return ["explore", *named]

        return self.cached(("explore", open_rooms), make)

    def _placed(self, k: int) -> bool:
        return self.poses_of(k).size > 0

    def _why_not(self, agent: int, cmd: Command) -> str:
        """Why a parsed command is not admissible, in words."""
        st = self.state
        memory = self.memory_of(agent)
        held = st.agents[agent].held
        if cmd.verb == "continue":
            return "no command is in progress"
        if cmd.verb == "explore":
            if cmd.room and cmd.room not in self.room_index:
                return f"there is no room called '{cmd.room}'; rooms: {', '.join(self.rooms)}"
            return f"nothing is left to explore{' in ' + cmd.room if cmd.room else ''}"
        for name in (cmd.obj, cmd.rec):
            if not name:
                continue
            k = self.name_index.get(name)
            if k is None or not memory.known[k]:
                return f"you know of no object called '{name}'"
            if st.held_by[k] >= 0 and st.held_by[k] != agent:
                return f"{name} is held by agent_{st.held_by[k]}"
        obj = self.name_index.get(cmd.obj, -1)
        if cmd.verb == "go":
            if obj == held:
                return f"you are holding {cmd.obj}"
            return f"{cmd.obj} cannot be reached"
        if cmd.verb == "pick":
            if held >= 0:
                return f"your hand already holds {self.names[held]}"
            if not self.world.pickupable[obj]:
                return f"{cmd.obj} cannot be picked up"
            return f"{cmd.obj} cannot be reached"
        if obj != held:
            return f"you are not holding {cmd.obj}"
        if cmd.verb == "throw":
            return f"you know of no garbage can that takes {cmd.obj}"
        if cmd.verb == "put":
            return f"{cmd.rec} does not take {cmd.obj}"
        return f"{cmd.rec} cannot {cmd.verb} {cmd.obj}"

    def _plan(self, agent: int, text: Any) -> Plan:
        """The plan of a command text (a refusal that waits one step when not admissible)."""
        if text is _MISSING:
            reason = f"no line 'agent_{agent}: <command>' was given for agent_{agent}"
            return Single("(none)", Action(WAIT), f"not possible: {reason}")
        shown = text if isinstance(text, str) else repr(text)
        shown = shown.strip().replace("\n", " ")[:80]
        try:
            cmd = parse(text)
        except ParseError as exc:
            return Single(shown, Action(WAIT), f"not possible: {exc}")
        if cmd.verb == "say":
            if self.mode == "centralized":
                return Single(shown, Action(WAIT), "not possible: say is for decentralized mode")
            self._outbox[agent] = cmd.message
            return Single(f"say {cmd.message}", Action(WAIT), "done: message sent")
        canonical = self._canonical(cmd)
        if canonical is None or canonical not in self._allowed(agent):
            return Single(shown, Action(WAIT), f"not possible: {self._why_not(agent, cmd)}")
        if cmd.verb == "continue":
            plan = self.plans[agent]
            assert plan is not None
            return plan
        if cmd.verb == "wait":
            return Waiting("wait")
        if cmd.verb == "stop":
            return Single("stop", Action(STOP), "done: stopped")
        if cmd.verb == "explore":
            scope = self.room_masks[self.room_index[cmd.room]] if cmd.room else self.everywhere
            where = f"in {cmd.room}" if cmd.room else "anywhere"
            return Explore(canonical, scope, where, len(self.memory_of(agent).types))
        obj = self.name_index[cmd.obj]
        if cmd.verb == "go":
            return GoTo(canonical, obj)
        if cmd.verb == "pick":
            return GoTo(canonical, obj, PICKUP, f"you picked up {cmd.obj}")
        if cmd.verb == "throw":
            rec = self._nearest_garbage(agent, obj)
            prep = self.preps[rec]
            return GoTo(canonical, rec, PUT, f"you put {cmd.obj} {prep} {self.names[rec]}")
        rec = self.name_index[cmd.rec]
        if cmd.verb == "put":
            prep = self.preps[rec]
            return GoTo(canonical, rec, PUT, f"you put {cmd.obj} {prep} {cmd.rec}")
        code = PROCESS_CODE[cmd.verb]
        words = PROCESS_WORDS[cmd.verb]
        return GoTo(canonical, rec, code, f"you {words} {cmd.obj} with {cmd.rec}")

    def _nearest_garbage(self, agent: int, held: int) -> int:
        memory = self.memory_of(agent)
        pose = self.state.agents[agent].pose
        htype = self.world.types[held]
        best, best_d = -1, None
        for k in self.garbage:
            if not memory.known[k] or not self.world.rules.accepts(THROW_RECEPTACLE, htype):
                continue
            goals = self.poses_of(k)
            if not goals.size:
                continue
            d = int(self.fields.field(goals)[pose])
            if best_d is None or d < best_d:
                best, best_d = k, d
        return best

    # stepping ---------------------------------------------------------------------------------
    def _split(self, actions: dict[str, Any]) -> dict[int, Any]:
        """Each acting agent's command text (centralized: the planner's lines)."""
        if self.mode == "decentralized":
            return {i: actions.get(self.agent_names[i], "") for i in self.acting()}
        text = actions.get("planner", "")
        lines: dict[int, Any] = {}
        if isinstance(text, str):
            for line in text.splitlines():
                m = _LINE.match(line)
                if m and m.group(1) in self.agent_names:
                    lines.setdefault(self.agent_names.index(m.group(1)), m.group(2))
        out = {}
        for i in self.acting():
            if i in lines:
                out[i] = lines[i]
            elif self.busy(i):
                out[i] = "continue"
            else:
                out[i] = _MISSING
        return out

    def step(self, actions: dict[str, Any]):
        """One decision step (see the module docstring); PettingZoo's five dicts."""
        self._outbox: dict[int, str] = {}
        texts = self._split(actions)
        executed: list[str | None] = [None] * self.n
        for i, text in texts.items():
            plan = self._plan(i, text)
            if not (
                isinstance(text, str)
                and text.strip().lower() == "continue"
                and plan is self.plans[i]
            ):
                self.inbox[i] = []
                self.commands[i] = plan.text
            executed[i] = plan.text
            self.plans[i] = plan
        self.executed.append(executed)
        done = self._run()
        for sender, message in self._outbox.items():
            for j in range(self.n):
                if j != sender:
                    self.inbox[j].append(f"{self.agent_names[sender]}: {message}")
        return self._finish(done)

    def _run(self) -> bool:
        """Low-level joint steps until some command is over or the episode ends; waits
        end with the decision step."""
        done = self._steps()
        for i in range(self.n):
            plan = self.plans[i]
            if plan is not None and plan.filler:
                self._end_plan(i)
        return done

    def _steps(self) -> bool:
        low = 0
        world = self.world
        while True:
            joint: list[Action | None] = [None] * self.n
            finished: list[int] = []
            for i, a in enumerate(self.state.agents):
                if a.stopped:
                    continue
                plan = self.plans[i]
                action = plan.next(self, i) if plan is not None else None
                if action is None:
                    finished.append(i)
                joint[i] = action
            everyone_waits = all(p is None or p.filler for p in self.plans)
            if low and (finished or everyone_waits):
                for i, action in enumerate(joint):
                    if action is not None:
                        self.plans[i].hold(action)
                for i in finished:
                    self._end_plan(i)
                return False
            for i in finished:
                self._end_plan(i)
                joint[i] = Action(WAIT)
            before = self.state
            self.state, info = transition(world, self.state, joint)
            if (
                self.state.parent is not before.parent
                or self.state.flag_step is not before.flag_step
            ):
                self.facts_version += 1
            self.low_level_actions.append(
                [None if x is None else x.text(world.object_ids) for x in joint]
            )
            for i, x in enumerate(joint):
                plan = self.plans[i]
                if x is not None and plan is not None:
                    plan.observe(self, i, x, info.results[i])
            self._perceive()
            low += 1
            if self.episode.goal.holds(world, self.state):
                self.success_step = self.state.step
                return True
            if self.state.step >= self.episode.max_steps:
                return False
            if all(a.stopped for a in self.state.agents):
                for i in range(self.n):
                    if self.plans[i] is not None:
                        self._end_plan(i)
                return False
            if finished or any(
                self.plans[i] is None for i in range(self.n) if not self.state.agents[i].stopped
            ):
                return False

    def _end_plan(self, agent: int) -> None:
        plan = self.plans[agent]
        if plan is not None:
            if isinstance(plan, Single) and not plan.result:
                plan.result = plan.final
            self.results[agent] = plan.result or "done"
        self.plans[agent] = None

    def _finish(self, done: bool):
        truncated = self.state.step >= self.episode.max_steps and not done
        stopped_all = all(a.stopped for a in self.state.agents)
        names = list(self.agents)
        if done or truncated or stopped_all:
            why = "the instruction is fulfilled" if done else "the episode is over"
            for i in range(self.n):
                plan = self.plans[i]
                if plan is not None:  # a command whose action was the last keeps its result
                    self.results[i] = plan.result or f"interrupted: {why}"
                    self.plans[i] = None
        if self.mode == "centralized":
            end = done or truncated or stopped_all
            terms = {"planner": done or stopped_all}
            truncs = {"planner": truncated and not terms["planner"]}
            live = [] if end else ["planner"]
        else:
            terms, truncs = {}, {}
            for name in names:
                i = self.agent_names.index(name)
                terms[name] = done or self.state.agents[i].stopped
                truncs[name] = truncated and not terms[name]
            live = [n for n in names if not (terms[n] or truncs[n])]
        observations = self._observations(names)
        rewards = {name: 1.0 if done else 0.0 for name in names}
        infos = {name: {"low_level_steps": self.state.step} for name in names}
        self.agents = live
        return observations, rewards, terms, truncs, infos

    def _observations(self, names: list[str] | None = None) -> dict[str, str]:
        names = self.possible_agents if names is None else names
        if self.mode == "centralized":
            return {"planner": render.team(self)}
        return {name: render.agent(self, self.agent_names.index(name)) for name in names}

    def render(self) -> str:
        """The whole team's view as text (what the centralized planner reads)."""
        return render.team(self)

    def close(self) -> None:
        return None


__all__ = ["MODES", "TextEnv"]
