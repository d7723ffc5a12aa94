"""docs/spec.md §3-§5, the 1.5 m rule, checked against an independent visibility oracle.

The oracle here is written from the spec, not from ``mjnav``'s code: instances are the compiled
model's root bodies named ``{Category}_{n}``, their points are their geoms' centres, the camera
frame is rebuilt from yaw/pitch with numpy, the field of view is 90 deg on a square image, the
range is the horizontal distance from the agent's axis, and occlusion is ``mujoco.mj_ray`` from
the eye. Only poses where the verdict holds with a margin are compared with the env, and each
rule (range, field of view, occlusion, category) must decide some of the compared cases, so
changing any one of them in ``mjnav`` makes a test here fail.

Internals touched (the only ones): ``env.unwrapped.world.sim.model`` (the compiled ``MjModel``).
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from spec_visibility import EYE, RADIUS, RANGE, Oracle, compiled_model

import mjnav
from mjnav import Action

STEP_PENALTY = -0.001
SUCCESS_REWARD = 5.0
SCENES = ("living_room_02", "kitchen_02")


def make_env(**kw):
    kw.setdefault("observations", ("target",))
    kw.setdefault("render_size", 32)
    kw.setdefault("compute_optimal_length", False)
    return gymnasium.make(mjnav.ENV_ID, scenes=list(SCENES), **kw)


@pytest.fixture(scope="module")
def env():
    e = make_env()
    yield e
    e.close()


@pytest.fixture(scope="module")
def oracles(env):
    out = {}
    for s in SCENES:
        env.reset(seed=0, options={"scene": s})
        out[s] = Oracle(compiled_model(env))
    return out


CLASSES = ("visible", "fov_edge", "range", "fov", "ray", "other_category")


def candidate_poses(oracle: Oracle):
    """Poses around every instance: (instance, pose), in a fixed shuffled order."""
    out = []
    for inst in range(len(oracle.instances)):
        c = oracle.points(inst).mean(axis=0)
        for d in (0.8, 1.25, 1.6, 1.9):
            for theta in (0, -25, 40, 60, 180):
                for k in range(8):
                    a = math.radians(45 * k + theta)
                    x, y = round(c[0] - d * math.cos(a), 4), round(c[1] - d * math.sin(a), 4)
                    if oracle.clearance(x, y) < RADIUS + 0.02 or not oracle.on_floor(x, y):
                        continue
                    best = -math.degrees(math.atan2(c[2] - EYE, d))
                    pitch = min((-30, 0, 30, 60), key=lambda p: abs(p - best))
                    for pp in sorted({pitch, -30 if pitch >= 30 else 60}):
                        out.append((inst, (x, y, 45.0 * k, float(pp))))
    rng = np.random.default_rng(0)
    occluded = occluded_poses(oracle)
    # The rare class (occlusion) first, so that the picking below can stop early.
    return [occluded[i] for i in rng.permutation(len(occluded))] + [
        out[i] for i in rng.permutation(len(out))
    ]


def occluded_poses(oracle: Oracle):
    """Free spots within 1.4 m of an instance, facing it, whose eye ray to its centre is blocked."""
    out = []
    for inst in range(len(oracle.instances)):
        c = oracle.points(inst).mean(axis=0)
        for dx in np.arange(-1.4, 1.41, 0.1):
            for dy in np.arange(-1.4, 1.41, 0.1):
                if not 0.4 <= math.hypot(dx, dy) <= 1.4:
                    continue
                x, y = round(c[0] + dx, 4), round(c[1] + dy, 4)
                eye = np.array([x, y, EYE])
                if oracle.ray_hits(eye, c, inst) or oracle.clearance(x, y) < RADIUS + 0.02:
                    continue
                if not oracle.on_floor(x, y):
                    continue
                bearing = math.degrees(math.atan2(-dy, -dx))
                best = -math.degrees(math.atan2(c[2] - EYE, math.hypot(dx, dy)))
                pitch = min((-30, 0, 30, 60), key=lambda p: abs(p - best))
                out.append((inst, (x, y, 45.0 * (round(bearing / 45) % 8), float(pitch))))
    return out


def classify(oracle: Oracle, inst: int, pose):
    """(class, target, expected success) pairs for a pose near `inst`, by the deciding rule."""
    cat = oracle.instances[inst][0]
    full = oracle.category_verdict(pose, cat)
    if full is True:
        yield "visible", cat, True
        if oracle.category_verdict(pose, cat, tan=math.tan(math.radians(36))) is False:
            yield "fov_edge", cat, True  # visible only thanks to the outer part of the 90 deg FOV
        for other in sorted({c for c, _, _ in oracle.instances} - {cat}):
            if oracle.category_verdict(pose, other) is False:
                yield "other_category", other, False
                break
    elif full is False:
        for rule in ("range", "fov", "ray"):
            if oracle.category_verdict(pose, cat, drop=rule) is True:
                yield rule, cat, False


def done_at(env, scene, pose, target):
    """Reset at `pose` and call DONE; returns (reward, terminated, truncated, info)."""
    env.reset(seed=0, options={"scene": scene, "target": target, "start_pose": pose})
    _, reward, term, trunc, info = env.step(Action.DONE)
    return reward, term, trunc, info


PER_CLASS = 10


@pytest.fixture(scope="module")
def cases(env, oracles):
    """Up to PER_CLASS cases per (scene, class); only poses the env accepts as starts."""
    picked = []
    for scene in SCENES:
        oracle = oracles[scene]
        counts = dict.fromkeys(CLASSES, 0)
        for inst, pose in candidate_poses(oracle):
            if min(counts.values()) >= PER_CLASS:
                break
            for cls, target, expect in classify(oracle, inst, pose):
                if counts[cls] >= PER_CLASS:
                    continue
                try:
                    env.reset(
                        seed=0, options={"scene": scene, "target": target, "start_pose": pose}
                    )
                except ValueError:
                    break  # outside the room (e.g. beyond an L-shaped room's walls)
                counts[cls] += 1
                picked.append((scene, cls, pose, target, expect))
    return picked


def test_each_rule_decides_some_cases(cases):
    """The comparison below is only worth something if every rule is exercised."""
    counts: dict[str, int] = {}
    for _, cls, *_ in cases:
        counts[cls] = counts.get(cls, 0) + 1
    for cls in CLASSES:
        assert counts.get(cls, 0) >= 2 * PER_CLASS - 5, f"too few {cls!r} cases: {counts}"


@pytest.mark.parametrize("cls", CLASSES)
def test_done_success_matches_independent_visibility(env, cases, cls):
    """DONE succeeds iff an instance of the target is visible (docs/spec.md §4); reward +5 or
    -0.001."""
    wrong = []
    for scene, c, pose, target, expect in cases:
        if c != cls:
            continue
        reward, term, trunc, info = done_at(env, scene, pose, target)
        assert term and not trunc
        if info["success"] != expect:
            wrong.append((scene, pose, target, expect))
        want_r = SUCCESS_REWARD if expect else STEP_PENALTY
        if info["success"] == expect:
            assert reward == pytest.approx(want_r, abs=1e-12)
    assert not wrong, f"{cls}: DONE success differs from the spec's visibility at {wrong}"


@pytest.mark.parametrize("cls", ["visible", "fov_edge", "range", "fov", "ray"])
def test_distance_to_success_is_zero_iff_visible(env, cases, cls):
    """``distance_to_success`` is 0 exactly when the target is visible (docs/spec.md §5)."""
    for scene, c, pose, target, expect in cases:
        if c != cls:
            continue
        _, info = env.reset(seed=0, options={"scene": scene, "target": target, "start_pose": pose})
        assert (info["distance_to_success"] == 0.0) == expect, (scene, pose, target)
        assert info["distance_to_success"] >= 0.0


def small_instance(oracle: Oracle, env, scene: str):
    """An instance whose points all lie within 8 cm of its centre horizontally and >= 0.6 m off
    eye height, a heading, and free spots 1.40 m and 1.60 m before it along that heading with a
    clear line of sight from the near one."""
    for inst, (cat, _, _) in enumerate(oracle.instances):
        pts = oracle.points(inst)
        c = pts.mean(axis=0)
        if np.hypot(*(pts[:, :2] - c[:2]).T).max() > 0.08 or abs(c[2] - EYE) < 0.6:
            continue
        others = [i for i, (k, _, _) in enumerate(oracle.instances) if k == cat and i != inst]
        for k in range(8):
            a = math.radians(45 * k)
            spots = []
            for d in (1.40, 1.60):
                x, y = round(c[0] - d * math.cos(a), 4), round(c[1] - d * math.sin(a), 4)
                pitch = min(
                    (-30, 0, 30, 60),
                    key=lambda p: abs(p + math.degrees(math.atan2(c[2] - EYE, d))),
                )
                spots.append((x, y, 45.0 * k, float(pitch)))
            ok = all(
                oracle.clearance(x, y) > RADIUS + 0.02 and oracle.on_floor(x, y)
                for x, y, *_ in spots
            )
            far_from_others = all(
                np.hypot(*(oracle.points(o)[:, :2] - np.array(s[:2])).T).min() > RANGE + 0.1
                for o in others
                for s in spots
            )
            if not (ok and far_from_others):
                continue
            near = spots[0]
            clear = all(oracle.ray_hits(np.array([near[0], near[1], EYE]), p, inst) for p in pts)
            try:
                for s in spots:
                    env.reset(seed=0, options={"scene": scene, "target": cat, "start_pose": s})
            except ValueError:
                continue
            if clear:
                return cat, spots
    raise AssertionError(f"no small unoccluded instance with free spots in {scene}")


@pytest.mark.parametrize("scene", SCENES)
def test_target_at_1_4_m_succeeds_and_at_1_6_m_fails(env, oracles, scene):
    """The same small instance straight ahead: in range at 1.40 m, out at 1.60 m (horizontal
    distance: its points are within 1.48 m at the near spot, yet over 1.5 m away in 3D, since
    the object is >= 0.6 m off eye height)."""
    cat, (near, far) = small_instance(oracles[scene], env, scene)
    r_near, _, _, info_near = done_at(env, scene, near, cat)
    assert info_near["success"], (scene, cat, near)
    assert r_near == SUCCESS_REWARD
    r_far, term, _, info_far = done_at(env, scene, far, cat)
    assert term and not info_far["success"], (scene, cat, far)
    assert r_far == pytest.approx(STEP_PENALTY)


def test_done_on_last_allowed_step_counts(oracles, env):
    """DONE as the step-limit-th action still terminates with success and +5 (docs/spec.md §3)."""
    scene = SCENES[0]
    cat, (near, _) = small_instance(oracles[scene], env, scene)
    limit = 200 if scene.startswith("living_room") else 100
    x, y, yaw, pitch = near
    start = (x, y, (yaw - 45.0) % 360, pitch)
    env.reset(seed=0, options={"scene": scene, "target": cat, "start_pose": start})
    # (limit - 2) / 2 left-right pairs, then one left: back at `near` after limit - 1 steps.
    for _ in range((limit - 2) // 2):
        for a in (Action.ROTATE_LEFT, Action.ROTATE_RIGHT):
            _, r, term, trunc, info = env.step(a)
            assert not term and not trunc
    _, r, term, trunc, info = env.step(Action.ROTATE_LEFT)
    assert not (term or trunc) and info["episode_length"] == limit - 1
    assert info["pose"][2] == yaw
    _, r, term, trunc, info = env.step(Action.DONE)
    assert info["episode_length"] == limit
    assert term and info["success"] and r == SUCCESS_REWARD
    assert not trunc
