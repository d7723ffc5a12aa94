"""Scene layout: where walls, furniture and objects go, as pure numpy (no MuJoCo).

A layout is a deterministic function of the scene name and an attempt number. It plans with the
nominal footprints of ``mjnav.catalog.PREFABS``; the builder turns it into MJCF and the simulator
derives collisions and visibility from the compiled geometry, so this module only has to be a
good plan, not the ground truth.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from mjnav.catalog import KINDS, MIN_TARGETS, PREFABS, TARGETS_BY_KIND

WALL_HEIGHT = 2.6
WALL_THICKNESS = 0.1
GRID = 0.25
AGENT_RADIUS = 0.2
EYE_HEIGHT = 1.5

#: Side-length ranges per kind in metres (SPEC §2).
ROOM_SIZES: dict[str, tuple[float, float]] = {
    "kitchen": (4.0, 7.0),
    "living_room": (5.0, 9.0),
    "bedroom": (4.0, 7.0),
    "bathroom": (2.5, 4.5),
}
SCENES_PER_KIND = 30
SPLIT_RANGES: dict[str, range] = {
    "train": range(1, 21),
    "val": range(21, 26),
    "test": range(26, 31),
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


@dataclass(frozen=True, kw_only=True)
class Layout:
    """A planned room: outline, walls, look and every placement."""

    name: str
    kind: str
    size: tuple[float, float]
    #: Rectangle cut out of the bounding box for L-shaped rooms, or None.
    cut: Rect | None
    style: Style
    placements: tuple[Placement, ...] = field(default_factory=tuple)
    #: Flat rugs: (rectangle, rgb); drawn on the floor, blocking nothing.
    rugs: tuple[tuple[Rect, tuple[float, float, float]], ...] = ()

    def walls(self) -> list[tuple[tuple[float, float], tuple[float, float], tuple[float, float]]]:
        """Wall segments as (start, end, inward unit normal), counter-clockwise."""
        return _walls(self.size, self.cut)

    def inside(self, x: float, y: float) -> bool:
        """Whether a floor point lies inside the room outline."""
        return _inside_room(self.size, self.cut, (x, y, x, y))


def scene_seed(name: str, attempt: int = 0) -> int:
    """Stable 64-bit seed from a scene name (independent of Python's hash randomisation)."""
    digest = hashlib.sha256(f"mjnav/{name}/{attempt}".encode()).digest()
    return int.from_bytes(digest[:8], "little")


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
    index = int(idx)
    return kind, index


# ----------------------------------------------------------------------------- geometry helpers


def _walls(size: tuple[float, float], cut: Rect | None):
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


def _inside_room(size: tuple[float, float], cut: Rect | None, r: Rect, margin: float = 0.0) -> bool:
    w, d = size
    if r[0] < margin or r[1] < margin or r[2] > w - margin or r[3] > d - margin:
        return False
    if cut is not None:
        c = (cut[0] - margin, cut[1] - margin, cut[2] + margin, cut[3] + margin)
        if _overlap(r, c):
            return False
    return True


def _overlap(a: Rect, b: Rect) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _grow(r: Rect, m: float) -> Rect:
    return (r[0] - m, r[1] - m, r[2] + m, r[3] + m)


def _yaw_of(normal: tuple[float, float]) -> int:
    return round(math.atan2(normal[1], normal[0]) / (math.pi / 2)) % 4


def _rot(yaw: int, dx: float, dy: float) -> tuple[float, float]:
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][yaw % 4]
    return (c * dx - s * dy, s * dx + c * dy)


# ----------------------------------------------------------------------------- the planner


