"""Houses: 2 to 8 rooms in two rows, joined by doorways, every room furnished as its kind is.

A house is planned from its name as a room is (``house_p42``, docs/spec.md "Houses"). The floor
plan is two rows of rectangular rooms sharing one rectangular outline: the living room and the
kitchen in the first row, bedrooms and bathrooms after them. Rooms next to each other in a row
are joined by a doorway in their shared wall, and every room of the second row by a doorway to
the room of the first row it shares most wall with, so every room can be reached. Each room is
then furnished by its kind's own recipe (``mjnav.layout.rooms``) in its own frame, with the
floor in front of its doorways kept free, and moved into place.

Doorways are ``DOORWAY_WIDTH`` wide and centred on the 0.25 m lattice, so the lattice runs
straight through them; interior walls are ``WALL_THICKNESS`` thick, centred on the line between
two rooms. The house's checks are a room's (every target instance findable from one connected
region of the lattice, at least ``MIN_TARGETS["house"]`` target categories) and
``house_problems``: doorways that join all the rooms, and that connected region reaching into
every room.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from mjnav.catalog import HOUSE, scene_seed
from mjnav.geometry import Wall
from mjnav.layout.findability import free_region
from mjnav.layout.planner import Planner
from mjnav.layout.types import ROOM_SIZES, WALL_THICKNESS, Layout, Rect, Room
from mjnav.rules import STEP

#: Rooms in a house, fewest and most.
HOUSE_ROOMS = (2, 8)
#: Width of a doorway between two rooms (the agent's disc is 0.4 m across).
DOORWAY_WIDTH = 1.0
#: Free floor kept in front of a doorway, into each room it joins.
DOORWAY_CLEAR = 1.0
#: Depth ranges of the two rows (metres): the living room and kitchen row, the private row.
_ROW_DEPTHS = ((4.5, 6.5), (3.5, 5.5))


def _snap(v: float) -> float:
    """`v` on the lattice (multiples of STEP)."""
    return round(round(v / STEP) * STEP, 4)


def _program(rng: np.random.Generator) -> list[str]:
    """The rooms of a house in floor-plan order: the living room and the kitchen, then bedrooms
    and bathrooms (one bathroom for every two bedrooms, at least one from four rooms up)."""
    n = int(rng.integers(HOUSE_ROOMS[0], HOUSE_ROOMS[1] + 1))
    private = []
    for i in range(n - 2):
        private.append("bathroom" if i % 3 == 1 else "bedroom")
    rng.shuffle(private)
    public = ["living_room", "kitchen"]
    if rng.random() < 0.5:
        public.reverse()
    return public + private


def _rows(rng: np.random.Generator, kinds: list[str]) -> list[list[tuple[str, float]]]:
    """Split the program into two rows of (kind, width), the rows made equally long."""
    n = len(kinds)
    first = max(2, math.ceil(n / 2))
    rows = [kinds[:first], kinds[first:]]
    out = []
    for row in rows:
        widths = []
        for kind in row:
            lo, hi = ROOM_SIZES[kind]
            widths.append(_snap(float(rng.uniform(lo, hi))))
        out.append(list(zip(row, widths, strict=True)))
    if out[1]:
        total = [sum(w for _, w in row) for row in out]
        short = int(total[1] < total[0])
        gap = abs(total[0] - total[1])
        # The shorter row's widest room that is no bathroom takes up the difference.
        row = out[short]
        i = max(range(len(row)), key=lambda k: (row[k][0] != "bathroom", row[k][1], -k))
        row[i] = (row[i][0], _snap(row[i][1] + gap))
    return [row for row in out if row]


def _doorway_centre(rng: np.random.Generator, lo: float, hi: float) -> float | None:
    """A lattice coordinate for a doorway's centre with the whole doorway and 0.3 m of wall on
    each side within [lo, hi], or None when the wall is too short."""
    a = math.ceil((lo + DOORWAY_WIDTH / 2 + 0.3) / STEP - 1e-9)
    b = math.floor((hi - DOORWAY_WIDTH / 2 - 0.3) / STEP + 1e-9)
    if b < a:
        return None
    return round(int(rng.integers(a, b + 1)) * STEP, 4)


def _wall_pieces(
    fixed: float, lo: float, hi: float, gaps: list[float], along_x: bool
) -> list[Wall]:
    """The pieces of an interior wall on the line ``x = fixed`` (or ``y = fixed`` when
    `along_x`) from `lo` to `hi`, cut by doorways centred at `gaps`, as segments whose
    ``wall_boxes`` are ``WALL_THICKNESS`` thick and centred on the line."""
    half = WALL_THICKNESS / 2
    cuts = sorted(gaps)
    spans, start = [], lo
    for c in cuts:
        spans.append((start, c - DOORWAY_WIDTH / 2))
        start = c + DOORWAY_WIDTH / 2
    spans.append((start, hi))
    out: list[Wall] = []
    for a, b in spans:
        if b - a <= 1e-6:
            continue
        if along_x:  # the box lies on the -normal side: the segment on the line's +y face
            out.append(((a, fixed + half), (b, fixed + half), (0.0, 1.0)))
        else:
            out.append(((fixed + half, a), (fixed + half, b), (1.0, 0.0)))
    return out


def plan_house(name: str, attempt: int, furnish: Callable[[Planner], Layout]) -> Layout:
    """One candidate layout of house `name` (unchecked: ``rooms.plan`` checks and retries);
    `furnish` runs a room's recipe on its planner (``rooms.furnish``)."""
    rng = np.random.default_rng(scene_seed(name, attempt))
    rows = _rows(rng, _program(rng))
    depths = [_snap(float(rng.uniform(*_ROW_DEPTHS[i]))) for i in range(len(rows))]
    width = sum(w for _, w in rows[0])
    depth = sum(depths)
    # Room cells (x0, y0, x1, y1) on the lines between rooms.
    cells: list[tuple[int, str, Rect]] = []
    y0 = 0.0
    for r, row in enumerate(rows):
        x0 = 0.0
        for kind, w in row:
            cells.append((r, kind, (x0, y0, round(x0 + w, 4), round(y0 + depths[r], 4))))
            x0 = round(x0 + w, 4)
        y0 = round(y0 + depths[r], 4)
    # Doorways: (cell a, cell b, line coordinate, centre along the line, wall runs along x).
    doorways: list[tuple[int, int, float, float, bool]] = []
    for i in range(len(cells) - 1):
        (ra, _, a), (rb, _, b) = cells[i], cells[i + 1]
        if ra == rb:
            c = _doorway_centre(rng, max(a[1], b[1]), min(a[3], b[3]))
            if c is not None:
                doorways.append((i, i + 1, a[2], c, False))
    first = [i for i, (r, _, _) in enumerate(cells) if r == 0]
    for j, (r, _, b) in enumerate(cells):
        if r != 1:
            continue

        def shared(i: int, b: Rect = b) -> float:
            a = cells[i][2]
            return min(a[2], b[2]) - max(a[0], b[0])

        i = max(first, key=shared)
        a = cells[i][2]
        c = _doorway_centre(rng, max(a[0], b[0]), min(a[2], b[2]))
        if c is not None:
            doorways.append((i, j, b[1], c, True))
    # Interior walls: the vertical lines inside each row, then the line between the rows.
    interior: list[Wall] = []
    for i in range(len(cells) - 1):
        (ra, _, a), (rb, _, _b) = cells[i], cells[i + 1]
        if ra == rb:
            gaps = [c for d_a, d_b, _, c, ax in doorways if (d_a, d_b) == (i, i + 1) and not ax]
            interior += _wall_pieces(a[2], a[1], a[3], gaps, along_x=False)
    if len(rows) > 1:
        gaps = [c for *_, c, ax in doorways if ax]
        interior += _wall_pieces(depths[0], 0.0, width, gaps, along_x=True)
    # Furnish each room in its own frame: its cell less half a wall on every interior side.
    half = WALL_THICKNESS / 2
    placements, rugs, rooms = [], [], []
    counts: dict[str, int] = {}
    for k, (_, kind, (x0, y0, x1, y1)) in enumerate(cells):
        rx0 = x0 + (half if x0 > 0 else 0.0)
        ry0 = y0 + (half if y0 > 0 else 0.0)
        rx1 = x1 - (half if x1 < width else 0.0)
        ry1 = y1 - (half if y1 < depth else 0.0)
        size = (round(rx1 - rx0, 4), round(ry1 - ry0, 4))
        pl = Planner(f"{name}/{kind}_{k}", kind, rng, size=size)
        for d_a, d_b, line, c, along_x in doorways:
            if k not in (d_a, d_b):
                continue
            lo, hi = c - DOORWAY_WIDTH / 2 - 0.15, c + DOORWAY_WIDTH / 2 + 0.15
            clear = DOORWAY_CLEAR + half  # from the wall's line: DOORWAY_CLEAR from its face
            if along_x:  # a doorway in a wall along x, at y = line
                near = line - ry0
                zone = (lo - rx0, near - clear, hi - rx0, near + clear)
            else:
                near = line - rx0
                zone = (near - clear, lo - ry0, near + clear, hi - ry0)
            pl.hard_keepout.append(zone)
        room = furnish(pl)
        for p in room.placements:
            base = p.name.rsplit("_", 1)[0]
            n = counts.get(base, 0)
            counts[base] = n + 1
            x, y, z = p.pos
            placements.append(
                dataclasses.replace(
                    p, name=f"{base}_{n}", pos=(round(x + rx0, 4), round(y + ry0, 4), z)
                )
            )
        for (a0, b0, a1, b1), rgb in room.rugs:
            moved = (round(a0 + rx0, 4), round(b0 + ry0, 4), round(a1 + rx0, 4), round(b1 + ry0, 4))
            rugs.append((moved, rgb))
        rooms.append(Room(kind=kind, rect=(x0, y0, x1, y1), style=room.style))
    return Layout(
        name=name,
        kind=HOUSE,
        size=(round(width, 4), round(depth, 4)),
        cut=None,
        style=rooms[0].style,  # walls and ceiling: the first room's; floors: each room's own
        placements=tuple(placements),
        rugs=tuple(rugs),
        rooms=tuple(rooms),
        interior=tuple(interior),
        doorways=tuple(_doorway_rect(line, c, along_x) for _, _, line, c, along_x in doorways),
    )


