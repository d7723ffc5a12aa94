"""Room recipes: what each scene kind holds and where, and ``plan``, the layout of a scene name."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from mjnav.catalog import HOUSE, MIN_TARGETS, PREFABS, TARGETS_BY_KIND, kind_of, scene_seed
from mjnav.layout.findability import unfindable
from mjnav.layout.houses import house_problems, plan_house
from mjnav.layout.planner import Planner
from mjnav.layout.types import Layout, Placement, grow, rot, targets_present


def _optional(rng: np.random.Generator, kind: str) -> set[str]:
    """Target categories this scene will hold: all of the kind's, minus a few dropped at random."""
    cats = list(TARGETS_BY_KIND[kind])
    keep = {c for c in cats if rng.random() > 0.2}
    while len(keep) < max(MIN_TARGETS[kind] + 1, 3) and len(keep) < len(cats):
        keep.add(cats[int(rng.integers(len(cats)))])
    if kind == "bathroom":
        keep = set(cats)
    return keep


def _kitchen(pl: Planner, want: set[str]) -> None:
    r = pl.rng
    pl.door(want)
    modules = ["counter", "sink", "counter", "stove", "counter"]
    if r.random() < 0.5:
        modules.insert(int(r.integers(0, len(modules) + 1)), "counter")
    if r.random() < 0.5:
        modules.reverse()
    placed_run = _counter_run(pl, want, modules)
    if not placed_run and "Fridge" in want:
        pl.try_wall("Fridge", category="Fridge", front_clear=0.7)
    # A second short run of counters on another wall gives appliances room.
    for _ in range(2):
        pl.try_wall("counter", front_clear=0.7)
    # Table with chairs in the middle.
    table = pl.try_free("dining_table", margin=0.75)
    if table is not None and "Chair" in want:
        _chairs_around(pl, table, int(r.integers(2, 5)))
    elif "Chair" in want:
        pl.try_wall("Chair", category="Chair", front_clear=0.4)
    if "GarbageCan" in want:
        pl.try_corner("GarbageCan", category="GarbageCan") or pl.try_wall(
            "GarbageCan", category="GarbageCan"
        )
    counters = ("counter",)
    for cat in ("CoffeeMachine", "Toaster", "Microwave"):
        if cat in want:
            pl.on_surface(cat, category=cat, hosts=counters, scale=1.0, front_only=False)
    for cat in ("Kettle", "Pot", "Pan"):
        if cat in want:
            pl.on_surface(cat, category=cat, hosts=counters)
    for cat in ("Bowl", "Plate", "CellPhone"):
        if cat in want:
            pl.on_surface(cat, category=cat, hosts=("dining_table", "counter"))


def _counter_run(pl: Planner, want: set[str], modules: list[str]) -> bool:
    """The counter run (with the sink, the stove and maybe the fridge) along the longest wall
    that can take it, starting in a corner; False if no wall can."""
    r = pl.rng
    order = sorted(range(len(pl.walls)), key=lambda i: -math.dist(pl.walls[i][0], pl.walls[i][1]))
    for seg in order:
        p0, p1, _ = pl.walls[seg]
        length = math.dist(p0, p1)
        start = 0.02
        fridge_first = "Fridge" in want and r.random() < 0.5
        mods = list(modules)
        if "Fridge" in want:
            mods = ["Fridge", *mods] if fridge_first else [*mods, "Fridge"]
        widths = [PREFABS["counter" if m == "sink" else m].width for m in mods]
        while sum(widths) + start > length - 0.02 and len(mods) > 3:
            drop = next(i for i, m in enumerate(mods) if m == "counter")
            mods.pop(drop)
            widths.pop(drop)
        if sum(widths) + start > length - 0.02:
            continue
        if r.random() < 0.5:  # start from the other end sometimes
            start = length - sum(widths) - 0.02
        trial = []
        along = start
        ok = True
        for m, w in zip(mods, widths, strict=True):
            prefab = "counter" if m == "sink" else m
            cand = pl.on_wall(
                prefab,
                seg,
                along + w / 2,
                category="Fridge" if m == "Fridge" else None,
                front_clear=0.7,
                commit=False,
            )
            if cand is None:
                ok = False
                break
            trial.append((m, prefab, along + w / 2))
            along += w
        if not ok:
            continue
        for m, prefab, a in trial:
            host = pl.on_wall(
                prefab, seg, a, category="Fridge" if m == "Fridge" else None, front_clear=0.7
            )
            assert host is not None
            if m == "sink" and "Sink" in want:
                hp = PREFABS["counter"]
                dx, dy = rot(host.yaw, 0.02, 0.0)
                pl.add(
                    "Sink",
                    (host.pos[0] + dx, host.pos[1] + dy, hp.surface),
                    host.yaw,
                    category="Sink",
                    scale=1.0,
                    floor=False,
                )
                _occupy_all(pl, host)
            if m == "stove":
                _stove_top(pl, host)
        return True
    return False


