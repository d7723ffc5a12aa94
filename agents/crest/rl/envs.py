"""The envs of a run: the factory of the training envs (``make_vec_env``: ``num_envs`` of them in
worker processes, ``agents.crest.rl.vector``) and the env for evaluation."""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym

from agents.crest.rl.presets import TrainConfig
from agents.crest.rl.vector import WorkerVecEnv

#: The observations every trained variant gets (SAVN ignores the detections).
OBSERVATIONS: tuple[str, ...] = ("rgb", "target", "detections")


@functools.lru_cache(maxsize=2)
def _process_detector(path: str, sha256: str | None) -> Any:
    """One learned detector per process, shared by its envs (hash-checked when given)."""
    from agents.crest.perception.wrapper import load_perception

    return load_perception(path, sha256)


@functools.lru_cache(maxsize=2)
def _process_cache(path: str, sha256: str | None, megabytes: int) -> Any:
    """One pose cache per process and detector, shared by its envs (their scenes differ)."""
    from agents.crest.perception.wrapper import PoseCache

    return PoseCache(megabytes * 2**20)


def shares_backbone_map(cfg: TrainConfig, detector: Any) -> bool:
    """Whether the env workers can hand the policy its global feature's CNN map.

    True when the policy's global-feature CNN is the detector's backbone, frozen (same file,
    ``light``, no pooling) and the detector runs at the render size: the detector's forward
    pass in the worker then computes the very map the policy would (``RGB_FEATURES``), and the
    trainer skips its own CNN pass on every collected frame. Training is otherwise unchanged.
    """
    from agents.crest.repo import repo_path

    m = cfg.model
    weights = m.get("backbone_weights")
    return (
        detector is not None
        and cfg.variant != "savn"  # its CNN is not a global-feature encoder
        and bool(m.get("freeze_backbone"))
        and m.get("backbone") == "light"
        and m.get("global_grid") is None
        and weights is not None
        and repo_path(weights).resolve() == repo_path(cfg.perception).resolve()
        and detector.config.image_size == cfg.render_size
        and cfg.policy_image_size == cfg.render_size
    )


def _make_env(
    scenes: Any,
    render_size: int,
    max_steps: int | None,
    cache: int,
    worker: bool = True,
    perception: str = "gt",
    index: int = 0,
    pin: int = 0,
    perception_sha256: str | None = None,
    perception_cache_mb: int = 0,
    perception_map: bool = False,
    procedural_episodes: int = 1,
    policy_size: int | None = None,
) -> gym.Env:
    """Env factory run inside each worker process (module level: picklable for ``spawn``).

    With a learned detector (``perception`` a path) the env renders no ground-truth labels and
    ``LearnedDetections`` fills ``detections`` and ``detection_features`` from its ``rgb``.
    With ``pin`` (the number of envs) env ``index`` trains on ``scenes[index::pin]`` only and
    keeps all of them compiled (``TrainConfig.pin_scenes``). ``perception_cache_mb`` > 0 shares
    a ``PoseCache`` of that many MB between the process's envs; ``perception_map`` adds the
    detector's backbone map (``shares_backbone_map``); ``policy_size`` resizes the ``rgb`` the
    policy gets once the detector has read the rendered frame (``TrainConfig.policy_size``).
    ``scenes`` may be a stream's name (``"procedural"``): the env then draws a new room every
    ``procedural_episodes`` episodes.
    """
    stream = isinstance(scenes, str)
    if pin and not stream and len(scenes) > pin:
        scenes = list(scenes)[index % pin :: pin]
        cache = len(scenes)
    # (A worker process ignores SIGINT: mjnav.vector's worker sets that up.)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from mjnav import ENV_ID  # registers the env

    learned = perception != "gt"
    env = gym.make(
        ENV_ID,
        scenes=scenes,
        observations=("rgb", "target") if learned else OBSERVATIONS,
        render_size=render_size,
        step_limit=max_steps,
        compute_optimal_length=False,  # training needs no SPL; saves a shortest path per reset
        distance_every_step=False,  # nor DTS: saves a ray cast and a geodesic per step
        scene_cache_size=cache,
        disable_env_checker=True,
        **({"procedural_episodes": procedural_episodes} if stream else {}),
    )
    if learned:
        from agents.crest.perception.wrapper import LearnedDetections

        if worker:  # a worker steps its envs in turn; the other cores are the other workers'
            import torch

            torch.set_num_threads(1)
        cache = (
            _process_cache(perception, perception_sha256, perception_cache_mb)
            if perception_cache_mb
            else None
        )
        detector = _process_detector(perception, perception_sha256)
        env = LearnedDetections(
            env, detector, cache, backbone_map=perception_map, policy_size=policy_size
        )
    return env


