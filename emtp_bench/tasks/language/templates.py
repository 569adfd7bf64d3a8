"""Instruction templates: imperative sentences with named slots, per task type and action.

Slots (filled by the paraphraser, see :data:`SLOTS`):

=================  ===================================================================
``{verb}``         the action's verb phrase (heat: "heat", "warm up"; put: "put away",
                   "store"; throw: "throw away", "trash")
``{object}``       the (first) object's noun phrase with its article ("the bread", "an apple")
``{object2}``      Type II's second object ("the tomato")
``{put_verb}``     Type III's explicit put ("put", "place", "set down")
``{prep}``         the preposition of the put receptacle ("in" the fridge, "on" the counter)
``{put_receptacle}`` Type III's explicit receptacle ("the countertop", "a counter")
``{objects}``      Type IV's list of 3 to 5 noun phrases ("the book, the mug and the pen")
=================  ===================================================================

The implicit receptacle of the first action is never a slot: no template can say it (nor,
in Type IV, the receptacle of any object). Type III templates repeat the object; the
paraphraser may turn a repetition into "it". Type IV templates may say "tidy up" or
"clean up" themselves, with or without a {verb}.
"""

from __future__ import annotations

import string
from collections.abc import Mapping
from dataclasses import dataclass

from emtp_bench.errors import EmtpError

SLOTS: tuple[str, ...] = (
    "verb",
    "object",
    "object2",
    "put_verb",
    "prep",
    "put_receptacle",
    "objects",
)
TASK_TYPES = ("I", "II", "III", "IV")
ACTIONS_BY_TYPE: dict[str, tuple[str, ...]] = {
    "I": ("heat", "cool", "clean", "put", "throw"),
    "II": ("heat", "cool", "clean", "put", "throw"),
    "III": ("heat", "cool", "clean"),
    "IV": ("put",),
}
#: Slots a template of each type must use.
REQUIRED_SLOTS: dict[str, frozenset[str]] = {
    "I": frozenset({"verb", "object"}),
    "II": frozenset({"verb", "object", "object2"}),
    "III": frozenset({"verb", "object", "put_verb", "prep", "put_receptacle"}),
    "IV": frozenset({"objects"}),
}


class TemplateError(EmtpError):
    """A template names an unknown slot, lacks a required one, or a value is missing."""


def template_slots(text: str) -> tuple[str, ...]:
    """The slot names of a template text, in order of first use."""
    try:
        fields = [name for _lit, name, _spec, _conv in string.Formatter().parse(text) if name]
    except ValueError as exc:
        raise TemplateError(f"template {text!r} is malformed: {exc}") from None
    return tuple(dict.fromkeys(fields))


@dataclass(frozen=True)
class Template:
    """One template; construction checks its slots."""

    id: str
    task_type: str
    action: str
    text: str

    def __post_init__(self) -> None:
        if self.task_type not in TASK_TYPES:
            raise TemplateError(
                f"template {self.id}: task type must be one of {', '.join(TASK_TYPES)}, "
                f"got {self.task_type!r}"
            )
        if self.action not in ACTIONS_BY_TYPE[self.task_type]:
            raise TemplateError(
                f"template {self.id}: Type {self.task_type} has no action {self.action!r} "
                f"(known: {', '.join(ACTIONS_BY_TYPE[self.task_type])})"
            )
        for slot in template_slots(self.text):
            if slot not in SLOTS:
                raise TemplateError(
                    f"template {self.id}: unknown slot {{{slot}}} in {self.text!r}; "
                    f"known slots: {', '.join('{' + s + '}' for s in SLOTS)}"
                )
        missing = REQUIRED_SLOTS[self.task_type] - set(self.slots)
        if missing:
            raise TemplateError(
                f"template {self.id}: a Type {self.task_type} template needs the slots "
                f"{', '.join('{' + s + '}' for s in sorted(missing))}"
            )

    @property
    def slots(self) -> tuple[str, ...]:
        return template_slots(self.text)

    def render(self, values: Mapping[str, str]) -> str:
        """The sentence with every slot filled, capitalised."""
        missing = [s for s in self.slots if s not in values]
        if missing:
            raise TemplateError(
                f"template {self.id}: no value for {', '.join('{' + s + '}' for s in missing)}"
            )
        sentence = self.text.format(**{s: values[s] for s in self.slots})
        return sentence[:1].upper() + sentence[1:]


