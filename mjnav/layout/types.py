"""What a layout is: placements, styles and room outlines, with the helpers that plan on them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mjnav.catalog import PREFABS, TARGETS_BY_KIND
from mjnav.geometry import Wall

WALL_HEIGHT = 2.6
WALL_THICKNESS = 0.1
#: Side-length ranges per kind in metres (docs/spec.md §2).
ROOM_SIZES: dict[str, tuple[float, float]] = {
    "kitchen": (4.0, 7.0),
    "living_room": (5.0, 9.0),
    "bedroom": (4.0, 7.0),
    "bathroom": (2.5, 4.5),
}

Rect = tuple[float, float, float, float]  # xmin, ymin, xmax, ymax


@dataclass(frozen=True, kw_only=True)
class Placement:
    """One prefab instance: where its origin goes and how it looks.

    Attributes:
        name: Instance name, ``{Category}_{n}`` for targets, ``{prefab}_{n}`` for furniture.
        prefab: File stem in ``models/xml/``.
        category: Target category, or None for furniture.
        pos: Origin (bottom centre) in world coordinates.
        yaw: Rotation about z in quarter turns (0..3); the prefab's +x front turns with it.
        scale: Uniform scale of the prefab.
        tint: Multiplier for the prefab's ``main`` material colour.
    """

    name: str
    prefab: str
    category: str | None
    pos: tuple[float, float, float]
    yaw: int
    scale: float = 1.0
    tint: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def footprint(self) -> Rect:
        """Axis-aligned floor rectangle covered by the nominal prefab box."""
        p = PREFABS[self.prefab]
        dx, dy = p.depth * self.scale, p.width * self.scale
        if self.yaw % 2:
            dx, dy = dy, dx
        x, y, _ = self.pos
        return (x - dx / 2, y - dy / 2, x + dx / 2, y + dy / 2)

    def top(self) -> float:
        """World height of the prefab's top."""
        return self.pos[2] + PREFABS[self.prefab].height * self.scale


@dataclass(frozen=True, kw_only=True)
class Style:
    """Surface look of a room."""

    floor_rgb: tuple[float, float, float]
    floor_rgb2: tuple[float, float, float]
    floor_tiles: float
    wall_rgb: tuple[float, float, float]
    ceiling_rgb: tuple[float, float, float]


#: Floor palettes: two colours and the tiles per metre of the checker.
FLOORS = [
    ((0.55, 0.38, 0.22), (0.50, 0.34, 0.20), 8.0),  # oak boards
    ((0.82, 0.80, 0.76), (0.70, 0.69, 0.66), 6.0),  # pale tiles
    ((0.35, 0.25, 0.18), (0.30, 0.21, 0.15), 8.0),  # dark wood
    ((0.62, 0.62, 0.60), (0.45, 0.45, 0.44), 5.0),  # grey stone
    ((0.70, 0.58, 0.42), (0.64, 0.52, 0.37), 8.0),  # light wood
]
#: Wall colours.
WALLS = [
    (0.90, 0.88, 0.82),
    (0.80, 0.85, 0.88),
    (0.88, 0.82, 0.74),
    (0.78, 0.84, 0.76),
    (0.93, 0.93, 0.93),
]


@dataclass(frozen=True, kw_only=True)
class Room:
    """One room of a house: its kind, its cell (on the lines between rooms) and its look."""

    kind: str
    rect: Rect
    style: Style


