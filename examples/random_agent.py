"""An agent that uses nothing but the Gymnasium API: random actions, with DONE only when the
ground-truth detector sees the target large enough. Run: ``python examples/random_agent.py``."""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import mjnav  # noqa: F401  (registers mjnav/ObjectNav-v0)

DONE = 5


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--scenes", default="val")
    args = ap.parse_args()
    env = gym.make(
        "mjnav/ObjectNav-v0",
        scenes=args.scenes,
        observations=("target", "detections"),
        render_size=96,
    )
    rng = np.random.default_rng(0)
    for episode in range(args.episodes):
        obs, info = env.reset(seed=episode)
        done = False
        while not done:
            row = obs["detections"][obs["target"]]
            # Seen and big in the frame: probably close enough to call DONE.
            action = DONE if row[0] > 0 and row[5] > 0.02 else int(rng.integers(0, 5))
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        print(
            f"episode {episode}: {info['scene']:<15} target {info['target_name']:<13} "
            f"success={info['success']!s:<5} steps={info['episode_length']:3d} "
            f"optimal={info['optimal_length']:3d} dts={info['distance_to_success']:.2f} m"
        )
    env.close()


if __name__ == "__main__":
    main()