def make_vec_env(cfg: TrainConfig, scene_names: tuple[str, ...]) -> WorkerVecEnv:
    """``num_envs`` envs in ``ceil(num_envs / envs_per_worker)`` spawn processes (``async``), or
    all in this process (``sync``), resetting in the same step."""
    from agents.crest.perception.wrapper import load_perception, with_detector_space
    from agents.crest.repo import file_sha256, repo_path
    from mjnav import Action
    from mjnav.observations import observation_space

    # Every training scene stays compiled when there are few (the quick preset). With more, 4 per
    # env: a run has many envs, and the memory-sized default (per env) would multiply by them.
    cache = len(scene_names) if len(scene_names) <= 8 else 4
    detector = load_perception(cfg.perception)
    # Workers get the resolved path and its hash: the same file as the trainer's, or an error.
    path, sha = cfg.perception, None
    share = shares_backbone_map(cfg, detector)
    if detector is not None:
        path = str(repo_path(cfg.perception).resolve())
        sha = file_sha256(path)
    fn = functools.partial(
        _make_env,
        cfg.scenes if cfg.is_stream else list(scene_names),
        cfg.render_size,
        cfg.max_episode_steps,
        cache,
        perception=path,
        pin=cfg.num_envs if cfg.pin_scenes else 0,
        perception_sha256=sha,
        perception_cache_mb=cfg.perception_cache_mb,
        perception_map=share,
        procedural_episodes=cfg.procedural_episodes,
        policy_size=cfg.policy_size,
    )
    space = with_detector_space(
        observation_space(OBSERVATIONS, cfg.policy_image_size), detector, share
    )
    workers = 0 if cfg.vectorization == "sync" else -(-cfg.num_envs // cfg.envs_per_worker)
    return WorkerVecEnv(
        functools.partial(fn, worker=workers > 0),
        cfg.num_envs,
        space,
        gym.spaces.Discrete(len(Action)),
        workers,
        max_restarts=cfg.worker_restarts,
    )


def env_record(
    cfg: TrainConfig, perception: dict[str, Any], scene_names: Sequence[str]
) -> dict[str, Any]:
    """What a checkpoint records of its envs (``doc["env"]``): the rendered image size and the
    policy's (``policy_size``, only when it differs: ``policy_image_size`` reads it),
    observations, the learned detector (``perception_record``), the training scenes and the
    episode limit."""
    sizes: dict[str, Any] = {"render_size": cfg.render_size}
    if cfg.policy_image_size != cfg.render_size:
        sizes["policy_size"] = cfg.policy_image_size
    return {
        **sizes,
        "observations": list(OBSERVATIONS),
        **perception,
        "scenes": list(scene_names),
        "max_episode_steps": cfg.max_episode_steps,
    }


def policy_image_size(env: dict[str, Any]) -> int:
    """The side of the rgb a checkpoint's policy reads, from its ``doc["env"]``: its
    ``policy_size``, else its ``render_size`` (the env renders at ``render_size`` and the
    agent resizes the frame after its detector has read it)."""
    return int(env.get("policy_size", env["render_size"]))


def make_eval_env(
    observations: Sequence[str], render_size: int, max_steps: int | None, scenes: Any = "all"
) -> gym.Env:
    """A single env for replaying fixed episodes (``mjnav.episodes.scoring.make_scoring_env``)."""
    from mjnav.episodes.scoring import make_scoring_env

    return make_scoring_env(observations, render_size, max_steps, scenes)
