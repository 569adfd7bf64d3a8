"""Closed word lists of the instruction language, and verb inflection.

The mined lexicon (:meth:`KnowledgeBase.words_for`) attributes to each action every verb
people used while doing it, step verbs included: for ``heat`` it lists *heat*, *cook* and
*microwave*, but also *open*, *take out* and *turn on*. The lists here say which verb
phrases *denote* an action; the lexicon says which of them people actually use, and how
often. Paraphrases use only phrases that are on both; the parser knows every phrase listed.
"""

from __future__ import annotations

from emtp_bench.tasks.spec import preposition

#: Verb phrases (lemma plus particles) that name each action.
ACTION_VERBS: dict[str, tuple[str, ...]] = {
    "heat": (
        "heat",
        "heat up",
        "warm",
        "warm up",
        "cook",
        "microwave",
        "reheat",
        "nuke",
        "bake",
    ),
    "cool": (
        "cool",
        "cool down",
        "cool off",
        "chill",
        "refrigerate",
        "freeze",
    ),
    "clean": (
        "clean",
        "clean off",
        "wash",
        "wash off",
        "wash up",
        "rinse",
        "rinse off",
        "rinse out",
        "scrub",
        "wipe",
        "wipe down",
        "soak",
        "cleanse",
        "sanitize",
    ),
    "put": (
        "put",
        "put down",
        "put away",
        "put back",
        "place",
        "place down",
        "set",
        "set down",
        "lay",
        "lay down",
        "store",
        "stow",
        "tidy",
        "tidy up",
        "tidy away",
        "position",
    ),
    "throw": (
        "throw",
        "throw away",
        "throw out",
        "trash",
        "discard",
        "dispose",
        "toss",
        "toss out",
        "chuck",
        "chuck out",
        "bin",
        "junk",
    ),
}

#: Verb and state synonyms the parser reads beyond :data:`ACTION_VERBS` and
#: :data:`STATE_ADJECTIVES`, each with its source: "alfred" for a phrase that ALFRED's
#: train descriptions use for the action (the bundled lexicon's count and share of the
#: phrase's uses that fall in that action's trajectories; ``tests/test_parser_constructions.py``
#: checks them against the lexicon), "wordnet" for a lemma of the WordNet 3.0 synset named
#: (Princeton WordNet, the verb or adjective sense given). A paraphrase never says them
#: unless the lexicon attests them for the action (:meth:`LanguageLexicon.verbs`).
VERB_SYNONYMS: dict[str, tuple[str, str]] = {
    "fill": ("clean", "alfred: 199 uses, 91 % in clean trajectories (filling at the sink)"),
    "fill up": ("clean", "alfred: 23 uses, 100 % clean"),
    "wet": ("clean", "alfred: 40 uses, 100 % clean"),
    "shelve": ("put", "alfred: 17 uses, 71 % put"),
    "hang": ("put", "wordnet: hang.v.01 'cause to be hanging or suspended'"),
    "hang up": ("put", "wordnet: hang.v.01"),
    "stash": ("put", "wordnet: stash.v.01 'save up as for future use'"),
    "get rid": ("throw", "wordnet: get_rid_of.v.01 / dispose.v.01 ('get rid of')"),
    "dispose of": ("throw", "wordnet: dispose.v.01 'throw or cast away'"),
    "toss away": ("throw", "wordnet: discard.v.01 (discard, toss, toss out, toss away ...)"),
    "cast away": ("throw", "wordnet: discard.v.01"),
    "toast": ("heat", "wordnet: toast.v.03 'make brown and crisp by heating'"),
    "defrost": ("heat", "wordnet: dethaw.v.01 (thaw, unfreeze, defrost)"),
    "ice": ("cool", "wordnet: ice.v.02 'put ice on or put on ice'"),
    "launder": ("clean", "wordnet: launder.v.02 'cleanse with a cleaning agent'"),
    "scour": ("clean", "wordnet: scour.v.02 'rub hard or scrub'"),
}