class _Planner:
    """Greedy, seeded placement with footprints, front clearances and reserved zones."""

    def __init__(self, name: str, kind: str, rng: np.random.Generator):
        self.name, self.kind, self.rng = name, kind, rng
        lo, hi = ROOM_SIZES[kind]
        w = round(round(float(rng.uniform(lo, hi)) / 0.05) * 0.05, 2)
        d = round(round(float(rng.uniform(lo, hi)) / 0.05) * 0.05, 2)
        self.size = (w, d)
        self.cut: Rect | None = None
        if kind != "bathroom" and min(w, d) >= 4.5 and rng.random() < 0.35:
            cw = round(round(float(rng.uniform(0.3, 0.42)) * w / 0.05) * 0.05, 2)
            cd = round(round(float(rng.uniform(0.3, 0.42)) * d / 0.05) * 0.05, 2)
            xs = (0.0, cw) if rng.random() < 0.5 else (round(w - cw, 2), w)
            ys = (0.0, cd) if rng.random() < 0.5 else (round(d - cd, 2), d)
            self.cut = (xs[0], ys[0], xs[1], ys[1])
        self.walls = _walls(self.size, self.cut)
        self.placements: list[Placement] = []
        self.blocked: list[Rect] = []  # floor footprints of things that stand on the floor
        self.keepout: list[Rect] = []  # zones that must stay free (door swings, fronts)
        self.surfaces: list[tuple[Placement, list[Rect]]] = []  # host, occupied spots on top
        self.counts: dict[str, int] = {}
        self.rugs: list[tuple[Rect, tuple[float, float, float]]] = []

    # -- naming and bookkeeping

    def _name(self, base: str) -> str:
        n = self.counts.get(base, 0)
        self.counts[base] = n + 1
        return f"{base}_{n}"

    def _tint(self, spread: float = 0.12) -> tuple[float, float, float]:
        t = 1.0 + self.rng.uniform(-spread, spread, size=3)
        return (float(t[0]), float(t[1]), float(t[2]))

    def add(
        self,
        prefab: str,
        pos: tuple[float, float, float],
        yaw: int,
        *,
        category: str | None = None,
        scale: float = 1.0,
        tint: tuple[float, float, float] | None = None,
        floor: bool = True,
        front_clear: float = 0.0,
    ) -> Placement:
        name = self._name(category or prefab)
        p = Placement(
            name=name,
            prefab=prefab,
            category=category,
            pos=(round(pos[0], 4), round(pos[1], 4), round(pos[2], 4)),
            yaw=yaw % 4,
            scale=round(scale, 4),
            tint=tint or self._tint(),
        )
        self.placements.append(p)
        if floor:
            fp = p.footprint()
            self.blocked.append(fp)
            if front_clear > 0:
                self.keepout.append(self._front_zone(p, front_clear))
        if PREFABS[prefab].surface is not None:
            self.surfaces.append((p, []))
        return p

    def _front_zone(self, p: Placement, depth: float) -> Rect:
        pre = PREFABS[p.prefab]
        half = pre.depth * p.scale / 2
        fx, fy = _rot(p.yaw, half + depth / 2, 0.0)
        w = pre.width * p.scale
        dx, dy = (depth, w) if p.yaw % 2 == 0 else (w, depth)
        cx, cy = p.pos[0] + fx, p.pos[1] + fy
        return (cx - dx / 2, cy - dy / 2, cx + dx / 2, cy + dy / 2)

    def fits(self, fp: Rect, front: Rect | None = None, ignore_keepout: bool = False) -> bool:
        # Touching is fine: shrink by 5 mm so abutting modules and float noise do not collide.
        fp = _grow(fp, -0.005)
        front = None if front is None else _grow(front, -0.005)
        if not _inside_room(self.size, self.cut, fp):
            return False
        if any(_overlap(fp, b) for b in self.blocked):
            return False
        if not ignore_keepout and any(_overlap(fp, k) for k in self.keepout):
            return False
        if front is not None:
            if not _inside_room(self.size, self.cut, front, margin=0.0):
                return False
            if any(_overlap(front, b) for b in self.blocked):
                return False
        return True

    # -- placing against walls

    def wall_slots(self, width: float, *, min_wall: float = 0.0):
        """Random candidate (segment index, offset of the item's centre along it)."""
        order = self.rng.permutation(len(self.walls))
        for i in order:
            p0, p1, _ = self.walls[i]
            length = math.dist(p0, p1)
            if length < max(width, min_wall):
                continue
            for _ in range(6):
                yield int(i), float(self.rng.uniform(width / 2, length - width / 2))

    def on_wall(
        self,
        prefab: str,
        seg: int,
        along: float,
        *,
        category: str | None = None,
        scale: float = 1.0,
        front_clear: float = 0.5,
        gap: float = 0.0,
        commit: bool = True,
        ignore_keepout: bool = False,
    ) -> Placement | None:
        p0, p1, n = self.walls[seg]
        pre = PREFABS[prefab]
        t = ((p1[0] - p0[0]) / math.dist(p0, p1), (p1[1] - p0[1]) / math.dist(p0, p1))
        off = pre.depth * scale / 2 + gap
        x = p0[0] + t[0] * along + n[0] * off
        y = p0[1] + t[1] * along + n[1] * off
        yaw = _yaw_of(n)
        cand = Placement(
            name="?", prefab=prefab, category=category, pos=(x, y, 0.0), yaw=yaw, scale=scale
        )
        fp = cand.footprint()
        front = self._front_zone(cand, front_clear) if front_clear > 0 else None
        if not self.fits(fp, front, ignore_keepout=ignore_keepout):
            return None
        if not commit:
            return cand
        return self.add(
            prefab, (x, y, 0.0), yaw, category=category, scale=scale, front_clear=front_clear
        )

    def facing(self, host: Placement, prefab: str, *, front_clear: float = 0.5) -> Placement | None:
        """Place against the wall opposite `host`'s wall, as close to straight across as fits."""
        want = (host.yaw + 2) % 4
        for seg, (p0, p1, n) in enumerate(self.walls):
            if _yaw_of(n) != want:
                continue
            length = math.dist(p0, p1)
            t = ((p1[0] - p0[0]) / length, (p1[1] - p0[1]) / length)
            across = (host.pos[0] - p0[0]) * t[0] + (host.pos[1] - p0[1]) * t[1]
            half = PREFABS[prefab].width / 2
            for shift in (0.0, 0.4, -0.4, 0.8, -0.8, 1.2, -1.2):
                along = min(max(across + shift, half), length - half)
                got = self.on_wall(prefab, seg, along, front_clear=front_clear)
                if got is not None:
                    return got
        return None

    def rug(self, centre: tuple[float, float], size: tuple[float, float]) -> None:
        """A flat rug (under the agent's notice: it blocks nothing), clipped to the room."""
        x0, y0 = centre[0] - size[0] / 2, centre[1] - size[1] / 2
        rect = (x0, y0, x0 + size[0], y0 + size[1])
        if _inside_room(self.size, self.cut, rect, margin=0.3):
            palette = [
                (0.55, 0.18, 0.15),
                (0.20, 0.30, 0.50),
                (0.65, 0.60, 0.50),
                (0.25, 0.40, 0.30),
                (0.45, 0.40, 0.55),
            ]
            rgb = palette[int(self.rng.integers(len(palette)))]
            self.rugs.append((tuple(round(v, 4) for v in rect), rgb))

    def try_wall(
        self,
        prefab: str,
        *,
        category: str | None = None,
        front_clear: float = 0.5,
        scale: float = 1.0,
    ):
        pre = PREFABS[prefab]
        for seg, along in self.wall_slots(pre.width * scale):
            got = self.on_wall(
                prefab, seg, along, category=category, front_clear=front_clear, scale=scale
            )
            if got is not None:
                return got
        return None

    def try_free(
        self, prefab: str, *, category: str | None = None, margin: float = 0.6, scale: float = 1.0
    ):
        """Place away from walls (tables, floor lamps) with `margin` of free floor around it."""
        w, d = self.size
        for _ in range(40):
            yaw = int(self.rng.integers(0, 4))
            x = float(self.rng.uniform(0.3, w - 0.3))
            y = float(self.rng.uniform(0.3, d - 0.3))
            cand = Placement(
                name="?", prefab=prefab, category=category, pos=(x, y, 0.0), yaw=yaw, scale=scale
            )
            fp = cand.footprint()
            if not self.fits(fp) or not _inside_room(self.size, self.cut, fp, margin=margin):
                continue
            if any(_overlap(_grow(fp, margin), b) for b in self.blocked):
                continue
            return self.add(prefab, (x, y, 0.0), yaw, category=category, scale=scale)
        return None

    def try_corner(self, prefab: str, *, category: str | None = None, scale: float = 1.0):
        """Place into a room corner, with a little air to both walls."""
        pre = PREFABS[prefab]
        half = max(pre.depth, pre.width) * scale / 2 + 0.05
        pts = [seg[0] for seg in self.walls]
        for i in self.rng.permutation(len(pts)):
            cx, cy = pts[i]
            for sx in (1, -1):
                for sy in (1, -1):
                    x, y = cx + sx * half, cy + sy * half
                    cand = Placement(
                        name="?",
                        prefab=prefab,
                        category=category,
                        pos=(x, y, 0.0),
                        yaw=0,
                        scale=scale,
                    )
                    if self.fits(cand.footprint()):
                        yaw = (
                            _yaw_of((float(sx), 0.0))
                            if self.rng.random() < 0.5
                            else _yaw_of((0.0, float(sy)))
                        )
                        return self.add(prefab, (x, y, 0.0), yaw, category=category, scale=scale)
        return None

    def beside(
        self,
        host: Placement,
        prefab: str,
        side: int,
        *,
        category: str | None = None,
        gap: float = 0.05,
        front_clear: float = 0.3,
    ):
        """Place against the same wall as `host`, to its left (+1) or right (-1), backs aligned."""
        hp, pre = PREFABS[host.prefab], PREFABS[prefab]
        along = side * (hp.width * host.scale / 2 + gap + pre.width / 2)
        back = -(hp.depth * host.scale / 2) + pre.depth / 2
        dx, dy = _rot(host.yaw, back, along)
        x, y = host.pos[0] + dx, host.pos[1] + dy
        cand = Placement(name="?", prefab=prefab, category=category, pos=(x, y, 0.0), yaw=host.yaw)
        front = self._front_zone(cand, front_clear) if front_clear > 0 else None
        if not self.fits(cand.footprint(), front):
            return None
        return self.add(prefab, (x, y, 0.0), host.yaw, category=category, front_clear=front_clear)

    # -- small objects

    def on_surface(
        self,
        prefab: str,
        *,
        category: str | None = None,
        hosts: tuple[str, ...] | None = None,
        scale: float | None = None,
        front_only: bool = False,
    ) -> Placement | None:
        """Stand a small object on a free spot of a random surface whose prefab is in `hosts`."""
        pre = PREFABS[prefab]
        s = float(self.rng.uniform(0.9, 1.12)) if scale is None else scale
        cands = [i for i, (h, _) in enumerate(self.surfaces) if hosts is None or h.prefab in hosts]
        for i in self.rng.permutation(len(cands)) if cands else []:
            host, taken = self.surfaces[cands[i]]
            hp = PREFABS[host.prefab]
            hx, hy = hp.depth * host.scale / 2 - 0.04, hp.width * host.scale / 2 - 0.04
            for _ in range(12):
                yaw = (
                    (host.yaw + int(self.rng.integers(-1, 2))) % 4
                    if category != "Laptop"
                    else host.yaw
                )
                ox, oy = pre.depth * s / 2, pre.width * s / 2
                if (yaw - host.yaw) % 2:
                    ox, oy = oy, ox
                if ox > hx or oy > hy:
                    continue
                # Local offsets in the host frame; front-only keeps the object near the open side.
                # Pillows cover the head end of a bed: keep objects on its foot end.
                lx_lo = (hx - 2 * ox) * 0.2 if front_only or host.prefab == "bed" else -hx + ox
                lx = float(self.rng.uniform(min(lx_lo, hx - ox), hx - ox))
                ly = float(self.rng.uniform(-hy + oy, hy - oy))
                dx, dy = _rot(host.yaw, lx, ly)
                x, y = host.pos[0] + dx, host.pos[1] + dy
                wx, wy = (ox, oy) if host.yaw % 2 == 0 else (oy, ox)
                spot = (x - wx, y - wy, x + wx, y + wy)
                if any(_overlap(_grow(spot, 0.02), t) for t in taken):
                    continue
                taken.append(spot)
                z = host.pos[2] + hp.surface * host.scale
                return self.add(prefab, (x, y, z), yaw, category=category, scale=s, floor=False)
        return None

    def switch_near(self, door: Placement) -> Placement | None:
        """A light switch on the wall beside a door, at 1.2 m."""
        dp = PREFABS["door"]
        for side in self.rng.permutation([1, -1]):
            along = side * (dp.width / 2 + 0.2)
            dx, dy = _rot(door.yaw, -dp.depth / 2 + PREFABS["LightSwitch"].depth / 2, along)
            x, y = door.pos[0] + dx, door.pos[1] + dy
            if self._on_wall_line(x, y, door.yaw) and not self._wall_point_blocked(x, y, door):
                switch = self.add(
                    "LightSwitch", (x, y, 1.2), door.yaw, category="LightSwitch", floor=False
                )
                self.keepout.append(self._front_zone(switch, 0.8))
                return switch
        return None

    def _on_wall_line(self, x: float, y: float, yaw: int) -> bool:
        for p0, p1, n in self.walls:
            if _yaw_of(n) != yaw:
                continue
            if (
                abs(n[0]) > 0.5
                and abs(x - p0[0]) < 0.05
                and min(p0[1], p1[1]) + 0.1 < y < max(p0[1], p1[1]) - 0.1
            ):
                return True
            if (
                abs(n[1]) > 0.5
                and abs(y - p0[1]) < 0.05
                and min(p0[0], p1[0]) + 0.1 < x < max(p0[0], p1[0]) - 0.1
            ):
                return True
        return False

    def _wall_point_blocked(self, x: float, y: float, door: Placement) -> bool:
        probe = (x - 0.3, y - 0.3, x + 0.3, y + 0.3)
        own = door.footprint()
        return any(_overlap(probe, b) for b in self.blocked if b != own)

    def door(self, want: set[str]) -> Placement | None:
        """A closed door on a wall, its swing zone kept free, with a light switch beside it."""
        for seg, along in self.wall_slots(PREFABS["door"].width + 0.6, min_wall=1.6):
            got = self.on_wall("door", seg, along, front_clear=1.0)
            if got is not None:
                if "LightSwitch" in want:
                    self.switch_near(got)
                return got
        return None

    def build(self) -> Layout:
        r = self.rng
        floors = [
            ((0.55, 0.38, 0.22), (0.50, 0.34, 0.20), 8.0),  # oak boards
            ((0.82, 0.80, 0.76), (0.70, 0.69, 0.66), 6.0),  # pale tiles
            ((0.35, 0.25, 0.18), (0.30, 0.21, 0.15), 8.0),  # dark wood
            ((0.62, 0.62, 0.60), (0.45, 0.45, 0.44), 5.0),  # grey stone
            ((0.70, 0.58, 0.42), (0.64, 0.52, 0.37), 8.0),  # light wood
        ]
        walls = [
            (0.90, 0.88, 0.82),
            (0.80, 0.85, 0.88),
            (0.88, 0.82, 0.74),
            (0.78, 0.84, 0.76),
            (0.93, 0.93, 0.93),
        ]
        f1, f2, tiles = floors[int(r.integers(len(floors)))]
        if self.kind == "bathroom":
            f1, f2, tiles = (0.85, 0.86, 0.88), (0.62, 0.66, 0.72), 4.0
        style = Style(
            floor_rgb=f1,
            floor_rgb2=f2,
            floor_tiles=tiles,
            wall_rgb=walls[int(r.integers(len(walls)))],
            ceiling_rgb=(0.95, 0.95, 0.94),
        )
        return Layout(
            name=self.name,
            kind=self.kind,
            size=self.size,
            cut=self.cut,
            style=style,
            placements=tuple(self.placements),
            rugs=tuple(self.rugs),
        )


