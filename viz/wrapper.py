"""``RerunRecorder``: a Gymnasium wrapper that records every episode of an mjnav env to Rerun."""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym

from viz.blueprint import episode_blueprint
from viz.episode import EpisodeLogger
from viz.rrd import RrdWriter


class RerunRecorder(gym.Wrapper):
    """Records the episodes of an mjnav env into one ``.rrd`` file (one recording per run).

    Each finished episode is written and flushed as it ends; an episode cut short by a new
    ``reset()``, an exception or ``close()`` is dropped, so the file holds exactly the completed
    episodes. The file appears at `path` on ``close()`` (also after Ctrl-C, if the caller closes
    the wrapper in a ``finally``); until then it is ``<path>.partial``.

    Args:
        env: An ``mjnav.ENV_ID`` env (wrappers are fine). Depth, segmentation and
            detections are logged when its observations include them.
        path: Target ``.rrd`` file, checked before anything is simulated.
        jpeg_quality: JPEG quality (1-100) of the ego RGB; None or 0 logs raw pixels.
        depth: Log depth when available.
        segmentation: Log segmentation and detections when available.
        map_size: Side of the top-down map in pixels.
        recording_name: Name shown in the viewer (default: the file name).

    Raises:
        RecordingPathError: if `path` cannot be written.

    Example:
        >>> env = RerunRecorder(gym.make(mjnav.ENV_ID, scenes="kitchen_01"), "ep.rrd")
        >>> obs, info = env.reset(seed=0)  # ... env.step(...) until the episode ends
        >>> env.close()
    """

    def __init__(
        self,
        env: gym.Env,
        path: str | os.PathLike[str],
        *,
        jpeg_quality: int | None = 90,
        depth: bool = True,
        segmentation: bool = True,
        map_size: int = 512,
        recording_name: str | None = None,
    ):
        super().__init__(env)
        self.writer = RrdWriter(
            path,
            blueprint=episode_blueprint(),
            recording_name=recording_name or os.path.basename(path),
        )
        self.logger = EpisodeLogger(
            self.writer,
            jpeg_quality=jpeg_quality,
            depth=depth,
            segmentation=segmentation,
            map_size=map_size,
        )

    @property
    def path(self) -> str:
        """Where the finished recording is (or will be, after ``close()``)."""
        return str(self.writer.path)

    @property
    def episodes_recorded(self) -> int:
        """Number of completed episodes written so far."""
        return self.logger.episodes

    @property
    def steps_recorded(self) -> int:
        """Number of observations (ticks of the ``step`` timeline) written so far."""
        return self.logger.steps

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.logger.begin(self.env, obs, info)
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.logger.active:
            self.logger.step(obs, action, reward, terminated, truncated, info)
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        """Finalize the recording (dropping an unfinished episode), then close the env."""
        try:
            self.logger.abort()
            self.writer.close()
        finally:
            super().close()