#: State words beyond :data:`STATE_ADJECTIVES`, with their source (as above).
STATE_SYNONYMS: dict[str, tuple[str, str]] = {
    "steaming": ("heat", "wordnet: steaming.s.01 'hot enough to produce steam'"),
    "toasted": ("heat", "wordnet: toast.v.03 (participle)"),
    "lukewarm": ("heat", "wordnet: lukewarm.s.02 'moderately warm'"),
    "chilly": ("cool", "wordnet: chilly.s.01 'uncomfortably cool'"),
    "iced": ("cool", "wordnet: ice.v.02 (participle)"),
    "frosty": ("cool", "wordnet: frosty.s.02 'cold enough for frost'"),
    "spotless": ("clean", "wordnet: spotless.s.01 'completely neat and clean'"),
    "rinsed off": ("clean", "alfred: rinse off, 212 uses, 98 % clean (participle)"),
    "soapy": ("clean", "wordnet: soapy.a.01 'containing or covered with soap'"),
}

#: Verbs that name an appliance ("microwave the bread"): a paraphrase never uses them, as
#: they would name the implicit receptacle (which masking may remove from the scene).
APPLIANCE_VERBS = frozenset(("microwave", "nuke", "refrigerate", "bake", "toast"))

#: Verb phrases that mean put when they govern a list of 3 to 5 object types ("clean up
#: the book, the mug and the pen" is a tidy-up); with one or two objects they keep their
#: action ("clean up a rag" washes it, as in ALFRED's descriptions).
TIDY_PHRASES = frozenset(("clean up",))

#: Verbs that mean put only with a destination ("move the pen to the desk") or "away".
#: "gather" is ALFRED's (22 uses in the bundled lexicon, all in put trajectories);
#: "organize" and "arrange" are WordNet's (arrange.v.01 'put into a proper or systematic
#: order'), "hang" as VERB_SYNONYMS says.
CARRY_VERBS = frozenset(
    """move bring carry take transfer return get leave drop relocate deliver gather organize
    organise arrange""".split()
)

#: Put phrases for a put task with an implicit receptacle (Type I/II "put ... away").
PUT_AWAY_VERBS: tuple[str, ...] = ("put away", "store", "put back", "tidy away", "stow")

#: Put phrases for the explicit put of a Type III task ("... and put it on the counter").
PLACE_VERBS: tuple[str, ...] = (
    "put",
    "place",
    "set",
    "put down",
    "place down",
    "set down",
    "move",
    "drop",
    "bring",
)

#: Throw phrases complete on their own ("throw away the apple", not "throw the apple").
THROW_VERBS: tuple[str, ...] = (
    "throw away",
    "throw out",
    "trash",
    "discard",
    "toss out",
    "chuck out",
)

#: Adjectives that say an object has undergone an action ("a cold apple").
STATE_ADJECTIVES: dict[str, str] = {
    "hot": "heat",
    "warm": "heat",
    "warmed": "heat",
    "heated": "heat",
    "cooked": "heat",
    "microwaved": "heat",
    "cold": "cool",
    "cool": "cool",
    "cooled": "cool",
    "chilled": "cool",
    "frozen": "cool",
    "refrigerated": "cool",
    "icy": "cool",
    "clean": "clean",
    "cleaned": "clean",
    "washed": "clean",
    "rinsed": "clean",
    "wet": "clean",
    "scrubbed": "clean",
}

#: Prepositions introducing a destination.
DESTINATION_PREPS = frozenset("in on into onto inside to atop within upon at".split())

#: Prepositions a receptacle can follow without being the destination ("from the shelf").
NON_DESTINATION_PREPS = frozenset(
    "from off out of with by near beside behind next between for under beneath above".split()
)

#: Nouns naming a portion; the object is their "of" complement ("a slice of bread").
PIECE_WORDS = frozenset(
    "slice piece half wedge chunk bit loaf head bar set pair bunch roll section lump".split()
)

#: Nouns naming a part of a place; the receptacle is their "of" complement.
SPATIAL_WORDS = frozenset(
    """front right left side top bottom edge corner middle back end inside outside part spot
    place area surface center centre""".split()
)

