"""``python -m agents.crest.tools.probe_done``: can a network tell where DONE would succeed?

A supervised probe of the success detector that RL has to learn first. It walks randomly (no
DONE) through the ``quick`` preset's scenes, labels every state with ``navmesh.visible`` (would
DONE succeed here?), then trains a fresh policy's DONE logit with class-weighted binary cross
entropy and prints the held-out ROC AUC, next to the AUC of the target's detection area alone.

A network that cannot reach a high AUC here with labels cannot be expected to find the success
states by RL within the CPU budget either (``docs/results.md``).

With ``--checkpoint`` it profiles a trained policy instead: it replays fixed training-scene
episodes greedily and prints the mean action probabilities in the states where DONE would
succeed and elsewhere, which shows why a greedy policy fails where a sampled one succeeds
(e.g. MOVE_AHEAD 0.79 against DONE 0.08 in success states).

    python -m agents.crest.tools.probe_done --states 3000 --model target_shortcut=0
    python -m agents.crest.tools.probe_done --states 3000 --model target_shortcut=64
    python -m agents.crest.tools.probe_done --checkpoint runs/quick-crest/last.pt --episodes 30
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from agents.crest.agent import CrestAgent, load_agent
from agents.crest.model.factory import make_policy
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl.envs import OBSERVATIONS, make_eval_env
from agents.crest.rl.presets import QUICK, parse_model_overrides
from mjnav import Action
from mjnav.episodes import run_episode
from mjnav.episodes.scoring import episode_list
from mjnav.observations import observation_space


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (Mann-Whitney U with tied ranks averaged)."""
    labels = labels.astype(bool)
    pos, neg = int(labels.sum()), int((~labels).sum())
    if not pos or not neg:
        raise ValueError("AUC needs both positive and negative labels")
    _, group, counts = np.unique(scores, return_inverse=True, return_counts=True)
    ranks = (np.cumsum(counts) - (counts - 1) / 2)[group]  # 1-based, ties get their mean rank
    return float((ranks[labels].sum() - pos * (pos + 1) / 2) / (pos * neg))


