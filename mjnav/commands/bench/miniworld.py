"""Miniworld's OneRoom and Maze, measured as ``mjnav bench`` measures mjnav (the comparison
rows; ``make bench`` installs miniworld)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from mjnav.commands.bench.spec import (
    MINIWORLD_ENVS,
    WARMUP_SEED_OFFSET,
    WARMUP_STEPS,
    BenchSpec,
    action_sequence,
    max_rss_mb,
    median,
)


def worker_miniworld(spec: BenchSpec) -> dict[str, Any]:
    """Miniworld's OneRoom and Maze at the same resolution, headless through pyglet's EGL."""
    import pyglet

    # Headless EGL (pyglet >= 1.4); must be set before miniworld imports pyglet.gl.
    pyglet.options["headless"] = True
    import gymnasium as gym
    import miniworld

    out: dict[str, Any] = {
        "miniworld_version": getattr(miniworld, "__version__", None),
        "pyglet_version": pyglet.version,
        "miniworld_headless": 'pyglet.options["headless"] = True',
        "samples": {},
    }
    for key, env_id in MINIWORLD_ENVS.items():
        env = gym.make(env_id, obs_width=spec.size, obs_height=spec.size)
        actions = action_sequence(spec.steps, spec.seed, int(env.action_space.n))
        run_miniworld(env, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
        rates = []
        for r in range(spec.repeats):
            rates.append(len(actions) / run_miniworld(env, actions, spec.seed + r))
        if key == "miniworld_oneroom_sps":
            out["miniworld_oneroom_rss_mb"] = max_rss_mb()
        env.close()
        out[key] = median(rates)
        out["samples"][key] = rates
    return out


def run_miniworld(env: Any, actions: Sequence[int], seed: int) -> float:
    env.reset(seed=seed)
    seconds = 0.0
    for a in actions:
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(a)
        seconds += time.perf_counter() - t0
        if terminated or truncated:
            env.reset()
    return seconds