#: Number words that multiply an object mention ("two apples", "both pans").
NUMBER_WORDS: dict[str, int] = {"two": 2, "both": 2, "2": 2, "three": 3, "3": 3, "pair": 2}

#: Lexicon phrases never used as a paraphrase noun: partitives, mass nouns and places that
#: the mining aligned with a type ("rinse it in the water" -> SinkBasin).
NOT_A_NAME = (
    PIECE_WORDS
    | SPATIAL_WORDS
    | frozenset(
        "water heat bathroom kitchen floor object lid tube unit control watering thing".split()
    )
)

#: Words that name every kind of a class of types: "the table" may be any table, "the
#: towel" a bath towel or a hand towel. With the lexicon (see :mod:`.naming`) they say which
#: types a phrase can name.
CLASS_WORDS: dict[str, frozenset[str]] = {
    word: frozenset(types.split())
    for word, types in {
        "table": "DiningTable SideTable CoffeeTable",
        "towel": "Towel HandTowel",
        "chair": "Chair ArmChair",
        "seat": "Chair ArmChair Sofa Stool Ottoman",
        "stool": "Stool Footstool Ottoman",
        "knife": "Knife ButterKnife",
        "shaker": "SaltShaker PepperShaker",
        "bottle": "Bottle Glassbottle SoapBottle SprayBottle WineBottle",
        "cup": "Cup Mug",
        "spoon": "Spoon Ladle",
        "box": "Box TissueBox",
        "stand": "SideTable TVStand",
        "lamp": "DeskLamp FloorLamp",
        "holder": "TowelHolder HandTowelHolder ToiletPaperHanger",
        "dispenser": "SoapBottle ToiletPaperHanger",
        "paper": "Newspaper ToiletPaper PaperTowelRoll",
        "bed": "Bed DogBed",
        "computer": "Laptop Desktop",
        "can": "GarbageCan WateringCan",
        "curtain": "Curtains ShowerCurtain",
        "decor": "RoomDecor TableTopDecor",
    }.items()
}

#: Lexicon rows that do not make a phrase a name of the type: a part of a whole (the
#: fridge's shelves, a sofa's cushions), a neighbour ("the counter by the toaster") or the
#: annotators' confusion of two look-alikes ("salt shaker" said for a PepperShaker).
NOT_NAMES_OF: frozenset[tuple[str, str]] = frozenset(
    (
        ("shelf", "Fridge"),
        ("toaster", "CounterTop"),
        ("rack", "Fridge"),
        ("cushion", "Sofa"),
        ("cushion", "ArmChair"),
        ("salt shaker", "PepperShaker"),
        ("salt", "PepperShaker"),
    )
)

#: Lexicon phrases that name another thing than the type: never a paraphrase noun.
WRONG_NAMES: dict[str, frozenset[str]] = {
    object_type: frozenset(phrases)
    for object_type, phrases in {
        "Lettuce": ("cabbage",),
        "KeyChain": ("chain",),
        "Cup": ("wine glass",),
        "WineBottle": ("wine",),
        "Dresser": ("tv stand", "television stand"),
        "Cart": ("metal shelf",),
        "Toilet": ("tank lid",),
        "Kettle": ("tea pot", "teapot"),
        "Candle": ("candlestick", "candle stick"),
        "Ladle": ("scoop",),
        "DiningTable": ("kitchen island",),
        "ToiletPaper": ("paper tube",),
        "SoapBottle": ("lotion bottle",),
        "Shelf": ("bench",),
    }.items()
}

#: Specific names for types whose own name is a class word ("the kitchen knife" where a
#: butter knife lies too); the parser reads them as the type.
ALTERNATE_NAMES: dict[str, tuple[str, ...]] = {
    "Knife": ("kitchen knife",),
    "Towel": ("bath towel",),
    "Spoon": ("teaspoon",),
    "Box": ("cardboard box",),
    "Vase": ("flower vase",),
    "Pan": ("frying pan",),
}

