"""Recurrent PPO with GAE (DD-PPO's recipe): rollout storage, advantages and the clipped update.

Minibatches are whole env sequences [T, B_mb] (the LSTM is re-run from the state stored at the
start of the rollout), as in habitat-lab's DD-PPO and SB3's RecurrentPPO. Under
``torch.distributed`` every rank updates on its own rollout and the gradients are averaged with
one all-reduce per minibatch before the optimiser step (synchronous data parallelism).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch import Tensor

from agents.crest.model.recurrent import RecurrentPolicy, RecurrentState


class RolloutStorage:
    """T steps of B envs: observations, actions, log-probs, values, rewards, episode starts.

    ``prev_actions[t]`` is the action each env took just before ``obs[t]`` (what a policy with
    ``prev_action_input="onehot"`` reads; ignored where ``starts[t]`` is set).

    Args:
        space_shapes: Observation key -> (shape, dtype) of one env's entry.
        T: Rollout length.
        B: Number of envs.
        device: Where the tensors live.
    """

    @classmethod
    def for_policy(
        cls, policy: RecurrentPolicy, space: Any, T: int, B: int, device: torch.device | str
    ) -> RolloutStorage:
        """Storage for ``policy``'s inputs from an observation ``space`` (a ``spaces.Dict``):
        a frozen CNN's map is stored instead of rgb (``precomputed_shapes``), and the PPO epochs
        then skip the CNN."""
        shapes = {
            k: (
                tuple(s.shape),
                torch.uint8 if k == "rgb" else torch.int64 if k == "target" else torch.float32,
            )
            for k, s in space.spaces.items()
        }
        return cls(policy.precomputed_shapes(shapes), T, B, device)

    def __init__(
        self,
        space_shapes: Mapping[str, tuple[tuple[int, ...], torch.dtype]],
        T: int,
        B: int,
        device: torch.device | str = "cpu",
    ) -> None:
        self.T, self.B = T, B
        self.obs = {
            k: torch.zeros((T, B, *shape), dtype=dt, device=device)
            for k, (shape, dt) in space_shapes.items()
        }
        self.actions = torch.zeros(T, B, dtype=torch.long, device=device)
        self.prev_actions = torch.zeros(T, B, dtype=torch.long, device=device)
        self.log_probs = torch.zeros(T, B, device=device)
        self.values = torch.zeros(T, B, device=device)
        self.rewards = torch.zeros(T, B, device=device)
        self.dones = torch.zeros(T, B, dtype=torch.bool, device=device)
        self.starts = torch.zeros(T, B, dtype=torch.bool, device=device)
        self.advantages = torch.zeros(T, B, device=device)
        self.returns = torch.zeros(T, B, device=device)
        self.state0: RecurrentState | None = None

    def put_obs(self, t: int, obs: Mapping[str, Any]) -> dict[str, Tensor]:
        """Copy the observations of step ``t`` in; returns the stored views (act on them: one
        copy per step, no per-step tensors)."""
        out = {}
        for k, buf in self.obs.items():
            src = obs[k]
            buf[t].copy_(torch.from_numpy(src) if isinstance(src, np.ndarray) else src)
            out[k] = buf[t]
        return out

    def insert(
        self,
        t: int,
        start: Tensor,
        action: Tensor,
        log_prob: Tensor,
        value: Tensor,
        reward: np.ndarray,
        done: np.ndarray,
        prev_action: Tensor,
    ) -> None:
        """Store step ``t`` but its observations (``put_obs``): ``start``: obs is an episode's
        first; ``done``: the step ended it; ``prev_action``: the action taken before obs."""
        self.starts[t] = start
        self.actions[t] = action
        self.log_probs[t] = log_prob
        self.values[t] = value
        self.rewards[t] = torch.from_numpy(np.asarray(reward, dtype=np.float32))
        self.dones[t] = torch.from_numpy(np.asarray(done, dtype=bool))
        self.prev_actions[t] = prev_action

    def compute_gae(self, last_value: Tensor, gamma: float, lam: float) -> None:
        """Generalised advantage estimation (Schulman et al. 2016); episode ends cut the trace.

        Truncation at the step limit is treated as termination (CleanRL, habitat-lab): with a
        sparse success reward the bootstrap it loses is the small value of a timed-out state.
        """
        adv = torch.zeros_like(last_value)
        next_value = last_value
        for t in reversed(range(self.T)):
            nonterminal = (~self.dones[t]).float()
            delta = self.rewards[t] + gamma * next_value * nonterminal - self.values[t]
            adv = delta + gamma * lam * nonterminal * adv
            self.advantages[t] = adv
            next_value = self.values[t]
        self.returns = self.advantages + self.values


@dataclass(frozen=True, kw_only=True)
class PPOSettings:
    """The PPO knobs of ``update`` (taken from ``TrainConfig``)."""

    clip: float
    epochs: int
    minibatches: int
    value_coef: float
    entropy_coef: float
    max_grad_norm: float

    @classmethod
    def of(cls, config: Any) -> PPOSettings:
        """The knobs of a ``TrainConfig`` (or anything with fields of these names)."""
        return cls(**{f.name: getattr(config, f.name) for f in dataclasses.fields(cls)})


def _all_reduce_grads(params: list[torch.nn.Parameter]) -> None:
    """Average gradients over ranks in one flat buffer (one collective per minibatch)."""
    world = dist.get_world_size()
    grads = [p.grad if p.grad is not None else torch.zeros_like(p) for p in params]
    flat = torch.cat([g.reshape(-1) for g in grads])
    dist.all_reduce(flat)
    flat /= world
    offset = 0
    for p, g in zip(params, grads, strict=True):
        n = g.numel()
        p.grad = flat[offset : offset + n].view_as(p).clone()
        offset += n


def update(
    policy: RecurrentPolicy,
    optimizer: torch.optim.Optimizer,
    storage: RolloutStorage,
    settings: PPOSettings,
    generator: torch.Generator | None = None,
    timer: dict[str, float] | None = None,
) -> dict[str, float]:
    """PPO epochs over the rollout; returns mean losses and diagnostics.

    ``timer``, if given, accumulates the seconds of ``update_forward`` (sequence evaluation and
    loss), ``update_backward`` and ``update_optimizer`` (all-reduce, clip, Adam step, stats).

    The policy is put in ``train()`` mode (Random Mask and dropout on) for the update; the rollout
    was collected in ``eval()`` mode, so the ratio also carries the augmentation noise, bounded
    by the clip.
    """
    assert storage.state0 is not None
    policy.train()
    params = [p for p in policy.parameters() if p.requires_grad]
    distributed = dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1
    adv = storage.advantages
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    per_mb = storage.B // settings.minibatches
    stats: dict[str, list[float]] = {
        k: []
        for k in ("policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac", "grad_norm")
    }
    clock = time.perf_counter
    t_fwd = t_bwd = t_opt = 0.0
    for _ in range(settings.epochs):
        perm = torch.randperm(storage.B, generator=generator)
        for m in range(settings.minibatches):
            t0 = clock()
            idx = perm[m * per_mb : (m + 1) * per_mb].to(storage.actions.device)
            obs = {k: v[:, idx] for k, v in storage.obs.items()}
            log_prob, entropy, values = policy.evaluate_actions(
                obs,
                storage.state0.select(idx),
                storage.starts[:, idx],
                storage.actions[:, idx],
                storage.prev_actions[:, idx],
            )
            old = storage.log_probs[:, idx]
            log_ratio = log_prob - old
            ratio = log_ratio.exp()
            a = adv[:, idx]
            pg = -torch.min(ratio * a, ratio.clamp(1 - settings.clip, 1 + settings.clip) * a).mean()
            v_loss = 0.5 * (storage.returns[:, idx] - values).pow(2).mean()
            ent = entropy.mean()
            loss = pg + settings.value_coef * v_loss - settings.entropy_coef * ent
            optimizer.zero_grad(set_to_none=True)
            t1 = clock()
            loss.backward()
            t2 = clock()
            if distributed:
                _all_reduce_grads(params)
            gn = torch.nn.utils.clip_grad_norm_(params, settings.max_grad_norm)
            optimizer.step()
            with torch.no_grad():
                stats["policy_loss"].append(float(pg))
                stats["value_loss"].append(float(v_loss))
                stats["entropy"].append(float(ent))
                stats["approx_kl"].append(float(((ratio - 1) - log_ratio).mean()))
                stats["clip_frac"].append(float(((ratio - 1).abs() > settings.clip).float().mean()))
                stats["grad_norm"].append(float(gn))
            t3 = clock()
            t_fwd, t_bwd, t_opt = t_fwd + t1 - t0, t_bwd + t2 - t1, t_opt + t3 - t2
    if timer is not None:
        for key, sec in (
            ("update_forward", t_fwd),
            ("update_backward", t_bwd),
            ("update_optimizer", t_opt),
        ):
            timer[key] = timer.get(key, 0.0) + sec
    return {k: float(np.mean(v)) for k, v in stats.items()}
