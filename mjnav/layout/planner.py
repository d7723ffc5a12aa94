"""The planner: greedy, seeded placement of prefabs against walls, in corners and on surfaces."""

from __future__ import annotations

import math

import numpy as np

from mjnav.catalog import PREFABS
from mjnav.layout.types import (
    FLOORS,
    ROOM_SIZES,
    WALLS,
    Layout,
    Placement,
    Rect,
    Style,
    grow,
    inside_room,
    overlap,
    room_walls,
    rot,
    yaw_of,
)


class Planner:
    """Greedy, seeded placement with footprints, front clearances and reserved zones."""

    def __init__(
        self,
        name: str,
        kind: str,
        rng: np.random.Generator,
        *,
        size: tuple[float, float] | None = None,
    ):
        """Args: `size`, a given rectangle (a house's room: no L-cut), else drawn from `rng`."""
        self.name, self.kind, self.rng = name, kind, rng
        self.cut: Rect | None = None
        if size is not None:
            w, d = size
        else:
            lo, hi = ROOM_SIZES[kind]
            w = round(round(float(rng.uniform(lo, hi)) / 0.05) * 0.05, 2)
            d = round(round(float(rng.uniform(lo, hi)) / 0.05) * 0.05, 2)
        self.size = (w, d)
        if size is None and kind != "bathroom" and min(w, d) >= 4.5 and rng.random() < 0.35:
            cw = round(round(float(rng.uniform(0.3, 0.42)) * w / 0.05) * 0.05, 2)
            cd = round(round(float(rng.uniform(0.3, 0.42)) * d / 0.05) * 0.05, 2)
            xs = (0.0, cw) if rng.random() < 0.5 else (round(w - cw, 2), w)
            ys = (0.0, cd) if rng.random() < 0.5 else (round(d - cd, 2), d)
            self.cut = (xs[0], ys[0], xs[1], ys[1])
        self.walls = room_walls(self.size, self.cut)
        self.placements: list[Placement] = []
        self.blocked: list[Rect] = []  # floor footprints of things that stand on the floor
        self.keepout: list[Rect] = []  # zones that must stay free (door swings, fronts)
        #: Zones nothing may cover, whatever a recipe's ``ignore_keepout`` (a house's doorways).
        self.hard_keepout: list[Rect] = []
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
        fx, fy = rot(p.yaw, half + depth / 2, 0.0)
        w = pre.width * p.scale
        dx, dy = (depth, w) if p.yaw % 2 == 0 else (w, depth)
        cx, cy = p.pos[0] + fx, p.pos[1] + fy
        return (cx - dx / 2, cy - dy / 2, cx + dx / 2, cy + dy / 2)

    def fits(self, fp: Rect, front: Rect | None = None, ignore_keepout: bool = False) -> bool:
        # Touching is fine: shrink by 5 mm so abutting modules and float noise do not collide.
        fp = grow(fp, -0.005)
        front = None if front is None else grow(front, -0.005)
        if not inside_room(self.size, self.cut, fp):
            return False
        if any(overlap(fp, b) for b in self.blocked):
            return False
        if any(overlap(fp, k) for k in self.hard_keepout):
            return False
        if not ignore_keepout and any(overlap(fp, k) for k in self.keepout):
            return False
        if front is not None:
            if not inside_room(self.size, self.cut, front, margin=0.0):
                return False
            if any(overlap(front, b) for b in self.blocked):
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
        yaw = yaw_of(n)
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
            if yaw_of(n) != want:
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
        if inside_room(self.size, self.cut, rect, margin=0.3):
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
            if not self.fits(fp) or not inside_room(self.size, self.cut, fp, margin=margin):
                continue
            if any(overlap(grow(fp, margin), b) for b in self.blocked):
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
                            yaw_of((float(sx), 0.0))
                            if self.rng.random() < 0.5
                            else yaw_of((0.0, float(sy)))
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
        dx, dy = rot(host.yaw, back, along)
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
                dx, dy = rot(host.yaw, lx, ly)
                x, y = host.pos[0] + dx, host.pos[1] + dy
                wx, wy = (ox, oy) if host.yaw % 2 == 0 else (oy, ox)
                spot = (x - wx, y - wy, x + wx, y + wy)
                if any(overlap(grow(spot, 0.02), t) for t in taken):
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
            dx, dy = rot(door.yaw, -dp.depth / 2 + PREFABS["LightSwitch"].depth / 2, along)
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
            if yaw_of(n) != yaw:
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
        return any(overlap(probe, b) for b in self.blocked if b != own)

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
        """The layout planned so far, with a floor and wall style drawn from the palettes."""
        r = self.rng
        f1, f2, tiles = FLOORS[int(r.integers(len(FLOORS)))]
        if self.kind == "bathroom":
            f1, f2, tiles = (0.85, 0.86, 0.88), (0.62, 0.66, 0.72), 4.0
        style = Style(
            floor_rgb=f1,
            floor_rgb2=f2,
            floor_tiles=tiles,
            wall_rgb=WALLS[int(r.integers(len(WALLS)))],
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
