"""An agent nobody here wrote: Stable-Baselines3's PPO, trained on mjnav through the Gymnasium API
alone, then scored and recorded by ``mjnav eval`` / ``mjnav record`` like any other agent.

    pip install '.[sb3]'                                   # stable-baselines3 (and torch)
    python examples/sb3_ppo.py --minutes 5                 # train; writes models/sb3/ppo_mjnav.zip
    mjnav eval --agent examples.sb3_ppo:load --split val --episodes 40    # --size 64: faster
    mjnav record --agent examples.sb3_ppo:load --size 64 --scenes val --episodes 2 --out sb3.rrd

``load(env, path=..., deterministic=True)`` is the entry point: it takes the env and returns an
object with ``act(obs, info)``, the interface ``mjnav.episodes.registry`` asks of every agent.
The policy reads ``rgb`` (64 px) and ``target``: SB3's ``MultiInputPolicy`` (NatureCNN on the
image, the target one-hot) with its default PPO hyper-parameters, 4 envs in mjnav's own vector
env (``mjnav.vector``: this process and one worker per further core, behind SB3's ``VecEnv``
API by ``MjnavVecEnv``), episodes of at most 50 steps in four small training rooms. A few
minutes of CPU teach it little beyond avoiding an early DONE; this file shows the integration,
not a strong agent (CResT is that).
"""

from __future__ import annotations

import argparse
import functools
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


def _monitored_env(index: int = 0, **kwargs: Any) -> gym.Env:
    """One training env wrapped in SB3's ``Monitor`` (episode returns for its logs); module
    level, so that mjnav's vector env can send it to a worker process."""
    from stable_baselines3.common.monitor import Monitor

    return Monitor(make_env(**kwargs))


def _wrapped(wrapper_class: type, envs: list[gym.Env]) -> list[bool]:
    """Whether each of a worker's envs is wrapped in ``wrapper_class`` (SB3's question)."""
    from stable_baselines3.common.env_util import is_wrapped

    return [is_wrapped(env, wrapper_class) for env in envs]


def _unbatch(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's batched infos (arrays with ``_key`` masks) as one dict per env."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith("_") or f"_{key}" not in infos:
            continue
        parts = _unbatch(value, n) if isinstance(value, dict) else None
        for i in np.flatnonzero(infos[f"_{key}"]):
            out[i][key] = parts[i] if parts is not None else value[i]
    return out


def make_sb3_vec_env(num_envs: int = 4, seed: int | None = None, **kwargs: Any) -> Any:
    """mjnav's vector env behind SB3's ``VecEnv`` API (``MjnavVecEnv``), ``make_env(**kwargs)``
    in each slot, seeded like SB3's ``make_vec_env`` (env ``i`` gets ``seed + i``)."""
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    from mjnav.observations import observation_space
    from mjnav.vector import ObjectNavVectorEnv

    class MjnavVecEnv(VecEnv):
        """SB3's ``VecEnv`` over ``ObjectNavVectorEnv`` in same-step autoreset: an ended
        episode's last observation is ``info["terminal_observation"]``, as in SB3's own."""

        def __init__(self) -> None:
            size = kwargs.get("size", SIZE)
            self.venv = ObjectNavVectorEnv(
                num_envs,
                autoreset_mode="SameStep",
                env_fn=functools.partial(_monitored_env, **kwargs),
                observation_space=observation_space(("rgb", "target"), size),
                action_space=gym.spaces.Discrete(len(mjnav.Action)),
            )
            super().__init__(
                num_envs, self.venv.single_observation_space, self.venv.single_action_space
            )
            if seed is not None:
                self.seed(seed)

        def reset(self) -> Any:
            seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
            obs, infos = self.venv.reset(seed=seeds)
            self.reset_infos = _unbatch(infos, self.num_envs)
            self._reset_seeds()
            self._reset_options()
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions).reshape(self.num_envs)

        def step_wait(self) -> Any:
            obs, rewards, term, trunc, infos = self.venv.step(self._actions)
            dones = term | trunc
            step_infos = _unbatch(infos, self.num_envs)
            final_infos = _unbatch(infos.get("final_info", {}), self.num_envs)
            out = []
            for i in range(self.num_envs):
                if dones[i]:  # the step's own info; the reset's goes to reset_infos
                    self.reset_infos[i] = step_infos[i]
                    info = dict(final_infos[i])
                    info["terminal_observation"] = infos["final_obs"][i]
                else:
                    info = step_infos[i]
                info["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                out.append(info)
            return obs, rewards.astype(np.float32), dones, out

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            values = self.venv.get_attr(attr_name)
            return [values[i] for i in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            if indices is not None:
                raise NotImplementedError("set_attr on some envs only: use all of them")
            self.venv.set_attr(attr_name, value)

        def env_method(
            self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
        ) -> list[Any]:
            values = self.venv.call(method_name, *method_args, **method_kwargs)
            return [values[i] for i in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            groups = self.venv.run_in_workers(functools.partial(_wrapped, wrapper_class))
            flags = [flag for group in groups for flag in group]
            return [flags[i] for i in self._get_indices(indices)]

    return MjnavVecEnv()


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

    from mjnav.fileio import atomic_write

    torch.set_num_threads(1)

    class _Deadline(BaseCallback):
        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.end = time.monotonic() + seconds

        def _on_step(self) -> bool:
            return time.monotonic() < self.end

    vec = make_sb3_vec_env(4, seed=seed)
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
