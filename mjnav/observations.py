"""The env's sensors: observation keys, the one observation space, segmentation and detections."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

from mjnav.catalog import CATEGORIES

if TYPE_CHECKING:
    from mjnav.rules import Pose
    from mjnav.sim import Simulator

#: Observation keys an env can provide (choose with ``observations=``).
OBSERVATION_KEYS: tuple[str, ...] = ("rgb", "target", "depth", "segmentation", "detections")
#: Columns of a ``detections`` row: score, x1, y1, x2, y2 (normalised), area fraction.
DETECTION_FIELDS = 6


def observation_space(keys: Sequence[str], size: int) -> spaces.Dict:
    """The ``spaces.Dict`` of an env providing `keys` at `size` x `size` pixels.

    Keys: ``rgb`` (H, W, 3) uint8; ``target`` Discrete(22) index into ``mjnav.CATEGORIES``;
    ``depth`` (H, W) float32 metres; ``segmentation`` (H, W) int16 category id, -1 elsewhere;
    ``detections`` (22, 6) float32 ground-truth detector rows.

    Raises:
        ValueError: for a key not in ``OBSERVATION_KEYS``.
    """
    n = len(CATEGORIES)
    make = {
        "rgb": lambda: spaces.Box(0, 255, (size, size, 3), np.uint8),
        "target": lambda: spaces.Discrete(n),
        "depth": lambda: spaces.Box(0.0, np.inf, (size, size), np.float32),
        "segmentation": lambda: spaces.Box(-1, n - 1, (size, size), np.int16),
        "detections": lambda: spaces.Box(0.0, 1.0, (n, DETECTION_FIELDS), np.float32),
    }
    bad = [k for k in keys if k not in make]
    if bad:
        raise ValueError(f"unknown observations {bad!r}; valid keys: {OBSERVATION_KEYS}")
    return spaces.Dict({k: make[k]() for k in keys})


def category_table(instance_category: Sequence[int]) -> np.ndarray:
    """Lookup table from target-instance id to category index, int16, whose last slot (index -1,
    where the "no instance" id -1 lands) holds -1. Built once per scene."""
    return np.array([*instance_category, -1], dtype=np.int16)


def detections(instance: np.ndarray, instance_category: np.ndarray) -> np.ndarray:
    """Ground-truth detector: per category the largest instance in the frame (docs/spec.md §5).

    Args:
        instance: (H, W) target-instance id per pixel, -1 elsewhere.
        instance_category: category index of each instance id.

    Returns:
        (22, 6) float32 rows [score, x1, y1, x2, y2, area fraction], zeros for absent categories.
    """
    h, w = instance.shape
    out = np.zeros((len(CATEGORIES), DETECTION_FIELDS), dtype=np.float32)
    flat = instance.ravel()
    pix = np.flatnonzero(flat >= 0)  # target pixels only: a small part of most frames
    if not len(pix):
        return out
    ids = flat[pix]
    counts = np.bincount(ids, minlength=len(instance_category))
    best: dict[int, int] = {}
    for inst in np.flatnonzero(counts):
        cat = int(instance_category[inst])
        if cat not in best or counts[inst] > counts[best[cat]]:
            best[cat] = int(inst)
    # Bounding boxes of every instance in one pass over its pixels (min/max row and column).
    rows, cols = pix // w, pix % w
    n = len(counts)
    r0, c0 = np.full(n, h), np.full(n, w)
    r1, c1 = np.full(n, -1), np.full(n, -1)
    np.minimum.at(r0, ids, rows)
    np.minimum.at(c0, ids, cols)
    np.maximum.at(r1, ids, rows)
    np.maximum.at(c1, ids, cols)
    for cat, inst in best.items():
        out[cat] = (
            1.0,
            c0[inst] / w,
            r0[inst] / h,
            (c1[inst] + 1) / w,
            (r1[inst] + 1) / h,
            counts[inst] / (h * w),
        )
    return out


class Sensors:
    """The observations of one scene: renders the chosen keys at a pose.

    Args:
        sim: The scene's simulator.
    """

    def __init__(self, sim: Simulator):
        self.sim = sim
        self.category_table = category_table(sim.instance_category)

    def observe(self, pose: Pose, keys: Sequence[str], target: int) -> dict[str, Any]:
        """Render the observation `keys` at `pose` (``target`` is the episode's category index)."""
        sim, table = self.sim, self.category_table
        sim.set_pose(pose)
        need_inst = "segmentation" in keys or "detections" in keys
        frames = sim.render(rgb="rgb" in keys, depth="depth" in keys, segmentation=need_inst)
        obs: dict[str, Any] = {}
        for key in keys:
            if key == "target":
                obs[key] = target
            elif key == "segmentation":
                obs[key] = table[frames["instance"]]
            elif key == "detections":
                obs[key] = detections(frames["instance"], table[:-1])
            else:
                obs[key] = frames[key]
        return obs
