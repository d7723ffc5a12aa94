"""Plane and space geometry shared by the layout, the simulator and navigation (pure numpy).

Boxes on the floor are rows ``(xmin, ymin, xmax, ymax)``; boxes in space are rows
``(xmin, ymin, zmin, xmax, ymax, zmax)``.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable, Sequence

import numpy as np

Cell = tuple[int, int]
#: A wall as (start, end, inward unit normal), as ``mjnav.layout.Layout.walls`` gives them.
Wall = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]


# ----------------------------------------------------------------------------- the lattice


def lattice_points(width: float, depth: float, spacing: float) -> np.ndarray:
    """All points of the ``spacing`` lattice strictly inside a ``width`` x ``depth`` room's
    bounding box (origin at its corner), as (N, 2): the candidates for start poses and for the
    navmesh, whoever needs them (the planner's findability check and the simulator)."""
    xs = np.arange(1, math.floor(width / spacing - 1e-9) + 1) * spacing
    ys = np.arange(1, math.floor(depth / spacing - 1e-9) + 1) * spacing
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


# ----------------------------------------------------------------------------- distances


def box_distances(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance from each point (P, 2) to each floor box (N, 4), as (P, N); 0 inside a box."""
    dx = np.maximum(
        np.maximum(boxes[None, :, 0] - points[:, None, 0], 0.0),
        points[:, None, 0] - boxes[None, :, 2],
    )
    dy = np.maximum(
        np.maximum(boxes[None, :, 1] - points[:, None, 1], 0.0),
        points[:, None, 1] - boxes[None, :, 3],
    )
    return np.hypot(dx, dy)


#: Boxes per block in ``clearance``: a block's (P, 64) distances stay small where a house's full
#: (P, N) matrix (10 000 cells x 500 boxes) would not, for the same values 2x faster.
_CLEARANCE_BLOCK = 64


def clearance(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance from each point (P, 2) to the nearest floor box (N, 4); inf without boxes.

    The minimum of ``box_distances`` over the boxes, taken block by block: the same values bit
    for bit (a minimum does not depend on the grouping).
    """
    out = np.full(len(points), np.inf)
    for start in range(0, len(boxes), _CLEARANCE_BLOCK):
        block = box_distances(points, boxes[start : start + _CLEARANCE_BLOCK])
        np.minimum(out, block.min(axis=1), out=out)
    return out


def segment_box_distance(p0: np.ndarray, p1: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Exact distance from the segment p0-p1 (2,) to each floor box (N, 4), as (N,)."""
    ends = box_distances(np.stack([p0, p1]), boxes)
    dist = np.minimum(ends[0], ends[1])
    seg = p1 - p0
    seg_len2 = float(seg @ seg)
    if seg_len2 == 0.0:
        return dist
    # Corners to the segment.
    for cx, cy in ((0, 1), (2, 1), (2, 3), (0, 3)):
        c = boxes[:, [cx, cy]]
        t = np.clip(((c - p0) @ seg) / seg_len2, 0.0, 1.0)
        proj = p0 + t[:, None] * seg
        dist = np.minimum(dist, np.hypot(*(c - proj).T))
    # A segment crossing a box (slab test, closed boxes) has distance 0.
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(seg != 0, 1.0 / np.where(seg != 0, seg, 1.0), np.inf)
        t0 = (boxes[:, :2] - p0) * inv
        t1 = (boxes[:, 2:] - p0) * inv
    tmin = np.where(seg != 0, np.minimum(t0, t1), -np.inf)
    tmax = np.where(seg != 0, np.maximum(t0, t1), np.inf)
    inside_slab = np.where(seg != 0, True, (p0 >= boxes[:, :2]) & (p0 <= boxes[:, 2:]))
    enter, leave = tmin.max(axis=1), tmax.min(axis=1)
    crosses = inside_slab.all(axis=1) & (enter <= leave) & (leave >= 0.0) & (enter <= 1.0)
    return np.where(crosses, 0.0, dist)


def segments_cross_each_box(starts: np.ndarray, end: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """For segments starts[i]-end in space, whether each passes through the inside of each box.

    Args:
        starts: (P, 3) segment starts.
        end: (3,) the common end.
        boxes: (N, 6) boxes in space.

    Returns:
        (P, N) bool. Open boxes: a segment that only grazes a face does not cross.
    """
    d = end[None, :] - starts  # (P, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / np.where(d == 0, 1e-12, d)
        t0 = (boxes[None, :, :3] - starts[:, None, :]) * inv[:, None, :]
        t1 = (boxes[None, :, 3:] - starts[:, None, :]) * inv[:, None, :]
    enter = np.minimum(t0, t1).max(axis=2)
    leave = np.maximum(t0, t1).min(axis=2)
    return (enter < leave) & (leave > 0.0) & (enter < 1.0)


def segments_cross_boxes(starts: np.ndarray, end: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """For segments starts[i]-end in space, whether each passes through the inside of any box:
    (P,) bool (``segments_cross_each_box``, any box)."""
    return segments_cross_each_box(starts, end, boxes).any(axis=1)


# ----------------------------------------------------------------------------- walls


def wall_boxes(walls: Iterable[Wall], thickness: float, *, overlap: float = 0.0) -> np.ndarray:
    """Floor boxes (N, 4) of axis-aligned walls, `thickness` deep on their outer side.

    Args:
        walls: (start, end, inward unit normal) segments.
        thickness: Depth of each wall behind its segment.
        overlap: How far each box runs past both ends of its segment (closes the corners).
    """
    out = []
    for p0, p1, n in walls:
        xs, ys = sorted((p0[0], p1[0])), sorted((p0[1], p1[1]))
        if abs(n[0]) > 0.5:  # wall along y; outside is -n
            x_out = p0[0] - n[0] * thickness
            out.append((min(p0[0], x_out), ys[0] - overlap, max(p0[0], x_out), ys[1] + overlap))
        else:
            y_out = p0[1] - n[1] * thickness
            out.append((xs[0] - overlap, min(p0[1], y_out), xs[1] + overlap, max(p0[1], y_out)))
    return np.array(out, dtype=float).reshape(-1, 4)


# ----------------------------------------------------------------------------- graphs


def largest_component(
    nodes: Iterable[Cell], connected: Callable[[Cell, Cell], bool] | None = None
) -> list[Cell]:
    """The largest 4-connected set of grid cells, sorted.

    Args:
        nodes: The cells; ties between equally large components go to the one met first.
        connected: Whether an edge between two neighbouring cells is open (all are when None).
    """
    nodes = list(nodes)
    member = set(nodes)
    seen: set[Cell] = set()
    best: list[Cell] = []
    for start in nodes:
        if start in seen:
            continue
        comp, stack = [], [start]
        seen.add(start)
        while stack:
            i, j = cur = stack.pop()
            comp.append(cur)
            for n in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if n in member and n not in seen and (connected is None or connected(cur, n)):
                    seen.add(n)
                    stack.append(n)
        if len(comp) > len(best):
            best = comp
    return sorted(best)


def grid_distances(
    free: np.ndarray, goal: np.ndarray, res: float, *, cut_corners: bool
) -> np.ndarray:
    """Multi-source 8-connected geodesic distance (Dijkstra) from `goal` cells over `free` cells.

    Args:
        free: (nx, ny) bool, the cells that can be crossed.
        goal: (nx, ny) bool, the sources (only free ones count).
        res: Cell size in metres.
        cut_corners: Whether a diagonal step may pass between two blocked side cells.

    Returns:
        (nx, ny) metres, inf where no goal is reachable.
    """
    nx, ny = free.shape
    dist = np.full((nx, ny), np.inf)
    heap = [(0.0, int(i), int(j)) for i, j in np.argwhere(goal & free)]
    for _, i, j in heap:
        dist[i, j] = 0.0
    heapq.heapify(heap)
    diag = res * math.sqrt(2.0)
    steps = [(1, 0, res), (-1, 0, res), (0, 1, res), (0, -1, res),
             (1, 1, diag), (1, -1, diag), (-1, 1, diag), (-1, -1, diag)]  # fmt: skip
    free_l = free.tolist()
    dist_l = dist.tolist()
    while heap:
        dcur, i, j = heapq.heappop(heap)
        if dcur > dist_l[i][j]:
            continue
        for di, dj, cost in steps:
            ni, nj = i + di, j + dj
            if not (0 <= ni < nx and 0 <= nj < ny) or not free_l[ni][nj]:
                continue
            if di and dj and not cut_corners and not (free_l[i + di][j] and free_l[i][j + dj]):
                continue
            nd = dcur + cost
            if nd < dist_l[ni][nj]:
                dist_l[ni][nj] = nd
                heapq.heappush(heap, (nd, ni, nj))
    return np.array(dist_l)


# ----------------------------------------------------------------------------- cameras


def camera_frame(yaw_deg: float, pitch_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, right and up unit vectors of the camera for a heading and a horizon angle."""
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    fwd = np.array([cp * cy, cp * sy, -sp])
    right = np.array([sy, -cy, 0.0])
    up = np.array([cy * sp, sy * sp, cp])  # right x fwd, written out (np.cross costs ~60 us)
    return fwd, right, up


def camera_xmat(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """MuJoCo's ``cam_xmat`` (9,) for a heading and horizon: the camera looks along -z, +y up."""
    fwd, right, up = camera_frame(yaw_deg, pitch_deg)
    return np.stack([right, up, -fwd], axis=1).ravel()


def spheres_in_view(
    centres: np.ndarray, radii: np.ndarray, eye: np.ndarray, xmat: np.ndarray, tan_half: float
) -> np.ndarray:
    """Which spheres meet a square pinhole's view frustum (the near side: in front of the eye).

    Args:
        centres: (N, 3) sphere centres; ``radii`` (N,) their radii (0: always in view, e.g.
            planes, which ``geom_rbound`` gives 0).
        eye: the camera position; ``xmat`` its 3x3 frame, columns right, up, backward (MuJoCo).
        tan_half: tan of half the field of view (both axes).
    """
    right, up, fwd = xmat[:, 0], xmat[:, 1], -xmat[:, 2]
    rel = centres - eye
    z, xr, xu = rel @ fwd, np.abs(rel @ right), np.abs(rel @ up)
    t, r = tan_half, radii
    # A side plane |x| = t z; a centre's distance to it is (|x| - t z) / sqrt(1 + t^2).
    slack = r * math.sqrt(1.0 + t * t)
    inside = (z > -r) & (xr <= t * z + slack) & (xu <= t * z + slack)
    return inside | (r <= 0)


def spheres_screen_rect(
    centres: np.ndarray,
    radii: np.ndarray,
    eye: np.ndarray,
    xmat: np.ndarray,
    tan_half: float,
    size: int,
    pad: int = 2,
) -> tuple[int, int, int, int] | None:
    """A pixel rectangle that holds the image of every sphere, in GL order (origin bottom left).

    Conservative: each sphere is bounded by its box in the camera frame, whose image lies within
    the extreme ratios of its corners; `pad` pixels more on each side absorb rasterisation's
    rounding. A sphere that reaches the eye's plane could cover any pixel: the whole image.

    Args:
        centres, radii: (N, 3) and (N,) spheres; none, or all out of the image, gives None.
        eye, xmat, tan_half: the camera as in ``spheres_in_view``; ``size`` the square image's side.

    Returns:
        (left, bottom, width, height) within the image, or None for an empty image.
    """
    if not len(centres):
        return None
    cam = (centres - eye) @ xmat  # columns: right, up, backward
    z = -cam[:, 2]
    r = radii[:, None]
    depths = np.stack([z - radii, z + radii], axis=1)  # nearest and farthest of each box
    if (depths[:, 0] <= 1e-6).any():
        return (0, 0, size, size)
    lo = ((cam[:, :2] - r)[:, None, :] / depths[:, :, None]).min(axis=(0, 1))
    hi = ((cam[:, :2] + r)[:, None, :] / depths[:, :, None]).max(axis=(0, 1))
    lo_x, lo_y = lo
    hi_x, hi_y = hi
    half = size / 2

    def pixels(lo: float, hi: float) -> tuple[int, int]:
        a = math.floor((lo / tan_half + 1.0) * half) - pad
        b = math.ceil((hi / tan_half + 1.0) * half) + pad
        return max(a, 0), min(b, size)

    c0, c1 = pixels(float(lo_x), float(hi_x))
    r0, r1 = pixels(float(lo_y), float(hi_y))
    if c1 <= c0 or r1 <= r0:
        return None
    return (c0, r0, c1 - c0, r1 - r0)


# ----------------------------------------------------------------------------- doorways

#: An arc of headings in the floor plane, ``(centre, half width)`` in radians; a half width of
#: pi or more is every heading (``EVERY_HEADING``).
Arc = tuple[float, float]
EVERY_HEADING: Arc = (0.0, math.pi)
#: Slack that keeps the tests below conservative against rounding: radians for headings (GL
#: rasterises float32 vertices, ~1e-6 m at 10 m), metres for points in boxes.
_SLACK_RAD = 1e-6
_SLACK_M = 1e-6
#: Metres by which a doorway's gap grows before its arc is taken (float32 geometry in GL).
DOOR_PAD = 1e-3


def _wrap(angle):
    """Angles (a float or an array) in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def arc_intersection(a: Arc, b: Arc) -> Arc | None:
    """The headings in both arcs, or None when they share none. Each arc spans less than pi or
    is every heading, so two arcs meet in one piece at most."""
    if a[1] >= math.pi:
        return b
    if b[1] >= math.pi:
        return a
    c = a[0] + _wrap(b[0] - a[0])  # b's centre next to a's
    lo, hi = max(a[0] - a[1], c - b[1]), min(a[0] + a[1], c + b[1])
    if lo > hi + _SLACK_RAD:
        return None
    return ((lo + hi) / 2.0, max(hi - lo, 0.0) / 2.0 + _SLACK_RAD)


def rect_arc(eye: Sequence[float], rect: Sequence[float]) -> Arc:
    """The headings from floor point `eye` that pass through floor box `rect`: every heading
    from a point in it; seen from outside, a box spans less than pi around the heading to its
    centre, between the extreme headings of its corners."""
    ex, ey = eye[0], eye[1]
    x0, y0, x1, y1 = rect
    if x0 - _SLACK_M <= ex <= x1 + _SLACK_M and y0 - _SLACK_M <= ey <= y1 + _SLACK_M:
        return EVERY_HEADING
    centre = math.atan2((y0 + y1) / 2.0 - ey, (x0 + x1) / 2.0 - ex)
    offsets = [_wrap(math.atan2(y - ey, x - ex) - centre) for x in (x0, x1) for y in (y0, y1)]
    lo, hi = min(offsets), max(offsets)
    return (centre + (lo + hi) / 2.0, (hi - lo) / 2.0 + _SLACK_RAD)


def discs_in_arcs(
    eye: np.ndarray, centres: np.ndarray, radii: np.ndarray, arcs: np.ndarray
) -> np.ndarray:
    """Which floor discs (centres (N, 2), radii (N,)) a line from floor point `eye` with a
    heading in which arc (rows of (A, 2) centre, half width) can pass through: (N, A).

    A disc at distance d spans the half angle asin(r / d) around its heading; it meets an arc
    of half width h when the angle between the two headings is at most their sum, i.e. when
    ``dx cos c + dy sin c >= sqrt(d^2 - r^2) cos h - r sin h`` (the cosines of both sides,
    times d; both half widths are below pi / 2, so their sum is below pi). A disc that holds
    the eye, or an arc of half width pi / 2 or more, meets everything (so no precondition).
    """
    dx, dy = centres[:, 0] - float(eye[0]), centres[:, 1] - float(eye[1])
    tangent = np.sqrt(np.maximum(dx * dx + dy * dy - radii * radii, 0.0))
    c, h = arcs[:, 0], arcs[:, 1]
    along = dx[:, None] * np.cos(c) + dy[:, None] * np.sin(c)
    bound = tangent[:, None] * np.cos(h) - radii[:, None] * np.sin(h)
    meet = along >= bound - _SLACK_M
    # An arc half a turn wide or more (every heading, say) is taken as every heading.
    meet |= (h >= math.pi / 2)[None, :] | (tangent <= _SLACK_M)[:, None]
    return meet


def view_arc(xmat: np.ndarray, tan_half: float) -> Arc:
    """The headings (floor-plane directions) of the rays in a square pinhole's view; ``xmat``
    and ``tan_half`` as in ``spheres_in_view``. Every heading when the view holds the vertical
    (a horizon of 45 degrees or more at a 90 degree field of view).

    The view is the cone of its four corner rays; a cone that holds neither vertical direction
    projects onto the floor plane as the fan between its extreme corner headings.
    """
    (rx, ux, bx), (ry, uy, by), (rz, uz, bz) = np.asarray(xmat, dtype=float).reshape(3, 3).tolist()
    fx, fy, fz = -bx, -by, -bz  # MuJoCo's third column points backward
    t = tan_half
    for z in (fz, -fz):  # straight up, straight down
        if z > 0 and abs(rz) <= t * z + _SLACK_RAD and abs(uz) <= t * z + _SLACK_RAD:
            return EVERY_HEADING
    centre = math.atan2(fy, fx)
    offsets = [
        _wrap(math.atan2(fy + t * (a * ry + b * uy), fx + t * (a * rx + b * ux)) - centre)
        for a in (-1.0, 1.0)
        for b in (-1.0, 1.0)
    ]
    lo, hi = min(offsets), max(offsets)
    return (centre + (lo + hi) / 2.0, (hi - lo) / 2.0 + _SLACK_RAD)


def boxes_meet(boxes: np.ndarray, rects: np.ndarray, pad: float = 0.0) -> np.ndarray:
    """Which floor boxes (N, 4) meet which rectangles (R, 4), closed and grown by `pad`: (N, R)."""
    return (
        (boxes[:, None, 0] <= rects[None, :, 2] + pad)
        & (boxes[:, None, 2] >= rects[None, :, 0] - pad)
        & (boxes[:, None, 1] <= rects[None, :, 3] + pad)
        & (boxes[:, None, 3] >= rects[None, :, 1] - pad)
    )


class Doorways:
    """What an eye in a house can see of each room: its own rooms in every heading of the view,
    and another room along the headings of a straight line through a doorway in every wall on
    the way (portal visibility, as game engines cull rooms).

    Rooms are the cells of a house on the lines between them, walled on those lines floor to
    ceiling except at the doorways; a doorway is the floor box of its gap through the wall and
    joins the two cells it overlaps. A line of sight into another room crosses a doorway at every
    wall between, so its heading lies in the arc of each of them; a room is seen, if at all,
    along the headings that a chain of doorways from the eye's room leaves open. Conservative:
    furniture may hide what this counts as seen.

    Args:
        rooms: (R, 4) room cells.
        doorways: (D, 4) doorway boxes; each must overlap exactly two cells.
    """

    def __init__(self, rooms: np.ndarray, doorways: np.ndarray):
        self.rooms = np.asarray(rooms, dtype=float).reshape(-1, 4)
        self.doorways = np.asarray(doorways, dtype=float).reshape(-1, 4)
        #: Per room, the (doorway, room beyond) pairs.
        self.links: list[list[tuple[int, int]]] = [[] for _ in self.rooms]
        r = self.rooms
        for d, (x0, y0, x1, y1) in enumerate(self.doorways):
            wide = np.clip(np.minimum(x1, r[:, 2]) - np.maximum(x0, r[:, 0]), 0, None)
            deep = np.clip(np.minimum(y1, r[:, 3]) - np.maximum(y0, r[:, 1]), 0, None)
            joined = np.flatnonzero(wide * deep > 1e-9)
            if len(joined) != 2:
                raise ValueError(
                    f"doorway {d} {self.doorways[d].tolist()} overlaps {len(joined)} rooms; a "
                    "doorway joins exactly two"
                )
            a, b = (int(k) for k in joined)
            self.links[a].append((d, b))
            self.links[b].append((d, a))
        self._cells = self.rooms.tolist()
        pad = np.array([-DOOR_PAD, -DOOR_PAD, DOOR_PAD, DOOR_PAD])
        self._doors = (self.doorways + pad).tolist()  # arcs through the gaps, grown a little

    def rooms_of(self, eye: np.ndarray) -> list[int]:
        """The rooms whose closed cell holds floor point `eye` (two or more on a line between)."""
        ex, ey = float(eye[0]), float(eye[1])
        return [
            k
            for k, (x0, y0, x1, y1) in enumerate(self._cells)
            if x0 - _SLACK_M <= ex <= x1 + _SLACK_M and y0 - _SLACK_M <= ey <= y1 + _SLACK_M
        ]

    def sight_arcs(
        self, eye: np.ndarray, view: Arc = EVERY_HEADING
    ) -> tuple[list[int], list[list[Arc]]] | None:
        """The eye's rooms and, per room, the arcs of headings along which lines of sight from
        floor point `eye` within `view` reach into it: ``[view]`` for the eye's own rooms, one
        arc per open chain of doorways for the others, none for a room out of sight. None when
        `eye` lies in no room (nothing can be ruled out)."""
        start = self.rooms_of(eye)
        if not start:
            return None
        out: list[list[Arc]] = [[] for _ in self.rooms]
        for k in start:
            out[k].append(view)
        xy = (float(eye[0]), float(eye[1]))
        doors: dict[int, Arc] = {}  # the arcs of the doorways the search reaches
        within = sum(1 << k for k in start)  # a line that leaves the eye's rooms never re-enters
        stack = [(k, view, within) for k in start]
        while stack:
            room, arc, path = stack.pop()
            for d, other in self.links[room]:
                if path >> other & 1:
                    continue  # a straight line enters a convex room once
                door = doors.get(d)
                if door is None:
                    door = doors[d] = rect_arc(xy, self._doors[d])
                through = arc_intersection(arc, door)
                if through is not None:
                    out[other].append(through)
                    stack.append((other, through, path | 1 << other))
        return start, out
