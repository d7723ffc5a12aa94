"""Plane and space geometry shared by the layout, the simulator and navigation (pure numpy).

Boxes on the floor are rows ``(xmin, ymin, xmax, ymax)``; boxes in space are rows
``(xmin, ymin, zmin, xmax, ymax, zmax)``.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable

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