_PROCESS_I = (
    "{verb} {object}.",
    "Find {object} and {verb} it.",
    "Pick up {object} and {verb} it.",
    "{verb} {object} for me.",
    "Grab {object} and {verb} it.",
    "Take {object} and {verb} it.",
    "Go get {object} and {verb} it.",
    "Locate {object}, then {verb} it.",
    "Get {object} and {verb} it.",
    "Fetch {object}, then {verb} it.",
    "Go find {object} and {verb} it.",
)
_PLACE_I = (
    "{verb} {object}.",
    "Find {object} and {verb} it.",
    "Pick up {object} and {verb} it.",
    "Go and {verb} {object}.",
    "Grab {object} and {verb} it.",
    "Take {object} and {verb} it.",
    "Locate {object}, then {verb} it.",
    "Get {object} and {verb} it.",
    "Fetch {object}, then {verb} it.",
    "Go find {object} and {verb} it.",
)
_ANY_II = (
    "{verb} {object} and {object2}.",
    "{verb} both {object} and {object2}.",
    "Find {object} and {object2} and {verb} them.",
    "{verb} {object} and {verb} {object2}.",
    "Grab {object} and {object2} and {verb} them.",
    "Pick up {object} and {object2}, then {verb} them.",
    "{verb} {object} as well as {object2}.",
    "Get {object} and {object2}, then {verb} them.",
    "Fetch {object} and {object2} and {verb} them.",
    "Go get {object} and {object2} and {verb} them.",
    "Find both {object} and {object2}, then {verb} them.",
)
_PROCESS_III = (
    "{verb} {object} and {put_verb} {object} {prep} {put_receptacle}.",
    "{verb} {object} and then {put_verb} {object} {prep} {put_receptacle}.",
    "{verb} {object}, then {put_verb} {object} {prep} {put_receptacle}.",
    "Pick up {object}, {verb} {object} and {put_verb} {object} {prep} {put_receptacle}.",
    "Grab {object}, {verb} {object}, and {put_verb} {object} {prep} {put_receptacle}.",
    "Take {object}, {verb} {object}, then {put_verb} {object} {prep} {put_receptacle}.",
    "Find {object} and {verb} {object}; then {put_verb} {object} {prep} {put_receptacle}.",
    "Get {object}, {verb} {object}, and {put_verb} {object} {prep} {put_receptacle}.",
    "Go find {object}, {verb} {object} and {put_verb} {object} {prep} {put_receptacle}.",
    "{verb} {object}. Then {put_verb} {object} {prep} {put_receptacle}.",
    "{verb} {object} and afterwards {put_verb} {object} {prep} {put_receptacle}.",
    "Go get {object}, {verb} {object}, then {put_verb} {object} {prep} {put_receptacle}.",
    "Find {object}, {verb} {object} and {put_verb} {object} {prep} {put_receptacle}.",
)

_TIDY_IV = (
    "Tidy up: {verb} {objects}.",
    "{verb} {objects}.",
    "Tidy up {objects}.",
    "Clean up {objects}.",
    "Tidy up and {verb} {objects}.",
    "Find {objects} and {verb} them.",
    "Pick up {objects} and {verb} them.",
    "Collect {objects} and {verb} them.",
    "Get {objects} and {verb} them.",
    "Straighten up: {verb} {objects}.",
)


def _build() -> dict[tuple[str, str], tuple[Template, ...]]:
    table: dict[tuple[str, str], tuple[Template, ...]] = {}
    for task_type, actions in ACTIONS_BY_TYPE.items():
        for action in actions:
            if task_type == "I":
                texts = _PLACE_I if action in ("put", "throw") else _PROCESS_I
            elif task_type == "II":
                texts = _ANY_II
            elif task_type == "IV":
                texts = _TIDY_IV
            else:
                texts = _PROCESS_III
            table[(task_type, action)] = tuple(
                Template(f"{task_type}-{action}-{i}", task_type, action, text)
                for i, text in enumerate(texts, start=1)
            )
    return table


TEMPLATES: dict[tuple[str, str], tuple[Template, ...]] = _build()


def templates_for(task_type: str, action: str) -> tuple[Template, ...]:
    """The templates of a task type and action."""
    try:
        return TEMPLATES[(task_type, action)]
    except KeyError:
        known = ", ".join(f"{t}/{a}" for t, a in TEMPLATES)
        raise TemplateError(
            f"no templates for Type {task_type} {action!r}; known: {known}"
        ) from None
