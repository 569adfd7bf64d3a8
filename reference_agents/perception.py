"""What one agent learns each step, before it decides: the outcome of its last action, its
observation, and (communication on) its teammates' messages.

* a failed move tells :class:`~reference_agents.motion.Motion` which cell was in the way;
  a successful interaction becomes an event in the agent's knowledge and its outbox; a
  failed pick-up marks the instance gone, a refused put or appliance marks the
  (action, held type, receptacle type) triple as failed, any other failure the instance as
  unusable;
* the observation marks the cells its pose shows as explored, records the visible
  instances, and marks gone the instances of the task's objects that should be visible
  from here and are not;
* messages are folded into the private knowledge (the teammates' ones) and into the common
  one that allocation reads (everyone's, the agent's own last message included).
"""

from __future__ import annotations

from typing import Any

from emtp_bench.sim.actions import INTERACTIONS, MOVE_AHEAD, PICKUP, Action
from reference_agents.decomposition import TaskModel
from reference_agents.knowledge import Knowledge
from reference_agents.messages import Outbox, apply, senders
from reference_agents.motion import Motion
from reference_agents.prior import InstanceTable


class Perception:
    """The senses of agent ``index``: ``private`` is what it knows itself, ``common`` (with
    communication) what the whole team knows from the messages."""

    def __init__(
        self,
        index: int,
        table: InstanceTable,
        task: TaskModel,
        relevant: set[str],
        private: Knowledge,
        common: Knowledge | None,
        outbox: Outbox,
        motion: Motion,
    ):
        self.i = index
        self.table = table
        self.task = task
        self.relevant = relevant
        self.private = private
        self.common = common
        self.comm = common is not None
        self.outbox = outbox
        self.motion = motion
        self.pending_own: dict[str, Any] | None = None

    def learn(
        self, action: Action | None, held_before: int, result: str | None, state: int, step: int
    ) -> None:
        """Learn from ``result`` of ``action`` (taken while holding ``held_before``)."""
        a = action
        if a is None or result is None:
            return
        k = self.private
        if a.code == MOVE_AHEAD:
            if result in ("occupied", "contested"):
                self.motion.bumped(state, step)
            elif result == "ok":
                self.motion.moved()
            return
        if a.code not in INTERACTIONS:
            return
        if result == "ok":
            if a.code == PICKUP:
                k.event(self.i, PICKUP, a.target, -1)
                self.outbox.events.append([PICKUP, a.target, -1])
            else:
                k.event(self.i, a.code, held_before, a.target)
                self.outbox.events.append([a.code, held_before, a.target])
            return
        if a.code == PICKUP:
            k.mark_gone(a.target)
            if self.comm:
                self.outbox.gone.append(a.target)
        elif result in ("not_accepted", "wrong_appliance") and held_before >= 0:
            k.mark_failed(a.code, self.table.types[held_before], self.table.types[a.target])
        else:
            k.mark_unusable(a.target)

    def perceive(self, obs: dict[str, Any], state: int, held: int, step: int) -> None:
        """Fold the observation at ``state`` into the private knowledge."""
        k = self.private
        k.agent_state[self.i] = state
        k.agent_next[self.i] = state >> 2
        k.agent_held[self.i] = held
        k.look(state)
        visible = obs["visible"]  # 0/1 per instance
        types = self.table.types
        seen, gone = k.seen, k.gone
        shown = visible.nonzero()[0].tolist()
        if not (gone.isdisjoint(shown) and all(map(seen.__contains__, shown))):
            for obj in shown:
                if obj in seen and obj not in gone:
                    continue  # nothing new (see() would change nothing)
                if k.see(obj, step) and self.comm and types[obj] in self.relevant:
                    self.outbox.seen.append(obj)
        row = self.table.visibility[state]
        for t in self.task.objects:
            for obj in k.seen_types.get(t, ()):
                if obj in k.holder or obj in k.gone or visible[obj]:
                    continue
                if row[k.anchor(obj)]:
                    k.mark_gone(obj)
                    if self.comm:
                        self.outbox.gone.append(obj)

    def read_messages(self, text: str, step: int) -> None:
        """Fold the teammates' messages (a JSON object by agent name) and the agent's own
        last message into the knowledge."""
        bodies = {sender: body for sender, body in senders(text) if sender != self.i}
        if self.pending_own is not None:
            bodies[self.i] = self.pending_own
            self.pending_own = None
        keep = self.task.tidy
        common = self.common
        fold = common is not None and common.messages_step != step  # once per step
        for sender in sorted(bodies):
            if sender != self.i:
                apply(self.private, sender, bodies[sender], step, keep_puts=keep)
            if fold:
                apply(common, sender, bodies[sender], step, keep_puts=keep)
        if common is not None:
            common.messages_step = step
