"""The trainer's vector env: mjnav's own (``mjnav.vector.ObjectNavVectorEnv``: worker processes
of several envs, shared-memory observations) in same-step autoreset, reading only ``success``
of the infos, with the trainer's env factory (``make_vec_env`` builds it for a run)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from mjnav.vector import ObjectNavVectorEnv, WorkerDiedError

__all__ = ["WorkerDiedError", "WorkerVecEnv"]


def _cache_stats(envs: list[gym.Env]) -> dict[str, float]:
    """Hits, misses and MB of the pose caches of a worker's detectors (each counted once)."""
    caches = {id(c): c for e in envs if (c := getattr(e, "cache", None)) is not None}
    return {
        "hits": float(sum(c.hits for c in caches.values())),
        "misses": float(sum(c.misses for c in caches.values())),
        "mb": sum(c.nbytes for c in caches.values()) / 2**20,
    }


class WorkerVecEnv(ObjectNavVectorEnv):
    """``num_envs`` envs from ``env_fn(index=i)`` in ``num_workers`` processes (0: in-process).

    ``step`` returns views of the shared observations (copy what you keep beyond the next
    ``step``) and ``infos`` with ``success`` (of the episode that ended, where it ended) and
    ``restarted`` (the env's worker was replaced: the episode was cut, not ended). A worker that
    dies is replaced up to ``max_restarts`` times in all, then ``step`` raises
    ``WorkerDiedError``.
    """

    def __init__(
        self,
        env_fn: Any,
        num_envs: int,
        observation_space: gym.spaces.Dict,
        action_space: gym.spaces.Space,
        num_workers: int,
        *,
        max_restarts: int = 0,
        timeout_s: float = 600.0,
        context: str = "spawn",
    ) -> None:
        super().__init__(
            num_envs,
            num_workers=max(0, num_workers),
            share_main=False,  # this process runs the policy meanwhile (the rollout's batch)
            autoreset_mode=AutoresetMode.SAME_STEP,
            info_keys=("success",),
            copy=False,
            max_restarts=max_restarts,
            timeout_s=timeout_s,
            context=context,
            env_fn=env_fn,
            observation_space=observation_space,
            action_space=action_space,
        )

    def step(self, actions: Any) -> tuple[Any, ...]:
        obs, reward, term, trunc, infos = super().step(actions)
        success = np.zeros(self.num_envs, bool)
        final = infos.get("final_info")
        if final is not None and "success" in final:
            success = final["success"] & final["_success"]
        restarted = infos.get("restarted", np.zeros(self.num_envs, bool))
        return obs, reward, term, trunc, {"success": success, "restarted": restarted}

    def perception_cache_stats(self) -> dict[str, float]:
        """The workers' pose caches summed: ``hits``, ``misses``, ``hit_rate`` and ``mb``."""
        parts = self.run_in_workers(_cache_stats)
        total = {k: sum(p[k] for p in parts) for k in ("hits", "misses", "mb")}
        looks = total["hits"] + total["misses"]
        total["hit_rate"] = total["hits"] / looks if looks else 0.0
        return total
