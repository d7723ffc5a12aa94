"""The envs of a run: ``num_envs`` training envs in worker processes, one env for evaluation."""

from __future__ import annotations

import functools
import os
import signal
from collections.abc import Sequence
from typing import Any

import gymnasium as gym

from agents.crest.rl.presets import TrainConfig

#: The observations every trained variant gets (SAVN ignores the detections).
OBSERVATIONS: tuple[str, ...] = ("rgb", "target", "detections")


def _make_env(
    scenes: Any, render_size: int, max_steps: int | None, cache: int, worker: bool = True
) -> gym.Env:
    """Env factory run inside each worker process (module level: picklable for ``spawn``)."""
    if worker:
        # The parent handles Ctrl-C (saves a checkpoint, then closes the workers); a worker
        # that died on the same SIGINT first would make that shutdown fail.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from mjnav import ENV_ID  # registers the env

    return gym.make(
        ENV_ID,
        scenes=scenes,
        observations=OBSERVATIONS,
        render_size=render_size,
        max_episode_steps=max_steps,
        compute_optimal_length=False,  # training needs no SPL; saves a shortest path per reset
        scene_cache_size=cache,
        disable_env_checker=True,
    )


def make_vec_env(cfg: TrainConfig, scene_names: tuple[str, ...]) -> gym.vector.VectorEnv:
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


def make_eval_env(
    observations: Sequence[str], render_size: int, max_steps: int | None, scenes: Any = "all"
) -> gym.Env:
    """A single env for replaying fixed episodes (optimal lengths come from the list)."""
    from mjnav import ENV_ID  # registers the env

    return gym.make(
        ENV_ID,
        scenes=scenes,
        observations=tuple(observations),
        render_size=render_size,
        max_episode_steps=max_steps,
        compute_optimal_length=False,
        disable_env_checker=True,
    )
