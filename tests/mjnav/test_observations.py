"""The observation space and the ground-truth detections (docs/spec.md §5): the rule on arrays,
then in the env against its segmentation and the spec's own pinhole and geometry."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from spec_visibility import EYE, RADIUS, Oracle, compiled_model

import mjnav
from mjnav.catalog import CATEGORIES
from mjnav.observations import (
    OBSERVATION_KEYS,
    category_table,
    detections,
    observation_space,
)


def test_observation_space_keys_and_shapes():
    space = observation_space(OBSERVATION_KEYS, 48)
    assert list(space.keys()) == sorted(OBSERVATION_KEYS)  # gymnasium's Dict sorts its keys
    assert space["rgb"].shape == (48, 48, 3) and space["rgb"].dtype == np.uint8
    assert space["target"].n == 22 and space["detections"].shape == (22, 6)
    assert space["segmentation"].low.min() == -1 and space["segmentation"].high.max() == 21
    with pytest.raises(ValueError, match="valid keys"):
        observation_space(("lidar",), 8)


def test_category_table_maps_no_instance_to_minus_one():
    table = category_table([4, 8, 4])
    assert table.dtype == np.int16
    inst = np.array([[-1, 0], [1, 2]])
    assert table[inst].tolist() == [[-1, 4], [8, 4]]


def test_detections_keep_the_largest_instance_per_category():
    inst = np.full((4, 8), -1)
    inst[0, 0] = 0  # category 4, one pixel
    inst[1:3, 2:6] = 2  # category 4, eight pixels: the one reported
    inst[3, 7] = 1  # category 8
    det = detections(inst, category_table([4, 8, 4])[:-1])
    assert det.shape == (22, 6) and det.dtype == np.float32
    np.testing.assert_allclose(det[4], [1.0, 2 / 8, 1 / 4, 6 / 8, 3 / 4, 8 / 32])
    np.testing.assert_allclose(det[8], [1.0, 7 / 8, 3 / 4, 1.0, 1.0, 1 / 32])
    assert np.flatnonzero(det[:, 0]).tolist() == [4, 8]
    assert not detections(np.full((4, 4), -1), np.array([3], np.int16)).any()


def _detections_by_masks(instance: np.ndarray, instance_category: np.ndarray) -> np.ndarray:
    """The rule written out plainly: per category, the instance with most pixels (lowest id on
    a tie), its mask's bounding box and its area fraction."""
    h, w = instance.shape
    out = np.zeros((22, 6), np.float32)
    for cat in range(22):
        insts = [i for i in range(len(instance_category)) if instance_category[i] == cat]
        sizes = [int((instance == i).sum()) for i in insts]
        if not sizes or max(sizes) == 0:
            continue
        inst = insts[int(np.argmax(sizes))]
        rr, cc = np.nonzero(instance == inst)
        out[cat] = (1, cc.min() / w, rr.min() / h, (cc.max() + 1) / w, (rr.max() + 1) / h,
                    len(rr) / (h * w))  # fmt: skip
    return out


def test_detections_equal_the_rule_on_random_frames():
    rng = np.random.default_rng(0)
    for _ in range(40):
        n = int(rng.integers(1, 12))
        cats = rng.integers(0, 22, size=n)
        h, w = (int(v) for v in rng.integers(5, 40, size=2))
        frame = rng.integers(-1, n, size=(h, w))
        frame[rng.random((h, w)) < rng.random()] = -1  # sparse and dense frames
        np.testing.assert_array_equal(detections(frame, cats), _detections_by_masks(frame, cats))


def test_segmentation_and_detections_agree():
    env = gym.make(
        mjnav.ENV_ID,
        scenes="living_room_03",
        render_size=64,
        observations=("rgb", "target", "segmentation", "detections"),
    )
    env.reset(seed=0)
    nav, sim = env.unwrapped.world.nav, env.unwrapped.world.sim
    spot = nav.view_spot(0)
    p = spot.pose()
    target = CATEGORIES[sim.instance_category[0]]
    obs, _ = env.reset(options={"target": target, "start_pose": (p.x, p.y, p.yaw_deg, p.pitch_deg)})
    seg, det = obs["segmentation"], obs["detections"]
    cat = sim.instance_category[0]
    assert (seg == cat).any()
    assert det[cat, 0] == 1.0
    x1, y1, x2, y2, area = det[cat, 1:]
    assert 0 <= x1 < x2 <= 1 and 0 <= y1 < y2 <= 1 and 0 < area <= (x2 - x1) * (y2 - y1) + 1e-6
    # Every category in the segmentation has a detection and vice versa.
    assert set(np.unique(seg[seg >= 0]).tolist()) == set(np.flatnonzero(det[:, 0]).tolist())
    env.close()


# ----------------------------------------------------------------------------- detections


