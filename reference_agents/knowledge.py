"""An agent's semantic map and its picture of the team.

A :class:`Knowledge` holds

* the explored footprint cells (cells observed from the poses the agent, or a teammate that
  reported its pose, has stood in);
* the seen instances (ids, types and places from the observations' ``visible`` field);
* what is known to have happened to objects: who holds what, where things were put, which
  receptacle type heated, cooled or cleaned them (from the agent's own successful actions
  and, with communication, from teammates' reports);
* each agent's last known pose, next cell, held object, claimed sub-task, exploration
  target and whether it stopped.

An agent keeps one private Knowledge (everything it knows) and, with communication, a
common one built only from messages, which is identical for every agent at a given step
and therefore gives every agent the same allocation (the team holds it once, and the first
agent to act in a step folds that step's messages in).

``rev`` counts the changes to what is known about objects (sightings, events, instances
gone, unusable or failed); together with :meth:`Knowledge.map_explored` it keys
:meth:`Knowledge.memo`, where the decomposition and the job list keep what they derived
from this knowledge until it changes.

Oracle allocations start from a revealed map (:meth:`Knowledge.reveal`): every instance of
the task's types is known from step 0 at its true place, and a revealed type with no
instance is known to be absent.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from emtp_bench.sim.actions import CLEAN, COOL, HEAT, PICKUP, PUT
from reference_agents.prior import InstanceTable, MapPrior

PROCESS_OF_CODE = {HEAT: "heat", COOL: "cool", CLEAN: "clean"}
EXPLORED_CELLS_LEFT = 2  # the map counts as explored once at most this many cells are unseen
MAX_DEPTH = 8


class Knowledge:
    """See the module docstring. Object indices follow the episode's world."""

    def __init__(self, prior: MapPrior, table: InstanceTable, starts: Iterable[int]):
        self.prior = prior
        self.table = table
        starts = [int(s) for s in starts]
        n = len(starts)
        self.explored = np.zeros(prior.n_footprint, dtype=bool)
        self.explored_bits = 0  # self.explored as an integer (bit f: footprint cell f)
        self._gains: np.ndarray | None = None  # view_gains() as of _gains_explored
        self._gains_explored: np.ndarray | None = None
        self.seen: dict[int, int] = {}  # instance -> step first seen
        self.seen_types: dict[str, list[int]] = {}
        self.gone: set[int] = set()  # not where it was believed to be, place unknown
        self.holder: dict[int, int] = {}  # object -> agent holding it
        self.placed: dict[int, tuple[int, int]] = {}  # object -> (receptacle, tick)
        self.processed: dict[int, dict[str, tuple[str, int]]] = {}  # action -> (type, tick)
        self.unusable: set[int] = set()  # receptacles found unusable (held, out of reach)
        self.failed: set[tuple[int, str, str]] = set()  # (code, object type, receptacle type)
        self.agent_state = list(starts)
        self.agent_next = [s >> 2 for s in starts]
        self.agent_want = [-1] * n  # the cell each agent's path enters next
        self.agent_held = [-1] * n
        self.agent_job: list[str | None] = [None] * n
        self.agent_target = [-1] * n
        self.agent_stopped = [False] * n
        self.clock = 0
        self.complete: frozenset[str] = frozenset()  # types whose every instance is known
        self._unexplored: int | None = None
        self._looked: set[int] = set()  # poses whose cells are all explored
        self.rev = 0  # bumped on every change to what is known about objects
        self.messages_step = -1  # the last step whose messages were folded in
        self._memo: dict = {}
        self._memo_key: tuple[int, bool] = (-1, False)
        self._knows: dict[str, bool] = {}
        self.looks = 0  # bumped whenever cells are newly explored
        self._explored_memo: dict = {}
        self._explored_memo_looks = 0
        self._knows_rev = -1

    def reveal(self, types: Iterable[str]) -> None:
        """Know every instance of ``types`` where the episode starts it (the oracle's map)."""
        types = frozenset(types)
        for t in sorted(types):
            for k in self.table.by_type.get(t, ()):
                self.see(k, -1)
        self.complete = self.complete | types
        self.rev += 1

    def memo(self) -> dict:
        """A cache for values derived from this knowledge, emptied whenever ``rev`` or
        :meth:`map_explored` changes."""
        unexplored = self._unexplored
        if unexplored is None:
            unexplored = self.unexplored_count()
        key = (self.rev, unexplored <= EXPLORED_CELLS_LEFT)
        if key != self._memo_key:
            self._memo = {}
            self._memo_key = key
        return self._memo

    def explored_memo(self) -> dict:
        """A cache for values derived from the explored cells alone, emptied whenever
        cells are newly explored."""
        if self._explored_memo_looks != self.looks:
            self._explored_memo = {}
            self._explored_memo_looks = self.looks
        return self._explored_memo

    # perception --------------------------------------------------------------------------
    def look(self, state: int) -> None:
        """Mark what is seen from pose ``state`` as explored."""
        if state in self._looked:
            return
        self._looked.add(state)
        row = self.prior.seen_bits(state)
        if row & ~self.explored_bits:  # a cell not explored yet
            self.explored_bits |= row
            self.explored[self.prior.seen_from(state)] = True
            self._unexplored = None
            self.looks += 1

    def see(self, k: int, step: int) -> bool:
        """Record instance ``k`` as seen; True if it is new."""
        if k in self.gone:
            self.gone.discard(k)
            self.rev += 1
        if k in self.seen:
            return False
        self.seen[k] = step
        self.seen_types.setdefault(self.table.types[k], []).append(k)
        self.rev += 1
        return True

    def mark_gone(self, k: int) -> None:
        if k not in self.holder:
            self.gone.add(k)
            self.placed.pop(k, None)
            self.rev += 1

    def mark_unusable(self, k: int) -> None:
        """Receptacle (or object) ``k`` cannot be used where it is believed to be."""
        self.unusable.add(k)
        self.rev += 1

    def mark_failed(self, code: int, object_type: str, receptacle_type: str) -> None:
        """Action ``code`` on ``object_type`` failed on a ``receptacle_type``."""
        self.failed.add((code, object_type, receptacle_type))
        self.rev += 1

    # events ------------------------------------------------------------------------------
    def tick(self) -> int:
        self.clock += 1
        return self.clock

    def event(self, agent: int, code: int, obj: int, target: int) -> None:
        """A successful interaction by ``agent``: ``obj`` is what it acted on or held,
        ``target`` the receptacle (-1 for a pickup). A receptacle that is moved is usable
        again where it goes (a Box taken away while an agent tried to put into it)."""
        self.rev += 1
        if code in (PICKUP, PUT):
            self.unusable.discard(obj)
        if code == PICKUP:
            for other, held in enumerate(self.agent_held):
                if held == obj and other != agent:
                    self.agent_held[other] = -1
            self.holder[obj] = agent
            self.agent_held[agent] = obj
            self.placed.pop(obj, None)
            self.gone.discard(obj)
            if obj not in self.seen:
                self.see(obj, -1)
        elif code == PUT:
            self.holder.pop(obj, None)
            if 0 <= agent < len(self.agent_held) and self.agent_held[agent] == obj:
                self.agent_held[agent] = -1
            self.placed[obj] = (target, self.tick())
            self.gone.discard(obj)
            if target not in self.seen and target >= 0:
                self.see(target, -1)
        elif code in PROCESS_OF_CODE:
            self.processed.setdefault(obj, {})[PROCESS_OF_CODE[code]] = (
                self.table.types[target],
                self.tick(),
            )

    # queries -----------------------------------------------------------------------------
    def unexplored_count(self) -> int:
        """Observable footprint cells not explored yet (counted on the bit sets)."""
        if self._unexplored is None:
            self._unexplored = (self.prior.observable_bits & ~self.explored_bits).bit_count()
        return self._unexplored

    def view_gains(self) -> np.ndarray:
        """Per pose, the observable cells it shows that are not explored yet, the counts
        ``prior.view @ (observable & ~explored)`` gives (int64; float32 if the view's
        entries are not all one): computed once, then lowered by the poses that see each
        cell explored since. Callers must not modify the array."""
        prior = self.prior
        viewers = prior.viewers
        if self._gains is None or viewers is None:
            unexplored = (prior.observable & ~self.explored).astype(np.float32)
            gains = prior.view @ unexplored
            if viewers is None:
                return gains
            self._gains = gains.astype(np.int64)
        else:
            new = np.flatnonzero(self.explored & ~self._gains_explored & prior.observable)
            if new.size:
                lo, hi = viewers.indptr[new], viewers.indptr[new + 1]
                lengths = hi - lo
                starts = np.repeat(lo - (np.cumsum(lengths) - lengths), lengths)
                rows = viewers.indices[starts + np.arange(int(lengths.sum()))]
                self._gains -= np.bincount(rows, minlength=len(self._gains))
        self._gains_explored = self.explored.copy()
        return self._gains

    def map_explored(self) -> bool:
        unexplored = self._unexplored
        if unexplored is None:
            unexplored = self.unexplored_count()
        return unexplored <= EXPLORED_CELLS_LEFT

    def unexplored_nav_cells(self) -> np.ndarray:
        """Navigable cells not yet observed (cell indices)."""
        return np.flatnonzero(~self.explored[self.prior.nav_fp])

    def _resting(self, k: int) -> int | None:
        """The static instance whose poses reach ``k`` where it is believed to be (None if
        unknown: held, gone, or placed deeper than MAX_DEPTH)."""
        for _ in range(MAX_DEPTH):
            if k in self.holder or k in self.gone:
                return None
            if k not in self.placed:
                return k
            k = self.placed[k][0]
        return None

    def location(self, k: int) -> np.ndarray:
        """Poses from which ``k`` can be acted on where it is believed to be (empty if
        unknown: held, gone)."""
        rest = self._resting(k)
        return _EMPTY if rest is None else self.table.poses[rest]

    def acts_from(self, k: int, state: int) -> bool:
        """Whether ``state`` is one of :meth:`location`'s poses of ``k``."""
        rest = self._resting(k)
        return rest is not None and state in self.table.pose_sets[rest]

    def anchor(self, k: int) -> int:
        """The static instance where ``k`` is believed to rest (``k`` if never moved)."""
        for _ in range(MAX_DEPTH):
            if k in self.placed:
                k = self.placed[k][0]
            else:
                return k
        return k

    def pickable(self, otype: str) -> list[int]:
        """Seen instances of ``otype`` that can be picked up where they are believed."""
        out = []
        for k in self.seen_types.get(otype, ()):
            if not self.table.pickupable[k] or k in self.holder or k in self.gone:
                continue
            if self.location(k).size:
                out.append(k)
        return out

    def usable(self, rtype: str, code: int, held_type: str | None) -> list[int]:
        """Seen receptacle instances of ``rtype`` on which action ``code`` may work."""
        if held_type is not None and (code, held_type, rtype) in self.failed:
            return []
        out = []
        for k in self.seen_types.get(rtype, ()):
            if not self.table.receptacle[k] or k in self.unusable or k in self.holder:
                continue
            if k in self.gone or not self.location(k).size:
                continue
            out.append(k)
        return out

    def may_appear(self, rtype: str) -> bool:
        """Whether an instance of ``rtype`` not known yet may still be found."""
        return rtype not in self.complete and not self.map_explored()

    def knows_type(self, rtype: str) -> bool:
        """Whether a usable-looking receptacle instance of ``rtype`` is known."""
        if self._knows_rev != self.rev:
            self._knows = {}
            self._knows_rev = self.rev
        known = self._knows.get(rtype)
        if known is None:
            known = any(
                self.table.receptacle[k] and self.table.poses[k].size and k not in self.unusable
                for k in self.seen_types.get(rtype, ())
            )
            self._knows[rtype] = known
        return known


_EMPTY = np.zeros(0, dtype=np.int64)
