"""Recording cost: file size per 100 steps and overhead per step, with and without JPEG.

Run ``python -m viz.bench [--size 224] [--steps 300]``. Both runs replay the same seeded random
actions, once on the bare env and once through ``RerunRecorder``; the overhead is the difference
in wall time per step (commit and file finalisation included).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from typing import Any

import gymnasium as gym

from mjnav import ENV_ID, OBSERVATION_KEYS
from mjnav.episodes import RandomAgent
from viz.wrapper import RerunRecorder


def _run(env: gym.Env, steps: int, seed: int) -> int:
    # No DONE: episodes run to the step limit, so per-step costs dominate per-episode ones.
    agent = RandomAgent(env.action_space.n - 1, seed=seed)
    obs, info = env.reset(seed=seed)
    done = 0
    while done < steps:
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        done += 1
        if terminated or truncated:
            obs, info = env.reset()
    return done


def measure(
    *,
    size: int = 224,
    steps: int = 300,
    jpeg_quality: int | None = 90,
    depth: bool = True,
    segmentation: bool = True,
    scene: str = "kitchen_01",
    seed: int = 0,
) -> dict[str, Any]:
    """Time `steps` random steps (100-step episodes) with and without recording.

    Returns:
        File size per 100 ticks (MB), the bare env's ms per step and the recording overhead.

    Raises:
        ValueError: for fewer than 100 steps (only whole episodes are recorded).
    """
    if steps < 100:
        raise ValueError(f"steps must be >= 100 (one whole 100-step episode), got {steps}")
    make = dict(
        scenes=scene, observations=OBSERVATION_KEYS, render_size=size, max_episode_steps=100
    )
    env = gym.make(ENV_ID, **make)
    _run(env, 20, seed)  # warm-up: compile the scene, create GL contexts
    t0 = time.perf_counter()
    _run(env, steps, seed)
    bare = (time.perf_counter() - t0) / steps
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench.rrd")
        rec = RerunRecorder(
            env, path, jpeg_quality=jpeg_quality, depth=depth, segmentation=segmentation
        )
        t0 = time.perf_counter()
        _run(rec, steps, seed)
        rec.logger.abort()  # time only whole episodes: drop the unfinished tail
        rec.writer.close()
        recorded = (time.perf_counter() - t0) / steps
        ticks = rec.steps_recorded
        nbytes = os.path.getsize(path)
    env.close()
    return {
        "size": size,
        "jpeg_quality": jpeg_quality,
        "ticks": ticks,
        "mb_per_100_steps": nbytes / 1e6 / ticks * 100,
        "env_ms_per_step": bare * 1e3,
        "recorded_ms_per_step": recorded * 1e3,
        "overhead_ms_per_step": (recorded - bare) * 1e3,
    }


def main(argv: list[str] | None = None) -> int:
    """Print one row per setting: JPEG 90 / 75 / raw RGB, with and without depth + segmentation."""
    p = argparse.ArgumentParser(prog="python -m viz.bench", description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=224)
    p.add_argument("--steps", type=int, default=300)
    args = p.parse_args(argv)
    print(f"{'setting':>22} {'MB/100 steps':>13} {'env ms/step':>12} {'overhead ms/step':>17}")
    for q, extra in ((90, True), (75, True), (None, True), (90, False), (None, False)):
        r = measure(
            size=args.size, steps=args.steps, jpeg_quality=q, depth=extra, segmentation=extra
        )
        name = (f"jpeg {q}" if q else "raw") + (" + depth + seg" if extra else " rgb only")
        print(
            f"{name:>22} {r['mb_per_100_steps']:>13.2f} {r['env_ms_per_step']:>12.2f} "
            f"{r['overhead_ms_per_step']:>17.2f}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
