"""docs/spec.md §3 motion and camera, checked on the compiled model with the test's own geometry.

- MOVE_AHEAD moves exactly 0.25 m along the heading at all 8 headings, or, when the agent's 0.2 m
  disc would touch an obstacle on the way, leaves the pose unchanged and fails; the clearance is
  computed here from the model's geom boxes, not with ``mjnav``'s own collision functions.
- ROTATE_* change the yaw by 45 deg; LOOK_* change the horizon by 30 deg within [-30, 60] and fail
  at the limits.
- The camera: a depth image equals ``mujoco.mj_ray`` distances from an eye at 1.5 m through the
  pixels of a 90 deg vertical-FOV square pinhole built here.

Internals touched (the only ones): ``env.unwrapped.world.sim.model`` (the compiled ``MjModel``).
"""

from __future__ import annotations

import math

import gymnasium
import mujoco
import numpy as np
import pytest
from spec_geometry import SceneGeometry

import mjnav
from mjnav import Action

SCENE = "kitchen_02"
RADIUS = 0.2
STEP = 0.25


class Geometry(SceneGeometry):
    """The scene's obstacle boxes (tests/spec_geometry.py) and clearance along a segment."""

    @staticmethod
    def clearance(p: np.ndarray, boxes: np.ndarray) -> float:
        return SceneGeometry.box_clearance(float(p[0]), float(p[1]), boxes)

    def segment_clearance(self, p0, p1, boxes: np.ndarray) -> float:
        """Minimum clearance along p0-p1, sampled every 5 mm (under-estimates by < 3 mm)."""
        q = p0 + np.linspace(0.0, 1.0, 51)[:, None] * (p1 - p0)
        dx = np.maximum(
            np.maximum(boxes[None, :, 0] - q[:, 0, None], 0.0), q[:, 0, None] - boxes[None, :, 2]
        )
        dy = np.maximum(
            np.maximum(boxes[None, :, 1] - q[:, 1, None], 0.0), q[:, 1, None] - boxes[None, :, 3]
        )
        return float(np.hypot(dx, dy).min())


def make_env(**kw):
    kw.setdefault("observations", ("target",))
    kw.setdefault("render_size", 32)
    kw.setdefault("compute_optimal_length", False)
    return gymnasium.make(mjnav.ENV_ID, scenes=[SCENE], **kw)


@pytest.fixture(scope="module")
def env():
    e = make_env()
    e.reset(seed=0, options={"scene": SCENE})
    yield e
    e.close()


@pytest.fixture(scope="module")
def geo(env):
    return Geometry(env.unwrapped.world.sim.model)


def open_spot(geo: Geometry, margin: float) -> tuple[float, float]:
    """A floor point (on a 5 cm grid, off the 0.25 m lattice) with clearance >= margin."""
    xs = np.arange(0.33, 10.0, 0.05)
    for x in xs:
        for y in xs:
            if (
                geo.on_floor(x, y)
                and geo.clearance(np.array([x, y]), geo.wide) >= margin
                and geo.on_floor(x + margin, y)
                and geo.on_floor(x - margin, y)
            ):
                return round(float(x), 4), round(float(y), 4)
    raise AssertionError("no open floor spot")


def test_move_ahead_is_exactly_a_quarter_metre_at_every_heading(env, geo):
    """Eight headings, diagonals included, from a spot with room all around (docs/spec.md §3)."""
    x, y = open_spot(geo, RADIUS + STEP + 0.05)
    for k in range(8):
        for pitch in (0.0, 60.0):
            env.reset(seed=0, options={"scene": SCENE, "start_pose": (x, y, 45.0 * k, pitch)})
            _, r, term, trunc, info = env.step(Action.MOVE_AHEAD)
            assert info["last_action_success"] and not (term or trunc)
            nx, ny, yaw, p = info["pose"]
            a = math.radians(45 * k)
            assert nx == pytest.approx(x + STEP * math.cos(a), abs=1e-9)
            assert ny == pytest.approx(y + STEP * math.sin(a), abs=1e-9)
            assert math.hypot(nx - x, ny - y) == pytest.approx(STEP, abs=1e-9)
            assert (yaw, p) == (45.0 * k, pitch)
            assert r == pytest.approx(-0.001)