def _doorway_rect(line: float, centre: float, along_x: bool) -> Rect:
    """The floor rectangle of a doorway through the wall on `line`."""
    half_w, half_t = DOORWAY_WIDTH / 2, WALL_THICKNESS / 2
    if along_x:
        return (centre - half_w, line - half_t, centre + half_w, line + half_t)
    return (line - half_t, centre - half_w, line + half_t, centre + half_w)


def house_problems(layout: Layout) -> list[str]:
    """What a house needs beyond a room's checks: doorways that join all its rooms (a doorway
    joins the two rooms whose cells meet at its centre), and the planner's connected region of
    free lattice points (``findability.free_region``) reaching into every room's cell, so that
    no furniture closes a doorway off."""
    n = len(layout.rooms)
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    eps = 1e-6
    for x0, y0, x1, y1 in layout.doorways:
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        joined = [
            i
            for i, r in enumerate(layout.rooms)
            if r.rect[0] - eps <= cx <= r.rect[2] + eps and r.rect[1] - eps <= cy <= r.rect[3] + eps
        ]
        for i in joined[1:]:
            parent[root(i)] = root(joined[0])
    groups = len({root(i) for i in range(n)})
    if groups != 1:
        return [f"the doorways join {n} rooms into {groups} parts"]
    region = free_region(layout)
    cut_off = [
        f"{r.kind} {i}"
        for i, r in enumerate(layout.rooms)
        if not (
            (region[:, 0] > r.rect[0])
            & (region[:, 0] < r.rect[2])
            & (region[:, 1] > r.rect[1])
            & (region[:, 1] < r.rect[3])
        ).any()
    ]
    return [f"no free way into {', '.join(cut_off)}"] if cut_off else []