def collect(n: int, *, seed: int, render_size: int, scenes: Any) -> dict[str, np.ndarray]:
    """``n`` random-walk states (rgb, target, detections) and their DONE-success labels."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = make_eval_env(OBSERVATIONS, render_size, None, scenes)
    rng = np.random.default_rng(seed)
    rgb, target, det, label = [], [], [], []
    obs, _ = env.reset(seed=seed)
    steps = 0
    while len(label) < n:
        inner = env.unwrapped
        rgb.append(obs["rgb"])
        target.append(obs["target"])
        det.append(obs["detections"])
        label.append(inner.navmesh.visible(inner.lattice_pose, inner.target_index))
        steps += 1
        if steps >= 40:
            obs, _ = env.reset()
            steps = 0
            continue
        obs, _, term, trunc, _ = env.step(int(rng.integers(0, int(Action.DONE))))
        if term or trunc:
            obs, _ = env.reset()
            steps = 0
    env.close()
    return {
        "rgb": np.stack(rgb),
        "target": np.asarray(target, dtype=np.int64),
        "detections": np.stack(det),
        "label": np.asarray(label, dtype=bool),
    }


def probe(
    data: dict[str, np.ndarray],
    *,
    variant: str,
    model: dict[str, Any],
    epochs: int,
    lr: float,
    seed: int,
) -> float:
    """Train a fresh policy's DONE logit on 80 % of ``data``; the AUC on the other 20 %."""
    torch.manual_seed(seed)
    n = len(data["label"])
    space = observation_space(OBSERVATIONS, data["rgb"].shape[1])
    policy = make_policy(variant, space, spaces.Discrete(len(Action)), **model)
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n)
    train_idx, test_idx = perm[: int(0.8 * n)], perm[int(0.8 * n) :]
    labels = torch.as_tensor(data["label"], dtype=torch.float32)
    pos = float(labels[train_idx].mean())
    pos_weight = torch.tensor((1 - pos) / max(pos, 1e-6))
    opt = torch.optim.Adam(policy.parameters(), lr=lr)

    def done_logit(idx: np.ndarray) -> torch.Tensor:
        obs = {k: data[k][idx] for k in OBSERVATIONS}
        state, none = policy.initial_state(len(idx)), np.zeros(len(idx), dtype=np.int64)
        logits, _, _ = policy(obs, state, np.ones(len(idx), dtype=bool), prev_action=none)
        return logits[:, int(Action.DONE)]

    policy.train()
    for _ in range(epochs):
        for batch in np.array_split(rng.permutation(train_idx), max(1, len(train_idx) // 64)):
            loss = F.binary_cross_entropy_with_logits(
                done_logit(batch), labels[batch], pos_weight=pos_weight
            )
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.eval()
    with torch.no_grad():
        scores = torch.cat([done_logit(b) for b in np.array_split(test_idx, 8)]).numpy()
    return roc_auc(scores, data["label"][test_idx])


class _Profiler:
    """Wraps an agent: before each action, notes whether DONE would succeed and what it chose."""

    def __init__(self, agent: CrestAgent, env: gym.Env) -> None:
        self.agent, self.env = agent, env
        self.success: list[np.ndarray] = []
        self.other: list[np.ndarray] = []
        self.actions: list[int] = []

    def reset(self) -> None:
        self.agent.reset()

    def act(self, obs: dict[str, Any], info: dict[str, Any] | None = None) -> int:
        inner = self.env.unwrapped
        in_success = inner.navmesh.visible(inner.lattice_pose, inner.target_index)
        a = self.agent.act(obs, info)
        probs = self.agent.state.prev_action_probs[0].numpy()
        (self.success if in_success else self.other).append(probs)
        self.actions.append(a)
        return a


def greedy_profile(
    checkpoint: str, *, episodes: int, max_steps: int = 50
) -> dict[str, np.ndarray | int]:
    """Mean greedy action probabilities in success and other states of a checkpoint's episodes.

    Returns:
        ``success_probs`` and ``other_probs`` (mean over states, one per action),
        ``success_states``, ``other_states`` and ``action_counts``.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    agent = load_agent(checkpoint, deterministic=True)
    scenes = ckpt.load(checkpoint)["env"]["scenes"]
    size = (agent.image_size or (64, 64))[0]
    env = make_eval_env(agent.policy.obs_keys, size, None)
    prof = _Profiler(agent, env)
    try:
        for ep in episode_list("train", episodes, train_scenes=scenes):
            run_episode(env, prof, options=ep.reset_options(), max_steps=max_steps)
    finally:
        env.close()
    n = len(Action)

    def mean(rows: list[np.ndarray]) -> np.ndarray:
        return np.mean(rows, axis=0) if rows else np.full(n, np.nan)

    return {
        "success_probs": mean(prof.success),
        "other_probs": mean(prof.other),
        "success_states": len(prof.success),
        "other_states": len(prof.other),
        "action_counts": np.bincount(prof.actions, minlength=n),
    }


def main(argv: list[str] | None = None) -> int:
    """CLI entry point."""
    p = argparse.ArgumentParser(prog="python -m agents.crest.tools.probe_done", description=__doc__)
    p.add_argument("--states", type=int, default=3000, help="random-walk states to collect")
    p.add_argument("--variant", default="crest", help="policy variant (default crest)")
    p.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="CrestConfig overrides on top of the quick preset's model (repeatable)",
    )
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint", help="profile this checkpoint's greedy policy instead")
    p.add_argument("--episodes", type=int, default=30, help="episodes of --checkpoint's profile")
    args = p.parse_args(argv)
    if args.checkpoint:
        prof = greedy_profile(args.checkpoint, episodes=args.episodes)
        names = " ".join(f"{a.name:>11}" for a in Action)
        print(f"{'':24}{names}")
        for key, label in (("success", "success states"), ("other", "other states")):
            probs = " ".join(f"{v:11.3f}" for v in prof[f"{key}_probs"])
            head = f"{label} ({prof[f'{key}_states']})"
            print(f"{head:24}{probs}")
        counts = " ".join(f"{v:11d}" for v in prof["action_counts"])
        print(f"{'greedy actions taken':24}{counts}")
        return 0
    try:
        model = {**QUICK.model, **parse_model_overrides(args.model)}
    except ValueError as err:
        p.error(str(err))
    t0 = time.perf_counter()
    data = collect(
        args.states, seed=args.seed, render_size=QUICK.render_size, scenes=list(QUICK.scenes)
    )
    rows = np.arange(len(data["label"]))
    area = data["detections"][rows, data["target"], 5]
    print(
        f"{len(rows)} states in {time.perf_counter() - t0:.0f} s, "
        f"{data['label'].mean():.3f} of them success states; "
        f"AUC of the target's detection area alone: {roc_auc(area, data['label']):.3f}"
    )
    t0 = time.perf_counter()
    auc = probe(
        data, variant=args.variant, model=model, epochs=args.epochs, lr=args.lr, seed=args.seed
    )
    print(
        f"{args.variant} {args.model or '(quick model)'}: held-out AUC of the DONE logit "
        f"{auc:.3f} ({time.perf_counter() - t0:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
