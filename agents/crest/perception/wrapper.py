"""The learned detector in an agent's inputs: a Gymnasium wrapper and the choice of perception.

A run chooses its perception with ``TrainConfig.perception``: ``"gt"`` (the env's ground-truth
``detections``) or the path of a detector file. With a detector, every observation's
``detections`` are the detector's rows and ``detection_features`` (22 x A) are added; the
checkpoint records the path and the file's SHA-256, so ``mjnav eval`` and ``mjnav record
--agent checkpoint:`` rebuild the same inputs (``CrestAgent`` runs the detector on the env's
``rgb`` when the observation does not carry ``detection_features`` already).
"""

from __future__ import annotations

import os
from collections import OrderedDict
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from agents.crest.model.global_feature import resize_rgb
from agents.crest.perception.detector import Detector
from agents.crest.repo import file_sha256, repo_path

#: The observation key of the appearance vectors (``CrestConfig.appearance_key``'s default).
FEATURES_KEY = "detection_features"
#: ``TrainConfig.perception`` for the env's ground-truth detector.
GROUND_TRUTH = "gt"
#: The observation key of the detector's backbone map (``LearnedDetections(backbone_map=True)``):
#: the policy's ``RGB_FEATURES``, which a frozen global feature reads in place of ``rgb``.
MAP_KEY = "rgb_features"


def load_perception(spec: str, sha256: str | None = None) -> Detector | None:
    """The detector a ``perception`` setting names (None for ``"gt"``).

    Args:
        spec: ``"gt"`` or a detector file.
        sha256: The hash a checkpoint recorded; a different file is refused.

    Raises:
        FileNotFoundError: no such detector file.
        ValueError: not a detector file, or not the one the checkpoint was trained with.
    """
    if spec == GROUND_TRUTH:
        return None
    path = repo_path(spec)
    if not path.is_file():
        raise FileNotFoundError(
            f"perception {spec!r}: no such detector file (use 'gt' or the path of a detector "
            "made by python -m agents.crest.perception.train)"
        )
    if sha256 is not None and file_sha256(path) != sha256:
        raise ValueError(
            f"detector {spec} is not the file this checkpoint was trained with "
            f"(sha256 {sha256[:12]}...): restore that file or retrain"
        )
    return Detector.load(path)


def perception_record(spec: str) -> dict[str, Any]:
    """What a checkpoint's ``env`` section records of its perception: the spec and, for a
    detector file, its SHA-256."""
    if spec == GROUND_TRUTH:
        return {"perception": GROUND_TRUTH}
    return {"perception": spec, "perception_sha256": file_sha256(repo_path(spec))}


def perception_of(doc: dict[str, Any]) -> Detector | None:
    """The detector a training checkpoint's agent reads (None: ground truth), hash-checked."""
    env = doc.get("env", {})
    return load_perception(env.get("perception", GROUND_TRUTH), env.get("perception_sha256"))


def with_detector_space(
    space: spaces.Dict, detector: Detector | None, backbone_map: bool = False
) -> spaces.Dict:
    """``space`` with the detector's ``detections`` and ``detection_features`` (unchanged for
    None), and its backbone map as ``rgb_features`` when ``backbone_map``."""
    if detector is None:
        return space
    if "rgb" not in space.spaces:
        raise ValueError(f"a learned detector needs 'rgb' observations; the env has {list(space)}")
    n = detector.num_categories
    out = dict(space.spaces)
    out["detections"] = spaces.Box(0.0, 1.0, (n, 6), np.float32)
    out[FEATURES_KEY] = spaces.Box(-np.inf, np.inf, (n, detector.appearance_dim), np.float32)
    if backbone_map:
        out[MAP_KEY] = spaces.Box(0.0, np.inf, detector.map_shape(), np.float32)
    return spaces.Dict(out)


def apply_detector(detector: Detector, obs: dict[str, Any]) -> dict[str, Any]:
    """One observation with the detector's rows and appearance vectors (a new dict)."""
    rows, feats = detector.predict(np.asarray(obs["rgb"])[None])
    return {**obs, "detections": rows[0], FEATURES_KEY: feats[0]}