def test_many_moves_succeed_or_fail_by_clearance(env, geo):
    """A seeded walk: every MOVE_AHEAD whose path keeps > 0.2 m from all geoms succeeds by exactly
    0.25 m; every one whose destination overlaps furniture or walls fails and keeps the pose; the
    agent never overlaps an obstacle."""
    rng = np.random.default_rng(0)
    x, y = open_spot(geo, RADIUS + 0.05)
    env.reset(seed=0, options={"scene": SCENE, "start_pose": (x, y, 0.0, 0.0)})
    pose = (x, y, 0.0, 0.0)
    seen = {"ok": 0, "blocked": 0}
    for _ in range(400):
        a = Action.MOVE_AHEAD if rng.random() < 0.6 else Action(int(rng.integers(1, 3)))
        _, _, _, _, info = env.step(a)
        if a == Action.MOVE_AHEAD:
            p0 = np.array(pose[:2])
            h = math.radians(pose[2])
            p1 = p0 + STEP * np.array([math.cos(h), math.sin(h)])
            free = geo.segment_clearance(p0, p1, geo.wide) > RADIUS + 0.005
            hit = geo.clearance(p1, geo.narrow) < RADIUS - 0.005 or not geo.on_floor(*p1)
            if free and geo.on_floor(*p1):
                assert info["last_action_success"], (pose, "free path refused")
                assert info["pose"][:2] == pytest.approx(tuple(p1), abs=1e-9)
                seen["ok"] += 1
            elif hit:
                assert not info["last_action_success"], (pose, "move into an obstacle")
                assert info["pose"] == pose
                seen["blocked"] += 1
        pose = info["pose"]
        assert geo.clearance(np.array(pose[:2]), geo.narrow) >= RADIUS - 1e-9
        if info["episode_length"] >= 90:
            env.reset(seed=0, options={"scene": SCENE, "start_pose": pose})
    assert seen["ok"] >= 40 and seen["blocked"] >= 20, seen


def test_moves_near_obstacles_by_clearance(env, geo):
    """Starts near obstacles (3 cm grid), all headings, classified with the test's geometry:
    a path whose clearance stays in (0.205, 0.30) m succeeds; a destination at 0.10-0.195 m from
    furniture fails; free start and destination with the path grazing a corner (< 0.195 m) fails.
    """
    rng = np.random.default_rng(0)
    lo, hi = geo.wide[:, :2].min(axis=0), geo.wide[:, 2:].max(axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], 0.03), np.arange(lo[1], hi[1], 0.03))
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    d = np.stack([pts[:, 0, None] - geo.wide[None, :, 2], geo.wide[None, :, 0] - pts[:, 0, None]])
    dx = np.maximum(d.max(axis=0), 0.0)
    d = np.stack([pts[:, 1, None] - geo.wide[None, :, 3], geo.wide[None, :, 1] - pts[:, 1, None]])
    dy = np.maximum(d.max(axis=0), 0.0)
    clear = np.hypot(dx, dy).min(axis=1)
    near = pts[(clear > RADIUS + 0.005) & (clear < RADIUS + 0.12)]
    near = near[rng.permutation(len(near))]
    want = {"free": 0, "end_hits": 0, "grazes": 0}
    for x, y in near:
        if want["free"] >= 8 and want["end_hits"] >= 8 and want["grazes"] >= 3:
            break
        if not geo.on_floor(x, y):
            continue
        k = int(rng.integers(8))
        h = math.radians(45 * k)
        p0 = np.array([x, y])
        p1 = p0 + STEP * np.array([math.cos(h), math.sin(h)])
        seg_wide = geo.segment_clearance(p0, p1, geo.wide)
        seg_narrow = geo.segment_clearance(p0, p1, geo.narrow)
        end = geo.clearance(p1, geo.narrow)
        if RADIUS + 0.005 < seg_wide < RADIUS + 0.1 and geo.on_floor(*p1):
            cls, ok = "free", True
        elif 0.1 < end < RADIUS - 0.005:
            cls, ok = "end_hits", False
        elif end > RADIUS + 0.005 and seg_narrow < RADIUS - 0.005:
            cls, ok = "grazes", False
        else:
            continue
        if want[cls] >= 8:
            continue
        pose = (round(float(x), 4), round(float(y), 4), 45.0 * k, 0.0)
        env.reset(seed=0, options={"scene": SCENE, "start_pose": pose})
        _, _, _, _, info = env.step(Action.MOVE_AHEAD)
        assert info["last_action_success"] == ok, (cls, pose)
        if not ok:
            assert info["pose"] == pose
        want[cls] += 1
    assert want["free"] >= 8 and want["end_hits"] >= 8 and want["grazes"] >= 2, want