def _occupy_all(pl: Planner, host: Placement) -> None:
    for h, taken in pl.surfaces:
        if h is host:
            taken.append(grow(host.footprint(), 1.0))


def _stove_top(pl: Planner, stove: Placement) -> None:
    """Four burners on the stove top (cookware stays on the counters: a pot on a burner would
    hide that burner from every view, and every target instance must be findable)."""
    top = PREFABS["stove"].surface
    for lx, ly in ((-0.13, -0.18), (-0.13, 0.18), (0.13, -0.18), (0.13, 0.18)):
        dx, dy = rot(stove.yaw, lx, ly)
        pos = (stove.pos[0] + dx, stove.pos[1] + dy, top)
        pl.add("StoveBurner", pos, stove.yaw, category="StoveBurner", floor=False, tint=(1, 1, 1))
    _occupy_all(pl, stove)


def _chairs_around(pl: Planner, table: Placement, n: int) -> None:
    tp, cp = PREFABS["dining_table"], PREFABS["Chair"]
    placed = 0
    for k in pl.rng.permutation(4):
        if placed >= n:
            break
        half = (tp.depth if k % 2 == 0 else tp.width) / 2
        lx, ly = rot(int(k), half + cp.depth / 2 - 0.1, 0.0)
        dx, dy = rot(table.yaw, lx, ly)
        x, y = table.pos[0] + dx, table.pos[1] + dy
        yaw = (table.yaw + int(k) + 2) % 4  # face the table
        cand = Placement(name="?", prefab="Chair", category="Chair", pos=(x, y, 0.0), yaw=yaw)
        if pl.fits(cand.footprint()):
            pl.add("Chair", (x, y, 0.0), yaw, category="Chair")
            placed += 1


