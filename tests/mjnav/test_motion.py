"""Motion (docs/spec.md §3): the one transition ``LatticePose.after`` (exact lattice poses, the
pitch limits), then the env's moves, turns and looks, and its camera, checked on the compiled model
with the test's own geometry (``spec_geometry``), not with the navmesh:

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
from mjnav.rules import (
    PITCH_LEVELS,
    STEP,
    Action,
    LatticePose,
    Pose,
    look_actions,
)


def test_after_moves_a_step_along_every_heading():
    for k in range(8):
        lp = LatticePose(1.0, 2.0, yaw=k)
        nxt = lp.after(Action.MOVE_AHEAD)
        assert math.hypot(nxt.x - lp.x, nxt.y - lp.y) == pytest.approx(STEP, abs=1e-12)
        assert math.atan2(nxt.y - lp.y, nxt.x - lp.x) == pytest.approx(
            math.atan2(math.sin(k * math.pi / 4), math.cos(k * math.pi / 4)), abs=1e-12
        )
        assert (nxt.yaw, nxt.pitch) == (k, 0)


def test_after_turns_wrap_and_done_keeps_the_pose():
    lp = LatticePose(0.5, 0.5, yaw=7)
    assert lp.after(Action.ROTATE_LEFT).yaw == 0
    assert LatticePose(0.5, 0.5, yaw=0).after(Action.ROTATE_RIGHT).yaw == 7
    assert lp.after(Action.DONE) is lp
    assert lp.after(int(Action.ROTATE_LEFT)) == lp.after(Action.ROTATE_LEFT)  # plain ints work


def test_after_stops_at_the_pitch_limits():
    top = LatticePose(0.0, 0.0, pitch=min(PITCH_LEVELS))  # -30 degrees
    assert top.after(Action.LOOK_UP) is top
    assert top.after(Action.LOOK_DOWN).pitch == 0
    bottom = LatticePose(0.0, 0.0, pitch=max(PITCH_LEVELS))  # 60 degrees
    assert bottom.after(Action.LOOK_DOWN) is bottom
    assert bottom.after(Action.LOOK_UP).pose().pitch_deg == 30.0
    assert list(PITCH_LEVELS) == [-1, 0, 1, 2]


def test_moves_are_exact_and_keys_ignore_the_origin():
    lp = LatticePose(1.0, 1.0, yaw=1)
    for a in [Action.MOVE_AHEAD] * 3 + [Action.ROTATE_LEFT] * 4 + [Action.MOVE_AHEAD] * 3:
        lp = lp.after(a)
    assert (lp.x, lp.y) == (1.0, 1.0)  # no drift
    assert LatticePose(0.5, 0.25, x_steps=1).key() == LatticePose(0.75, 0.25).key()
    assert LatticePose(0.5, 0.25, x_steps=1) != LatticePose(
        0.75, 0.25
    )  # dataclass equality is exact


def test_memoised_key_is_the_computed_key_and_leaves_equality_alone():
    import pickle

    lp = LatticePose(0.3, 0.1, x_steps=2, y_diagonals=-1, yaw=5, pitch=2)
    fresh = LatticePose(0.3, 0.1, x_steps=2, y_diagonals=-1, yaw=5, pitch=2)
    assert lp.key() is lp.key()  # computed once, then kept
    assert lp.key() == fresh._make_key()
    assert lp == fresh and hash(lp) == hash(fresh)  # one asked for its key, the other not
    back = pickle.loads(pickle.dumps(lp))
    assert back == lp and back.key() == lp.key()
    assert lp.after(Action.MOVE_AHEAD).key() != lp.key()  # a new pose, a new key


def test_at_validates_the_angles():
    lp = LatticePose.at(1.0, 2.0, 315.0, -30.0)
    assert (lp.yaw, lp.pitch) == (7, -1)
    assert lp.pose() == Pose(1.0, 2.0, 315.0, -30.0)
    with pytest.raises(ValueError, match="multiple of 45"):
        LatticePose.at(1.0, 2.0, 30.0, 0.0)
    with pytest.raises(ValueError, match="pitch"):
        LatticePose.at(1.0, 2.0, 0.0, 90.0)


def test_look_actions():
    assert look_actions(0, 2) == [Action.LOOK_DOWN, Action.LOOK_DOWN]
    assert look_actions(1, -1) == [Action.LOOK_UP, Action.LOOK_UP]
    assert look_actions(1, 1) == []


# ----------------------------------------------------------------------------- in the env

SCENE = "kitchen_02"
RADIUS = 0.2
#: docs/spec.md §3's step and radius, stated here, not read from mjnav.rules.
SPEC_STEP = 0.25


class Geometry(SceneGeometry):
    """The scene's obstacle boxes (tests/helpers/spec_geometry.py) and clearance along a segment."""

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
    x, y = open_spot(geo, RADIUS + SPEC_STEP + 0.05)
    for k in range(8):
        for pitch in (0.0, 60.0):
            env.reset(seed=0, options={"scene": SCENE, "start_pose": (x, y, 45.0 * k, pitch)})
            _, r, term, trunc, info = env.step(Action.MOVE_AHEAD)
            assert info["last_action_success"] and not (term or trunc)
            nx, ny, yaw, p = info["pose"]
            a = math.radians(45 * k)
            assert nx == pytest.approx(x + SPEC_STEP * math.cos(a), abs=1e-9)
            assert ny == pytest.approx(y + SPEC_STEP * math.sin(a), abs=1e-9)
            assert math.hypot(nx - x, ny - y) == pytest.approx(SPEC_STEP, abs=1e-9)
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
            p1 = p0 + SPEC_STEP * np.array([math.cos(h), math.sin(h)])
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
        p1 = p0 + SPEC_STEP * np.array([math.cos(h), math.sin(h)])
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
