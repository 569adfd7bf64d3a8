"""Colours and object categories shared by the renderers."""

from __future__ import annotations

from matplotlib.colors import to_rgb

WALL_COLOUR = "#3d3d3d"
DOOR_COLOUR = "#8b4513"
TARGET_COLOUR = "#ffc300"
UNREACHABLE_COLOUR = "#c00000"
FURNITURE_SHADE = 0.78  # furniture cells: the room colour scaled by this factor

ROOM_PALETTE: tuple[str, ...] = (
    "#cfe6ff",
    "#ffe0bf",
    "#d3f0c8",
    "#f0d6f5",
    "#fff3a8",
    "#c9efec",
    "#f8d0d0",
    "#dedcf7",
)

AGENT_PALETTE: tuple[str, ...] = (
    "#e6194b",
    "#3cb44b",
    "#4363d8",
    "#f58231",
    "#911eb4",
    "#008080",
    "#f032e6",
    "#9a6324",
)

RECEPTACLE_CATEGORIES: dict[str, tuple[str, tuple[str, ...]]] = {
    "surface": (
        "#a0522d",
        (
            "CounterTop",
            "DiningTable",
            "CoffeeTable",
            "SideTable",
            "Desk",
            "TVStand",
            "Shelf",
            "ShelvingUnit",
        ),
    ),
    "seat / bed": (
        "#6b8e23",
        ("Bed", "Sofa", "ArmChair", "Chair", "Stool", "Ottoman", "DogBed", "Footstool"),
    ),
    "storage": ("#4682b4", ("Cabinet", "Drawer", "Dresser", "Safe", "LaundryHamper", "Cart")),
    "appliance": ("#b22222", ("Fridge", "Microwave", "StoveBurner", "CoffeeMachine", "Toaster")),
    "water": ("#1a9e96", ("Sink", "SinkBasin", "Bathtub", "BathtubBasin", "Toilet")),
    "other": ("#708090", ()),
}

PICKUPABLE_CATEGORIES: dict[str, tuple[str, tuple[str, ...]]] = {
    "food": ("#ff7f0e", ("Apple", "Bread", "Egg", "Lettuce", "Potato", "Tomato")),
    "kitchenware": (
        "#9467bd",
        (
            "Bowl",
            "Cup",
            "Mug",
            "Pan",
            "Plate",
            "Pot",
            "Kettle",
            "Fork",
            "Knife",
            "ButterKnife",
            "Spoon",
            "Spatula",
            "Ladle",
            "SaltShaker",
            "PepperShaker",
            "Bottle",
            "Glassbottle",
            "WineBottle",
            "AluminumFoil",
        ),
    ),
    "cleaning / toiletry": (
        "#17becf",
        (
            "DishSponge",
            "SoapBar",
            "SoapBottle",
            "SprayBottle",
            "ToiletPaper",
            "PaperTowelRoll",
            "Towel",
            "HandTowel",
            "Cloth",
            "Plunger",
            "ScrubBrush",
            "TissueBox",
        ),
    ),
    "electronics": (
        "#e377c2",
        ("AlarmClock", "CellPhone", "CD", "Laptop", "RemoteControl", "Watch"),
    ),
    "stationery": (
        "#c9b500",
        ("Book", "Newspaper", "Pen", "Pencil", "CreditCard", "KeyChain", "Box"),
    ),
    "decor / sport": (
        "#2ca02c",
        (
            "Candle",
            "Statue",
            "Vase",
            "TableTopDecor",
            "TeddyBear",
            "Pillow",
            "WateringCan",
            "BaseballBat",
            "BasketBall",
            "TennisRacket",
            "Dumbbell",
            "Boots",
        ),
    ),
    "other": ("#7f7f7f", ()),
}


def _index(table: dict[str, tuple[str, tuple[str, ...]]]) -> dict[str, str]:
    return {otype: category for category, (_c, types) in table.items() for otype in types}


_RECEPTACLE_INDEX = _index(RECEPTACLE_CATEGORIES)
_PICKUPABLE_INDEX = _index(PICKUPABLE_CATEGORIES)


def receptacle_category(otype: str) -> str:
    """The legend category of a non-pickupable object type."""
    return _RECEPTACLE_INDEX.get(otype, "other")


def pickupable_category(otype: str) -> str:
    """The legend category of a pickupable object type."""
    return _PICKUPABLE_INDEX.get(otype, "other")


def receptacle_colour(otype: str) -> str:
    return RECEPTACLE_CATEGORIES[receptacle_category(otype)][0]


def pickupable_colour(otype: str) -> str:
    return PICKUPABLE_CATEGORIES[pickupable_category(otype)][0]


def agent_colour(index: int) -> str:
    return AGENT_PALETTE[index % len(AGENT_PALETTE)]


def room_colour(position: int) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(navigable, furniture) RGB colours of the room drawn ``position``-th (0-based)."""
    nav = to_rgb(ROOM_PALETTE[position % len(ROOM_PALETTE)])
    furniture = tuple(c * FURNITURE_SHADE for c in nav)
    return nav, furniture  # type: ignore[return-value]


#: interaction kind -> (marker shape, legend text)
INTERACTION_MARKERS: dict[str, tuple[str, str]] = {
    "pick": ("^", "pick up"),
    "put": ("v", "put"),
    "process": ("D", "heat / cool / clean"),
}