class PoseCache:
    """A bounded LRU of detector outputs keyed by scene and exact pose.

    mjnav's scenes are static, so an observation is a pure function of the scene, the render
    size and the pose: the detector's rows and appearance vectors for a pose seen before can be
    reused instead of recomputed. An RL agent revisits poses all the time (every episode of a
    scene starts near the same spots and ends near the same targets), so this amortises part of
    the detector's cost in training (the hit rate is logged). Keys are the detector's
    fingerprint, the env's ``info["scene"]`` and ``info["pose"]`` (bitwise-equal floats: only a
    pose rendered from the very same inputs hits) and the image size, so a hit returns exactly
    what the detector would;
    the agent still sees only what the detector made of the ``rgb``.

    Args:
        max_bytes: Memory the cached arrays may take (least recently used dropped first): an
            entry is about 6 KB with 64-d appearance vectors, 43 KB with a 96 px backbone map.
    """

    def __init__(self, max_bytes: int) -> None:
        if max_bytes < 1:
            raise ValueError(f"PoseCache max_bytes must be >= 1, got {max_bytes}")
        self.max_bytes = max_bytes
        self.nbytes = 0
        self._data: OrderedDict[tuple, tuple[np.ndarray, ...]] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._data)

    def get(self, key: tuple) -> tuple[np.ndarray, ...] | None:
        """The cached outputs of ``key``, or None (counted as a hit or a miss)."""
        got = self._data.get(key)
        if got is None:
            self.misses += 1
            return None
        self._data.move_to_end(key)
        self.hits += 1
        return got

    def put(self, key: tuple, value: tuple[np.ndarray, ...]) -> None:
        """Keep ``value`` (read-only arrays) under ``key``, dropping the oldest when full."""
        for a in value:
            a.flags.writeable = False
        old = self._data.pop(key, None)
        if old is not None:
            self.nbytes -= sum(a.nbytes for a in old)
        self._data[key] = value
        self.nbytes += sum(a.nbytes for a in value)
        while self.nbytes > self.max_bytes and len(self._data) > 1:
            _, dropped = self._data.popitem(last=False)
            self.nbytes -= sum(a.nbytes for a in dropped)

    @property
    def hit_rate(self) -> float:
        """Hits over look-ups so far (0 before the first)."""
        n = self.hits + self.misses
        return self.hits / n if n else 0.0


class LearnedDetections(gym.Wrapper):
    """Replace the env's ground-truth ``detections`` with a learned detector's rows and add its
    ``detection_features``.

    The env must observe ``rgb``; if it also renders ``detections`` that work is wasted, so
    create it with ``observations=("rgb", "target")`` (plus whatever else you need).

    Args:
        env: An mjnav env (or a wrapper of one) with ``rgb`` observations.
        detector: A ``Detector`` or the path of a detector file.
        cache: A ``PoseCache`` (may be shared by the envs of a process), or None to run the
            detector on every frame. Cached or not, the observations are the same.
        backbone_map: Also observe the detector's backbone map as ``rgb_features``: an agent
            whose frozen global-feature CNN is this detector's backbone then skips its own CNN
            pass (the trainer turns it on when that holds, ``shares_backbone_map``).
        policy_size: Observe ``rgb`` area-resized to this side after the detector has read the
            rendered frame (``resize_rgb``, the agent's own resize), so a detector can read
            more pixels than the policy (``TrainConfig.policy_size``); None keeps the frame.
    """

    def __init__(
        self,
        env: gym.Env,
        detector: Detector | str | os.PathLike[str],
        cache: PoseCache | None = None,
        backbone_map: bool = False,
        policy_size: int | None = None,
    ) -> None:
        super().__init__(env)
        self.detector = detector if isinstance(detector, Detector) else Detector.load(detector)
        self.backbone_map = backbone_map
        space = with_detector_space(env.observation_space, self.detector, backbone_map)
        rendered = space["rgb"].shape
        if policy_size is not None and policy_size != rendered[0]:
            if backbone_map:
                raise ValueError("backbone_map needs the policy to read the rendered frame")
            if not 1 <= policy_size <= rendered[0]:
                raise ValueError(
                    f"policy_size must be in 1..{rendered[0]} (the rendered side), "
                    f"got {policy_size}"
                )
            rgb = spaces.Box(0, 255, (policy_size, policy_size, rendered[2]), np.uint8)
            space = spaces.Dict({**space.spaces, "rgb": rgb})
        else:
            policy_size = None
        self.observation_space = space
        self.policy_size = policy_size
        self.cache = cache

    def reset(self, **kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        """Reset the env; the first observation carries the detector's outputs."""
        obs, info = self.env.reset(**kwargs)
        return self.observation(obs, info), info

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Step the env; the observation carries the detector's outputs."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.observation(obs, info), reward, terminated, truncated, info

    def observation(
        self, observation: dict[str, Any], info: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """The observation with learned ``detections`` and ``detection_features``.

        Args:
            observation: The env's observation (with ``rgb``).
            info: The env's info; with a cache, its ``scene`` and ``pose`` key the look-up.
        """
        rgb = np.asarray(observation["rgb"])
        key = None
        if self.cache is not None and info is not None and "pose" in info and "scene" in info:
            key = (
                self.detector.fingerprint,
                info["scene"],
                rgb.shape,
                self.backbone_map,
                *(float(v) for v in info["pose"]),
            )
        got = self.cache.get(key) if key is not None else None
        if got is None:
            if self.backbone_map:
                rows, feats, grid = self.detector.predict_with_map(rgb[None])
                got = (rows[0], feats[0], grid[0])
            else:
                rows, feats = self.detector.predict(rgb[None])
                got = (rows[0], feats[0])
            if key is not None:
                self.cache.put(key, got)
        # Copies: an observation never shares memory with the cache (nor with the last one).
        out = {**observation, "detections": got[0].copy(), FEATURES_KEY: got[1].copy()}
        if self.policy_size is not None:
            side = (self.policy_size, self.policy_size)
            out["rgb"] = resize_rgb(torch.as_tensor(rgb)[None], side)[0].numpy()
        if self.backbone_map:
            out[MAP_KEY] = got[2].copy()
        return out