def _split_groups(mask: np.ndarray):
    """Split a mask's pixels at the widest empty column gap into two groups, if there is one."""
    cols = np.flatnonzero(mask.any(axis=0))
    if len(cols) < 2:
        return None
    gaps = np.flatnonzero(np.diff(cols) > 1)
    if len(gaps) != 1:
        return None
    cut = cols[gaps[0]] + 1
    left, right = mask.copy(), mask.copy()
    left[:, cut:] = False
    right[:, :cut] = False
    return left, right


def _project(pose, point: np.ndarray, size: int) -> tuple[float, float] | None:
    """Pixel (col, row) of a world point in the egocentric image (own pinhole, 90 deg FOV)."""
    x, y, yaw, pitch = pose
    yw, pt = math.radians(yaw), math.radians(pitch)
    fwd = np.array([math.cos(pt) * math.cos(yw), math.cos(pt) * math.sin(yw), -math.sin(pt)])
    right = np.array([math.sin(yw), -math.cos(yw), 0.0])
    up = np.cross(right, fwd)
    v = point - np.array([x, y, EYE])
    z = v @ fwd
    if z <= 0:
        return None
    col, row = (0.5 + 0.5 * (v @ right) / z) * size, (0.5 - 0.5 * (v @ up) / z) * size
    return (col, row) if 0 <= col < size and 0 <= row < size else None


def _bbox(mask: np.ndarray, h: int, w: int):
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return (cols[0] / w, rows[0] / h, (cols[-1] + 1) / w, (rows[-1] + 1) / h)


def test_detections_pick_the_largest_instance():
    """The four burners of a stove seen at an angle: nearer ones look larger. The StoveBurner row
    must be the box and area of the largest one (docs/spec.md §5), found here as the largest
    connected blob of the category's segmentation, where each blob holds exactly one burner
    (checked by projecting the burners' points with the test's own pinhole). Every category in
    view must also have a row whose box lies within its pixels' box, and absent ones a zero row."""
    from scipy import ndimage

    size, scene, cat = 64, "kitchen_02", "StoveBurner"
    ci = CATEGORIES.index(cat)
    e = gym.make(
        mjnav.ENV_ID,
        scenes=[scene],
        observations=("segmentation", "detections"),
        render_size=size,
        compute_optimal_length=False,
    )
    try:
        e.reset(seed=0, options={"scene": scene})
        oracle = Oracle(compiled_model(e))
        insts = [i for i, (c, _, _) in enumerate(oracle.instances) if c == cat]
        centre = np.concatenate([oracle.points(i) for i in insts]).mean(axis=0)
        found = 0
        for back in (1.0, 1.3, 1.6):
            for theta in (-30, 0, 30):
                for k in range(8):
                    ang = math.radians(45 * k + theta)
                    x = round(centre[0] - back * math.cos(ang), 3)
                    y = round(centre[1] - back * math.sin(ang), 3)
                    if oracle.clearance(x, y) < RADIUS + 0.02 or not oracle.on_floor(x, y):
                        continue
                    for pitch in (30.0, 60.0):
                        pose = (x, y, 45.0 * k, pitch)
                        try:
                            obs, _ = e.reset(seed=0, options={"scene": scene, "start_pose": pose})
                        except ValueError:
                            continue
                        seg, det = obs["segmentation"], obs["detections"]
                        for c in np.unique(seg[seg >= 0]):
                            m = seg == c
                            x1, y1, x2, y2 = _bbox(m, size, size)
                            assert det[c, 0] == 1.0
                            assert x1 <= det[c, 1] + 1e-6 and det[c, 3] <= x2 + 1e-6
                            assert y1 <= det[c, 2] + 1e-6 and det[c, 4] <= y2 + 1e-6
                            assert det[c, 5] * size * size <= m.sum() + 1e-3
                        absent = [c for c in range(len(CATEGORIES)) if not (seg == c).any()]
                        assert not det[absent].any()
                        labels, n = ndimage.label(seg == ci, structure=np.ones((3, 3)))
                        if n < 2:
                            continue
                        # One projected burner centre per blob, every burner in one blob.
                        owner = []
                        for i in insts:
                            q = _project(pose, oracle.points(i).mean(axis=0), size)
                            owner.append(0 if q is None else labels[int(q[1]), int(q[0])])
                        if sorted(o for o in owner if o) != list(range(1, n + 1)):
                            continue
                        if any(
                            o == 0 and _project(pose, oracle.points(i).mean(axis=0), size)
                            for i, o in zip(insts, owner, strict=True)
                        ):
                            continue
                        sizes = np.bincount(labels.ravel())[1:]
                        order = np.argsort(sizes)[::-1]
                        if sizes[order[0]] < 1.15 * sizes[order[1]] or sizes[order[1]] < 4:
                            continue
                        big = labels == order[0] + 1
                        assert det[ci, 1:5] == pytest.approx(_bbox(big, size, size), abs=1e-6)
                        assert det[ci, 5] == pytest.approx(big.sum() / size**2, abs=1e-6)
                        found += 1
        assert found >= 2, "no view with burners apart and of different sizes in the frame"
    finally:
        e.close()
