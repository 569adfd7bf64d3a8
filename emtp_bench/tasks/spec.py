"""The structured task: one object that says its sentence and builds its goal conditions.

A :class:`TaskSpec` names the task type, the action, the object type(s), the implicit
receptacle (never said) and, for Type III, the explicit put receptacle. From it come

* :meth:`TaskSpec.template_sentence` - the template instruction,
* :meth:`TaskSpec.goal` / :meth:`TaskSpec.lenient_goal` - the simulator's goal conditions,
* :meth:`TaskSpec.decomposition` - the ground-truth sub-tasks and their precedence DAG.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from emtp_bench.records.task import TASK_TYPES
from emtp_bench.sim.goals import Clause, Goal

TIDY_OBJECTS = (3, 5)  # Type IV names 3 to 5 object types
PROCESS_ACTIONS = ("heat", "cool", "clean")
PLACE_ACTIONS = ("put", "throw")
BLANK = "blank"

#: nouns for types whose split CamelCase reads badly
NOUN_OVERRIDES = {
    "CounterTop": "countertop",
    "SinkBasin": "sink",
    "BathtubBasin": "bathtub",
    "TVStand": "TV stand",
    "CD": "CD",
    "GarbageCan": "garbage can",
    "Glassbottle": "glass bottle",
    "StoveBurner": "stove burner",
    "RemoteControl": "remote control",
    "CellPhone": "cell phone",
}


#: Receptacle types one puts things *in*; every other receptacle takes things *on*. The one
#: definition of a receptacle's preposition, used by templates and paraphrases alike. Where
#: people's usage is measurable it follows ALFRED's train descriptions ("in/into/inside" vs
#: "on/onto/on top of" before the receptacle's name, task and step descriptions): Pan in 709
#: / on 147, Pot 333 / 19, Bowl 594 / 20, Box 489 / 7, Drawer 1263 / 67, Safe 144 / 1, sink
#: 6523 / 271, tub 955 / 50; Dresser on 998 / in 41 (its drawers are Drawer objects), so it
#: is a surface. Toaster (one use in ALFRED) and LaundryHamper (none) take "in" as English
#: does ("put the bread in the toaster").
CONTAINERS = frozenset(
    """Bathtub BathtubBasin Bowl Box Cabinet Cup Drawer Fridge GarbageCan LaundryHamper
    Microwave Mug Pan Pot Safe Sink SinkBasin Toaster""".split()
)


def preposition(receptacle_type: str) -> str:
    """'in' for :data:`CONTAINERS`, 'on' for surfaces (every other receptacle)."""
    return "in" if receptacle_type in CONTAINERS else "on"


def noun_of(object_type: str) -> str:
    """A lower-case English noun for an AI2-THOR type (``ButterKnife`` -> ``butter knife``)."""
    if object_type in NOUN_OVERRIDES:
        return NOUN_OVERRIDES[object_type]
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", object_type).lower()


@dataclass(frozen=True)
class SubTask:
    """A sub-task triple such as ``(find, Bread, blank)`` or ``(heat, Bread, Microwave)``."""

    verb: str
    object: str
    receptacle: str = BLANK

    def text(self) -> str:
        return f"{self.verb} {self.object} {self.receptacle}"


@dataclass(frozen=True)
class Decomposition:
    """Sub-tasks and precedence edges ``(a, b)``: sub-task ``a`` must finish before ``b``."""

    subtasks: tuple[SubTask, ...]
    edges: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class TaskSpec:
    """One task. ``receptacle`` is the reference answer of the implicit slot (the
    highest-graded acceptable type present); ``accepted`` every acceptable receptacle type
    present, with ``grades`` aligned (empty: ``receptacle`` alone, grade 1); the strict goal
    accepts them all. ``put_receptacle`` is the explicit receptacle of a Type III task's
    second action. ``lenient_receptacles[i]`` are the receptacle types the lenient goal
    also accepts for object i. Type IV ("tidy up") gives each object its own slot:
    ``object_receptacles[i]``, ``object_accepted[i]`` and ``object_grades[i]``."""

    task_type: str
    action: str
    objects: tuple[str, ...]
    receptacle: str
    put_receptacle: str | None = None
    lenient_receptacles: tuple[tuple[str, ...], ...] = field(default=())
    accepted: tuple[str, ...] = ()
    grades: tuple[float, ...] = ()
    object_receptacles: tuple[str, ...] = ()
    object_accepted: tuple[tuple[str, ...], ...] = ()
    object_grades: tuple[tuple[float, ...], ...] = ()

    @property
    def accepted_receptacles(self) -> tuple[str, ...]:
        """Every receptacle type the strict goal accepts for the implicit slot (Type IV: for
        any of its objects)."""
        if self.object_accepted:
            return tuple(dict.fromkeys(t for types in self.object_accepted for t in types))
        return self.accepted or (self.receptacle,)

    def accepted_for(self, var: int) -> tuple[str, ...]:
        """Receptacle types the strict goal accepts for object ``var``."""
        return self.object_accepted[var] if self.object_accepted else self.accepted_receptacles

    def grades_for(self, var: int) -> tuple[float, ...]:
        return self.object_grades[var] if self.object_grades else self.grades

    def reference_for(self, var: int) -> str:
        """The reference answer (a label) of object ``var``'s slot."""
        return self.object_receptacles[var] if self.object_receptacles else self.receptacle

    def __post_init__(self) -> None:
        if self.task_type not in TASK_TYPES:
            raise ValueError(f"task type must be one of {TASK_TYPES}, got {self.task_type!r}")
        if self.task_type == "IV":
            low, high = TIDY_OBJECTS
            if not low <= len(self.objects) <= high or self.action != "put":
                raise ValueError(f"Type IV puts {low} to {high} object types away")
            if len(set(self.objects)) != len(self.objects):
                raise ValueError("Type IV names each object type once")
            return
        expected = 2 if self.task_type == "II" else 1
        if len(self.objects) != expected:
            raise ValueError(f"Type {self.task_type} needs {expected} object type(s)")
        if self.task_type == "III" and (
            self.action not in PROCESS_ACTIONS or not self.put_receptacle
        ):
            raise ValueError("Type III needs heat/cool/clean and an explicit put receptacle")

    # language ------------------------------------------------------------------------------
    def template_sentence(self, scene_types: frozenset[str] | None = None) -> str:
        """The canonical template: "Heat the bread.", "Put the book and the pen away." ...

        With ``scene_types`` (every type in the task's scene), each noun names exactly one
        type there ("the hand towel" where a Towel is present too)."""
        from emtp_bench.tasks.language.naming import unambiguous_noun

        def noun(t: str) -> str:
            return unambiguous_noun(t, scene_types)

        nouns = [f"the {noun(o)}" for o in self.objects]
        if self.task_type == "IV":
            return f"Tidy up: put {', '.join(nouns[:-1])} and {nouns[-1]} away."
        things = " and ".join(nouns)
        if self.action == "put":
            sentence = f"Put {things} away"
        elif self.action == "throw":
            sentence = f"Throw away {things}"
        else:
            sentence = f"{self.action.capitalize()} {things}"
        if self.task_type == "III":
            prep = preposition(self.put_receptacle)
            sentence += f" and put it {prep} the {noun(self.put_receptacle)}"
        return sentence + "."

    # goals ---------------------------------------------------------------------------------
    def _goal(
        self,
        per_object: tuple[tuple[str, ...], ...],
        grades: tuple[tuple[float, ...], ...] | None = None,
    ) -> Goal:
        clauses = []
        for var, obj in enumerate(self.objects):
            receptacles = per_object[var]
            graded = grades[var] if grades is not None else ()
            if self.action in PROCESS_ACTIONS:
                clauses.append(Clause(var, "processed", obj, receptacles, self.action, graded))
            else:
                clauses.append(Clause(var, "placed", obj, receptacles, None, graded))
        after: tuple[tuple[int, int], ...] = ()
        if self.task_type == "III":
            clauses.append(Clause(0, "placed", self.objects[0], (self.put_receptacle,)))
            after = ((0, 1),)
        return Goal(tuple(clauses), after)

    def goal(self) -> Goal:
        """Strict goal: every accepted receptacle type, each with its grade."""
        n = range(len(self.objects))
        return self._goal(
            tuple(self.accepted_for(v) for v in n), tuple(self.grades_for(v) for v in n)
        )

    def lenient_goal(self) -> Goal:
        """Lenient goal: for each object, the accepted types plus ``lenient_receptacles[i]``
        (the explicit put receptacle of Type III stays strict)."""
        per_object = []
        for var in range(len(self.objects)):
            listed = self.lenient_receptacles[var] if var < len(self.lenient_receptacles) else ()
            per_object.append(tuple(dict.fromkeys((*self.accepted_for(var), *listed))))
        return self._goal(tuple(per_object))

    # decomposition -------------------------------------------------------------------------
    def decomposition(self) -> Decomposition:
        """find -> pick -> act for each object; Type III adds a put after the processing."""
        subtasks: list[SubTask] = []
        edges: list[tuple[int, int]] = []
        verb = "put" if self.action in PLACE_ACTIONS else self.action
        for var, obj in enumerate(self.objects):
            base = len(subtasks)
            subtasks += [
                SubTask("find", obj),
                SubTask("pick", obj),
                SubTask(verb, obj, self.reference_for(var)),
            ]
            edges += [(base, base + 1), (base + 1, base + 2)]
            if self.task_type == "III":
                subtasks.append(SubTask("put", obj, self.put_receptacle))
                edges.append((base + 2, base + 3))
        return Decomposition(tuple(subtasks), tuple(edges))
