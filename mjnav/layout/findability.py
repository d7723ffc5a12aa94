"""The planner's own visibility check: a conservative 2.5D stand-in for the simulator's ray casts.

Candidate layouts whose target instances it deems unfindable are rejected; the simulator's
visibility is the ground truth (``tests/mjnav/test_scenes.py`` checks every instance against it).
"""

from __future__ import annotations

import numpy as np

from mjnav import geometry
from mjnav.catalog import PREFABS
from mjnav.layout.types import WALL_HEIGHT, WALL_THICKNESS, Layout
from mjnav.rules import EYE_HEIGHT, STEP


def _boxes(layout: Layout) -> np.ndarray:
    """(N, 6) boxes x0, y0, z0, x1, y1, z1 of walls and of everything standing on the floor
    (up to its surface, where it has one)."""
    out = [(x0, y0, 0.0, x1, y1, WALL_HEIGHT) for x0, y0, x1, y1 in _wall_rects(layout)]
    for p in layout.placements:
        if p.pos[2] == 0.0:
            x0, y0, x1, y1 = p.footprint()
            pre = PREFABS[p.prefab]
            # What stands on a surface is seen over it (a bed's headboard is only at its head).
            top = p.pos[2] + (pre.surface if pre.surface is not None else pre.height) * p.scale
            out.append((x0, y0, 0.0, x1, y1, top))
    return np.array(out, dtype=float)


def _wall_rects(layout: Layout) -> list[list[float]]:
    """Floor boxes of the outer walls (no corner overlap) and of a house's interior pieces."""
    walls = [*layout.walls(), *layout.interior]
    return geometry.wall_boxes(walls, WALL_THICKNESS).tolist()


def free_region(
    layout: Layout, *, clearance: float = 0.26, boxes: np.ndarray | None = None
) -> np.ndarray:
    """The largest 4-connected region of free lattice points (N, 2), in metres: points inside the
    outline with `clearance` to every wall and floor footprint (``unfindable``'s boxes)."""
    boxes = _boxes(layout) if boxes is None else boxes
    pts = geometry.lattice_points(*layout.size, STEP)
    free = (geometry.clearance(pts, boxes[:, [0, 1, 3, 4]]) >= clearance) & np.array(
        [layout.inside(x, y) for x, y in pts]
    )
    keys = {(round(x / STEP), round(y / STEP)) for (x, y), f in zip(pts, free, strict=True) if f}
    best = geometry.largest_component(keys)
    return np.array(best, dtype=float).reshape(-1, 2) * STEP


def unfindable(layout: Layout, *, reach: float = 1.3, clearance: float = 0.26) -> list[str]:
    """Target instances the agent probably cannot see from within reach: footprint boxes, the
    eye at 1.5 m, lines of sight from the largest connected region of free lattice points.

    Args:
        layout: The candidate layout.
        reach: Horizontal distance from a lattice point within which an instance must be seen.
        clearance: Free radius a lattice point needs (a little more than the agent's disc).
    """
    boxes = _boxes(layout)
    comp_pts = free_region(layout, clearance=clearance, boxes=boxes)
    if not len(comp_pts):
        return [p.name for p in layout.placements if p.category]
    eyes = np.concatenate([comp_pts, np.full((len(comp_pts), 1), EYE_HEIGHT)], axis=1)
    floor_idx = {p.name: i for i, p in enumerate(q for q in layout.placements if q.pos[2] == 0.0)}
    n_walls = len(layout.walls()) + len(layout.interior)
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
        if geometry.segments_cross_boxes(eyes[near], centre, others).all():
            bad.append(p.name)
    return bad
