"""Training-run logging: curves and occasional recorded episodes in one ``.rrd`` file.

Training code only calls this API::

    from viz.training import TrainingLogger

    with TrainingLogger("runs/crest/train.rrd", config=vars(args)) as tlog:
        for update in range(n_updates):
            ...
            tlog.log_scalars(global_step, loss=loss, entropy=ent, success_rate=sr)
            if update % 100 == 0:
                tlog.record_episode(eval_env, agent, step=global_step, seed=update)

Curves land at ``train/<name>`` on the ``train_step`` timeline; recorded episodes use the
entity layout of ``viz.episode`` on the ``episode``/``step`` timelines plus ``train_step``, so
scrubbing ``train_step`` shows how behaviour changed during training.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import rerun as rr

from mjnav.episodes import EpisodeRecord, run_episode
from viz.blueprint import training_blueprint
from viz.episode import EpisodeLogger
from viz.rrd import RrdWriter


class TrainingLogger:
    """Logs a training run to an ``.rrd`` file.

    Scalars are written (and flushed) in batches of `flush_every` calls, so a crash loses at most
    that many points; ``close()`` (or leaving the ``with`` block) writes the rest and finalizes
    the file at `path`.

    Args:
        path: Target ``.rrd`` file (checked at once).
        config: Run configuration, stored as a JSON document at ``train/config``.
        run_name: Name shown in the viewer (default: the file name).
        recording_id: Rerun recording id shared by every part of one run (``RrdWriter``).
        jpeg_quality: JPEG quality of the RGB frames of recorded episodes.
        flush_every: Number of ``log_scalars`` calls between writes to disk.

    Raises:
        RecordingPathError: if `path` cannot be written.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        config: dict[str, Any] | None = None,
        run_name: str | None = None,
        jpeg_quality: int | None = 75,
        flush_every: int = 50,
        recording_id: str | None = None,
    ):
        self.writer = RrdWriter(
            path,
            application_id="mjnav-train",
            blueprint=training_blueprint(),
            recording_name=run_name or os.path.basename(path),
            recording_id=recording_id,
        )
        self.jpeg_quality = jpeg_quality
        self.flush_every = max(1, int(flush_every))
        self._episodes: EpisodeLogger | None = None
        self._since_flush = 0
        if config is not None:
            text = "```json\n" + json.dumps(config, indent=2, sort_keys=True, default=str) + "\n```"
            self.writer.log(
                "train/config",
                rr.TextDocument(text, media_type="text/markdown"),
                static=True,
                now=True,
            )

    @property
    def path(self) -> str:
        """Where the finished file is (after ``close()``)."""
        return str(self.writer.path)

    def log_scalars(self, step: int, **values: float) -> None:
        """Log scalar curves at training step `step`, e.g. ``log_scalars(1000, loss=0.3, sr=0.1)``.

        Names may contain ``/`` to group curves (pass them with ``**{"loss/policy": x}``).
        Non-finite values are skipped (a plot cannot show them).
        """
        self.writer.set_time(train_step=int(step))
        for name, value in values.items():
            v = float(value)
            if math.isfinite(v):
                self.writer.log(f"train/{name}", rr.Scalars(v))
        self._since_flush += 1
        if self._since_flush >= self.flush_every:
            self.flush()

    def log_text(self, step: int, text: str, *, level: str = "INFO") -> None:
        """A line in the run's log (``train/log``) at training step `step`."""
        self.writer.set_time(train_step=int(step))
        self.writer.log("train/log", rr.TextLog(text, level=level))

    def flush(self) -> None:
        """Write buffered scalars to disk."""
        if self._episodes is not None and self._episodes.active:
            return  # never commit half an episode; the scalars go out with the episode
        self.writer.commit()
        self._since_flush = 0

    def record_episode(
        self,
        env: Any,
        agent: Any,
        *,
        step: int,
        seed: int | None = None,
        options: dict[str, Any] | None = None,
    ) -> EpisodeRecord:
        """Run one episode of `agent` in `env` and log it at training step `step`.

        Args:
            env: An mjnav env (not wrapped in ``RerunRecorder``).
            agent: Anything with ``reset()`` (optional) and ``act(obs, info) -> action``.
            step: Training step the episode belongs to (``train_step`` timeline).
            seed: Passed to ``env.reset``.
            options: Passed to ``env.reset``.

        Returns:
            The episode's record (``mjnav.episodes.EpisodeRecord``: success, length, return...).
        """
        if self._episodes is None:
            self._episodes = EpisodeLogger(self.writer, jpeg_quality=self.jpeg_quality)
        self.flush()
        log = self._episodes

        def begin(obs: Any, info: dict[str, Any]) -> None:
            log.begin(env, obs, info, train_step=int(step))

        try:
            record = run_episode(
                env, agent, seed=seed, options=options, on_reset=begin, on_step=log.step
            )
        except BaseException:
            log.abort()
            raise
        outcome = "success" if record["success"] else "failure"
        self.log_text(
            step,
            f"recorded episode {log.episodes - 1}: {record['scene']}, find {record['target']}: "
            f"{outcome} in {record['episode_length']} actions "
            f"(optimal {record['optimal_length']}), return {record['return']:.3f}",
            level="INFO" if record["success"] else "WARN",
        )
        self._since_flush = 0
        return record

    def close(self) -> None:
        """Write what is buffered and finalize the file (idempotent)."""
        if self.writer.closed:
            return
        if self._episodes is not None and self._episodes.active:
            self._episodes.abort()
        elif self.writer.pending:
            self.writer.commit()
        self.writer.close()

    def __enter__(self) -> TrainingLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