def test_rotations_are_45_degrees(env, geo):
    x, y = open_spot(geo, RADIUS + 0.05)
    env.reset(seed=0, options={"scene": SCENE, "start_pose": (x, y, 90.0, 30.0)})
    yaws = []
    for a in [Action.ROTATE_LEFT] * 9 + [Action.ROTATE_RIGHT] * 3:
        _, _, _, _, info = env.step(a)
        assert info["last_action_success"]
        assert info["pose"][0] == x and info["pose"][1] == y and info["pose"][3] == 30.0
        yaws.append(info["pose"][2] % 360)
    want = [(90 + 45 * i) % 360 for i in range(1, 10)] + [
        (90 + 45 * 9 - 45 * i) % 360 for i in (1, 2, 3)
    ]
    assert yaws == pytest.approx(want)


def test_look_steps_30_degrees_within_minus_30_and_60(env, geo):
    x, y = open_spot(geo, RADIUS + 0.05)
    env.reset(seed=0, options={"scene": SCENE, "start_pose": (x, y, 0.0, 0.0)})
    seq = [
        (Action.LOOK_DOWN, 30.0, True),
        (Action.LOOK_DOWN, 60.0, True),
        (Action.LOOK_DOWN, 60.0, False),
        (Action.LOOK_UP, 30.0, True),
        (Action.LOOK_UP, 0.0, True),
        (Action.LOOK_UP, -30.0, True),
        (Action.LOOK_UP, -30.0, False),
        (Action.LOOK_DOWN, 0.0, True),
    ]
    for a, pitch, ok in seq:
        _, r, term, trunc, info = env.step(a)
        assert (info["pose"][3], info["last_action_success"]) == (pitch, ok), a
        assert info["pose"][:3] == (x, y, 0.0)
        assert r == pytest.approx(-0.001) and not (term or trunc)


# ----------------------------------------------------------------------------- camera


def _expected_depth(geo: Geometry, pose, size: int, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """Depth along the optical axis at pixel centres (every `stride`), ray-cast from an eye at
    1.5 m through a square pinhole with a 90 deg vertical field of view; also the (row, col)."""
    x, y, yaw, pitch = pose
    yw, pt = math.radians(yaw), math.radians(pitch)
    fwd = np.array([math.cos(pt) * math.cos(yw), math.cos(pt) * math.sin(yw), -math.sin(pt)])
    right = np.array([math.sin(yw), -math.cos(yw), 0.0])
    up = np.cross(right, fwd)
    eye = np.array([x, y, 1.5])
    tan = math.tan(math.radians(90 / 2))
    out, idx = [], []
    geomid = np.zeros(1, dtype=np.int32)
    for r in range(stride // 2, size, stride):
        for c in range(stride // 2, size, stride):
            u = (2 * (c + 0.5) / size - 1) * tan
            v = (1 - 2 * (r + 0.5) / size) * tan
            ray = fwd + u * right + v * up
            t = mujoco.mj_ray(geo.m, geo.d, eye, ray, None, 1, geo.agent_body, geomid)
            out.append(t if t >= 0 else np.nan)  # distance in units of |ray|: depth = t (fwd = 1)
            idx.append((r, c))
    return np.array(out), np.array(idx)


def test_depth_matches_a_pinhole_at_eye_height_with_90_degree_fov(geo):
    size = 48
    e = make_env(observations=("depth", "rgb"), render_size=size)
    try:
        x, y = open_spot(geo, RADIUS + 0.05)
        for pose in [
            (x, y, 0.0, 0.0),
            (x, y, 135.0, 30.0),
            (x, y, 270.0, 60.0),
            (x, y, 45.0, -30.0),
        ]:
            obs, _ = e.reset(seed=0, options={"scene": SCENE, "start_pose": pose})
            assert obs["rgb"].shape == (size, size, 3) and obs["depth"].shape == (size, size)
            want, idx = _expected_depth(geo, pose, size, 4)
            got = obs["depth"][idx[:, 0], idx[:, 1]].astype(float)
            ok = np.isfinite(want)
            rel = np.abs(got[ok] - want[ok]) / want[ok]
            # Edges between surfaces differ by a pixel; the bulk must agree to 1%.
            assert np.mean(rel < 0.01) > 0.85, (pose, np.median(rel))
    finally:
        e.close()
