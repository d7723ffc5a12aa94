"""``python -m agents.crest.tools.detector_boxes``: does the box of a detection row cost mAP?

A detector row's box is the bounding box of the category's largest 8-connected region in the
predicted label map (``agents.crest.perception.detector.rows_from_logits``); the ground truth's
is the largest *instance's* box, also where an occluder or the 64 px raster cuts the instance in
two (a lamp's pole). This script scores other ways of taking the box from the same logits, AP@0.5
per category on val and test (docs/perception.md, "The box of a row"):

- ``largest``: today's rows;
- ``gap1`` / ``gap2``: regions merged across gaps of up to 2 / 4 pixels (the mask is dilated by
  1 / 2 pixels, labelled, and the largest merged region keeps the category's own pixels in it);
- ``union``: every pixel of the category.

Two ceilings read the ground truth's instance map (so no detector can use them) and say where
the rest of the mAP is lost, with the same label map and scores:

- ``instance*``: the row's pixels are the category's labelled pixels on the true instance *of
  that category* that has most of them (perfect grouping), its box their extent;
- ``instance-box*``: the same row with the true instance's box (perfect grouping and boxes: what
  a perfect box head, ``DetectorConfig.box_head``, would give on this label map).

A detector with a box head adds ``box-head``: its own rows (``Detector.predict``).

Scores are the mean softmax probability over the row's pixels, as in the detector. It prints one
line per (split, mode), a per-category table, and the test mAP when each category takes the
(non-ceiling) mode that is best for it on val.

    python -m agents.crest.tools.detector_boxes --detector models/perception/detector64b.pt \\
        --data runs/perception/data64
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch
from scipy import ndimage

#: The ways of taking a row's region, in the order they are printed.
MODES: tuple[str, ...] = ("largest", "gap1", "gap2", "union")
_EIGHT = np.ones((3, 3), dtype=bool)


def region(mask: np.ndarray, mode: str) -> np.ndarray:
    """The pixels of a category's row under ``mode`` (``MODES``), from its bool mask [H, W]."""
    if mode == "union":
        return mask
    if mode not in MODES:
        raise ValueError(f"mode must be one of {list(MODES)}, got {mode!r}")
    gap = 0 if mode == "largest" else int(mode.removeprefix("gap"))
    grown = ndimage.binary_dilation(mask, structure=_EIGHT, iterations=gap) if gap else mask
    comps, k = ndimage.label(grown, structure=_EIGHT)
    counts = np.bincount(comps[mask], minlength=k + 1)[1:]  # the category's own pixels only
    return (comps == int(np.argmax(counts)) + 1) & mask


#: ``pick(i, cat, mask)``: a row's pixels (its score and area) and the pixels its box spans,
#: from frame ``i``'s bool mask [H, W] of the pixels labelled ``cat``.
Pick = Callable[[int, int, np.ndarray], tuple[np.ndarray, np.ndarray]]


def _rows(logits: torch.Tensor, pick: Pick) -> np.ndarray:
    """Rows [N, C, 6] (score, box, area) from full-resolution logits [N, C + 1, H, W], each
    category's pixels chosen by ``pick``: the score is their mean probability, the area their
    share, the box the extent of the pixels ``pick`` names for it."""
    n, c1, h, w = logits.shape
    label = logits.argmax(1).numpy()
    probs = logits.softmax(1).numpy()
    out = np.zeros((n, c1 - 1, 6), np.float32)
    for i in range(n):
        for cat in np.unique(label[i]):
            if cat == c1 - 1:  # background
                continue
            px, boxed = pick(i, int(cat), label[i] == cat)
            ys, xs = np.nonzero(boxed)
            out[i, cat] = (
                probs[i, cat][px].mean(),
                xs.min() / w,
                ys.min() / h,
                (xs.max() + 1) / w,
                (ys.max() + 1) / h,
                px.sum() / (h * w),
            )
    return out


