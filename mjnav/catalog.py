"""The world's vocabulary: the 120 scenes and their splits, the 22 target categories, and the
prefab catalogue.

Pure Python (no MuJoCo import): the layout stage plans with these footprints, and a test holds
every prefab in ``models/xml/`` to the size written here.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from dataclasses import dataclass

#: The 22 target categories of VTNet's detector, in the order of ``mjnav.CATEGORIES``
#: (docs/spec.md §2).
CATEGORIES: tuple[str, ...] = (
    "AlarmClock",
    "Book",
    "Bowl",
    "CellPhone",
    "Chair",
    "CoffeeMachine",
    "DeskLamp",
    "FloorLamp",
    "Fridge",
    "GarbageCan",
    "Kettle",
    "Laptop",
    "LightSwitch",
    "Microwave",
    "Pan",
    "Plate",
    "Pot",
    "RemoteControl",
    "Sink",
    "StoveBurner",
    "Television",
    "Toaster",
)
CATEGORY_INDEX: dict[str, int] = {c: i for i, c in enumerate(CATEGORIES)}

#: Scene kinds, in the order used for scene names and reports.
KINDS: tuple[str, ...] = ("kitchen", "living_room", "bedroom", "bathroom")

#: The kind of a multi-room house (``mjnav.layout.houses``): procedural only (``house_p42``),
#: drawn by the ``"houses"`` stream; not one of the catalogue's ``KINDS``.
HOUSE = "house"
#: ``scenes=`` value of the stream of procedural houses (docs/spec.md, "Houses").
HOUSES = "houses"
#: Seeds the fixed house sets skip: houses that fail the env's compiled check
#: (``World.problems``: house_p216's CellPhone_2 is visible from no reachable pose), found when
#: the sets' episode lists were generated (2026-12-22); the set takes the next seed instead.
HOUSE_SETS_EXCLUDED = frozenset({216})


def _house_seeds(start: int, count: int) -> tuple[int, ...]:
    """`count` seeds from `start` on, skipping ``HOUSE_SETS_EXCLUDED``."""
    seeds: list[int] = []
    seed = start
    while len(seeds) < count:
        if seed not in HOUSE_SETS_EXCLUDED:
            seeds.append(seed)
        seed += 1
    return tuple(seeds)


#: The fixed house sets (``scenes="houses:val"``, ``"houses:test"``): ``house_p{seed}`` for the
#: 200 seeds of each (val 0-199, test 200-400 without 216). The stream draws its houses from
#: ``HOUSE_STREAM_SEEDS`` only, so it never meets a fixed house (as the room stream never meets a
#: catalogue room).
HOUSE_SETS: dict[str, tuple[int, ...]] = {
    "val": _house_seeds(0, 200),
    "test": _house_seeds(200, 200),
}
HOUSE_STREAM_SEEDS = range(1000, 2**63)

#: Scenes of each kind, numbered 01..30, and the split each number range belongs to
#: (docs/spec.md §2).
SCENES_PER_KIND = 30
SPLIT_RANGES: dict[str, range] = {
    "train": range(1, 21),
    "val": range(21, 26),
    "test": range(26, 31),
}


#: ``scenes=`` value of the stream of procedural rooms of every kind (``procedural:KIND`` for
#: one kind): each reset draws a new room from its seed (docs/spec.md, "Procedural rooms").
PROCEDURAL = "procedural"
#: Seeds of procedural rooms: ``{kind}_p{seed}`` with 0 <= seed < 2**63.
PROCEDURAL_SEEDS = 2**63
_PROCEDURAL_NAME = re.compile(rf"^({'|'.join((*KINDS, HOUSE))})_p(0|[1-9][0-9]{{0,18}})$")


def procedural_name(kind: str, seed: int) -> str:
    """The name of procedural room ``seed`` of ``kind`` (``kitchen_p42``): a room planned from
    this name as a catalogue room is from its own, so never one of the 120. ``kind`` may also
    be ``HOUSE`` (``house_p42``).

    Raises:
        ValueError: unknown kind, or a seed outside [0, 2**63).
    """
    if kind not in KINDS and kind != HOUSE:
        raise ValueError(f"unknown scene kind {kind!r}; valid kinds: {list(KINDS)} and {HOUSE!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < PROCEDURAL_SEEDS:
        raise ValueError(f"a procedural room's seed is an int in [0, 2**63), got {seed!r}")
    return f"{kind}_p{seed}"


def is_procedural(name: str) -> bool:
    """Whether ``name`` names a procedural room (``kitchen_p42``)."""
    return (
        isinstance(name, str)
        and _PROCEDURAL_NAME.match(name) is not None
        and (int(name.rpartition("_p")[2]) < PROCEDURAL_SEEDS)
    )


def parse_procedural(name: str) -> tuple[str, int]:
    """Split ``kitchen_p42`` into ("kitchen", 42): the inverse of ``procedural_name``.

    Raises:
        ValueError: for a name that is not a procedural room's or house's.
    """
    if not is_procedural(name):
        raise ValueError(
            f"not a procedural room: {name!r}; procedural rooms are named '{{kind}}_p{{seed}}' "
            f"with kind in {[*KINDS, HOUSE]} and 0 <= seed < 2**63 (e.g. 'kitchen_p42')"
        )
    kind, _, seed = name.rpartition("_p")
    return kind, int(seed)


def kind_of(name: str) -> str:
    """The kind of a catalogue room (``kitchen_07``) or a procedural one (``kitchen_p42``).

    Raises:
        ValueError: for any other name, naming both forms.
    """
    if is_procedural(name):
        return parse_procedural(name)[0]
    try:
        return parse_name(name)[0]
    except ValueError:
        raise ValueError(
            f"unknown scene {name!r}: valid scene names are '{{kind}}_{{NN}}' with kind in "
            f"{list(KINDS)} and NN in 01..{SCENES_PER_KIND} (e.g. 'kitchen_07'), or "
            "'{kind}_p{seed}' for a procedural room, 0 <= seed < 2**63 (e.g. 'kitchen_p42'), "
            "or 'house_p{seed}' for a procedural house"
        ) from None


def stream_kinds(scenes: object) -> tuple[str, ...] | None:
    """The kinds of a procedural stream (``"procedural"``: all four, ``"procedural:bedroom"``:
    one; ``"houses"``: houses), or None when ``scenes`` names no stream.

    Raises:
        ValueError: ``procedural:`` with an unknown kind.
    """
    if scenes == HOUSES:
        return (HOUSE,)
    if not isinstance(scenes, str) or not scenes.startswith(PROCEDURAL):
        return None
    if scenes == PROCEDURAL:
        return KINDS
    head, sep, kind = scenes.partition(":")
    if head != PROCEDURAL or not sep or kind not in KINDS:
        raise ValueError(
            f"unknown scenes {scenes!r}: a procedural stream is 'procedural' (every kind) or "
            f"'procedural:KIND' with KIND in {list(KINDS)}"
        )
    return (kind,)


def parse_name(name: str) -> tuple[str, int]:
    """Split ``kitchen_07`` into ("kitchen", 7), raising ValueError for anything else."""
    kind, _, idx = name.rpartition("_") if isinstance(name, str) else ("", "", "")
    if (
        kind not in KINDS
        or not idx.isdigit()
        or len(idx) != 2
        or not 1 <= int(idx) <= SCENES_PER_KIND
    ):
        raise ValueError(
            f"unknown scene {name!r}: valid scene names are '{{kind}}_{{NN}}' with kind in "
            f"{list(KINDS)} and NN in 01..{SCENES_PER_KIND} (e.g. 'kitchen_07')"
        )
    return kind, int(idx)


def scene_names(split: str | None = None, kind: str | None = None) -> list[str]:
    """Scene names, optionally restricted to a split ("train", "val", "test") and/or a kind.

    Raises:
        ValueError: for an unknown split or kind.
    """
    if split is not None and split not in SPLIT_RANGES:
        raise ValueError(f"unknown split {split!r}; valid splits: {sorted(SPLIT_RANGES)}")
    if kind is not None and kind not in KINDS:
        raise ValueError(f"unknown scene kind {kind!r}; valid kinds: {list(KINDS)}")
    indices = SPLIT_RANGES[split] if split else range(1, SCENES_PER_KIND + 1)
    kinds = (kind,) if kind else KINDS
    return [f"{k}_{i:02d}" for k in kinds for i in indices]


def split_of(name: str) -> str:
    """The split ("train", "val" or "test") a scene belongs to."""
    _, index = parse_name(name)
    return next(s for s, r in SPLIT_RANGES.items() if index in r)


def house_names(split: str) -> list[str]:
    """The names of a fixed house set (``"val"``: ``house_p0`` .. ``house_p199``, ``"test"``:
    ``house_p200`` .. ``house_p400`` without ``house_p216``: ``HOUSE_SETS_EXCLUDED``).

    Raises:
        ValueError: for another split.
    """
    if split not in HOUSE_SETS:
        raise ValueError(f"unknown house set {split!r}; valid: {sorted(HOUSE_SETS)}")
    return [procedural_name(HOUSE, s) for s in HOUSE_SETS[split]]


def resolve_scenes(scenes: str | Sequence[str]) -> tuple[str, ...]:
    """Turn a split name, "all", one scene name, a house set (``"houses:val"``) or a list of
    names into a tuple of scene names.

    Raises:
        ValueError: for an unknown split, house set or scene name, or an empty list.
    """
    if isinstance(scenes, str):
        if scenes.startswith(HOUSES + ":"):
            return tuple(house_names(scenes.partition(":")[2]))
        if scenes in SPLIT_RANGES:
            return tuple(scene_names(scenes))
        if scenes == "all":
            return tuple(scene_names())
        if stream_kinds(scenes) is not None:
            raise ValueError(
                f"scenes {scenes!r} is a stream of procedural rooms or houses, not a list of "
                "names: ObjectNavConfig draws its rooms at reset"
            )
        if is_procedural(scenes):
            return (scenes,)
        try:
            parse_name(scenes)
        except ValueError as err:
            raise ValueError(
                f"unknown scenes {scenes!r}: give a split ({', '.join(SPLIT_RANGES)}, or 'all'), "
                "a scene name such as 'kitchen_01', 'kitchen_p42' (procedural) or 'house_p42', a "
                "list of scene names, 'houses:val' or 'houses:test' (the fixed house sets), or "
                "'procedural' / 'procedural:KIND' for a stream of new rooms, 'houses' for a "
                "stream of new houses"
            ) from err
        return (scenes,)
    out = tuple(scenes)
    if not out:
        raise ValueError("scenes must not be empty")
    for name in out:
        kind_of(name)
    return out


def scene_seed(name: str, attempt: int = 0) -> int:
    """Stable 64-bit seed of a scene's layout (independent of Python's hash randomisation)."""
    digest = hashlib.sha256(f"mjnav/{name}/{attempt}".encode()).digest()
    return int.from_bytes(digest[:8], "little")


#: Target categories per scene kind (docs/spec.md §2, the AI2-THOR ObjectNav split VTNet uses).
TARGETS_BY_KIND: dict[str, tuple[str, ...]] = {
    "kitchen": (
        "Pot",
        "Fridge",
        "CoffeeMachine",
        "Sink",
        "Plate",
        "GarbageCan",
        "StoveBurner",
        "LightSwitch",
        "Bowl",
        "Chair",
        "Toaster",
        "CellPhone",
        "Kettle",
        "Microwave",
        "Pan",
    ),
    "living_room": (
        "Television",
        "RemoteControl",
        "Chair",
        "GarbageCan",
        "Laptop",
        "FloorLamp",
        "LightSwitch",
        "DeskLamp",
        "CellPhone",
        "Book",
    ),
    "bedroom": (
        "CellPhone",
        "Laptop",
        "LightSwitch",
        "AlarmClock",
        "Chair",
        "GarbageCan",
        "Book",
        "DeskLamp",
    ),
    "bathroom": ("Sink", "LightSwitch", "GarbageCan"),
}
#: A house holds its rooms' targets: every category, in ``CATEGORIES`` order.
TARGETS_BY_KIND[HOUSE] = CATEGORIES

#: Minimum number of distinct target categories a scene of each kind holds.
MIN_TARGETS: dict[str, int] = {
    "kitchen": 5,
    "living_room": 5,
    "bedroom": 5,
    "bathroom": 3,
    HOUSE: 8,
}


@dataclass(frozen=True, kw_only=True)
class Prefab:
    """Nominal size of one prefab in ``models/xml/{name}.xml``.

    Prefab frame: origin at the centre of the floor-contact face (bottom centre of the bounding
    box), z up, the front (doors, screen, seat opening) facing +x. ``depth`` is the x extent,
    ``width`` the y extent, ``height`` the z extent.
    """

    name: str
    depth: float
    width: float
    height: float
    #: Height of the top surface that small objects stand on, or None if nothing goes on top.
    surface: float | None = None


def _p(
    name: str, depth: float, width: float, height: float, surface: float | None = None
) -> Prefab:
    return Prefab(name=name, depth=depth, width=width, height=height, surface=surface)


#: Every prefab: the 22 categories (file named after the category) and the furniture.
PREFABS: dict[str, Prefab] = {
    p.name: p
    for p in (
        # Target categories.
        _p("AlarmClock", 0.08, 0.14, 0.10),
        _p("Book", 0.20, 0.15, 0.04),
        _p("Bowl", 0.16, 0.16, 0.07),
        _p("CellPhone", 0.15, 0.075, 0.012),
        _p("Chair", 0.50, 0.45, 0.90),
        _p("CoffeeMachine", 0.30, 0.22, 0.38),
        _p("DeskLamp", 0.20, 0.20, 0.45),
        _p("FloorLamp", 0.40, 0.40, 1.70),
        _p("Fridge", 0.70, 0.80, 1.80),
        _p("GarbageCan", 0.30, 0.30, 0.45),
        _p("Kettle", 0.20, 0.15, 0.25),
        _p("Laptop", 0.25, 0.34, 0.24),
        _p("LightSwitch", 0.02, 0.08, 0.12),
        _p("Microwave", 0.38, 0.50, 0.30),
        _p("Pan", 0.25, 0.45, 0.06),
        _p("Plate", 0.24, 0.24, 0.02),
        _p("Pot", 0.25, 0.30, 0.18),
        _p("RemoteControl", 0.17, 0.05, 0.02),
        _p("Sink", 0.45, 0.60, 0.35),
        _p("StoveBurner", 0.20, 0.20, 0.02),
        _p("Television", 0.20, 1.10, 0.70),
        _p("Toaster", 0.18, 0.28, 0.20),
        # Furniture.
        _p("counter", 0.60, 0.60, 0.90, surface=0.90),
        _p("stove", 0.60, 0.75, 0.90, surface=0.90),
        _p("dining_table", 0.90, 1.40, 0.75, surface=0.75),
        _p("sofa", 0.90, 2.00, 0.85),
        _p("coffee_table", 0.60, 1.10, 0.45, surface=0.45),
        _p("tv_stand", 0.45, 1.40, 0.50, surface=0.50),
        _p("bed", 2.05, 1.50, 1.00, surface=0.60),
        _p("nightstand", 0.45, 0.45, 0.55, surface=0.55),
        _p("desk", 0.60, 1.20, 0.75, surface=0.75),
        _p("shelf", 0.35, 0.90, 1.80, surface=1.80),
        _p("dresser", 0.50, 1.20, 0.85, surface=0.85),
        _p("side_table", 0.45, 0.45, 0.60, surface=0.60),
        _p("toilet", 0.70, 0.40, 0.80),
        _p("bathtub", 0.75, 1.60, 0.55),
        _p("vanity", 0.55, 0.90, 0.85, surface=0.85),
        _p("door", 0.04, 0.90, 2.05),
    )
}
