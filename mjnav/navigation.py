"""Navigation on top of the simulator: the reachable lattice, geodesic fields, shortest paths.

Poses reachable by the actions are exact (``mjnav.rules.LatticePose``). Shortest paths are A* over
(position, yaw) on the env's own action graph (``LatticePose.after``); pitch changes commute with
every other action, so they are added at the goal, where the cheapest horizon that sees the target
is chosen. Its heuristic is a lower bound of two parts: the forward steps that the geodesic field
to the cells that might see the target asks for (``NavMesh._might_see``: within reach, and not
hidden behind one box from the whole cell), plus the turns that a relaxed search over (cell,
heading) needs (``NavMesh.turn_bounds``). Both keep A* exact; they keep it fast in houses, where a
target behind a wall used to make the whole lattice around it look close.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

from mjnav import _model_cache, geometry
from mjnav._cache import LRU
from mjnav.rules import (
    AGENT_RADIUS,
    EYE_HEIGHT,
    MOVES,
    PITCH_LEVELS,
    SQRT_HALF,
    STEP,
    VISIBILITY_DISTANCE,
    YAW_STEP,
    Action,
    LatticePose,
    Pose,
    look_actions,
)
from mjnav.sim import Simulator

#: The actions A* expands (looks commute with them and are added at the goal).
_MOVES = (Action.MOVE_AHEAD, Action.ROTATE_LEFT, Action.ROTATE_RIGHT)
#: Height (m) from which a ray-blocking box takes part in ``NavMesh._might_see``.
_TALL_BOX = 1.0
#: ``NavMesh.turn_bounds`` where no relaxed path reaches the goal.
UNREACHED = np.iinfo(np.int32).max


def _move_offsets(res: float) -> list[list[tuple[int, int]]]:
    """Per heading, the cell offsets a MOVE_AHEAD can land on from any point of a cell.

    A coordinate that changes by d cells (2.5 or 1.77 here, never a whole number) ends in the
    cell floor(d) or floor(d) + 1 from its own; one that does not change stays in its cell (its
    lattice offsets, hence its float, are untouched).
    """
    out = []
    for xs, xd, ys, yd in MOVES:
        per_axis = []
        for steps, diagonals in ((xs, xd), (ys, yd)):
            if steps == diagonals == 0:
                per_axis.append((0,))
            else:
                d = STEP * (steps + diagonals * SQRT_HALF) / res
                if d == math.floor(d):
                    raise ValueError(f"a step of {d} cells: turn_bounds needs a fractional one")
                per_axis.append((math.floor(d), math.floor(d) + 1))
        out.append([(di, dj) for di in per_axis[0] for dj in per_axis[1]])
    return out


def _closure(reached: np.ndarray, free: np.ndarray, offsets: list[tuple[int, int]]) -> np.ndarray:
    """Every free cell from which moves by `offsets` through free cells reach `reached`."""
    nx, ny = reached.shape
    out = reached.copy()
    while True:
        grown = out.copy()
        for di, dj in offsets:  # a cell whose move lands on a reached cell is reached
            src = out[max(di, 0) : nx + min(di, 0), max(dj, 0) : ny + min(dj, 0)]
            grown[max(-di, 0) : nx + min(-di, 0), max(-dj, 0) : ny + min(-dj, 0)] |= src
        grown &= free
        if (grown == out).all():
            return out
        out = grown


@dataclass
class _SceneGrid:
    """The scene-only part of a navmesh: the geodesic grid, its free masks, the start lattice,
    and the per-category target points and fields (filled on demand)."""

    nx: int
    ny: int
    cells: np.ndarray
    free_strict: np.ndarray
    free_relaxed: np.ndarray
    reachable: np.ndarray | None = None
    fields: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    points: dict[int, np.ndarray] = field(default_factory=dict)
    turns: dict[int, np.ndarray] = field(default_factory=dict)  # in memory only (cheap to make)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The grid as named arrays (for the disk cache, ``_model_cache.store_arrays``)."""
        out = {
            "shape": np.array([self.nx, self.ny]),
            "cells": self.cells,
            "free_strict": self.free_strict,
            "free_relaxed": self.free_relaxed,
        }
        if self.reachable is not None:
            out["reachable"] = self.reachable
        for cat, (heur, succ) in self.fields.items():
            out[f"heuristic_{cat}"], out[f"success_{cat}"] = heur, succ
        for cat, pts in self.points.items():
            out[f"points_{cat}"] = pts
        return out

    @classmethod
    def from_arrays(cls, a: dict[str, np.ndarray]) -> _SceneGrid:
        """The grid ``to_arrays`` wrote (KeyError or ValueError for arrays that are not one)."""
        nx, ny = (int(v) for v in a["shape"])
        grid = cls(nx, ny, *_frozen(a["cells"], a["free_strict"], a["free_relaxed"]))
        if grid.cells.shape != (nx * ny, 2) or grid.free_strict.shape != (nx, ny):
            raise ValueError("stored navmesh arrays of another shape")
        if "reachable" in a:
            (grid.reachable,) = _frozen(a["reachable"])
        for name, value in a.items():
            kind, _, cat = name.partition("_")
            if kind == "heuristic":
                grid.fields[int(cat)] = _frozen(value, a[f"success_{cat}"])
            elif kind == "points":
                grid.points[int(cat)] = _frozen(value)[0]
        return grid

    @classmethod
    def of(cls, sim: Simulator, resolution: float) -> _SceneGrid:
        w, d = sim.scene.layout.size
        nx, ny = math.ceil(w / resolution), math.ceil(d / resolution)
        xs = (np.arange(nx) + 0.5) * resolution
        ys = (np.arange(ny) + 0.5) * resolution
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        cells = np.stack([gx.ravel(), gy.ravel()], axis=1)
        clearance = geometry.clearance(cells, sim.obstacles)
        inside = np.array([sim.scene.layout.inside(x, y) for x, y in cells])
        # Strict: the disc fits at the cell centre. Relaxed: the disc fits somewhere in the cell,
        # so every free continuous position lies in a relaxed-free cell (admissible heuristic).
        free_strict = (inside & (clearance >= AGENT_RADIUS)).reshape(nx, ny)
        free_relaxed = (inside & (clearance >= AGENT_RADIUS - resolution * SQRT_HALF)).reshape(
            nx, ny
        )
        return cls(nx, ny, *_frozen(cells, free_strict, free_relaxed))


