"""Train the detector on a dataset from ``agents.crest.perception.dataset`` (CPU, minutes).

    python -m agents.crest.perception.train --data runs/perception/data64 \\
        --out models/perception/detector64.pt --epochs 12

Loss: per-pixel cross-entropy over the 22 categories and background (weighted by the fourth
root of inverse pixel frequency: see ``class_weights``) plus a soft Dice term over
the categories present in the batch (small objects would otherwise drown in background pixels),
on logits upsampled to the image size. Augmentation: horizontal flips (no mjnav rule or label
has a handedness). AdamW with a one-cycle schedule. ``last.pt`` (weights, optimiser, epoch, rng)
is written atomically after every epoch (in ``--work``) and ``--resume`` continues from it;
Ctrl-C loses at most the epoch in progress. The final file holds weights, config and meta only.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from agents.crest.model.global_feature import rgb_to_input
from agents.crest.perception import dataset
from agents.crest.perception.detector import Detector
from agents.crest.perception.model import BACKBONES, DetectorConfig, DetectorNet
from agents.crest.repo import file_sha256, load_torch_file, source_commit
from mjnav.fileio import BadFileError


def targets(segmentation: np.ndarray, num_categories: int) -> Tensor:
    """Per-pixel class indices int64: the category, or ``num_categories`` for background."""
    t = torch.from_numpy(segmentation.astype(np.int64))
    return torch.where(t < 0, num_categories, t)


def class_weights(target: Tensor, num_classes: int, power: float = 0.25) -> Tensor:
    """Cross-entropy weights ``(f_background / f_class) ** power`` from pixel frequencies.

    Foreground is ~1.4 % of mjnav's 64 px pixels and a rare category ~0.002 %: unweighted, the
    network first learns to call every pixel background (recall 0 after an epoch, measured).
    The fourth root lifts rare categories 4-15x without flooding frames with false pixels.
    """
    counts = torch.bincount(target.reshape(-1), minlength=num_classes).double().clamp_min(1)
    freq = counts / counts.sum()
    return (freq[-1] / freq).pow(power).float()


def loss_fn(
    logits: Tensor, target: Tensor, weight: Tensor | None = None
) -> tuple[Tensor, dict[str, float]]:
    """Weighted cross-entropy plus soft Dice over the categories present in the batch.

    Args:
        logits: [N, C + 1, h, w] at any stride (upsampled to the target's size here).
        target: [N, H, W] class indices (C = background).
        weight: Cross-entropy weight per class (``class_weights``), or None.

    Returns:
        The loss and its parts.
    """
    full = F.interpolate(logits, size=target.shape[-2:], mode="bilinear", align_corners=False)
    logp = full.log_softmax(1)
    ce = F.nll_loss(logp, target, weight=weight)
    c = full.shape[1] - 1
    probs = logp.exp()
    # Soft Dice without a one-hot tensor (which costs more than the network at 96 px): the
    # intersection of a category is its own probability summed over its target pixels.
    flat = target.reshape(-1)
    own = probs.gather(1, target[:, None]).reshape(-1)
    inter = probs.new_zeros(c + 1).index_add_(0, flat, own)[:c]
    counts = torch.bincount(flat, minlength=c + 1)[:c].to(probs.dtype)
    denom = probs[:, :c].sum((0, 2, 3)) + counts
    present = counts > 0
    if present.any():
        dice = 1.0 - ((2 * inter + 1.0) / (denom + 1.0))[present].mean()
    else:
        dice = full.new_zeros(())
    return ce + dice, {"ce": float(ce.detach()), "dice": float(dice.detach())}


def _save_state(path: Path, payload: dict[str, Any]) -> None:
    from mjnav.fileio import atomic_write

    with atomic_write(path, "wb", fsync=True) as f:
        torch.save(payload, f)


@torch.no_grad()
def val_loss(
    net: DetectorNet, rgb: Tensor, target: Tensor, weight: Tensor, batch: int = 256
) -> float:
    """Mean loss over a held-out split (eval mode)."""
    net.eval()
    total, n = 0.0, 0
    for i in range(0, len(rgb), batch):
        logits = net(rgb_to_input(rgb[i : i + batch]))[0]
        loss, _ = loss_fn(logits, target[i : i + batch], weight)
        total += float(loss) * len(logits)
        n += len(logits)
    net.train()
    return total / max(n, 1)


def _state(net: Any, opt: Any, sched: Any, epoch: int, run_args: dict[str, Any]) -> dict:
    """What ``last.pt`` holds after ``epoch`` epochs (``_resume`` reads it)."""
    return {
        "net": net.state_dict(),
        "opt": opt.state_dict(),
        "sched": sched.state_dict(),
        "torch_rng": torch.get_rng_state(),
        "epoch": epoch,
        **run_args,
    }


def _log(path: Path, row: dict[str, Any]) -> None:
    """One epoch's row, appended to ``log.jsonl`` and printed on stderr."""
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")
    print(json.dumps(row), file=sys.stderr)


def _frames(split: Any, config: DetectorConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """A split's rgb frames and per-pixel class targets.

    Raises:
        ValueError: frames of another size than the config's.
    """
    size = int(split["size"])
    if config.image_size != size:
        raise ValueError(f"data is {size} px but the config wants {config.image_size}")
    return torch.from_numpy(split["rgb"]), targets(split["segmentation"], config.num_categories)


def _resume(last: Path, net: Any, opt: Any, sched: Any, run_args: dict[str, Any]) -> int:
    """Load ``last`` (a run's ``last.pt``) into the net, optimiser, schedule and torch RNG;
    returns the epochs done.

    Raises:
        FileNotFoundError: no ``last``; ValueError: it was made with other ``run_args``.
    """
    if not last.is_file():
        raise FileNotFoundError(f"--resume: no {last}")
    expected = "a detector training state (agents.crest.perception.train's last.pt)"
    st = load_torch_file(last, expected)
    keys = ("net", "opt", "sched", "epoch", "torch_rng")
    missing = [k for k in keys if not isinstance(st, dict) or k not in st]
    if missing:
        raise BadFileError(last, f"it lacks {missing}", expected)
    if {k: st.get(k) for k in run_args} != run_args:
        raise ValueError(
            f"--resume continues the run in {last} "
            f"({', '.join(f'{k}={st.get(k)}' for k in run_args)}): give the same values, or "
            "start afresh in another --work"
        )
    try:
        net.load_state_dict(st["net"])
        opt.load_state_dict(st["opt"])
        sched.load_state_dict(st["sched"])
        torch.set_rng_state(st["torch_rng"])
        return int(st["epoch"])
    except (RuntimeError, ValueError, KeyError, TypeError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise BadFileError(last, f"its state does not fit this run ({first})", expected) from err


def _epoch(
    net: Any,
    opt: Any,
    sched: Any,
    rgb: torch.Tensor,
    tgt: torch.Tensor,
    weight: torch.Tensor,
    batch_size: int,
    desc: str | None,
) -> float:
    """One pass over the frames in a random order, half of each batch flipped left-right;
    returns the running (exponential) train loss. ``desc``: a tqdm bar's label (None: no bar)."""
    steps = -(-len(rgb) // batch_size)
    order = torch.randperm(len(rgb))
    bar = None
    if desc is not None:
        from tqdm import tqdm

        bar = tqdm(total=steps, desc=desc, unit="step")
    run = 0.0
    for k in range(steps):
        idx = order[k * batch_size : (k + 1) * batch_size]
        x, y = rgb[idx], tgt[idx]
        flip = torch.rand(len(idx)) < 0.5
        x = torch.where(flip[:, None, None, None], x.flip(2), x)
        y = torch.where(flip[:, None, None], y.flip(2), y)
        logits = net(rgb_to_input(x))[0]
        loss, parts = loss_fn(logits, y, weight)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        run = 0.9 * run + 0.1 * loss.item() if k else loss.item()
        if bar is not None:
            bar.update(1)
            bar.set_postfix(loss=f"{run:.3f}", **{p: f"{v:.3f}" for p, v in parts.items()})
    if bar is not None:
        bar.close()
    return run


def train(
    data: str | Path,
    out: str | Path,
    *,
    epochs: int = 12,
    batch_size: int = 64,
    lr: float = 3e-3,
    seed: int = 0,
    threads: int | None = 2,
    work: str | Path = "runs/perception",
    resume: bool = False,
    progress: bool = True,
    config: DetectorConfig | None = None,
    init_from: str | Path | None = None,
    backbone: str = "light",
) -> Detector:
    """Train a detector and write it to ``out``.

    Args:
        data: Folder with ``train.npz`` and ``val.npz``.
        out: The final detector file (weights, config, meta).
        epochs: Passes over the train frames.
        batch_size: Frames per step.
        lr: Peak AdamW learning rate (one-cycle).
        seed: Seed of torch (init, flips, batch order).
        threads: torch intra-op threads (None: torch's default).
        work: Folder of ``last.pt`` and ``log.jsonl``.
        resume: Continue from ``work/last.pt``.
        progress: tqdm bar per epoch.
        config: Architecture (default: ``DetectorConfig`` at the data's image size, or the
            ``init_from`` detector's).
        init_from: A detector file whose weights start the run (a fine-tune: the network, not
            the optimiser or schedule, which start afresh); recorded with its SHA-256 in the
            meta and in ``last.pt``, so that ``--resume`` refuses another start.
        backbone: ``DetectorConfig.backbone`` of the default config (``efficientnet_lite0``:
            the ImageNet-pretrained trunk; ignored with ``config`` or ``init_from``).

    Returns:
        The trained detector.

    Raises:
        ValueError: the data's image size differs from the config's or ``init_from``'s.
    """
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    data = Path(data)
    tr, va = (dataset.load(data / f"{split}.npz") for split in ("train", "val"))
    start_from = Detector.load(init_from) if init_from is not None else None
    if start_from is not None:
        if config is not None and config != start_from.config:
            raise ValueError(f"init_from {init_from} has config {start_from.config}, not {config}")
        config = start_from.config
    config = config or DetectorConfig(image_size=int(tr["size"]), backbone=backbone)
    (rgb, tgt), (vrgb, vtgt) = _frames(tr, config), _frames(va, config)
    weight = class_weights(tgt, config.num_categories + 1)
    net = DetectorNet(config)
    if start_from is not None:
        net.load_state_dict(start_from.net.state_dict())
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    total = epochs * -(-len(rgb) // batch_size)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=total, pct_start=0.15)
    last, log_path = Path(work) / "last.pt", Path(work) / "log.jsonl"
    run_args: dict[str, Any] = {
        "epochs": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        # None for a run from scratch (and for a last.pt made before the option existed).
        "init_from": None
        if init_from is None
        else {"path": str(init_from), "sha256": file_sha256(init_from)},
    }
    start = _resume(last, net, opt, sched, run_args) if resume else 0
    t_start = time.perf_counter()
    net.train()
    epoch = start
    try:
        for epoch in range(start, epochs):
            desc = f"epoch {epoch + 1}/{epochs}" if progress else None
            run = _epoch(net, opt, sched, rgb, tgt, weight, batch_size, desc)
            vl = val_loss(net, vrgb, vtgt, weight)
            _save_state(last, _state(net, opt, sched, epoch + 1, run_args))
            minutes = (time.perf_counter() - t_start) / 60
            _log(
                log_path,
                {"epoch": epoch + 1, "train_loss": run, "val_loss": vl, "minutes": minutes},
            )
    except KeyboardInterrupt:
        # last.pt already holds the last complete epoch; a half epoch would leave the one-cycle
        # schedule and the batch order out of step on resume, so it is not saved.
        held = f"{last} holds epoch {epoch}" if epoch else "no epoch was complete"
        print(f"interrupted: {held}; continue with --resume", file=sys.stderr)
        raise
    meta = {
        "command": "python -m agents.crest.perception.train " + " ".join(sys.argv[1:]),
        "commit": source_commit(),
        "data": str(data),
        "data_seed": int(tr["seed"]),
        "train_frames": len(rgb),
        **run_args,
        "minutes": round((time.perf_counter() - t_start) / 60, 1),
    }
    det = Detector(net, meta)
    det.save(out)
    return det


def main(argv: Sequence[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m agents.crest.perception.train", description=__doc__.split("\n")[0]
    )
    p.add_argument("--data", default="runs/perception/data64", help="folder of train/val .npz")
    p.add_argument("--out", default="models/perception/detector64.pt", help="detector file")
    p.add_argument("--work", default="runs/perception", help="folder of last.pt and log.jsonl")
    p.add_argument("--epochs", type=int, default=12)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--resume", action="store_true", help="continue from WORK/last.pt")
    p.add_argument(
        "--init-from",
        default=None,
        metavar="DETECTOR",
        help="start from this detector file's weights (a fine-tune; same architecture and size)",
    )
    p.add_argument(
        "--backbone",
        default="light",
        choices=BACKBONES,
        help="light (the agent's CNN, from scratch; default) or efficientnet_lite0 (its "
        "ImageNet-pretrained trunk, from the agent extra's wheel)",
    )
    args = p.parse_args(argv)
    for name in ("epochs", "batch_size", "threads"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    try:
        train(
            args.data,
            args.out,
            epochs=args.epochs,
            batch_size=args.batch_size,
            lr=args.lr,
            seed=args.seed,
            threads=args.threads,
            work=args.work,
            resume=args.resume,
            init_from=args.init_from,
            backbone=args.backbone,
        )
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
