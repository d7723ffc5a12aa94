"""``--profile``: where a training run's time goes, against the vector env alone.

The trainer adds the seconds of each part of its loop to ``Profiler.seconds`` (``PROFILE_PARTS``);
at the end ``write`` puts ``profile.json`` in the run folder and a table on stderr.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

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


def env_alone_rate(envs: Any, num_envs: int, steps: int) -> float:
    """Env steps/s of a vector env alone, random non-DONE actions (the profile's reference:
    what the trainer would reach if the agent cost nothing)."""
    rng = np.random.default_rng(12345)
    envs.reset(seed=[10_000_019 + i for i in range(num_envs)])
    for _ in range(2):  # warm-up
        envs.step(rng.integers(0, 5, num_envs))
    t0 = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.integers(0, 5, num_envs))  # 5 = DONE excluded
    return steps * num_envs / (time.perf_counter() - t0)


class Profiler:
    """The seconds of each part of the loop (always summed: the trainer's timers cost nothing
    to speak of), written out only for ``--profile`` runs."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(PROFILE_PARTS, 0.0)

    def write(
        self,
        out: Path,
        steps: int,
        world: int,
        wall: float,
        env_sps: float | None,
        extra: dict[str, Any],
    ) -> dict[str, Any]:
        """``out/profile.json`` and a table on stderr, per sample of this rank's ``steps``."""
        tm = self.seconds
        local = steps // world
        update_s = tm["update_forward"] + tm["update_backward"] + tm["update_optimizer"]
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
            "seconds": {**tm, "other": max(0.0, wall - sum(tm.values()))},
            "torch_threads": torch.get_num_threads(),
            **extra,
        }
        (out / "profile.json").write_text(json.dumps(prof, indent=2) + "\n")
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