def _stored_or_new(sim: Simulator, resolution: float) -> _SceneGrid:
    """The scene's grid from the disk cache (as a process that met the scene before left it),
    or computed."""
    stored = _model_cache.load_arrays(sim.scene.key, resolution)
    if stored is not None:
        try:
            return _SceneGrid.from_arrays(stored)
        except (KeyError, ValueError, TypeError):
            pass  # arrays that are not a grid: computed again (and replaced)
    return _SceneGrid.of(sim, resolution)


def _frozen(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """`arrays` made read-only: they are shared by every navmesh of the scene in the process."""
    for a in arrays:
        a.flags.writeable = False
    return arrays


#: Cell size of the geodesic grid in metres (distance fields, A*'s heuristic, DTS).
CELL = 0.1
#: Entries of each of a navmesh's pose memos (visibility, moves, geodesics).
MEMO_ENTRIES = 20_000
#: Scene grids per (scene recipe, resolution), shared by the navmeshes of this process.
_GRIDS: LRU[tuple, _SceneGrid] = LRU(128)


class NavMesh:
    """Everything about moving around one scene that does not depend on the episode.

    Args:
        sim: The scene's simulator.
    """

    def __init__(self, sim: Simulator):
        self.sim = sim
        self.res = resolution = CELL
        # Pose-keyed memos: they grow with the episodes, so they live and die with this navmesh;
        # bounded (about 0.4 kB an entry: ~24 MB for all three when full, after long use).
        self._visible_cache: LRU[tuple, bool] = LRU(MEMO_ENTRIES)
        self._move_cache: LRU[tuple, bool] = LRU(MEMO_ENTRIES)
        self._geodesic_cache: LRU[tuple, float] = LRU(MEMO_ENTRIES)
        # What depends on the scene alone (grids, start lattice, fields: about 1 MB) is shared by
        # every navmesh of the same scene recipe in this process, so a scene met again is cheap.
        key = None if sim.scene.key is None else (sim.scene.key, resolution)
        self._grid = grid = _GRIDS.get_or_make(key, lambda: _stored_or_new(sim, resolution))
        self.nx, self.ny, self.cells = grid.nx, grid.ny, grid.cells
        self.free_strict, self.free_relaxed = grid.free_strict, grid.free_relaxed
        self._fields, self._points, self._turns = grid.fields, grid.points, grid.turns

    # ------------------------------------------------------------------------- the start lattice

    def reachable_points(self) -> np.ndarray:
        """Free 0.25 m lattice points in the largest region connected by MOVE_AHEAD, as (N, 2)."""
        if self._grid.reachable is None:
            (self._grid.reachable,) = _frozen(self._largest_component())
            self._persist()
        return self._grid.reachable

    def _largest_component(self) -> np.ndarray:
        sim = self.sim
        pts = sim.grid_points()
        free = geometry.clearance(pts, sim.obstacles) >= AGENT_RADIUS
        free &= np.array([sim.scene.layout.inside(x, y) for x, y in pts])
        keys = [(round(x / STEP), round(y / STEP)) for i, (x, y) in enumerate(pts) if free[i]]

        def connected(a: tuple[int, int], b: tuple[int, int]) -> bool:
            return sim.path_free(a[0] * STEP, a[1] * STEP, b[0] * STEP, b[1] * STEP)

        best = geometry.largest_component(keys, connected)
        return np.array(best, dtype=float).reshape(-1, 2) * STEP

    # ------------------------------------------------------------------------- visibility

    def can_move(self, lp: LatticePose) -> bool:
        """Whether MOVE_AHEAD from `lp` succeeds (memoised per exact position and heading)."""

        def free() -> bool:
            nxt = lp.after(Action.MOVE_AHEAD)
            return self.sim.path_free(lp.x, lp.y, nxt.x, nxt.y)

        return self._move_cache.get_or_make(lp.key()[:-1], free)

    def visible(self, lp: LatticePose, category: int) -> bool:
        """Whether an instance of `category` is visible from `lp` (memoised per exact pose)."""
        return self._visible_cache.get_or_make(
            (*lp.key(), category),
            lambda: bool(self.sim.visible_instances(lp.pose(), category=category)),
        )

    def target_points(self, category: int) -> np.ndarray:
        """Probe points of every instance of `category`, as (N, 3)."""
        got = self._points.get(category)
        if got is None:
            sim = self.sim
            pts = [sim.instance_points[i] for i in sim.instances_of(category)]
            (got,) = _frozen(np.concatenate(pts) if pts else np.zeros((0, 3)))
            self._points[category] = got
        return got

    def near_target(self, x: float, y: float, category: int) -> bool:
        pts = self.target_points(category)
        return bool(len(pts)) and bool(
            (np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= VISIBILITY_DISTANCE).any()
        )

    def view_spot(self, instance: int) -> LatticePose | None:
        """A reachable lattice pose from which `instance` is visible, or None if there is none.

        Tries reachable points nearest the instance first, the heading that faces it first.
        """
        sim = self.sim
        pts = sim.instance_points[instance]
        cat = sim.instance_category[instance]
        reach = self.reachable_points()
        d = np.min(
            np.hypot(reach[:, None, 0] - pts[None, :, 0], reach[:, None, 1] - pts[None, :, 1]),
            axis=1,
        )
        centre = pts.mean(axis=0)
        for k in np.argsort(d, kind="stable"):
            if d[k] > VISIBILITY_DISTANCE:
                break
            x, y = float(reach[k, 0]), float(reach[k, 1])
            facing = round(math.degrees(math.atan2(centre[1] - y, centre[0] - x)) / YAW_STEP) % 8
            for dyaw in (0, 1, -1, 2, -2, 3, -3, 4):
                for pitch in (0, 1, 2, -1):
                    lp = LatticePose(x, y, yaw=(facing + dyaw) % 8, pitch=pitch)
                    if instance in sim.visible_instances(lp.pose(), category=cat):
                        return lp
        return None

    # ------------------------------------------------------------------------- geodesic fields

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        i = min(max(int(x / self.res), 0), self.nx - 1)
        j = min(max(int(y / self.res), 0), self.ny - 1)
        return i, j

    def fields(self, category: int) -> tuple[np.ndarray, np.ndarray]:
        """(heuristic field, success field) for a target category, in metres per grid cell.

        The heuristic field is the geodesic distance over relaxed-free cells to any cell within
        1.5 m of a target probe point (a lower bound, used by A*). The success field is the
        geodesic distance over strictly free cells to cells from which a target point is within
        1.5 m and unoccluded (``distance_to_success``).
        """
        got = self._fields.get(category)
        if got is None:
            pts = self.target_points(category)
            if not len(pts):
                raise ValueError(
                    f"no instance of category {category} in scene {self.sim.scene.name}"
                )
            dmin = np.full(len(self.cells), np.inf)
            for p in pts:
                dmin = np.minimum(dmin, np.hypot(self.cells[:, 0] - p[0], self.cells[:, 1] - p[1]))
            near = dmin.reshape(self.nx, self.ny)
            goal_relaxed = self.free_relaxed & self._might_see(category)
            heur = geometry.grid_distances(
                self.free_relaxed, goal_relaxed, self.res, cut_corners=True
            )
            goal_strict = np.zeros_like(self.free_strict)
            cand = np.argwhere(self.free_strict & (near <= VISIBILITY_DISTANCE))
            for i, j in cand:
                x, y = self.cells[i * self.ny + j]
                goal_strict[i, j] = self._sees_any(x, y, category)
            succ = geometry.grid_distances(
                self.free_strict, goal_strict, self.res, cut_corners=False
            )
            got = _frozen(heur, succ)
            self._fields[category] = got
            self._persist()
        return got

    def _might_see(self, category: int) -> np.ndarray:
        """bool (nx, ny): the cells where some position might see `category` (A*'s goal).

        A cell counts when a target point lies within 1.5 m plus half the cell's diagonal of its
        centre (so within 1.5 m of some position in it) and no single ray-blocking box at least
        ``_TALL_BOX`` tall hides that point from every eye position in the cell. The shadow of a
        convex box seen from a point is convex, so the box hides it from the whole square of eye
        positions when it hides it from the four corners. Without the box test, a target behind a
        wall made every cell across the wall a goal, and A* searched the whole lattice there: a
        house path of 31 actions took 40 s.
        """
        sim = self.sim
        boxes, owner = sim.ray_blocking_boxes()
        # Tall boxes only (walls, cabinets, fridges: 1 m or more): a small one seldom hides a
        # point from a whole cell, and fewer boxes keep the test cheap (any subset keeps the
        # goal a superset of the cells that see).
        tall = boxes[:, 5] - boxes[:, 2] >= _TALL_BOX
        boxes, owner = boxes[tall], owner[tall]
        reach = VISIBILITY_DISTANCE + self.res * SQRT_HALF
        flat_free = self.free_relaxed.ravel()
        out = np.zeros(self.nx * self.ny, dtype=bool)
        corners = np.array([(0, 0), (1, 0), (0, 1), (1, 1)], dtype=float)
        for inst in sim.instances_of(category):
            for p in sim.instance_points[inst]:
                d = np.hypot(self.cells[:, 0] - p[0], self.cells[:, 1] - p[1])
                cand = np.flatnonzero((d <= reach) & flat_free & ~out)
                if not len(cand):
                    continue
                lo, hi = p[:2] - reach - self.res, p[:2] + reach + self.res
                sel = (
                    (owner != inst)
                    & (boxes[:, 0] < hi[0])
                    & (boxes[:, 3] > lo[0])
                    & (boxes[:, 1] < hi[1])
                    & (boxes[:, 4] > lo[1])
                )
                if not sel.any():
                    out[cand] = True
                    continue
                i, j = np.divmod(cand, self.ny)
                xy = (np.stack([i, j], axis=1)[:, None, :] + corners[None]) * self.res
                eyes = np.concatenate([xy, np.full((*xy.shape[:2], 1), EYE_HEIGHT)], axis=2)
                cross = geometry.segments_cross_each_box(eyes.reshape(-1, 3), p, boxes[sel])
                hidden = cross.reshape(len(cand), 4, -1).all(axis=1).any(axis=1)
                out[cand[~hidden]] = True
        return out.reshape(self.nx, self.ny)

    def _persist(self) -> None:
        """Write the scene grid to the disk cache (after it gained a field or its lattice)."""
        _model_cache.store_arrays(self.sim.scene.key, self.res, self._grid.to_arrays())

    def _sees_any(self, x: float, y: float, category: int) -> bool:
        """Line of sight from the eye at (x, y) to a target point within 1.5 m, any direction."""
        return bool(
            self.sim.visible_instances(Pose(x, y, 0.0, 0.0), category=category, in_frustum=False)
        )

    def distance_to_success(self, lp: LatticePose, category: int) -> float:
        """Geodesic metres to the nearest position that sees a target within 1.5 m; 0 if visible."""
        if self.visible(lp, category):
            return 0.0
        # The geodesic part depends on the position only (not on yaw or pitch): memoise it, since
        # the env asks at every step and most steps turn or look without moving.
        return self._geodesic_cache.get_or_make(
            (*lp.key()[:-2], category), lambda: self._geodesic(lp, category)
        )

    def _geodesic(self, lp: LatticePose, category: int) -> float:
        """Geodesic metres from `lp`'s position to the success field of `category` (uncached)."""
        _, succ = self.fields(category)
        # The agent's own cell can be blocked at its centre although the agent fits where it
        # stands (cells are 0.1 m, positions are exact): step to the best nearby free cell.
        i0, j0 = self._cell(lp.x, lp.y)
        best = math.inf
        for i in range(max(i0 - 2, 0), min(i0 + 3, self.nx)):
            for j in range(max(j0 - 2, 0), min(j0 + 3, self.ny)):
                value = succ[i, j]
                if math.isfinite(value):
                    cx, cy = (i + 0.5) * self.res, (j + 0.5) * self.res
                    if (i, j) == (i0, j0) or self.sim.path_free(lp.x, lp.y, cx, cy):
                        best = min(best, float(value) + math.hypot(cx - lp.x, cy - lp.y))
        return best

    def turn_bounds(self, category: int) -> np.ndarray:
        """A lower bound on the turns any path needs from each (heading, cell) to see `category`.

        int32 [8, nx, ny]; ``UNREACHED`` where even the relaxed moves below never get there. It is
        the 0-1 shortest path, turns costing 1 and moves 0, over relaxed moves: from a cell, a
        MOVE_AHEAD at heading k may land in every cell that a 0.25 m step from any point of the
        cell can reach (two per coordinate that changes, ``_move_offsets``), if that cell is
        relaxed-free; the goal is the heuristic field's (``_might_see``, any heading). Every real
        path maps onto a relaxed one with the same turns, so a path from a pose needs at least
        this many turns, and at least the heuristic field's forward steps besides: A* adds the
        two (``shortest_path``), so that poses facing away from the goal rank behind the ones
        facing it.
        """
        got = self._turns.get(category)
        if got is None:
            heur, _ = self.fields(category)
            free = self.free_relaxed
            reached = np.broadcast_to(free & (heur == 0.0), (8, self.nx, self.ny)).copy()
            offsets = _move_offsets(self.res)
            bound = np.full((8, self.nx, self.ny), UNREACHED, dtype=np.int32)
            turns = 0
            while True:
                for k in range(8):
                    reached[k] = _closure(reached[k], free, offsets[k])
                bound[reached & (bound == UNREACHED)] = turns
                grown = reached | np.roll(reached, 1, axis=0) | np.roll(reached, -1, axis=0)
                if (grown == reached).all():
                    break
                reached, turns = grown, turns + 1
            (got,) = _frozen(bound)
            self._turns[category] = got
        return got

    # ------------------------------------------------------------------------- shortest paths

    def shortest_path(
        self,
        start: LatticePose,
        category: int,
        *,
        max_expansions: int = 300_000,
        count_turns: bool = True,
    ) -> list[int] | None:
        """Optimal action sequence from `start` to a pose that sees `category` (DONE excluded).

        ``count_turns=False`` leaves the turns out of A*'s heuristic (the same optimal length,
        found with many more expansions; for tests). Returns None if no such pose is reachable
        within `max_expansions` A* expansions.
        """
        heur, _ = self.fields(category)
        turns = self.turn_bounds(category) if count_turns else None
        slack = 2 * self.res
        # The heuristic: forward steps the geodesic field asks for, plus the turns that
        # ``turn_bounds`` asks for (each bounds the actions of its own kind, so the sum is a lower
        # bound). The position's part is memoised per search by its offsets from the start's
        # origin (exact, and the search meets a position at up to 8 headings).
        h_memo: dict[tuple[int, int, int, int], tuple[int, int, int]] = {}
        near_memo: dict[tuple[int, int, int, int], bool] = {}

        def h(lp: LatticePose) -> int:
            key = lp.offsets()
            got = h_memo.get(key)
            if got is None:
                i, j = self._cell(lp.x, lp.y)
                g = float(heur[i, j])
                steps = (
                    10**6 if not math.isfinite(g) else max(0, math.ceil((g - slack) / STEP - 1e-9))
                )
                got = h_memo[key] = (steps, i, j)
            steps, i, j = got
            if turns is None:
                return steps
            t = int(turns[lp.yaw, i, j])
            return 10**6 if t == UNREACHED else steps + t

        def near(lp: LatticePose) -> bool:
            # Whether any heading and horizon here could see the target: a target point within
            # 1.5 m whose ray hits it first, frustum aside (``_sees_any``: a superset of
            # ``visible`` at every heading and horizon, so the probes below skip only misses).
            key = lp.offsets()
            got = near_memo.get(key)
            if got is None:
                x, y = lp.x, lp.y
                got = self.near_target(x, y, category) and self._sees_any(x, y, category)
                near_memo[key] = got
            return got

        pitch_order = sorted(PITCH_LEVELS, key=lambda p: abs(p - start.pitch))
        root = start
        key0 = (*root.offsets(), root.yaw)
        best_g = {key0: 0}
        parent: dict[tuple, tuple[tuple, int] | None] = {key0: None}
        counter = 0
        heap: list = [(h(root), 0, counter, key0, root, None)]
        expanded = 0
        while heap:
            _f, neg_g, _, key, lp, goal_pitch = heapq.heappop(heap)
            g = -neg_g
            if goal_pitch is not None:
                return self._unwind(parent, key, start.pitch, goal_pitch)
            if g > best_g.get(key, math.inf):
                continue
            expanded += 1
            if expanded > max_expansions:
                return None
            if near(lp):
                for pitch in pitch_order:
                    probe = lp.with_pitch(pitch)
                    if self.visible(probe, category):
                        cost = g + abs(pitch - start.pitch)
                        counter += 1
                        heapq.heappush(heap, (cost, -cost, counter, key, lp, pitch))
                        break
            for action in _MOVES:
                nxt = lp.after(action)
                nkey = (*nxt.offsets(), nxt.yaw)
                ng = g + 1
                if ng >= best_g.get(nkey, math.inf):
                    continue
                if action == Action.MOVE_AHEAD and not self.can_move(lp):
                    continue
                best_g[nkey] = ng
                parent[nkey] = (key, int(action))
                counter += 1
                heapq.heappush(heap, (ng + h(nxt), -ng, counter, nkey, nxt, None))
        return None

    @staticmethod
    def _unwind(parent: dict, key: tuple, pitch0: int, pitch1: int) -> list[int]:
        actions: list[int] = []
        node = parent[key]
        while node is not None:
            key, action = node
            actions.append(action)
            node = parent[key]
        actions.reverse()
        return actions + [int(a) for a in look_actions(pitch0, pitch1)]
