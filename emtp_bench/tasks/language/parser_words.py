"""Word lists the parser reads beyond :mod:`.vocab`, each with its source.

Sources: "alfred" for what ALFRED's train task descriptions say (the bundled lexicon's
counts, or counts of the train descriptions of heat/cool/clean/place trajectories against
their ``pddl_params``); "wordnet" for a lemma of the Princeton WordNet 3.0 synset named.
The paraphraser never says these words: they widen what the parser reads, not what the
benchmark writes.
"""

from __future__ import annotations

#: Names of receptacle types the lexicon lacks: phrase -> (type, source).
EXTRA_NAMES: dict[str, tuple[str, str]] = {
    "bureau": ("Dresser", "wordnet: bureau.n.01 'furniture with drawers for keeping clothes'"),
    "chest of drawers": ("Dresser", "wordnet: bureau.n.01"),
    "gas cooker": ("StoveBurner", "wordnet: gas_range.n.01 (gas range, gas stove, gas cooker)"),
    "gas stove": ("StoveBurner", "wordnet: gas_range.n.01"),
    "gas range": ("StoveBurner", "wordnet: gas_range.n.01"),
    "cooktop": ("StoveBurner", "wordnet: stovetop.n.01 (stovetop, cooktop)"),
    "loveseat": ("Sofa", "wordnet: love_seat.n.01 'small sofa that seats two people'"),
    "love seat": ("Sofa", "wordnet: love_seat.n.01"),
    "footrest": ("Ottoman", "wordnet: footstool.n.01 (footstool, footrest, ottoman, tuffet)"),
    "leg rest": ("Ottoman", "wordnet: legrest.n.01 'a rest for the legs'"),
    "toilet roll hanger": ("ToiletPaperHanger", "alfred: 2 train descriptions, both the hanger"),
    "toilet paper hook": ("ToiletPaperHanger", "alfred: 2 train descriptions, both the hanger"),
    "stove top": ("StoveBurner", "alfred: 21 train descriptions, 18 in StoveBurner trajectories"),
}

#: Verb phrases beyond vocab's: phrase -> (action, source).
EXTRA_VERBS: dict[str, tuple[str, str]] = {
    "recycle": ("throw", "alfred: 15 train descriptions, 14 in GarbageCan trajectories"),
}

#: "move the pen from one desk to the other": the destination is the source's type
OTHER_WORDS = frozenset(("other", "another"))

#: Verbs that mean put with a destination (as vocab.CARRY_VERBS): lemma -> source.
EXTRA_CARRY_VERBS: dict[str, str] = {
    "stand": "wordnet: stand.v.02 'put into an upright position'",
    "rest": "wordnet: rest.v.05 'put something in a resting position'",
    "secure": "alfred: 3 train descriptions ('secure a phone inside a safe'), all put",
    "load": "wordnet: load.v.01 'fill or place a load on'",
    "deposit": "wordnet: deposit.v.02 'put, fix, force, or implant'",
    "serve": "wordnet: serve.v.06 'provide (usually but not necessarily food)'",
}

#: State words beyond vocab's: word -> (action, source).
EXTRA_STATES: dict[str, tuple[str, str]] = {
    "filled": ("clean", "alfred: 35 train descriptions say 'filled', all in clean trajectories"),
    "sanitized": ("clean", "wordnet: sanitize.v.01 (participle)"),
    "scoured": ("clean", "wordnet: scour.v.02 (participle)"),
}

#: "a bowl of water", "a mug full of water": a vessel holding water was filled at the sink,
#: which in ALFRED is cleaning it (47 train descriptions say "<vessel> (full) of water", all
#: in clean trajectories).
WATER_WORDS = frozenset(("water",))

#: Where a thing put next to a fixture goes when no destination is named ("put the knife
#: by the sink"): the surface around it. alfred: train descriptions whose only place is a
#: relative phrase (next to, by, beside, near, in front of, behind, left/right of) naming
#: the fixture, against the trajectory's receptacle: sink 59 of 73 CounterTop, toaster 23
#: of 23, coffee machine 19 of 19. Others (the microwave, the stove, the toilet) split.
RELATIVE_SURFACES: dict[str, str] = {
    "SinkBasin": "CounterTop",
    "Sink": "CounterTop",
    "Toaster": "CounterTop",
    "CoffeeMachine": "CounterTop",
}

#: Prepositions and adverbs that place a thing relative to another without naming where it
#: goes ("next to the sink", "by the stove", "in front of the toaster").
RELATIVE_WORDS = frozenset("next by beside near behind close besides alongside left right".split())

#: Rooms, building parts and ordinals ("on the second from the bottom shelf"): never a
#: destination of a put, whatever the lexicon aligned them with ("the garbage can on the
#: floor" is the garbage can; "floor" was mined for the Safe that stands on it).
NOT_PLACES = frozenset(
    "floor ground room kitchen bathroom bedroom wall house one first second third last".split()
)

#: Heads that name a part of the thing their modifier names ("the desk top", "the counter
#: space", "the toilet tank", "the cabinet door", "the stove top"): the modifier names the
#: receptacle when the whole phrase is no name.
PART_HEADS = frozenset(
    """top side section space area surface door tank base ledge location spot edge corner
    part cubby compartment lid cover seat front back bottom middle end""".split()
)