# ----------------------------------------------------------------------------- kinds


def _optional(rng: np.random.Generator, kind: str) -> set[str]:
    """Target categories this scene will hold: all of the kind's, minus a few dropped at random."""
    cats = list(TARGETS_BY_KIND[kind])
    keep = {c for c in cats if rng.random() > 0.2}
    while len(keep) < max(MIN_TARGETS[kind] + 1, 3) and len(keep) < len(cats):
        keep.add(cats[int(rng.integers(len(cats)))])
    if kind == "bathroom":
        keep = set(cats)
    return keep


def _kitchen(pl: _Planner, want: set[str]) -> None:
    r = pl.rng
    pl.door(want)
    # The counter run along the longest wall that can take it, starting in a corner.
    order = sorted(range(len(pl.walls)), key=lambda i: -math.dist(pl.walls[i][0], pl.walls[i][1]))
    modules = ["counter", "sink", "counter", "stove", "counter"]
    if r.random() < 0.5:
        modules.insert(int(r.integers(0, len(modules) + 1)), "counter")
    if r.random() < 0.5:
        modules.reverse()
    placed_run = False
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
                dx, dy = _rot(host.yaw, 0.02, 0.0)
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
        placed_run = True
        break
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


def _occupy_all(pl: _Planner, host: Placement) -> None:
    for h, taken in pl.surfaces:
        if h is host:
            taken.append(_grow(host.footprint(), 1.0))


