"""Parameter counts and forward/backward time per sample of CResT variants on this machine.

Run ``python -m agents.crest.tools.benchmark`` (defaults: ``crest`` with ResNet18 at 224 and with
the light CNN at 96 and 128). Times are wall-clock medians on the current torch thread count.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from agents.crest.model.factory import make_policy
from agents.crest.model.recurrent import RecurrentPolicy
from agents.crest.rl.envs import OBSERVATIONS
from mjnav import Action
from mjnav.observations import observation_space


def count(module: nn.Module | None) -> int:
    """Trainable parameters of ``module`` (0 for ``None``)."""
    if module is None:
        return 0
    return sum(p.numel() for p in module.parameters() if p.requires_grad)


def parameter_breakdown(policy: RecurrentPolicy) -> dict[str, int]:
    """Parameters by component: backbone, features, transformers, head, total."""
    enc = getattr(policy, "encoder", None)
    gf = getattr(enc, "global_feature", None)
    backbone = getattr(gf, "backbone", None) or getattr(enc, "backbone", None)
    transformer = getattr(enc, "transformer", None)
    total = count(policy)
    head = count(getattr(policy, "head", None))
    parts = {
        "backbone": count(backbone),
        "transformers": count(transformer),
        "head (LSTM...)": head,
    }
    parts["features (1x1 conv, local)"] = total - sum(parts.values())
    parts["total"] = total
    return parts


def time_per_sample(
    policy: RecurrentPolicy, size: int, batch: int, iters: int, train: bool = True
) -> float:
    """Median seconds per sample of forward (+ backward if ``train``) over ``iters`` runs."""
    space = observation_space(OBSERVATIONS, size)
    space.seed(0)
    samples = [space.sample() for _ in range(batch)]
    obs = {k: np.stack([s[k] for s in samples]) for k in space.spaces}
    policy.train(train)
    times = []
    for i in range(iters + 1):  # the first run warms up
        state = policy.initial_state(batch)
        t0 = time.perf_counter()
        if train:
            logits, value, _ = policy(obs, state)
            (logits.logsumexp(-1).sum() + value.sum()).backward()
            policy.zero_grad(set_to_none=True)
        else:
            with torch.no_grad():
                policy(obs, state)
        if i:
            times.append(time.perf_counter() - t0)
    return statistics.median(times) / batch


def main(argv: Sequence[str] | None = None) -> None:
    """Print the benchmark table."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.crest.tools.benchmark", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--variant", default="crest")
    parser.add_argument("--iters", type=int, default=3)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: as is)")
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cases = [("resnet18", 224, 4), ("light", 96, 16), ("light", 128, 16)]
    print(f"variant {args.variant!r}, torch {torch.__version__}, {torch.get_num_threads()} threads")
    for backbone, size, batch in cases:
        policy = make_policy(
            args.variant,
            observation_space(OBSERVATIONS, size),
            spaces.Discrete(len(Action)),
            backbone=backbone,
        )
        parts = parameter_breakdown(policy)
        tokens = getattr(getattr(policy, "encoder", None), "num_tokens", "-")
        train_s = time_per_sample(policy, size, batch, args.iters, train=True)
        eval_s = time_per_sample(policy, size, batch, args.iters, train=False)
        print(
            f"\n{backbone} @ {size}x{size}: {tokens} state tokens, batch {batch}\n"
            + "".join(f"  {k:<28}{v / 1e6:>8.2f} M\n" for k, v in parts.items())
            + f"  forward+backward (train)   {train_s * 1e3:>8.1f} ms / sample\n"
            + f"  forward (eval, no grad)    {eval_s * 1e3:>8.1f} ms / sample"
        )


if __name__ == "__main__":
    main()