@dataclass(frozen=True, kw_only=True)
class Layout:
    """A planned room or house: outline, walls, look and every placement.

    A house (``kind == "house"``, ``mjnav.layout.houses``) also lists its rooms, the pieces of
    its interior walls and its doorways; a room leaves them empty.
    """

    name: str
    kind: str
    size: tuple[float, float]
    #: Rectangle cut out of the bounding box for L-shaped rooms, or None.
    cut: Rect | None
    style: Style
    placements: tuple[Placement, ...] = field(default_factory=tuple)
    #: Flat rugs: (rectangle, rgb); drawn on the floor, blocking nothing.
    rugs: tuple[tuple[Rect, tuple[float, float, float]], ...] = ()
    #: A house's rooms, in floor-plan order (empty for a room).
    rooms: tuple[Room, ...] = ()
    #: A house's interior wall pieces (segments whose ``wall_boxes`` are centred on the line
    #: between two rooms, already cut at the doorways).
    interior: tuple[Wall, ...] = ()
    #: A house's doorways as floor rectangles through the interior walls.
    doorways: tuple[Rect, ...] = ()

    def walls(self) -> list[Wall]:
        """Outer wall segments as (start, end, inward unit normal), counter-clockwise."""
        return room_walls(self.size, self.cut)

    def inside(self, x: float, y: float) -> bool:
        """Whether a floor point lies inside the room outline."""
        return inside_room(self.size, self.cut, (x, y, x, y))


# ----------------------------------------------------------------------------- outline helpers


def room_walls(size: tuple[float, float], cut: Rect | None) -> list[Wall]:
    """Wall segments of the room outline as (start, end, inward unit normal), counter-clockwise."""
    w, d = size
    if cut is None:
        pts = [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)]
    else:
        cx0, cy0, cx1, cy1 = cut
        # The cut touches one corner of the bounding box; walk the outline counter-clockwise.
        corners = {(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)}
        corner = next(c for c in corners if cx0 <= c[0] <= cx1 and cy0 <= c[1] <= cy1)
        inner = (cx0 if corner[0] == w else cx1, cy0 if corner[1] == d else cy1)
        ring = [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)]
        i = ring.index(corner)
        prev_pt, next_pt = ring[i - 1], ring[(i + 1) % 4]
        a = (inner[0], corner[1]) if prev_pt[1] == corner[1] else (corner[0], inner[1])
        b = (inner[0], corner[1]) if next_pt[1] == corner[1] else (corner[0], inner[1])
        pts = [*ring[:i], a, inner, b, *ring[i + 1 :]]
    segs = []
    for i, p0 in enumerate(pts):
        p1 = pts[(i + 1) % len(pts)]
        dx, dy = p1[0] - p0[0], p1[1] - p0[1]
        length = math.hypot(dx, dy)
        normal = (-dy / length, dx / length)  # left of travel = inside for a CCW ring
        segs.append((p0, p1, normal))
    return segs


def inside_room(size: tuple[float, float], cut: Rect | None, r: Rect, margin: float = 0.0) -> bool:
    """Whether rectangle `r` lies inside the room outline, `margin` away from its walls."""
    w, d = size
    if r[0] < margin or r[1] < margin or r[2] > w - margin or r[3] > d - margin:
        return False
    if cut is not None:
        c = (cut[0] - margin, cut[1] - margin, cut[2] + margin, cut[3] + margin)
        if overlap(r, c):
            return False
    return True


def overlap(a: Rect, b: Rect) -> bool:
    """Whether two rectangles overlap (touching does not count)."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def grow(r: Rect, m: float) -> Rect:
    """`r` grown by `m` on every side (shrunk for negative `m`)."""
    return (r[0] - m, r[1] - m, r[2] + m, r[3] + m)


def yaw_of(normal: tuple[float, float]) -> int:
    """The quarter-turn yaw (0..3) that points a prefab's front along `normal`."""
    return round(math.atan2(normal[1], normal[0]) / (math.pi / 2)) % 4


def rot(yaw: int, dx: float, dy: float) -> tuple[float, float]:
    """Offset (dx, dy) in a frame turned by `yaw` quarter turns, in world axes."""
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][yaw % 4]
    return (c * dx - s * dy, s * dx + c * dy)


def targets_present(layout: Layout) -> list[str]:
    """Target categories of the layout's kind that have at least one instance, in kind order."""
    cats = {p.category for p in layout.placements if p.category}
    return [c for c in TARGETS_BY_KIND[layout.kind] if c in cats]