def rows(logits: torch.Tensor, mode: str) -> np.ndarray:
    """Rows [N, C, 6] (score, box, area) from full-resolution logits [N, C + 1, H, W], each
    category's pixels taken by ``region(..., mode)``."""

    def pick(i: int, cat: int, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        px = region(mask, mode)
        return px, px

    return _rows(logits, pick)


def ceiling_rows(
    logits: torch.Tensor, instance: np.ndarray, segmentation: np.ndarray, true_box: bool
) -> np.ndarray:
    """Rows [N, C, 6] whose pixels are the labelled pixels on the true instance of the row's
    category that holds most of them (the ``instance*`` and, with ``true_box``,
    ``instance-box*`` ceilings).

    Args:
        logits: Full-resolution logits [N, C + 1, H, W].
        instance: The frames' target-instance ids [N, H, W] (-1 elsewhere).
        segmentation: The frames' true category per pixel [N, H, W] (-1 elsewhere).
        true_box: The box of the whole true instance (all its pixels, as the ground truth
            boxes it) instead of the extent of its labelled pixels.

    A category whose labelled pixels lie on no instance of it (a false detection, or one on
    another category's instance) keeps all of them, as the shipped rows do.
    """

    def pick(i: int, cat: int, px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ids = instance[i][px & (segmentation[i] == cat)]
        if not len(ids):
            return px, px
        vals, counts = np.unique(ids, return_counts=True)
        own = instance[i] == vals[int(np.argmax(counts))]
        return px & own, own if true_box else px & own

    return _rows(logits, pick)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    from agents.crest.perception.evaluate import average_precision, objectnav_rates, predict_all
    from agents.crest.tools import _detector_cli
    from mjnav.catalog import CATEGORIES

    det, args = _detector_cli.parse("agents.crest.tools.detector_boxes", __doc__, argv)
    ap: dict[tuple[str, str], dict[int, float]] = {}
    ceilings = ("instance*", "instance-box*")
    shown = (*MODES, *(("box-head",) if det.config.box_head else ()), *ceilings)
    for split, data in _detector_cli.splits(args.data):
        logits = torch.cat(
            [det._forward(data["rgb"][i : i + 256])[0] for i in range(0, len(data["rgb"]), 256)]
        )
        for mode in shown:
            if mode in ceilings:
                r = ceiling_rows(
                    logits,
                    data["instance"],
                    data["segmentation"],
                    true_box=mode == "instance-box*",
                )
            elif mode == "box-head":
                r = predict_all(det, data["rgb"])
            else:
                r = rows(logits, mode)
            m, ap[split, mode] = average_precision(r, data["detections"], int(data["size"]))
            rates = objectnav_rates(r, data["visible"], data["segmentation"], det.score_threshold)
            print(
                f"{split} {mode}: mAP@0.5 {m:.3f}, recall at 1.5 m "
                f"{rates['recall_at_success']:.3f}, false-detection rate "
                f"{rates['false_detection_rate']:.4f}",
                flush=True,
            )
    print("\n| category | " + " | ".join(f"{s} {m}" for s in ("val", "test") for m in shown) + " |")
    print("|---|" + "---:|" * (2 * len(shown)))
    best: dict[int, str] = {}
    usable = tuple(m for m in shown if m not in ceilings)
    for k in sorted(ap["test", "largest"]):
        val = [ap["val", m].get(k, float("nan")) for m in usable]
        best[k] = usable[int(np.nanargmax(val))] if not np.isnan(val).all() else "largest"
        cells = [ap[s, m].get(k, float("nan")) for s in ("val", "test") for m in shown]
        print(f"| {CATEGORIES[k]} | " + " | ".join(f"{v:.3f}" for v in cells) + " |")
    chosen = np.mean([ap["test", best[k]][k] for k in best])
    print(f"\ntest mAP@0.5, each category's mode chosen on val: {chosen:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