def _stove_top(pl: _Planner, stove: Placement) -> None:
    """Four burners on the stove top (cookware stays on the counters: a pot on a burner would
    hide that burner from every view, and every target instance must be findable)."""
    top = PREFABS["stove"].surface
    for lx, ly in ((-0.13, -0.18), (-0.13, 0.18), (0.13, -0.18), (0.13, 0.18)):
        dx, dy = _rot(stove.yaw, lx, ly)
        pos = (stove.pos[0] + dx, stove.pos[1] + dy, top)
        pl.add("StoveBurner", pos, stove.yaw, category="StoveBurner", floor=False, tint=(1, 1, 1))
    _occupy_all(pl, stove)


def _chairs_around(pl: _Planner, table: Placement, n: int) -> None:
    tp, cp = PREFABS["dining_table"], PREFABS["Chair"]
    placed = 0
    for k in pl.rng.permutation(4):
        if placed >= n:
            break
        half = (tp.depth if k % 2 == 0 else tp.width) / 2
        lx, ly = _rot(int(k), half + cp.depth / 2 - 0.1, 0.0)
        dx, dy = _rot(table.yaw, lx, ly)
        x, y = table.pos[0] + dx, table.pos[1] + dy
        yaw = (table.yaw + int(k) + 2) % 4  # face the table
        cand = Placement(name="?", prefab="Chair", category="Chair", pos=(x, y, 0.0), yaw=yaw)
        if pl.fits(cand.footprint()):
            pl.add("Chair", (x, y, 0.0), yaw, category="Chair")
            placed += 1


