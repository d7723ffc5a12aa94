"""One rank's recurrent-PPO training loop: rollouts, updates, logs, val evals and checkpoints.

One process (rank) runs ``num_envs`` env processes, collects a rollout of ``rollout_steps`` with
the current policy, and runs PPO epochs on it; under ``torchrun`` the ranks average gradients
every minibatch (DD-PPO). Rank 0 writes checkpoints, logs, the periodic val eval (which keeps
``best.pt``) and ``train.rrd``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import random
import signal
import sys
import time
from collections import Counter, defaultdict, deque
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch
from torch import Tensor

from agents.crest.agent import CrestAgent
from agents.crest.model.factory import config_dict, make_policy
from agents.crest.model.policy import pathway_stats
from agents.crest.model.recurrent import RecurrentState
from agents.crest.perception.wrapper import load_perception, perception_record
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl.distributed import DistInfo, select_device
from agents.crest.rl.envs import OBSERVATIONS, WorkerDiedError, make_eval_env, make_vec_env
from agents.crest.rl.logs import TrainLogs
from agents.crest.rl.ppo import PPOSettings, RolloutStorage, update
from agents.crest.rl.presets import TrainConfig
from mjnav.catalog import CATEGORIES, resolve_scenes
from mjnav.episodes import run_episodes
from mjnav.episodes.scoring import episode_list
from mjnav.metrics import summarize


class Carry(NamedTuple):
    """What one rollout hands the next, per env.

    Attributes:
        obs: The current observations (a vector env's batch).
        state: The policy's recurrent state before ``obs``.
        starts: [B] bool, ``obs`` is the first of an episode.
        prev_action: [B] the action taken before ``obs`` (ignored where ``starts``).
    """

    obs: dict[str, np.ndarray]
    state: RecurrentState
    starts: Tensor
    prev_action: Tensor


#: The parts of a run that ``--profile`` times (seconds, summed over the run).
PROFILE_PARTS: tuple[str, ...] = (
    "env",
    "act",
    "storage",
    "update_forward",
    "update_backward",
    "update_optimizer",
    "eval",
    "logging",
    "checkpoint",
    "record",
)

#: Exit status of a run stopped by an env worker that died once too often.
WORKER_DIED_STATUS = 3

#: Training episodes kept per target category for ``lost_targets`` (the last ones).
TARGET_WINDOW = 100
#: A target is judged only once this many of its episodes are in its window.
TARGET_MIN_EPISODES = 30
#: ... and only while the policy succeeds in at least this share of all its recent episodes.
TARGET_MIN_OVERALL = 0.3
#: Greedy val episodes kept per category, over the periodic evals (40 episodes each, 5 of them
#: with a GarbageCan): short, so that a category lost for three evals has a window of zeros.
VAL_TARGET_WINDOW = 15
#: A category's greedy val window is judged from this many episodes on.
VAL_TARGET_MIN_EPISODES = 10
#: ... and kept only for categories with this many distinct episodes in the eval's list (the
#: evals replay the same episodes: one hard episode failed ten times is not a lost target).
VAL_TARGET_MIN_DISTINCT = 3

#: One finished training episode: (success, return, length, target category index).
Finished = tuple[float, float, float, int]


def lost_targets(
    by_target: dict[int, deque[float]],
    overall: float,
    min_episodes: int = TARGET_MIN_EPISODES,
    min_overall: float = TARGET_MIN_OVERALL,
) -> list[str]:
    """Names of the target categories the policy has stopped finding.

    A policy can lose one target while it solves the others: crest seed 1 of the ``cpu`` preset
    found 129 of the 143 val episodes with a GarbageCan at 1.5 M steps and none at 2 M, and its
    overall training SR fell only 0.75 -> 0.67 (docs/results.md). A category counts as
    lost when none of its last ``min_episodes`` or more episodes succeeded while the policy
    succeeds in at least ``min_overall`` of all its recent episodes (below that it has not
    learnt yet, and zeros say nothing). The trainer asks this of its training episodes
    (sampled actions, training scenes; seed 1 at 2 M steps: 0 of its last 50 GarbageCan
    episodes) and of the periodic greedy val episodes (unseen scenes).

    Args:
        by_target: success (1.0 or 0.0) of each recent episode, per category index.
        overall: the success rate over all recent episodes.
    """
    if overall < min_overall:
        return []
    return [
        CATEGORIES[t]
        for t, window in sorted(by_target.items())
        if len(window) >= min_episodes and not any(window)
    ]


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _passed_multiple(before: int, after: int, every: int) -> bool:
    """Whether the step count went past (or onto) a multiple of ``every`` (0: never)."""
    return every > 0 and after // every > before // every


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
        self.timer: dict[str, float] = dict.fromkeys(PROFILE_PARTS, 0.0)
        self.d = DistInfo()
        self.device = select_device(cfg.device, self.d)
        self.d.init(self.device)
        self.is_main = self.d.rank == 0
        if cfg.torch_threads:
            torch.set_num_threads(cfg.torch_threads)
        self.scene_names = resolve_scenes(cfg.scenes)
        # A learned detector (cfg.perception a path) runs inside the env workers; this copy
        # serves the periodic eval and the recordings, and its hash goes into checkpoints.
        saved_sha = None if doc is None else doc.get("env", {}).get("perception_sha256")
        self.detector = load_perception(cfg.perception, saved_sha)  # resume: the same file
        self.perception = perception_record(cfg.perception)
        rank_seed = cfg.seed + 1000 * self.d.rank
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
            self.best_val: dict[str, float] = {"success": -1.0, "spl": -1.0}
            self.elapsed0 = 0.0
            if doc is not None:
                self._restore(doc)
            if stop_at is not None and stop_at <= self.step:
                raise ValueError(
                    f"--stop-at {stop_at} is not ahead of the checkpoint, which is at step "
                    f"{self.step}: give a larger step, or leave --stop-at out"
                )
        except BaseException:
            self.envs.close()
            raise
        knobs = dataclasses.fields(PPOSettings)
        self.ppo = PPOSettings(**{f.name: getattr(cfg, f.name) for f in knobs})
        shapes = {
            k: (
                tuple(s.shape),
                torch.uint8 if k == "rgb" else torch.int64 if k == "target" else torch.float32,
            )
            for k, s in self.envs.single_observation_space.spaces.items()
        }
        # A frozen CNN's map is stored instead of rgb: the PPO epochs then skip the CNN.
        shapes = self.policy.precomputed_shapes(shapes)
        self.storage = RolloutStorage(shapes, cfg.rollout_steps, cfg.num_envs, self.device)
        self.window: deque[Finished] = deque(maxlen=100)
        self.target_window: defaultdict[int, deque[float]] = defaultdict(
            lambda: deque(maxlen=TARGET_WINDOW)
        )
        self.val_target_window: defaultdict[int, deque[float]] = defaultdict(
            lambda: deque(maxlen=VAL_TARGET_WINDOW)
        )
        self._warned_lost: set[tuple[str, str]] = set()
        self._cache_at_end: dict[str, float] = {}
        self.notes: list[str] = []
        self._eval_env = None
        self._val_episodes = None
        self._val_watched: set[str] = set()  # categories the greedy val window keeps
        self._warned_blind = False

    # ------------------------------------------------------------------ checkpoints
    def _restore(self, doc: dict[str, Any]) -> None:
        if "optimizer" not in doc:
            raise ckpt.CheckpointError(
                "this checkpoint holds weights only (made by python -m agents.crest.tools.export, "
                "e.g. under models/checkpoints/): it cannot be resumed; resume from the run's "
                "last.pt"
            )
        try:
            self.policy.load_state_dict(doc["model"])
            self.optimizer.load_state_dict(doc["optimizer"])
        except (RuntimeError, ValueError, KeyError) as err:
            raise ckpt.CheckpointError(
                f"checkpoint does not match the {self.cfg.variant!r} network: "
                f"{str(err).splitlines()[0]}"
            ) from err
        self.step, self.update_idx, self.episodes = (
            int(doc["step"]),
            int(doc["update"]),
            int(doc["episodes"]),
        )
        self.best_val = dict(doc.get("best_val", self.best_val))
        self.elapsed0 = float(doc.get("elapsed_s", 0.0))
        if self.is_main and "rng" in doc:
            ckpt.set_rng_state(doc["rng"], self.np_rng)
        else:  # other ranks: fresh streams, distinct per resume point
            torch.manual_seed(self.cfg.seed + 1000 * self.d.rank + 7919 * self.update_idx)

    def payload(self, elapsed: float) -> dict[str, Any]:
        """Everything ``--resume`` needs: config, weights, optimiser, counters and RNG states."""
        model_cfg = {
            k: list(v) if isinstance(v, tuple) else v
            for k, v in config_dict(self.policy.config).items()
        }
        return {
            "variant": self.cfg.variant,
            "model_config": model_cfg,
            "train_config": self.cfg.to_dict(),
            "env": {
                "render_size": self.cfg.render_size,
                "observations": list(OBSERVATIONS),
                **self.perception,
                "scenes": list(self.scene_names),
                "max_episode_steps": self.cfg.max_episode_steps,
            },
            "model": self.policy.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "step": self.step,
            "update": self.update_idx,
            "episodes": self.episodes,
            "best_val": dict(self.best_val),
            "elapsed_s": elapsed,
            "world_size": self.d.world,
            "rng": ckpt.rng_state(self.np_rng),
        }

    def save(self, name: str, elapsed: float) -> Path:
        return ckpt.save(self.out / name, self.payload(elapsed))

    # ------------------------------------------------------------------ periodic eval / record
    def _eval_env_get(self) -> Any:
        if self._eval_env is None:
            keys = OBSERVATIONS if self.detector is None else ("rgb", "target")
            self._eval_env = make_eval_env(keys, self.cfg.render_size, self.cfg.eval_max_steps)
        return self._eval_env

    def validate(self) -> dict[str, float]:
        """Greedy SR/SPL/DTS on the first ``eval_episodes`` of the val list (spread over kinds)."""
        if self._val_episodes is None:
            self._val_episodes = episode_list("val", self.cfg.eval_episodes)
            distinct = Counter(e.target for e in self._val_episodes)
            self._val_watched = {c for c, n in distinct.items() if n >= VAL_TARGET_MIN_DISTINCT}
        agent = CrestAgent(
            self.policy, image_size=(self.cfg.render_size,) * 2, perception=self.detector
        )
        rng_state = torch.get_rng_state()
        records = run_episodes(self._eval_env_get(), agent, self._val_episodes)
        torch.set_rng_state(rng_state)  # eval draws nothing, but keep the stream exact anyway
        for rec in records:
            if rec["target"] in self._val_watched:
                window = self.val_target_window[CATEGORIES.index(rec["target"])]
                window.append(float(rec["success"]))
        return summarize(records)

    def record(self, logs: TrainLogs) -> None:
        """Record one sampled greedy episode to ``train.rrd`` (a training scene, in turn)."""
        if logs.rr is None:
            return
        agent = CrestAgent(
            self.policy, image_size=(self.cfg.render_size,) * 2, perception=self.detector
        )
        env = self._eval_env_get()
        scene = self.scene_names[self.update_idx % len(self.scene_names)]
        logs.rr.record_episode(
            env, agent, step=self.step, seed=self.update_idx, options={"scene": scene}
        )

    # ------------------------------------------------------------------ the loop
    def progress(self, minutes: float) -> float:
        """Fraction of the budget used: the largest of steps, episodes and minutes (0 to 1)."""
        cfg = self.cfg
        used = [0.0]
        if cfg.total_steps is not None:
            used.append(self.step / cfg.total_steps)
        if cfg.total_episodes is not None:
            used.append(self.episodes / cfg.total_episodes)
        if cfg.time_limit_min is not None:
            used.append(minutes / cfg.time_limit_min)
        return min(1.0, max(used))

    def _set_lr(self, minutes: float) -> float:
        """The learning rate of the coming update (``lr_decay``: linear in ``progress``)."""
        cfg = self.cfg
        if cfg.lr_decay and cfg.time_limit_min is not None:
            # Ranks' clocks differ; every rank must take the same Adam step.
            minutes = float(self.d.sum([minutes])[0]) / self.d.world
        lr = cfg.lr * (1.0 - self.progress(minutes)) if cfg.lr_decay else cfg.lr
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        return lr

    def _reached_stop_at(self) -> bool:
        """Whether the run has reached its ``--stop-at`` step (never without one)."""
        return self.stop_at is not None and self.step >= self.stop_at

    def _done(self, t_start: float) -> bool:
        stop = self.progress((time.perf_counter() - t_start) / 60.0) >= 1.0
        stop = stop or self._reached_stop_at()
        # Every rank must stop at the same update (their clocks differ).
        return bool(self.d.sum([float(stop)])[0] > 0)

    def collect(self, carry: Carry, ep: dict[str, np.ndarray]) -> tuple[Carry, list[Finished]]:
        """One rollout of ``rollout_steps`` (policy in eval mode: no mask, no dropout).

        Each step's observations are copied once into the storage and the policy acts on
        those views; ``act`` runs under ``torch.inference_mode``.

        Returns:
            The carry for the next rollout and (success, return, length, target) of each
            episode that ended in it (episodes cut by a replaced worker are left out).
        """
        self.policy.eval()
        threads = torch.get_num_threads()
        if self.cfg.rollout_threads:
            torch.set_num_threads(self.cfg.rollout_threads)
        # A normal (not inference-mode) copy of the state: the update backpropagates from it.
        self.storage.state0 = RecurrentState(*(x.clone() for x in carry.state))
        try:
            with torch.inference_mode():
                carry, finished, last_value = self._collect(carry, ep)
        finally:
            torch.set_num_threads(threads)
        t0 = time.perf_counter()
        self.storage.compute_gae(last_value.clone(), self.cfg.gamma, self.cfg.gae_lambda)
        self.timer["storage"] += time.perf_counter() - t0
        return carry, finished

    def _collect(
        self, carry: Carry, ep: dict[str, np.ndarray]
    ) -> tuple[Carry, list[Finished], Tensor]:
        policy, st, tm, clock = self.policy, self.storage, self.timer, time.perf_counter
        obs, state, starts, prev_action = carry
        finished: list[Finished] = []
        for t in range(self.cfg.rollout_steps):
            t0 = clock()
            pre = policy.precompute(obs)  # a frozen CNN's map (act time), else obs itself
            tp = clock()
            stored = st.put_obs(t, pre)
            t1 = clock()
            res = policy.act(stored, state, starts, prev_action=prev_action)
            actions = res.action.numpy() if self.device.type == "cpu" else res.action.cpu().numpy()
            t2 = clock()
            # A copy: step() writes the next observations into the same (shared) buffers.
            targets = np.array(obs["target"]).reshape(len(actions), -1)[:, 0]
            next_obs, reward, term, trunc, infos = self.envs.step(actions)
            t3 = clock()
            done = np.logical_or(term, trunc)
            st.insert(t, starts, res.action, res.log_prob, res.value, reward, done, prev_action)
            ep["ret"] += reward
            ep["len"] += 1
            for i in np.flatnonzero(done):
                if not infos["restarted"][i]:
                    finished.append(
                        (
                            float(infos["success"][i]),
                            float(ep["ret"][i]),
                            float(ep["len"][i]),
                            int(targets[i]),
                        )
                    )
                ep["ret"][i] = 0.0
                ep["len"][i] = 0
            obs, state, prev_action = next_obs, res.state, res.action
            starts = torch.from_numpy(done).to(self.device)
            t4 = clock()
            tm["storage"] += (t1 - tp) + (t4 - t3)
            tm["act"] += (t2 - t1) + (tp - t0)
            tm["env"] += t3 - t2
        t0 = clock()
        last_value = policy.act(obs, state, starts, prev_action=prev_action).value
        tm["act"] += clock() - t0
        return Carry(obs, state, starts, prev_action), finished, last_value

    def env_alone_rate(self, steps: int) -> float:
        """Env steps/s of this run's vector env alone, random non-DONE actions (the profile's
        reference: what the trainer would reach if the agent cost nothing)."""
        rng = np.random.default_rng(12345)
        N = self.cfg.num_envs
        self.envs.reset(seed=[10_000_019 + i for i in range(N)])
        for _ in range(2):  # warm-up
            self.envs.step(rng.integers(0, 5, N))
        t0 = time.perf_counter()
        for _ in range(steps):
            self.envs.step(rng.integers(0, 5, N))  # 5 = DONE excluded
        return steps * N / (time.perf_counter() - t0)

    def run(self) -> int:
        """Train until the budget is used (or Ctrl-C / SIGTERM); returns the exit status."""
        cfg, out = self.cfg, self.out
        logs = None
        if self.is_main:
            out.mkdir(parents=True, exist_ok=True)
            (out / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2) + "\n")
            logs = TrainLogs(out, cfg, self.update_idx, self.notes)
            for note in self.notes:
                print(f"note: {note}", file=sys.stderr)
        bar = None
        if self.is_main and not self.quiet:
            from tqdm import tqdm

            bar = tqdm(
                total=cfg.total_steps,
                initial=self.step,
                unit="step",
                file=sys.stderr,
                dynamic_ncols=True,
                mininterval=1.0 if sys.stderr.isatty() else 30.0,
                desc=f"{cfg.variant}",
            )
        old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
        t_start = time.perf_counter()
        status = 0
        N, world = cfg.num_envs, self.d.world
        base_seed = cfg.seed * 100_003 + 7919 * self.update_idx + N * self.d.rank
        env_sps = None
        steps0 = self.step
        try:
            if self.profile:
                env_sps = self.env_alone_rate(max(cfg.rollout_steps, 32))
            t_start = time.perf_counter()
            obs, _ = self.envs.reset(seed=[base_seed + i for i in range(N)])
            carry = Carry(
                obs,
                self.policy.initial_state(N),
                torch.ones(N, dtype=torch.bool, device=self.device),
                torch.zeros(N, dtype=torch.long, device=self.device),
            )
            ep = {"ret": np.zeros(N), "len": np.zeros(N, dtype=np.int64)}
            while not self._done(t_start):
                t0 = time.perf_counter()
                carry, finished = self.collect(carry, ep)
                lr = self._set_lr((time.perf_counter() - t_start) / 60.0)
                stats = update(
                    self.policy, self.optimizer, self.storage, self.ppo, timer=self.timer
                )
                self.window.extend(finished)
                for success, *_, target in finished:
                    self.target_window[target].append(success)
                self.update_idx += 1
                step_before = self.step
                self.step += cfg.rollout_steps * N * world
                sums = self.d.sum(
                    [
                        float(len(finished)),
                        *(sum(w[k] for w in self.window) for k in range(3)),
                        float(len(self.window)),
                    ]
                )
                self.episodes += int(sums[0])
                n_win = max(sums[4], 1.0)
                row: dict[str, Any] = {
                    "step": self.step,
                    "update": self.update_idx,
                    "episodes": self.episodes,
                    "time_s": round(self.elapsed0 + time.perf_counter() - t_start, 1),
                    "steps_per_s": round(
                        cfg.rollout_steps * N * world / (time.perf_counter() - t0), 1
                    ),
                    "success": sums[1] / n_win if sums[4] else None,
                    "reward": sums[2] / n_win if sums[4] else None,
                    "episode_length": sums[3] / n_win if sums[4] else None,
                    **stats,
                    "lr": lr,
                }
                if not all(math.isfinite(v) for v in stats.values()):
                    raise FloatingPointError(
                        f"non-finite PPO losses at update {self.update_idx}: {stats}"
                    )
                if self.is_main:
                    assert logs is not None
                    tm, clock = self.timer, time.perf_counter
                    elapsed = self.elapsed0 + clock() - t_start
                    c0 = clock()
                    if cfg.eval_every and self.update_idx % cfg.eval_every == 0:
                        row.update(self._validate_and_keep_best(elapsed))
                        row.update(self._pathway_health())
                        row.update(self._target_health(row["val_success"]))
                        row.update(self._cache_health())
                    c1 = clock()
                    if self.profile:
                        row.update({f"prof_{k}_s": round(v, 4) for k, v in tm.items()})
                    if self.update_idx % cfg.log_every == 0 or "val_success" in row:
                        logs.scalars(row)
                    c2 = clock()
                    if cfg.checkpoint_every and self.update_idx % cfg.checkpoint_every == 0:
                        self.save("last.pt", elapsed)
                    # A --stop-at stop is a snapshot too: it is the checkpoint a comparison at
                    # that step needs, and a later --resume overwrites last.pt. (The update that
                    # reaches stop_at is the run's last, so this writes it once.)
                    snapshot = _passed_multiple(step_before, self.step, cfg.snapshot_every)
                    if snapshot or self._reached_stop_at():
                        self.save(f"step_{self.step}.pt", elapsed)
                    c3 = clock()
                    if cfg.record_every and self.update_idx % cfg.record_every == 0:
                        self.record(logs)
                    c4 = clock()
                    tm["eval"] += c1 - c0
                    tm["logging"] += c2 - c1
                    tm["checkpoint"] += c3 - c2
                    tm["record"] += c4 - c3
                    if bar is not None:
                        bar.update(cfg.rollout_steps * N * world)
                        bar.set_postfix(
                            sps=row["steps_per_s"],
                            R=f"{row['reward']:.2f}" if row["reward"] is not None else "-",
                            SR=f"{row['success']:.2f}" if row["success"] is not None else "-",
                            ep=self.episodes,
                            refresh=False,
                        )
            if self.is_main:
                elapsed = self.elapsed0 + time.perf_counter() - t_start
                if cfg.eval_every and self.update_idx % cfg.eval_every != 0:
                    assert logs is not None
                    logs.scalars(
                        {
                            "step": self.step,
                            "update": self.update_idx,
                            **self._validate_and_keep_best(elapsed),
                        }
                    )
                self.save("last.pt", elapsed)
                if logs is not None and cfg.record_every:
                    self.record(logs)
        except WorkerDiedError as err:
            status = WORKER_DIED_STATUS
            if self.is_main:
                path = self.save("last.pt", self.elapsed0 + time.perf_counter() - t_start)
                print(
                    f"\nerror: {err} (after {self.envs.restarts} replaced workers, "
                    f"--worker-restarts {cfg.worker_restarts}); saved {path} at step "
                    f"{self.step}; continue with: python -m agents.crest.train --out {out} "
                    "--resume",
                    file=sys.stderr,
                )
        except KeyboardInterrupt:
            status = 130
            if self.is_main:
                path = self.save("last.pt", self.elapsed0 + time.perf_counter() - t_start)
                print(
                    f"\ninterrupted at step {self.step}: saved {path} (continue with --resume)",
                    file=sys.stderr,
                )
        finally:
            signal.signal(signal.SIGTERM, old_term)
            if self.profile:  # the workers' caches, while they are still there
                try:
                    self._cache_at_end = self._cache_health()
                except Exception as err:  # a dead worker: the profile goes without it
                    print(f"warning: perception cache stats failed: {err}", file=sys.stderr)
            closers = [self.envs.close, self.d.close]
            closers += [bar.close] if bar is not None else []
            closers += [logs.close] if logs is not None else []
            closers += [self._eval_env.close] if self._eval_env is not None else []
            for close in closers:  # one failing close (e.g. a full disk) must not skip the rest
                try:
                    close()
                except Exception as err:
                    print(f"warning: {close.__qualname__} failed: {err}", file=sys.stderr)
        if self.is_main and self.profile and self.step > steps0:
            self._write_profile(env_sps, self.step - steps0, time.perf_counter() - t_start)
        minutes = (time.perf_counter() - t_start) / 60.0
        if self.is_main and status == 0 and self._reached_stop_at() and self.progress(minutes) < 1:
            print(
                f"stopped at step {self.step} (--stop-at {self.stop_at}), before the end of the "
                f"budget; continue with: python -m agents.crest.train --out {out} --resume",
                file=sys.stderr,
            )
        elif self.is_main and status == 0:
            print(
                f"done: {self.step} steps, {self.episodes} episodes, "
                f"best val SR {self.best_val['success']:.3f} -> {out}",
                file=sys.stderr,
            )
        return status

    def _write_profile(self, env_sps: float | None, steps: int, wall: float) -> dict[str, Any]:
        """``--profile``: ``OUT/profile.json`` and a table on stderr (this rank's steps)."""
        tm = self.timer
        local = steps // self.d.world
        update_s = tm["update_forward"] + tm["update_backward"] + tm["update_optimizer"]
        train_loop = sum(tm.values())
        prof: dict[str, Any] = {
            "train_sps": steps / wall,
            "env_sps": env_sps,
            "train_over_env": (steps / wall) / env_sps if env_sps else None,
            "update_ms_per_sample": 1e3 * update_s / local,
            "act_ms_per_sample": 1e3 * tm["act"] / local,
            "env_ms_per_sample": 1e3 * tm["env"] / local,
            "storage_ms_per_sample": 1e3 * tm["storage"] / local,
            "steps": steps,
            "wall_s": wall,
            "seconds": {**tm, "other": max(0.0, wall - train_loop)},
            "num_envs": self.cfg.num_envs,
            "env_workers": self.num_workers,
            "torch_threads": torch.get_num_threads(),
            "prev_action_input": self.policy.config.prev_action_input,
            **self._cache_at_end,
        }
        (self.out / "profile.json").write_text(json.dumps(prof, indent=2) + "\n")
        lines = [f"profile ({steps} steps, {wall:.1f} s): {prof['train_sps']:.0f} steps/s"]
        if env_sps:
            lines[0] += f", env alone {env_sps:.0f} steps/s (x{prof['train_over_env']:.2f})"
        for k, v in prof["seconds"].items():
            lines.append(f"  {k:<18}{v:>9.2f} s {1e3 * v / local:>8.3f} ms/sample")
        if "perception_cache_hit_rate" in prof:
            lines.append(
                f"  perception cache: hit rate {prof['perception_cache_hit_rate']:.3f}, "
                f"{prof['perception_cache_mb']:.0f} MB"
            )
        print("\n".join(lines), file=sys.stderr)
        return prof

    def _cache_health(self) -> dict[str, float]:
        """The env workers' pose caches (learned perception): hit rate over the run and MB held
        (``metrics.jsonl`` and ``train.rrd`` at each val eval)."""
        if self.detector is None or not self.cfg.perception_cache_mb:
            return {}
        st = self.envs.perception_cache_stats()
        return {"perception_cache_hit_rate": st["hit_rate"], "perception_cache_mb": st["mb"]}

    def _pathway_health(self) -> dict[str, float]:
        """``live_units`` and ``token_spread`` of the visual pathway on the last rollout's
        observations (``pathway_stats``; logged at each val eval to ``metrics.jsonl`` and
        ``train.rrd``, not to ``log.csv``, whose columns a resumed run keeps). The first time no
        unit is live it warns: the policy has gone blind, which no loss shows."""
        training = self.policy.training
        self.policy.eval()
        try:
            with torch.no_grad():
                stats = pathway_stats(*self.policy.visual_pathway(self.storage.obs))
        finally:
            self.policy.train(training)
        if stats["live_units"] == 0.0 and not self._warned_blind:
            self._warned_blind = True
            print(
                f"\nwarning: at step {self.step} no unit of the state embedding is active on "
                "the last rollout's observations: the policy is blind (it acts on the target "
                "shortcut and its memory alone, and no gradient reaches its encoder); "
                "docs/results.md, 'What the agents see, and what PPO sees'",
                file=sys.stderr,
            )
        return {"live_units": stats["live_units"], "token_spread": stats["token_spread"]}

    def _target_health(self, val_success: float) -> dict[str, float]:
        """Per-category success, at each val eval (logged to ``metrics.jsonl`` and ``train.rrd``):
        ``target_success_min``, the lowest training SR of any category with at least
        ``TARGET_MIN_EPISODES`` episodes in its window (this rank's envs, sampled actions), and
        ``val_target_success_min``, the same over the greedy val episodes of the recent evals
        (``VAL_TARGET_WINDOW`` per category with ``VAL_TARGET_MIN_DISTINCT`` episodes in the
        list, judged from ``VAL_TARGET_MIN_EPISODES``). Warns once per category and kind of
        episode that the policy does not find it (``lost_targets``; the overall SR hides it),
        and again after a success in its window (lost, found, lost again). The windows start
        empty in a resumed run.

        Args:
            val_success: this eval's val SR (the greedy check's ``overall``).
        """
        overall = sum(w[0] for w in self.window) / max(len(self.window), 1)
        checks = (
            ("target_success_min", "training", self.target_window, overall, TARGET_MIN_EPISODES),
            (
                "val_target_success_min",
                "greedy val",
                self.val_target_window,
                val_success,
                VAL_TARGET_MIN_EPISODES,
            ),
        )
        out: dict[str, float] = {}
        for key, kind, windows, rate, min_episodes in checks:
            judged = [w for w in windows.values() if len(w) >= min_episodes]
            if not judged:
                continue
            out[key] = min(sum(w) / len(w) for w in judged)
            found = {(kind, CATEGORIES[t]) for t, w in windows.items() if any(w)}
            self._warned_lost -= found
            for name in lost_targets(windows, rate, min_episodes=min_episodes):
                if (kind, name) in self._warned_lost:
                    continue
                self._warned_lost.add((kind, name))
                n = len(windows[CATEGORIES.index(name)])
                print(
                    f"\nwarning: at step {self.step} none of the last {n} {kind} episodes with "
                    f"target {name} succeeded, while {rate:.2f} of all recent ones did: the "
                    "policy does not find this target (lost, or never learnt); docs/results.md, "
                    "'Two seeds of crest at 2 M steps'",
                    file=sys.stderr,
                )
        return out

    def _validate_and_keep_best(self, elapsed: float) -> dict[str, float]:
        s = self.validate()
        better = (s["success"], s["spl"]) > (self.best_val["success"], self.best_val["spl"])
        if better:
            self.best_val = {"success": float(s["success"]), "spl": float(s["spl"])}
            self.save("best.pt", elapsed)
        return {"val_success": s["success"], "val_spl": s["spl"], "val_dts": s["dts"]}
