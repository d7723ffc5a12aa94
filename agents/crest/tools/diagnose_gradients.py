"""Measure the gradient reaching transformer inputs, Residual vs standard (paper Sec. 3.3 claim).

Run ``python -m agents.crest.tools.diagnose_gradients``. For each depth it builds, with the same
seeds and inputs, the Residual Transformer (C1, C2, C3) and the standard one (no connection),
as a single RT(global, local) and as CResT's whole cross-query network (three RTs), and
prints the per-sample norm of d loss / d input for the encoder input and the decoder input.
The loss is a fixed random linear read-out of the output tokens (not a norm of them: a
LayerNorm output has a constant norm, which would hide the gradient by construction).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import torch
from torch import nn

from agents.crest.model.config import TransformerSettings
from agents.crest.model.cross_query import CrossQueryNetwork
from agents.crest.model.residual_transformer import ResidualTransformer

N_GLOBAL, N_LOCAL = 49, 22  # VTNet's token counts at 224


def _readout_loss(out: torch.Tensor, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(10_000 + seed)
    r = torch.randn(out.shape[1:], generator=g) / out[0].numel() ** 0.5
    return (out * r).sum() / out.shape[0]


def measure(
    depth: int,
    connections: Sequence[str],
    *,
    network: str = "rt",
    seed: int = 0,
    batch: int = 8,
    d_model: int = 256,
) -> tuple[float, float]:
    """Per-sample gradient norms at the two inputs of a freshly initialised network.

    Args:
        depth: Encoder and decoder layers per transformer.
        connections: Residual connections (``()`` = standard transformer).
        network: ``"rt"`` (one RT(global, local)) or ``"crest"`` (the cross-query network).
        seed: Seeds the weights, the inputs and the read-out.
        batch: Samples.
        d_model: Token width.

    Returns:
        (norm at the global input, norm at the local input), averaged over the batch. For
        ``"rt"`` the global input is the encoder's and the local input the decoder's.
    """
    torch.manual_seed(seed)
    settings = TransformerSettings(
        d_model=d_model, dropout=0.0, num_layers=depth, connections=tuple(connections)
    )
    net: nn.Module
    if network == "rt":
        net = ResidualTransformer(N_GLOBAL, N_LOCAL, settings)
    elif network == "crest":
        net = CrossQueryNetwork(N_GLOBAL, N_LOCAL, settings)
    else:
        raise ValueError(f"network must be 'rt' or 'crest', got {network!r}")
    net.train()
    g = torch.Generator().manual_seed(seed)
    x_global = torch.randn(batch, N_GLOBAL, d_model, generator=g).requires_grad_()
    x_local = torch.randn(batch, N_LOCAL, d_model, generator=g).requires_grad_()
    _readout_loss(net(x_global, x_local), seed).backward()
    assert x_global.grad is not None and x_local.grad is not None
    per_sample = [x.grad.flatten(1).norm(dim=1).mean().item() for x in (x_global, x_local)]
    return per_sample[0], per_sample[1]


def table(depths: Sequence[int], seeds: int, batch: int) -> str:
    """The diagnostic as a text table (means over ``seeds`` seeds)."""
    lines = [
        "Per-sample gradient norm at the transformer inputs (fresh init, d=256, 8 heads, FFN 512,",
        f"post-norm, read-out loss; mean of {seeds} seeds, batch {batch}; 49 global, 22 local).",
        "",
        f"{'network':<22}{'depth':>6} | {'Residual (C1+C2+C3)':^23} | {'standard':^23} | ratio",
        f"{'':<22}{'':>6} | {'global':>11}{'local':>12} | {'global':>11}{'local':>12} |"
        f" {'global':>7}{'local':>8}",
    ]
    for network, label in (("rt", "RT(global, local)"), ("crest", "cross-query (3 RTs)")):
        for depth in depths:
            res = {}
            for name, conns in (("rt", ("C1", "C2", "C3")), ("std", ())):
                vals = [
                    measure(depth, conns, network=network, seed=s, batch=batch)
                    for s in range(seeds)
                ]
                res[name] = [sum(v[i] for v in vals) / seeds for i in range(2)]
            r, s = res["rt"], res["std"]
            lines.append(
                f"{label:<22}{depth:>6} | {r[0]:>11.3e}{r[1]:>12.3e} | {s[0]:>11.3e}{s[1]:>12.3e} |"
                f" {r[0] / s[0]:>7.1f}{r[1] / s[1]:>8.1f}"
            )
    lines.append("")
    lines.append("RT(global, local): global = encoder input, local = decoder input (queries).")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print the gradient table."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.crest.tools.diagnose_gradients",
        description=__doc__.splitlines()[0],
    )
    parser.add_argument("--depths", type=int, nargs="+", default=[1, 6, 8])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--batch", type=int, default=8)
    args = parser.parse_args(argv)
    print(table(args.depths, args.seeds, args.batch))


if __name__ == "__main__":
    main()