def _living_room(pl: _Planner, want: set[str]) -> None:
    r = pl.rng
    pl.door(want)
    sofa = pl.try_wall("sofa", front_clear=1.2)
    if sofa is not None:
        # Coffee table in front of the sofa.
        dx, dy = _rot(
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
        dx, dy = _rot(sofa.yaw, PREFABS["sofa"].depth / 2 + 0.75, 0.0)
        rw, rd = float(r.uniform(1.6, 2.4)), float(r.uniform(1.2, 1.8))
        pl.rug((sofa.pos[0] + dx, sofa.pos[1] + dy), (rd, rw) if sofa.yaw % 2 == 0 else (rw, rd))
    if tv is not None and "Television" in want:
        dx, dy = _rot(tv.yaw, -0.05, 0.0)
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
            dx, dy = _rot(desk.yaw, PREFABS["desk"].depth / 2 + 0.15, 0.0)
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


def _bedroom(pl: _Planner, want: set[str]) -> None:
    r = pl.rng
    pl.door(want)
    bed = pl.try_wall("bed", front_clear=0.6)
    if bed is not None and r.random() < 0.7:
        dx, dy = _rot(bed.yaw, 0.35, 0.0)
        rw, rd = float(r.uniform(1.9, 2.4)), float(r.uniform(1.4, 1.8))
        pl.rug((bed.pos[0] + dx, bed.pos[1] + dy), (rd, rw) if bed.yaw % 2 == 0 else (rw, rd))
    if bed is not None:
        for side in r.permutation([1, -1]):
            pl.beside(bed, "nightstand", int(side), front_clear=0.3)
            if r.random() < 0.5:
                break
    desk = pl.try_wall("desk", front_clear=0.8)
    if desk is not None and "Chair" in want:
        dx, dy = _rot(desk.yaw, PREFABS["desk"].depth / 2 + 0.15, 0.0)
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


def _bathroom(pl: _Planner, want: set[str]) -> None:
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


def _plan_once(name: str, attempt: int) -> Layout:
    kind, _ = parse_name(name)
    rng = np.random.default_rng(scene_seed(name, attempt))
    pl = _Planner(name, kind, rng)
    want = _optional(rng, kind)
    _KIND_PLANS[kind](pl, want)
    return pl.build()


def plan(name: str, attempt: int | None = None) -> Layout:
    """Plan the layout of scene `name`.

    With ``attempt=None`` (the scene's layout) the first candidate layout that passes
    ``findable`` is taken, so the choice depends only on the name; an explicit `attempt` returns
    that candidate unchecked.
    """
    if attempt is not None:
        return _plan_once(name, attempt)
    for k in range(50):
        layout = _plan_once(name, k)
        if not unfindable(layout):
            return layout
    raise RuntimeError(f"no layout of {name} passed the findability check")  # pragma: no cover


def _boxes(layout: Layout) -> np.ndarray:
    """(N, 6) boxes x0, y0, z0, x1, y1, z1 of walls and of everything standing on the floor
    (up to its surface, where it has one)."""
    t = WALL_THICKNESS
    out = []
    for p0, p1, n in layout.walls():
        xs, ys = sorted((p0[0], p1[0])), sorted((p0[1], p1[1]))
        ox, oy = -n[0] * t, -n[1] * t
        out.append(
            (
                min(xs[0], xs[0] + ox),
                min(ys[0], ys[0] + oy),
                0.0,
                max(xs[1], xs[1] + ox),
                max(ys[1], ys[1] + oy),
                WALL_HEIGHT,
            )
        )
    for p in layout.placements:
        if p.pos[2] == 0.0:
            x0, y0, x1, y1 = p.footprint()
            pre = PREFABS[p.prefab]
            # What stands on a surface is seen over it (a bed's headboard is only at its head).
            top = p.pos[2] + (pre.surface if pre.surface is not None else pre.height) * p.scale
            out.append((x0, y0, 0.0, x1, y1, top))
    return np.array(out, dtype=float)


def _segments_hit(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """For segments a[i]-b (3D), whether each crosses any box (slab test), as (len(a),)."""
    d = b[None, :] - a  # (P, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / np.where(d == 0, 1e-12, d)
        t0 = (boxes[None, :, :3] - a[:, None, :]) * inv[:, None, :]
        t1 = (boxes[None, :, 3:] - a[:, None, :]) * inv[:, None, :]
    enter = np.minimum(t0, t1).max(axis=2)
    leave = np.maximum(t0, t1).min(axis=2)
    return ((enter < leave) & (leave > 0.0) & (enter < 1.0)).any(axis=1)


def unfindable(layout: Layout, *, reach: float = 1.3, clearance: float = 0.26) -> list[str]:
    """Target instances the agent probably cannot see from within reach: a conservative 2.5D
    stand-in for the simulator's ray casts (footprint boxes, eye at 1.5 m), used to reject
    candidate layouts. The simulator's visibility is the ground truth; tests check it."""
    boxes = _boxes(layout)
    w, d = layout.size
    gx, gy = np.meshgrid(
        np.arange(1, int(w / GRID) + 1) * GRID,
        np.arange(1, int(d / GRID) + 1) * GRID,
        indexing="ij",
    )
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    dx = np.maximum(
        np.maximum(boxes[None, :, 0] - pts[:, None, 0], 0), pts[:, None, 0] - boxes[None, :, 3]
    )
    dy = np.maximum(
        np.maximum(boxes[None, :, 1] - pts[:, None, 1], 0), pts[:, None, 1] - boxes[None, :, 4]
    )
    free = (np.hypot(dx, dy).min(axis=1) >= clearance) & np.array(
        [layout.inside(x, y) for x, y in pts]
    )
    keys = {(round(x / GRID), round(y / GRID)) for (x, y), f in zip(pts, free, strict=True) if f}
    best: set[tuple[int, int]] = set()
    seen: set[tuple[int, int]] = set()
    for k in keys:
        if k in seen:
            continue
        comp, stack = {k}, [k]
        seen.add(k)
        while stack:
            i, j = stack.pop()
            for n in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if n in keys and n not in seen:
                    seen.add(n)
                    comp.add(n)
                    stack.append(n)
        if len(comp) > len(best):
            best = comp
    if not best:
        return [p.name for p in layout.placements if p.category]
    comp_pts = np.array(sorted(best), dtype=float) * GRID
    eyes = np.concatenate([comp_pts, np.full((len(comp_pts), 1), EYE_HEIGHT)], axis=1)
    floor_idx = {p.name: i for i, p in enumerate(q for q in layout.placements if q.pos[2] == 0.0)}
    n_walls = len(layout.walls())
    bad = []
    for p in layout.placements:
        if not p.category:
            continue
        centre = np.array([p.pos[0], p.pos[1], p.pos[2] + PREFABS[p.prefab].height * p.scale / 2])
        near = np.hypot(comp_pts[:, 0] - centre[0], comp_pts[:, 1] - centre[1]) <= reach
        if not near.any():
            bad.append(p.name)
            continue
        others = boxes
        if p.name in floor_idx:  # a floor object's own box contains its centre
            others = np.delete(boxes, n_walls + floor_idx[p.name], axis=0)
        if _segments_hit(eyes[near], centre, others).all():
            bad.append(p.name)
    return bad


def targets_present(layout: Layout) -> list[str]:
    """Target categories of the layout's kind that have at least one instance, in kind order."""
    cats = {p.category for p in layout.placements if p.category}
    return [c for c in TARGETS_BY_KIND[layout.kind] if c in cats]
