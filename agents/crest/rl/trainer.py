"""One rank's recurrent-PPO training loop: rollouts, updates, logs, val evals and checkpoints.

One process (rank) runs ``num_envs`` env processes, collects a rollout of ``rollout_steps`` with
the current policy, and runs PPO epochs on it; under ``torchrun`` the ranks average gradients
every minibatch (DD-PPO). Rank 0 writes checkpoints, logs, the periodic val eval (which keeps
``best.pt``) and ``train.rrd``.
"""

from __future__ import annotations

import errno
import json
import math
import random
import signal
import sys
import time
import uuid
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import torch

from agents.crest.model.factory import make_policy
from agents.crest.perception.wrapper import load_perception, perception_record
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl.distributed import DistInfo, select_device
from agents.crest.rl.envs import env_record, make_vec_env
from agents.crest.rl.logs import ProgressBar, TrainLogs, tidy_run_folder, window_means
from agents.crest.rl.monitors import Finished, PathwayWatch, TargetWatch, cache_health
from agents.crest.rl.periodic_eval import PeriodicEval
from agents.crest.rl.ppo import PPOSettings, RolloutStorage, update
from agents.crest.rl.presets import TrainConfig, budget_used
from agents.crest.rl.profiler import Profiler, env_alone_rate
from agents.crest.rl.rollout import Rollouts, first_carry
from agents.crest.rl.vector import WorkerDiedError
from mjnav.catalog import resolve_scenes
from mjnav.fileio import atomic_write

#: Exit status of a run stopped by an env worker that died once too often.
WORKER_DIED_STATUS = 3
#: Exit status of a run stopped by a full disk (or quota): its last complete checkpoint stays.
DISK_FULL_STATUS = 4
#: The errors of a write that found no space.
_NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


