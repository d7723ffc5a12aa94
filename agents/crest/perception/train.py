"""Train the detector on a dataset from ``agents.crest.perception.dataset`` (CPU, minutes).

    python -m agents.crest.perception.train --data runs/perception/data64 \\
        --out models/perception/detector64.pt --epochs 12

Loss: per-pixel cross-entropy over the 22 categories and background (weighted by the fourth
root of inverse pixel frequency: see ``class_weights``) plus a soft Dice term over
the categories present in the batch (small objects would otherwise drown in background pixels),
on logits upsampled to the image size; with a box head (``--box-head``), plus a GIoU loss of
every target pixel's predicted box against its instance's box (``box_loss``). Augmentation:
horizontal flips (no mjnav rule or label has a handedness). AdamW with a one-cycle schedule.
``last.pt`` (weights, optimiser, epoch, rng) is written atomically after every epoch (in
``--work``) and ``--resume`` continues from it; Ctrl-C loses at most the epoch in progress. The
final file holds weights, config and meta only.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from agents.crest.model.global_feature import rgb_to_input
from agents.crest.perception import dataset
from agents.crest.perception.detector import Detector
from agents.crest.perception.model import BACKBONES, DetectorConfig, DetectorNet, box_edges
from agents.crest.repo import file_sha256, load_torch_file, source_commit
from mjnav.fileio import BadFileError


def targets(segmentation: np.ndarray, num_categories: int) -> Tensor:
    """Per-pixel class indices: the category, or ``num_categories`` for background.

    Held as uint8 (23 classes fit) and widened to int64 per batch by the loops that feed the
    loss: 144 000 frames at 96 px are 1.3 GB so, and were 10.6 GB (three times over while
    being made) as int64.
    """
    if num_categories > 254:
        raise ValueError(f"at most 254 categories fit a uint8 target, got {num_categories}")
    t = segmentation.astype(np.uint8)  # -1 (background) wraps to 255: replaced next
    t[segmentation < 0] = num_categories
    return torch.from_numpy(t)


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


def instance_boxes(instance: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """The box of the instance under every target pixel, as the ground truth boxes it.

    Args:
        instance: [N, H, W] target-instance id per pixel (ids per frame's scene), -1 elsewhere.

    Returns:
        the target pixels as a bool mask [N, H, W]; their instances' boxes [P, 4] (x1, y1, x2,
        y2 normalised: ``mjnav.observations.detections``'s box of that instance); and a weight
        per target pixel [P] summing to 1, ``1 / sqrt(instance pixels)`` before normalising, so
        that a small instance weighs more than its pixel count alone would give it.
    """
    n, h, w = instance.shape
    fg = instance >= 0
    if not fg.any():
        return fg, torch.zeros(0, 4), torch.zeros(0)
    m = int(instance.max()) + 1
    key = (torch.arange(n).view(n, 1, 1) * m + instance.long())[fg]  # one slot per instance
    ys = torch.arange(h).view(1, h, 1).expand(n, h, w)[fg]
    xs = torch.arange(w).view(1, 1, w).expand(n, h, w)[fg]
    slots = n * m

    def reduce(v: Tensor, how: str, start: int) -> Tensor:
        return torch.full((slots,), start, dtype=torch.long).scatter_reduce(0, key, v, how)

    x0, y0 = reduce(xs, "amin", w), reduce(ys, "amin", h)
    x1, y1 = reduce(xs, "amax", -1), reduce(ys, "amax", -1)
    boxes = torch.stack([x0[key] / w, y0[key] / h, (x1[key] + 1) / w, (y1[key] + 1) / h], 1)
    weight = torch.bincount(key, minlength=slots)[key].float().rsqrt()
    return fg, boxes.float(), weight / weight.sum()


def giou(a: Tensor, b: Tensor) -> Tensor:
    """Generalised IoU of paired boxes [P, 4] (x1, y1, x2, y2): IoU minus the share of the
    smallest enclosing box that neither covers (Rezatofighi et al., 2019); 1 for equal boxes."""
    iw = (torch.minimum(a[:, 2], b[:, 2]) - torch.maximum(a[:, 0], b[:, 0])).clamp_min(0)
    ih = (torch.minimum(a[:, 3], b[:, 3]) - torch.maximum(a[:, 1], b[:, 1])).clamp_min(0)
    inter = iw * ih
    area = lambda r: (r[:, 2] - r[:, 0]).clamp_min(0) * (r[:, 3] - r[:, 1]).clamp_min(0)  # noqa: E731
    union = area(a) + area(b) - inter
    ew = torch.maximum(a[:, 2], b[:, 2]) - torch.minimum(a[:, 0], b[:, 0])
    eh = torch.maximum(a[:, 3], b[:, 3]) - torch.minimum(a[:, 1], b[:, 1])
    hull = (ew * eh).clamp_min(1e-12)
    return inter / union.clamp_min(1e-12) - (hull - union) / hull


def box_loss(raw: Tensor, instance: Tensor) -> Tensor:
    """The box head's loss: ``1 - GIoU`` of each target pixel's box against its instance's,
    weighted by ``instance_boxes`` (0 for a batch without a target pixel).

    Args:
        raw: The box head's outputs [N, 4, h, w] at any stride (upsampled to the image here).
        instance: [N, H, W] target-instance ids, -1 elsewhere.
    """
    fg, target, weight = instance_boxes(instance)
    if not len(weight):
        return raw.sum() * 0.0
    full = F.interpolate(raw, size=instance.shape[-2:], mode="bilinear", align_corners=False)
    pred = box_edges(full).permute(0, 2, 3, 1)[fg]  # [P, 4]
    return ((1.0 - giou(pred, target)) * weight).sum()


def _save_state(path: Path, payload: dict[str, Any]) -> None:
    from mjnav.fileio import atomic_write

    with atomic_write(path, "wb", fsync=True) as f:
        torch.save(payload, f)


@torch.no_grad()
def val_loss(
    net: DetectorNet,
    rgb: Tensor,
    target: Tensor,
    weight: Tensor,
    batch: int = 256,
    instance: Tensor | None = None,
) -> dict[str, float]:
    """Mean loss over a held-out split (eval mode): ``loss`` (the category loss, the number
    logged before the box head existed) and, with ``instance`` and a box head, ``box``."""
    net.eval()
    with_box = net.config.box_head and instance is not None
    total, box, n = 0.0, 0.0, 0
    for i in range(0, len(rgb), batch):
        out = net(rgb_to_input(rgb[i : i + batch]))
        loss, _ = loss_fn(out.logits, target[i : i + batch].long(), weight)
        total += float(loss) * len(out.logits)
        if with_box:
            box += float(box_loss(out.boxes, instance[i : i + batch])) * len(out.logits)
        n += len(out.logits)
    net.train()
    result = {"loss": total / max(n, 1)}
    if with_box:
        result["box"] = box / max(n, 1)
    return result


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


def _frames(split: Any, config: DetectorConfig) -> tuple[Tensor, Tensor, Tensor | None]:
    """A split's rgb frames, per-pixel class targets and, for a box head, instance ids.

    Raises:
        ValueError: frames of another size than the config's.
    """
    size = int(split["size"])
    if config.image_size != size:
        raise ValueError(
            f"data is {size} px but the config wants {config.image_size} (to fine-tune a "
            "detector at the data's size, add --resize)"
        )
    instance = torch.from_numpy(split["instance"]) if config.box_head else None
    rgb = torch.from_numpy(split["rgb"])
    return rgb, targets(split["segmentation"], config.num_categories), instance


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
    instance: Tensor | None = None,
) -> float:
    """One pass over the frames in a random order, half of each batch flipped left-right;
    returns the running (exponential) train loss. ``desc``: a tqdm bar's label (None: no bar).
    ``instance``: the frames' instance ids, for a box head's loss (added to the category's)."""
    steps = -(-len(rgb) // batch_size)
    order = torch.randperm(len(rgb))
    bar = None
    if desc is not None:
        from tqdm import tqdm

        bar = tqdm(total=steps, desc=desc, unit="step")
    run = 0.0
    for k in range(steps):
        idx = order[k * batch_size : (k + 1) * batch_size]
        x, y = rgb[idx], tgt[idx].long()
        flip = torch.rand(len(idx)) < 0.5
        x = torch.where(flip[:, None, None, None], x.flip(2), x)
        y = torch.where(flip[:, None, None], y.flip(2), y)
        out = net(rgb_to_input(x))
        loss, parts = loss_fn(out.logits, y, weight)
        if instance is not None and out.boxes is not None:
            inst = instance[idx]
            inst = torch.where(flip[:, None, None], inst.flip(2), inst)
            lb = box_loss(out.boxes, inst)
            loss = loss + lb
            parts["box"] = float(lb.detach())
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
    box_head: bool = False,
    resize: bool = False,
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
        box_head: Give the network a box head (``DetectorConfig.box_head``); with an
            ``init_from`` detector that has none, the head starts fresh on its weights. With a
            ``config``, that config decides (a ``config`` without a head refuses it).
        resize: With ``init_from``: fine-tune at the data's image size when the detector was
            trained at another (the network is fully convolutional, so the same weights read
            any size; e.g. detector64q's weights starting a 96 px detector). Without it a size
            mismatch is refused, as a mistaken data folder is the likelier cause.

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
    if box_head and config is not None and not config.box_head:
        raise ValueError("box_head=True, but the given config has no box head (box_head=False)")
    start_from = Detector.load(init_from) if init_from is not None else None
    if start_from is not None:
        start = start_from.config
        if box_head and not start.box_head:  # the head is added, on the detector's weights
            start = replace(start, box_head=True)
        if resize:  # the same weights, read at the data's size
            start = replace(start, image_size=int(tr["size"]))
        if config is not None and config != start:
            raise ValueError(f"init_from {init_from} has config {start}, not {config}")
        config = start
    config = config or DetectorConfig(
        image_size=int(tr["size"]), backbone=backbone, box_head=box_head
    )
    (rgb, tgt, inst), (vrgb, vtgt, vinst) = _frames(tr, config), _frames(va, config)
    weight = class_weights(tgt, config.num_categories + 1)
    net = DetectorNet(config)
    if start_from is not None:
        missing, unexpected = net.load_state_dict(start_from.net.state_dict(), strict=False)
        fresh = [k for k in missing if not k.startswith(("box_tower.", "boxes."))]
        if fresh or unexpected:  # only an added box head may be missing from the file
            raise ValueError(f"init_from {init_from}: weights missing {fresh}, extra {unexpected}")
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
        # None without a box head (so a last.pt made before the option existed still resumes).
        "box_head": True if config.box_head else None,
        # None unless the init_from detector was trained at another size.
        "resized_from": start_from.config.image_size
        if start_from is not None and start_from.config.image_size != config.image_size
        else None,
    }
    start = _resume(last, net, opt, sched, run_args) if resume else 0
    t_start = time.perf_counter()
    net.train()
    epoch = start
    try:
        for epoch in range(start, epochs):
            desc = f"epoch {epoch + 1}/{epochs}" if progress else None
            run = _epoch(net, opt, sched, rgb, tgt, weight, batch_size, desc, inst)
            vl = val_loss(net, vrgb, vtgt, weight, instance=vinst)
            _save_state(last, _state(net, opt, sched, epoch + 1, run_args))
            minutes = (time.perf_counter() - t_start) / 60
            row = {"epoch": epoch + 1, "train_loss": run, "val_loss": vl["loss"]}
            if "box" in vl:
                row["val_box_loss"] = vl["box"]
            _log(log_path, {**row, "minutes": minutes})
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
        "--resize",
        action="store_true",
        help="with --init-from: fine-tune at the data's image size when the detector was "
        "trained at another (its weights are size-free: the network is fully convolutional)",
    )
    p.add_argument(
        "--backbone",
        default="light",
        choices=BACKBONES,
        help="light (the agent's CNN, from scratch; default) or efficientnet_lite0 (its "
        "ImageNet-pretrained trunk, from the agent extra's wheel)",
    )
    p.add_argument(
        "--box-head",
        action="store_true",
        help="add a per-pixel box head (a row's box is then its largest instance's, as the "
        "ground truth's; with --init-from, the head starts fresh on that detector's weights)",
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
            box_head=args.box_head,
            resize=args.resize,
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
