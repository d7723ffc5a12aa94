"""A trained policy as a single-env agent (``reset()``, ``act(obs, info)``): what the trainer's
periodic eval runs, and what ``agents.crest.agent.load_agent`` makes of a checkpoint."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from agents.crest.model.global_feature import resize_rgb
from agents.crest.model.recurrent import RecurrentPolicy
from agents.crest.perception.detector import Detector
from agents.crest.perception.wrapper import FEATURES_KEY, apply_detector


class CrestAgent:
    """Steps a ``RecurrentPolicy`` on one env, carrying its recurrent state between calls.

    Args:
        policy: The policy (put in ``eval()`` mode here: no Random Mask, no dropout).
        image_size: (H, W) the policy was trained on; other ``rgb`` sizes are resized to it
            (area interpolation), so a 64 px policy also runs in a 224 px recording.
        deterministic: Greedy (argmax) actions; False samples from the policy.
        perception: The learned detector the policy was trained with (None: the env's
            ground-truth ``detections``). It runs on the env's ``rgb`` unless the observation
            already carries ``detection_features`` (an env wrapped in ``LearnedDetections``).
    """

    def __init__(
        self,
        policy: RecurrentPolicy,
        *,
        image_size: tuple[int, int] | None = None,
        deterministic: bool = True,
        perception: Detector | None = None,
    ) -> None:
        self.policy = policy.eval()
        self.image_size = image_size
        self.deterministic = deterministic
        self.perception = perception
        self.reset()

    def reset(self) -> None:
        """Forget the episode (call after ``env.reset``)."""
        self.state = self.policy.initial_state(1)
        self._start = True
        self._prev_action = torch.zeros(1, dtype=torch.long)

    @torch.no_grad()
    def act(self, obs: dict[str, Any], info: dict[str, Any] | None = None) -> int:
        """The action for one (unbatched) observation."""
        if self.perception is not None and FEATURES_KEY not in obs:
            obs = apply_detector(self.perception, obs)
        batch: dict[str, Any] = {}
        for key in self.policy.obs_keys:
            if key not in obs:
                raise KeyError(
                    f"observation lacks {key!r}; this agent needs {list(self.policy.obs_keys)}: "
                    f"create the env with observations including {key!r}"
                )
            v = torch.as_tensor(np.asarray(obs[key]))[None]
            if key == "rgb" and self.image_size is not None:
                v = resize_rgb(v, self.image_size)
            batch[key] = v
        start = torch.tensor([self._start])
        res = self.policy.act(
            batch,
            self.state,
            start,
            deterministic=self.deterministic,
            prev_action=self._prev_action,
        )
        self.state, self._prev_action = res.state, res.action.cpu()
        self._start = False
        return int(res.action[0])
