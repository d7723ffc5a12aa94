"""``python -m agents.crest.train``: one-stage recurrent-PPO training, data-parallel under torchrun.

One process (rank) runs ``num_envs`` env processes (gymnasium ``AsyncVectorEnv``), collects a
rollout of ``rollout_steps`` with the current policy, and runs PPO epochs on it; with
``torchrun --nproc-per-node N`` the ranks average gradients by all-reduce every minibatch
(DD-PPO, Wijmans et al. 2020: gloo on CPU, nccl on GPU). Rank 0 writes checkpoints, logs, the
periodic val eval (which keeps ``best.pt``) and ``train.rrd``.

Outputs in ``--out``: ``last.pt`` (every ``checkpoint_every`` updates, at the end and on Ctrl-C),
``best.pt`` (best val success rate), ``config.json``, ``log.csv`` and ``metrics.jsonl``
(always), ``tb/`` (if TensorBoard is installed), ``train.rrd`` (if rerun-sdk is installed).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import functools
import json
import math
import os
import random
import signal
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist

from agents.crest import checkpoint as ckpt
from agents.crest import presets
from agents.crest.factory import config_dict, make_policy
from agents.crest.ppo import PPOSettings, RolloutStorage, update
from agents.crest.presets import TrainConfig

#: The observations every trained variant gets (SAVN ignores the detections).
OBSERVATIONS: tuple[str, ...] = ("rgb", "target", "detections")

CSV_FIELDS: tuple[str, ...] = (
    "step",
    "update",
    "episodes",
    "time_s",
    "steps_per_s",
    "reward",
    "success",
    "episode_length",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_frac",
    "grad_norm",
    "val_success",
    "val_spl",
    "val_dts",
    "lr",
)


def _make_env(
    scenes: Any, render_size: int, max_steps: int | None, cache: int, worker: bool = True
) -> Any:
    """Env factory run inside each worker process (module level: picklable for ``spawn``)."""
    if worker:
        # The parent handles Ctrl-C (saves a checkpoint, then closes the workers); a worker
        # that died on the same SIGINT first would make that shutdown fail.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("MUJOCO_GL", "egl")
    import gymnasium as gym

    import mjnav  # noqa: F401 - registers the env

    return gym.make(
        "mjnav/ObjectNav-v0",
        scenes=scenes,
        observations=OBSERVATIONS,
        render_size=render_size,
        max_episode_steps=max_steps,
        compute_optimal_length=False,  # training needs no SPL; saves a shortest path per reset
        scene_cache_size=cache,
        disable_env_checker=True,
    )


def make_vec_env(cfg: TrainConfig, scene_names: tuple[str, ...]) -> Any:
    """``num_envs`` env processes (one per env, ``spawn``), resetting in the same step."""
    from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

    # Keep every training scene compiled when there are few (the quick preset): a scene switch
    # costs ~0.2 s; with the full 80 scenes the env's default LRU of 4 applies.
    cache = len(scene_names) if len(scene_names) <= 8 else 4
    args = (list(scene_names), cfg.render_size, cfg.max_episode_steps, cache)
    if cfg.vectorization == "sync":
        fn = functools.partial(_make_env, *args, worker=False)
        return SyncVectorEnv([fn] * cfg.num_envs, autoreset_mode=AutoresetMode.SAME_STEP)
    fn = functools.partial(_make_env, *args)
    return AsyncVectorEnv(
        [fn] * cfg.num_envs, context="spawn", autoreset_mode=AutoresetMode.SAME_STEP
    )


class _DistInfo:
    """Rank, world size and whether torch.distributed is in use."""

    def __init__(self) -> None:
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        self.enabled = self.world > 1

    def init(self, device: torch.device) -> None:
        if self.enabled and not dist.is_initialized():
            backend = "nccl" if device.type == "cuda" else "gloo"
            dist.init_process_group(backend=backend)

    def sum(self, values: list[float]) -> list[float]:
        """Element-wise sum over ranks (identity in one process)."""
        if not self.enabled:
            return values
        t = torch.tensor(values, dtype=torch.float64)
        dist.all_reduce(t)
        return t.tolist()

    def close(self) -> None:
        if self.enabled and dist.is_initialized():
            dist.destroy_process_group()


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


#: Program name in usage and help when run as a module (``mjnav train`` passes its own).
PROG = "python -m agents.crest.train"


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    """The argument parser; ``prog`` is the name shown in usage and help."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Train a CResT variant with recurrent PPO on mjnav (one stage, from scratch). "
        "Run under `torchrun --nproc-per-node N` for data-parallel training.",
    )
    p.add_argument(
        "--preset",
        default="quick",
        choices=list(presets.PRESETS),
        help="quick (2-core CPU, ~20 min) or paper (Sec. 4.1, GPUs); default quick",
    )
    p.add_argument("--out", required=True, help="run folder (checkpoints, logs, train.rrd)")
    p.add_argument(
        "--resume",
        nargs="?",
        const="",
        default=None,
        metavar="CKPT",
        help="continue from CKPT (default OUT/last.pt); the config comes from it",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--print-config", action="store_true", help="print the resolved config as JSON and exit"
    )
    presets.add_config_arguments(p)
    return p