def _living_room(pl: Planner, want: set[str]) -> None:
    r = pl.rng
    pl.door(want)
    sofa = pl.try_wall("sofa", front_clear=1.2)
    if sofa is not None:
        # Coffee table in front of the sofa.
        dx, dy = rot(
            sofa.yaw, PREFABS["sofa"].depth / 2 + 0.45 + PREFABS["coffee_table"].depth / 2, 0.0
        )
        ct = Placement(
            name="?",
            prefab="coffee_table",
            category=None,
            pos=(sofa.pos[0] + dx, sofa.pos[1] + dy, 0.0),
            yaw=sofa.yaw,
        )
        if pl.fits(ct.footprint(), ignore_keepout=True):
            pl.add("coffee_table", ct.pos, sofa.yaw)
        for side in r.permutation([1, -1]):
            st = pl.beside(sofa, "side_table", int(side))
            if st is not None:
                break
    tv = pl.facing(sofa, "tv_stand", front_clear=1.0) if sofa is not None else None
    tv = tv or pl.try_wall("tv_stand", front_clear=1.0)
    if sofa is not None:
        dx, dy = rot(sofa.yaw, PREFABS["sofa"].depth / 2 + 0.75, 0.0)
        rw, rd = float(r.uniform(1.6, 2.4)), float(r.uniform(1.2, 1.8))
        pl.rug((sofa.pos[0] + dx, sofa.pos[1] + dy), (rd, rw) if sofa.yaw % 2 == 0 else (rw, rd))
    if tv is not None and "Television" in want:
        dx, dy = rot(tv.yaw, -0.05, 0.0)
        pl.add(
            "Television",
            (tv.pos[0] + dx, tv.pos[1] + dy, PREFABS["tv_stand"].surface),
            tv.yaw,
            category="Television",
            floor=False,
        )
        _occupy_all(pl, tv)
    pl.try_wall("shelf", front_clear=0.6)
    if "Chair" in want or "Laptop" in want or "DeskLamp" in want:
        desk = pl.try_wall("desk", front_clear=0.8)
        if desk is not None and "Chair" in want:
            dx, dy = rot(desk.yaw, PREFABS["desk"].depth / 2 + 0.15, 0.0)
            pl.add(
                "Chair", (desk.pos[0] + dx, desk.pos[1] + dy, 0.0), desk.yaw + 2, category="Chair"
            )
    if "Chair" in want and "Chair" not in pl.counts:
        pl.try_free("Chair", category="Chair", margin=0.5)
    if "FloorLamp" in want:
        pl.try_corner("FloorLamp", category="FloorLamp") or pl.try_free(
            "FloorLamp", category="FloorLamp"
        )
    if "GarbageCan" in want:
        pl.try_corner("GarbageCan", category="GarbageCan") or pl.try_wall(
            "GarbageCan", category="GarbageCan"
        )
    tables = ("coffee_table", "side_table", "desk", "tv_stand")
    if "DeskLamp" in want:
        pl.on_surface("DeskLamp", category="DeskLamp", hosts=("side_table", "desk"), scale=1.0)
    if "Laptop" in want:
        pl.on_surface("Laptop", category="Laptop", hosts=("desk", "coffee_table"), scale=1.0)
    for cat in ("RemoteControl", "Book", "CellPhone"):
        if cat in want:
            pl.on_surface(cat, category=cat, hosts=tables)
    if "Book" in want:
        for _ in range(int(r.integers(0, 3))):
            pl.on_surface("Book", category="Book", hosts=("coffee_table", "side_table", "tv_stand"))


def _bedroom(pl: Planner, want: set[str]) -> None:
    r = pl.rng
    pl.door(want)
    bed = pl.try_wall("bed", front_clear=0.6)
    if bed is not None and r.random() < 0.7:
        dx, dy = rot(bed.yaw, 0.35, 0.0)
        rw, rd = float(r.uniform(1.9, 2.4)), float(r.uniform(1.4, 1.8))
        pl.rug((bed.pos[0] + dx, bed.pos[1] + dy), (rd, rw) if bed.yaw % 2 == 0 else (rw, rd))
    if bed is not None:
        for side in r.permutation([1, -1]):
            pl.beside(bed, "nightstand", int(side), front_clear=0.3)
            if r.random() < 0.5:
                break
    desk = pl.try_wall("desk", front_clear=0.8)
    if desk is not None and "Chair" in want:
        dx, dy = rot(desk.yaw, PREFABS["desk"].depth / 2 + 0.15, 0.0)
        pl.add("Chair", (desk.pos[0] + dx, desk.pos[1] + dy, 0.0), desk.yaw + 2, category="Chair")
    elif "Chair" in want:
        pl.try_wall("Chair", category="Chair", front_clear=0.4)
    pl.try_wall("dresser", front_clear=0.6)
    if r.random() < 0.5:
        pl.try_wall("shelf", front_clear=0.6)
    if "GarbageCan" in want:
        pl.try_corner("GarbageCan", category="GarbageCan") or pl.try_wall(
            "GarbageCan", category="GarbageCan"
        )
    small = ("nightstand", "desk", "dresser")
    if "AlarmClock" in want:
        pl.on_surface("AlarmClock", category="AlarmClock", hosts=("nightstand", "dresser"))
    if "DeskLamp" in want:
        pl.on_surface("DeskLamp", category="DeskLamp", hosts=("desk", "nightstand"), scale=1.0)
    if "Laptop" in want:
        pl.on_surface("Laptop", category="Laptop", hosts=("desk", "bed", "dresser"), scale=1.0)
    for cat in ("Book", "CellPhone"):
        if cat in want:
            pl.on_surface(cat, category=cat, hosts=(*small, "bed"))