class Trainer:
    """One rank's training loop (build with a resolved config; ``run()`` returns the exit code)."""

    def __init__(
        self,
        cfg: TrainConfig,
        out: Path,
        doc: dict[str, Any] | None,
        *,
        quiet: bool = False,
        profile: bool = False,
        stop_at: int | None = None,
    ) -> None:
        if stop_at is not None and (isinstance(stop_at, bool) or stop_at < 1):
            raise ValueError(f"stop_at must be a positive number of env steps, got {stop_at!r}")
        self.cfg, self.out, self.quiet, self.profile = cfg, out, quiet, profile
        #: Stop at this many env steps without ending the budget (``--stop-at``).
        self.stop_at = stop_at
        self.profiler = Profiler()
        self.timer = self.profiler.seconds
        self.dist = DistInfo()
        self.device = select_device(cfg.device, self.dist)
        self.dist.init(self.device)
        self.is_main = self.dist.rank == 0
        #: Rerun's recording id of every part of this run (``TrainLogs``), kept in checkpoints.
        self.run_id = str(doc.get("run_id") or uuid.uuid4()) if doc else str(uuid.uuid4())
        #: Step of the newest complete ``last.pt`` (None: none yet), for the stop messages.
        self.saved_step: int | None = None
        self._resumed = doc is not None
        if cfg.torch_threads:
            torch.set_num_threads(cfg.torch_threads)
        #: The training scenes; a stream of new rooms is its one name ("procedural"), which the
        #: envs and the recordings draw from.
        self.scene_names = (cfg.scenes,) if cfg.is_stream else resolve_scenes(cfg.scenes)
        # A learned detector (cfg.perception a path) runs inside the env workers; this copy
        # serves the periodic eval and the recordings, and its hash goes into checkpoints.
        saved_sha = None if doc is None else doc.get("env", {}).get("perception_sha256")
        self.detector = load_perception(cfg.perception, saved_sha)  # resume: the same file
        self.perception = perception_record(cfg.perception)
        #: The env workers keep the detector's outputs per pose (``monitors.cache_health``).
        self.has_pose_cache = self.detector is not None and bool(cfg.perception_cache_mb)
        rank_seed = cfg.seed + 1000 * self.dist.rank
        torch.manual_seed(rank_seed)
        random.seed(rank_seed)
        self.np_rng = np.random.default_rng(rank_seed)

        self.envs = make_vec_env(cfg, self.scene_names)
        self.num_workers = len(self.envs.workers)  # for the profile (closed envs have none)
        try:
            self.policy = make_policy(
                cfg.variant,
                self.envs.single_observation_space,
                self.envs.single_action_space,
                **cfg.model,
            ).to(self.device)
            self.optimizer = torch.optim.Adam(self.policy.parameters(), lr=cfg.lr, eps=cfg.adam_eps)
            self.step = self.update_idx = self.episodes = 0
            self.best_val: dict[str, float] = ckpt.Progress().best_val
            self.elapsed0 = 0.0
            #: Where the weights started (``--init-from``; None: from scratch), in checkpoints.
            self.init: dict[str, Any] | None = doc.get("init") if doc else None
            if doc is not None:
                self._restore(doc)
            elif cfg.init_from:
                self.init = ckpt.initialise(self.policy, cfg.init_from, cfg.variant)
            if stop_at is not None and stop_at <= self.step:
                raise ValueError(
                    f"--stop-at {stop_at} is not ahead of the checkpoint, which is at step "
                    f"{self.step}: give a larger step, or leave --stop-at out"
                )
        except BaseException:
            self.envs.close()
            raise
        self.ppo = PPOSettings.of(cfg)
        self.storage = RolloutStorage.for_policy(
            self.policy,
            self.envs.single_observation_space,
            cfg.rollout_steps,
            cfg.num_envs,
            self.device,
        )
        #: The last 100 finished training episodes (this rank's), for the logged means.
        self.window: deque[Finished] = deque(maxlen=100)
        self.targets = TargetWatch()
        self.pathway = PathwayWatch()
        self._cache_at_end: dict[str, float] = {}
        self.notes: list[str] = []
        self.evals = PeriodicEval(cfg, self.detector, self.targets)

    # ------------------------------------------------------------------ checkpoints
    def _restore(self, doc: dict[str, Any]) -> None:
        p = ckpt.restore(doc, self.policy, self.optimizer, self.cfg.variant)
        self.step, self.update_idx, self.episodes = p.step, p.update, p.episodes
        self.best_val, self.elapsed0 = p.best_val, p.elapsed_s
        if self.is_main and "rng" in doc:
            ckpt.set_rng_state(doc["rng"], self.np_rng)
        else:  # other ranks: fresh streams, distinct per resume point
            torch.manual_seed(self.cfg.seed + 1000 * self.dist.rank + 7919 * self.update_idx)

    def payload(self, elapsed: float) -> dict[str, Any]:
        """Everything ``--resume`` needs (``checkpoint.resume_payload``)."""
        env = env_record(self.cfg, self.perception, self.scene_names)
        progress = ckpt.Progress(
            self.step, self.update_idx, self.episodes, dict(self.best_val), elapsed
        )
        return ckpt.resume_payload(
            train_config=self.cfg.to_dict(),
            policy=self.policy,
            optimizer=self.optimizer,
            env=env,
            progress=progress,
            world_size=self.dist.world,
            np_rng=self.np_rng,
        )

    def save(self, name: str, elapsed: float) -> Path:
        extra: dict[str, Any] = {"run_id": self.run_id}
        if self.init is not None:
            extra["init"] = self.init
        path = ckpt.save(self.out / name, {**self.payload(elapsed), **extra})
        if name == "last.pt":
            self.saved_step = self.step
        return path

    # ------------------------------------------------------------------ periodic eval / record
    def validate(self) -> dict[str, Any]:
        """The greedy val eval of the current policy (``PeriodicEval.validate``)."""
        return self.evals.validate(self.policy)

    def _validate_and_keep_best(self, elapsed: float) -> dict[str, float]:
        s = self.validate()
        better = (s["success"], s["spl"]) > (self.best_val["success"], self.best_val["spl"])
        if better:
            self.best_val = {"success": float(s["success"]), "spl": float(s["spl"])}
            self.save("best.pt", elapsed)
        return {"val_success": s["success"], "val_spl": s["spl"], "val_dts": s["dts"]}

    def health(self, val_success: float) -> dict[str, float]:
        """The monitors' scalars at a val eval (``agents.crest.rl.monitors``)."""
        row = self.pathway.health(self.policy, self.storage.obs, self.step)
        overall = sum(w.success for w in self.window) / max(len(self.window), 1)
        row.update(self.targets.health(self.step, overall, val_success))
        if self.has_pose_cache:
            row.update(cache_health(self.envs))
        return row

    def record(self, logs: TrainLogs) -> None:
        """Record one greedy episode to ``train.rrd`` (a training scene, in turn; on a stream, a
        room the stream draws from the update's index)."""
        if logs.rr is not None:
            scene = (
                None
                if self.cfg.is_stream
                else self.scene_names[self.update_idx % len(self.scene_names)]
            )
            self.evals.record(
                logs.rr, self.policy, step=self.step, seed=self.update_idx, scene=scene
            )

    # ------------------------------------------------------------------ budget and schedule
    def progress(self, minutes: float) -> float:
        """Fraction of the budget used (``presets.budget_used``)."""
        return budget_used(self.cfg, self.step, self.episodes, minutes)

    def _set_lr(self, minutes: float) -> float:
        """The learning rate of the coming update (``lr_decay``: linear in ``progress``)."""
        cfg = self.cfg
        if cfg.lr_decay and cfg.time_limit_min is not None:
            # Ranks' clocks differ; every rank must take the same Adam step.
            minutes = float(self.dist.sum([minutes])[0]) / self.dist.world
        lr = cfg.lr * (1.0 - self.progress(minutes)) if cfg.lr_decay else cfg.lr
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        return lr

    def _reached_stop_at(self) -> bool:
        return self.stop_at is not None and self.step >= self.stop_at

    def _done(self, t_start: float) -> bool:
        stop = self.progress((time.perf_counter() - t_start) / 60.0) >= 1.0
        # Every rank must stop at the same update (their clocks differ).
        return bool(self.dist.sum([float(stop or self._reached_stop_at())])[0] > 0)

    # ------------------------------------------------------------------ the loop
    def run(self) -> int:
        """Train until the budget is used (or Ctrl-C / SIGTERM); returns the exit status."""
        cfg = self.cfg
        logs, bar = self._open_outputs()
        # SIGINT too: a run started in the background by a script (`nohup ... &`) inherits
        # SIGINT ignored, and Python then raises no KeyboardInterrupt for `kill -INT`.
        old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
        old_int = signal.signal(signal.SIGINT, _raise_interrupt)
        N, world = cfg.num_envs, self.dist.world
        batch = cfg.rollout_steps * N * world
        status, env_sps, steps0 = 0, None, self.step
        t_start = time.perf_counter()
        try:
            if self.profile:
                env_sps = env_alone_rate(self.envs, N, max(cfg.rollout_steps, 32))
            t_start = time.perf_counter()
            rollouts = Rollouts(
                self.policy,
                self.envs,
                self.storage,
                gamma=cfg.gamma,
                gae_lambda=cfg.gae_lambda,
                timer=self.timer,
                threads=cfg.rollout_threads,
            )
            # Env seeds distinct per run, resume point and rank.
            seed0 = cfg.seed * 100_003 + 7919 * self.update_idx + N * self.dist.rank
            carry = first_carry(self.envs, self.policy, [seed0 + i for i in range(N)], self.device)
            while not self._done(t_start):
                t0 = time.perf_counter()
                carry, finished = rollouts.collect(carry)
                lr = self._set_lr((time.perf_counter() - t_start) / 60.0)
                stats = update(
                    self.policy, self.optimizer, self.storage, self.ppo, timer=self.timer
                )
                if not all(math.isfinite(v) for v in stats.values()):
                    raise FloatingPointError(
                        f"non-finite PPO losses at update {self.update_idx + 1}: {stats}"
                    )
                self.window.extend(finished)
                self.targets.add_training(finished)
                self.update_idx += 1
                step_before = self.step
                self.step += batch
                row = self._row(finished, stats, lr, batch / (time.perf_counter() - t0), t_start)
                if self.is_main:
                    assert logs is not None
                    elapsed = self.elapsed0 + time.perf_counter() - t_start
                    self._periodic(row, step_before, elapsed, logs)
                    if bar is not None:
                        bar.show(row, batch)
            if self.is_main:
                self._final(self.elapsed0 + time.perf_counter() - t_start, logs)
        except WorkerDiedError as err:
            status = WORKER_DIED_STATUS
            path = self._save_on_stop(t_start)
            self._say(
                f"\nerror: {err} (after {self.envs.restarts} replaced workers, "
                f"--worker-restarts {cfg.worker_restarts}); saved {path} at step {self.step}; "
                f"continue with: python -m agents.crest.train --out {self.out} --resume"
            )
        except OSError as err:
            if err.errno not in _NO_SPACE:
                raise
            status = DISK_FULL_STATUS
            where = (
                f"the last complete checkpoint is {self.out / 'last.pt'} at step {self.saved_step}"
                if self.saved_step is not None
                else "no checkpoint was written yet"
            )
            self._say(
                f"\nerror: no space left on the device at step {self.step}: {err}\n{where}; "
                f"free some space, then continue with: python -m agents.crest.train "
                f"--out {self.out} --resume"
            )
        except KeyboardInterrupt:
            status = 130
            path = self._save_on_stop(t_start)
            self._say(f"\ninterrupted at step {self.step}: saved {path} (continue with --resume)")
        finally:
            signal.signal(signal.SIGTERM, old_term)
            signal.signal(signal.SIGINT, old_int)
            self._close(logs, bar)
        self._report(status, env_sps, steps0, t_start)
        return status

    def _save_on_stop(self, t_start: float) -> Path | None:
        """Rank 0: ``last.pt`` of a run that stops before its budget (its resume point)."""
        if not self.is_main:
            return None
        return self.save("last.pt", self.elapsed0 + time.perf_counter() - t_start)

    def _say(self, message: str) -> None:
        if self.is_main:
            print(message, file=sys.stderr)

    def _open_outputs(self) -> tuple[TrainLogs | None, ProgressBar | None]:
        """Rank 0: the run folder, its config.json, the logs and the progress bar."""
        if not self.is_main:
            return None, None
        self.out.mkdir(parents=True, exist_ok=True)
        if self._resumed:  # what a killed part left: temporaries, log rows, partial recordings
            self.notes += tidy_run_folder(self.out, self.update_idx)
            if (self.out / "last.pt").is_file():
                self.saved_step = self.step
        with atomic_write(self.out / "config.json") as f:
            f.write(json.dumps(self.cfg.to_dict(), indent=2) + "\n")
        logs = TrainLogs(self.out, self.cfg, self.update_idx, self.notes, self.run_id)
        for note in self.notes:
            print(f"note: {note}", file=sys.stderr)
        return logs, None if self.quiet else ProgressBar(self.cfg, self.step)

    def _row(
        self,
        finished: list[Finished],
        stats: dict[str, float],
        lr: float,
        steps_per_s: float,
        t_start: float,
    ) -> dict[str, Any]:
        """This update's log row: counters, the recent episodes' means over all ranks, losses."""
        n_finished, means = window_means(self.window, len(finished), self.dist.sum)
        self.episodes += n_finished
        return {
            "step": self.step,
            "update": self.update_idx,
            "episodes": self.episodes,
            "time_s": round(self.elapsed0 + time.perf_counter() - t_start, 1),
            "steps_per_s": round(steps_per_s, 1),
            **means,
            **stats,
            "lr": lr,
        }

    def _periodic(
        self, row: dict[str, Any], step_before: int, elapsed: float, logs: TrainLogs
    ) -> None:
        """Rank 0 after an update: val eval and monitors, logs, checkpoints, a recording."""
        cfg, tm, clock = self.cfg, self.timer, time.perf_counter
        c0 = clock()
        if cfg.eval_every and self.update_idx % cfg.eval_every == 0:
            row.update(self._validate_and_keep_best(elapsed))
            row.update(self.health(row["val_success"]))
        c1 = clock()
        if self.profile:
            row.update({f"prof_{k}_s": round(v, 4) for k, v in tm.items()})
        if self.update_idx % cfg.log_every == 0 or "val_success" in row:
            logs.scalars(row)
        c2 = clock()
        if cfg.checkpoint_every and self.update_idx % cfg.checkpoint_every == 0:
            self.save("last.pt", elapsed)
        # A --stop-at stop is a snapshot too: it is the checkpoint a comparison at that step
        # needs, and a later --resume overwrites last.pt. (The update that reaches stop_at is
        # the run's last, so this writes it once.)
        if ckpt.snapshot_due(step_before, self.step, cfg.snapshot_every) or self._reached_stop_at():
            self.save(f"step_{self.step}.pt", elapsed)
        c3 = clock()
        if cfg.record_every and self.update_idx % cfg.record_every == 0:
            self.record(logs)
        c4 = clock()
        tm["eval"] += c1 - c0
        tm["logging"] += c2 - c1
        tm["checkpoint"] += c3 - c2
        tm["record"] += c4 - c3

    def _final(self, elapsed: float, logs: TrainLogs | None) -> None:
        """Rank 0 at the end of the budget: a last val eval, ``last.pt`` and a recording."""
        cfg = self.cfg
        if cfg.eval_every and self.update_idx % cfg.eval_every != 0:
            assert logs is not None
            row = {"step": self.step, "update": self.update_idx}
            logs.scalars({**row, **self._validate_and_keep_best(elapsed)})
        self.save("last.pt", elapsed)
        if logs is not None and cfg.record_every:
            self.record(logs)

    def _close(self, logs: TrainLogs | None, bar: Any) -> None:
        if self.profile:  # the workers' caches, while they are still there
            try:
                if self.has_pose_cache:
                    self._cache_at_end = cache_health(self.envs)
            except Exception as err:  # a dead worker: the profile goes without it
                print(f"warning: perception cache stats failed: {err}", file=sys.stderr)
        closers = [self.envs.close, self.dist.close]
        closers += [bar.close] if bar is not None else []
        closers += [logs.close] if logs is not None else []
        closers += [self.evals.close]
        for close in closers:  # one failing close (e.g. a full disk) must not skip the rest
            try:
                close()
            except Exception as err:
                print(f"warning: {close.__qualname__} failed: {err}", file=sys.stderr)

    def _report(self, status: int, env_sps: float | None, steps0: int, t_start: float) -> None:
        """Rank 0 after the run: the profile, and how the run ended (with the resume command)."""
        if not self.is_main:
            return
        wall = time.perf_counter() - t_start
        if self.profile and self.step > steps0:
            extra = {"num_envs": self.cfg.num_envs, "env_workers": self.num_workers}
            extra["prev_action_input"] = self.policy.config.prev_action_input
            world, steps = self.dist.world, self.step - steps0
            extra = {**extra, **self._cache_at_end}
            self.profiler.write(self.out, steps, world, wall, env_sps, extra)
        if status == 0 and self._reached_stop_at() and self.progress(wall / 60.0) < 1:
            self._say(
                f"stopped at step {self.step} (--stop-at {self.stop_at}), before the end of the "
                f"budget; continue with: python -m agents.crest.train --out {self.out} --resume"
            )
        elif status == 0:
            self._say(
                f"done: {self.step} steps, {self.episodes} episodes, "
                f"best val SR {self.best_val['success']:.3f} -> {self.out}"
            )