def _resolve_config(args: argparse.Namespace) -> tuple[TrainConfig, dict[str, Any] | None]:
    """The run's config and, when resuming, the checkpoint document."""
    overrides = presets.overrides_from_args(args)
    if args.resume is None:
        return presets.resolve(args.preset, overrides), None
    path = Path(args.resume or Path(args.out) / "last.pt")
    doc = ckpt.load(path)
    try:
        saved = TrainConfig.from_dict(doc["train_config"])
    except (TypeError, ValueError) as err:
        raise ckpt.CheckpointError(
            f"checkpoint {path} has a train config this code cannot use: {err}"
        ) from err
    if "model" in overrides:
        overrides["model"] = {**saved.model, **overrides["model"]}
    cfg = dataclasses.replace(saved, **overrides)
    changed = [f for f in presets.STRUCTURAL_FIELDS if getattr(cfg, f) != getattr(saved, f)]
    if changed:
        raise ckpt.CheckpointError(
            f"cannot resume {path} with a different {', '.join(changed)}: the checkpoint is "
            + ", ".join(f"{f}={getattr(saved, f)!r}" for f in changed)
            + "; start a new --out instead"
        )
    return cfg, doc


def _device(cfg: TrainConfig, d: _DistInfo) -> torch.device:
    if cfg.device == "cuda" or (cfg.device == "auto" and torch.cuda.is_available()):
        if not torch.cuda.is_available():
            raise ValueError("device 'cuda' requested but CUDA is not available")
        torch.cuda.set_device(d.local_rank)
        return torch.device("cuda", d.local_rank)
    return torch.device("cpu")


class _Logs:
    """Rank 0's outputs: CSV + JSONL (always), TensorBoard and Rerun when installed."""

    def __init__(
        self, out: Path, cfg: TrainConfig, resumed_update: int, quiet_notes: list[str]
    ) -> None:
        self.out = out
        new = not (out / "log.csv").exists()
        self.csv_file = open(out / "log.csv", "a", newline="")  # noqa: SIM115 - closed in close()
        self.csv = csv.DictWriter(self.csv_file, fieldnames=CSV_FIELDS, extrasaction="ignore")
        if new:
            self.csv.writeheader()
        self.jsonl = open(out / "metrics.jsonl", "a")  # noqa: SIM115
        self.tb = None
        try:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(str(out / "tb"))
        except ImportError:
            quiet_notes.append("TensorBoard not installed (pip install tensorboard): skipping tb/")
        self.rr = None
        try:
            from viz.training import TrainingLogger

            name = "train.rrd" if resumed_update == 0 else f"train.resume{resumed_update}.rrd"
            self.rr = TrainingLogger(out / name, config=cfg.to_dict(), run_name=out.name)
        except ImportError:
            quiet_notes.append("rerun-sdk not installed (pip install 'mjnav[viz]'): no train.rrd")

    def scalars(self, row: dict[str, Any]) -> None:
        self.csv.writerow({k: ("" if v is None else v) for k, v in row.items()})
        self.csv_file.flush()
        self.jsonl.write(json.dumps({k: v for k, v in row.items() if v is not None}) + "\n")
        self.jsonl.flush()
        step = int(row["step"])
        values = {
            k: float(v) for k, v in row.items() if k not in ("step", "update") and v is not None
        }
        if self.tb is not None:
            for k, v in values.items():
                self.tb.add_scalar(f"train/{k}", v, step)
        if self.rr is not None:
            self.rr.log_scalars(step, **{k: v for k, v in values.items() if math.isfinite(v)})

    def close(self) -> None:
        self.csv_file.close()
        self.jsonl.close()
        if self.tb is not None:
            self.tb.close()
        if self.rr is not None:
            self.rr.close()


