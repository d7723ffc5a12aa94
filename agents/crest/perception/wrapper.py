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
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agents.crest.perception.detector import Detector
from agents.crest.repo import file_sha256, repo_path

#: The observation key of the appearance vectors (``CrestConfig.appearance_key``'s default).
FEATURES_KEY = "detection_features"
#: ``TrainConfig.perception`` for the env's ground-truth detector.
GROUND_TRUTH = "gt"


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


def with_detector_space(space: spaces.Dict, detector: Detector | None) -> spaces.Dict:
    """``space`` with the detector's ``detections`` and ``detection_features`` (unchanged for
    None)."""
    if detector is None:
        return space
    if "rgb" not in space.spaces:
        raise ValueError(f"a learned detector needs 'rgb' observations; the env has {list(space)}")
    n = detector.num_categories
    out = dict(space.spaces)
    out["detections"] = spaces.Box(0.0, 1.0, (n, 6), np.float32)
    out[FEATURES_KEY] = spaces.Box(-np.inf, np.inf, (n, detector.appearance_dim), np.float32)
    return spaces.Dict(out)


def apply_detector(detector: Detector, obs: dict[str, Any]) -> dict[str, Any]:
    """One observation with the detector's rows and appearance vectors (a new dict)."""
    rows, feats = detector.predict(np.asarray(obs["rgb"])[None])
    return {**obs, "detections": rows[0], FEATURES_KEY: feats[0]}


class LearnedDetections(gym.ObservationWrapper):
    """Replace the env's ground-truth ``detections`` with a learned detector's rows and add its
    ``detection_features``.

    The env must observe ``rgb``; if it also renders ``detections`` that work is wasted, so
    create it with ``observations=("rgb", "target")`` (plus whatever else you need).

    Args:
        env: An mjnav env (or a wrapper of one) with ``rgb`` observations.
        detector: A ``Detector`` or the path of a detector file.
    """

    def __init__(self, env: gym.Env, detector: Detector | str | os.PathLike[str]) -> None:
        super().__init__(env)
        self.detector = detector if isinstance(detector, Detector) else Detector.load(detector)
        self.observation_space = with_detector_space(env.observation_space, self.detector)

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        """The observation with learned ``detections`` and ``detection_features``."""
        return apply_detector(self.detector, observation)