def _bathroom(pl: Planner, want: set[str]) -> None:
    pl.door(want)
    pl.try_wall("bathtub", front_clear=0.5)
    vanity = pl.try_wall("vanity", front_clear=0.7)
    if vanity is not None:
        pl.add(
            "Sink",
            (vanity.pos[0], vanity.pos[1], PREFABS["vanity"].surface),
            vanity.yaw,
            category="Sink",
            floor=False,
        )
        _occupy_all(pl, vanity)
    pl.try_wall("toilet", front_clear=0.6)
    pl.try_corner("GarbageCan", category="GarbageCan") or pl.try_wall(
        "GarbageCan", category="GarbageCan"
    )


_KIND_PLANS = {
    "kitchen": _kitchen,
    "living_room": _living_room,
    "bedroom": _bedroom,
    "bathroom": _bathroom,
}


def furnish(pl: Planner) -> Layout:
    """Run the recipe of the planner's kind: the target categories it will hold drawn from its
    generator, then every placement."""
    want = _optional(pl.rng, pl.kind)
    _KIND_PLANS[pl.kind](pl, want)
    return pl.build()


def _plan_once(name: str, attempt: int) -> Layout:
    kind = kind_of(name)
    if kind == HOUSE:
        return plan_house(name, attempt, furnish)
    rng = np.random.default_rng(scene_seed(name, attempt))
    return furnish(Planner(name, kind, rng))


def problems(layout: Layout) -> list[str]:
    """Why a candidate layout is no room (empty: it is one): a target instance the planning
    check deems unfindable (``unfindable``), fewer target categories than its kind needs
    (``MIN_TARGETS``: 5, 3 in bathrooms, 8 in houses), and for a house ``house_problems``
    (rooms its doorways or its furniture cut off)."""
    out = [f"{name} unfindable" for name in unfindable(layout)]
    if layout.kind == HOUSE:
        out += house_problems(layout)
    present = targets_present(layout)
    if len(present) < MIN_TARGETS[layout.kind]:
        out.append(f"{len(present)} target categories, fewer than {MIN_TARGETS[layout.kind]}")
    return out


#: Candidate layouts a name is given before ``plan`` gives up.
MAX_CANDIDATES = 50


def candidates(name: str) -> Iterator[tuple[Layout, list[str]]]:
    """The candidate layouts of scene `name` in order (attempts 0, 1, ...), each with its
    ``problems``: ``plan`` takes the first without any, the procedural survey counts the rest."""
    for k in range(MAX_CANDIDATES):
        layout = _plan_once(name, k)
        yield layout, problems(layout)


def plan(name: str, attempt: int | None = None) -> Layout:
    """Plan the layout of scene `name`.

    With ``attempt=None`` (the scene's layout) the first candidate layout that passes the
    catalogue's checks (``problems``) is taken, so the choice depends only on the name; an
    explicit `attempt` returns that candidate unchecked.
    """
    if attempt is not None:
        return _plan_once(name, attempt)
    for layout, found in candidates(name):
        if not found:
            return layout
    raise RuntimeError(f"no candidate layout of {name} passed the planning checks")
