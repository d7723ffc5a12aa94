"""Rerun logging for mjnav: episodes and training runs written to ``.rrd`` files."""

from __future__ import annotations

try:
    import rerun as _rerun  # noqa: F401
except ImportError as err:  # pragma: no cover - depends on the install
    raise ImportError(
        "viz needs the Rerun SDK; install the viz extra: pip install 'mjnav[viz]' (rerun-sdk>=0.41)"
    ) from err

from viz.blueprint import episode_blueprint, training_blueprint
from viz.episode import EpisodeLogger
from viz.rrd import RecordingPathError, RrdWriter
from viz.training import TrainingLogger
from viz.wrapper import RerunRecorder

__all__ = [
    "EpisodeLogger",
    "RecordingPathError",
    "RerunRecorder",
    "RrdWriter",
    "TrainingLogger",
    "episode_blueprint",
    "training_blueprint",
]
