"""The observation space and the ground-truth detector (no rendering)."""

from __future__ import annotations

import numpy as np
import pytest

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
