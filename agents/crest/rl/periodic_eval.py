"""The run's periodic greedy eval on val episodes and its recordings to ``train.rrd``, in one
env of their own (made on first use, with the env's own step limits unless ``eval_max_steps``)."""

from __future__ import annotations

from typing import Any

import torch

from agents.crest.rl.acting import CrestAgent
from agents.crest.rl.envs import OBSERVATIONS, make_eval_env
from agents.crest.rl.monitors import TargetWatch
from agents.crest.rl.presets import TrainConfig
from mjnav.episodes import run_episodes
from mjnav.episodes.scoring import episode_list
from mjnav.metrics import summarize


class PeriodicEval:
    """Greedy episodes of the current policy: the val eval and the recorded episodes.

    Args:
        cfg: The run's config (render size, ``eval_episodes``, ``eval_max_steps``).
        detector: The learned detector the policy sees through (None: ground truth).
        targets: Gets every val record (its per-category windows).
    """

    def __init__(self, cfg: TrainConfig, detector: Any, targets: TargetWatch) -> None:
        self.cfg, self.detector, self.targets = cfg, detector, targets
        self._env: Any = None
        self._stream_env: Any = None
        self._episodes: list[Any] | None = None

    def env(self) -> Any:
        if self._env is None:
            keys = OBSERVATIONS if self.detector is None else ("rgb", "target")
            self._env = make_eval_env(keys, self.cfg.render_size, self.cfg.eval_max_steps)
        return self._env

    def agent(self, policy: Any) -> CrestAgent:
        size = (self.cfg.policy_image_size,) * 2
        return CrestAgent(policy, image_size=size, perception=self.detector)

    def validate(self, policy: Any) -> dict[str, Any]:
        """Greedy SR/SPL/DTS on the first ``eval_episodes`` of ``cfg.eval_split`` (the room val
        list spread over kinds, or the house val list one episode per house)."""
        if self._episodes is None:
            self._episodes = episode_list(self.cfg.eval_split, self.cfg.eval_episodes)
            self.targets.watch_val_list(self._episodes)
        rng_state = torch.get_rng_state()
        records = run_episodes(self.env(), self.agent(policy), self._episodes)
        torch.set_rng_state(rng_state)  # eval draws nothing, but keep the stream exact anyway
        self.targets.add_val(records)
        return summarize(records)

    def record(self, rr: Any, policy: Any, *, step: int, seed: int, scene: str | None) -> None:
        """Record one greedy episode in ``scene`` to the run's ``TrainingLogger``; with None, in
        a room that the run's stream (``cfg.scenes``) draws from ``seed``."""
        if scene is None:
            env, options = self.stream_env(), None
        else:
            env, options = self.env(), {"scene": scene}
        rr.record_episode(env, self.agent(policy), step=step, seed=seed, options=options)

    def stream_env(self) -> Any:
        """An env on the run's stream of new rooms, for its recordings (made on first use)."""
        if self._stream_env is None:
            keys = OBSERVATIONS if self.detector is None else ("rgb", "target")
            self._stream_env = make_eval_env(
                keys, self.cfg.render_size, self.cfg.eval_max_steps, scenes=self.cfg.scenes
            )
        return self._stream_env

    def close(self) -> None:
        for env in (self._env, self._stream_env):
            if env is not None:
                env.close()