#: Names people use for a type that the paraphrase pools' thresholds leave out (used 5 to 9
#: times in ALFRED's train descriptions, or in 1-2 % of the type's mentions): checked by hand
#: to name the type itself. The lexicon's other rows of that size name another thing
#: ("magazine", "tissue", "oven"), a part ("faucet", "tank") or a look ("metal knife").
ATTESTED_NAMES: dict[str, tuple[str, ...]] = {
    "CellPhone": ("cellphone",),
    "Cloth": ("washcloth",),
    "CD": ("disk",),
    "Pan": ("fry pan",),
    "PepperShaker": ("pepper grinder",),
    "Statue": ("sculpture",),
    "GarbageCan": ("trashcan",),
    "SideTable": ("bedside table",),
    "CoffeeTable": ("center table",),
    "Desk": ("computer desk",),
    "Shelf": ("book shelf",),
    "SinkBasin": ("kitchen sink",),
    "Ottoman": ("foot rest",),
}
ATTESTED_MIN_COUNT = 5

#: Mass nouns: said with "the", never "a"/"an" ("a bread", "a trash" are wrong).
DEFINITE_ONLY = frozenset("bread lettuce soap salt trash garbage wine cabbage".split()) | {
    "toilet paper",
    "aluminum foil",
}

#: Food: what one cooks.
FOOD = frozenset("Apple Bread Egg Lettuce Potato Tomato".split())
#: Things one rinses out or soaks: vessels and cloths.
VESSELS = frozenset("Bowl Cup Mug Pan Pot Kettle WineBottle Glassbottle Vase".split())
CLOTHS = frozenset("Cloth DishSponge HandTowel Towel".split())
DISHES = frozenset("Bowl Cup Mug Pan Plate Pot Kettle".split())

#: Verb phrases that fit only some objects ("cook the cup" is no way to ask to heat a cup);
#: a phrase not listed fits every object its action applies to.
VERB_OBJECTS: dict[str, frozenset[str]] = {
    "cook": FOOD,
    "bake": FOOD,
    "rinse out": VESSELS | CLOTHS,
    "soak": CLOTHS | DISHES,
}


def verb_fits(phrase: str, object_type: str) -> bool:
    """Whether a verb phrase fits an object type (``cook`` fits food only)."""
    allowed = VERB_OBJECTS.get(phrase)
    return allowed is None or object_type in allowed


_IRREGULAR_PARTICIPLES = {
    "put": "put",
    "set": "set",
    "throw": "thrown",
    "lay": "laid",
    "leave": "left",
    "bring": "brought",
    "take": "taken",
    "freeze": "frozen",
    "get": "gotten",
    "bin": "binned",
    "scrub": "scrubbed",
    "drop": "dropped",
    "chuck": "chucked",
}


def participle(phrase: str) -> str:
    """The past participle of a verb phrase: ``warm up`` -> ``warmed up``."""
    head, _, rest = phrase.partition(" ")
    if head in _IRREGULAR_PARTICIPLES:
        form = _IRREGULAR_PARTICIPLES[head]
    elif head.endswith("e"):
        form = head + "d"
    elif head.endswith("y") and len(head) > 1 and head[-2] not in "aeiou":
        form = head[:-1] + "ied"
    else:
        form = head + "ed"
    return f"{form} {rest}".strip()


_DOUBLED = frozenset("put set bin drop scrub".split())  # final consonant doubled


def gerund(phrase: str) -> str:
    """The -ing form of a verb phrase: ``put away`` -> ``putting away``, ``store`` ->
    ``storing``."""
    head, _, rest = phrase.partition(" ")
    if head in _DOUBLED:
        form = head + head[-1] + "ing"
    elif head.endswith("e") and not head.endswith("ee"):
        form = head[:-1] + "ing"
    else:
        form = head + "ing"
    return f"{form} {rest}".strip()


def split_phrase(phrase: str) -> tuple[str, str]:
    """``(verb, particle)`` of a verb phrase: ``throw away`` -> ``("throw", "away")``."""
    head, _, rest = phrase.partition(" ")
    return head, rest


def preposition_for(receptacle: str) -> str:
    """``in`` for containers (``Fridge``), ``on`` for surfaces (``CounterTop``): the one
    definition, :func:`emtp_bench.tasks.spec.preposition`."""
    return preposition(receptacle)
