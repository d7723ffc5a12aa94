"""Test helpers of the CResT tests: mjnav's spaces without an env, random observation batches, and
the arguments (and a built trainer) of a tiny training run (``from crest_helpers import ...``:
pytest puts tests/helpers on sys.path)."""

from __future__ import annotations

import errno
from typing import Any

import numpy as np
from gymnasium import spaces

from mjnav import Action
from mjnav.observations import observation_space as mjnav_space

#: ``agents.crest.train`` arguments of a tiny run for tests: the quick preset at 32 px, 2 envs
#: in-process, 8-step rollouts, one scene, a small network, no eval or recording. Append
#: ``--out``, ``--variant``, ``--total-steps`` and any other override (later flags win).
TINY_TRAIN_ARGV: tuple[str, ...] = (
    "--preset",
    "quick",
    "--render-size",
    "32",
    "--num-envs",
    "2",
    "--minibatches",
    "1",
    "--rollout-steps",
    "8",
    "--epochs",
    "1",
    "--max-episode-steps",
    "12",
    "--scenes",
    "bathroom_07",
    "--eval-every",
    "0",
    "--record-every",
    "0",
    "--checkpoint-every",
    "1",
    "--vectorization",
    "sync",
    "--quiet",
    "--torch-threads",
    "1",
    "--model",
    "d_model=32",
    "--model",
    "nhead=2",
    "--model",
    "dim_feedforward=32",
    "--model",
    "lstm_hidden=32",
)


def observation_space(
    image_size: int = 64, *, detections: bool = True, appearance_dim: int = 0
) -> spaces.Dict:
    """mjnav's observation space with ``rgb``, ``target`` and (optionally) ``detections``.

    Args:
        image_size: H = W of ``rgb``.
        detections: Include the ground-truth ``detections`` (22, 6).
        appearance_dim: If > 0, add ``detection_features`` (22, appearance_dim), a learned
            detector's appearance features (not an mjnav observation).
    """
    keys = ("rgb", "target", "detections") if detections else ("rgb", "target")
    space = mjnav_space(keys, image_size)
    if appearance_dim:
        n = space["target"].n
        space["detection_features"] = spaces.Box(-np.inf, np.inf, (n, appearance_dim), np.float32)
    return space


def action_space() -> spaces.Discrete:
    """mjnav's action space."""
    return spaces.Discrete(len(Action))


def random_obs(space: spaces.Dict, batch: tuple[int, ...], seed: int = 0) -> dict[str, np.ndarray]:
    """A batch of plausible observations with leading dims ``batch`` (e.g. ``(B,)``, ``(T, B)``).

    Detections get random boxes with score 1 for about a third of the categories (and zero
    rows elsewhere), as the ground-truth detector gives.
    """
    rng = np.random.default_rng(seed)
    out: dict[str, np.ndarray] = {}
    for key, sub in space.spaces.items():
        if key == "rgb":
            out[key] = rng.integers(0, 256, (*batch, *sub.shape), dtype=np.uint8)
        elif key == "target":
            out[key] = rng.integers(0, sub.n, batch, dtype=np.int64)
        elif key == "detections":
            n, k = sub.shape
            seen = rng.random((*batch, n)) < 0.33
            xy = np.sort(rng.random((*batch, n, 2, 2)), axis=-2)  # (x1 < x2), (y1 < y2)
            rows = np.zeros((*batch, n, k), np.float32)
            rows[..., 0] = 1.0
            rows[..., 1], rows[..., 3] = xy[..., 0, 0], xy[..., 1, 0]
            rows[..., 2], rows[..., 4] = xy[..., 0, 1], xy[..., 1, 1]
            rows[..., 5] = (rows[..., 3] - rows[..., 1]) * (rows[..., 4] - rows[..., 2])
            out[key] = rows * seen[..., None]
        else:
            out[key] = rng.standard_normal((*batch, *sub.shape)).astype(np.float32)
    return out


def cut_state_embedding(policy: Any) -> bool:
    """Blind ``policy`` in place as ``diagnose_policy --write-blind`` does: the state
    embedding's last Linear gets weight 0 and bias -1, so its ReLU is 0 on every input.
    Returns False (and changes nothing) where there is no state MLP (savn)."""
    import torch

    linears = [m for m in policy.head.state_embedding if isinstance(m, torch.nn.Linear)]
    if not linears:
        return False
    with torch.no_grad():
        linears[-1].weight.zero_()
        linears[-1].bias.fill_(-1.0)
    return True


def trainer_from(argv: list[str]) -> Any:
    """The ``Trainer`` that ``agents.crest.train.main(argv)`` would run, built but not run (close
    it with ``close_trainer``)."""
    from pathlib import Path

    from agents.crest import train
    from agents.crest.rl.trainer import Trainer

    args = train.build_parser().parse_args(argv)
    cfg, doc = train._resolve_config(args)
    return Trainer(cfg, Path(args.out), doc, quiet=True)


def close_trainer(t: Any) -> None:
    """Close what ``trainer_from`` opened: its envs and its process group."""
    t.envs.close()
    t.dist.close()


def random_detector(size: int = 32, seed: int = 0) -> Any:
    """An untrained ``Detector`` at ``size`` px, its weights drawn from ``seed`` (torch needed)."""
    import torch

    from agents.crest.perception import Detector, DetectorConfig, DetectorNet

    torch.manual_seed(seed)
    return Detector(DetectorNet(DetectorConfig(image_size=size)))


class FullDisk:
    """A file whose ``n``-th write raises ENOSPC (``n`` None: counts the writes)."""

    def __init__(self, f, n: int | None, counter: list[int]) -> None:
        self._f, self._n, self._counter = f, n, counter

    def write(self, data):
        self._counter[0] += 1
        if self._n is not None and self._counter[0] >= self._n:
            raise OSError(errno.ENOSPC, "No space left on device")
        return self._f.write(data)

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._f.__exit__(*exc)