class Trainer:
    """One rank's training loop (build with a resolved config; ``run()`` returns the exit code)."""

    def __init__(
        self, cfg: TrainConfig, out: Path, doc: dict[str, Any] | None, *, quiet: bool = False
    ) -> None:
        from mjnav.config import resolve_scenes

        self.cfg, self.out, self.quiet = cfg, out, quiet
        self.d = _DistInfo()
        self.device = _device(cfg, self.d)
        self.d.init(self.device)
        self.is_main = self.d.rank == 0
        if cfg.torch_threads:
            torch.set_num_threads(cfg.torch_threads)
        if cfg.variant == "random":
            raise ValueError(
                "the random variant has nothing to train; evaluate it with "
                "python -m agents.crest.evaluate --agent random"
            )
        self.scene_names = resolve_scenes(cfg.scenes)
        rank_seed = cfg.seed + 1000 * self.d.rank
        torch.manual_seed(rank_seed)
        random.seed(rank_seed)
        self.np_rng = np.random.default_rng(rank_seed)

        self.envs = make_vec_env(cfg, self.scene_names)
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
        except BaseException:
            self.envs.close()
            raise
        self.ppo = PPOSettings(
            clip=cfg.clip,
            epochs=cfg.epochs,
            minibatches=cfg.minibatches,
            value_coef=cfg.value_coef,
            entropy_coef=cfg.entropy_coef,
            max_grad_norm=cfg.max_grad_norm,
        )
        shapes = {
            k: (
                tuple(s.shape),
                torch.uint8 if k == "rgb" else torch.int64 if k == "target" else torch.float32,
            )
            for k, s in self.envs.single_observation_space.spaces.items()
        }
        self.storage = RolloutStorage(shapes, cfg.rollout_steps, cfg.num_envs, self.device)
        self.window: deque[tuple[float, float, float]] = deque(maxlen=100)
        self.notes: list[str] = []
        self._eval_env = None
        self._val_episodes = None

    # ------------------------------------------------------------------ checkpoints
    def _restore(self, doc: dict[str, Any]) -> None:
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
            from agents.crest.evaluate import make_eval_env

            self._eval_env = make_eval_env(
                OBSERVATIONS, self.cfg.render_size, self.cfg.eval_max_steps
            )
        return self._eval_env

    def validate(self) -> dict[str, float]:
        """Greedy SR/SPL/DTS on the first ``eval_episodes`` of the val list (spread over kinds)."""
        from agents.crest.agent import CrestAgent
        from agents.crest.evaluate import episode_list, run_episodes
        from mjnav.metrics import summarize

        if self._val_episodes is None:
            self._val_episodes = episode_list("val", self.cfg.eval_episodes)
        agent = CrestAgent(self.policy, image_size=(self.cfg.render_size,) * 2)
        rng_state = torch.get_rng_state()
        records = run_episodes(self._eval_env_get(), agent, self._val_episodes)
        torch.set_rng_state(rng_state)  # eval draws nothing, but keep the stream exact anyway
        return summarize(records)

    def record(self, logs: _Logs) -> None:
        from agents.crest.agent import CrestAgent

        if logs.rr is None:
            return
        agent = CrestAgent(self.policy, image_size=(self.cfg.render_size,) * 2)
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

    def _done(self, t_start: float) -> bool:
        stop = self.progress((time.perf_counter() - t_start) / 60.0) >= 1.0
        # Every rank must stop at the same update (their clocks differ).
        return bool(self.d.sum([float(stop)])[0] > 0)

    def collect(
        self,
        obs: dict[str, np.ndarray],
        state: Any,
        starts: torch.Tensor,
        ep: dict[str, np.ndarray],
    ):
        """One rollout of ``rollout_steps`` (policy in eval mode: no mask, no dropout)."""
        policy, st = self.policy, self.storage
        policy.eval()
        st.state0 = state.detach()
        finished: list[tuple[float, float, float]] = []
        with torch.no_grad():
            for t in range(self.cfg.rollout_steps):
                res = policy.act(obs, state, starts)
                actions = res.action.cpu().numpy()
                next_obs, reward, term, trunc, _ = self.envs.step(actions)
                done = np.logical_or(term, trunc)
                st.insert(
                    t,
                    obs,
                    starts,
                    res.action,
                    res.log_prob,
                    res.value,
                    torch.as_tensor(reward, dtype=torch.float32, device=self.device),
                    torch.as_tensor(done, device=self.device),
                )
                ep["ret"] += reward
                ep["len"] += 1
                for i in np.flatnonzero(done):
                    # Only a successful DONE earns a positive reward (+5).
                    finished.append(
                        (float(term[i] and reward[i] > 0), float(ep["ret"][i]), float(ep["len"][i]))
                    )
                    ep["ret"][i] = 0.0
                    ep["len"][i] = 0
                obs, state = next_obs, res.state
                starts = torch.as_tensor(done, device=self.device)
            last_value = policy.act(obs, state, starts).value
        st.compute_gae(last_value, self.cfg.gamma, self.cfg.gae_lambda)
        return obs, state, starts, finished

    def run(self) -> int:
        cfg, out = self.cfg, self.out
        logs = None
        if self.is_main:
            out.mkdir(parents=True, exist_ok=True)
            (out / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2) + "\n")
            logs = _Logs(out, cfg, self.update_idx, self.notes)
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
        try:
            obs, _ = self.envs.reset(seed=[base_seed + i for i in range(N)])
            state = self.policy.initial_state(N)
            starts = torch.ones(N, dtype=torch.bool, device=self.device)
            ep = {"ret": np.zeros(N), "len": np.zeros(N, dtype=np.int64)}
            while not self._done(t_start):
                t0 = time.perf_counter()
                obs, state, starts, finished = self.collect(obs, state, starts, ep)
                lr = self._set_lr((time.perf_counter() - t_start) / 60.0)
                stats = update(self.policy, self.optimizer, self.storage, self.ppo)
                self.window.extend(finished)
                self.update_idx += 1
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
                    elapsed = self.elapsed0 + time.perf_counter() - t_start
                    if cfg.eval_every and self.update_idx % cfg.eval_every == 0:
                        row.update(self._validate_and_keep_best(elapsed))
                    if self.update_idx % cfg.log_every == 0 or "val_success" in row:
                        logs.scalars(row)
                    if cfg.checkpoint_every and self.update_idx % cfg.checkpoint_every == 0:
                        self.save("last.pt", elapsed)
                    if cfg.record_every and self.update_idx % cfg.record_every == 0:
                        self.record(logs)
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
            closers = [self.envs.close, self.d.close]
            closers += [bar.close] if bar is not None else []
            closers += [logs.close] if logs is not None else []
            closers += [self._eval_env.close] if self._eval_env is not None else []
            for close in closers:  # one failing close (e.g. a full disk) must not skip the rest
                try:
                    close()
                except Exception as err:
                    print(f"warning: {close.__qualname__} failed: {err}", file=sys.stderr)
        if self.is_main and status == 0:
            print(
                f"done: {self.step} steps, {self.episodes} episodes, "
                f"best val SR {self.best_val['success']:.3f} -> {out}",
                file=sys.stderr,
            )
        return status

    def _validate_and_keep_best(self, elapsed: float) -> dict[str, float]:
        s = self.validate()
        better = (s["success"], s["spl"]) > (self.best_val["success"], self.best_val["spl"])
        if better:
            self.best_val = {"success": float(s["success"]), "spl": float(s["spl"])}
            self.save("best.pt", elapsed)
        return {"val_success": s["success"], "val_spl": s["spl"], "val_dts": s["dts"]}


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point of ``python -m agents.crest.train`` / ``mjnav train``; returns the status."""
    args = build_parser(prog).parse_args(argv)
    try:
        cfg, doc = _resolve_config(args)
    except (ValueError, ckpt.CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.print_config:
        print(json.dumps(cfg.to_dict(), indent=2))
        return 0
    try:
        trainer = Trainer(cfg, Path(args.out), doc, quiet=args.quiet)
    except (ValueError, ckpt.CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return trainer.run()


def quick_demo(
    out_dir: str | os.PathLike[str],
    minutes: float = 10.0,
    *,
    variant: str = "crest",
    seed: int = 0,
    quiet: bool = False,
) -> Path:
    """Train the quick preset for ``minutes`` of wall time; returns the best (else last) checkpoint.

    Raises:
        RuntimeError: if training fails.
    """
    out = Path(out_dir)
    argv = [
        "--preset",
        "quick",
        "--variant",
        variant,
        "--out",
        str(out),
        "--seed",
        str(seed),
        "--time-limit-min",
        str(minutes),
        "--total-steps",
        "none",
    ]
    if quiet:
        argv.append("--quiet")
    code = main(argv)
    if code != 0:
        raise RuntimeError(f"training failed with exit status {code}")
    best = out / "best.pt"
    return best if best.exists() else out / "last.pt"


if __name__ == "__main__":
    sys.exit(main())
