"""A training checkpoint as a greedy single-env agent (``load_agent``; the agent itself is
``agents.crest.rl.acting.CrestAgent``)."""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
from gymnasium import spaces

from agents.crest.perception.detector import Detector
from agents.crest.perception.wrapper import (
    FEATURES_KEY,
    perception_of,
    with_detector_space,
)
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl.acting import CrestAgent
from agents.crest.rl.envs import OBSERVATIONS, policy_image_size
from mjnav import Action
from mjnav.observations import observation_space

__all__ = ["CrestAgent", "load_agent", "policy_space"]


def policy_space(doc: dict[str, Any], detector: Detector | None = None) -> spaces.Dict:
    """The observation space a checkpoint's policy was built for (rgb at the policy's size, and
    the learned detector's ``detections`` and ``detection_features`` if it used one)."""
    space = observation_space(OBSERVATIONS, policy_image_size(doc["env"]))
    return with_detector_space(space, detector)


def load_agent(
    path: str | os.PathLike[str], env: gym.Env | None = None, *, deterministic: bool = True
) -> CrestAgent:
    """Load a training checkpoint as a greedy agent (``mjnav record --agent checkpoint:PATH``).

    Args:
        path: A ``last.pt`` or ``best.pt`` written by ``agents.crest.train``.
        env: The env it will act in; only its observation keys are checked (the image is resized
            to the checkpoint's size when they differ).
        deterministic: Greedy actions (the evaluation protocol).

    Raises:
        CheckpointError: unreadable, foreign or mismatched checkpoint.
        ValueError: the env lacks an observation the policy needs.
    """
    doc = ckpt.load(path)
    try:
        detector = perception_of(doc)
    except (FileNotFoundError, ValueError) as err:
        raise ckpt.CheckpointError(f"checkpoint {path} reads a learned detector: {err}") from err
    space = policy_space(doc, detector)
    try:
        policy = ckpt.build_from_checkpoint(doc, space, spaces.Discrete(len(Action)))
    except ckpt.CheckpointError as err:
        raise ckpt.CheckpointError(f"checkpoint {path}: {err}") from err
    if env is not None:
        have = set(env.observation_space.spaces)
        if detector is not None:  # the agent makes these from rgb itself
            have |= {"detections", FEATURES_KEY}
        missing = [k for k in policy.obs_keys if k not in have]
        if missing:
            raise ValueError(
                f"the env lacks observations {missing} that checkpoint {path} needs "
                f"({list(policy.obs_keys)}); create it with observations={tuple(policy.obs_keys)}"
            )
    size = policy_image_size(doc["env"])
    return CrestAgent(
        policy, image_size=(size, size), deterministic=deterministic, perception=detector
    )
