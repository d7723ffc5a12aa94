"""An agent nobody here wrote: Stable-Baselines3's PPO, trained on mjnav through the Gymnasium API
alone, then scored and recorded by ``mjnav eval`` / ``mjnav record`` like any other agent.

    pip install '.[sb3]'                                   # stable-baselines3 (and torch)
    python examples/sb3_ppo.py --minutes 5                 # train; writes models/sb3/ppo_mjnav.zip
    mjnav eval --agent examples.sb3_ppo:load --split val --episodes 40    # --size 64: faster
    mjnav record --agent examples.sb3_ppo:load --size 64 --scenes val --episodes 2 --out sb3.rrd

``load(env, path=..., deterministic=True)`` is the entry point: it takes the env and returns an
object with ``act(obs, info)``, the interface ``mjnav.episodes.registry`` asks of every agent.
The policy reads ``rgb`` (64 px) and ``target``: SB3's ``MultiInputPolicy`` (NatureCNN on the
image, the target one-hot) with its default PPO hyper-parameters, 4 envs in-process, episodes of
at most 50 steps in four small training rooms. A few minutes of CPU teach it little beyond
avoiding an early DONE; this file shows the integration, not a strong agent (CResT is that).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import mjnav

#: Where ``main`` writes the model and ``load`` reads it by default.
DEFAULT_PATH = Path(__file__).resolve().parents[1] / "models" / "sb3" / "ppo_mjnav.zip"
#: The rooms it trains in (the smallest training room of each kind but the living rooms).
SCENES = ("bathroom_07", "bathroom_13", "bedroom_20", "kitchen_01")
#: Image side it trains and acts at.
SIZE = 64


def make_env(scenes: tuple[str, ...] = SCENES, size: int = SIZE, max_steps: int = 50) -> gym.Env:
    """The training env: ``rgb`` and ``target`` only (what a camera and an instruction give)."""
    return gym.make(
        mjnav.ENV_ID,
        scenes=list(scenes),
        observations=("rgb", "target"),
        render_size=size,
        max_episode_steps=max_steps,
        compute_optimal_length=False,
    )


class SB3Agent:
    """A trained SB3 model behind mjnav's agent interface (``act(obs, info)``)."""

    def __init__(self, model: Any, deterministic: bool = True) -> None:
        self.model, self.deterministic = model, deterministic
        self.keys = tuple(model.observation_space.spaces)
        shape = model.observation_space["rgb"].shape  # SB3 keeps images channel-first
        self.side = shape[1] if shape[0] == 3 else shape[0]

    def reset(self) -> None:
        """PPO's MLP/CNN policy is stateless: nothing to forget between episodes."""

    def act(self, obs: dict[str, Any], info: dict[str, Any] | None = None) -> int:
        """The model's action for one observation."""
        # Only the keys it was trained on: a recording env also renders depth, segmentation...
        mine = {k: obs[k] for k in self.keys}
        rgb = np.asarray(mine["rgb"])
        if rgb.shape[:2] != (self.side, self.side):  # another render size: area-resize to its own
            from PIL import Image

            small = Image.fromarray(rgb).resize((self.side, self.side), Image.Resampling.BOX)
            mine["rgb"] = np.asarray(small)
        action, _ = self.model.predict(mine, deterministic=self.deterministic)
        return int(np.asarray(action).reshape(-1)[0])


def load(env: gym.Env, path: str | Path = DEFAULT_PATH, deterministic: bool = True) -> SB3Agent:
    """Entry point for ``--agent examples.sb3_ppo:load``: the saved model as an agent.

    Images of another size than the model's (64 px) are area-resized to it, so the agent runs
    at any ``--size`` (rendering at 64 is the fastest).

    Raises:
        ValueError: no model at ``path``, or an env whose observations do not fit it.
    """
    from stable_baselines3 import PPO

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no SB3 model at {path}: train one with python examples/sb3_ppo.py")
    model = PPO.load(path, device="cpu")
    want = model.observation_space
    got = env.observation_space
    if not isinstance(got, gym.spaces.Dict) or not set(want.spaces) <= set(got.spaces):
        raise ValueError(
            f"{path.name} reads observations {sorted(want.spaces)}; the env gives "
            f"{sorted(getattr(got, 'spaces', {}))} (use --observations rgb,target)"
        )
    if len(got["rgb"].shape) != 3 or got["rgb"].shape[2] != 3:
        raise ValueError(f"{path.name} reads (H, W, 3) rgb images; the env gives {got['rgb']}")
    return SB3Agent(model, deterministic)


def train(out: str | Path = DEFAULT_PATH, minutes: float = 5.0, seed: int = 0) -> Path:
    """Train PPO for ``minutes`` of wall time and save it (SB3's zip, written atomically)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    from mjnav.fileio import atomic_write

    torch.set_num_threads(1)

    class _Deadline(BaseCallback):
        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.end = time.monotonic() + seconds

        def _on_step(self) -> bool:
            return time.monotonic() < self.end

    vec = make_vec_env(make_env, n_envs=4, seed=seed)
    model = PPO("MultiInputPolicy", vec, n_steps=128, batch_size=128, seed=seed, verbose=0)
    t0 = time.monotonic()
    model.learn(total_timesteps=10**9, callback=_Deadline(minutes * 60))
    vec.close()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(out, "wb") as f:
        model.save(f)
    print(f"trained {model.num_timesteps} steps in {time.monotonic() - t0:.0f} s -> {out}")
    return out


def main() -> None:
    """CLI: train and save (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=5.0, help="wall-clock training time")
    ap.add_argument("--out", default=str(DEFAULT_PATH), help="the model zip to write")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.minutes <= 0:
        ap.error("--minutes must be > 0")
    train(args.out, args.minutes, args.seed)


if __name__ == "__main__":
    main()
